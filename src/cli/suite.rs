//! `landsim suite DIR [--out DIR] [--junit FILE] [--jobs N] [--seeds K] [--shard I/N|auto]
//! [--baseline OLD/summary.json] [--tolerance FIGURE=V]… [--markdown FILE]`: every scenario
//! of a folder × K seeds, in parallel, with a summary a CI job can trust; `landsim suite
//! merge OUT1 OUT2 … --out DIR`: the shards of one suite as one.

use super::{args, bad_input, Verdict};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use landsim_files::write_atomic;
use rayon::prelude::*;
use scenarios::suite::baseline::{self, Comparison, Tolerances};
use scenarios::suite::summary::{self, Summary};
use scenarios::suite::{self, Entry};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Arguments of `landsim suite`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SuiteArgs {
    /// `merge`: combine shard outputs.
    #[command(subcommand)]
    pub command: Option<SuiteCommand>,
    /// Folder of scenario files (`*.toml`).
    #[arg(required = true)]
    pub dir: Option<PathBuf>,
    /// Output folder: one artifacts folder per run (`FILE-seedN`), `summary.json`.
    #[arg(long, default_value = "out/suite")]
    pub out: PathBuf,
    /// Parallel runs, 1 to 1024 (default: one per core).
    #[arg(long, value_parser = args::jobs())]
    pub jobs: Option<usize>,
    /// Seeds per scenario, 1 to 10000: the scenario's seed, +1, … +K−1.
    #[arg(long, default_value_t = 1, value_parser = args::seeds())]
    pub seeds: u64,
    /// Run only share I of N (1-based), e.g. `--shard 2/4`, deterministically; `auto` reads
    /// it from the environment (LANDSIM_SHARD=I/N, JOB_COMPLETION_INDEX with
    /// LANDSIM_SHARD_COUNT, or SLURM_ARRAY_TASK_ID with SLURM_ARRAY_TASK_COUNT).
    #[arg(long)]
    pub shard: Option<String>,
    /// Depth renderer: gpu, cpu or auto.
    #[arg(long, default_value = "auto")]
    pub renderer: String,
    /// Also write each run's replay for Foxglove, `FILE-seedN/run.mcap`.
    #[arg(long)]
    pub mcap: bool,
    /// Fly each run with this external companion instead of the built-in one: the world is
    /// `landsim serve --lockstep` on free ports, and the command's placeholders `{mavlink}`
    /// (tcpout:127.0.0.1:PORT), `{camera}` (zenoh:tcp/127.0.0.1:PORT), `{endpoint}`,
    /// `{mavlink_port}`, `{vehicle}`, `{scenario}`, `{seed}` are substituted (see
    /// docs/COMPANION.md). Its output goes to `FILE-seedN/companion.log`.
    #[arg(long, value_name = "CMD")]
    pub companion: Option<String>,
    /// With --companion: wall seconds the world waits for the companion's registration and
    /// for each ack, 0.1 to 3600.
    #[arg(long, value_name = "S", default_value_t = 5.0,
          value_parser = args::real(super::companion::TIMEOUT_S))]
    pub companion_timeout: f64,
    #[command(flatten)]
    pub report: ReportArgs,
}

/// What `suite` and `suite merge` write besides `summary.json`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// Also write a JUnit XML report here.
    #[arg(long)]
    pub junit: Option<PathBuf>,
    /// Compare each run with the same scenario file and seed in this earlier `summary.json`;
    /// exit 1 only on a regression (a new failure, a drift beyond tolerance, a new run failing).
    #[arg(long)]
    pub baseline: Option<PathBuf>,
    /// With --baseline: a figure's tolerance, FIGURE=VALUE (touchdown_m, clearance_m,
    /// vertical_speed_mps, time_to_land_s, decisions); repeatable.
    #[arg(long = "tolerance")]
    pub tolerances: Vec<String>,
    /// Also write a Markdown summary here (e.g. "$GITHUB_STEP_SUMMARY").
    #[arg(long)]
    pub markdown: Option<PathBuf>,
}

/// Subcommands of `landsim suite`.
#[derive(clap::Subcommand, Debug)]
pub enum SuiteCommand {
    /// Merge the output folders of the shards of one suite: summary, JUnit, baseline
    /// comparison of the whole, and the run folders copied together.
    Merge(MergeArgs),
}

