//! Per-frame CPU time of the forward-view model ([`detector::forward`]) at 640×480 on one
//! thread, without (A2) and with (A3) the roll search, on the Kinect-noised forward room
//! (level and rolled 10°) and on every real frame of `../shared/realdata` (relative to the
//! repository root; skipped where absent), with the floor IoU of each real frame against its
//! weak mask. Time is the thread's on-CPU time (`/proc/thread-self/schedstat`, Linux), the
//! least of five batches, so the figure is not inflated by other processes competing for
//! the cores; wall time is printed beside it. Run from the repository root:
//! `cargo run --release -p detector --example forward_speed`.

use detector::forward::{ForwardConfig, ForwardDetector};
use detector::{dataset, realeval, scenes, DepthFrame, DetectorConfig};
use std::path::Path;
use std::time::Instant;

fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// CPU and wall ms per frame of `f`: the least over five batches of `n` runs each (after
/// two warm-up runs), which keeps out most of what other processes on the machine cost it.
fn time(n: usize, mut f: impl FnMut()) -> (f64, f64) {
    f();
    f();
    let (mut cpu, mut wall) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..5 {
        let (c0, t0) = (cpu_ns(), Instant::now());
        for _ in 0..n {
            f();
        }
        wall = wall.min(t0.elapsed().as_secs_f64() * 1e3 / n as f64);
        cpu = cpu.min(match (c0, cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64 / 1e6 / n as f64,
            _ => f64::NAN,
        });
    }
    (cpu, wall)
}

fn main() {
    // The detector's default thresholds with the evaluation's base threshold (`landsim eval`).
    let mut cfg = DetectorConfig::default();
    cfg.threshold.base_mm = 30.0;
    println!("| frame | roll search | CPU ms/frame | fps (CPU) | wall ms/frame | floor IoU |");
    println!("|---|---|---:|---:|---:|---:|");
    let mut det = ForwardDetector::new(ForwardConfig::default());
    for roll_deg in [0.0, 10.0] {
        let scene = scenes::forward_room(roll_deg);
        let f = scene.scene.render_kinect(640, 480, 1);
        let Ok(view) = DepthFrame::new(&f.depth, 640, 480, f.intrinsics) else {
            return;
        };
        for roll in [false, true] {
            let (cpu, wall) = time(10, || {
                std::hint::black_box(det.detect(&view, &DetectorConfig::default(), roll));
            });
            println!(
                "| forward room rolled {roll_deg}° | {roll} | {cpu:.2} | {:.0} | {wall:.2} | |",
                1e3 / cpu
            );
        }
    }
    let root = Path::new("../shared/realdata");
    let Ok(dirs) = dataset::list_frames(root) else {
        eprintln!("no {} (run from the repository root)", root.display());
        return;
    };
    // Masks for comparing two builds: `-- --save DIR` writes every real frame's mask as raw
    // bytes (one byte a pixel) to DIR/NAME.mask.
    let args: Vec<String> = std::env::args().collect();
    let save = args
        .iter()
        .position(|a| a == "--save")
        .and_then(|i| args.get(i + 1))
        .map(Path::new);
    let (mut sum_iou, mut n_iou, mut sum_cpu) = (0.0, 0usize, 0.0);
    for dir in &dirs {
        let Ok(frame) = dataset::read_frame(dir) else {
            continue;
        };
        let Ok(view) = DepthFrame::new(
            &frame.depth,
            frame.width,
            frame.height,
            frame.meta.intrinsics,
        ) else {
            continue;
        };
        let (cpu, wall) = time(4, || {
            std::hint::black_box(det.detect(&view, &cfg, true));
        });
        sum_cpu += cpu;
        let r = det.detect(&view, &cfg, true);
        if let Some(out) = save {
            let path = out.join(format!("{}.mask", frame.name));
            if let Err(e) = landsim_files::write_atomic(&path, &r.mask) {
                eprintln!("{}: {e}", path.display());
            }
        }
        let iou = frame
            .label_classes()
            .map(|l| realeval::score(&r.mask, &l).0);
        if let Some(i) = iou {
            sum_iou += i;
            n_iou += 1;
        }
        println!(
            "| {} | true | {cpu:.2} | {:.0} | {wall:.2} | {} |",
            frame.name,
            1e3 / cpu,
            iou.map_or("—".to_string(), |i| format!("{i:.3}"))
        );
    }
    if !dirs.is_empty() {
        println!(
            "| real frames, mean | true | {:.2} | {:.0} | | {:.3} |",
            sum_cpu / dirs.len() as f64,
            dirs.len() as f64 * 1e3 / sum_cpu,
            sum_iou / n_iou.max(1) as f64
        );
    }
}
