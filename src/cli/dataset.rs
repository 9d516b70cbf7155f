//! `landsim dataset SCENARIO|DIR --frames N --out DIR`: export labelled depth frames (the
//! `detector::dataset` format) from dataset scenes or flown landing scenarios.

use super::{args, bad_input, Verdict};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use scenarios::dataset::{self, CaptureOptions, ExportError};
use std::path::PathBuf;

/// Arguments of `landsim dataset`.
#[derive(clap::Args, Debug)]
pub struct DatasetArgs {
    /// A dataset scene (`scenarios/datasets/*.toml`), a scenario with a depth camera, or a
    /// folder of either (every `*.toml` in it, frames numbered on across files).
    pub input: PathBuf,
    /// Frames per input file, 1 to 100000 (default: a dataset scene's `frames`, 100 for a
    /// flight).
    #[arg(long, value_parser = args::frames())]
    pub frames: Option<usize>,
    /// Output folder: frame_0000/ … and frames.jsonl (replaced if it is a dataset).
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of the camera noise (default: each file's own).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Seconds of flight between two frames of a scenario, in (0, 86400].
    #[arg(long, default_value_t = 0.5, value_parser = args::real(sim::limits::DURATION_S))]
    pub every: f64,
    /// Clean depth: no noise, quantisation, holes.
    #[arg(long)]
    pub ideal: bool,
    /// Depth renderer: cpu (default: the same bytes on every machine), gpu or auto.
    #[arg(long, default_value = "cpu")]
    pub renderer: String,
}

fn classify(e: ExportError) -> anyhow::Error {
    if e.is_bad_input() {
        bad_input(e.to_string())
    } else {
        anyhow::Error::new(e)
    }
}

/// A progress bar on stderr, hidden when stderr is not a terminal.
pub fn progress_bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    let template = format!("{{bar:40}} {{pos}}/{{len}} {what}, {{elapsed}} (eta {{eta}})");
    if let Ok(style) = ProgressStyle::with_template(&template) {
        bar.set_style(style);
    }
    bar
}

/// Runs `landsim dataset`.
pub fn run(args: &DatasetArgs) -> anyhow::Result<Verdict> {
    let renderer: sim::kinect::RendererChoice = args
        .renderer
        .parse()
        .map_err(|e: sim::kinect::KinectError| bad_input(format!("--renderer: {e}")))?;
    let (sources, skipped) = dataset::open(&args.input).map_err(classify)?;
    for s in &skipped {
        eprintln!("skipped {} (no [sensors.depth_camera])", s.display());
    }
    let options = CaptureOptions {
        seed: args.seed,
        renderer,
        flight_interval_s: args.every,
        ideal: args.ideal,
    };
    let total: usize = sources
        .iter()
        .map(|s| args.frames.unwrap_or_else(|| s.default_frames()))
        .sum();
    let bar = progress_bar(total as u64, "frames");
    let summary = dataset::export(&sources, args.frames, &options, &args.out, &mut || {
        bar.inc(1)
    });
    bar.finish_and_clear();
    let summary = summary.map_err(classify)?;
    for ((name, n), source) in summary.per_source.iter().zip(&sources) {
        let asked = args.frames.unwrap_or_else(|| source.default_frames());
        let note = if asked > *n {
            format!(" (the flight ended after {n} of {asked})")
        } else {
            String::new()
        };
        println!("{name}: {n} frames{note}");
    }
    println!(
        "wrote {} frames and {} into {}",
        summary.frames,
        dataset::INDEX_FILE,
        summary.out.display()
    );
    Ok(Verdict::Pass)
}
