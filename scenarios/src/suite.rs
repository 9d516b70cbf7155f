//! Running a folder of scenarios × seeds as one suite: discovery, deterministic sharding,
//! parallel runs with failure isolation, and the artifacts of each run.
//!
//! Each run writes into its own folder `OUT/FILE-seedN`, named after the scenario *file*
//! (unique within a suite's folder, unlike the scenario's `name`), and writes its
//! `result.json` last: a folder with a `result.json` is complete.
//!
//! The submodules turn the entries into what CI reads: [`summary`] (`summary.json`, its
//! format and version, shards and merging), [`junit`] (JUnit XML) and [`baseline`]
//! (comparison with an earlier summary, and the Markdown table of a CI job summary).

pub mod baseline;
pub mod external;
pub mod junit;
pub mod summary;

use crate::format;
use crate::report::{self, CheckResult, RunResult};
use crate::runner::{self, RunOptions};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One run of the suite: a scenario file with one seed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Job {
    /// The scenario file.
    pub scenario: PathBuf,
    /// The seed (the scenario's own seed plus the seed index).
    pub seed_index: u64,
}

/// What one job produced: one element of `summary.json`'s `runs`. Fields added by later
/// versions are ignored when an older reader deserialises it, and fields missing from an
/// older file take their defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// Scenario name (file stem when it could not be loaded).
    pub scenario: String,
    /// The scenario file's stem: unique within a suite, the run folder's name stem.
    #[serde(default)]
    pub file: String,
    /// The seed index (0 for the scenario's own seed, 1 for the next, …).
    #[serde(default)]
    pub seed_index: u64,
    /// The seed used (None when the file could not be loaded).
    pub seed: Option<u64>,
    /// Whether every check passed.
    pub passed: bool,
    /// Outcome, or `error` when the run could not be carried out.
    pub outcome: String,
    /// Touchdown point [x, y, z], metres.
    pub touchdown_m: Option<[f64; 3]>,
    /// Clearance from the nearest obstacle at touchdown, metres.
    pub clearance_m: Option<f64>,
    /// Touchdown vertical speed, m/s.
    pub vertical_speed_mps: Option<f64>,
    /// Simulated time of the touchdown when the run landed, seconds.
    #[serde(default)]
    pub time_to_land_s: Option<f64>,
    /// The companion's decisions (`companion → …` events); None without a result.
    #[serde(default)]
    pub decisions: Option<u64>,
    /// Simulated seconds.
    pub sim_time_s: f64,
    /// Wall seconds.
    pub wall_time_s: f64,
    /// Why it failed, when it did: failed check names, the load error or the panic message.
    pub failure: Option<String>,
    /// Every check of the run, as in its `result.json` (empty when it did not run).
    #[serde(default)]
    pub checks: Vec<CheckResult>,
    /// The oracle's case (`[expect] outcome = "oracle"` runs only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verdict: Option<crate::procedural::Verdict>,
    /// The artifacts folder, relative to the suite's output folder (`desk_edge-seed1`).
    pub artifacts: PathBuf,
    /// When the run's outputs could not be written: the path and the reason. Not in
    /// `summary.json` (it is in `failure`); the CLI turns it into exit 2, since an output
    /// error is an error, not a failed check.
    #[serde(skip)]
    pub output_error: Option<String>,
}

impl Entry {
    /// Whether the harness itself failed (the file did not load, the run errored or
    /// panicked) rather than a check: `outcome` is `error`.
    pub fn is_error(&self) -> bool {
        self.outcome == ERROR_OUTCOME
    }
}

/// The `outcome` of a run the harness could not carry out.
pub const ERROR_OUTCOME: &str = "error";

/// The run folder's name: the scenario file's stem and the seed.
pub fn run_dir_name(file: &str, seed: u64) -> String {
    format!("{file}-seed{seed}")
}

/// Scenario files (`*.toml`) directly in `dir`, sorted by name.
pub fn discover(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml") && p.is_file())
        .collect();
    files.sort();
    Ok(files)
}

