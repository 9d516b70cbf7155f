//! Speed of the forward-view model ([`detector::forward`]) at 640×480 on one core: without
//! (A2) and with (A3) the roll search, on the Kinect-noised forward room level and rolled
//! 10°, the detector reused frame to frame. Run: `cargo bench -p detector --bench forward`.

use criterion::{criterion_group, criterion_main, Criterion};
use detector::forward::{ForwardConfig, ForwardDetector};
use detector::{scenes, DepthFrame, DetectorConfig};
use std::hint::black_box;

fn forward(c: &mut Criterion) {
    let cfg = DetectorConfig::default();
    let mut g = c.benchmark_group("forward_640x480");
    for roll_deg in [0.0, 10.0] {
        let scene = scenes::forward_room(roll_deg);
        let f = scene.scene.render_kinect(640, 480, 1);
        let Ok(view) = DepthFrame::new(&f.depth, 640, 480, f.intrinsics) else {
            return;
        };
        for (label, roll) in [("forward-level", false), ("forward", true)] {
            let mut det = ForwardDetector::new(ForwardConfig::default());
            g.bench_function(format!("{label} room roll {roll_deg}°"), |b| {
                b.iter(|| black_box(det.detect(black_box(&view), &cfg, roll).verdict))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, forward);
criterion_main!(benches);
