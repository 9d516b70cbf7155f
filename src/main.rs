//! `landsim`: run landing scenarios, render depth frames, run the detector, benchmark.

mod cli;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Software-in-the-loop simulator and test harness for depth-camera quadcopter landing.
#[derive(Parser, Debug)]
#[command(name = "landsim", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Fly a scenario and check its expectations.
    Run(cli::run::RunArgs),
    /// Fly a scenario to a moment and write the depth camera's frame.
    Render(cli::render::RenderArgs),
    /// Run a ground-plane / landing-zone detector on a 16-bit depth PNG.
    Detect(cli::detect::DetectArgs),
    /// Run detectors over a folder of labelled frames and score them.
    Eval(cli::eval::EvalArgs),
    /// Serve a scenario's vehicle to a ground station over MAVLink, paced to the wall clock.
    Serve(cli::serve::ServeArgs),
    /// Run the built-in landing companion as a separate program against a MAVLink vehicle
    /// that publishes its depth frames on the camera link.
    Companion(cli::companion::CompanionArgs),
    /// Measure how fast each part runs on this machine.
    Bench(cli::bench::BenchArgs),
    /// Run every scenario of a folder (× seeds) in parallel and summarise.
    Suite(cli::suite::SuiteArgs),
    /// Export labelled depth frames from dataset scenes or flown scenarios.
    Dataset(cli::dataset::DatasetArgs),
    /// Sweep detector thresholds over a labelled dataset, or a parameter over landings.
    Sweep(cli::sweep::SweepArgs),
}

/// Log messages of the libraries (`tracing`) go to stderr, filtered by `RUST_LOG` (e.g.
/// `RUST_LOG=debug`, `RUST_LOG=scenarios=info`); warnings and errors by default.
fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .without_time()
        .try_init();
}

fn main() -> ExitCode {
    init_logging();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            // clap's own help/version output is a success; every parse error is bad usage.
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let result: anyhow::Result<cli::Verdict> = match &cli.command {
        Command::Run(args) => cli::run::run(args),
        Command::Render(args) => cli::render::run(args),
        Command::Detect(args) => cli::detect::run(args),
        Command::Eval(args) => cli::eval::run(args),
        Command::Serve(args) => cli::serve::run(args),
        Command::Companion(args) => cli::companion::run(args),
        Command::Bench(args) => cli::bench::run(args),
        Command::Suite(args) => cli::suite::run(args),
        Command::Dataset(args) => cli::dataset::run(args),
        Command::Sweep(args) => cli::sweep::run(args),
    };
    match result {
        Ok(v) => v.exit_code(),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(cli::ERROR_EXIT_CODE)
        }
    }
}
