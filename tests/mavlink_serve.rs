//! End to end: `landsim serve` flown by pymavlink over TCP — heartbeat, GUIDED, arm,
//! NAV_TAKEOFF to 2 m seen in GLOBAL_POSITION_INT, LAND, ON_GROUND and disarmed — then
//! Ctrl-C (SIGINT) writes the report and pymavlink's mavlogdump reads the session's tlog.
//!
//! Needs python3 with pymavlink (`ci/install-deps.sh` installs it); without them the test
//! fails and says so. Every wait is bounded; the vehicle runs at 5× real time.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

fn repo(path: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn require_pymavlink() {
    let probe = Command::new("python3")
        .args(["-c", "import pymavlink"])
        .output();
    match probe {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!(
            "pymavlink is not installed for python3 (run ci/install-deps.sh or `pip install pymavlink`): {}",
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => panic!("python3 is required for the MAVLink end-to-end test: {e}"),
    }
}

/// Waits for `child` up to `limit`; kills it and panics with `what` on timeout.
fn wait_bounded(child: &mut Child, limit: Duration, what: &str) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait works") {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not finish within {} s", limit.as_secs());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Kills the server if the test panics half-way.
struct Server(Option<Child>);

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(c) = self.0.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

#[test]
fn pymavlink_flies_guided_takeoff_and_land_and_reads_the_tlog() {
    require_pymavlink();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("serve");
    let mut child = Command::new(env!("CARGO_BIN_EXE_landsim"))
        .arg("serve")
        .arg(repo("scenarios/scenes/land_10m.toml"))
        .args([
            "--mavlink",
            "tcpin:127.0.0.1:0",
            "--speedup",
            "5",
            "--duration",
            "600",
        ])
        .arg("--out")
        .arg(&out)
        .arg("--tlog")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("landsim runs");
    let stdout = child.stdout.take().expect("piped stdout");
    let mut server = Server(Some(child));
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    // the port the OS picked, from "listening tcpin:127.0.0.1:PORT"
    let port = loop {
        let line = rx
            .recv_timeout(Duration::from_secs(60))
            .expect("landsim serve prints its listening address");
        if let Some(addr) = line.strip_prefix("listening tcpin:") {
            break addr.rsplit(':').next().unwrap().parse::<u16>().unwrap();
        }
    };
    let mut fly = Command::new("python3")
        .arg(repo("tests/python/fly_guided.py"))
        .arg(format!("tcp:127.0.0.1:{port}"))
        .spawn()
        .expect("python3 runs");
    let status = wait_bounded(&mut fly, Duration::from_secs(120), "fly_guided.py");
    assert!(status.success(), "the pymavlink flight failed: {status}");

    // Ctrl-C: stops cleanly and writes the report
    let mut child = server.0.take().unwrap();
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
