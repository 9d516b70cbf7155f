//! Physics-only speed: plant steps per second for the quad in a scene of 21 boxes, hovering
//! in the air (free-flight path), resting on the ground (rapier contacts), and hovering with
//! rapier forced for every step (what the plant would cost without the free-flight path).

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

/// A plant hovering open-loop at `height_m` (gear above ground), warmed up for 1 s.
fn hovering(height_m: f64, rapier_everywhere: bool) -> Plant {
    let c = PlantConfig {
        start_position_m: [0.0, 0.0, height_m],
        ..PlantConfig::default()
    };
    let mut p = Plant::new(&scene(), &c, 1).expect("bench plant");
    p.set_rapier_everywhere(rapier_everywhere);
    for _ in 0..1200 {
        p.step([0.7; 4]);
    }
    p
}

const STEPS: u64 = 1200;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant_1200_steps");
    g.throughput(Throughput::Elements(STEPS));
    for (name, height, rapier, act) in [
        ("hover_air", 20.0, false, 0.7),
        ("hover_air_rapier_forced", 20.0, true, 0.7),
        ("rest_on_ground", 0.0, false, 0.0),
    ] {
        g.bench_function(name, |b| {
            b.iter_batched_ref(
                || hovering(height, rapier),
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
