//! The shipped foundation scenarios fly and pass, and runs are deterministic: the same seed
//! gives an identical `result.json` (apart from wall-clock fields) and trajectory hash, another
//! seed a different hash.

use std::path::{Path, PathBuf};
use std::process::Command;

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/scenes")
        .join(name)
}

/// Runs `landsim run` and returns (exit code, parsed result.json).
fn run(scenario: &Path, out: &Path, seed: Option<u64>) -> (i32, serde_json::Value) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_landsim"));
    cmd.arg("run").arg(scenario).arg("--out").arg(out);
    if let Some(seed) = seed {
        cmd.arg("--seed").arg(seed.to_string());
    }
    let output = cmd.output().expect("landsim runs");
    let text = std::fs::read_to_string(out.join("result.json")).unwrap_or_else(|e| {
        panic!(
            "no result.json ({e}); stderr: {}",
            String::from_utf8_lossy(&output.stderr)
        )
    });
    (
        output.status.code().unwrap_or(-1),
        serde_json::from_str(&text).expect("result.json is JSON"),
    )
}

fn check<'a>(result: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    result["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("check {name} missing in {result}"))
}

#[test]
fn land_10m_touches_down_gently_and_disarms() {
    let dir = tempfile::tempdir().unwrap();
    let (code, r) = run(&scene("land_10m.toml"), dir.path(), None);
    assert_eq!(code, 0, "{r:#}");
    assert_eq!(r["outcome"], "landed");
    let vz = r["touchdown"]["vertical_speed_mps"].as_f64().unwrap();
    assert!(vz > 0.0 && vz <= 0.6, "touchdown vertical speed {vz}");
    let disarm = check(&r, "disarmed_within_s");
    assert!(disarm["passed"].as_bool().unwrap());
    assert!(disarm["value"].as_f64().unwrap() <= 3.0);
    for file in ["trajectory.csv", "flight.png", "topdown.png"] {
        assert!(dir.path().join(file).is_file(), "{file} written");
    }
}

#[test]
fn hover_gusts_holds_position_and_altitude() {
    let dir = tempfile::tempdir().unwrap();
    let (code, r) = run(&scene("hover_gusts.toml"), dir.path(), None);
    assert_eq!(code, 0, "{r:#}");
    let h = check(&r, "hover_horizontal_rms_max_m")["value"]
        .as_f64()
        .unwrap();
    let v = check(&r, "hover_altitude_rms_max_m")["value"]
        .as_f64()
        .unwrap();
    assert!(h < 0.3, "horizontal RMS {h}");
    assert!(v < 0.1, "altitude RMS {v}");
}

/// result.json without its wall-clock fields.
fn without_wall_clock(mut r: serde_json::Value) -> serde_json::Value {
    let obj = r.as_object_mut().unwrap();
    obj.remove("wall_time_s");
    obj.remove("real_time_factor");
    r
}

#[test]
fn same_seed_is_bit_identical_and_another_seed_differs() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scene("hover_gusts.toml");
    let (_, a) = run(&scenario, &dir.path().join("a"), Some(7));
    let (_, b) = run(&scenario, &dir.path().join("b"), Some(7));
    let (_, c) = run(&scenario, &dir.path().join("c"), Some(8));
    assert_eq!(a["trajectory_sha256"], b["trajectory_sha256"]);
    assert_eq!(without_wall_clock(a.clone()), without_wall_clock(b));
    let csv_a = std::fs::read(dir.path().join("a/trajectory.csv")).unwrap();
    let csv_b = std::fs::read(dir.path().join("b/trajectory.csv")).unwrap();
    assert_eq!(csv_a, csv_b, "trajectory files are byte-identical");
    assert_ne!(a["trajectory_sha256"], c["trajectory_sha256"]);
}

#[test]
fn a_failed_check_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("strict.toml");
    let text = std::fs::read_to_string(scene("land_10m.toml"))
        .unwrap()
        .replace(
            "max_touchdown_vertical_speed_mps = 0.6",
            "max_touchdown_vertical_speed_mps = 0.01",
        );
    std::fs::write(&path, text).unwrap();
    let (code, r) = run(&path, &dir.path().join("out"), None);
    assert_eq!(code, 1);
    assert_eq!(r["passed"], false);
    assert_eq!(
        check(&r, "max_touchdown_vertical_speed_mps")["passed"],
        false
    );
}

#[test]
fn the_tlog_holds_the_mavlink_stream() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let status = Command::new(env!("CARGO_BIN_EXE_landsim"))
        .args([
            "run",
            scene("land_10m.toml").to_str().unwrap(),
            "--tlog",
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let bytes = std::fs::read(out.join("flight.tlog")).unwrap();
    // Each record: 8-byte big-endian timestamp, then a MAVLink 2 packet starting with 0xFD.
    assert!(bytes.len() > 1000);
    assert_eq!(bytes[8], 0xFD, "first packet is MAVLink 2");
    let t0 = u64::from_be_bytes(bytes[..8].try_into().unwrap());
    assert!(
        t0 >= 1_767_225_600_000_000,
        "timestamps are on the sim epoch"
    );
}

#[test]
fn rendering_only_the_frames_the_companion_reads_does_not_change_the_flight() {
    use scenarios::runner::{RunOptions, Runner};
    let scenario = scenarios::format::load(&scene("desk_edge.toml")).expect("scenario loads");
    let fly = |every: bool| {
        let mut runner = Runner::new(&scenario, &RunOptions::default()).expect("runner");
        runner.render_every_frame(every);
        runner.run_to_end().expect("flies").result
    };
    let (lazy, every) = (fly(false), fly(true));
    assert!(lazy.passed, "desk_edge passes");
    assert_eq!(lazy.trajectory_sha256, every.trajectory_sha256);
    assert_eq!(lazy.landing_point_m, every.landing_point_m);
    assert_eq!(lazy.events.len(), every.events.len());
}

#[test]
fn a_wpl_mission_file_is_flown_in_auto_and_lands_at_its_last_waypoint() {
    let dir = tempfile::tempdir().unwrap();
    let wpl = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/square.waypoints");
    let scenario = dir.path().join("wpl.toml");
    std::fs::write(
        &scenario,
        format!(
            "mission_file = {:?}\n[expect]\noutcome = \"landed\"\ntime_limit_s = 60.0\n\
             touchdown_within = {{ center_m = [4.0, 4.0], radius_m = 1.5 }}\n",
            wpl.display().to_string()
        ),
    )
    .unwrap();
    let (code, result) = run(&scenario, &dir.path().join("out"), None);
    assert_eq!(code, 0, "{result}");
    assert_eq!(result["outcome"], "landed", "{result}");
    let events = result["events"].to_string();
    assert!(events.contains("Reached command #3"), "{events}");
}
