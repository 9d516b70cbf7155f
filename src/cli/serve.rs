//! `landsim serve SCENARIO [--mavlink ADDR]... [--speedup X]`: fly the scenario's world
//! from a ground station (pymavlink, MAVProxy, MAVSDK, QGroundControl) over real MAVLink.

use super::{args, bad_input, Verdict};
use anyhow::Context;
use autopilot_shim::mavlink::streams::GeoOrigin;
use autopilot_shim::transport::{signing::load_key, Address, Signing, TransportError};
use scenarios::format;
use scenarios::serve::{self, ServeOptions};
use sim::limits;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Arguments of `landsim serve`.
#[derive(clap::Args, Debug)]
pub struct ServeArgs {
    /// The scenario file (TOML); its world and vehicle are used, its mission is not (so a
    /// scenario with only a world is fine here: the ground station flies).
    pub scenario: PathBuf,
    /// A MAVLink link: udpout:HOST:PORT, udpin:HOST:PORT or tcpin:HOST:PORT (repeatable;
    /// default tcpin:127.0.0.1:5760, as ArduPilot SITL). Port 0 picks a free port.
    #[arg(long = "mavlink", value_name = "ADDR")]
    pub mavlink: Vec<String>,
    /// Instance number, as `sim_vehicle.py -I N`: the default port moves up by 10·N
    /// (tcpin:127.0.0.1:5760 + 10·N), so parallel servers do not collide.
    #[arg(short = 'I', long = "instance", value_name = "N", default_value_t = 0,
          value_parser = clap::value_parser!(u16).range(0..=i64::from(MAX_INSTANCE)))]
    pub instance: u16,
    /// Simulated seconds per wall-clock second, 0.01 to 1000.
    #[arg(long, default_value_t = 1.0, value_parser = args::real(args::SPEEDUP))]
    pub speedup: f64,
    /// Stop after this many simulated seconds, at most 86400 (default: until Ctrl-C).
    #[arg(long, value_name = "S", value_parser = args::real(limits::TIME_S))]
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
    #[arg(long, value_name = "LAT,LON,ALT", allow_hyphen_values = true, value_parser = parse_home)]
    pub home: Option<GeoOrigin>,
    /// Sign outgoing MAVLink 2 and require signed input, with the key in this file
    /// (32 raw bytes, 64 hex digits, or a passphrase hashed with SHA-256 as MAVProxy does).
    #[arg(long, value_name = "FILE")]
    pub signing_key: Option<PathBuf>,
    /// With --signing-key: also accept unsigned and MAVLink 1 input.
    #[arg(long)]
    pub allow_unsigned: bool,
    /// Real firmware in place of autopilot_shim (--ardupilot-json, --px4).
    #[command(flatten)]
    pub firmware: super::firmware::FirmwareArgs,
}

/// ArduPilot SITL's first TCP port (SERIAL0), the default link.
pub const SITL_BASE_PORT: u16 = 5760;
/// Port step between instances (`sim_vehicle.py -I`).
pub const INSTANCE_PORT_STEP: u16 = 10;
/// The highest `-I` whose default port still fits in 16 bits.
pub const MAX_INSTANCE: u16 = (u16::MAX - SITL_BASE_PORT) / INSTANCE_PORT_STEP;

/// The default link of instance `n` (`-I n`).
pub fn default_address(n: u16) -> String {
    format!(
        "tcpin:127.0.0.1:{}",
        SITL_BASE_PORT + INSTANCE_PORT_STEP * n.min(MAX_INSTANCE)
    )
}

/// `--home LAT,LON,ALT`, each number in its range (as `[home]` in a scenario).
fn parse_home(s: &str) -> Result<GeoOrigin, String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [lat, lon, alt] = parts.as_slice() else {
        return Err("expected LAT,LON,ALT: three numbers separated by commas".to_string());
    };
    let number = |name: &str, text: &str, range| {
        args::real(range)(text).map_err(|e| format!("{name} {}: {e}", text.trim()))
    };
    Ok(GeoOrigin {
        lat_deg: number("LAT", lat, limits::LATITUDE_DEG)?,
        lon_deg: number("LON", lon, limits::LONGITUDE_DEG)?,
        alt_m: number("ALT", alt, limits::AMSL_M)?,
    })
}

/// Runs `landsim serve`.
pub fn run(args: &ServeArgs) -> anyhow::Result<Verdict> {
    if let Some(firmware) = args.firmware.firmware() {
        return super::firmware::run(args, firmware);
    }
    let scenario = format::load_world(&args.scenario).map_err(|e| bad_input(e.to_string()))?;
    let given = if args.mavlink.is_empty() {
        vec![default_address(args.instance)]
    } else {
        args.mavlink.clone()
    };
    let addresses = given
        .iter()
        .map(|a| a.parse::<Address>().map_err(|e| bad_input(e.to_string())))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let origin = args.home.unwrap_or_default();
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
        camera: None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the Ctrl-C handler")?;
    }
    let served = serve::serve(&scenario, &options, &stop, |bound| {
        for a in bound {
            println!("listening {a}");
        }
        println!(
            "serving {} at {}x real time; Ctrl-C stops",
            scenario.name, options.speedup
        );
        use std::io::Write;
        let _ = std::io::stdout().flush();
    });
    let output = match served {
        Ok(output) => output,
        // A link that cannot be opened (port in use, foreign address) is bad input, found
        // before the flight starts; the message names the address once.
        Err(e @ serve::ServeError::Transport(TransportError::Io { .. })) => {
            return Err(bad_input(e.to_string()))
        }
        Err(e) => {
            return Err(
                anyhow::Error::new(e).context(format!("serving {}", args.scenario.display()))
            )
        }
    };
    let files = scenarios::report::write_run(&out, &output.result, &output.samples)?;
    super::run::print_summary(&output.result);
    if let Some(lag) = output.result.max_wall_lag_s {
        println!("worst lag behind the wall clock {lag:.3} s");
    }
    for l in output.result.links.iter().flatten() {
        println!(
            "link {}: {} frames in, {} budget hits, {} dropped, {} clients refused, {} flood episodes",
            l.address,
            l.frames_received,
            l.budget_hits,
            l.datagrams_dropped + l.frames_dropped,
            l.clients_refused,
            l.flood_episodes
        );
    }
    println!("wrote {}", files.result.display());
    if let Some(t) = &options.tlog {
        println!("      {}", t.display());
    }
    Ok(Verdict::from_ok(output.result.passed))
}
