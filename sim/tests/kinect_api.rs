//! The sensor's interface: renderer choice, configuration checks, delivery faults, writers.

mod kinect_common;

use glam::{DQuat, DVec3};
use kinect_common::*;
use proptest::prelude::*;
use sim::kinect::{write_frame_bundle, Kinect, KinectConfig, KinectError, RendererChoice};
use sim::scene::{object_id, Scene};

#[test]
fn forced_cpu_renders_without_an_adapter() {
    let mut k = Kinect::new(
        &cluttered(),
        &KinectConfig::default(),
        RendererChoice::Cpu,
        1,
    )
    .unwrap();
    assert!(
        k.renderer_name().starts_with("cpu"),
        "{}",
        k.renderer_name()
    );
    k.capture(DVec3::new(0.0, 0.0, 2.0), DQuat::IDENTITY, 0.0);
    let f = k.poll(1.0).expect("delivered");
    assert!(f.valid_fraction() > 0.5);
    assert_eq!(k.labels().len(), 640 * 480);
}

#[test]
fn gpu_renderer_names_its_adapter() {
    let k = gpu(&Scene::default(), &KinectConfig::ideal(), 1);
    assert!(
        k.renderer_name().starts_with("gpu ("),
        "{}",
        k.renderer_name()
    );
    let a = Kinect::new(
        &Scene::default(),
        &KinectConfig::ideal(),
        RendererChoice::Auto,
        1,
    )
    .unwrap();
    assert!(a.renderer_name().starts_with("gpu"));
}

#[test]
fn renderer_choice_parses() {
    assert_eq!(
        "gpu".parse::<RendererChoice>().unwrap(),
        RendererChoice::Gpu
    );
    assert_eq!(
        "cpu".parse::<RendererChoice>().unwrap(),
        RendererChoice::Cpu
    );
    assert_eq!(
        "auto".parse::<RendererChoice>().unwrap(),
        RendererChoice::Auto
    );
    let e = "vulkan".parse::<RendererChoice>().unwrap_err();
    assert!(e.to_string().contains("gpu, cpu or auto"));
}

#[test]
fn validation_names_the_field() {
    let c = KinectConfig {
        fx: Some(0.0),
        ..KinectConfig::default()
    };
    assert_eq!(
        c.validate().unwrap_err().to_string(),
        "fx: expected a value in (0, 100000] px, got 0"
    );
    let mut c = KinectConfig::default();
    c.mount.position_m = [0.0, 0.0, -0.8];
    let e = c.validate().unwrap_err().to_string();
    assert!(
        e.starts_with("mount.position_m: camera 0.80 m from the body origin"),
        "{e}"
    );
    let mut c = KinectConfig::default();
    c.errors.range.max_m = 0.3;
    assert!(c
        .validate()
        .unwrap_err()
        .to_string()
        .starts_with("errors.range.max_m"));
    let mut c = KinectConfig::default();
    c.faults.drop_probability = 1.5;
    assert!(c
        .validate()
        .unwrap_err()
        .to_string()
        .starts_with("faults.drop_probability"));
    assert!(matches!(
        Kinect::new(&Scene::default(), &c, RendererChoice::Cpu, 1),
        Err(KinectError::Config { .. })
    ));
}

#[test]
fn toml_rejects_unknown_fields_and_fills_defaults() {
    let e = toml::from_str::<KinectConfig>("fxx = 3.0")
        .unwrap_err()
        .to_string();
    assert!(e.contains("fxx"), "{e}");
    let c: KinectConfig = toml::from_str("[errors.sunlight]\nenabled = false\n").unwrap();
    assert!(!c.errors.sunlight.enabled);
    assert!(c.errors.axial_noise.enabled);
    assert_eq!(c.width, 640);
    let back: KinectConfig = toml::from_str(&toml::to_string(&c).unwrap()).unwrap();
    assert_eq!(back, c);
}

