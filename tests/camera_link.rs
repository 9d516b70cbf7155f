//! End to end: `landsim serve --camera zenoh` as a process, with Python companions on
//! `landsim_client` (python/): a subscriber gets frames of the right header and size; a
//! lockstep companion that only acks (and sends a few commands at fixed frames) gives the
//! same trajectory hash twice; a registered companion that never acks yields
//! `companion_late` events and the run still ends and is judged; no companion at all yields
//! `companion_absent`; a malformed or unbindable endpoint is exit 2 naming `--camera`.
//!
//! Needs python3 with pymavlink, eclipse-zenoh and landsim_client (`ci/install-deps.sh`
//! installs them); without them the tests fail and say so. Every wait is bounded.

#[path = "support/serve.rs"]
mod serve;

use serve::{repo, require_python_module, wait_bounded, Server};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// A free loopback port (bound and released; Zenoh's own port-0 lookup is unstable API).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .expect("bind works")
        .local_addr()
        .expect("has an address")
        .port()
}

fn require_client() {
    require_python_module("zenoh", "eclipse-zenoh==1.10.2");
    require_python_module("landsim_client", "./python");
}

fn python(script: &str, args: &[&str]) -> Child {
    Command::new("python3")
        .arg(repo(script))
        .args(args)
        .env("MAVLINK20", "1")
        .env("PYTHONUNBUFFERED", "1")
        .spawn()
        .expect("python3 runs")
}

fn result(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("result.json")).expect("result.json written");
    serde_json::from_str(&text).expect("result.json parses")
}

fn event_texts(result: &serde_json::Value) -> Vec<String> {
    result["events"]
        .as_array()
        .expect("events")
        .iter()
        .filter_map(|e| e["text"].as_str().map(str::to_string))
        .collect()
}

#[test]
fn a_python_subscriber_gets_frames_with_the_right_header_and_size() {
    require_client();
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let _server = Server::start(
        &repo("scenarios/scenes/qvga_camera.toml"),
        &[
            "--camera",
            &format!("zenoh:{endpoint}"),
            "--speedup",
            "2",
            "--duration",
            "120",
            "--out",
            dir.path().to_str().unwrap(),
        ],
    );
    let mut check = python(
        "tests/python/camera_frames.py",
        &[
            &endpoint, "--width", "320", "--height", "240", "--frames", "12",
        ],
    );
    let status = wait_bounded(&mut check, Duration::from_secs(90), "camera_frames.py");
    assert!(status.success(), "the Python subscriber failed: {status}");
}

