//! Runs the evaluation over the real Kinect-class frames in `../shared/realdata` (relative
//! to the repository root) and asserts the targets for the forward-view model (`forward`): mean floor IoU ≥ 0.6, no frame
//! below 0.3, the negative frame not `safe`. Where the folder is absent (a user's own clone)
//! the test says so loudly and checks nothing else.

use detector::dataset;
use detector::realeval::{self, Evaluator, Targets};
use detector::Method;
use std::path::PathBuf;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/realdata")
}

#[test]
fn forward_meets_the_targets_on_the_real_frames() {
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
    let methods = realeval::methods_for(&frames);
    assert!(
        !methods.contains(&Method::LzAttitude),
        "real frames carry no attitude"
    );
    for &m in &methods {
        for f in &frames {
            let (_, met) = ev.run(f, m).unwrap();
            eprintln!(
                "{:<20} {:<13} iou {:?} verdict {:?}",
                met.frame,
                m.name(),
                met.floor_iou,
                met.verdict
            );
            rows.push(met);
        }
    }
    for &m in &methods {
        eprintln!("{:?}", realeval::summarise(m, &rows));
    }
    let a3 = realeval::summarise(Method::Forward, &rows);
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
        "forward misses the targets: {misses:?} ({a3:?})"
    );
    assert!(
        a3.mean_floor_iou >= 0.6 && a3.min_floor_iou >= 0.3,
        "{a3:?}"
    );
    let copyroom = rows
        .iter()
        .find(|r| r.method == Method::Forward && r.frame == "copyroom_bins")
        .unwrap();
    assert!(copyroom.floor_iou.unwrap() > 0.85, "{copyroom:?}");
    // `a3` is the thesis's A3 (0.453 on these frames), not the forward-view model.
    let thesis_a3 = realeval::summarise(Method::A3, &rows);
    assert!(thesis_a3.mean_floor_iou < 0.6, "{thesis_a3:?}");
}
