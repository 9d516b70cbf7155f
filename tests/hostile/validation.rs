//! Hostile validation probes: absurd numbers in a scenario or on the command line are exit 2
//! before any work, with a message naming the file, line and column and the field (or the
//! flag) and the range expected; an empty scenario is refused; nothing panics or hangs.
//!
//! Every binary run is spawned with a kill timeout, so a regression (the 1e12 s wait that
//! used to run forever, the `--speedup 1e-308` that used to hang) fails instead of hanging.

use crate::bounded::s;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Longest any refused input may take to be refused (a debug build, a busy machine).
const LIMIT: Duration = Duration::from_secs(60);

/// Runs `landsim ARGS` with a kill timeout; returns (exit code, stderr).
fn landsim(args: &[&str]) -> (i32, String) {
    let done = crate::bounded::landsim(None, args, LIMIT);
    (done.code.unwrap_or(-1), done.stderr)
}

/// Writes `text` as `name` in `dir` and runs `landsim run` on it with a fresh `--out`.
/// Asserts that nothing was written there.
fn run_scenario(dir: &Path, name: &str, text: &str) -> (i32, String) {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let out = dir.join(format!("{name}.out"));
    let r = landsim(&["run", s(&path), "--out", s(&out)]);
    assert!(
        !out.join("result.json").exists(),
        "a refused scenario writes no result"
    );
    r
}

/// Asserts exit 2 and that stderr names each of `parts`.
fn assert_refused((code, err): (i32, String), parts: &[&str]) {
    assert_eq!(code, 2, "expected exit 2: {err}");
    for p in parts {
        assert!(err.contains(p), "the message names {p:?}: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

const ARM: &str = "[[mission]]\nstep = \"arm\"\n";

#[test]
fn an_empty_scenario_is_refused_no_mission_no_companion() {
    let dir = tempfile::tempdir().unwrap();
    let r = run_scenario(dir.path(), "empty.toml", "");
    assert_refused(
        r,
        &["empty.toml:1:1", "mission", "no mission, no companion"],
    );
    // A world with nothing to fly is refused just the same, pointing at the file's start.
    let world = "seed = 2\n[[world.obstacles]]\nkind = \"box\"\ncenter_m = [3, 0, 0.5]\nsize_m = [1, 1, 1]\n";
    let r = run_scenario(dir.path(), "world.toml", world);
    assert_refused(r, &["world.toml:1:1", "no mission, no companion"]);
}

#[test]
fn serve_accepts_a_scenario_that_only_describes_the_world() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("world.toml");
    std::fs::write(
        &path,
        "[[world.obstacles]]\nkind = \"box\"\ncenter_m = [3, 0, 0.5]\nsize_m = [1, 1, 1]\n",
    )
    .unwrap();
    let out = dir.path().join("serve");
    let (code, err) = landsim(&[
        "serve",
        s(&path),
        "--mavlink",
        "tcpin:127.0.0.1:0",
        "--speedup",
        "20",
        "--duration",
        "1",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "serve flies a world-only scenario: {err}");
    assert!(out.join("result.json").exists());
}

#[test]
fn a_huge_search_centre_is_refused_at_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = "[sensors.depth_camera]\n\n[companion]\nsearch_center_m = [1e308, 0.0]\n";
    let r = run_scenario(dir.path(), "far.toml", text);
    assert_refused(
        r,
        &[
            "far.toml:4:1",
            "companion.search_center_m",
            "10000",
            "1e308",
        ],
    );
}

#[test]
fn a_search_grid_of_millions_of_points_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text =
        "[sensors.depth_camera]\n[companion]\nsearch_radius_m = 1000\nsearch_step_m = 0.01\n";
    let r = run_scenario(dir.path(), "grid.toml", text);
    assert_refused(r, &["grid.toml:", "companion.search_radius_m", "10000"]);
}

#[test]
fn a_bottomless_pit_is_refused_at_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let text =
        format!("{ARM}\n[[world.pits]]\ncenter_m = [5, 0]\nsize_m = [1, 1]\ndepth_m = 1e308\n");
    let r = run_scenario(dir.path(), "pit.toml", &text);
    assert_refused(r, &["pit.toml:7:1", "world.pits[0].depth_m", "(0, 1000] m"]);
}

