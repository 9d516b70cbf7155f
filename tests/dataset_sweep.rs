//! `landsim dataset` and `landsim sweep` end to end: exact ROC and AUC on a constructed
//! dataset, reproducible outputs, the exported frames against the camera geometry, the
//! landing-outcome sweep, and bad input exiting 2.

use detector::dataset::{self, LabelledFrame, Meta};
use detector::Intrinsics;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn landsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_landsim"))
        .args(args)
        .output()
        .expect("landsim runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// Pixel regions of the constructed frame (rows × columns, 640×480, level floor 2 m away).
const BOX: (std::ops::Range<usize>, std::ops::Range<usize>) = (100..200, 100..200); // 1700 mm, not floor
const MISLABELLED: (std::ops::Range<usize>, std::ops::Range<usize>) = (300..350, 100..180); // 2000 mm, labelled not floor
const BUMP: (std::ops::Range<usize>, std::ops::Range<usize>) = (300..360, 400..500); // 1900 mm, labelled floor
const UNLABELLED: (std::ops::Range<usize>, std::ops::Range<usize>) = (400..440, 300..400); // 2000 mm, 128
const HOLE: (std::ops::Range<usize>, std::ops::Range<usize>) = (20..40, 500..600); // no reading, labelled floor

fn inside(r: &(std::ops::Range<usize>, std::ops::Range<usize>), v: usize, u: usize) -> bool {
    r.0.contains(&v) && r.1.contains(&u)
}

fn area(r: &(std::ops::Range<usize>, std::ops::Range<usize>)) -> u64 {
    (r.0.len() * r.1.len()) as u64
}

/// A frame whose classification is known at every threshold: every row's maximum is the
/// 2 m floor, so the pitch-compensated fit is the constant 2000 mm and a pixel is ground
/// exactly when |D − 2000| < T.
fn constructed_frame() -> LabelledFrame {
    let (w, h) = (640, 480);
    let mut depth = vec![2000u16; w * h];
    let mut mask = vec![dataset::MASK_FLOOR; w * h];
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            if inside(&BOX, v, u) {
                depth[i] = 1700;
                mask[i] = dataset::MASK_NOT_FLOOR;
            } else if inside(&MISLABELLED, v, u) {
                mask[i] = dataset::MASK_NOT_FLOOR;
            } else if inside(&BUMP, v, u) {
                depth[i] = 1900;
            } else if inside(&UNLABELLED, v, u) {
                mask[i] = dataset::MASK_UNLABELLED;
            } else if inside(&HOLE, v, u) {
                depth[i] = 0;
            }
        }
    }
    LabelledFrame::new(
        Meta::new(Intrinsics::kinect_640x480()),
        w,
        h,
        depth,
        Some(mask),
    )
    .unwrap()
}

