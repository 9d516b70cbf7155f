//! `landsim serve` as a child process for end-to-end tests with ground-station clients:
//! started on a free port, killed when the test ends (even half-way), every wait bounded.

#![allow(dead_code)] // each test binary uses a part

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// A path in the repository.
pub fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// Panics with an install hint unless `python3 -c "import MODULE"` works.
pub fn require_python_module(module: &str, package: &str) {
    let probe = Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .output();
    match probe {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!(
            "{module} is not installed for python3 (run ci/install-deps.sh or `pip install {package}`): {}",
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => panic!("python3 is required for the ground-station tests: {e}"),
    }
}

/// Waits for `child` up to `limit`; kills it and panics with `what` on timeout.
pub fn wait_bounded(child: &mut Child, limit: Duration, what: &str) -> ExitStatus {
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

/// A running `landsim serve`, killed on drop unless [`Server::take`] took it.
pub struct Server {
    child: Option<Child>,
    /// The TCP port it listens on.
    pub port: u16,
}

impl Server {
    /// Starts `landsim serve SCENARIO --mavlink tcpin:127.0.0.1:0 EXTRA…` and waits for the
    /// port it prints.
    pub fn start(scenario: &Path, extra: &[&str]) -> Server {
        let mut args = vec!["--mavlink", "tcpin:127.0.0.1:0"];
        args.extend_from_slice(extra);
        Server::launch(scenario, &args)
    }

    /// Starts `landsim serve SCENARIO ARGS…` and waits for the port of its first
    /// "listening ADDRESS …" line (`tcpin:127.0.0.1:PORT`, `127.0.0.1:PORT for …`).
    pub fn launch(scenario: &Path, args: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_landsim"))
            .arg("serve")
            .arg(scenario)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("landsim runs");
        let stdout = child.stdout.take().expect("piped stdout");
        let mut server = Server {
            child: Some(child),
            port: 0,
        };
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
        // the port the OS picked: the address's last field
        server.port = loop {
            let line = rx
                .recv_timeout(Duration::from_secs(60))
                .expect("landsim serve prints its listening address");
            if let Some(rest) = line.strip_prefix("listening ") {
                let addr = rest.split_whitespace().next().unwrap_or_default();
                break addr.rsplit(':').next().unwrap().parse::<u16>().unwrap();
            }
        };
        server
    }

    /// The child process, no longer killed on drop.
    pub fn take(&mut self) -> Child {
        self.child.take().expect("the server is running")
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(c) = self.child.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Runs `python3 SCRIPT ARGS…` to its end within `limit`; panics unless it exits 0.
pub fn run_python(script: &str, args: &[String], limit: Duration) {
    let mut child = Command::new("python3")
        .arg(repo(script))
        .args(args)
        .env("MAVLINK20", "1")
        .env("PYTHONUNBUFFERED", "1")
        .spawn()
        .expect("python3 runs");
    let status = wait_bounded(&mut child, limit, script);
    assert!(status.success(), "{script} failed: {status}");
}
