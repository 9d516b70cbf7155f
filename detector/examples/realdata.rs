//! Runs A2, A3, V-disparity and RANSAC on the real Kinect-class frames in
//! `../shared/realdata/` (relative to the repository root) and scores them against the weak
//! floor masks. Run from the repository root:
//! `cargo run --release -p detector --example realdata`.

use detector::io;
use detector::mask::{GROUND, OBSTACLE, UNKNOWN};
use detector::{DepthFrame, Detector, DetectorConfig, Intrinsics, Method};
use std::path::Path;

fn main() {
    let root = Path::new("../shared/realdata");
    let Ok(entries) = std::fs::read_dir(root) else {
        eprintln!("no {} (run from the repository root)", root.display());
        return;
    };
    let mut dirs: Vec<_> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("depth.png").exists())
        .collect();
    dirs.sort();
    let methods = [Method::A2, Method::A3, Method::VDisparity, Method::Ransac];
    println!("| frame | method | verdict | fit rms mm | roll ° | floor called ground % | non-floor called ground % |");
    println!("|---|---|---|---:|---:|---:|---:|");
    for dir in dirs {
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let Ok(img) = io::read_depth_png(&dir.join("depth.png"), 1000.0) else {
            continue;
        };
        let k = std::fs::read_to_string(dir.join("meta.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|m| {
                let i = m.get("intrinsics")?;
                Some(Intrinsics {
                    fx: i.get("fx")?.as_f64()?,
                    fy: i.get("fy")?.as_f64()?,
                    cx: i.get("cx")?.as_f64()?,
                    cy: i.get("cy")?.as_f64()?,
                })
            })
            .unwrap_or_else(|| Intrinsics::kinect_scaled(img.width, img.height));
        let labels: Option<Vec<u8>> = io::read_mask_png(&dir.join("floor_weak.png"))
            .ok()
            .filter(|(w, h, _)| *w == img.width && *h == img.height)
            .map(|(_, _, m)| {
                m.iter()
                    .zip(&img.data)
                    .map(|(&l, &d)| {
                        if d == 0 {
                            UNKNOWN
                        } else if l > 127 {
                            GROUND
                        } else {
                            OBSTACLE
                        }
                    })
                    .collect()
            });
        let Ok(frame) = DepthFrame::new(&img.data, img.width, img.height, k) else {
            continue;
        };
        for m in methods {
            let Ok(mut det) = Detector::new(DetectorConfig::with_method(m)) else {
                continue;
            };
            let r = det.detect(&frame);
            let (floor, nonfloor) = match &labels {
                Some(l) => {
                    let c = detector::eval::Confusion::from_masks(&r.mask, l);
                    (
                        format!("{:.1}", 100.0 * c.true_detection_rate()),
                        format!("{:.1}", 100.0 * c.false_detection_rate()),
                    )
                }
                None => ("–".into(), "–".into()),
            };
            println!(
                "| {name} | {} | {} | {} | {:.0} | {floor} | {nonfloor} |",
                m.name(),
                format!("{:?}", r.verdict).to_lowercase(),
                r.fit_rms_mm.map_or("–".into(), |e| format!("{e:.1}")),
                r.roll_deg
            );
        }
    }
}