#[test]
fn endless_waits_and_time_limits_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let wait = format!("{ARM}\n[[mission]]\nstep = \"wait\"\nduration_s = 1e12\n");
    let r = run_scenario(dir.path(), "wait.toml", &wait);
    assert_refused(
        r,
        &["wait.toml:6:1", "mission[1].duration_s", "86400", "1e12"],
    );
    let limit = format!("{ARM}\n[expect]\ntime_limit_s = 1e9\n");
    let r = run_scenario(dir.path(), "limit.toml", &limit);
    assert_refused(r, &["limit.toml:5:1", "expect.time_limit_s", "86400"]);
    let hover = format!("{ARM}\n[[mission]]\nstep = \"hover\"\nduration_s = inf\n");
    let r = run_scenario(dir.path(), "hover.toml", &hover);
    assert_refused(r, &["hover.toml:6:1", "mission[1].duration_s", "got inf"]);
}

#[test]
fn out_of_range_positions_sizes_and_angles_are_refused_with_their_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "[[world.obstacles]]\nkind = \"box\"\ncenter_m = [2e4, 0, 0.5]\nsize_m = [1, 1, 1]\n",
            "world.obstacles[0].center_m",
        ),
        (
            "[[world.obstacles]]\nkind = \"cylinder\"\ncenter_m = [3, 0, 0.5]\nradius_m = 5000\nlength_m = 1\n",
            "world.obstacles[0].radius_m",
        ),
        (
            "[[world.obstacles]]\nkind = \"box\"\ncenter_m = [3, 0, 0.5]\nsize_m = [1, 1, 1]\nrpy_deg = [0, nan, 0]\n",
            "world.obstacles[0].rpy_deg",
        ),
        (
            "[[world.sun_patches]]\ncenter_m = [0, 0]\nsize_m = [1, 1]\nirradiance_w_m2 = 1e9\n",
            "world.sun_patches[0].irradiance_w_m2",
        ),
        (
            "[vehicle]\nstart_yaw_deg = 1e300\n",
            "vehicle.start_yaw_deg",
        ),
        (
            "[[mission]]\nstep = \"goto\"\nposition_m = [0, -1e6, 2]\n",
            "mission[1].position_m",
        ),
        (
            "[expect]\ntouchdown_within = { center_m = [0, 0], radius_m = inf }\n",
            "expect.touchdown_within.radius_m",
        ),
        ("[home]\nlatitude_deg = 0\nlongitude_deg = 0\naltitude_m = -inf\n", "home.altitude_m"),
    ];
    for (i, (body, field)) in cases.iter().enumerate() {
        let name = format!("case{i}.toml");
        let r = run_scenario(dir.path(), &name, &format!("{ARM}\n{body}"));
        assert_refused(r, &[&format!("{name}:"), field, "expected a value in"]);
    }
    let r = run_scenario(
        dir.path(),
        "params.toml",
        &format!("{ARM}\n[vehicle.params]\nLAND_SPEED = inf\n"),
    );
    assert_refused(
        r,
        &["params.toml:5:1", "vehicle.params.LAND_SPEED", "not finite"],
    );
}

#[test]
fn a_parm_file_value_that_is_not_finite_names_its_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("tuned.parm"),
        "LAND_SPEED 50\nLAND_SPEED nan\n",
    )
    .unwrap();
    let text = format!("[vehicle]\nparm_file = \"tuned.parm\"\n{ARM}");
    let r = run_scenario(dir.path(), "parm.toml", &text);
    assert_eq!(
        r.1.matches("tuned.parm").count(),
        1,
        "the parm file is named once: {}",
        r.1
    );
    assert_refused(r, &["tuned.parm:2", "LAND_SPEED", "not finite"]);
}

#[test]
fn suite_with_absurd_seed_counts_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.toml"), ARM).unwrap();
    let out = dir.path().join("out");
    for seeds in ["18446744073709551615", "1000000000", "0", "-1", "1e3"] {
        let flag = format!("--seeds={seeds}");
        let r = landsim(&["suite", s(dir.path()), &flag, "--out", s(&out)]);
        assert_refused(r, &["--seeds"]);
        assert!(!out.exists(), "--seeds {seeds}: nothing is written");
    }
    let r = landsim(&["suite", s(dir.path()), "--seeds", "10001"]);
    assert_refused(r, &["--seeds", "1..=10000"]);
}

