//! `landsim suite DIR --companion 'CMD …{mavlink}…{camera}…'`: each run flown by an external
//! companion program in place of the built-in one.
//!
//! For each scenario × seed the suite serves the world as `landsim serve SCENARIO --lockstep
//! --camera zenoh:…` does ([`crate::serve::serve`], in this process), on free loopback ports
//! (MAVLink `tcpin:127.0.0.1:0`, the camera link on a free Zenoh TCP port); once its links
//! are open it starts the command with the addresses substituted. The world ends as the
//! scenario says (its time limit, a landed and disarmed vehicle, a crash) or when the
//! companion leaves, and is judged by the scenario's checks as a run is ([`judge`]); the run
//! folder holds what `landsim serve` writes, the command's output in `companion.log`, and
//! `result.json` gains `external_companion` (the command and its exit status). A command that
//! cannot be started is a run error (the world is stopped at once); a command still running
//! when the world has ended is killed after [`EXIT_GRACE`], and a world that runs past a wall
//! limit derived from its time limit and the companion timeout is stopped, so no run waits
//! forever.
//!
//! Placeholders in the command (each word is substituted separately, so a path with spaces
//! stays one argument):
//!
//! | placeholder | value |
//! |---|---|
//! | `{mavlink}` | `tcpout:127.0.0.1:PORT` (the world's MAVLink link) |
//! | `{mavlink_port}` | `PORT` |
//! | `{camera}` | `zenoh:tcp/127.0.0.1:PORT` (a `--camera` value) |
//! | `{endpoint}` | `tcp/127.0.0.1:PORT` (the Zenoh endpoint alone) |
//! | `{vehicle}` | `1` |
//! | `{scenario}` | the scenario file |
//! | `{seed}` | the run's seed |

use super::{entry_of, failed_checks, failed_entry, run_dir_name, stem, Entry, Job, RunId};
use crate::camera_link::Endpoint;
use crate::format;
use crate::format::schema::Outcome;
use crate::report::{self, ExternalCompanion, RunResult};
use crate::runner::checks;
use crate::serve::{self, CameraOptions, LockstepOptions, ServeOptions};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The placeholders a companion command may use.
pub const PLACEHOLDERS: [&str; 7] = [
    "mavlink",
    "mavlink_port",
    "camera",
    "endpoint",
    "vehicle",
    "scenario",
    "seed",
];

/// The vehicle name the suite's worlds publish under.
pub const VEHICLE: &str = "1";

/// Wall time a companion may take to exit once the world has ended.
pub const EXIT_GRACE: Duration = Duration::from_secs(3);

/// Bytes of each output stream kept for the logs (the rest is counted, not kept).
pub const LOG_LIMIT: usize = 4 << 20;

/// A companion command line, split into words (shell quoting rules, no shell).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CompanionCommand {
    words: Vec<String>,
}

