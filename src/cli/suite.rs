//! `landsim suite DIR [--out DIR] [--junit FILE] [--jobs N] [--seeds K] [--shard I/N]`:
//! every scenario of a folder × K seeds, in parallel, with a summary a CI job can trust.

use super::{args, bad_input, Verdict};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use landsim_files::write_atomic;
use rayon::prelude::*;
use scenarios::suite::{self, Entry};
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `landsim suite`.
#[derive(clap::Args, Debug)]
pub struct SuiteArgs {
    /// Folder of scenario files (`*.toml`).
    pub dir: PathBuf,
    /// Output folder: one artifacts folder per run, `summary.json`.
    #[arg(long, default_value = "out/suite")]
    pub out: PathBuf,
    /// Also write a JUnit XML report here.
    #[arg(long)]
    pub junit: Option<PathBuf>,
    /// Parallel runs, 1 to 1024 (default: one per core).
    #[arg(long, value_parser = args::jobs())]
    pub jobs: Option<usize>,
    /// Seeds per scenario, 1 to 10000: the scenario's seed, +1, … +K−1.
    #[arg(long, default_value_t = 1, value_parser = args::seeds())]
    pub seeds: u64,
    /// Run only share I of N (1-based), e.g. `--shard 2/4`, deterministically.
    #[arg(long)]
    pub shard: Option<String>,
    /// Depth renderer: gpu, cpu or auto.
    #[arg(long, default_value = "auto")]
    pub renderer: String,
}

fn parse_shard(text: &str) -> anyhow::Result<(usize, usize)> {
    let parse = || -> Option<(usize, usize)> {
        let (i, n) = text.split_once('/')?;
        let (i, n) = (i.trim().parse().ok()?, n.trim().parse().ok()?);
        (n >= 1 && (1..=n).contains(&i)).then_some((i, n))
    };
    parse().ok_or_else(|| bad_input(format!("--shard {text}: expected I/N with 1 <= I <= N")))
}

fn junit(entries: &[Entry]) -> anyhow::Result<String> {
    use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};
    let mut suite = TestSuite::new("landsim scenarios");
    for e in entries {
        let name = match e.seed {
            Some(seed) => format!("{} (seed {seed})", e.scenario),
            None => e.scenario.clone(),
        };
        let status = if e.passed {
            TestCaseStatus::success()
        } else {
            let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
            s.set_message(e.failure.clone().unwrap_or_else(|| e.outcome.clone()));
            s
        };
        let mut case = TestCase::new(name, status);
        case.set_time(Duration::from_secs_f64(e.wall_time_s.max(0.0)));
        suite.add_test_case(case);
    }
    let mut report = Report::new("landsim");
    report.add_test_suite(suite);
    Ok(report.to_string()?)
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("-".to_string(), |x| format!("{x:.digits$}"))
}

fn print_table(entries: &[Entry]) {
    println!(
        "{:<24} {:>5} {:<10} {:>16} {:>10} {:>7} {:>8}  result",
        "scenario", "seed", "outcome", "touchdown [m]", "clearance", "v_z", "sim [s]"
    );
    for e in entries {
        let td = e
            .touchdown_m
            .map_or("-".to_string(), |p| format!("({:.2}, {:.2})", p[0], p[1]));
        println!(
            "{:<24} {:>5} {:<10} {:>16} {:>10} {:>7} {:>8.1}  {}",
            e.scenario,
            e.seed.map_or("-".to_string(), |s| s.to_string()),
            e.outcome,
            td,
            fmt_opt(e.clearance_m, 2),
            fmt_opt(e.vertical_speed_mps, 2),
            e.sim_time_s,
            if e.passed {
                "PASS".to_string()
            } else {
                format!("FAIL: {}", e.failure.as_deref().unwrap_or(""))
            }
        );
    }
}

/// Runs `landsim suite`.
pub fn run(args: &SuiteArgs) -> anyhow::Result<Verdict> {
    let renderer: sim::kinect::RendererChoice = args
        .renderer
        .parse()
        .map_err(|e: sim::kinect::KinectError| bad_input(format!("--renderer: {e}")))?;
    let files = suite::discover(&args.dir).map_err(|e| {
        bad_input(format!(
            "{}: cannot read the folder: {e}",
            args.dir.display()
        ))
    })?;
    if files.is_empty() {
        return Err(bad_input(format!(
            "{}: no scenario files (*.toml) found",
            args.dir.display()
        )));
    }
    let mut jobs = suite::jobs(&files, args.seeds).map_err(|e| bad_input(e.to_string()))?;
    if let Some(s) = &args.shard {
        let (i, n) = parse_shard(s)?;
        jobs = suite::shard(jobs, i, n);
    }
    landsim_files::prepare_output_dir(&args.out)?;
    if let Some(path) = &args.junit {
        landsim_files::prepare_output_file(path)?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()
        .context("starting the worker threads")?;
    let bar = ProgressBar::new(jobs.len() as u64);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} {msg}") {
        bar.set_style(style);
    }
    let entries: Vec<Entry> = pool.install(|| {
        jobs.par_iter()
            .map(|job| {
                let entry = suite::run_job(job, &args.out, renderer);
                bar.inc(1);
                entry
            })
            .collect()
    });
    bar.finish_and_clear();
    print_table(&entries);
    let passed = entries.iter().filter(|e| e.passed).count();
    println!("{passed} passed, {} failed", entries.len() - passed);
    let summary = serde_json::to_string_pretty(&entries)? + "\n";
    let summary_path = args.out.join("summary.json");
    write_atomic(&summary_path, summary.as_bytes())?;
    if let Some(path) = &args.junit {
        write_atomic(path, junit(&entries)?.as_bytes())?;
    }
    let unwritten: Vec<&String> = entries
        .iter()
        .filter_map(|e| e.output_error.as_ref())
        .collect();
    if let Some(first) = unwritten.first() {
        anyhow::bail!(
            "{} of {} runs could not write their outputs (exit 2, not a failed check); first: {first}",
            unwritten.len(),
            entries.len()
        );
    }
    Ok(Verdict::from_ok(passed == entries.len()))
}
