//! Running a folder of scenarios × seeds as one suite: discovery, deterministic sharding,
//! parallel runs with failure isolation, and the artifacts of each run.

use crate::companion::KeyFrame;
use crate::format;
use crate::report::{self, RunResult};
use crate::runner::{self, RunOptions};
use std::path::{Path, PathBuf};

/// One run of the suite: a scenario file with one seed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Job {
    /// The scenario file.
    pub scenario: PathBuf,
    /// The seed (the scenario's own seed plus the seed index).
    pub seed_index: u64,
}

/// What one job produced.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Entry {
    /// Scenario name (file stem when it could not be loaded).
    pub scenario: String,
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
    /// Simulated seconds.
    pub sim_time_s: f64,
    /// Wall seconds.
    pub wall_time_s: f64,
    /// Why it failed, when it did: failed check names, the load error or the panic message.
    pub failure: Option<String>,
    /// The artifacts folder.
    pub artifacts: PathBuf,
    /// When the run's outputs could not be written: the path and the reason. Not in
    /// `summary.json` (it is in `failure`); the CLI turns it into exit 2, since an output
    /// error is an error, not a failed check.
    #[serde(skip)]
    pub output_error: Option<String>,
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

fn stem(path: &Path) -> String {
    path.file_stem().map_or_else(
        || "scenario".to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

fn failed_entry(name: String, seed: Option<u64>, artifacts: PathBuf, why: String) -> Entry {
    Entry {
        scenario: name,
        seed,
        passed: false,
        outcome: "error".to_string(),
        touchdown_m: None,
        clearance_m: None,
        vertical_speed_mps: None,
        sim_time_s: 0.0,
        wall_time_s: 0.0,
        failure: Some(why),
        artifacts,
        output_error: None,
    }
}

/// Runs one job and writes its artifacts under `out`. Never panics: a load error, a run
/// error or a panic inside the run becomes a failed entry with the reason.
pub fn run_job(job: &Job, out: &Path, renderer: sim::kinect::RendererChoice) -> Entry {
    let name = stem(&job.scenario);
    let scenario = match format::load(&job.scenario) {
        Ok(s) => s,
        Err(e) => {
            return failed_entry(name.clone(), None, out.join(&name), e.to_string());
        }
    };
    run_loaded(&scenario, job.seed_index, out, renderer).0
}

/// Runs a scenario that is already loaded (and possibly edited, e.g. by a parameter sweep)
/// with seed index `seed_index`, as [`run_job`] does, and also hands back its result.
pub fn run_loaded(
    scenario: &format::Scenario,
    seed_index: u64,
    out: &Path,
    renderer: sim::kinect::RendererChoice,
) -> (Entry, Option<RunResult>) {
    let scenario = scenario.clone();
    // Seeds wrap: `seed = u64::MAX` with a second seed index is seed 0, not an overflow.
    let seed = scenario.file.seed.wrapping_add(seed_index);
    let dir = out.join(format!("{}-seed{seed}", scenario.name));
    let options = RunOptions {
        seed: Some(seed),
        tlog: None,
        renderer,
    };
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        runner::run(&scenario, &options)
    }));
    let output = match outcome {
        Ok(Ok(o)) => o,
        Ok(Err(e)) => {
            return (
                failed_entry(scenario.name, Some(seed), dir, e.to_string()),
                None,
            )
        }
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".to_string());
            let why = format!("panicked: {msg}");
            return (failed_entry(scenario.name, Some(seed), dir, why), None);
        }
    };
    let mut failure = failed_checks(&output.result);
    let mut output_error = None;
    if let Err(e) = write_artifacts(&dir, &scenario.file.world.scene(), &output) {
        failure = Some(format!("writing artifacts: {e}"));
        output_error = Some(e.to_string());
    }
    let r = &output.result;
    let entry = Entry {
        scenario: r.scenario.clone(),
        seed: Some(seed),
        passed: r.passed && failure.is_none(),
        outcome: r.outcome.clone(),
        touchdown_m: r.touchdown.as_ref().map(|t| t.position_m),
        clearance_m: r.touchdown.as_ref().and_then(|t| t.clearance_m),
        vertical_speed_mps: r.touchdown.as_ref().map(|t| t.vertical_speed_mps),
        sim_time_s: r.sim_time_s,
        wall_time_s: r.wall_time_s,
        failure,
        artifacts: dir,
        output_error,
    };
    (entry, Some(output.result))
}

fn failed_checks(r: &RunResult) -> Option<String> {
    let failed: Vec<String> = r
        .checks
        .iter()
        .filter(|c| !c.passed)
        .map(|c| format!("{}: {}", c.name, c.detail))
        .collect();
    (!failed.is_empty()).then(|| failed.join("; "))
}

/// Writes result.json, trajectory.csv, flight.png, topdown.png, the companion's map.png and
/// decision frames (depth + detector mask PNGs) into `dir`.
pub fn write_artifacts(
    dir: &Path,
    scene: &sim::scene::Scene,
    output: &runner::RunOutput,
) -> Result<(), String> {
    report::write_run(dir, &output.result, &output.samples).map_err(|e| e.to_string())?;
    report::topdown::write_topdown(
        &dir.join("topdown.png"),
        scene,
        &output.samples,
        output.result.landing_point_m,
        output.result.touchdown.as_ref().map(|t| t.position_m),
    )
    .map_err(|e| e.to_string())?;
    if let Some(map) = &output.map {
        report::map::write_map_png(&dir.join("map.png"), map)?;
    }
    for kf in &output.key_frames {
        write_key_frame(dir, kf)?;
    }
    Ok(())
}

fn write_key_frame(dir: &Path, kf: &KeyFrame) -> Result<(), String> {
    let stem = format!("frame{:05}_{}", kf.frame_index, kf.label);
    let depth_bytes: Vec<u8> = kf.depth_mm.iter().flat_map(|d| d.to_be_bytes()).collect();
    write_png(
        &dir.join(format!("{stem}_depth.png")),
        kf.width,
        kf.height,
        png::BitDepth::Sixteen,
        &depth_bytes,
    )?;
    write_png(
        &dir.join(format!("{stem}_mask.png")),
        kf.width,
        kf.height,
        png::BitDepth::Eight,
        &kf.mask,
    )
}

fn write_png(path: &Path, w: u32, h: u32, depth: png::BitDepth, data: &[u8]) -> Result<(), String> {
    write_png_as(path, w, h, png::ColorType::Grayscale, depth, data)
}

/// Writes a PNG atomically; errors name the path.
pub(crate) fn write_png_as(
    path: &Path,
    w: u32,
    h: u32,
    color: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> Result<(), String> {
    landsim_files::write_atomic_with(path, |out| {
        let mut enc = png::Encoder::new(out, w, h);
        enc.set_color(color);
        enc.set_depth(depth);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(data)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
    .map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let e = run_job(&job, dir.path(), sim::kinect::RendererChoice::Cpu);
        assert!(!e.passed);
        assert_eq!(e.outcome, "error");
        assert!(e.failure.unwrap().contains("missing.toml"));
    }
}
