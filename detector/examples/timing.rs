//! Stage timings of one frame (diagnostics).
use detector::{scenes, DepthFrame, Detector, DetectorConfig, Method};
use std::time::Instant;
fn main() {
    let scene = scenes::down_obstacles().into_iter().find(|s| s.name == "crowded desk + chair").unwrap();
    let f = scene.scene.render_kinect(640, 480, 1);
    let view = DepthFrame::new(&f.depth, 640, 480, f.intrinsics).unwrap();
    let rows: Vec<f64> = (0..480).map(f64::from).collect();
    let mut det = Detector::new(DetectorConfig::with_method(Method::A2)).unwrap();
    det.detect(&view);
    let st = det.debug_stage();
    let z: Vec<f64> = st.2.to_vec();
    let (rr, zz): (Vec<f64>, Vec<f64>) = rows.iter().zip(&z).filter(|(_, z)| !z.is_nan()).map(|(a, b)| (*a, *b)).unzip();
    let t = Instant::now();
    let mut it = 0;
    for _ in 0..100 {
        it = detector::curve::fit(&rr, &zz).unwrap().iterations;
    }
    println!("fit: {:.3} ms ({} iterations)", t.elapsed().as_secs_f64() * 10.0, it);
    {
        use detector::rotate::RowMap;
        let map = RowMap::identity(640, 480);
        let mut env = vec![0u16; 480];
        let mut cnt = vec![0u32; 480];
        let t = Instant::now();
        for _ in 0..100 { detector::envelope::row_envelope(&view, &map, 5000, &mut env, &mut cnt); }
        println!("envelope: {:.3} ms", t.elapsed().as_secs_f64() * 10.0);
        let map2 = RowMap::new(0.5, true, 640, 480, 319.5, 239.5);
        let mut env2 = vec![0u16; map2.rows()];
        let mut cnt2 = vec![0u32; map2.rows()];
        let t = Instant::now();
        for _ in 0..100 { detector::envelope::row_envelope(&view, &map2, 5000, &mut env2, &mut cnt2); }
        println!("envelope rotated: {:.3} ms", t.elapsed().as_secs_f64() * 10.0);
        let lo = vec![1900u16; 480];
        let hi = vec![2100u16; 480];
        let mut mask = vec![0u8; 640 * 480];
        let t = Instant::now();
        for _ in 0..100 { detector::classify::classify(&view, &map, &lo, &hi, 5000, &mut mask); }
        println!("classify: {:.3} ms", t.elapsed().as_secs_f64() * 10.0);
        let lo2 = vec![1900u16; map2.rows()];
        let hi2 = vec![2100u16; map2.rows()];
        let t = Instant::now();
        for _ in 0..100 { detector::classify::classify(&view, &map2, &lo2, &hi2, 5000, &mut mask); }
        println!("classify rotated: {:.3} ms", t.elapsed().as_secs_f64() * 10.0);
        let mut comp = detector::verdict::Components::default();
        let t = Instant::now();
        for _ in 0..100 { comp.label(&view, &mask, 0.001); }
        println!("components: {:.3} ms", t.elapsed().as_secs_f64() * 10.0);
        let mut ls = detector::landing_point::LandingSearch::default();
        let t = Instant::now();
        for _ in 0..100 { ls.begin(&view, &mask); ls.finish(&view, 0.4); }
        println!("landing: {:.3} ms", t.elapsed().as_secs_f64() * 10.0);
    }
    for m in [Method::A2, Method::Lz, Method::LzAttitude] {
        let mut det = Detector::new(DetectorConfig::with_method(m)).unwrap();
        let t = Instant::now();
        for _ in 0..50 {
            if m == Method::LzAttitude {
                det.detect_with_attitude(&view, scene.attitude);
            } else {
                det.detect(&view);
            }
        }
        println!("{m}: {:.3} ms", t.elapsed().as_secs_f64() * 20.0);
    }
}

#[allow(dead_code)]
fn stages() {}
