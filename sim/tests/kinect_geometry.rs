//! Geometry of both renderers against closed-form answers.

mod kinect_common;

use glam::{DMat3, DVec3};
use kinect_common::*;
use sim::kinect::{CameraPose, Kinect, KinectConfig, RendererChoice};
use sim::scene::{object_id, Scene};

/// Depth of the level ground z = 0 at every pixel: the plane in the camera frame is
/// n_c·p = h_c with n_c = Rᵀ·ẑ and h_c = −c_z, so z(u, v) = h_c / (n_c·ray(u, v)).
fn analytic_ground(cfg: &KinectConfig, pose: &CameraPose) -> Vec<Option<f64>> {
    let k = cfg.intrinsics();
    let r: DMat3 = pose.rotation();
    let n_c = r.transpose() * DVec3::Z;
    let h_c = -pose.position_m.z;
    let mut out = Vec::new();
    for v in 0..cfg.height {
        for u in 0..cfg.width {
            let den = n_c.dot(k.ray(u as f64, v as f64));
            let z = h_c / den;
            out.push((den < 0.0 && z > 0.05 && z < 65.0).then_some(z));
        }
    }
    out
}

fn check_flat_ground(choice: RendererChoice) {
    let scene = Scene::default();
    let cfg = KinectConfig::ideal();
    let mut k = Kinect::new(&scene, &cfg, choice, 1).expect("renderer");
    for (h, roll, pitch, yaw) in [
        (1.5, 0.0, 0.0, 0.0),
        (2.0, 0.0, 15.0, 0.0),
        (3.0, -12.0, 0.0, 30.0),
        (2.5, 10.0, -20.0, 200.0),
    ] {
        let pos = DVec3::new(0.7, -1.2, h);
        let q = att(roll, pitch, yaw);
        let pose = CameraPose::from_vehicle(&cfg.mount, pos, q);
        let expect = analytic_ground(&cfg, &pose);
        let (depth, ids) = shot(&mut k, pos, q);
        let mut checked = 0;
        for (i, e) in expect.iter().enumerate() {
            if let Some(z) = e {
                if *z > 60.0 {
                    continue; // near the horizon: beyond the renderers' far plane
                }
                let mm = z * 1000.0;
                assert!(
                    (depth[i] as f64 - mm).abs() <= 1.0,
                    "{choice:?} h {h} rpy ({roll},{pitch},{yaw}) pixel {i}: {} vs {mm:.2}",
                    depth[i]
                );
                assert_eq!(ids[i], object_id::GROUND);
                checked += 1;
            }
        }
        assert!(checked > 250_000, "{checked}");
    }
}

#[test]
fn flat_ground_cpu_matches_analytic_depth_within_1mm() {
    check_flat_ground(RendererChoice::Cpu);
}

#[test]
fn flat_ground_gpu_matches_analytic_depth_within_1mm() {
    // Fails (rather than skipping) without an adapter: CI installs lavapipe.
    let _ = gpu(&Scene::default(), &KinectConfig::ideal(), 1);
    check_flat_ground(RendererChoice::Gpu);
}

#[test]
fn nose_down_pitch_brings_the_image_top_closer() {
    // Image top points at the nose; pitching nose down tilts the view backward, so the
    // forward (top) part of the image looks more steeply down and is nearer.
    let cfg = KinectConfig::ideal();
    let mut k = cpu(&Scene::default(), &cfg, 1);
    let (d, _) = shot(&mut k, DVec3::new(0.0, 0.0, 2.0), att(0.0, 20.0, 0.0));
    let w = cfg.width as usize;
    let top = d[10 * w + w / 2];
    let bottom = d[(cfg.height as usize - 10) * w + w / 2];
    assert!(top < bottom, "top {top} bottom {bottom}");
}

