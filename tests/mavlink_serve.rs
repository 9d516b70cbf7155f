//! End to end: `landsim serve` flown by pymavlink over TCP — heartbeat, GUIDED, arm,
//! NAV_TAKEOFF to 2 m seen in GLOBAL_POSITION_INT, LAND, ON_GROUND and disarmed — then
//! Ctrl-C (SIGINT) writes the report and pymavlink's mavlogdump reads the session's tlog.
//!
//! Needs python3 with pymavlink (`ci/install-deps.sh` installs it); without them the test
//! fails and says so. Every wait is bounded; the vehicle runs at 5× real time.

#[path = "support/serve.rs"]
mod serve;

use serve::{repo, require_python_module, wait_bounded, Server};
use std::process::Command;
use std::time::Duration;

#[test]
fn pymavlink_flies_guided_takeoff_and_land_and_reads_the_tlog() {
    require_python_module("pymavlink", "pymavlink");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("serve");
    let out_arg = out.to_str().unwrap();
    let mut server = Server::start(
        &repo("scenarios/scenes/land_10m.toml"),
        &[
            "--speedup",
            "5",
            "--duration",
            "600",
            "--out",
            out_arg,
            "--tlog",
        ],
    );
    let port = server.port;
    let mut fly = Command::new("python3")
        .arg(repo("tests/python/fly_guided.py"))
        .arg(format!("tcp:127.0.0.1:{port}"))
        .spawn()
        .expect("python3 runs");
    let status = wait_bounded(&mut fly, Duration::from_secs(120), "fly_guided.py");
    assert!(status.success(), "the pymavlink flight failed: {status}");

    // Ctrl-C: stops cleanly and writes the report
    let mut child = server.take();
    let pid = child.id().to_string();
    let kill = Command::new("kill").args(["-INT", &pid]).status().unwrap();
    assert!(kill.success());
    let status = wait_bounded(
        &mut child,
        Duration::from_secs(60),
        "landsim serve after SIGINT",
    );
    assert!(
        status.success(),
        "serve exits 0 after a clean flight: {status}"
    );
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(result["outcome"], "landed", "{result}");
    assert!(
        result["touchdown"]["vertical_speed_mps"]
            .as_f64()
            .unwrap()
            .abs()
            < 1.0
    );
    assert!(result["mavlink_packets"].as_u64().unwrap() > 100);

    let tlog = out.join("flight.tlog");
    let mut check = Command::new("python3")
        .arg(repo("tests/python/check_tlog.py"))
        .arg(&tlog)
        .spawn()
        .unwrap();
    let status = wait_bounded(&mut check, Duration::from_secs(90), "check_tlog.py");
    assert!(
        status.success(),
        "mavlogdump could not read {}",
        tlog.display()
    );
}
