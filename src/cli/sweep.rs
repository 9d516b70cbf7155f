//! `landsim sweep DATASET --methods M,… --thresholds FROM:TO:STEP --out DIR`: ROC, accuracy
//! against threshold and per-frame accuracy / fit RMS of each method over a labelled
//! dataset; `landsim sweep --landing DIR --param KEY=FROM:TO:STEP [--param KEY2=…]
//! [--require 'success>=0.95']… --seeds K --out DIR`: landing outcomes of whole flights
//! against any numeric scenario key, or a grid of two; the gates make the exit code.

use super::dataset::progress_bar;
use super::{args, bad_input, Verdict};
use anyhow::Context;
use scenarios::sweep::landing::{self, LandingOptions};
use scenarios::sweep::{self, SweepConfig};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `landsim sweep`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// A labelled dataset folder (what `landsim dataset` writes, or `../shared/realdata`).
    pub dataset: Option<PathBuf>,
    /// Methods, comma-separated, names of the registry (`landsim detect --help`): a1, a2, a3,
    /// lz, lz-attitude, vdisp, ransac, forward-level, forward.
    #[arg(long, default_value = "a1,a2,a3,lz,vdisp,ransac")]
    pub methods: String,
    /// Base thresholds T0 to sweep, mm: FROM:TO:STEP.
    #[arg(long, default_value = "10:150:10", allow_hyphen_values = true)]
    pub thresholds: String,
    /// Depth growth k of T(z) = max(T0, k z²), mm/m² (0 = a constant threshold, as in the
    /// thesis).
    #[arg(long, default_value_t = 7.0, allow_hyphen_values = true,
          value_parser = args::real(args::GROWTH_MM_PER_M2))]
    pub growth: f64,
    /// Output folder.
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
    /// Worker threads, 1 to 1024 (default: one per core).
    #[arg(long, value_parser = args::jobs())]
    pub jobs: Option<usize>,
    /// Sweep landing outcomes instead: a folder of scenarios (or one scenario file).
    #[arg(long, conflicts_with = "dataset")]
    pub landing: Option<PathBuf>,
    /// With --landing: a numeric scenario key by dotted path and its values,
    /// KEY=FROM:TO:STEP (companion.consistent_frames, vehicle.params.LAND_SPEED,
    /// world.wind.mean_enu_mps.0, detector.threshold_mm, …); twice for a grid of two.
    #[arg(long, allow_hyphen_values = true)]
    pub param: Vec<String>,
    /// With --landing: a gate every swept point must meet, METRIC OP NUMBER with METRIC one of
    /// success, unsafe, refusal (rates 0–1), crashes, time_to_land (s); e.g. 'success>=0.95',
    /// 'unsafe==0'. Repeatable; exit 1 when one fails.
    #[arg(long)]
    pub require: Vec<String>,
    /// With --landing: seeds per scenario, 1 to 10000.
    #[arg(long, default_value_t = 1, value_parser = args::seeds())]
    pub seeds: u64,
    /// With --landing: a touchdown closer than this to an obstacle is unsafe, m (default:
    /// each scenario's expect.min_obstacle_clearance_m, else 0.05).
    #[arg(long, value_parser = args::real(sim::limits::DISTANCE_M))]
    pub clearance: Option<f64>,
    /// With --landing: depth renderer gpu, cpu or auto.
    #[arg(long, default_value = "auto")]
    pub renderer: String,
}

fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.1}", 100.0 * x)
    } else {
        "-".into()
    }
}

/// Runs `landsim sweep`.
pub fn run(args: &SweepArgs) -> anyhow::Result<Verdict> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()
        .context("starting the worker threads")?;
    match (&args.dataset, &args.landing) {
        (Some(d), None) => {
            if !args.param.is_empty() || !args.require.is_empty() {
                return Err(bad_input("--param and --require belong to --landing"));
            }
            pool.install(|| roc(args, d))
        }
        (None, Some(dir)) => pool.install(|| landing(args, dir)),
        _ => Err(bad_input(
            "give a DATASET folder, or --landing DIR --param NAME=FROM:TO:STEP",
        )),
    }
}