/// At most this many seeds per scenario (`--seeds`).
pub const MAX_SEEDS: u64 = 10_000;

/// At most this many runs in one suite (scenarios × seeds).
pub const MAX_JOBS: usize = 1_000_000;

/// A suite too large to list.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum JobsError {
    /// The seed count is 0 or above [`MAX_SEEDS`].
    #[error("--seeds {0}: expected 1..={MAX_SEEDS} seeds per scenario")]
    Seeds(u64),
    /// More runs than [`MAX_JOBS`].
    #[error("{scenarios} scenarios × {seeds} seeds is more than {MAX_JOBS} runs")]
    TooMany {
        /// Scenario files.
        scenarios: usize,
        /// Seeds per scenario.
        seeds: u64,
    },
}

/// Every (scenario, seed index) pair, scenarios outer, seeds inner. Refuses a seed count
/// outside 1..=[`MAX_SEEDS`] and a suite of more than [`MAX_JOBS`] runs before allocating.
pub fn jobs(scenarios: &[PathBuf], seeds: u64) -> Result<Vec<Job>, JobsError> {
    if !(1..=MAX_SEEDS).contains(&seeds) {
        return Err(JobsError::Seeds(seeds));
    }
    let total = usize::try_from(seeds)
        .ok()
        .and_then(|k| k.checked_mul(scenarios.len()))
        .filter(|n| *n <= MAX_JOBS)
        .ok_or(JobsError::TooMany {
            scenarios: scenarios.len(),
            seeds,
        })?;
    let mut all = Vec::with_capacity(total);
    for s in scenarios {
        all.extend((0..seeds).map(|k| Job {
            scenario: s.clone(),
            seed_index: k,
        }));
    }
    Ok(all)
}

/// The deterministic share `index` (1-based) of `count` shards: every `count`-th job.
pub fn shard(jobs: Vec<Job>, index: usize, count: usize) -> Vec<Job> {
    jobs.into_iter()
        .enumerate()
        .filter(|(i, _)| count > 0 && index >= 1 && i % count == index - 1)
        .map(|(_, j)| j)
        .collect()
}

/// Most shards a suite may be split into.
pub const MAX_SHARDS: usize = 100_000;

/// Parses `I/N` (1 ≤ I ≤ N ≤ [`MAX_SHARDS`]).
pub fn parse_shard(text: &str) -> Result<summary::Shard, String> {
    let parse = || -> Option<summary::Shard> {
        let (i, n) = text.split_once('/')?;
        let (index, count) = (i.trim().parse().ok()?, n.trim().parse().ok()?);
        ((1..=MAX_SHARDS).contains(&count) && (1..=count).contains(&index))
            .then_some(summary::Shard { index, count })
    };
    parse().ok_or_else(|| {
        format!("--shard {text}: expected I/N with 1 <= I <= N <= {MAX_SHARDS}, or auto")
    })
}

/// The variables `--shard auto` reads, in the order it tries them.
pub const SHARD_ENV_HELP: &str = "LANDSIM_SHARD=I/N (e.g. from a GitHub Actions matrix), \
JOB_COMPLETION_INDEX (0-based, Kubernetes Indexed Job) with LANDSIM_SHARD_COUNT, or \
SLURM_ARRAY_TASK_ID with SLURM_ARRAY_TASK_COUNT (and SLURM_ARRAY_TASK_MIN, default 0)";

