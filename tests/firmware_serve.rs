//! End to end: `landsim serve --ardupilot-json` and `--px4` against Python scripts that play
//! the firmware's side byte for byte (`struct` for ArduPilot's servo packets and SIM_JSON's
//! parser, pymavlink for PX4's simulator messages): handshake, at rest, repeated and skipped
//! frames, bad packets counted, equal motor commands climbing level, then the peer going
//! silent — the world waits and the run ends `aborted` after the peer timeout.
//!
//! Needs python3 (and pymavlink for PX4; `ci/install-deps.sh` installs it). Every wait is
//! bounded.

#[path = "support/serve.rs"]
mod serve_support;

use serve_support::{repo, wait_bounded, Server};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

/// The IMU noise of `tests/firmware/world.toml`.
const ACCEL_NOISE: &str = "0.03";
const GYRO_NOISE: &str = "0.003";

/// Starts `landsim serve` on the firmware test world with `flags`; returns the server and
/// the port it bound (from "listening 127.0.0.1:PORT for …").
fn serve(out: &Path, flags: &[&str]) -> (Server, u16) {
    serve_scenario("tests/firmware/world.toml", out, flags)
}

/// As [`serve`], for `scenario`.
fn serve_scenario(scenario: &str, out: &Path, flags: &[&str]) -> (Server, u16) {
    let out = out.to_str().expect("a UTF-8 temporary path");
    let mut args = flags.to_vec();
    args.extend_from_slice(&["--peer-timeout", "1", "--out", out]);
    let server = Server::launch(&repo(scenario), &args);
    let port = server.port;
    (server, port)
}