fn faulty(f: impl FnOnce(&mut KinectConfig)) -> Kinect {
    let mut c = KinectConfig::ideal();
    c.width = 32;
    c.height = 24;
    c.fx = Some(29.0);
    c.fy = Some(29.0);
    c.faults.enabled = true;
    c.faults.drop_probability = 0.0;
    c.faults.stale_probability = 0.0;
    c.faults.latency_s = 0.0;
    c.faults.latency_jitter_s = 0.0;
    f(&mut c);
    cpu(&Scene::default(), &c, 7)
}

#[test]
fn latency_delays_delivery() {
    let mut k = faulty(|c| c.faults.latency_s = 0.05);
    k.capture(DVec3::new(0.0, 0.0, 2.0), DQuat::IDENTITY, 0.0);
    assert!(k.poll(0.0).is_none());
    assert!(k.poll(0.049).is_none());
    let f = k.poll(0.05).expect("due");
    assert_eq!(f.capture_time_s, 0.0);
    assert!((f.delivered_time_s - 0.05).abs() < 1e-12);
    assert!(k.poll(0.1).is_none(), "delivered once");
}

#[test]
fn dropped_frames_never_arrive_and_leave_index_gaps() {
    let mut k = faulty(|c| {
        c.faults.drop_probability = 0.3;
        c.faults.max_burst_frames = 3;
    });
    let period = k.period_s();
    let mut seen = Vec::new();
    for i in 0..300 {
        let t = i as f64 * period;
        k.capture(DVec3::new(0.0, 0.0, 2.0), DQuat::IDENTITY, t);
        if let Some(f) = k.poll(t) {
            seen.push(f.frame_index);
        }
    }
    assert!(seen.len() < 280 && seen.len() > 100, "{}", seen.len());
    assert!(seen.windows(2).all(|w| w[1] > w[0]));
    assert!(seen.windows(2).any(|w| w[1] - w[0] >= 3), "bursts of drops");
}

#[test]
fn stale_frames_repeat_previous_data() {
    let mut k = faulty(|c| c.faults.stale_probability = 0.5);
    let mut stale = 0;
    let mut prev: Option<(u64, Vec<u16>)> = None;
    for i in 0..60 {
        let t = i as f64 / 30.0;
        // Climb so every fresh frame differs.
        k.capture(
            DVec3::new(0.0, 0.0, 1.0 + 0.02 * i as f64),
            DQuat::IDENTITY,
            t,
        );
        let f = k.poll(t).expect("no drops, no latency").clone();
        if f.stale {
            stale += 1;
            let (pi, pd) = prev.as_ref().expect("a stale frame has a predecessor");
            assert_eq!(f.depth_mm, *pd);
            assert!(f.frame_index <= *pi);
        }
        prev = Some((f.frame_index, f.depth_mm.clone()));
    }
    assert!(stale > 10 && stale < 50, "{stale}");
}

#[test]
fn frames_read_after_skipping_are_bit_identical_to_reading_every_frame() {
    // Full error model plus drops, stale repeats and latency: the lazy render at delivery
    // must give exactly the pixels an every-frame reader gets for the same frame.
    let make = || {
        let mut c = KinectConfig {
            width: 64,
            height: 48,
            fx: Some(58.0),
            fy: Some(58.0),
            ..KinectConfig::default()
        };
        c.faults.enabled = true;
        c.faults.drop_probability = 0.1;
        c.faults.stale_probability = 0.2;
        c.faults.latency_s = 0.04;
        cpu(&cluttered(), &c, 11)
    };
    let (mut every, mut some) = (make(), make());
    let mut compared = 0;
    for i in 0..120 {
        let t = i as f64 / 30.0;
        let pos = DVec3::new(0.01 * i as f64, 0.0, 1.5 + 0.01 * i as f64);
        let q = att(3.0 * (0.1 * i as f64).sin(), 2.0, 0.0);
        every.capture(pos, q, t);
        some.capture(pos, q, t);
        let a = every.poll(t).cloned();
        if (i / 10) % 2 == 0 {
            assert_eq!(some.skip_due(t), a.is_some(), "frame {i}: same deliveries");
            continue;
        }
        let b = some.poll(t).cloned();
        assert_eq!(a.is_some(), b.is_some(), "frame {i}");
        if let (Some(a), Some(b)) = (a, b) {
            assert_eq!(a.frame_index, b.frame_index);
            assert_eq!(a.stale, b.stale);
            assert_eq!(a.depth_mm, b.depth_mm, "frame {}", a.frame_index);
            assert_eq!(every.labels(), some.labels());
            compared += 1;
        }
    }
    assert!(compared > 30, "{compared}");
}