/// The shard of `--shard auto`, from the environment of the common runners (`var` looks a
/// variable up): `LANDSIM_SHARD=I/N` set explicitly (a GitHub Actions matrix), a Kubernetes
/// Indexed Job's 0-based `JOB_COMPLETION_INDEX` with `LANDSIM_SHARD_COUNT` (the Job's
/// `completions`, which Kubernetes does not expose), or a Slurm array's
/// `SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN` (default 0) out of `SLURM_ARRAY_TASK_COUNT`.
pub fn shard_from_env(var: impl Fn(&str) -> Option<String>) -> Result<summary::Shard, String> {
    let num = |name: &str| -> Result<Option<usize>, String> {
        var(name)
            .map(|v| {
                v.trim()
                    .parse::<usize>()
                    .map_err(|_| format!("--shard auto: {name}={v} is not a whole number ≥ 0"))
            })
            .transpose()
    };
    let checked = |index: usize, count: usize, from: &str| {
        parse_shard(&format!("{index}/{count}"))
            .map_err(|_| format!("--shard auto: {from} gives shard {index}/{count}, outside 1..=N"))
    };
    if let Some(text) = var("LANDSIM_SHARD") {
        return parse_shard(&text).map_err(|e| format!("--shard auto: LANDSIM_SHARD: {e}"));
    }
    if let Some(i) = num("JOB_COMPLETION_INDEX")? {
        let n = num("LANDSIM_SHARD_COUNT")?.ok_or(
            "--shard auto: JOB_COMPLETION_INDEX is set but LANDSIM_SHARD_COUNT (the Job's completions) is not",
        )?;
        return checked(i + 1, n, "JOB_COMPLETION_INDEX");
    }
    if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
        let n = num("SLURM_ARRAY_TASK_COUNT")?
            .ok_or("--shard auto: SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not")?;
        let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let i = id
            .checked_sub(min)
            .ok_or("--shard auto: SLURM_ARRAY_TASK_ID is below SLURM_ARRAY_TASK_MIN")?;
        return checked(i + 1, n, "SLURM_ARRAY_TASK_ID");
    }
    Err(format!(
        "--shard auto: none of the shard variables is set ({SHARD_ENV_HELP})"
    ))
}

/// The largest artifact file [`copy_run`] copies: 256 MiB.
pub const ARTIFACT_FILE_LIMIT: landsim_files::Limit =
    landsim_files::Limit::new(256 * landsim_files::MIB, "a run artifact");

