//! Detector speed at 640×480 on one core: A2, attitude-aided LZ, LZ (±90° search), A3, A1
//! and the baselines, each on a Kinect-noised down-facing view with obstacles, the detector
//! reused frame to frame. Two groups: `detect_640x480` (wall time, criterion's default) and
//! `detect_640x480_cpu` (the benchmark thread's on-CPU time from
//! `/proc/thread-self/schedstat`, which other processes competing for the cores do not
//! inflate). Run: `cargo bench -p detector --bench detect`.

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use detector::{scenes, DepthFrame, Detector, DetectorConfig, GroundCurve, Method};
use std::hint::black_box;

/// On-CPU time of the calling thread, ns (Linux schedstat; 0 elsewhere).
struct CpuTime;

fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(0)
}

struct NsFormatter;

impl ValueFormatter for NsFormatter {
    fn scale_values(&self, ns: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if ns < 1e3 {
            (1.0, "ns")
        } else if ns < 1e6 {
            (1e-3, "µs")
        } else {
            (1e-6, "ms")
        };
        for v in values {
            *v *= factor;
        }
        unit
    }

    fn scale_throughputs(
        &self,
        _typical: f64,
        _t: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        for v in values {
            *v = 0.0;
        }
        "n/a"
    }

    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for CpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        thread_cpu_ns().saturating_sub(i)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NsFormatter
    }
}

fn run_all<M: Measurement>(c: &mut Criterion<M>, group: &str) {
    let Some(scene) = scenes::down_obstacles()
        .into_iter()
        .find(|s| s.name == "crowded desk + chair")
    else {
        return;
    };
    let f = scene.scene.render_kinect(640, 480, 1);
    let Ok(view) = DepthFrame::new(&f.depth, 640, 480, f.intrinsics) else {
        return;
    };
    let mut g = c.benchmark_group(group);
    for method in [
        Method::A2,
        Method::LzAttitude,
        Method::Lz,
        Method::A3,
        Method::A1,
        Method::VDisparity,
        Method::Ransac,
    ] {
        let mut cfg = DetectorConfig::with_method(method);
        cfg.calibration = Some(GroundCurve {
            a: 2000.0,
            b: 0.0,
            c: 0.0,
            d: 0.0,
        });
        let Ok(mut det) = Detector::new(cfg) else {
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

fn wall(c: &mut Criterion) {
    run_all(c, "detect_640x480");
}

fn cpu(c: &mut Criterion<CpuTime>) {
    run_all(c, "detect_640x480_cpu");
}

criterion_group!(wall_time, wall);
criterion_group! {
    name = cpu_time;
    config = Criterion::default().with_measurement(CpuTime);
    targets = cpu
}
criterion_main!(wall_time, cpu_time);