fn roc(args: &SweepArgs, dir: &std::path::Path) -> anyhow::Result<Verdict> {
    let methods =
        sweep::parse_methods(&args.methods).map_err(|e| bad_input(format!("--methods: {e}")))?;
    let thresholds =
        sweep::parse_range(&args.thresholds).map_err(|e| bad_input(format!("--thresholds {e}")))?;
    if thresholds[0] <= 0.0 {
        return Err(bad_input(format!(
            "--thresholds {}: thresholds must be > 0 mm",
            args.thresholds
        )));
    }
    landsim_files::prepare_output_dir(&args.out)?;
    let start = Instant::now();
    let frames = sweep::read_dataset(dir).map_err(|e| bad_input(e.to_string()))?;
    let config = SweepConfig {
        methods,
        thresholds_mm: thresholds,
        growth_mm_per_m2: args.growth,
    };
    let labelled = frames.iter().filter(|f| f.floor.is_some()).count();
    let bar = progress_bar(
        (config.methods.len() * labelled) as u64,
        "method × frame pairs",
    );
    let report = sweep::sweep(&dir.display().to_string(), &frames, &config, &|| bar.inc(1));
    bar.finish_and_clear();
    let report = report.map_err(|e| bad_input(e.to_string()))?;
    sweep::write_roc_outputs(&args.out, &report)?;
    println!(
        "{:<12} {:>6} {:>8} {:>9} {:>6} {:>6} {:>10}",
        "method", "AUC", "best T0", "accuracy", "TDR", "FDR", "rms~acc r"
    );
    for m in &report.methods {
        println!(
            "{:<12} {:>6.3} {:>8} {:>9} {:>6} {:>6} {:>10}",
            m.method,
            m.auc,
            format!("{} mm", m.best_threshold_mm),
            pct(m.best_accuracy),
            pct(m.best_tdr),
            pct(m.best_fdr),
            m.rms_accuracy_correlation
                .map_or("-".to_string(), |r| format!("{r:+.2}"))
        );
    }
    if let Some(f) = &report.a1_calibrated_on {
        println!("a1 calibrated on {f}");
    }
    println!(
        "wrote sweep.json, roc.png, accuracy.png, frames.png and per-method CSVs into {}",
        args.out.display()
    );
    eprintln!(
        "{} frames × {} methods × {} thresholds in {:.1} s",
        report.labelled_frames,
        report.methods.len(),
        report.thresholds_mm.len(),
        start.elapsed().as_secs_f64()
    );
    Ok(Verdict::Pass)
}

fn landing(args: &SweepArgs, dir: &std::path::Path) -> anyhow::Result<Verdict> {
    if args.param.is_empty() {
        return Err(bad_input(
            "--landing needs --param KEY=FROM:TO:STEP (e.g. detector.threshold_mm=20:120:10)",
        ));
    }
    let params = args
        .param
        .iter()
        .map(|t| landing::parse_param(t))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| bad_input(e.to_string()))?;
    let requirements = args
        .require
        .iter()
        .map(|t| landing::Requirement::parse(t))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| bad_input(e.to_string()))?;
    let renderer: sim::kinect::RendererChoice = args
        .renderer
        .parse()
        .map_err(|e: sim::kinect::KinectError| bad_input(format!("--renderer: {e}")))?;
    let (scenarios, skipped) =
        landing::companion_scenarios(dir).map_err(|e| bad_input(e.to_string()))?;
    for s in &skipped {
        eprintln!("skipped {s} (no [companion]: the landing sweep does not apply)");
    }
    let options = LandingOptions {
        seeds: args.seeds,
        renderer,
        clearance_m: args.clearance,
    };
    landsim_files::prepare_output_dir(&args.out)?;
    let start = Instant::now();
    let points: usize = params.iter().map(|(_, v)| v.len()).product();
    let runs = points * scenarios.len() * args.seeds as usize;
    let bar = progress_bar(runs as u64, "runs");
    let result =
        landing::landing_sweep(&scenarios, &skipped, &params, &options, &args.out, &|| {
            bar.inc(1)
        });
    bar.finish_and_clear();
    let mut result = result.map_err(|e| bad_input(e.to_string()))?;
    result.check_gates(&requirements);
    sweep::write_landing_outputs(&args.out, &result)?;
    println!(
        "{:>32} {:>5} {:>9} {:>13} {:>9} {:>9} {:>8} {:>12}",
        result.params.join(","),
        "runs",
        "success%",
        "95% CI",
        "unsafe%",
        "refusal%",
        "crashes",
        "mean land s"
    );
    for v in &result.values {
        let point: Vec<String> = v.point.iter().map(|x| x.to_string()).collect();
        println!(
            "{:>32} {:>5} {:>9} {:>13} {:>9} {:>9} {:>8} {:>12}",
            point.join(","),
            v.runs,
            pct(v.success_rate),
            format!("{}–{}", pct(v.success_ci95[0]), pct(v.success_ci95[1])),
            pct(v.unsafe_rate),
            pct(v.refusal_rate),
            v.crashes,
            v.mean_time_to_land_s
                .map_or("-".to_string(), |t| format!("{t:.1}"))
        );
    }
    println!(
        "wrote landing.json, landing.csv, landing.png and the runs into {}",
        args.out.display()
    );
    eprintln!("{runs} runs in {:.1} s", start.elapsed().as_secs_f64());
    for r in &requirements {
        if !result.gate_failures.iter().any(|f| f.starts_with(&r.text)) {
            println!("gate {}: met at every point", r.text);
        }
    }
    for f in &result.gate_failures {
        println!("gate FAILED: {f}");
    }
    Ok(Verdict::from_ok(result.gate_failures.is_empty()))
}
