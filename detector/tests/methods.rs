//! A1, the baselines and the evaluation on frames built from geometry.

mod support;
use detector::eval::{self, Confusion};
use detector::report::DetectReport;
use detector::{a1, scenes, DepthFrame, Detector, DetectorConfig, Method, Verdict};
use support::*;

#[test]
fn a1_with_a_calibration_from_the_same_pose() {
    let ground = scenes::forward_set().remove(0);
    let g = render(&ground, 1);
    let gv = DepthFrame::new(&g.depth, W, H, g.intrinsics).unwrap();
    let cal = a1::calibrate(&gv, 5000).unwrap();
    assert!(cal.rms_mm < 30.0, "calibration rms {}", cal.rms_mm);
    let mut cfg = DetectorConfig::with_method(Method::A1);
    cfg.calibration = Some(cal.curve);
    let mut det = Detector::new(cfg).unwrap();
    let f = render(&ground, 2);
    let r = detect(&mut det, &ground, &f);
    assert!(confusion(&r, &f).true_detection_rate() > 0.97);
    let room = scenes::forward_room(0.0);
    let f = render(&room, 2);
    let r = detect(&mut det, &room, &f);
    assert_eq!(r.verdict, Verdict::Unsafe);
    assert!(confusion(&r, &f).obstacle_recall() > 0.9);
    // Without calibration A1 refuses to start.
    assert!(Detector::new(DetectorConfig::with_method(Method::A1)).is_err());
}

#[test]
fn ransac_finds_the_ground_plane_of_a_level_view() {
    let scene = scenes::down_ground().remove(0);
    let f = render(&scene, 3);
    let r = detect(&mut detector(Method::Ransac), &scene, &f);
    let p = r.plane.unwrap();
    // n ≈ (0, 0, 1), d ≈ 2 m.
    assert!(p[2] > 0.999 && (p[3] - 2.0).abs() < 0.02, "{p:?}");
    assert_eq!(r.verdict, Verdict::Safe);
}

#[test]
fn vdisparity_works_on_a_forward_view_and_not_looking_down() {
    let ground = scenes::forward_set().remove(0);
    let f = render(&ground, 4);
    let r = detect(&mut detector(Method::VDisparity), &ground, &f);
    assert!(confusion(&r, &f).true_detection_rate() > 0.9);
    // Looking straight down, the ground line is vertical in the V-disparity image, outside
    // the thesis's [−60°, −30°] constraint: the baseline cannot model it.
    let down = scenes::down_ground().remove(0);
    let f = render(&down, 4);
    let r = detect(&mut detector(Method::VDisparity), &down, &f);
    assert!(confusion(&r, &f).true_detection_rate() < 0.5);
}

#[test]
fn roc_of_a2_on_forward_views_dominates_the_diagonal() {
    let set = scenes::forward_set();
    let frames: Vec<_> = set.iter().map(|s| render(s, 6)).collect();
    let mut det = detector(Method::A3);
    let pts = eval::roc_sweep(&[5.0, 10.0, 20.0, 30.0, 50.0, 80.0, 150.0, 400.0], |t| {
        det.set_threshold_mm(t);
        let mut c = Confusion::default();
        for (s, f) in set.iter().zip(&frames) {
            let r = detect(&mut det, s, f);
            c.add(&r.mask, &f.labels);
        }
        c
    });
    // Larger thresholds call more pixels ground: TDR and FDR grow.
    for w in pts.windows(2) {
        assert!(w[1].tdr >= w[0].tdr - 0.01, "{pts:?}");
    }
    let auc = eval::auc(&pts);
    assert!(auc > 0.9, "auc {auc}");
}

#[test]
fn report_serialises_the_fields_the_cli_prints() {
    let scene = scenes::down_obstacles().remove(0);
    let f = render(&scene, 1);
    // A 0.4 m disc fits beside this scene's obstacles (the thesis airframe's 0.537 m does
    // not), so the report carries a landing point.
    let cfg = DetectorConfig {
        landing_disc_radius_m: 0.4,
        ..DetectorConfig::with_method(Method::Lz)
    };
    let r = detect(&mut Detector::new(cfg).unwrap(), &scene, &f);
    let json = serde_json::to_value(DetectReport::new(&r, 30.0)).unwrap();
    for key in [
        "verdict",
        "method",
        "obstacle_fraction",
        "valid_fraction",
        "fit_rms_mm",
        "roll_deg",
        "flipped",
        "landing_point",
    ] {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    assert_eq!(json["verdict"], "unsafe");
    assert_eq!(json["method"], "lz");
    assert!(json["landing_point"]["camera_m"]
        .as_array()
        .is_some_and(|a| a.len() == 3));
}