fn write_constructed(dir: &Path, frames: usize) {
    let f = constructed_frame();
    for k in 0..frames {
        dataset::write_frame(&dir.join(format!("f{k}")), &f).unwrap();
    }
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn roc_and_auc_of_a_constructed_dataset_are_exact() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    write_constructed(&data, 2);
    let out = dir.path().join("sweep");
    let o = landsim(&[
        "sweep",
        data.to_str().unwrap(),
        "--methods",
        "a2",
        "--thresholds",
        "50:350:150",
        "--growth",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let j = json(&out.join("sweep.json"));
    assert_eq!(j["labelled_frames"], 2);
    assert_eq!(j["thresholds_mm"], serde_json::json!([50.0, 200.0, 350.0]));
    let m = &j["methods"][0];
    assert_eq!(m["method"], "a2");
    let all = 640 * 480u64;
    let (bx, mis, bump, unl, hole) = (
        area(&BOX),
        area(&MISLABELLED),
        area(&BUMP),
        area(&UNLABELLED),
        area(&HOLE),
    );
    let plain = all - bx - mis - bump - unl - hole;
    // Two identical frames: every count doubles.
    // (tp, fn, fp, tn) at T = 50 (bump off the floor), 200 (bump on), 350 (box on too).
    let expected = [
        (plain, bump, mis, bx),
        (plain + bump, 0, mis, bx),
        (plain + bump, 0, mis + bx, 0),
    ];
    let mut points = Vec::new();
    for (row, &(tp, fn_, fp, tn)) in m["roc"].as_array().unwrap().iter().zip(&expected) {
        let c = &row["confusion"];
        assert_eq!(
            (
                c["tp"].as_u64(),
                c["fn_"].as_u64(),
                c["fp"].as_u64(),
                c["tn"].as_u64()
            ),
            (Some(2 * tp), Some(2 * fn_), Some(2 * fp), Some(2 * tn)),
            "at {}",
            row["threshold_mm"]
        );
        let tdr = tp as f64 / (tp + fn_) as f64;
        let fdr = fp as f64 / (fp + tn) as f64;
        let acc = (tp + tn) as f64 / (tp + fn_ + fp + tn) as f64;
        assert!((row["tdr"].as_f64().unwrap() - tdr).abs() < 1e-12);
        assert!((row["fdr"].as_f64().unwrap() - fdr).abs() < 1e-12);
        assert!((row["accuracy"].as_f64().unwrap() - acc).abs() < 1e-12);
        points.push((fdr, tdr, acc));
    }
    // Trapezoids over (0,0), the points sorted by FDR, (1,1).
    let mut curve = vec![(0.0, 0.0)];
    curve.extend(points.iter().map(|p| (p.0, p.1)));
    curve.push((1.0, 1.0));
    curve.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let auc: f64 = curve
        .windows(2)
        .map(|w| (w[1].0 - w[0].0) * (w[1].1 + w[0].1) / 2.0)
        .sum();
    let fdr_low = mis as f64 / (mis + bx) as f64;
    let tdr_50 = plain as f64 / (plain + bump) as f64;
    let by_hand = fdr_low * tdr_50 / 2.0 + (1.0 - fdr_low) * (1.0 + 1.0) / 2.0;
    assert!((auc - by_hand).abs() < 1e-12, "{auc} vs {by_hand}");
    assert!((m["auc"].as_f64().unwrap() - auc).abs() < 1e-12);
    // T = 200 has the highest accuracy: the bump is floor, the box is not.
    assert_eq!(m["best_threshold_mm"], 200.0);
    assert!((m["best_accuracy"].as_f64().unwrap() - points[1].2).abs() < 1e-12);
    let frames = m["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 2);
    assert!((frames[0]["accuracy"].as_f64().unwrap() - points[1].2).abs() < 1e-12);
    assert!(
        frames[0]["fit_rms_mm"].as_f64().unwrap() < 1.0,
        "a flat floor fits exactly"
    );
    for f in [
        "roc.png",
        "accuracy.png",
        "frames.png",
        "a2/roc.csv",
        "a2/frames.csv",
        "a2/panels.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("a2/roc.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "header + one row per threshold");
    assert!(csv.lines().nth(2).unwrap().starts_with("200,"));
}

#[test]
fn the_sweep_is_reproducible_whatever_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    write_constructed(&data, 3);
    let run = |name: &str, jobs: &str| {
        let out = dir.path().join(name);
        let o = landsim(&[
            "sweep",
            data.to_str().unwrap(),
            "--methods",
            "a2,ransac,vdisp,a1",
            "--thresholds",
            "20:100:40",
            "--jobs",
            jobs,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        std::fs::read(out.join("sweep.json")).unwrap()
    };
    let a = run("one", "1");
    let b = run("two", "2");
    assert!(!a.is_empty());
    assert_eq!(a, b, "same inputs, same sweep.json");
}

#[test]
fn bad_ranges_methods_and_parameters_exit_2_with_a_reason() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    write_constructed(&data, 1);
    let d = data.to_str().unwrap();
    let out = dir.path().join("o");
    let o_ = out.to_str().unwrap();
    let cases: [(Vec<&str>, &str); 7] = [
        (
            vec!["sweep", d, "--thresholds", "100:20:10", "--out", o_],
            "greater than TO",
        ),
        (
            vec!["sweep", d, "--thresholds", "20:100:0", "--out", o_],
            "STEP must be > 0",
        ),
        (
            vec!["sweep", d, "--thresholds", "20:100:-5", "--out", o_],
            "STEP must be > 0",
        ),
        (
            vec!["sweep", d, "--thresholds", "20:100", "--out", o_],
            "FROM:TO:STEP",
        ),
        (
            vec!["sweep", d, "--methods", "a2,magic", "--out", o_],
            "unknown method `magic`",
        ),
        (
            vec![
                "sweep",
                "--landing",
                "scenarios/scenes",
                "--param",
                "detector.gain=1:2:1",
                "--out",
                o_,
            ],
            "unknown scenario key `detector.gain`; close matches:",
        ),
        (
            vec![
                "sweep",
                "--landing",
                "scenarios/scenes",
                "--param",
                "detector.threshold_mm=90:20:10",
                "--out",
                o_,
            ],
            "greater than TO",
        ),
    ];
    for (args, why) in cases {
        let o = Command::new(env!("CARGO_BIN_EXE_landsim"))
            .args(&args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(why), "{args:?}: {}", text(&o));
    }
    assert!(
        !out.join("sweep.json").exists(),
        "nothing written on bad input"
    );
}

fn read_all(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn a_dataset_scene_exports_the_same_bytes_twice_and_matches_the_geometry() {
    let dir = tempfile::tempdir().unwrap();
    let scene = repo("scenarios/datasets/smoke.toml");
    let export = |name: &str| {
        let out = dir.path().join(name);
        let o = landsim(&[
            "dataset",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        out
    };
    let a = export("a");
    let b = export("b");
    let files_a = read_all(&a);
    assert_eq!(files_a, read_all(&b), "byte-identical exports");
    // 6 frames × (depth.png, floor.png, meta.json) + frames.jsonl.
    assert_eq!(files_a.len(), 6 * 3 + 1);
    let index = std::fs::read_to_string(a.join("frames.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = index
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 6);
    assert_eq!(lines[0]["frame"], "frame_0000");
    assert_eq!(lines[0]["scene"], "smoke");
    assert_eq!(lines[0]["seed"], 5);
    assert_eq!(lines[0]["intrinsics"]["fx"], 145.0);
    // 0.4 m/s, 0.25 s per frame: frame 2 is 0.2 m along +x, 0.5 m up, pitched 28° down.
    let p = &lines[2]["camera_position_m"];
    assert!((p[0].as_f64().unwrap() - 0.2).abs() < 1e-9, "{p}");
    assert!((p[2].as_f64().unwrap() - 0.5).abs() < 1e-9, "{p}");
    assert!((lines[2]["camera_pitch_down_deg"].as_f64().unwrap() - 28.0).abs() < 1e-6);
    assert!(lines[2]["camera_roll_deg"].as_f64().unwrap().abs() < 1e-6);

    let frames = dataset::list_frames(&a).unwrap();
    assert_eq!(frames.len(), 6);
    let f = dataset::read_frame(&frames[0]).unwrap();
    assert_eq!((f.width, f.height), (160, 120));
    let capture = f.meta.capture.as_ref().expect("capture record");
    assert_eq!(capture.scene, "smoke");
    let mask = f.floor.as_ref().unwrap();
    assert!(mask.contains(&dataset::MASK_FLOOR));
    assert!(
        mask.contains(&dataset::MASK_NOT_FLOOR),
        "the box or the pit is in view"
    );
    // The floor along the optical axis: z = h / sin(pitch) = 0.5 / sin 28° = 1.065 m.
    let z = 0.5 / 28f64.to_radians().sin() * 1000.0;
    let (cu, cv) = (80usize, 60usize);
    let mut near = Vec::new();
    for v in cv - 2..=cv + 2 {
        for u in cu - 2..=cu + 2 {
            let i = v * 160 + u;
            if mask[i] == dataset::MASK_FLOOR && f.depth[i] != 0 {
                near.push(f64::from(f.depth[i]));
            }
        }
    }
    assert!(near.len() > 10, "floor readings at the image centre");
    let mean = near.iter().sum::<f64>() / near.len() as f64;
    assert!(
        (mean - z).abs() < 0.02 * z,
        "centre depth {mean:.0} mm vs {z:.0} mm"
    );
}

#[test]
fn an_existing_folder_that_is_not_a_dataset_is_not_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("precious");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "keep me").unwrap();
    let scene = repo("scenarios/datasets/smoke.toml");
    let o = landsim(&[
        "dataset",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("not a landsim dataset"), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "keep me"
    );
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[path]\nwaypoints_m = [[0, 0]]\n").unwrap();
    let o = landsim(&[
        "dataset",
        bad.to_str().unwrap(),
        "--out",
        dir.path().join("x").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("bad.toml:2:1: path.waypoints_m"),
        "{}",
        text(&o)
    );
}

/// A small companion scene: bare floor, a 160×120 camera, a 6 s search budget.
const SMALL_LANDING: &str = r#"
name = "small_landing"
seed = 1

[sensors.depth_camera]
width = 160
height = 120
fx = 145.0
fy = 145.0

[companion]
search_altitude_m = 2.0
budget_s = 6.0

[expect]
outcome = "landed"
time_limit_s = 90.0
"#;

#[test]
fn the_landing_sweep_counts_refusals_and_landings_per_value() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("small_landing.toml");
    std::fs::write(&scene, SMALL_LANDING).unwrap();
    let out = dir.path().join("landing");
    // A fit RMS limit of 0.5 mm rejects every frame (the companion refuses and lands back
    // at home); 60.5 mm accepts the floor.
    let o = landsim(&[
        "sweep",
        "--landing",
        scene.to_str().unwrap(),
        "--param",
        "companion.max_fit_rms_mm=0.5:60.5:60",
        "--seeds",
        "1",
        "--renderer",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let j = json(&out.join("landing.json"));
    assert_eq!(j["param"], "companion.max_fit_rms_mm");
    let values = j["values"].as_array().unwrap();
    assert_eq!(values.len(), 2);
    let strict = &values[0];
    assert_eq!(strict["value"], 0.5);
    assert_eq!(strict["runs"], 1);
    assert_eq!(strict["refusals"], 1, "{strict}");
    let normal = &values[1];
    assert_eq!(normal["refusals"], 0, "{normal}");
    assert_eq!(normal["unsafe_touchdowns"], 0);
    assert_eq!(normal["landed"], 1, "{normal}");
    assert_eq!(normal["success_rate"], 1.0);
    let t = normal["mean_time_to_land_s"].as_f64().unwrap();
    assert!(t > 5.0 && t < 90.0, "{t}");
    // Refusing costs the search budget: the strict run lands later, if at all.
    if let Some(ts) = strict["mean_time_to_land_s"].as_f64() {
        assert!(ts > t, "{ts} vs {t}");
    }
    for f in ["landing.png", "landing.csv"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert!(out
        .join("runs/companion.max_fit_rms_mm=0.5/small_landing-seed1/result.json")
        .is_file());
    let ci = &normal["success_ci95"];
    assert!(
        ci[0].as_f64().unwrap() < 1.0 && ci[1].as_f64().unwrap() > 0.99,
        "{ci}"
    );

    // A grid of two keys by dotted path, with gates: the strict fit limit refuses, so
    // `refusal==0` fails and the exit code says so.
    let grid = dir.path().join("grid");
    let o = landsim(&[
        "sweep",
        "--landing",
        scene.to_str().unwrap(),
        "--param",
        "companion.max_fit_rms_mm=0.5:60.5:60",
        "--param",
        "vehicle.params.LAND_SPEED=50:50:10",
        "--require",
        "refusal==0",
        "--require",
        "unsafe==0",
        "--renderer",
        "cpu",
        "--out",
        grid.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("gate FAILED: refusal==0 fails at companion.max_fit_rms_mm=0.5,vehicle.params.LAND_SPEED=50"), "{}", text(&o));
    let j = json(&grid.join("landing.json"));
    assert_eq!(j["params"].as_array().unwrap().len(), 2);
    assert_eq!(j["values"].as_array().unwrap().len(), 2);
    assert_eq!(j["gate_failures"].as_array().unwrap().len(), 1, "{j}");
    assert!(grid.join("landing.png").is_file());
    for (bad, why) in [
        (
            vec![
                "--param",
                "companion.max_fit_rms_mm=0.5:60.5:60",
                "--require",
                "success>>1",
            ],
            "--require",
        ),
        (
            vec!["--param", "companion.consistent_frame=2:3:1"],
            "companion.consistent_frames",
        ),
        (
            vec!["--param", "companion.consistent_frames=0:1:1"],
            "consistent_frames",
        ),
    ] {
        let mut args = vec![
            "sweep",
            "--landing",
            scene.to_str().unwrap(),
            "--out",
            grid.to_str().unwrap(),
        ];
        args.extend(bad);
        let o = landsim(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(why), "{args:?}: {}", text(&o));
    }
}

#[test]
fn a_flown_scenario_gives_down_facing_frames_with_the_vehicle_attitude() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("small_landing.toml");
    std::fs::write(&scene, SMALL_LANDING).unwrap();
    let out = dir.path().join("frames");
    let o = landsim(&[
        "dataset",
        scene.to_str().unwrap(),
        "--frames",
        "4",
        "--every",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let index = std::fs::read_to_string(out.join("frames.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = index
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    for (l, path) in lines.iter().zip(dataset::list_frames(&out).unwrap()) {
        let att = &l["vehicle_attitude_rpy_deg"];
        let (roll, pitch) = (att[0].as_f64().unwrap(), att[1].as_f64().unwrap());
        assert!(roll.abs() < 20.0 && pitch.abs() < 20.0, "{att}");
        // Looking down from under a nearly level vehicle.
        assert!(l["camera_pitch_down_deg"].as_f64().unwrap() > 65.0, "{l}");
        let h = l["camera_height_m"].as_f64().unwrap();
        assert!(h >= 1.0, "frames only from 1 m up: {h}");
        // Bare floor: the centre pixel's optical-axis depth is the height over the cosine
        // of the tilt from straight down.
        let f = dataset::read_frame(&path).unwrap();
        let tilt = (90.0 - l["camera_pitch_down_deg"].as_f64().unwrap()).to_radians();
        let z = 1000.0 * h / tilt.cos();
        let centre = f64::from(f.depth[60 * 160 + 80]);
        assert!(
            (centre - z).abs() < 0.03 * z + 10.0,
            "{centre} mm vs {z:.0} mm"
        );
        assert!(f
            .floor
            .as_ref()
            .unwrap()
            .iter()
            .all(|&m| m == dataset::MASK_FLOOR));
    }
    // lz-attitude sweeps these frames; on forward frames it has no attitude and exits 2.
    let sw = dir.path().join("sw");
    let o = landsim(&[
        "sweep",
        out.to_str().unwrap(),
        "--methods",
        "lz,lz-attitude",
        "--thresholds",
        "30:60:30",
        "--out",
        sw.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let j = json(&sw.join("sweep.json"));
    assert!(
        j["methods"][1]["best_tdr"].as_f64().unwrap() > 0.9,
        "{}",
        j["methods"][1]
    );
    let smoke = dir.path().join("smoke");
    let o = landsim(&[
        "dataset",
        repo("scenarios/datasets/smoke.toml").to_str().unwrap(),
        "--frames",
        "1",
        "--out",
        smoke.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = landsim(&[
        "sweep",
        smoke.to_str().unwrap(),
        "--methods",
        "lz-attitude",
        "--out",
        dir.path().join("sw2").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("has no vehicle attitude"), "{}", text(&o));
}
