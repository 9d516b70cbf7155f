//! The one way these probes run the `landsim` binary: stdin closed, stderr captured, killed
//! and failed after a time limit, so a regression to a blocking read, an endless run or a
//! late check fails the test instead of hanging it.

use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// How a bounded run ended.
pub struct Finished {
    /// The exit code (`None`: ended by a signal).
    pub code: Option<i32>,
    /// Everything it wrote on stderr.
    pub stderr: String,
}

/// Waits for `child`; kills it and fails the test (naming `what`) after `limit`.
pub fn wait_or_kill(child: &mut Child, limit: Duration, what: &str) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("waiting on landsim") {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "`{what}` still running after {} s (hung, or did the work before the check)",
                limit.as_secs()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Runs `landsim ARGS` (in `dir` when given) under `limit`.
pub fn landsim(dir: Option<&Path>, args: &[&str], limit: Duration) -> Finished {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_landsim"));
    if let Some(d) = dir {
        cmd.current_dir(d);
    }
    let mut child = cmd
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the landsim binary starts");
    let stderr = child.stderr.take().expect("stderr is piped");
    let reader = std::thread::spawn(move || std::io::read_to_string(stderr).unwrap_or_default());
    let status = wait_or_kill(&mut child, limit, &format!("landsim {}", args.join(" ")));
    Finished {
        code: status.code(),
        stderr: reader.join().unwrap_or_default(),
    }
}

/// A temporary path as the `&str` an argument list wants.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("temporary paths are UTF-8")
}
