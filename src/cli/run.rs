//! `landsim run SCENARIO [--out DIR] [--seed N]`: fly one scenario and report.

use super::{bad_input, Verdict};
use anyhow::Context;
use scenarios::format;
use scenarios::runner::{self, RunOptions};
use std::path::PathBuf;

/// Arguments of `landsim run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// Output folder for result.json, trajectory.csv, flight.png, topdown.png and the
    /// companion's decision frames (default: out/NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed for every noise stream (default: the scenario's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Also write the MAVLink stream as OUT/flight.tlog.
    #[arg(long)]
    pub tlog: bool,
    /// Also write a replay for Foxglove as OUT/run.mcap (scene, pose, track, depth frames
    /// each with the companion's detector mask, events, checks; zstd-compressed).
    #[arg(long)]
    pub mcap: bool,
    /// Depth renderer for scenarios with a camera: gpu, cpu or auto.
    #[arg(long, default_value = "auto")]
    pub renderer: String,
}

/// Runs `landsim run`.
pub fn run(args: &RunArgs) -> anyhow::Result<Verdict> {
    let loaded = format::load(&args.scenario).map_err(|e| bad_input(e.to_string()))?;
    // The world of this seed: the `[[world.random]]` tables drawn once, for the run and the
    // artifacts alike.
    let scenario = loaded
        .resolved(args.seed.unwrap_or(loaded.file.seed))
        .map_err(|e| bad_input(e.to_string()))?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    landsim_files::prepare_output_dir(&out)?;
    let renderer = args
        .renderer
        .parse()
        .map_err(|e: sim::kinect::KinectError| bad_input(format!("--renderer: {e}")))?;
    let options = RunOptions {
        seed: args.seed,
        tlog: args.tlog.then(|| out.join("flight.tlog")),
        renderer,
        mcap: args
            .mcap
            .then(|| out.join(scenarios::report::mcap::MCAP_FILE)),
    };
    let output = runner::run(&scenario, &options)
        .with_context(|| format!("running {}", args.scenario.display()))?;
    scenarios::report::artifacts::write_artifacts(&out, &scenario.file.world.scene(), &output)
        .and_then(|()| {
            scenarios::procedural::write_world(&out, &scenario).map_err(|e| e.to_string())
        })
        .map_err(|e| anyhow::anyhow!("writing the outputs into {}: {e}", out.display()))?;
    print_summary(&output.result);
    println!("wrote {}", out.join("result.json").display());
    let map = output.map.is_some().then_some("map.png");
    for name in ["trajectory.csv", "flight.png", "topdown.png"]
        .into_iter()
        .chain(map)
    {
        println!("      {}", out.join(name).display());
    }
    if !output.key_frames.is_empty() {
        println!(
            "      {} decision frames (depth + detector mask PNGs)",
            output.key_frames.len()
        );
    }
    for extra in [&options.tlog, &options.mcap].into_iter().flatten() {
        println!("      {}", extra.display());
    }
    Ok(Verdict::from_ok(output.result.passed))
}

/// Prints the human summary of a run.
pub fn print_summary(r: &scenarios::report::RunResult) {
    println!(
        "{} (seed {}): {} — {} after {:.1} s simulated in {:.2} s wall ({:.0}× real time)",
        r.scenario,
        r.seed,
        if r.passed { "PASS" } else { "FAIL" },
        r.outcome,
        r.sim_time_s,
        r.wall_time_s,
        r.real_time_factor
    );
    if let Some(t) = &r.touchdown {
        println!(
            "  touchdown at t={:.2} s, ({:.2}, {:.2}) m on {}: v_z {:.2} m/s, v_h {:.2} m/s, tilt {:.1}°",
            t.time_s,
            t.position_m[0],
            t.position_m[1],
            t.surface,
            t.vertical_speed_mps,
            t.horizontal_speed_mps,
            t.tilt_deg
        );
    }
    for c in &r.checks {
        let numbers = match (c.value, c.limit) {
            (Some(v), Some(l)) => format!(" ({v:.3} vs limit {l:.3})"),
            _ => String::new(),
        };
        println!(
            "  [{}] {}{}: {}",
            if c.passed { "ok" } else { "FAIL" },
            c.name,
            numbers,
            c.detail
        );
    }
}
