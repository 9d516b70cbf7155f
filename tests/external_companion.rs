//! External companions in the loop through `landsim suite --companion`, end to end: the
//! built-in companion out of process (`landsim companion`) and the Python example
//! (`examples/python/land_here.py`) each fly `ground_only` and `desk_edge` twice with
//! identical trajectory hashes and pass the scenarios' checks; the out-of-process companion
//! lands where the in-process one does; a command that does not exist and a companion that
//! never registers are recorded, bounded, with the run still judged.
//!
//! Needs python3 with pymavlink, eclipse-zenoh, numpy and `landsim_client` (`ci/install-deps.sh`
//! installs them).

#[path = "support/serve.rs"]
mod serve;

use serde_json::Value;
use serve::{repo, require_python_module, wait_bounded};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// Every suite here ends well within this (each run's waits are bounded too).
const SUITE_LIMIT: Duration = Duration::from_secs(400);

/// A folder holding copies of the library's `ground_only` and `desk_edge`.
fn scenarios() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for name in ["ground_only", "desk_edge"] {
        std::fs::copy(
            repo(&format!("scenarios/scenes/{name}.toml")),
            dir.path().join(format!("{name}.toml")),
        )
        .unwrap();
    }
    dir
}

/// Runs `landsim suite DIR --out OUT EXTRA…` (bounded) and returns its output.
fn suite(dir: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_landsim"))
        .arg("suite")
        .arg(dir)
        .arg("--out")
        .arg(out)
        .args(["--jobs", "2"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("landsim runs");
    let stdout = child.stdout.take().unwrap();
    let stderr = child.stderr.take().unwrap();
    let read = |mut s: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = s.read_to_end(&mut v);
            v
        })
    };
    let (o, e) = (read(Box::new(stdout)), read(Box::new(stderr)));
    let status = wait_bounded(&mut child, SUITE_LIMIT, "landsim suite");
    Output {
        status,
        stdout: o.join().unwrap(),
        stderr: e.join().unwrap(),
    }
}

fn result(out: &Path, run: &str) -> Value {
    let text = std::fs::read_to_string(out.join(run).join("result.json"))
        .unwrap_or_else(|e| panic!("{run}/result.json: {e}"));
    serde_json::from_str(&text).unwrap()
}

fn show(o: &Output) -> String {
    format!(
        "status {}\n--- stdout\n{}\n--- stderr\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

const RUNS: [&str; 2] = ["desk_edge-seed1", "ground_only-seed1"];

/// Flies the folder twice with `command`; asserts every run passed, its companion's exit
/// exit 0 (it heard the disarm), and identical hashes; returns the first suite's output folder.
fn twice_identical(command: &str, keep: &Path) -> PathBuf {
    let dir = scenarios();
    let mut hashes = Vec::new();
    for pass in ["a", "b"] {
        let out = keep.join(pass);
        let o = suite(dir.path(), &out, &["--companion", command]);
        assert!(o.status.success(), "{command}: {}", show(&o));
        let mut these = Vec::new();
        for run in RUNS {
            let r = result(&out, run);
            assert_eq!(r["passed"], true, "{run}: {r:#}");
            assert_eq!(r["outcome"], "landed", "{run}: {r:#}");
            // The world's last words are the disarmed HEARTBEAT and the landed state: both
            // companions hear them and end their mission done.
            let ext = &r["external_companion"];
            assert_eq!(ext["exit_status"], "exit 0", "{run}: {ext}");
            assert!(out.join(run).join("companion.log").is_file());
            these.push(r["trajectory_sha256"].as_str().unwrap().to_string());
        }
        hashes.push(these);
    }
    assert_eq!(
        hashes[0], hashes[1],
        "{command}: the same seed flew differently"
    );
    keep.join("a")
}

fn touchdown(r: &Value) -> [f64; 2] {
    let p = &r["touchdown"]["position_m"];
    [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()]
}

#[test]
fn the_built_in_companion_out_of_process_lands_as_in_process() {
    let keep = tempfile::tempdir().unwrap();
    let landsim = env!("CARGO_BIN_EXE_landsim");
    let command = format!(
        "{landsim} companion --mavlink {{mavlink}} --camera {{camera}} --scenario {{scenario}}"
    );
    let external = twice_identical(&command, keep.path());
    let inproc = keep.path().join("in-process");
    let dir = scenarios();
    let o = suite(dir.path(), &inproc, &[]);
    assert!(o.status.success(), "{}", show(&o));
    for run in RUNS {
        let (a, b) = (
            touchdown(&result(&external, run)),
            touchdown(&result(&inproc, run)),
        );
        let d = (a[0] - b[0]).hypot(a[1] - b[1]);
        eprintln!(
            "{run}: touchdown out of process {a:?}, in process {b:?}: {:.1} cm apart",
            d * 100.0
        );
        // The in-process companion acts at 400 Hz of world time, the external one at frame
        // boundaries (30 Hz): the same decisions, up to a frame period later.
        assert!(d < TOUCHDOWN_TOLERANCE_M, "{run}: {:.3} m apart", d);
    }
}

/// How far apart the two companions may touch down (docs/COMPANION.md gives the measured
/// figure and why it is not zero).
const TOUCHDOWN_TOLERANCE_M: f64 = 0.01;

#[test]
fn the_python_example_lands_twice_alike() {
    for (module, package) in [
        ("pymavlink", "pymavlink"),
        ("zenoh", "eclipse-zenoh"),
        ("numpy", "numpy"),
        ("landsim_client", "./python"),
    ] {
        require_python_module(module, package);
    }
    let keep = tempfile::tempdir().unwrap();
    let script = repo("examples/python/land_here.py");
    let command = format!(
        "python3 '{}' --mavlink {{mavlink}} --camera {{camera}}",
        script.display()
    );
    twice_identical(&command, keep.path());
}

/// A scenario whose world ends after 3 s of flight time: the error cases stay quick.
fn short_scenario() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo("scenarios/scenes/ground_only.toml"))
        .unwrap()
        .replace("time_limit_s = 90.0", "time_limit_s = 3.0");
    assert!(text.contains("time_limit_s = 3.0"));
    std::fs::write(dir.path().join("short.toml"), text).unwrap();
    dir
}

