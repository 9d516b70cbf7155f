//! The camera height prior on the geometry-built down-facing frames (ground only, obstacles
//! and views dominated by an elevated surface): obstacle recall and ground kept, with and
//! without the prior, with the attitude-aided method the companion flies.

use detector::eval::Confusion;
use detector::scenes::{down_elevated, down_ground, down_obstacles, NamedScene, DOWN_HEIGHT_M};
use detector::{DepthFrame, Detector, DetectorConfig, Method, Verdict};

fn score(scenes: &[NamedScene], prior: Option<f64>) -> (Confusion, Vec<(&'static str, Verdict)>) {
    let mut det = Detector::new(DetectorConfig::with_method(Method::LzAttitude)).unwrap();
    det.set_camera_height_m(prior);
    let mut c = Confusion::default();
    let mut verdicts = Vec::new();
    for (i, s) in scenes.iter().enumerate() {
        let f = s.scene.render_kinect(640, 480, 11 + i as u64);
        let view = DepthFrame::new(&f.depth, f.width, f.height, f.intrinsics).unwrap();
        let r = det.detect_with_attitude(&view, s.attitude);
        c.add(&r.mask, &f.labels);
        verdicts.push((s.name, r.verdict));
    }
    (c, verdicts)
}

fn all() -> Vec<NamedScene> {
    let mut v = down_ground();
    v.extend(down_obstacles());
    v.extend(down_elevated());
    v
}

#[test]
fn with_the_height_prior_elevated_surfaces_are_obstacles_and_the_floor_stays_ground() {
    let scenes = all();
    let (without, _) = score(&scenes, None);
    // The prior as a flight controller gives it: a few centimetres off.
    let (with, verdicts) = score(&scenes, Some(DOWN_HEIGHT_M + 0.03));
    println!(
        "without the prior: obstacle recall {:.4}, ground kept {:.4}",
        without.obstacle_recall(),
        without.true_detection_rate()
    );
    println!(
        "with the prior:    obstacle recall {:.4}, ground kept {:.4}",
        with.obstacle_recall(),
        with.true_detection_rate()
    );
    assert!(with.obstacle_recall() >= 0.95, "{with:?}");
    assert!(with.true_detection_rate() >= 0.97, "{with:?}");
    // Every elevated view is unsafe with the prior.
    let elevated: Vec<&str> = down_elevated().iter().map(|s| s.name).collect();
    for (name, v) in verdicts {
        if elevated.contains(&name) {
            assert_eq!(v, Verdict::Unsafe, "{name}");
        }
    }
}

#[test]
fn the_prior_changes_nothing_on_views_whose_ground_is_the_floor() {
    let scenes = down_ground();
    let (without, _) = score(&scenes, None);
    let (with, _) = score(&scenes, Some(DOWN_HEIGHT_M));
    assert_eq!(without, with);
}

#[test]
fn a_prior_that_is_not_finite_and_positive_is_no_prior() {
    let mut det = Detector::new(DetectorConfig::default()).unwrap();
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        det.set_camera_height_m(Some(h));
        assert_eq!(det.camera_height_m(), None);
    }
}