#[test]
fn serve_with_a_vanishing_speedup_is_refused_not_hung() {
    let scenario = repo("scenarios/scenes/land_10m.toml");
    for speedup in ["1e-308", "0", "NaN", "inf", "1e6"] {
        let r = landsim(&["serve", s(&scenario), "--speedup", speedup]);
        assert_refused(r, &["--speedup", "[0.01, 1000]"]);
    }
    let r = landsim(&["serve", s(&scenario), "--duration", "1e12"]);
    assert_refused(r, &["--duration", "86400"]);
    let r = landsim(&["serve", s(&scenario), "--home", "NaN,149,584"]);
    assert_refused(r, &["--home", "LAT"]);
}

#[test]
fn detect_lz_attitude_refuses_a_nan_attitude() {
    // The flag is refused while parsing, before the frame is even opened.
    let frame = "/nonexistent/frame.png";
    for (roll, pitch, flag) in [
        ("NaN", "0", "--roll-deg"),
        ("0", "nan", "--pitch-deg"),
        ("inf", "0", "--roll-deg"),
        ("0", "-inf", "--pitch-deg"),
        ("720", "0", "--roll-deg"),
    ] {
        let r = landsim(&[
            "detect",
            frame,
            "--method",
            "lz-attitude",
            "--roll-deg",
            roll,
            "--pitch-deg",
            pitch,
        ]);
        assert_refused(r, &[flag]);
    }
}

#[test]
fn every_numeric_flag_refuses_non_finite_and_out_of_range_values() {
    let scenario = repo("scenarios/scenes/land_10m.toml");
    let sc = s(&scenario);
    let cases: &[(&[&str], &str)] = &[
        (
            &["render", sc, "--at", "1e300", "--out", "/nonexistent/o"],
            "--at",
        ),
        (
            &["render", sc, "--at", "NaN", "--out", "/nonexistent/o"],
            "--at",
        ),
        (
            &["detect", "/nonexistent/f.png", "--threshold", "inf"],
            "--threshold",
        ),
        (
            &["detect", "/nonexistent/f.png", "--depth-scale", "0"],
            "--depth-scale",
        ),
        (&["detect", "/nonexistent/f.png", "--fx", "NaN"], "--fx"),
        (&["detect", "/nonexistent/f.png", "--cy", "inf"], "--cy"),
        (
            &["eval", "/nonexistent", "--threshold", "NaN"],
            "--threshold",
        ),
        (
            &["eval", "/nonexistent", "--min-mean-iou", "2"],
            "--min-mean-iou",
        ),
        (
            &["dataset", sc, "--frames", "0", "--out", "/nonexistent/o"],
            "--frames",
        ),
        (
            &[
                "dataset",
                sc,
                "--frames",
                "99999999999",
                "--out",
                "/nonexistent/o",
            ],
            "--frames",
        ),
        (
            &["dataset", sc, "--every", "NaN", "--out", "/nonexistent/o"],
            "--every",
        ),
        (&["sweep", "/nonexistent", "--growth", "NaN"], "--growth"),
        (&["sweep", "/nonexistent", "--jobs", "0"], "--jobs"),
        (
            &["sweep", "--landing", "/nonexistent", "--clearance", "inf"],
            "--clearance",
        ),
        (
            &[
                "sweep",
                "--landing",
                "/nonexistent",
                "--seeds",
                "18446744073709551615",
            ],
            "--seeds",
        ),
        (
            &["sweep", "/nonexistent", "--thresholds", "1:1e12:1e-3"],
            "--thresholds",
        ),
        (&["suite", "/nonexistent", "--jobs", "100000"], "--jobs"),
        (&["bench", "--repeats", "0"], "--repeats"),
        (&["run", sc, "--seed=-1"], "--seed"),
        (&["run", sc, "--seed", "1.5"], "--seed"),
    ];
    for (args, flag) in cases {
        let r = landsim(args);
        assert_refused(r, &[flag]);
    }
}

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

#[test]
fn every_library_scenario_dataset_scene_and_fixture_still_loads() {
    let mut loaded = 0;
    for entry in std::fs::read_dir(repo("scenarios/scenes")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            scenarios::format::load(&p).unwrap_or_else(|e| panic!("{e}"));
            loaded += 1;
        }
    }
    for entry in std::fs::read_dir(repo("scenarios/datasets")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            scenarios::dataset::scene::load_scene(&p).unwrap_or_else(|e| panic!("{e}"));
            loaded += 1;
        }
    }
    assert!(loaded >= 21, "{loaded} library files");
}

