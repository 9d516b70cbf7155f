use detector::scenes;
use detector::{DepthFrame, Detector, DetectorConfig, Method};
fn main() {
    let name = std::env::args().nth(1).unwrap_or("cone".into());
    let all: Vec<_> = scenes::down_ground().into_iter().chain(scenes::down_obstacles()).chain(scenes::forward_set()).collect();
    let s = all.iter().find(|s| s.name == name).unwrap();
    let f = s.scene.render_kinect(640, 480, 3);
    let v = DepthFrame::new(&f.depth, 640, 480, f.intrinsics).unwrap();
    let m: Method = std::env::args().nth(2).unwrap_or("lz-attitude".into()).parse().unwrap();
    let mut det = Detector::new(DetectorConfig::with_method(m)).unwrap();
    let r = if m == Method::LzAttitude { det.detect_with_attitude(&v, s.attitude).clone() } else { det.detect(&v).clone() };
    println!("{:?} {:?} ex {:?} curve {:?} rms {:?}", r.verdict, r.reason, r.exclusions, r.curve, r.fit_rms_mm);
    let st = det.debug_stage();
    for i in (0..st.0.len()).step_by(4) {
        println!("{i} env {} cnt {} filt {:.0} keep {} exp {:.0}", st.0[i], st.1[i], st.2[i], st.3[i], st.4[i]);
    }
}