/// Copies the files of a run folder `from` into `to` (created), each atomically and
/// `result.json` last, so the copy is complete once it holds a `result.json`. A missing
/// `from` (a run that never wrote a folder) copies nothing.
pub fn copy_run(from: &Path, to: &Path) -> Result<(), String> {
    let entries = match std::fs::read_dir(from) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(format!("{}: {e}", from.display())),
    };
    std::fs::create_dir_all(to).map_err(|e| format!("{}: {e}", to.display()))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort_by_key(|p| (p.file_name().is_some_and(|n| n == "result.json"), p.clone()));
    for f in files {
        let bytes =
            landsim_files::read_limited(&f, ARTIFACT_FILE_LIMIT).map_err(|e| e.to_string())?;
        let Some(name) = f.file_name() else { continue };
        landsim_files::write_atomic(&to.join(name), &bytes).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// A scenario file's stem (`scenario` when it has none).
pub fn stem(path: &Path) -> String {
    path.file_stem().map_or_else(
        || "scenario".to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// What identifies a run in a suite: the scenario file stem, the seed index and the folder.
struct RunId<'a> {
    file: &'a str,
    seed_index: u64,
    dir: PathBuf,
}

fn failed_entry(name: String, id: &RunId<'_>, seed: Option<u64>, why: String) -> Entry {
    Entry {
        scenario: name,
        file: id.file.to_string(),
        seed_index: id.seed_index,
        seed,
        passed: false,
        outcome: ERROR_OUTCOME.to_string(),
        touchdown_m: None,
        clearance_m: None,
        vertical_speed_mps: None,
        time_to_land_s: None,
        decisions: None,
        sim_time_s: 0.0,
        wall_time_s: 0.0,
        failure: Some(why),
        checks: Vec::new(),
        verdict: None,
        artifacts: id.dir.clone(),
        output_error: None,
    }
}

/// A job's scenario, or the failed entry (run folder named after the file) that says why it
/// does not load.
pub(crate) fn load_job(job: &Job) -> Result<format::Scenario, Box<Entry>> {
    format::load(&job.scenario).map_err(|e| {
        let name = stem(&job.scenario);
        let id = RunId {
            file: &name,
            seed_index: job.seed_index,
            dir: PathBuf::from(&name),
        };
        tracing::warn!(scenario = %job.scenario.display(), "{e}");
        Box::new(failed_entry(name.clone(), &id, None, e.to_string()))
    })
}

/// Runs one job and writes its artifacts under `out` (with `mcap`, also the replay
/// `run.mcap`, see [`crate::report::mcap`]). Never panics: a load error, a run error or a
/// panic inside the run becomes a failed entry with the reason.
pub fn run_job(job: &Job, out: &Path, renderer: sim::kinect::RendererChoice, mcap: bool) -> Entry {
    let scenario = match load_job(job) {
        Ok(s) => s,
        Err(entry) => return *entry,
    };
    run_loaded(&scenario, job.seed_index, out, renderer, mcap).0
}

/// Runs a scenario that is already loaded (and possibly edited, e.g. by a parameter sweep)
/// with seed index `seed_index`, as [`run_job`] does, and also hands back its result. The
/// run's folder is `out/FILE-seedN` (the stem of `scenario.path`); the entry's `artifacts`
/// is that folder relative to `out`.
pub fn run_loaded(
    scenario: &format::Scenario,
    seed_index: u64,
    out: &Path,
    renderer: sim::kinect::RendererChoice,
    mcap: bool,
) -> (Entry, Option<RunResult>) {
    // Seeds wrap: `seed = u64::MAX` with a second seed index is seed 0, not an overflow.
    let seed = scenario.file.seed.wrapping_add(seed_index);
    let file = stem(&scenario.path);
    let id = RunId {
        file: &file,
        seed_index,
        dir: PathBuf::from(run_dir_name(&file, seed)),
    };
    // The world of this seed, drawn once for the run and its artifacts.
    let scenario = match scenario.resolved(seed) {
        Ok(s) => s,
        Err(e) => {
            return (
                failed_entry(scenario.name.clone(), &id, Some(seed), e.to_string()),
                None,
            )
        }
    };
    let dir = out.join(&id.dir);
    let options = RunOptions {
        seed: Some(seed),
        tlog: None,
        renderer,
        mcap: mcap.then(|| dir.join(report::mcap::MCAP_FILE)),
    };
    if mcap {
        if let Err(e) = std::fs::create_dir_all(&dir) {
            let why = format!("{}: {e}", dir.display());
            return (failed_entry(scenario.name, &id, Some(seed), why), None);
        }
    }
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        runner::run(&scenario, &options)
    }));
    let output = match outcome {
        Ok(Ok(o)) => o,
        Ok(Err(e)) => {
            tracing::warn!(scenario = %scenario.name, seed, "run failed: {e}");
            return (
                failed_entry(scenario.name, &id, Some(seed), e.to_string()),
                None,
            );
        }
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".to_string());
            let why = format!("panicked: {msg}");
            tracing::error!(scenario = %scenario.name, seed, "{why}");
            return (failed_entry(scenario.name, &id, Some(seed), why), None);
        }
    };
    let mut failure = failed_checks(&output.result);
    let mut output_error = None;
    if let Err(e) = write_artifacts(&dir, &scenario.file.world.scene(), &output)
        .and_then(|()| crate::procedural::write_world(&dir, &scenario).map_err(|e| e.to_string()))
    {
        failure = Some(format!("writing artifacts: {e}"));
        output_error = Some(e.to_string());
    }
    let entry = entry_of(&output.result, &id, failure, output_error);
    (entry, Some(output.result))
}

/// The entry of a run that produced `r`; `failure` is why it failed beyond its checks
/// (already including the failed checks when they are to be named).
fn entry_of(
    r: &RunResult,
    id: &RunId<'_>,
    failure: Option<String>,
    output_error: Option<String>,
) -> Entry {
    Entry {
        scenario: r.scenario.clone(),
        file: id.file.to_string(),
        seed_index: id.seed_index,
        seed: Some(r.seed),
        passed: r.passed && failure.is_none(),
        outcome: r.outcome.clone(),
        touchdown_m: r.touchdown.as_ref().map(|t| t.position_m),
        clearance_m: r.touchdown.as_ref().and_then(|t| t.clearance_m),
        vertical_speed_mps: r.touchdown.as_ref().map(|t| t.vertical_speed_mps),
        time_to_land_s: (r.outcome == "landed")
            .then(|| r.touchdown.as_ref().map(|t| t.time_s))
            .flatten(),
        decisions: Some(decision_count(r)),
        sim_time_s: r.sim_time_s,
        wall_time_s: r.wall_time_s,
        failure,
        checks: r.checks.clone(),
        verdict: r.oracle.as_ref().map(|o| o.verdict),
        artifacts: id.dir.clone(),
        output_error,
    }
}