/// A scenario with many numeric fields; `@N` marks the N-th slot a test fills.
const TEMPLATE: &str = r#"
seed = 4
[vehicle]
start_position_m = [@0, @1, @2]
start_yaw_deg = @3
[vehicle.params]
LAND_SPEED = @4
[world.ground]
friction = @5
slope_deg = @6
[[world.obstacles]]
kind = "box"
center_m = [@7, 3.0, 0.5]
size_m = [@8, 1.0, 1.0]
rpy_deg = [0.0, 0.0, @9]
[[world.obstacles]]
kind = "cylinder"
center_m = [-3.0, 0.0, 0.5]
radius_m = @10
length_m = @11
[[world.pits]]
center_m = [6.0, @12]
size_m = [1.0, 1.0]
depth_m = @13
[[world.sun_patches]]
center_m = [0.0, 0.0]
size_m = [2.0, 2.0]
irradiance_w_m2 = @14
[[mission]]
step = "arm"
[[mission]]
step = "takeoff"
altitude_m = @15
timeout_s = @16
[[mission]]
step = "goto"
position_m = [@17, 0.0, 2.0]
tolerance_m = @18
[[mission]]
step = "hover"
duration_s = @19
[[mission]]
step = "wait"
duration_s = @20
[[mission]]
step = "land"
timeout_s = @21
[home]
latitude_deg = @22
longitude_deg = 149.0
altitude_m = @23
[expect]
time_limit_s = @24
max_touchdown_vertical_speed_mps = @25
disarmed_within_s = @26
min_obstacle_clearance_m = @27
touchdown_within = { center_m = [@28, 0.0], radius_m = @29 }
"#;

/// A valid value for every slot of [`TEMPLATE`].
const VALID: [f64; 30] = [
    0.0, 0.0, 0.0, 0.0, 50.0, 0.8, 0.0, 3.0, 1.0, 10.0, 0.3, 1.0, 0.0, 0.5, 500.0, 2.0, 30.0, 1.0,
    0.3, 2.0, 1.0, 60.0, -35.0, 584.0, 120.0, 0.6, 3.0, 0.2, 0.0, 1.0,
];

/// `value` as a TOML float (`nan`, `inf`, `-inf`, `1e308`, …).
fn toml_float(value: f64) -> String {
    if value.is_nan() {
        "nan".to_string()
    } else if value.is_infinite() {
        if value > 0.0 { "inf" } else { "-inf" }.to_string()
    } else {
        format!("{value:e}")
    }
}

fn fill(values: &[f64; 30]) -> String {
    let mut text = TEMPLATE.to_string();
    // Highest slot first, so `@1` does not eat the start of `@12`.
    for (i, v) in values.iter().enumerate().rev() {
        text = text.replace(&format!("@{i}"), &toml_float(*v));
    }
    text
}

fn hostile_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        proptest::num::f64::ANY,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e308),
        Just(-1e308),
        Just(0.0),
        Just(-0.0),
        -2e4..2e4f64,
        -1e6..1e6f64,
    ]
}

#[test]
fn the_template_with_valid_values_loads() {
    let text = fill(&VALID);
    scenarios::format::parse(Path::new("fuzz.toml"), &text).unwrap_or_else(|e| panic!("{e}"));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Any number in any field (or three at once) is either accepted, finite, or refused with
    /// a message that locates it; never a panic.
    #[test]
    fn random_numbers_in_random_fields_are_accepted_or_located(
        edits in proptest::collection::vec((0usize..30, hostile_number()), 1..4)
    ) {
        let mut values = VALID;
        for (slot, v) in &edits {
            values[*slot] = *v;
        }
        let text = fill(&values);
        match scenarios::format::parse(Path::new("fuzz.toml"), &text) {
            Ok(_) => {
                for (slot, _) in &edits {
                    let v = values[*slot];
                    prop_assert!(v.is_finite(), "slot {} accepted {}", slot, v);
                }
            }
            Err(e) => {
                prop_assert!(e.at.is_some(), "no line and column: {}", e);
                prop_assert!(e.field.is_some(), "no field: {}", e);
                prop_assert!(e.to_string().starts_with("fuzz.toml:"), "{}", e);
            }
        }
    }
}
