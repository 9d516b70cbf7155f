//! Hostile frames give `unknown` or a clean error, never a panic, for every method.

use detector::{a1, DepthFrame, Detector, DetectorConfig, Intrinsics, Method, Verdict};
use proptest::prelude::*;

fn detectors() -> Vec<Detector> {
    let ground = vec![2000u16; 64 * 48];
    let gf = DepthFrame::new(&ground, 64, 48, Intrinsics::kinect_scaled(64, 48)).unwrap();
    let cal = a1::calibrate(&gf, 5000).unwrap();
    Method::ALL
        .into_iter()
        .map(|m| {
            let mut c = DetectorConfig::with_method(m);
            c.calibration = Some(cal.curve);
            Detector::new(c).unwrap()
        })
        .collect()
}

fn run_all(data: &[u16], w: usize, h: usize) -> Vec<Verdict> {
    let Ok(frame) = DepthFrame::new(data, w, h, Intrinsics::kinect_scaled(w, h)) else {
        return Vec::new();
    };
    detectors()
        .iter_mut()
        .map(|d| {
            let r = d.detect(&frame);
            assert_eq!(r.mask.len(), w * h);
            assert!(r.valid_fraction >= 0.0 && r.valid_fraction <= 1.0);
            let v = r.verdict;
            let _ = d.detect_with_attitude(&frame, detector::Attitude::from_degrees(7.0, -3.0));
            v
        })
        .collect()
}

#[test]
fn all_zero_and_all_saturated_are_unknown() {
    for fill in [0u16, 5001, 65535] {
        for v in run_all(&vec![fill; 640 * 480], 640, 480) {
            assert_eq!(v, Verdict::Unknown, "fill {fill}");
        }
    }
}

#[test]
fn tiny_frames_are_unknown_and_empty_frames_are_errors() {
    assert!(DepthFrame::new(&[], 0, 0, Intrinsics::kinect_640x480()).is_err());
    assert!(DepthFrame::new(&[1, 2], 3, 1, Intrinsics::kinect_640x480()).is_err());
    for v in run_all(&[2000], 1, 1) {
        assert_eq!(v, Verdict::Unknown);
    }
    for v in run_all(&[2000, 2100, 2200], 1, 3) {
        assert_eq!(v, Verdict::Unknown);
    }
}

#[test]
fn one_detector_survives_changing_frame_sizes() {
    let mut d = Detector::new(DetectorConfig::default()).unwrap();
    for (w, h) in [(640, 480), (3, 5), (641, 479), (1, 1), (320, 240)] {
        let data = vec![1500u16; w * h];
        let f = DepthFrame::new(&data, w, h, Intrinsics::kinect_scaled(w, h)).unwrap();
        assert_eq!(d.detect(&f).mask.len(), w * h);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn random_frames_never_panic(w in 1usize..90, h in 1usize..70, seed in any::<u64>(), mode in 0u8..4) {
        let mut s = seed;
        let data: Vec<u16> = (0..w * h)
            .map(|i| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let r = (s >> 33) as u16;
                match mode {
                    0 => r,                                    // random u16
                    1 => if r.is_multiple_of(3) { 0 } else { 500 + r % 4500 }, // valid range with holes
                    2 => 1000 + (i / w) as u16 * 7 + r % 5,   // a plane-like ramp
                    _ => if r.is_multiple_of(2) { 65535 } else { 0 },
                }
            })
            .collect();
        let verdicts = run_all(&data, w, h);
        prop_assert_eq!(verdicts.len(), Method::ALL.len());
        if mode == 0 || mode == 3 {
            // Mostly above the range cap or zero: too few readings.
            for v in verdicts {
                prop_assert!(v == Verdict::Unknown || w * h < 20);
            }
        }
    }

    #[test]
    fn random_bytes_are_not_a_png(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        let r = detector::io::decode_depth_png(&bytes, 1000.0);
        prop_assert!(r.is_err());
    }
}

#[test]
fn a_non_finite_attitude_is_refused_not_read_as_level() {
    // A level floor 2 m below: with a finite level attitude lz-attitude finds it safe.
    let pose = detector::synth::CameraPose::down_facing(2.0, 0.0, 0.0);
    let f = detector::synth::Scene::new(pose).render_exact(640, 480);
    let frame = DepthFrame::new(&f.depth, f.width, f.height, f.intrinsics).unwrap();
    let mut d = Detector::new(DetectorConfig::with_method(Method::LzAttitude)).unwrap();
    let level = d
        .detect_with_attitude(&frame, detector::Attitude::from_degrees(0.0, 0.0))
        .verdict;
    assert_eq!(level, Verdict::Safe);
    for (roll, pitch) in [(f64::NAN, 0.0), (0.0, f64::NAN), (f64::INFINITY, 0.0)] {
        let r = d.detect_with_attitude(&frame, detector::Attitude::from_degrees(roll, pitch));
        assert_eq!(r.verdict, Verdict::Unknown, "roll {roll}, pitch {pitch}");
        assert_eq!(r.reason, detector::Reason::InvalidAttitude);
        assert!(r.landing_point.is_none());
    }
}
