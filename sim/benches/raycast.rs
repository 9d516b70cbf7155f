//! The CPU ray caster against the number of obstacles: one cast through the hierarchy and the
//! file-order scan it replaces, and a whole 640×480 ideal render, culled and brute force.
//!
//! `cargo bench -p sim --bench raycast`. The obstacles are [`scattered_obstacles`] over a
//! 40 m square (about 0.6 per square metre at 1 000); the rays are a camera's, 2 m above the
//! centre, looking down.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use glam::{DQuat, DVec3};
use sim::kinect::cpu::CpuRenderer;
use sim::kinect::raycast::RayScene;
use sim::kinect::render::RenderOutput;
use sim::kinect::{CameraPose, KinectConfig};
use sim::scene::{scattered_obstacles, Scene};

fn scene(n: usize) -> Scene {
    Scene {
        obstacles: scattered_obstacles(n, 17, [0.0, 0.0], 0.0, 20.0),
        ..Scene::default()
    }
}

fn pose(cfg: &KinectConfig) -> CameraPose {
    CameraPose::from_vehicle(
        &cfg.mount,
        DVec3::new(0.3, -0.2, 2.0),
        DQuat::from_rotation_x(0.05),
    )
}

fn cast(c: &mut Criterion) {
    let cfg = KinectConfig::default();
    let k = cfg.intrinsics();
    let p = pose(&cfg);
    let rot = p.rotation();
    // Every 10th pixel of every 10th row.
    let rays: Vec<DVec3> = (0..cfg.height)
        .step_by(10)
        .flat_map(|v| (0..cfg.width).step_by(10).map(move |u| (u, v)))
        .map(|(u, v)| rot * k.ray(u as f64, v as f64))
        .collect();
    let mut g = c.benchmark_group("raycast_3072_rays");
    for n in [1, 10, 100, 1000, 10_000] {
        let rs = RayScene::new(&scene(n));
        g.bench_with_input(BenchmarkId::new("bvh", n), &rs, |b, rs| {
            b.iter(|| {
                rays.iter()
                    .filter(|&&d| rs.cast(p.position_m, d).is_some())
                    .count()
            })
        });
        g.bench_with_input(BenchmarkId::new("linear", n), &rs, |b, rs| {
            b.iter(|| {
                rays.iter()
                    .filter(|&&d| {
                        let ground = rs.ground().cast(p.position_m, d);
                        let t = ground.map_or(sim::kinect::ray::FAR_M, |h| h.t);
                        rs.cast_obstacles_linear(p.position_m, d, t)
                            .or(ground)
                            .is_some()
                    })
                    .count()
            })
        });
    }
    g.finish();
}

fn render(c: &mut Criterion) {
    let cfg = KinectConfig::default();
    let k = cfg.intrinsics();
    let p = pose(&cfg);
    let mut out = RenderOutput::default();
    out.resize(cfg.width, cfg.height, false);
    let mut g = c.benchmark_group("cpu_render_640x480_ideal");
    g.sample_size(10);
    for n in [1, 100, 1000, 10_000] {
        let r = CpuRenderer::new(&scene(n));
        g.bench_with_input(BenchmarkId::new("culled", n), &r, |b, r| {
            b.iter(|| r.render(&p, &k, None, &mut out))
        });
        if n <= 1000 {
            g.bench_with_input(BenchmarkId::new("brute_force", n), &r, |b, r| {
                b.iter(|| r.render_reference(&p, &k, None, &mut out))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, cast, render);
criterion_main!(benches);
