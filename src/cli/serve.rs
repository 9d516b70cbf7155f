//! `landsim serve SCENARIO [--mavlink ADDR]... [--speedup X]`: fly the scenario's world
//! from a ground station (pymavlink, MAVProxy, MAVSDK, QGroundControl) over real MAVLink.

use super::{bad_input, Verdict};
use anyhow::Context;
use autopilot_shim::mavlink::streams::GeoOrigin;
use autopilot_shim::transport::{signing::load_key, Address, Signing};
use scenarios::format;
use scenarios::serve::{self, ServeOptions};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Arguments of `landsim serve`.
#[derive(clap::Args, Debug)]
pub struct ServeArgs {
    /// The scenario file (TOML); its world and vehicle are used, its mission is not.
    pub scenario: PathBuf,
    /// A MAVLink link: udpout:HOST:PORT, udpin:HOST:PORT or tcpin:HOST:PORT (repeatable;
    /// default tcpin:127.0.0.1:5760, as ArduPilot SITL). Port 0 picks a free port.
    #[arg(long = "mavlink", value_name = "ADDR")]
    pub mavlink: Vec<String>,
    /// Simulated seconds per wall-clock second.
    #[arg(long, default_value_t = 1.0)]
    pub speedup: f64,
    /// Stop after this many simulated seconds (default: until Ctrl-C).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Output folder for result.json, trajectory.csv, flight.png (default: out/NAME-serve).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write every MAVLink packet, both ways, as OUT/flight.tlog.
    #[arg(long)]
    pub tlog: bool,
    /// Seed for every noise stream (default: the scenario's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Geodetic position of the world origin: LAT,LON,ALT (degrees, degrees, m AMSL;
    /// default ArduPilot SITL's home, -35.363261,149.165230,584).
    #[arg(long, value_name = "LAT,LON,ALT", allow_hyphen_values = true)]
    pub home: Option<String>,
    /// Sign outgoing MAVLink 2 and require signed input, with the key in this file
    /// (32 raw bytes, 64 hex digits, or a passphrase hashed with SHA-256 as MAVProxy does).
    #[arg(long, value_name = "FILE")]
    pub signing_key: Option<PathBuf>,
    /// With --signing-key: also accept unsigned and MAVLink 1 input.
    #[arg(long)]
    pub allow_unsigned: bool,
}

fn parse_home(s: &str) -> anyhow::Result<GeoOrigin> {
    let parts: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad_input(format!("--home {s:?}: expected LAT,LON,ALT numbers")))?;
    match parts.as_slice() {
        [lat, lon, alt]
            if (-90.0..=90.0).contains(lat)
                && (-180.0..=180.0).contains(lon)
                && alt.is_finite() =>
        {
            Ok(GeoOrigin {
                lat_deg: *lat,
                lon_deg: *lon,
                alt_m: *alt,
            })
        }
        _ => Err(bad_input(format!(
            "--home {s:?}: expected LAT (±90),LON (±180),ALT"
        ))),
    }
}

/// Runs `landsim serve`.
pub fn run(args: &ServeArgs) -> anyhow::Result<Verdict> {
    let scenario = format::load(&args.scenario).map_err(|e| bad_input(e.to_string()))?;
    let given = if args.mavlink.is_empty() {
        vec!["tcpin:127.0.0.1:5760".to_string()]
    } else {
        args.mavlink.clone()
    };
    let addresses = given
        .iter()
        .map(|a| a.parse::<Address>().map_err(|e| bad_input(e.to_string())))
        .collect::<anyhow::Result<Vec<_>>>()?;
    if !(args.speedup.is_finite() && args.speedup > 0.0) {
        return Err(bad_input(format!(
            "--speedup must be > 0, got {}",
            args.speedup
        )));
    }
    if args.duration.is_some_and(|d| !(d.is_finite() && d >= 0.0)) {
        return Err(bad_input(
            "--duration must be a non-negative number of seconds",
        ));
    }
    let origin = match &args.home {
        Some(h) => parse_home(h)?,
        None => GeoOrigin::default(),
    };
    let signing = match &args.signing_key {
        Some(path) => Some(Signing {
            key: load_key(path).map_err(|e| bad_input(e.to_string()))?,
            allow_unsigned: args.allow_unsigned,
        }),
        None => None,
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{}-serve", scenario.name)));
    landsim_files::prepare_output_dir(&out)?;
    let options = ServeOptions {
        addresses,
        speedup: args.speedup,
        duration_s: args.duration,
        seed: args.seed,
        tlog: args.tlog.then(|| out.join("flight.tlog")),
        origin,
        signing,
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the Ctrl-C handler")?;
    }
    let output = serve::serve(&scenario, &options, &stop, |bound| {
        for a in bound {
            println!("listening {a}");
        }
        println!(
            "serving {} at {}x real time; Ctrl-C stops",
            scenario.name, options.speedup
        );
        use std::io::Write;
        let _ = std::io::stdout().flush();
    })
    .with_context(|| format!("serving {}", args.scenario.display()))?;
    let files = scenarios::report::write_run(&out, &output.result, &output.samples)?;
    super::run::print_summary(&output.result);
    println!("wrote {}", files.result.display());
    if let Some(t) = &options.tlog {
        println!("      {}", t.display());
    }
    Ok(Verdict::from_ok(output.result.passed))
}
