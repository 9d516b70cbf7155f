//! Roll recovery: A3 within ±2° on rolled forward views, LZ within ±3° on tilted
//! down-facing views, and the flip decision for both pitch signs.

mod support;
use detector::lz;
use detector::synth::{CameraPose, Scene};
use detector::{scenes, Attitude, Method, Verdict};
use support::*;

#[test]
fn a3_recovers_camera_roll() {
    let mut det = detector(Method::A3);
    for roll in [-20.0, -13.0, 0.0, 7.0, 10.0, 20.0] {
        let scene = scenes::forward_room(roll);
        let f = render(&scene, 2);
        let r = detect(&mut det, &scene, &f);
        // A camera rolled by φ shows its iso-depth lines at −φ.
        assert!(
            (r.roll_deg + roll).abs() <= 2.0,
            "roll {roll}: found {}",
            r.roll_deg
        );
        assert!(!r.flipped);
    }
}

/// The angle between two row directions, modulo 180°.
fn line_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(180.0);
    d.min(180.0 - d)
}

#[test]
fn lz_recovers_the_tilt_direction_and_flips_right() {
    let mut det = detector(Method::Lz);
    let k = detector::Intrinsics::kinect_640x480();
    for (roll, pitch) in [
        (0.0, 10.0),
        (0.0, -10.0),
        (12.0, 0.0),
        (-12.0, 0.0),
        (8.0, 9.0),
        (-10.0, -10.0),
        (15.0, -6.0),
    ] {
        let att = Attitude::from_degrees(roll, pitch);
        let scene = scenes::NamedScene {
            name: "tilted",
            scene: Scene::new(CameraPose::down_facing(2.0, att.roll_rad, att.pitch_rad)),
            attitude: att,
            has_obstacle: false,
        };
        let f = render(&scene, 8);
        let r = detect(&mut det, &scene, &f);
        let truth = lz::attitude_map(&att, &k, 640, 480);
        let want = truth.theta().to_degrees();
        assert!(
            line_diff(r.roll_deg, want) <= 3.0,
            "({roll}, {pitch}): found {} want {want}",
            r.roll_deg
        );
        // Flip right: after rotation and flip, rows must run toward the near side, i.e. the
        // row direction s·(−sin θ, cos θ) points along the true direction of falling depth.
        let s = if r.flipped { -1.0 } else { 1.0 };
        let th = r.roll_deg.to_radians();
        let (ts, tflip) = (truth.theta(), if truth.flipped() { -1.0 } else { 1.0 });
        let dot = s * tflip * ((-th.sin()) * (-ts.sin()) + th.cos() * ts.cos());
        assert!(
            dot > 0.9,
            "({roll}, {pitch}): flipped {} roll {}",
            r.flipped,
            r.roll_deg
        );
        assert_eq!(r.verdict, Verdict::Safe);
    }
}

#[test]
fn attitude_aided_flip_follows_pitch_sign() {
    let k = detector::Intrinsics::kinect_640x480();
    assert!(!lz::attitude_map(&Attitude::from_degrees(0.0, 5.0), &k, 640, 480).flipped());
    assert!(lz::attitude_map(&Attitude::from_degrees(0.0, -5.0), &k, 640, 480).flipped());
}
