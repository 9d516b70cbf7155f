//! End to end with the real ground-station clients a new user tries first, each against
//! its own `landsim serve` (free port, 5× real time, every wait bounded):
//!
//! * MAVSDK (`mavsdk`, the native C++ core): waits for `is_armable`, arms without choosing a
//!   mode, takes off, lands, disarms; and a `mission_raw` upload of a 3-waypoint mission,
//!   read back unchanged, started, landing at its last waypoint.
//! * MAVProxy, non-interactively: parameters in under 3 s, `wp load` of a QGC WPL 110 file,
//!   `mode auto`, `arm throttle`, the mission flown and landed, no "fence breach".
//! * pymavlink: what ground stations ask on connect, the mission protocol and its refusals
//!   (tests/python/check_gcs.py).
//! * `serve -I N` moves the default port by 10·N.
//!
//! `ci/install-deps.sh` installs the clients (pip: mavsdk, MAVProxy, pymavlink).

#[path = "support/serve.rs"]
mod serve;

use serve::{repo, require_python_module, run_python, Server};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

const CLIENT_LIMIT: Duration = Duration::from_secs(120);

fn world() -> std::path::PathBuf {
    repo("tests/data/gcs_world.toml")
}

/// Stops `server` with SIGINT (it writes its report) and returns where it touched down
/// (world ENU x, y), asserting it landed.
fn touchdown_xy(mut server: Server, out: &tempfile::TempDir) -> (f64, f64) {
    let mut child = server.take();
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = serve::wait_bounded(&mut child, Duration::from_secs(60), "serve after SIGINT");
    assert!(status.success(), "{status}");
    let text = std::fs::read_to_string(out.path().join("serve/result.json")).unwrap();
    let r: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(r["outcome"], "landed", "{r}");
    let p = &r["touchdown"]["position_m"];
    (p[0].as_f64().unwrap(), p[1].as_f64().unwrap())
}

fn assert_near(at: (f64, f64), want: (f64, f64), what: &str) {
    let d = ((at.0 - want.0).powi(2) + (at.1 - want.1).powi(2)).sqrt();
    assert!(
        d < 1.5,
        "{what}: touched down at {at:?}, {d:.2} m from {want:?}"
    );
}

/// A server at 5× real time writing its report into a temporary folder (kept with it).
fn serve() -> (Server, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("serve");
    let server = Server::start(
        &world(),
        &[
            "--speedup",
            "5",
            "--duration",
            "900",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    (server, dir)
}

#[test]
fn mavsdk_arms_without_a_mode_takes_off_and_lands() {
    require_python_module("mavsdk", "mavsdk");
    let (server, _out) = serve();
    run_python(
        "tests/python/mavsdk_flight.py",
        &[server.port.to_string()],
        CLIENT_LIMIT,
    );
}

#[test]
fn mavsdk_mission_raw_upload_start_and_land_at_the_last_waypoint() {
    require_python_module("mavsdk", "mavsdk");
    let (server, out) = serve();
    run_python(
        "tests/python/mavsdk_flight.py",
        &[server.port.to_string(), "--mission".into()],
        CLIENT_LIMIT,
    );
    // the last waypoint: 4 m east of home
    assert_near(touchdown_xy(server, &out), (4.0, 0.0), "mission_raw");
}

#[test]
fn mavproxy_loads_a_wpl_mission_and_flies_it_in_auto() {
    require_python_module("MAVProxy", "MAVProxy");
    let (server, out) = serve();
    run_python(
        "tests/python/mavproxy_mission.py",
        &[
            server.port.to_string(),
            repo("tests/data/square.waypoints").display().to_string(),
        ],
        CLIENT_LIMIT,
    );
    // square.waypoints lands at its last waypoint, 4 m north and 4 m east of home
    assert_near(touchdown_xy(server, &out), (4.0, 4.0), "WPL mission");
}

#[test]
fn pymavlink_connect_checks_and_mission_protocol() {
    require_python_module("pymavlink", "pymavlink");
    let (server, _out) = serve();
    run_python(
        "tests/python/check_gcs.py",
        &[format!("tcp:127.0.0.1:{}", server.port)],
        CLIENT_LIMIT,
    );
}

#[test]
fn instance_moves_the_default_port_by_ten() {
    // -I 4321: 5760 + 43210, far from any port a parallel job uses
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_landsim"))
        .arg("serve")
        .arg(world())
        .args(["-I", "4321", "--speedup", "100", "--duration", "0.5"])
        .arg("--out")
        .arg(dir.path().join("out"))
        .stdout(Stdio::piped())
        .spawn()
        .expect("landsim runs");
    let stdout = child.stdout.take().unwrap();
    // read every line (a reader that stops early would break serve's stdout)
    let lines: Vec<String> = BufReader::new(stdout)
        .lines()
        .map_while(Result::ok)
        .collect();
    let first = lines.iter().find(|l| l.starts_with("listening")).cloned();
    let status = serve::wait_bounded(&mut child, Duration::from_secs(60), "serve -I");
    assert_eq!(first.as_deref(), Some("listening tcpin:127.0.0.1:48970"));
    assert!(status.success(), "{status}");
    let bad = Command::new(env!("CARGO_BIN_EXE_landsim"))
        .arg("serve")
        .arg(world())
        .args(["-I", "6000"])
        .output()
        .unwrap();
    assert_eq!(
        bad.status.code(),
        Some(2),
        "an instance past the last port is bad input"
    );
}
