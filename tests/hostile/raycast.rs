//! Hostile raycast probes: a scene of 1 000 obstacles on the CPU renderer (what a first run
//! without Vulkan uses) renders in bounded time, and its frames are the brute-force caster's.

use std::sync::mpsc;
use std::time::{Duration, Instant};

use glam::{DQuat, DVec3};
use sim::kinect::cpu::CpuRenderer;
use sim::kinect::render::RenderOutput;
use sim::kinect::{CameraPose, Kinect, KinectConfig, RendererChoice};
use sim::scene::{object_id, scattered_obstacles, Scene};

/// 1 000 small obstacles over a 20 m square: about 2.5 a square metre, dozens in view.
fn thousand() -> Scene {
    let scene = Scene {
        obstacles: scattered_obstacles(1000, 5, [0.0, 0.0], 0.0, 10.0),
        ..Scene::default()
    };
    scene.validate().expect("scattered scene is valid");
    scene
}

/// Runs `work` on its own thread and fails (rather than hangs) if it takes over `limit`.
fn within<T: Send + 'static>(limit: Duration, work: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(work());
    });
    match rx.recv_timeout(limit) {
        Ok(v) => v,
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("not done within {limit:?}"),
        Err(mpsc::RecvTimeoutError::Disconnected) => panic!("the work failed (see above)"),
    }
}

#[test]
fn ten_frames_over_a_thousand_obstacles_on_the_cpu_renderer_finish() {
    let (elapsed, obstacle_px) = within(Duration::from_secs(60), || {
        let mut k = Kinect::new(
            &thousand(),
            &KinectConfig::default(),
            RendererChoice::Cpu,
            1,
        )
        .expect("cpu renderer");
        let start = Instant::now();
        let mut obstacle_px = 0;
        for i in 0..10 {
            let t = i as f64 / 30.0;
            let pos = DVec3::new(-2.0 + 0.4 * i as f64, 0.3 * i as f64, 2.0);
            let q = DQuat::from_rotation_x(0.1 * (i as f64).sin());
            let (_, labels) = k.capture_now(pos, q, t);
            obstacle_px += labels
                .iter()
                .filter(|&&id| object_id::obstacle_index(id).is_some())
                .count();
        }
        (start.elapsed(), obstacle_px)
    });
    eprintln!("10 CPU frames over 1000 obstacles: {elapsed:?}, {obstacle_px} obstacle pixels");
    assert!(
        obstacle_px > 10 * 5_000,
        "obstacles should be in view: {obstacle_px} px in 10 frames"
    );
}

#[test]
fn a_frame_over_a_thousand_obstacles_matches_the_brute_force_caster() {
    within(Duration::from_secs(120), || {
        let cfg = KinectConfig::default();
        let k = cfg.intrinsics();
        let r = CpuRenderer::new(&thousand());
        for (pos, q) in [
            (DVec3::new(0.0, 0.0, 2.0), DQuat::IDENTITY),
            (
                DVec3::new(1.5, -2.0, 1.2),
                DQuat::from_euler(glam::EulerRot::ZYX, 0.7, 0.4, -0.3),
            ),
        ] {
            let pose = CameraPose::from_vehicle(&cfg.mount, pos, q);
            let mut fast = RenderOutput::default();
            let mut slow = RenderOutput::default();
            fast.resize(cfg.width, cfg.height, true);
            slow.resize(cfg.width, cfg.height, true);
            r.render(&pose, &k, Some(cfg.baseline_m), &mut fast);
            r.render_reference(&pose, &k, Some(cfg.baseline_m), &mut slow);
            let seen = slow
                .id
                .iter()
                .filter(|&&id| object_id::obstacle_index(id).is_some())
                .count();
            assert!(seen > 5_000, "obstacles in view at {pos}: {seen} px");
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
            assert!(fast.id == slow.id, "ids differ at {pos}");
            assert!(bits(&fast.z_m) == bits(&slow.z_m), "depths differ at {pos}");
            assert!(
                bits(&fast.cos_incidence) == bits(&slow.cos_incidence),
                "incidence differs at {pos}"
            );
            assert!(
                bits(&fast.projector_z_m) == bits(&slow.projector_z_m),
                "projector depths differ at {pos}"
            );
        }
    });
}
