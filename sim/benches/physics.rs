//! Physics-only speed: plant steps per second for the quad in a scene of 21 boxes:
//! - `hover_air`: open-loop hover at 20 m (the free-flight path);
//! - `hover_air_rapier_forced`: the same with rapier stepping every step (the cost without
//!   the free-flight path);
//! - `hover_near_ground`: flying with the gear 0.2 m above the ground (rapier, awake);
//! - `rest_on_ground_disarmed` / `rest_on_ground_idle`: resting with the motors off / at the
//!   armed idle (10 % actuator); the body sleeps.
//!
//! One iteration = 1200 steps = one simulated second; criterion's throughput is steps/s.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use sim::plant::{Plant, PlantConfig};
use sim::scene::{Material, Obstacle, Scene, Shape};

fn scene() -> Scene {
    Scene {
        obstacles: (0..21)
            .map(|i| Obstacle {
                name: None,
                material: Material::Diffuse,
                shape: Shape::Box {
                    center_m: [3.0 + (i % 7) as f64 * 1.5, -3.0 + (i / 7) as f64 * 3.0, 0.4],
                    size_m: [0.6, 0.6, 0.8],
                    rpy_deg: [0.0, 0.0, 7.0 * i as f64],
                },
            })
            .collect(),
        ..Scene::default()
    }
}

/// A plant at `height_m` (gear above ground) after `warm_up` steps at actuator `act`.
fn prepared(height_m: f64, rapier_everywhere: bool, act: f64, warm_up: usize) -> Plant {
    let c = PlantConfig {
        start_position_m: [0.0, 0.0, height_m],
        ..PlantConfig::default()
    };
    let mut p = Plant::new(&scene(), &c, 1).expect("bench plant");
    p.set_rapier_everywhere(rapier_everywhere);
    for _ in 0..warm_up {
        p.step([act; 4]);
    }
    p
}

const STEPS: u64 = 1200;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant_1200_steps");
    g.throughput(Throughput::Elements(STEPS));
    for (name, height, rapier, act, warm_up) in [
        ("hover_air", 20.0, false, 0.7, 1200),
        ("hover_air_rapier_forced", 20.0, true, 0.7, 1200),
        ("hover_near_ground", 0.2, false, 0.7, 0),
        ("rest_on_ground_disarmed", 0.0, false, 0.0, 3600),
        ("rest_on_ground_idle", 0.0, false, 0.1, 3600),
    ] {
        g.bench_function(name, |b| {
            b.iter_batched_ref(
                || prepared(height, rapier, act, warm_up),
                |p| {
                    for _ in 0..STEPS {
                        p.step([act; 4]);
                    }
                },
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