#[test]
fn a_command_that_does_not_exist_is_a_run_error() {
    let dir = short_scenario();
    let out = tempfile::tempdir().unwrap();
    let o = suite(
        dir.path(),
        out.path(),
        &[
            "--companion",
            "no-such-companion-program --mavlink {mavlink}",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", show(&o));
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("summary.json")).unwrap())
            .unwrap();
    let run = &summary["runs"][0];
    assert_eq!(run["outcome"], "error", "{run}");
    let why = run["failure"].as_str().unwrap();
    assert!(
        why.contains("no-such-companion-program") && why.contains("not found"),
        "{why}"
    );
}

#[test]
fn a_companion_that_never_registers_is_absent_and_the_run_is_judged() {
    let dir = short_scenario();
    let out = tempfile::tempdir().unwrap();
    let o = suite(
        dir.path(),
        out.path(),
        &["--companion", "sleep 60", "--companion-timeout", "0.5"],
    );
    // Nothing flew the vehicle: the checks fail (exit 1), the run is not an error.
    assert_eq!(o.status.code(), Some(1), "{}", show(&o));
    let r = result(out.path(), "short-seed1");
    assert_ne!(r["outcome"], "landed", "{r:#}");
    assert!(!r["checks"].as_array().unwrap().is_empty(), "{r:#}");
    let events: Vec<&str> = r["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|e| e["text"].as_str())
        .collect();
    assert!(
        events.iter().any(|e| e.contains("companion_absent")),
        "{events:?}"
    );
    assert_eq!(
        r["external_companion"]["exit_status"], "killed after the run ended",
        "{r:#}"
    );
}

#[test]
fn bad_companion_commands_are_refused_before_any_run() {
    let dir = short_scenario();
    let out = tempfile::tempdir().unwrap();
    for (command, expect) in [
        ("", "expected a command"),
        (
            "landsim companion --mavlink {mavlnk}",
            "unknown placeholder {mavlnk}",
        ),
        ("python3 'unterminated", "unterminated quote"),
    ] {
        let o = suite(dir.path(), out.path(), &["--companion", command]);
        assert_eq!(o.status.code(), Some(2), "{command:?}: {}", show(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(expect), "{command:?}: {err}");
        assert!(!out.path().join("short-seed1").exists(), "{command:?} ran");
    }
}

#[test]
fn landsim_companion_refuses_bad_input_with_exit_2() {
    let cfg = tempfile::tempdir().unwrap();
    let bad_cfg = cfg.path().join("bad.toml");
    std::fs::write(&bad_cfg, "[companion]\nsearch_altitude_m = -3\n").unwrap();
    let unknown = cfg.path().join("unknown.toml");
    std::fs::write(&unknown, "serch_altitude_m = 2\n").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--camera".into(), "ros".into()], "--camera"),
        (
            vec!["--camera".into(), "zenoh:tcp/127.0.0.1:0".into()],
            "--camera",
        ),
        (
            vec!["--mavlink".into(), "serial:/dev/x".into()],
            "--mavlink",
        ),
        (vec!["--vehicle".into(), "a/b".into()], "--vehicle"),
        (
            vec!["--config".into(), bad_cfg.display().to_string()],
            "search_altitude_m",
        ),
        (
            vec!["--config".into(), unknown.display().to_string()],
            "serch_altitude_m",
        ),
        (vec!["--config".into(), "/dev/zero".into()], "/dev/zero"),
        (vec!["--timeout".into(), "NaN".into()], "--timeout"),
        // Nothing listens there: a bounded wait, then exit 2 naming the address.
        (
            vec![
                "--camera".into(),
                format!("zenoh:tcp/127.0.0.1:{}", free_port()),
                "--timeout".into(),
                "0.5".into(),
            ],
            "--camera",
        ),
    ];
    for (args, expect) in cases {
        let mut child = Command::new(env!("CARGO_BIN_EXE_landsim"))
            .arg("companion")
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let status = wait_bounded(&mut child, Duration::from_secs(30), "landsim companion");
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: {err}");
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}