/// The prefix of every companion decision in a run's events.
pub const DECISION_PREFIX: &str = "companion → ";

/// How many decisions the companion took in a run (its `companion → …` events).
pub fn decision_count(r: &RunResult) -> u64 {
    r.events
        .iter()
        .filter(|e| e.text.starts_with(DECISION_PREFIX))
        .count() as u64
}

/// One check in words with its value and limit: `touchdown_within: 1.32 (limit 1) — …`.
pub fn describe_check(c: &CheckResult) -> String {
    let numbers = match (c.value, c.limit) {
        (Some(v), Some(l)) => format!(" = {v:.3} (limit {l})"),
        (Some(v), None) => format!(" = {v:.3}"),
        _ => String::new(),
    };
    format!("{}{numbers}: {}", c.name, c.detail)
}

fn failed_checks(r: &RunResult) -> Option<String> {
    let failed: Vec<String> = r
        .checks
        .iter()
        .filter(|c| !c.passed)
        .map(describe_check)
        .collect();
    (!failed.is_empty()).then(|| failed.join("; "))
}

pub use crate::report::artifacts::{
    draw_disc, floor_polarity, preview_rgb, preview_size, write_artifacts, MASK_FLOOR,
    MASK_OBSTACLE, MASK_UNKNOWN, PREVIEW_STEP,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::companion::KeyFrame;

    #[test]
    fn the_disc_is_drawn_where_the_camera_sees_it() {
        // A 320 × 240 camera 2 m above the origin looking straight down (image top toward +x).
        let m = glam::DMat3::from_cols(
            glam::DVec3::new(0.0, -1.0, 0.0),
            glam::DVec3::new(-1.0, 0.0, 0.0),
            glam::DVec3::new(0.0, 0.0, -1.0),
        );
        let view = report::view::FrameView {
            frame_index: 7,
            position_m: glam::DVec3::new(0.0, 0.0, 2.0),
            orientation: glam::DQuat::from_mat3(&m),
            intrinsics: sim::kinect::camera::Intrinsics {
                fx: 290.0,
                fy: 290.0,
                cx: 160.0,
                cy: 120.0,
            },
            width: 320,
            height: 240,
        };
        let kf = KeyFrame {
            frame_index: 7,
            label: "accept".into(),
            width: 320,
            height: 240,
            depth_mm: vec![2000; 320 * 240],
            mask: vec![detector::mask::GROUND; 320 * 240],
        };
        let plain = preview_rgb(&kf);
        let mut rgb = plain.clone();
        draw_disc(&mut rgb, &kf, &view, ([0.0, 0.0, 0.0], 0.5));
        let (pw, _) = preview_size(320, 240);
        let changed: Vec<(usize, usize)> = (0..rgb.len() / 3)
            .filter(|&i| rgb[3 * i..3 * i + 3] != plain[3 * i..3 * i + 3])
            .map(|i| (i % pw as usize, i / pw as usize))
            .collect();
        assert!(!changed.is_empty());
        // The rim lies 0.5 m × 290 px / 2 m = 72.5 px from the centre (160, 120), in preview
        // pixels (half size) 36 from (80, 60); the centre cross reaches 4 preview pixels.
        for &(x, y) in &changed {
            let r = ((x as f64 + 0.5 - 80.0).powi(2) + (y as f64 + 0.5 - 60.0).powi(2)).sqrt();
            assert!(
                r < 6.5 || (r - 36.25).abs() < 2.5,
                "pixel ({x}, {y}) at {r}"
            );
        }
        assert!(changed.iter().any(|&(x, y)| {
            let r = ((x as f64 + 0.5 - 80.0).powi(2) + (y as f64 + 0.5 - 60.0).powi(2)).sqrt();
            (r - 36.25).abs() < 2.5
        }));
        // A disc behind the camera draws nothing.
        let mut behind = plain.clone();
        draw_disc(&mut behind, &kf, &view, ([0.0, 0.0, 5.0], 0.5));
        assert_eq!(behind, plain);
    }

    #[test]
    fn shards_partition_the_jobs() {
        let files: Vec<PathBuf> = (0..5)
            .map(|i| PathBuf::from(format!("s{i}.toml")))
            .collect();
        let all = jobs(&files, 3).unwrap();
        assert_eq!(all.len(), 15);
        let mut seen = Vec::new();
        for i in 1..=4 {
            seen.extend(shard(all.clone(), i, 4));
        }
        seen.sort_by(|a, b| (&a.scenario, a.seed_index).cmp(&(&b.scenario, b.seed_index)));
        let mut expected = all.clone();
        expected.sort_by(|a, b| (&a.scenario, a.seed_index).cmp(&(&b.scenario, b.seed_index)));
        assert_eq!(
            seen, expected,
            "the shards together are the whole suite, once"
        );
        assert_eq!(shard(all.clone(), 2, 4), shard(all, 2, 4), "deterministic");
    }

    #[test]
    fn the_shard_comes_from_the_runner_environment() {
        use summary::Shard;
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        let s = |index, count| Ok(Shard { index, count });
        assert_eq!(shard_from_env(env(&[("LANDSIM_SHARD", "2/3")])), s(2, 3));
        assert_eq!(
            shard_from_env(env(&[
                ("JOB_COMPLETION_INDEX", "0"),
                ("LANDSIM_SHARD_COUNT", "4")
            ])),
            s(1, 4)
        );
        assert_eq!(
            shard_from_env(env(&[
                ("SLURM_ARRAY_TASK_ID", "5"),
                ("SLURM_ARRAY_TASK_COUNT", "5"),
                ("SLURM_ARRAY_TASK_MIN", "1")
            ])),
            s(5, 5)
        );
        assert!(shard_from_env(env(&[])).is_err());
        assert!(shard_from_env(env(&[
            ("JOB_COMPLETION_INDEX", "3"),
            ("LANDSIM_SHARD_COUNT", "3")
        ]))
        .is_err());
        assert!(shard_from_env(env(&[
            ("JOB_COMPLETION_INDEX", "x"),
            ("LANDSIM_SHARD_COUNT", "3")
        ]))
        .is_err());
        assert!(shard_from_env(env(&[("JOB_COMPLETION_INDEX", "1")])).is_err());
        assert!(
            parse_shard("0/3").is_err() && parse_shard("4/3").is_err() && parse_shard("1").is_err()
        );
    }

    #[test]
    fn huge_seed_counts_are_refused_before_allocating() {
        let files = vec![PathBuf::from("a.toml"), PathBuf::from("b.toml")];
        assert_eq!(jobs(&files, u64::MAX), Err(JobsError::Seeds(u64::MAX)));
        assert_eq!(jobs(&files, 0), Err(JobsError::Seeds(0)));
        assert_eq!(jobs(&files, MAX_SEEDS).unwrap().len(), 20_000);
        let many = vec![PathBuf::from("s.toml"); 101];
        assert!(matches!(
            jobs(&many, MAX_SEEDS),
            Err(JobsError::TooMany { .. })
        ));
    }

    #[test]
    fn a_missing_scenario_is_a_failed_entry_not_a_panic() {
        let dir = tempfile::tempdir().unwrap();
        let job = Job {
            scenario: dir.path().join("missing.toml"),
            seed_index: 0,
        };
        let e = run_job(&job, dir.path(), sim::kinect::RendererChoice::Cpu, false);
        assert!(!e.passed);
        assert_eq!(e.outcome, "error");
        assert!(e.failure.unwrap().contains("missing.toml"));
    }
}
