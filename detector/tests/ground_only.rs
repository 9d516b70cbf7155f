//! Ground-only down-facing frames at roll/pitch up to ±15°: `safe`, ≥ 99 % of valid pixels
//! ground, for the landing-zone methods, over several noise seeds.

mod support;
use detector::mask::GROUND;
use detector::{scenes, Method, Verdict};
use support::*;

#[test]
fn ground_only_views_are_safe_and_ground() {
    for method in [Method::Lz, Method::LzAttitude] {
        let mut det = detector(method);
        for scene in scenes::down_ground() {
            for seed in [1, 2] {
                let f = render(&scene, seed);
                let r = detect(&mut det, &scene, &f);
                assert_eq!(
                    r.verdict,
                    Verdict::Safe,
                    "{method} {} seed {seed}: {:?}",
                    scene.name,
                    r.reason
                );
                let valid = f.depth.iter().filter(|&&d| d != 0).count();
                let ground = r
                    .mask
                    .iter()
                    .zip(&f.depth)
                    .filter(|(&m, &d)| d != 0 && m == GROUND)
                    .count();
                let frac = ground as f64 / valid as f64;
                assert!(
                    frac >= 0.99,
                    "{method} {}: {frac:.4} of valid pixels ground",
                    scene.name
                );
                assert!(
                    r.fit_rms_mm.is_some_and(|e| e < 10.0),
                    "{method} {}: rms {:?}",
                    scene.name,
                    r.fit_rms_mm
                );
                assert!(
                    r.landing_point.is_some(),
                    "{method} {}: no landing point",
                    scene.name
                );
            }
        }
    }
}

#[test]
fn a2_handles_pure_nose_up_pitch_without_rotation() {
    // The chapter-3 orientation: depth rising toward the top of the image.
    let scene = scenes::down_ground()
        .into_iter()
        .find(|s| s.name == "pitch +15")
        .unwrap();
    let f = render(&scene, 5);
    let r = detect(&mut detector(Method::A2), &scene, &f);
    assert_eq!(r.verdict, Verdict::Safe, "{:?}", r.reason);
}

#[test]
fn level_view_curve_is_flat_at_the_height() {
    let scene = scenes::down_ground()
        .into_iter()
        .find(|s| s.name == "level")
        .unwrap();
    let f = render(&scene, 9);
    let r = detect(&mut detector(Method::LzAttitude), &scene, &f);
    let c = r.curve.unwrap();
    for row in [0.0, 240.0, 479.0] {
        let z = c.eval(row);
        assert!((z - 2000.0).abs() < 10.0, "row {row}: {z}");
    }
    // Landing point straight below, about 2 m away, in camera metres.
    let p = r.landing_point.unwrap();
    assert!((p.camera_m[2] - 2.0).abs() < 0.02);
    let k = f.intrinsics;
    assert!((p.camera_m[0] - (p.pixel[0] - k.cx) * p.camera_m[2] / k.fx).abs() < 1e-9);
    // The largest disc of a 640×480 view at 2 m is about 240 px = 0.83 m in radius.
    assert!(p.clearance_m > 0.7 && p.clearance_m < 0.9, "{p:?}");
}

#[test]
fn isolated_noise_pixels_do_not_make_a_view_unsafe() {
    // 0.5 % of the pixels replaced by outliers 0.3–1.5 m closer, scattered at random.
    let scene = scenes::down_ground()
        .into_iter()
        .find(|s| s.name == "roll -10 pitch +10")
        .unwrap();
    let mut f = render(&scene, 12);
    let mut s = 0x1234_5678_9abc_def0u64;
    let n = f.depth.len();
    for _ in 0..n / 200 {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        let i = (s % n as u64) as usize;
        if f.depth[i] != 0 {
            f.depth[i] -= 300 + (s >> 40) as u16 % 1200;
        }
    }
    let r = detect(&mut detector(Method::Lz), &scene, &f);
    assert_eq!(r.verdict, Verdict::Safe, "{:?}", r.reason);
    assert!(
        r.obstacle_fraction > 0.004,
        "the outliers are still marked: {}",
        r.obstacle_fraction
    );
    assert_eq!(r.obstacles, 0);
}
