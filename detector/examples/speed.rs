//! Per-frame CPU time of each method at 640×480 on one thread, measured as the thread's
//! on-CPU time (`/proc/thread-self/schedstat`, Linux), so the figure is not inflated by
//! other processes competing for the cores; wall time is printed beside it. Run:
//! `cargo run --release -p detector --example speed`. Then the terrain map: fusing the
//! frame's lz-attitude mask into the companion's default 10 m map, and that plus choosing the
//! landing disc (distance transform and scan), per frame.

use detector::{scenes, DepthFrame, Detector, DetectorConfig, Method};
use std::time::Instant;

fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn main() {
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
    println!("| method | CPU ms/frame | fps (CPU) | wall ms/frame |");
    println!("|---|---:|---:|---:|");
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
        cfg.calibration = Some(detector::GroundCurve {
            a: 2000.0,
            b: 0.0,
            c: 0.0,
            d: 0.0,
        });
        let Ok(mut det) = Detector::new(cfg) else {
            continue;
        };
        let n = if matches!(method, Method::A2 | Method::LzAttitude | Method::A1) {
            400
        } else {
            60
        };
        let run = |det: &mut Detector| {
            if method == Method::LzAttitude {
                det.detect_with_attitude(&view, scene.attitude).verdict
            } else {
                det.detect(&view).verdict
            }
        };
        for _ in 0..5 {
            run(&mut det);
        }
        let (c0, t0) = (cpu_ns(), Instant::now());
        for _ in 0..n {
            std::hint::black_box(run(&mut det));
        }
        let wall = t0.elapsed().as_secs_f64() * 1e3 / n as f64;
        let cpu = match (c0, cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64 / 1e6 / n as f64,
            _ => f64::NAN,
        };
        println!(
            "| {} | {cpu:.3} | {:.0} | {wall:.3} |",
            method.name(),
            1e3 / cpu
        );
    }
    let mut det = match Detector::new(DetectorConfig::with_method(Method::LzAttitude)) {
        Ok(d) => d,
        Err(_) => return,
    };
    let mask = det.detect_with_attitude(&view, scene.attitude).mask.clone();
    let Ok(mut map) = detector::map::TerrainMap::new(detector::map::MapConfig {
        half_extent_m: 5.0,
        ..detector::map::MapConfig::default()
    }) else {
        return;
    };
    let pose = scene.scene.pose;
    let radius = detector::config::THESIS_LANDING_DISC_RADIUS_M;
    println!();
    println!("| terrain map | CPU ms/frame | wall ms/frame |");
    println!("|---|---:|---:|");
    for with_disc in [false, true] {
        let n = 400;
        let (c0, t0) = (cpu_ns(), Instant::now());
        for _ in 0..n {
            map.update(&view, &mask, &pose);
            if with_disc {
                std::hint::black_box(map.best_disc(radius, None, [0.0, 0.0], 2.5));
            }
        }
        let wall = t0.elapsed().as_secs_f64() * 1e3 / n as f64;
        let cpu = match (c0, cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64 / 1e6 / n as f64,
            _ => f64::NAN,
        };
        let what = if with_disc {
            "update + best disc"
        } else {
            "update"
        };
        println!("| {what} | {cpu:.3} | {wall:.3} |");
    }
}