impl CompanionCommand {
    /// Splits `text` into words as a POSIX shell would (quotes, backslashes; no variables,
    /// no globbing) and checks its placeholders.
    pub fn parse(text: &str) -> Result<CompanionCommand, String> {
        let words = shlex::split(text)
            .ok_or_else(|| "an unterminated quote or a trailing backslash".to_string())?;
        if words.is_empty() {
            return Err("expected a command, e.g. 'landsim companion --mavlink {mavlink} --camera {camera}'".to_string());
        }
        for w in &words {
            let mut rest = w.as_str();
            while let Some(open) = rest.find('{') {
                let after = &rest[open + 1..];
                let Some(close) = after.find('}') else { break };
                let name = &after[..close];
                if !name.is_empty()
                    && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                    && !PLACEHOLDERS.contains(&name)
                {
                    return Err(format!(
                        "unknown placeholder {{{name}}}; expected one of {}",
                        PLACEHOLDERS
                            .iter()
                            .map(|p| format!("{{{p}}}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                }
                rest = &after[close + 1..];
            }
        }
        Ok(CompanionCommand { words })
    }

    /// The words with the placeholders replaced by `values` (name, value).
    pub fn substitute(&self, values: &[(&str, String)]) -> Vec<String> {
        self.words
            .iter()
            .map(|w| {
                values
                    .iter()
                    .fold(w.clone(), |w, (k, v)| w.replace(&format!("{{{k}}}"), v))
            })
            .collect()
    }
}

/// How the suite flies its runs with an external companion.
#[derive(Debug, Clone)]
pub struct ExternalSetup {
    /// The companion command.
    pub command: CompanionCommand,
    /// `serve --companion-timeout`: wall seconds the world waits for a registration or an
    /// ack.
    pub companion_timeout_s: f64,
}

/// A free TCP port on 127.0.0.1 (bound, read, released).
fn free_port() -> std::io::Result<u16> {
    std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()
        .map(|a| a.port())
}

/// A child's output stream read to the end in a thread, keeping [`LOG_LIMIT`] bytes.
fn capture(mut stream: impl Read + Send + 'static) -> std::thread::JoinHandle<String> {
    std::thread::spawn(move || {
        let mut kept = Vec::new();
        let mut dropped = 0usize;
        let mut buf = [0u8; 8192];
        loop {
            match stream.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => {
                    let room = LOG_LIMIT.saturating_sub(kept.len()).min(n);
                    kept.extend_from_slice(&buf[..room]);
                    dropped += n - room;
                }
            }
        }
        let mut text = String::from_utf8_lossy(&kept).into_owned();
        if dropped > 0 {
            text.push_str(&format!("\n[{dropped} more bytes not kept]\n"));
        }
        text
    })
}

fn section(name: &str, text: &str) -> String {
    if text.is_empty() {
        String::new()
    } else {
        format!("--- {name} ---\n{text}")
    }
}

/// Waits up to `limit` for `child`; kills (and reaps) it past that. `None`: it was killed.
fn wait_bounded(child: &mut Child, limit: Duration) -> Option<ExitStatus> {
    let deadline = Instant::now() + limit;
    loop {
        match child.try_wait() {
            Ok(Some(status)) => return Some(status),
            Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(20)),
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                return None;
            }
        }
    }
}

fn describe_status(status: Option<ExitStatus>) -> (String, Option<i32>) {
    match status {
        None => ("killed after the run ended".to_string(), None),
        Some(s) => match s.code() {
            Some(c) => (format!("exit {c}"), Some(c)),
            None => {
                #[cfg(unix)]
                {
                    use std::os::unix::process::ExitStatusExt;
                    if let Some(sig) = s.signal() {
                        return (format!("signal {sig}"), None);
                    }
                }
                (s.to_string(), None)
            }
        },
    }
}

/// The scenario's checks on a served run (as [`runner::Runner`] judges a run): the outcome
/// as a run names it (the time limit is `timeout`), every `[expect]` check, `passed`. An
/// external companion's fallback is not visible to the world, so `fallback` is not judged.
pub fn judge(
    scenario: &format::Scenario,
    result: &mut RunResult,
    samples: &[crate::runner::trajectory::TrajectorySample],
) {
    let expect = &scenario.file.expect;
    let outcome = match result.outcome.as_str() {
        "landed" => Outcome::Landed,
        "crashed" => Outcome::Crashed,
        _ if result.sim_time_s + 1e-9 >= expect.time_limit_s => Outcome::Timeout,
        _ => Outcome::Completed,
    };
    if outcome == Outcome::Timeout {
        result.outcome_detail = "time limit reached".to_string();
    }
    result.outcome = outcome.as_str().to_string();
    let disarm_delay_s = result
        .touchdown
        .as_ref()
        .and_then(|t| crate::report::outcome::disarm_delay_s(samples, t));
    let events: Vec<String> = result.events.iter().map(|e| e.text.clone()).collect();
    let mut checks = checks::evaluate(
        expect,
        &checks::Observed {
            outcome,
            sim_time_s: result.sim_time_s,
            crashed: result.crash.is_some(),
            touchdown: result.touchdown.as_ref(),
            disarm_delay_s,
            samples,
            hover_windows: &[],
            events: &events,
            used_fallback: None,
            oracle: None,
        },
    );
    for c in checks.iter_mut().filter(|c| c.name == "fallback") {
        c.passed = true;
        c.detail =
            "not judged: an external companion's fallback is not visible to the world".to_string();
    }
    result.passed = result.crash.is_none() && checks.iter().all(|c| c.passed);
    result.checks = checks;
}

/// A wall-clock watchdog: sets `stop` after `limit` unless dropped first.
struct Watchdog {
    done: Arc<AtomicBool>,
}

impl Watchdog {
    fn start(stop: Arc<AtomicBool>, limit: Duration) -> Watchdog {
        let done = Arc::new(AtomicBool::new(false));
        let d = Arc::clone(&done);
        std::thread::spawn(move || {
            let deadline = Instant::now() + limit;
            while !d.load(Ordering::Relaxed) {
                if Instant::now() >= deadline {
                    stop.store(true, Ordering::Relaxed);
                    return;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        });
        Watchdog { done }
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Relaxed);
    }
}

/// The started companion and its output.
struct Started {
    child: Child,
    stdout: Option<std::thread::JoinHandle<String>>,
    stderr: Option<std::thread::JoinHandle<String>>,
}

/// Runs one job with the external companion and writes its artifacts under `out`. Never
/// panics and never waits unboundedly: a scenario that does not load, a world that cannot
/// be served, a command that cannot be started become error entries with the reason.
pub fn run_job(job: &Job, out: &Path, setup: &ExternalSetup) -> Entry {
    let name = stem(&job.scenario);
    let scenario = match super::load_job(job) {
        Ok(s) => s,
        Err(entry) => return *entry,
    };
    let seed = scenario.file.seed.wrapping_add(job.seed_index);
    let id = RunId {
        file: &name,
        seed_index: job.seed_index,
        dir: PathBuf::from(run_dir_name(&name, seed)),
    };
    let dir = out.join(&id.dir);
    let error = |why: String| failed_entry(scenario.name.clone(), &id, Some(seed), why);
    if let Err(e) = std::fs::create_dir_all(&dir) {
        return error(format!("{}: {e}", dir.display()));
    }
    let time_limit_s = scenario.file.expect.time_limit_s;
    // A world still running after this much wall time is stopped: every lockstep wait is
    // bounded by the companion timeout, so even a companion late at every frame ends, but
    // not soon.
    let world_limit = Duration::from_secs_f64(
        (time_limit_s * (1.0 + 30.0 * setup.companion_timeout_s) + 120.0).min(1.0e6),
    );
    let endpoint = match free_port()
        .map_err(|e| e.to_string())
        .and_then(|p| Endpoint::parse(&format!("tcp/127.0.0.1:{p}")).map_err(|e| e.to_string()))
    {
        Ok(e) => e,
        Err(e) => return error(format!("no free port on 127.0.0.1: {e}")),
    };
    let options = ServeOptions {
        addresses: match "tcpin:127.0.0.1:0".parse() {
            Ok(a) => vec![a],
            Err(e) => return error(format!("{e}")),
        },
        speedup: 1.0,
        duration_s: None,
        seed: Some(seed),
        tlog: None,
        origin: Default::default(),
        signing: None,
        camera: Some(CameraOptions {
            endpoint: endpoint.clone(),
            vehicle: VEHICLE.to_string(),
            lockstep: Some(LockstepOptions {
                companions: 1,
                timeout: Duration::from_secs_f64(setup.companion_timeout_s),
            }),
        }),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let watchdog = Watchdog::start(Arc::clone(&stop), world_limit);
    let mut started: Option<Started> = None;
    let mut command_text = String::new();
    let mut start_error: Option<String> = None;
    let served = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        serve::serve(&scenario, &options, &stop, |bound| {
            // The links are open: start the companion with their addresses.
            let mavlink_port = bound
                .iter()
                .find_map(|a| a.strip_prefix("tcpin:"))
                .and_then(|a| a.rsplit(':').next())
                .and_then(|p| p.parse::<u16>().ok())
                .unwrap_or(0);
            let words = setup.command.substitute(&[
                ("mavlink", format!("tcpout:127.0.0.1:{mavlink_port}")),
                ("mavlink_port", mavlink_port.to_string()),
                ("camera", format!("zenoh:{endpoint}")),
                ("endpoint", endpoint.to_string()),
                ("vehicle", VEHICLE.to_string()),
                ("scenario", job.scenario.display().to_string()),
                ("seed", seed.to_string()),
            ]);
            command_text = shlex::try_join(words.iter().map(String::as_str))
                .unwrap_or_else(|_| words.join(" "));
            match Command::new(&words[0])
                .args(&words[1..])
                .stdin(Stdio::null())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
            {
                Ok(mut child) => {
                    started = Some(Started {
                        stdout: child.stdout.take().map(capture),
                        stderr: child.stderr.take().map(capture),
                        child,
                    })
                }
                Err(e) => {
                    // Nobody will register: stop the world instead of flying it unflown.
                    stop.store(true, Ordering::Relaxed);
                    start_error = Some(if e.kind() == std::io::ErrorKind::NotFound {
                        format!("companion command {command_text}: {} not found", words[0])
                    } else {
                        format!("companion command {command_text}: {e}")
                    });
                }
            }
        })
    }));
    drop(watchdog);
    let (exit_status, exit_code, companion_log) = match started.take() {
        Some(mut s) => {
            let status = wait_bounded(&mut s.child, EXIT_GRACE);
            let join = |h: Option<std::thread::JoinHandle<String>>| {
                h.and_then(|h| h.join().ok()).unwrap_or_default()
            };
            let log = format!("{}{}", join(s.stdout), section("stderr", &join(s.stderr)));
            let (text, code) = describe_status(status);
            (text, code, log)
        }
        None => {
            let why = start_error
                .clone()
                .unwrap_or_else(|| "never started".to_string());
            (why.clone(), None, format!("{why}\n"))
        }
    };
    write_log(&dir, "companion.log", &companion_log);
    if let Some(why) = start_error {
        return error(why);
    }
    let output = match served {
        Ok(Ok(o)) => o,
        Ok(Err(e)) => return error(format!("serving the world: {e}")),
        Err(_) => return error("serving the world panicked".to_string()),
    };
    let mut result = output.result;
    judge(&scenario, &mut result, &output.samples);
    if stop.load(Ordering::Relaxed) {
        result.events.push(crate::report::Event {
            time_s: result.sim_time_s,
            text: format!(
                "stopped after {:.0} s of wall time",
                world_limit.as_secs_f64()
            ),
        });
    }
    result.external_companion = Some(ExternalCompanion {
        command: command_text,
        exit_status,
        exit_code,
    });
    let mut failure = failed_checks(&result);
    let mut output_error = None;
    if let Err(e) = report::write_run(&dir, &result, &output.samples) {
        failure = Some(format!("writing artifacts: {e}"));
        output_error = Some(e.to_string());
    }
    entry_of(&result, &id, failure, output_error)
}

/// Writes a log into the run folder (a log that cannot be written is only a warning: the
/// run's result is what is judged).
fn write_log(dir: &Path, name: &str, text: &str) {
    if let Err(e) = landsim_files::write_atomic(&dir.join(name), text.as_bytes()) {
        tracing::warn!("{}: {e}", dir.join(name).display());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn commands_split_like_a_shell_and_refuse_unknown_placeholders() {
        let c = CompanionCommand::parse(
            "python3 'my dir/land.py' --mavlink {mavlink} --camera={camera}",
        )
        .expect("valid");
        let words = c.substitute(&[
            ("mavlink", "tcpout:127.0.0.1:5".to_string()),
            ("camera", "zenoh:tcp/127.0.0.1:6".to_string()),
        ]);
        assert_eq!(
            words,
            [
                "python3",
                "my dir/land.py",
                "--mavlink",
                "tcpout:127.0.0.1:5",
                "--camera=zenoh:tcp/127.0.0.1:6"
            ]
        );
        for bad in ["", "   ", "x 'open", "x {mavlnk}", "x --a={cameras}"] {
            assert!(CompanionCommand::parse(bad).is_err(), "{bad:?}");
        }
        // Braces that are not a placeholder name are the command's own business.
        assert!(CompanionCommand::parse("jq '{a: 1}' {}").is_ok());
    }

    #[test]
    fn exit_statuses_read_in_words() {
        assert_eq!(describe_status(None).0, "killed after the run ended");
    }

    proptest! {
        #[test]
        fn parsing_any_text_never_panics(text in "\\PC{0,80}") {
            let _ = CompanionCommand::parse(&text);
        }

        #[test]
        fn a_substituted_placeholder_is_one_word(v in "[a-z ]{0,20}") {
            let c = CompanionCommand::parse("run {seed}").expect("valid");
            prop_assert_eq!(c.substitute(&[("seed", v.clone())]), vec!["run".to_string(), v]);
        }
    }
}
