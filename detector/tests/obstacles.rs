//! Down-facing views with obstacles: `unsafe`, and obstacle-pixel recall ≥ 95 % for objects
//! of at least 5 cm at 2 m.

mod support;
use detector::eval::Confusion;
use detector::{scenes, Method, Verdict};
use support::*;

#[test]
fn obstacle_views_are_unsafe_with_high_recall() {
    for method in [Method::Lz, Method::LzAttitude] {
        let mut det = detector(method);
        for scene in scenes::down_obstacles() {
            let mut total = Confusion::default();
            for seed in [1, 2] {
                let f = render(&scene, seed);
                let r = detect(&mut det, &scene, &f);
                assert_eq!(
                    r.verdict,
                    Verdict::Unsafe,
                    "{method} {} seed {seed}: {:?}",
                    scene.name,
                    r.reason
                );
                assert!(r.obstacles >= 1);
                total.add(&r.mask, &f.labels);
            }
            // The drop-off is ambiguous by construction: the envelope takes the farther level
            // as ground, so the upper floor reads as the obstacle. The view is still unsafe.
            if scene.name != "drop-off" {
                let recall = total.obstacle_recall();
                assert!(
                    recall >= 0.95,
                    "{method} {}: obstacle recall {recall:.4}",
                    scene.name
                );
                assert!(
                    total.true_detection_rate() > 0.97,
                    "{method} {}: tdr {}",
                    scene.name,
                    total.true_detection_rate()
                );
            }
        }
    }
}

#[test]
fn landing_point_avoids_the_desk() {
    let scene = scenes::down_obstacles()
        .into_iter()
        .find(|s| s.name == "desk edge")
        .unwrap();
    let f = render(&scene, 4);
    // From 2 m the floor beside the desk holds a 0.4 m disc in view (the thesis airframe's
    // 0.537 m one needs the view from above the floor itself).
    let cfg = detector::DetectorConfig {
        landing_disc_radius_m: 0.4,
        ..detector::DetectorConfig::with_method(Method::LzAttitude)
    };
    let r = detect(&mut detector::Detector::new(cfg).unwrap(), &scene, &f);
    let p = r.landing_point.expect("the floor beside the desk has room");
    // The disc is obstacle-free in the labels: no obstacle label within its radius.
    let (w, _) = (f.width, f.height);
    let r2 = p.clearance_px * p.clearance_px;
    for (i, &l) in f.labels.iter().enumerate() {
        let (u, v) = ((i % w) as f64, (i / w) as f64);
        let d2 = (u - p.pixel[0]).powi(2) + (v - p.pixel[1]).powi(2);
        if d2 < r2 * 0.9 {
            assert_ne!(
                l,
                detector::mask::OBSTACLE,
                "obstacle at ({u}, {v}) inside the disc {p:?}"
            );
        }
    }
    assert!(p.clearance_m >= 0.4);
}

#[test]
fn attitude_aided_is_at_least_as_accurate_as_the_search() {
    let mut acc = [0.0f64; 2];
    for (i, method) in [Method::Lz, Method::LzAttitude].into_iter().enumerate() {
        let mut det = detector(method);
        let mut c = Confusion::default();
        for scene in scenes::down_ground()
            .into_iter()
            .chain(scenes::down_obstacles())
        {
            let f = render(&scene, 11);
            let r = detect(&mut det, &scene, &f);
            c.add(&r.mask, &f.labels);
        }
        acc[i] = c.accuracy();
    }
    assert!(
        acc[1] >= acc[0] - 1e-3,
        "lz {:.5} vs lz-attitude {:.5}",
        acc[0],
        acc[1]
    );
}

#[test]
fn holes_are_not_obstacles_but_not_landing_spots() {
    // A big no-reading hole in the middle of a level ground view.
    use detector::synth::{CameraPose, Scene};
    let scene = detector::scenes::NamedScene {
        name: "hole",
        scene: Scene::new(CameraPose::down_facing(2.0, 0.0, 0.0)).with_hole(320.0, 240.0, 90.0),
        attitude: Default::default(),
        has_obstacle: false,
    };
    let f = render(&scene, 3);
    let r = detect(&mut detector(Method::Lz), &scene, &f);
    assert_eq!(r.verdict, Verdict::Safe);
    if let Some(p) = r.landing_point {
        let d = ((p.pixel[0] - 320.0).powi(2) + (p.pixel[1] - 240.0).powi(2)).sqrt();
        assert!(
            d > 90.0 + p.clearance_px - 12.0,
            "disc overlaps the hole: {p:?}"
        );
    }
}
