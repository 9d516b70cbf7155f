use detector::eval::Confusion;
use detector::scenes;
use detector::{DepthFrame, Detector, DetectorConfig, Method};
fn main() {
    let all: Vec<_> = scenes::down_ground().into_iter().chain(scenes::down_obstacles()).chain(scenes::forward_set()).collect();
    for m in [Method::A2, Method::A3, Method::Lz, Method::LzAttitude, Method::Ransac, Method::VDisparity] {
        let mut det = Detector::new(DetectorConfig::with_method(m)).unwrap();
        for s in &all {
            let f = s.scene.render_kinect(640, 480, 3);
            let v = DepthFrame::new(&f.depth, 640, 480, f.intrinsics).unwrap();
            let r = if m == Method::LzAttitude { det.detect_with_attitude(&v, s.attitude) } else { det.detect(&v) };
            let c = Confusion::from_masks(&r.mask, &f.labels);
            println!(
                "{:12} {:24} {:8?} {:14?} rms {:6.1} roll {:6.1} flip {:5} tdr {:.4} orec {:.4} obs {} lp {}",
                m.name(), s.name, r.verdict, r.reason, r.fit_rms_mm.unwrap_or(f64::NAN), r.roll_deg, r.flipped,
                c.true_detection_rate(), c.obstacle_recall(), r.obstacles, r.landing_point.map_or("-".to_string(), |p| format!("{:.2}", p.clearance_m))
            );
        }
    }
}
