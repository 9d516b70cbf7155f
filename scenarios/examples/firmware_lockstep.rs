//! Lockstep frames per second of the two firmware interfaces against their scripted peers
//! (the figures `landsim bench` reports), on their own:
//! `cargo run --release -p scenarios --example firmware_lockstep [SCENARIO] [REPEATS]`.

use scenarios::backend::scripted::{lockstep_frames_per_s, Interface};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .unwrap_or_else(|| "scenarios/scenes/land_10m.toml".to_string());
    let repeats: usize = args.next().map_or(Ok(5), |r| r.parse())?;
    let scenario = scenarios::format::load_world(std::path::Path::new(&path))?;
    for (interface, frames, target) in [
        (Interface::ArduPilotJson, 3000, 2000.0),
        (Interface::Px4, 1000, 1000.0),
    ] {
        let mut rates = Vec::new();
        for _ in 0..=repeats {
            rates.push(lockstep_frames_per_s(&scenario, interface, frames)?);
        }
        rates.remove(0); // warm-up
        rates.sort_by(f64::total_cmp);
        let median = rates[rates.len() / 2];
        println!(
            "{interface:?}: median {median:.0} steps/s over {repeats} runs of {frames} frames (min {:.0}, max {:.0}; target ≥ {target})",
            rates[0],
            rates[rates.len() - 1]
        );
    }
    Ok(())
}
