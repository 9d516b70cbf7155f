//! Detector speed at 640×480 on one core: A2, LZ (±90° search), attitude-aided LZ, A3 and the
//! baselines, each on a Kinect-noised down-facing view with obstacles, the detector reused
//! frame to frame. Run: `cargo bench -p detector --bench detect`.

use criterion::{criterion_group, criterion_main, Criterion};
use detector::{scenes, DepthFrame, Detector, DetectorConfig, Method};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let scene = scenes::down_obstacles()
        .into_iter()
        .find(|s| s.name == "crowded desk + chair")
        .expect("scene");
    let f = scene.scene.render_kinect(640, 480, 1);
    let Ok(view) = DepthFrame::new(&f.depth, 640, 480, f.intrinsics) else {
        return;
    };
    let mut g = c.benchmark_group("detect_640x480");
    for method in [
        Method::A2,
        Method::LzAttitude,
        Method::Lz,
        Method::A3,
        Method::VDisparity,
        Method::Ransac,
    ] {
        let Ok(mut det) = Detector::new(DetectorConfig::with_method(method)) else {
            continue;
        };
        let att = scene.attitude;
        g.bench_function(method.name(), |b| {
            b.iter(|| {
                let r = if method == Method::LzAttitude {
                    det.detect_with_attitude(black_box(&view), att)
                } else {
                    det.detect(black_box(&view))
                };
                black_box(r.verdict)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