#[test]
fn bundle_round_trips_through_png_and_json() {
    let mut k = cpu(&cluttered(), &KinectConfig::default(), 3);
    let (frame, labels) = k.capture_now(DVec3::new(0.0, 0.0, 2.0), att(2.0, 3.0, 4.0), 1.5);
    let (frame, labels) = (frame.clone(), labels.to_vec());
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("shot");
    write_frame_bundle(&out, &frame, &labels).unwrap();
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 4, "no temp files left: {names:?}");

    let dec = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(out.join("depth.png")).unwrap(),
    ));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!(
        (info.width, info.height, info.bit_depth),
        (640, 480, png::BitDepth::Sixteen)
    );
    let depth: Vec<u16> = buf
        .chunks(2)
        .map(|c| u16::from_be_bytes([c[0], c[1]]))
        .collect();
    assert_eq!(depth, frame.depth_mm);

    let dec = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(out.join("labels.png")).unwrap(),
    ));
    let mut r = dec.read_info().unwrap();
    let mut lab = vec![0; r.output_buffer_size().unwrap()];
    r.next_frame(&mut lab).unwrap();
    for i in 0..lab.len() {
        let want = if frame.depth_mm[i] == 0 {
            2
        } else if labels[i] == object_id::GROUND {
            0
        } else {
            1
        };
        assert_eq!(lab[i], want);
    }
    assert!(lab.contains(&0) && lab.contains(&1) && lab.contains(&2));

    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("frame.json")).unwrap()).unwrap();
    assert_eq!(j["intrinsics"]["fx"], 580.0);
    assert_eq!(j["capture_time_s"], 1.5);
    assert!((j["vehicle_attitude_rpy_deg"][0].as_f64().unwrap() - 2.0).abs() < 1e-9);
    assert_eq!(j["camera_orientation_xyzw"].as_array().unwrap().len(), 4);
    assert!(std::fs::metadata(out.join("preview.png")).unwrap().len() > 1000);

    // An error names the path.
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, b"x").unwrap();
    let e = write_frame_bundle(&blocker.join("sub"), &frame, &labels)
        .unwrap_err()
        .to_string();
    assert!(e.contains("file"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]
    #[test]
    fn any_pose_renders_without_panic(
        x in -50.0f64..50.0, y in -50.0f64..50.0, z in -1.0f64..30.0,
        roll in -180.0f64..180.0, pitch in -90.0f64..90.0, yaw in -180.0f64..180.0,
        seed in 0u64..1000,
    ) {
        let c = KinectConfig {
            width: 24,
            height: 16,
            fx: Some(22.0),
            fy: Some(22.0),
            ..KinectConfig::default()
        };
        let mut k = cpu(&cluttered(), &c, seed);
        k.capture(DVec3::new(x, y, z), att(roll, pitch, yaw), 0.0);
        if let Some(f) = k.poll(10.0) {
            prop_assert!(f.depth_mm.iter().all(|&d| d == 0 || (500..=5000).contains(&d)));
        }
    }

    #[test]
    fn arbitrary_config_text_never_panics(s in "[a-z_ =.0-9\\[\\]\\n]{0,80}") {
        if let Ok(c) = toml::from_str::<KinectConfig>(&s) {
            let _ = c.validate();
        }
    }
}