fn check_box_edges(choice: RendererChoice) {
    // Camera straight down at 2.0 m; box top at 0.8 m → 1.2 m depth. Default mount: image
    // u grows toward world −y, v toward world −x.
    let (sx, sy, hb) = (0.6, 0.4, 0.8);
    let (x0, y0) = (0.1, -0.05);
    let mut scene = Scene::default();
    scene
        .obstacles
        .push(boxed([x0, y0, 0.5 * hb], [sx, sy, hb], [0.0; 3]));
    let cfg = KinectConfig::ideal();
    let mut k = Kinect::new(&scene, &cfg, choice, 1).expect("renderer");
    let cam_z = 2.0;
    let (depth, ids) = shot(
        &mut k,
        DVec3::new(0.0, 0.0, cam_z + 0.05),
        att(0.0, 0.0, 0.0),
    );
    let kk = cfg.intrinsics();
    let d = cam_z - hb;
    // Pixel coordinates of the box top's edges.
    let u_lo = kk.cx - kk.fx * (y0 + 0.5 * sy) / d;
    let u_hi = kk.cx - kk.fx * (y0 - 0.5 * sy) / d;
    let v_lo = kk.cy - kk.fy * (x0 + 0.5 * sx) / d;
    let v_hi = kk.cy - kk.fy * (x0 - 0.5 * sx) / d;
    let w = cfg.width as usize;
    let mut inside = 0;
    for v in 0..cfg.height as usize {
        for u in 0..w {
            let (uf, vf) = (u as f64, v as f64);
            let deep_in = uf > u_lo + 1.0 && uf < u_hi - 1.0 && vf > v_lo + 1.0 && vf < v_hi - 1.0;
            let far_out = uf < u_lo - 1.0 || uf > u_hi + 1.0 || vf < v_lo - 1.0 || vf > v_hi + 1.0;
            let i = v * w + u;
            if deep_in {
                assert_eq!(ids[i], object_id::obstacle(0), "{choice:?} ({u},{v})");
                assert!((depth[i] as f64 - d * 1000.0).abs() <= 1.0, "{}", depth[i]);
                inside += 1;
            } else if far_out {
                assert_eq!(ids[i], object_id::GROUND, "{choice:?} ({u},{v})");
            }
        }
    }
    let expected = (u_hi - u_lo - 2.0) * (v_hi - v_lo - 2.0);
    assert!(
        (inside as f64 - expected).abs() < 0.02 * expected + 2.0 * (u_hi - u_lo + v_hi - v_lo),
        "inside {inside} expected {expected}"
    );
}

#[test]
fn box_lands_on_the_right_pixels_cpu() {
    check_box_edges(RendererChoice::Cpu);
}

#[test]
fn box_lands_on_the_right_pixels_gpu() {
    let _ = gpu(&Scene::default(), &KinectConfig::ideal(), 1);
    check_box_edges(RendererChoice::Gpu);
}

#[test]
fn gpu_and_cpu_agree_on_a_cluttered_scene() {
    let scene = cluttered();
    let cfg = KinectConfig::ideal();
    let mut g = gpu(&scene, &cfg, 1);
    let mut c = cpu(&scene, &cfg, 1);
    for (pos, q) in [
        (DVec3::new(0.0, 0.0, 2.2), att(0.0, 0.0, 0.0)),
        (DVec3::new(0.3, -0.2, 1.8), att(8.0, -12.0, 40.0)),
        (DVec3::new(-0.4, 0.5, 3.0), att(-15.0, 10.0, 160.0)),
    ] {
        let on_gpu = shot(&mut g, pos, q);
        let on_cpu = shot(&mut c, pos, q);
        let obstacle_px = on_cpu
            .1
            .iter()
            .filter(|&&id| object_id::obstacle_index(id).is_some())
            .count();
        assert!(
            obstacle_px > 5_000,
            "scene should be cluttered: {obstacle_px}"
        );
        let a = Agreement::of(&on_gpu, &on_cpu);
        assert!(a.valid_in_both > a.pixels * 9 / 10);
        a.assert_at_least(0.99);
    }
}

#[test]
fn pit_reads_deeper_and_as_drop_off() {
    let scene = cluttered();
    let cfg = KinectConfig::ideal();
    let mut c = cpu(&scene, &cfg, 1);
    // Straight above the pit centre (−0.9, 0.9), floor at −0.4.
    let (d, ids) = shot(&mut c, DVec3::new(-0.9, 0.9, 2.05), att(0.0, 0.0, 0.0));
    let i = (cfg.height as usize / 2) * cfg.width as usize + cfg.width as usize / 2;
    assert_eq!(ids[i], object_id::DROP_OFF);
    assert_eq!(d[i], 2400);
}

