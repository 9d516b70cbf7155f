//! Per-frame cost of the Kinect at 640×480: render + readback + full error model.
//!
//! `cargo bench -p sim --bench kinect`. Groups: the error model alone, the GPU path (wgpu;
//! lavapipe on a machine without a GPU) and the CPU ray caster, each with the full error
//! model (epipolar shadows: one view rendered) and ideal. The scene is heavier than the one
//! `landsim bench` times: a sun patch, a specular ramp, a pit and curved obstacles in view.

use criterion::{criterion_group, criterion_main, Criterion};
use glam::{DQuat, DVec3};
use sim::kinect::error_model::{ErrorApplier, ErrorContext};
use sim::kinect::{CameraPose, Kinect, KinectConfig, RendererChoice};
use sim::scene::{Material, Obstacle, Pit, Scene, Shape, SunPatch};

fn scene() -> Scene {
    let mut s = Scene::default();
    let mk = |shape| Obstacle {
        name: None,
        material: Material::Diffuse,
        shape,
    };
    s.obstacles.push(mk(Shape::Box {
        center_m: [0.5, 0.3, 0.3],
        size_m: [0.5, 0.4, 0.6],
        rpy_deg: [0.0, 0.0, 20.0],
    }));
    s.obstacles.push(mk(Shape::Cylinder {
        center_m: [-0.5, 0.4, 0.4],
        radius_m: 0.2,
        length_m: 0.8,
        rpy_deg: [0.0; 3],
    }));
    s.obstacles.push(mk(Shape::Cone {
        center_m: [0.3, -0.6, 0.35],
        radius_m: 0.3,
        height_m: 0.7,
        rpy_deg: [0.0; 3],
    }));
    s.obstacles.push(Obstacle {
        name: None,
        material: Material::Specular,
        shape: Shape::Ramp {
            center_m: [-0.6, -0.5, 0.2],
            size_m: [0.8, 0.5, 0.4],
            rpy_deg: [0.0, 0.0, -30.0],
        },
    });
    s.pits.push(Pit {
        name: None,
        center_m: [-0.9, 0.9],
        size_m: [0.6, 0.5],
        depth_m: 0.4,
        yaw_deg: 10.0,
    });
    s.sun_patches.push(SunPatch {
        center_m: [1.0, -1.0],
        size_m: [1.0, 1.0],
        irradiance_w_m2: 300.0,
        yaw_deg: 0.0,
    });
    s
}

fn bench_one(c: &mut Criterion, name: &str, choice: RendererChoice, cfg: &KinectConfig) {
    let s = scene();
    let mut k = match Kinect::new(&s, cfg, choice, 1) {
        Ok(k) => k,
        Err(e) => {
            eprintln!("{name}: skipped ({e})");
            return;
        }
    };
    eprintln!("{name}: {}", k.renderer_name());
    let mut i = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            i += 1;
            let t = i as f64 / 30.0;
            let x = 0.001 * (i % 100) as f64;
            let (f, _) = k.capture_now(DVec3::new(x, 0.0, 2.0), DQuat::from_rotation_x(0.05), t);
            std::hint::black_box(f.depth_mm[0]);
        })
    });
}

fn bench_error_model(c: &mut Criterion) {
    let s = scene();
    let cfg = KinectConfig::default();
    let mut k = match Kinect::new(&s, &cfg, RendererChoice::Cpu, 1) {
        Ok(k) => k,
        Err(e) => {
            eprintln!("error model: skipped ({e})");
            return;
        }
    };
    let pos = DVec3::new(0.0, 0.0, 2.0);
    let q = DQuat::from_rotation_x(0.05);
    k.capture_now(pos, q, 0.0);
    let render = k.last_render().clone();
    let applier = ErrorApplier::new(&cfg.errors, &s, 1);
    let mut ctx = ErrorContext {
        intrinsics: cfg.intrinsics(),
        pose: CameraPose::from_vehicle(&cfg.mount, pos, q),
        baseline_m: cfg.baseline_m,
        frame_index: 0,
    };
    let mut scratch = sim::kinect::error_model::FrameScratch::default();
    let mut out = vec![0u16; render.z_m.len()];
    c.bench_function("kinect_error_model_only_640x480", |b| {
        b.iter(|| {
            ctx.frame_index += 1;
            applier.apply(&render, &ctx, &mut scratch, &mut out);
            std::hint::black_box(out[0]);
        })
    });
}

fn kinect(c: &mut Criterion) {
    bench_error_model(c);
    let full = KinectConfig::default();
    let ideal = KinectConfig::ideal();
    bench_one(c, "kinect_gpu_full_640x480", RendererChoice::Gpu, &full);
    bench_one(c, "kinect_gpu_ideal_640x480", RendererChoice::Gpu, &ideal);
    bench_one(c, "kinect_cpu_full_640x480", RendererChoice::Cpu, &full);
    bench_one(c, "kinect_cpu_ideal_640x480", RendererChoice::Cpu, &ideal);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = kinect
}
criterion_main!(benches);