/// Arguments of `landsim suite merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The shards' output folders (each with its `summary.json`).
    #[arg(required = true, num_args = 1..)]
    pub shards: Vec<PathBuf>,
    /// Output folder of the whole suite.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub report: ReportArgs,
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

/// What was checked before any work: the outputs can be written, the baseline reads.
struct Prepared {
    baseline: Option<Summary>,
    tolerances: Tolerances,
}

fn prepare(out: &Path, r: &ReportArgs) -> anyhow::Result<Prepared> {
    let tolerances = Tolerances::default()
        .with_overrides(&r.tolerances)
        .map_err(|e| bad_input(e.to_string()))?;
    if !r.tolerances.is_empty() && r.baseline.is_none() {
        return Err(bad_input("--tolerance belongs to --baseline"));
    }
    let baseline = match &r.baseline {
        Some(p) => Some(Summary::read(p).map_err(|e| bad_input(format!("--baseline {e}")))?),
        None => None,
    };
    landsim_files::prepare_output_dir(out)?;
    for path in [&r.junit, &r.markdown].into_iter().flatten() {
        landsim_files::prepare_output_file(path)?;
    }
    Ok(Prepared {
        baseline,
        tolerances,
    })
}

/// Prints the oracle's four cases per generator with 95 % Wilson intervals.
fn print_oracle(stats: &[suite::summary::OracleStats]) {
    if stats.is_empty() {
        return;
    }
    let pct = |s: &suite::summary::Share| {
        format!(
            "{:>4} {:5.1}% [{:4.1}, {:5.1}]",
            s.count,
            100.0 * s.rate,
            100.0 * s.wilson95[0],
            100.0 * s.wilson95[1]
        )
    };
    println!(
        "{:<18} {:>4}  {:<24} {:<24} {:<24} {:<24} {:>8} {:>9}",
        "oracle",
        "runs",
        "landed correctly",
        "refused correctly",
        "refused wrongly",
        "LANDED WRONGLY",
        "land s",
        "worst m"
    );
    for s in stats {
        println!(
            "{:<18} {:>4}  {:<24} {:<24} {:<24} {:<24} {:>8} {:>9}",
            s.file,
            s.runs,
            pct(&s.landed_correctly),
            pct(&s.refused_correctly),
            pct(&s.refused_wrongly),
            pct(&s.landed_wrongly),
            s.mean_time_to_land_s
                .map_or("-".to_string(), |t| format!("{t:.1}")),
            s.worst_clearance_m
                .map_or("-".to_string(), |c| format!("{c:.3}")),
        );
    }
}

