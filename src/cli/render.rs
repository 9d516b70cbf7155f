//! `landsim render SCENARIO --at SECONDS [--ideal] [--renderer R] --out DIR`: fly the scenario
//! to a moment and write what the depth camera sees then.

use super::{args, bad_input, Verdict};
use anyhow::Context;
use scenarios::format;
use scenarios::runner::{RunOptions, Runner};
use sim::kinect::{Kinect, RendererChoice};
use sim::limits;
use std::path::PathBuf;

/// Arguments of `landsim render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// Simulated time at which to take the frame, seconds (0 to 86400).
    #[arg(long, value_parser = args::real(limits::TIME_S))]
    pub at: f64,
    /// Clean depth: no noise, quantisation, holes or faults.
    #[arg(long)]
    pub ideal: bool,
    /// Depth renderer: gpu, cpu or auto (GPU when a usable adapter exists).
    #[arg(long, default_value = "auto")]
    pub renderer: String,
    /// Seed (default: the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder for depth.png, preview.png, labels.png and frame.json.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `landsim render`.
pub fn run(args: &RenderArgs) -> anyhow::Result<Verdict> {
    let renderer: RendererChoice = args
        .renderer
        .parse()
        .map_err(|e: sim::kinect::KinectError| bad_input(format!("--renderer: {e}")))?;
    let scenario = format::load(&args.scenario).map_err(|e| bad_input(e.to_string()))?;
    let mut camera = scenario
        .file
        .sensors
        .depth_camera
        .clone()
        .unwrap_or_default();
    if args.ideal {
        camera = camera.into_ideal();
    }
    let options = RunOptions {
        seed: args.seed,
        ..RunOptions::default()
    };
    let seed = args.seed.unwrap_or(scenario.file.seed);
    landsim_files::prepare_output_dir(&args.out)?;
    let mut runner = Runner::new(&scenario, &options)?;
    while runner.time_s() < args.at && runner.ended().is_none() {
        runner.step()?;
    }
    if runner.time_s() + 1e-9 < args.at {
        eprintln!(
            "note: the run ended at {:.2} s, before --at {:.2} s; rendering its last moment",
            runner.time_s(),
            args.at
        );
    }
    let scene = runner.plant().scene().clone();
    let mut kinect = Kinect::new(&scene, &camera, renderer, seed)
        .map_err(|e| anyhow::anyhow!("depth camera: {e}"))?;
    let truth = runner.plant().truth();
    let renderer_name = kinect.renderer_name();
    let (frame, labels) = kinect.capture_now(truth.position_m, truth.attitude, runner.time_s());
    sim::kinect::write_frame_bundle(&args.out, frame, labels)
        .with_context(|| format!("writing the frame into {}", args.out.display()))?;
    println!(
        "t = {:.2} s, camera at ({:.2}, {:.2}, {:.2}) m, {:.1} % valid pixels, renderer {}",
        frame.capture_time_s,
        frame.camera_position_m.x,
        frame.camera_position_m.y,
        frame.camera_position_m.z,
        100.0 * frame.valid_fraction(),
        renderer_name
    );
    println!(
        "wrote depth.png, preview.png, labels.png, frame.json in {}",
        args.out.display()
    );
    Ok(Verdict::Pass)
}
