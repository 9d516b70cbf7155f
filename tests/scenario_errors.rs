//! Bad scenario files are refused before anything runs: exit code 2 and a message that names
//! the file, line and column, the field, and what was expected.

use std::path::Path;
use std::process::Command;

fn landsim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_landsim"))
        .args(args)
        .output()
        .expect("the landsim binary runs")
}

/// Writes `text` as a scenario and runs `landsim run` on it; returns (exit code, stderr).
fn run_scenario(dir: &Path, text: &str) -> (i32, String) {
    let path = dir.join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let out_dir = dir.join("out");
    let out = landsim(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(
        !out_dir.join("result.json").exists(),
        "no result may be written for a refused scenario"
    );
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const MISSION: &str = "[[mission]]\nstep = \"arm\"\n";

#[test]
fn unknown_field_names_file_line_column_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("seed = 1\n[vehicle]\nstart_yaw_deg = 0\nmass = 2.0\n{MISSION}");
    let (code, err) = run_scenario(dir.path(), &text);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.toml:4:1"), "{err}");
    assert!(err.contains("mass"), "{err}");
}

#[test]
fn wrong_type_is_located() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("seed = \"one\"\n{MISSION}");
    let (code, err) = run_scenario(dir.path(), &text);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.toml:1:"), "{err}");
    assert!(err.contains("seed"), "{err}");
}

#[test]
fn negative_mass_is_refused_with_its_field() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("[vehicle.airframe]\nmass_kg = -2.4\n{MISSION}");
    let (code, err) = run_scenario(dir.path(), &text);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("vehicle.airframe.mass_kg"), "{err}");
    assert!(err.contains("bad.toml:2:1"), "{err}");
}

#[test]
fn misspelt_step_lists_the_known_steps() {
    let dir = tempfile::tempdir().unwrap();
    let text = "[[mission]]\nstep = \"arm\"\n\n[[mission]]\nstep = \"tkeoff\"\naltitude_m = 2\n";
    let (code, err) = run_scenario(dir.path(), text);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.toml:"), "{err}");
    assert!(err.contains("tkeoff"), "{err}");
    assert!(
        err.contains("takeoff"),
        "the message lists what was expected: {err}"
    );
}

#[test]
fn obstacle_with_negative_size_is_located() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{MISSION}\n[[world.obstacles]]\nkind = \"box\"\ncenter_m = [3, 0, 0.5]\nsize_m = [1, -1, 1]\n"
    );
    let (code, err) = run_scenario(dir.path(), &text);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("world.obstacles[0].size_m"), "{err}");
    assert!(err.contains("bad.toml:7:1"), "{err}");
}

#[test]
fn start_inside_an_obstacle_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{MISSION}\n[[world.obstacles]]\nname = \"crate\"\nkind = \"box\"\ncenter_m = [0, 0, 0.5]\nsize_m = [2, 2, 1]\n"
    );
    let (code, err) = run_scenario(dir.path(), &text);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("vehicle.start_position_m"), "{err}");
    assert!(err.contains("crate"), "the obstacle is named: {err}");
}

#[test]
fn takeoff_before_arm_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = "[[mission]]\nstep = \"takeoff\"\naltitude_m = 2\n";
    let (code, err) = run_scenario(dir.path(), text);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("mission[0]"), "{err}");
}

#[test]
fn missing_file_is_bad_input() {
    let out = landsim(&["run", "/nonexistent/scenario.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("scenario.toml"), "{err}");
}

#[test]
fn unknown_subcommand_is_usage_error() {
    let out = landsim(&["fly-to-the-moon"]);
    assert_eq!(out.status.code(), Some(2));
}

/// A propeller diameter that is not a size, or larger than the arm, is refused at its line.
#[test]
fn bad_propeller_diameters_are_located() {
    let dir = tempfile::tempdir().unwrap();
    for (value, expected) in [
        ("0.0", "expected a value in (0, 0.31]"),
        ("-0.254", "expected a value in (0, 0.31]"),
        ("0.5", "got 0.5"),
        ("nan", "got NaN"),
        ("inf", "got inf"),
    ] {
        let text = format!("{MISSION}[vehicle.airframe]\nprop_diameter_m = {value}\n");
        let (code, err) = run_scenario(dir.path(), &text);
        assert_eq!(code, 2, "{value}: {err}");
        assert!(err.contains("bad.toml:4:1"), "{value}: {err}");
        assert!(
            err.contains("vehicle.airframe.prop_diameter_m"),
            "{value}: {err}"
        );
        assert!(err.contains(expected), "{value}: {err}");
    }
    // The retired radius key says what replaces it.
    let text = format!("{MISSION}[vehicle.airframe]\nprop_radius_m = 0.127\n");
    let (code, err) = run_scenario(dir.path(), &text);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.toml:4:1"), "{err}");
    assert!(err.contains("prop_diameter_m = 0.254"), "{err}");
}

/// One focal length alone on a camera that is not 4:3 is refused at its line.
#[test]
fn one_focal_length_at_another_aspect_is_located() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{MISSION}[sensors.depth_camera]\nwidth = 640\nheight = 360\nfx = 500.0\n");
    let (code, err) = run_scenario(dir.path(), &text);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.toml:6:1"), "{err}");
    assert!(err.contains("sensors.depth_camera.fx"), "{err}");
    assert!(err.contains("given without fy"), "{err}");
}

/// `expect.fallback` needs a companion; an empty forbidden text would forbid every event.
#[test]
fn fallback_without_a_companion_and_empty_forbidden_texts_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (code, err) = run_scenario(
        dir.path(),
        &format!("{MISSION}[expect]\nfallback = false\n"),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.toml:4:1"), "{err}");
    assert!(err.contains("expect.fallback"), "{err}");
    let (code, err) = run_scenario(
        dir.path(),
        &format!("{MISSION}[expect]\nforbid_events = [\"x\", \"\"]\n"),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("expect.forbid_events"), "{err}");
    assert!(err.contains("entry 1 is empty"), "{err}");
}

#[test]
fn a_malformed_mission_file_is_refused_with_its_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("m.waypoints"),
        "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t0\t0\t0\t1\n1\t0\t3\t22\t0\t0\t0\t0\t0\t0\tfive\t1\n",
    )
    .unwrap();
    let (code, err) = run_scenario(dir.path(), "mission_file = \"m.waypoints\"\n");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("m.waypoints:3:"), "{err}");
    assert!(err.contains("ALT"), "{err}");
    // an item the vehicle cannot fly (LOCAL_NED frame) is refused at load, with its line
    std::fs::write(
        dir.path().join("m.waypoints"),
        "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t0\t0\t0\t1\n1\t0\t1\t16\t0\t0\t0\t0\t0\t0\t5\t1\n",
    )
    .unwrap();
    let (code, err) = run_scenario(dir.path(), "mission_file = \"m.waypoints\"\n");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("m.waypoints:3:"), "{err}");
    assert!(err.contains("UNSUPPORTED_FRAME"), "{err}");
    // and a mission_file with [[mission]] steps is ambiguous
    let (code, err) = run_scenario(
        dir.path(),
        &format!("mission_file = \"m.waypoints\"\n{MISSION}"),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("mission_file"), "{err}");
}
