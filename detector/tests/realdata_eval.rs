//! Runs the evaluation over the real Kinect-class frames in `../shared/realdata` (relative
//! to the repository root) and asserts the targets for A3: mean floor IoU ≥ 0.6, no frame
//! below 0.3, the negative frame not `safe`. Where the folder is absent (a user's own clone)
//! the test says so loudly and checks nothing else.

use detector::dataset;
use detector::realeval::{self, EvalMethod, Evaluator, Targets};
use std::path::PathBuf;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/realdata")
}

#[test]
fn a3_meets_the_targets_on_the_real_frames() {
    let dir = data_dir();
    if !dir.is_dir() {
        eprintln!(
            "!!!!!! {} is absent: SKIPPING the real-frame evaluation test !!!!!!",
            dir.display()
        );
        return;
    }
    let frames: Vec<_> = dataset::list_frames(&dir)
        .unwrap()
        .iter()
        .map(|p| dataset::read_frame(p).unwrap())
        .collect();
    assert_eq!(frames.len(), 10, "the shared set holds ten frames");
    let cal = realeval::calibrate_a1(&frames, 5000).map(|c| c.1);
    let mut ev = Evaluator::new(30.0, cal).unwrap();
    let mut rows = Vec::new();
    for m in EvalMethod::ALL {
        for f in &frames {
            let (_, met) = ev.run(f, m).unwrap();
            eprintln!(
                "{:<20} {:<10} iou {:?} verdict {:?}",
                met.frame,
                m.name(),
                met.floor_iou,
                met.verdict
            );
            rows.push(met);
        }
    }
    for m in EvalMethod::ALL {
        eprintln!("{:?}", realeval::summarise(m, &rows));
    }
    let a3 = realeval::summarise(EvalMethod::A3, &rows);
    assert_eq!(
        a3.negatives, 1,
        "negative_desk_top is judged by its expect note"
    );
    assert_eq!(
        a3.negatives_met, 1,
        "the desk-top negative must not come out safe"
    );
    // The targets, as written: mean floor IoU >= 0.6, no frame below 0.3 (the
    // negative is checked above and again by `misses`).
    let misses = Targets::default().misses(&a3);
    assert!(
        misses.is_empty(),
        "A3 misses the targets: {misses:?} ({a3:?})"
    );
    assert!(
        a3.mean_floor_iou >= 0.6 && a3.min_floor_iou >= 0.3,
        "{a3:?}"
    );
    let copyroom = rows
        .iter()
        .find(|r| r.method == EvalMethod::A3 && r.frame == "copyroom_bins")
        .unwrap();
    assert!(copyroom.floor_iou.unwrap() > 0.85, "{copyroom:?}");
}