/// Writes `summary.json`, the JUnit XML, the Markdown, prints the table and the baseline
/// comparison, and gives the verdict: with a baseline, fail only on a regression.
fn finish(
    out: &Path,
    summary: &Summary,
    r: &ReportArgs,
    prepared: &Prepared,
) -> anyhow::Result<Verdict> {
    let entries = &summary.runs;
    print_table(entries);
    println!("{} passed, {} failed", summary.passed, summary.failed);
    print_oracle(&summary.oracle);
    write_atomic(&out.join("summary.json"), summary.to_json()?.as_bytes())?;
    write_atomic(
        &out.join("report.html"),
        scenarios::report::html::suite_html(summary, out).as_bytes(),
    )?;
    if let Some(path) = &r.junit {
        write_atomic(path, suite::junit::junit_xml(entries)?.as_bytes())?;
    }
    let comparison: Option<Comparison> = prepared
        .baseline
        .as_ref()
        .map(|b| baseline::compare(b, entries, &prepared.tolerances));
    if let Some(c) = &comparison {
        for line in c.lines() {
            println!("{line}");
        }
        write_atomic(
            &out.join("baseline.json"),
            (serde_json::to_string_pretty(c)? + "\n").as_bytes(),
        )?;
        println!(
            "against the baseline: {}",
            if c.regressed() {
                "REGRESSION"
            } else {
                "no regression"
            }
        );
    }
    if let Some(path) = &r.markdown {
        write_atomic(
            path,
            baseline::markdown(entries, comparison.as_ref()).as_bytes(),
        )?;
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
    Ok(match &comparison {
        Some(c) => Verdict::from_ok(!c.regressed()),
        None => Verdict::from_ok(summary.failed == 0),
    })
}

/// Runs `landsim suite`.
pub fn run(args: &SuiteArgs) -> anyhow::Result<Verdict> {
    if let Some(SuiteCommand::Merge(m)) = &args.command {
        return merge(m);
    }
    let Some(dir) = &args.dir else {
        return Err(bad_input("give a folder of scenarios, or `suite merge`"));
    };
    let renderer: sim::kinect::RendererChoice = args
        .renderer
        .parse()
        .map_err(|e: sim::kinect::KinectError| bad_input(format!("--renderer: {e}")))?;
    let files = suite::discover(dir)
        .map_err(|e| bad_input(format!("{}: cannot read the folder: {e}", dir.display())))?;
    if files.is_empty() {
        return Err(bad_input(format!(
            "{}: no scenario files (*.toml) found",
            dir.display()
        )));
    }
    let mut jobs = suite::jobs(&files, args.seeds).map_err(|e| bad_input(e.to_string()))?;
    let shard = match args.shard.as_deref() {
        None => None,
        Some("auto") => Some(suite::shard_from_env(|k| std::env::var(k).ok()).map_err(bad_input)?),
        Some(text) => Some(suite::parse_shard(text).map_err(bad_input)?),
    };
    if let Some(s) = shard {
        jobs = suite::shard(jobs, s.index, s.count);
    }
    let external = match &args.companion {
        Some(text) => {
            if args.mcap {
                return Err(bad_input(
                    "--mcap is not available with --companion (the replay is recorded by the in-process companion)",
                ));
            }
            let command = suite::external::CompanionCommand::parse(text)
                .map_err(|e| bad_input(format!("--companion {text:?}: {e}")))?;
            Some(suite::external::ExternalSetup {
                command,
                companion_timeout_s: args.companion_timeout,
            })
        }
        None => None,
    };
    let prepared = prepare(&args.out, &args.report)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()
        .context("starting the worker threads")?;
    let total = jobs.len();
    // A terminal gets a progress bar; a CI log one line per finished run.
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::new(total as u64);
        if let Ok(style) =
            ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} {msg}")
        {
            bar.set_style(style);
        }
        bar
    });
    let done = AtomicUsize::new(0);
    let entries: Vec<Entry> = pool.install(|| {
        jobs.par_iter()
            .map(|job| {
                let started = std::time::Instant::now();
                let entry = match &external {
                    Some(setup) => suite::external::run_job(job, &args.out, setup),
                    None => suite::run_job(job, &args.out, renderer, args.mcap),
                };
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                match &bar {
                    Some(bar) => bar.inc(1),
                    None => eprintln!(
                        "[{n}/{total}] {} seed {} {} {:.1} s",
                        entry.file,
                        entry.seed.map_or("-".to_string(), |s| s.to_string()),
                        if entry.passed {
                            "PASS"
                        } else if entry.is_error() {
                            "ERROR"
                        } else {
                            "FAIL"
                        },
                        started.elapsed().as_secs_f64()
                    ),
                }
                entry
            })
            .collect()
    });
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let scenarios = files.iter().map(|f| suite::stem(f)).collect();
    let summary = Summary::new(scenarios, args.seeds, shard, entries);
    finish(&args.out, &summary, &args.report, &prepared)
}

/// Runs `landsim suite merge`.
fn merge(args: &MergeArgs) -> anyhow::Result<Verdict> {
    let mut shards = Vec::with_capacity(args.shards.len());
    for dir in &args.shards {
        let s = Summary::read(&dir.join("summary.json")).map_err(|e| bad_input(e.to_string()))?;
        shards.push((dir.clone(), s));
    }
    let merged = summary::merge(&shards).map_err(|e| bad_input(e.to_string()))?;
    let prepared = prepare(&args.out, &args.report)?;
    for (dir, s) in &shards {
        for run in &s.runs {
            suite::copy_run(&dir.join(&run.artifacts), &args.out.join(&run.artifacts))
                .map_err(|e| anyhow::anyhow!("copying a run folder: {e}"))?;
        }
    }
    finish(&args.out, &merged, &args.report, &prepared)
}
