//! `landsim detect` and `landsim render` end to end: exit codes, outputs, bad input.

use std::path::Path;
use std::process::{Command, Output};

fn landsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_landsim"))
        .args(args)
        .output()
        .expect("landsim runs")
}

/// Writes a 16-bit grayscale PNG.
fn write_depth_png(path: &Path, w: u32, h: u32, depth: &[u16]) {
    let file = std::fs::File::create(path).unwrap();
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Sixteen);
    let mut writer = enc.write_header().unwrap();
    let bytes: Vec<u8> = depth.iter().flat_map(|d| d.to_be_bytes()).collect();
    writer.write_image_data(&bytes).unwrap();
}

/// A level floor 2 m below a down-facing 640×480 Kinect: every pixel 2000 mm, with a 1/8-px
/// disparity-like ripple so it is not perfectly flat; optionally a 30 cm box in the middle.
fn floor_frame(with_box: bool) -> Vec<u16> {
    let (w, h) = (640usize, 480usize);
    let mut d = vec![0u16; w * h];
    for v in 0..h {
        for u in 0..w {
            let ripple = ((u * 7 + v * 13) % 3) as u16;
            let mut z = 2000 + ripple * 6;
            let boxed = (260..380).contains(&u) && (180..300).contains(&v);
            if with_box && boxed {
                z = 1700;
            }
            d[v * w + u] = z;
        }
    }
    d
}

#[test]
fn detect_a_bare_floor_is_safe_and_exits_0() {
    let dir = tempfile::tempdir().unwrap();
    let frame = dir.path().join("floor.png");
    write_depth_png(&frame, 640, 480, &floor_frame(false));
    let mask = dir.path().join("mask.png");
    let out = landsim(&[
        "detect",
        frame.to_str().unwrap(),
        "--json",
        "--out",
        mask.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_str(&stdout).expect("--json prints JSON");
    assert_eq!(json["verdict"], "safe");
    for key in [
        "method",
        "obstacle_fraction",
        "valid_fraction",
        "fit_rms_mm",
        "roll_deg",
        "flipped",
        "landing_point",
    ] {
        assert!(json.get(key).is_some(), "missing {key} in {json}");
    }
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&mask).unwrap()));
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    assert_eq!((info.width, info.height), (640, 480));
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
}

/// A floor 1.2 m below a camera looking ahead and 30° down (the view of the thesis's chapter
/// 3): depth grows toward the top of the image, rows above the horizon see nothing.
fn forward_floor_frame() -> Vec<u16> {
    let (w, h, fy, cy) = (640usize, 480usize, 580.0f64, 239.5f64);
    let (s, c) = 30f64.to_radians().sin_cos();
    let mut d = vec![0u16; w * h];
    for v in 0..h {
        let inv = (s + (v as f64 - cy) * c / fy) / 1200.0;
        let z = if inv > 0.0 { 1.0 / inv } else { 0.0 };
        if z > 0.0 && z < 5000.0 {
            d[v * w..(v + 1) * w].fill(z as u16);
        }
    }
    d
}

#[test]
fn detect_runs_every_method_of_the_registry_and_refuses_retired_names() {
    let dir = tempfile::tempdir().unwrap();
    let frame = dir.path().join("forward.png");
    write_depth_png(&frame, 640, 480, &forward_floor_frame());
    let f = frame.to_str().unwrap();
    for m in detector::Method::ALL {
        let info = m.info();
        let mut args = vec!["detect", f, "--method", info.name, "--json"];
        if info.needs_calibration {
            args.extend(["--calibration", f]);
        }
        if info.needs_attitude {
            args.extend(["--roll-deg", "0", "--pitch-deg", "0"]);
        }
        let out = landsim(&args);
        assert!(
            matches!(out.status.code(), Some(0 | 1)),
            "{}: {}",
            info.name,
            String::from_utf8_lossy(&out.stderr)
        );
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(json["method"], info.name);
    }
    // The forward-view model finds the floor of a forward view.
    let out = landsim(&["detect", f, "--method", "forward", "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["verdict"], "safe", "{json}");
    for (old, new) in detector::method::RETIRED {
        let out = landsim(&["detect", f, "--method", old]);
        assert_eq!(out.status.code(), Some(2), "{old}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&format!("`{new}`")), "{old}: {err}");
    }
    let out = landsim(&["detect", f, "--method", "forward", "--height-m", "1.2"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--height-m"));
}

#[test]
fn detect_a_box_is_unsafe_and_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let frame = dir.path().join("box.png");
    write_depth_png(&frame, 640, 480, &floor_frame(true));
    let out = landsim(&["detect", frame.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["verdict"], "unsafe");
}

#[test]
fn detect_with_the_height_prior_refuses_a_table_top_that_fills_the_view() {
    let dir = tempfile::tempdir().unwrap();
    let frame = dir.path().join("table.png");
    // A table top 0.75 m high under a camera 2 m above the floor: the view is all table.
    let table: Vec<u16> = floor_frame(false).iter().map(|z| z - 750).collect();
    write_depth_png(&frame, 640, 480, &table);
    let f = frame.to_str().unwrap();
    assert_eq!(
        landsim(&["detect", f]).status.code(),
        Some(0),
        "no prior: a plane is ground"
    );
    let out = landsim(&["detect", f, "--height-m", "2", "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["verdict"], "unsafe");
    for bad in ["0", "-1", "nan", "inf"] {
        let out = landsim(&["detect", f, "--height-m", bad]);
        assert_eq!(out.status.code(), Some(2), "--height-m {bad}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("--height-m"));
    }
}

#[test]
fn detect_bad_input_exits_2_with_a_reason() {
    let dir = tempfile::tempdir().unwrap();
    let not_png = dir.path().join("x.png");
    std::fs::write(&not_png, b"definitely not a png").unwrap();
    let out = landsim(&["detect", not_png.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("x.png"));

    // 8-bit PNG: wrong bit depth.
    let eight = dir.path().join("eight.png");
    let file = std::fs::File::create(&eight).unwrap();
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), 4, 4);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header()
        .unwrap()
        .write_image_data(&[7u8; 16])
        .unwrap();
    let out = landsim(&["detect", eight.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr).to_lowercase();
    assert!(err.contains("16") || err.contains("bit"), "{err}");

    let out = landsim(&["detect", "/nonexistent/frame.png"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn render_writes_the_four_files_on_the_cpu_renderer() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/scenes/desk_edge.toml");
    let out_dir = dir.path().join("frame");
    let out = landsim(&[
        "render",
        scenario.to_str().unwrap(),
        "--at",
        "0.5",
        "--ideal",
        "--renderer",
        "cpu",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["depth.png", "preview.png", "labels.png", "frame.json"] {
        assert!(out_dir.join(f).is_file(), "{f} written");
    }
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("frame.json")).unwrap())
            .unwrap();
    assert!(meta.is_object());
}

#[test]
fn render_refuses_a_negative_time_and_an_unknown_renderer() {
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/scenes/land_10m.toml");
    let s = scenario.to_str().unwrap();
    let out = landsim(&["render", s, "--at", "-1", "--out", "/tmp/never"]);
    assert_eq!(out.status.code(), Some(2));
    let out = landsim(&[
        "render",
        s,
        "--at",
        "1",
        "--renderer",
        "magic",
        "--out",
        "/tmp/never",
    ]);
    assert_eq!(out.status.code(), Some(2));
}