/// Runs the peer script; returns its one-line JSON report.
fn peer(script: &str, port: u16) -> serde_json::Value {
    let out = Command::new("python3")
        .arg(repo(script))
        .args([&port.to_string(), ACCEL_NOISE, GYRO_NOISE])
        .stderr(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("python3 runs");
    let mut out = out;
    let status = wait_bounded(&mut out, Duration::from_secs(120), script);
    let output = out.wait_with_output().unwrap();
    assert!(
        status.success(),
        "{script} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = String::from_utf8_lossy(&output.stdout);
    serde_json::from_str(text.lines().last().expect("a report line")).expect("JSON report")
}

/// Waits for the server to end the run by itself (peer timeout) and reads result.json.
fn finish(mut server: Server, out: &Path) -> (std::process::ExitStatus, serde_json::Value) {
    let mut child = server.take();
    let status = wait_bounded(&mut child, Duration::from_secs(60), "landsim serve");
    let text = std::fs::read_to_string(out.join("result.json")).expect("result.json written");
    (status, serde_json::from_str(&text).unwrap())
}

#[test]
fn ardupilot_json_backend_against_a_scripted_sitl() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ap");
    let (server, port) = serve(&out, &["--ardupilot-json", "127.0.0.1:0"]);
    let seen = peer("tests/python/ardupilot_json_peer.py", port);
    let (status, result) = finish(server, &out);
    assert_eq!(result["autopilot"], "ardupilot-json", "{result}");
    assert_eq!(result["outcome"], "aborted", "{result}");
    let detail = result["outcome_detail"].as_str().unwrap();
    assert!(detail.contains("no servo packet"), "{detail}");
    // The world waited: it ends exactly where the last answer left it.
    let last = seen["last_timestamp"].as_f64().unwrap();
    let sim = result["sim_time_s"].as_f64().unwrap();
    assert!(
        (sim - last).abs() < 1e-9,
        "world advanced while waiting: {sim} vs {last}"
    );
    let fw = &result["firmware"];
    assert_eq!(fw["repeated_frames"], 1, "{fw}");
    assert_eq!(fw["skipped_frames"], 2, "{fw}");
    assert_eq!(fw["ignored_packets"], 2, "{fw}");
    assert_eq!(fw["out_of_range_commands"], 1, "{fw}");
    let frames = seen["frames_sent"].as_u64().unwrap();
    // Every frame stepped once except the repeat and the two never sent.
    assert_eq!(fw["frames_stepped"].as_u64().unwrap(), frames - 2, "{fw}");
    // No crash, no expectations broken: the run passes (exit 0) with its outcome recorded.
    assert!(status.success(), "{status} {result}");
    assert!(std::fs::metadata(out.join("trajectory.csv")).unwrap().len() > 100);
}

fn require_pymavlink() {
    let probe = Command::new("python3")
        .args(["-c", "import pymavlink"])
        .output();
    match probe {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!(
            "pymavlink is not installed for python3 (run ci/install-deps.sh): {}",
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => panic!("python3 is required for the PX4 end-to-end test: {e}"),
    }
}

#[test]
fn px4_simulator_api_against_a_scripted_px4() {
    require_pymavlink();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("px4");
    let (server, port) = serve(&out, &["--px4", "tcpin:127.0.0.1:0"]);
    let seen = peer("tests/python/px4_sim_peer.py", port);
    let (status, result) = finish(server, &out);
    assert_eq!(result["autopilot"], "px4", "{result}");
    assert_eq!(result["outcome"], "aborted", "{result}");
    let detail = result["outcome_detail"].as_str().unwrap();
    assert!(detail.contains("no HIL_ACTUATOR_CONTROLS"), "{detail}");
    // The world waited where the last HIL_SENSOR left it.
    let last = seen["last_time_usec"].as_f64().unwrap() * 1e-6;
    let sim = result["sim_time_s"].as_f64().unwrap();
    assert!(
        (sim - last).abs() < 1e-6,
        "world advanced while waiting: {sim} vs {last}"
    );
    let fw = &result["firmware"];
    assert!(fw["ignored_packets"].as_u64().unwrap() >= 1, "{fw}");
    assert_eq!(fw["out_of_range_commands"], 1, "{fw}");
    assert!(status.success(), "{status} {result}");
    // The run's artifacts; no built-in companion flies PX4, so no map.
    assert!(out.join("topdown.png").is_file());
    assert!(!out.join("map.png").exists());
}

#[test]
fn the_companion_flies_through_the_firmware_port() {
    require_pymavlink();
    let free = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let mav_port = free.local_addr().unwrap().port();
    drop(free);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("companion");
    let companion = format!("tcpout:127.0.0.1:{mav_port}");
    let (server, json_port) = serve_scenario(
        "scenarios/scenes/desk_edge.toml",
        &out,
        &[
            "--ardupilot-json",
            "127.0.0.1:0",
            "--companion-mavlink",
            &companion,
        ],
    );
    let mut script = Command::new("python3")
        .arg(repo("tests/python/companion_port.py"))
        .args([json_port.to_string(), mav_port.to_string()])
        .stderr(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let status = wait_bounded(&mut script, Duration::from_secs(60), "companion_port.py");
    let output = script.wait_with_output().unwrap();
    assert!(
        status.success(),
        "companion_port.py: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let (status, result) = finish(server, &out);
    assert!(
        status.code().is_some(),
        "landsim serve exits by itself: {status}"
    );
    let events: Vec<&str> = result["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|e| e["text"].as_str())
        .collect();
    let want = format!("companion connected to the firmware at tcpout:127.0.0.1:{mav_port}");
    assert!(events.iter().any(|e| *e == want), "{events:?}");
    assert_eq!(result["autopilot"], "ardupilot-json");
    // The artifacts of `landsim run`, through the same code: the companion's map with the
    // top-down view. The peer never arms, so the companion takes no decision and no decision
    // frame is written.
    for name in ["topdown.png", "map.png", "flight.png", "trajectory.csv"] {
        assert!(out.join(name).is_file(), "{name} written");
    }
    let frames = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            let name = e.as_ref().unwrap().file_name();
            name.to_string_lossy().starts_with("frame")
        })
        .count();
    assert_eq!(frames, 0, "no decision, no decision frame");
}

#[test]
fn an_address_in_use_or_a_wrong_form_is_bad_input() {
    let taken = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let dir = tempfile::tempdir().unwrap();
    let run = |flags: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_landsim"))
            .arg("serve")
            .arg(repo("tests/firmware/world.toml"))
            .args(flags)
            .arg("--out")
            .arg(dir.path().join("bad"))
            .output()
            .expect("landsim runs")
    };
    let o = run(&["--ardupilot-json", &addr]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(&format!("cannot listen on {addr}")), "{err}");
    let o = run(&["--px4", "udpin:127.0.0.1:4560"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("tcpin:HOST:PORT"), "{err}");
    let o = run(&["--ardupilot-json", "127.0.0.1:0", "--peer-timeout", "NaN"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&[
        "--ardupilot-json",
        "127.0.0.1:0",
        "--mavlink",
        "tcpin:127.0.0.1:0",
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "--mavlink is the shim's: refused with firmware"
    );
    // The built-in companion speaks ArduCopter: with PX4 it is refused, not flown.
    let o = run(&[
        "--px4",
        "tcpin:127.0.0.1:0",
        "--companion-mavlink",
        "tcpout:127.0.0.1:5762",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--ardupilot-json"), "{err}");
}