/// One lockstep run of ground_only with the tiny companion in `mode`; the result.
fn lockstep_run(out: &Path, mode: &str, extra: &[&str]) -> serde_json::Value {
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let mut args = vec![
        "--camera".to_string(),
        format!("zenoh:{endpoint}"),
        "--lockstep".to_string(),
        "--out".to_string(),
        out.to_str().unwrap().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let mut server = Server::start(&repo("scenarios/scenes/ground_only.toml"), &args);
    let mavlink = format!("tcp:127.0.0.1:{}", server.port);
    let mut companion = python(
        "tests/python/lockstep_companion.py",
        &[&endpoint, &mavlink, "--mode", mode],
    );
    let mut child = server.take();
    let status = wait_bounded(
        &mut child,
        Duration::from_secs(120),
        "landsim serve --lockstep",
    );
    assert!(
        status.success(),
        "serve --lockstep exits 0 (no crash): {status}"
    );
    if mode == "ack" {
        let status = wait_bounded(&mut companion, Duration::from_secs(30), "the companion");
        assert!(status.success(), "the companion failed: {status}");
    } else {
        let _ = companion.kill();
        let _ = companion.wait();
    }
    result(out)
}

#[test]
fn lockstep_with_an_acking_python_companion_is_bit_identical() {
    require_client();
    require_python_module("pymavlink", "pymavlink");
    let dir = tempfile::tempdir().unwrap();
    let extra = ["--duration", "4.5", "--companion-timeout", "10"];
    let first = lockstep_run(&dir.path().join("a"), "ack", &extra);
    let second = lockstep_run(&dir.path().join("b"), "ack", &extra);
    for r in [&first, &second] {
        let events = event_texts(r);
        assert!(
            !events.iter().any(|e| e.starts_with("companion_")),
            "no companion event in a clean lockstep run: {events:?}"
        );
        assert!(
            (r["sim_time_s"].as_f64().unwrap() - 4.5).abs() < 0.01,
            "{r}"
        );
    }
    for run in ["a", "b"] {
        // The companion's commands reached the vehicle: it armed and climbed.
        let csv = std::fs::read_to_string(dir.path().join(run).join("trajectory.csv")).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (armed, z) = (col("armed"), col("z_m"));
        let rows: Vec<Vec<f64>> = csv
            .lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .map(|v| v.parse().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        assert!(rows.iter().any(|r| r[armed] == 1.0), "never armed ({run})");
        let top = rows.iter().map(|r| r[z]).fold(f64::MIN, f64::max);
        assert!(top > 0.3, "climbed to {top} m only ({run})");
    }
    assert_eq!(
        first["trajectory_sha256"], second["trajectory_sha256"],
        "same seed, same companion: same trajectory"
    );
}

#[test]
fn a_companion_that_never_acks_is_late_and_the_run_is_still_judged() {
    require_client();
    require_python_module("pymavlink", "pymavlink");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("late");
    // The timeout also bounds the wait for the token: long enough for Python to start on a
    // busy machine.
    let r = lockstep_run(
        &out,
        "silent",
        &["--duration", "0.1", "--companion-timeout", "5"],
    );
    let late = event_texts(&r)
        .into_iter()
        .filter(|e| e.starts_with("companion_late: tiny delivery_seq "))
        .count();
    // 3 frames in 0.1 s at 30 Hz, each waited for 5 s.
    assert!(late >= 2, "companion_late per frame: {r}");
    assert!(
        !event_texts(&r)
            .iter()
            .any(|e| e.starts_with("companion_absent")),
        "{r}"
    );
    assert_eq!(r["passed"], true, "{r}");
    assert!(out.join("trajectory.csv").exists());
}

#[test]
fn no_companion_is_absent_and_the_world_goes_on() {
    require_client();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("absent");
    let port = free_port();
    let status = Command::new(env!("CARGO_BIN_EXE_landsim"))
        .arg("serve")
        .arg(repo("scenarios/scenes/ground_only.toml"))
        .args(["--mavlink", "tcpin:127.0.0.1:0", "--camera"])
        .arg(format!("zenoh:tcp/127.0.0.1:{port}"))
        .args([
            "--lockstep",
            "--companion-timeout",
            "0.2",
            "--duration",
            "0.5",
        ])
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .status()
        .expect("landsim runs");
    assert!(status.success(), "{status}");
    let r = result(&out);
    let events = event_texts(&r);
    assert!(
        events
            .iter()
            .any(|e| e.starts_with("companion_absent: 0 of 1")),
        "{events:?}"
    );
}

#[test]
fn malformed_or_unbindable_endpoints_are_exit_2_naming_the_flag() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let taken_port = taken.local_addr().unwrap().port();
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("zenoh:tcp/127.0.0.1".to_string(), "tcp/HOST:PORT"),
        ("zenoh:udp/127.0.0.1:7447".to_string(), "tcp/HOST:PORT"),
        ("kafka".to_string(), "expected zenoh"),
        (format!("zenoh:tcp/127.0.0.1:{taken_port}"), "camera link"),
    ];
    for (camera, says) in cases {
        let output = Command::new(env!("CARGO_BIN_EXE_landsim"))
            .arg("serve")
            .arg(repo("scenarios/scenes/ground_only.toml"))
            .args(["--mavlink", "tcpin:127.0.0.1:0", "--duration", "1"])
            .arg("--out")
            .arg(dir.path().join("o"))
            .arg("--camera")
            .arg(&camera)
            .output()
            .expect("landsim runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{camera}: {stderr}");
        assert!(
            stderr.contains("--camera") && stderr.contains(says),
            "{camera}: {stderr}"
        );
    }
    // A lockstep without a camera link, and a vehicle name that is no key chunk.
    for args in [
        vec!["--lockstep"],
        vec!["--camera", "zenoh", "--vehicle", "a/b"],
    ] {
        let output = Command::new(env!("CARGO_BIN_EXE_landsim"))
            .arg("serve")
            .arg(repo("scenarios/scenes/ground_only.toml"))
            .args(&args)
            .output()
            .expect("landsim runs");
        assert_eq!(output.status.code(), Some(2), "{args:?}");
    }
    drop(taken);
}