#[test]
fn gpu_and_cpu_agree_on_sloped_ground_with_obstacles() {
    let mut scene = cluttered();
    scene.pits.clear();
    scene.ground.slope_deg = 12.0;
    scene.ground.slope_direction_deg = 35.0;
    let cfg = KinectConfig::ideal();
    let pos = DVec3::new(0.2, -0.1, 2.4);
    let q = att(5.0, 8.0, -20.0);
    let a = Agreement::of(
        &shot(&mut gpu(&scene, &cfg, 1), pos, q),
        &shot(&mut cpu(&scene, &cfg, 1), pos, q),
    );
    a.assert_at_least(0.99);
}

#[test]
fn kinect_can_move_between_threads() {
    fn assert_send<T: Send>() {}
    assert_send::<Kinect>();
}

/// The GPU rasterises only obstacles and takes the ground and pits from the shared row caster:
/// where an obstacle sinks into the ground or stands inside a pit, the nearer surface must
/// still win, exactly as the ray caster decides it.
#[test]
fn obstacles_in_pits_and_sunk_into_the_ground_match_on_both_renderers() {
    let mut scene = Scene::default();
    // Half below the ground: only its upper half may show.
    scene
        .obstacles
        .push(boxed([0.5, 0.0, 0.0], [0.4, 0.4, 0.4], [0.0, 0.0, 30.0]));
    // Standing on the floor of a 0.5 m pit, its top 0.25 m below the ground.
    scene.pits.push(sim::scene::Pit {
        name: None,
        center_m: [-0.4, 0.0],
        size_m: [0.6, 0.6],
        depth_m: 0.5,
        yaw_deg: 0.0,
    });
    scene.obstacles.push(boxed(
        [-0.4, 0.0, -0.375],
        [0.2, 0.2, 0.25],
        [0.0, 0.0, 0.0],
    ));
    let cfg = KinectConfig::ideal();
    let mut g = gpu(&scene, &cfg, 1);
    let mut c = cpu(&scene, &cfg, 1);
    let centre = (cfg.height as usize / 2) * cfg.width as usize + cfg.width as usize / 2;
    for k in [&mut g, &mut c] {
        // Straight above the box in the pit: its top, 2 m + 0.25 m below the camera.
        let (d, ids) = shot(k, DVec3::new(-0.4, 0.0, 2.05), att(0.0, 0.0, 0.0));
        assert_eq!(object_id::obstacle_index(ids[centre]), Some(1));
        assert_eq!(d[centre], 2250);
        // Straight above the sunk box: its top at 0.2 m.
        let (d, ids) = shot(k, DVec3::new(0.5, 0.0, 2.05), att(0.0, 0.0, 0.0));
        assert_eq!(object_id::obstacle_index(ids[centre]), Some(0));
        assert_eq!(d[centre], 1800);
    }
    for (pos, q) in [
        (DVec3::new(0.1, 0.0, 1.6), att(0.0, 0.0, 0.0)),
        (DVec3::new(0.1, 0.2, 1.2), att(12.0, -20.0, 70.0)),
        (DVec3::new(0.1, -0.1, 2.4), att(-25.0, 15.0, 200.0)),
    ] {
        let on_gpu = shot(&mut g, pos, q);
        let on_cpu = shot(&mut c, pos, q);
        // The renderers share the ground to the bit, so they may only differ on obstacle
        // silhouettes: a tighter bound than the cluttered scene's. A merge that let the buried
        // half of the sunk box through the ground breaks it (≈ 0.6 % of pixels at the slant
        // views).
        let a = Agreement::of(&on_gpu, &on_cpu);
        assert!(a.valid_in_both > a.pixels * 9 / 10);
        a.assert_at_least(0.999);
        let sunk = on_cpu
            .1
            .iter()
            .filter(|&&id| object_id::obstacle_index(id) == Some(0))
            .count();
        assert!(sunk > 1_000, "sunk box in view: {sunk} px");
    }
}
