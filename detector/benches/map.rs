//! Terrain map speed on one core: fusing one 640×480 down-facing frame (a Kinect-noised view
//! of the desk edge classified by the attitude-aided detector) into a 10 m map of 5 cm cells
//! (the companion's map for the default 2 m search radius at 2 m), and choosing the landing
//! disc on it (distance transform + scan), which the companion does after every frame.
//! Run: `cargo bench -p detector --bench map`.

use criterion::{criterion_group, criterion_main, Criterion};
use detector::map::{CameraPose, MapConfig, TerrainMap};
use detector::{scenes, DepthFrame, Detector, DetectorConfig, Method};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let scene = scenes::down_obstacles()
        .into_iter()
        .next()
        .expect("the desk edge view");
    let f = scene.scene.render_kinect(640, 480, 3);
    let view = DepthFrame::new(&f.depth, f.width, f.height, f.intrinsics).unwrap();
    let mut det = Detector::new(DetectorConfig::with_method(Method::LzAttitude)).unwrap();
    let mask = det.detect_with_attitude(&view, scene.attitude).mask.clone();
    let pose: CameraPose = scene.scene.pose;
    let cfg = MapConfig {
        half_extent_m: 5.0,
        ..MapConfig::default()
    };
    let mut map = TerrainMap::new(cfg).unwrap();
    let radius = detector::config::THESIS_LANDING_DISC_RADIUS_M;
    let mut g = c.benchmark_group("map_640x480");
    g.bench_function("update", |b| {
        b.iter(|| black_box(map.update(black_box(&view), &mask, &pose)))
    });
    g.bench_function("update_and_best_disc", |b| {
        b.iter(|| {
            map.update(black_box(&view), &mask, &pose);
            black_box(map.best_disc(radius, None, [0.0, 0.0], 2.5))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
