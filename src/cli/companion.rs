//! `landsim companion --mavlink ADDR --camera zenoh[:ENDPOINT] [--vehicle NAME] [--config FILE]
//! [--scenario FILE]`: the built-in landing companion as a separate program, flying any
//! MAVLink vehicle that publishes its depth frames on the camera link (`docs/CAMERA.md`) —
//! `landsim serve --lockstep --camera zenoh` or anything else speaking the protocol.

use super::{args, bad_input, Verdict};
use scenarios::camera_link;
use scenarios::companion::config::CompanionConfig;
use scenarios::companion::Companion;
use scenarios::companion_process::{self, ProcessOptions};
use scenarios::format;
use sim::limits::Range;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// `--timeout`: the wall-clock bound of each wait, seconds.
pub const TIMEOUT_S: Range = Range::closed(0.1, 3_600.0, "s");

/// The `[companion]` table of a `--config` file is at most this big (as a scenario).
const CONFIG_LIMIT: landsim_files::Limit = format::load::SCENARIO_FILE_LIMIT;

/// Arguments of `landsim companion`.
#[derive(clap::Args, Debug)]
pub struct CompanionArgs {
    /// The vehicle's MAVLink address: tcpout:HOST:PORT, udpout:HOST:PORT or udpin:HOST:PORT
    /// (`landsim serve`'s default link is tcpin:127.0.0.1:5760, reached as
    /// tcpout:127.0.0.1:5760).
    #[arg(long, value_name = "ADDR", default_value = "tcpout:127.0.0.1:5760")]
    pub mavlink: String,
    /// The camera link: zenoh (tcp/127.0.0.1:7447) or zenoh:tcp/HOST:PORT.
    #[arg(long, value_name = "zenoh[:ENDPOINT]", default_value = "zenoh")]
    pub camera: String,
    /// The vehicle's name in the camera link's keys (landsim/<vehicle>/…).
    #[arg(long, value_name = "NAME", default_value = "1")]
    pub vehicle: String,
    /// This companion's name: its liveliness token and ack key.
    #[arg(long, value_name = "NAME", default_value = "landsim")]
    pub name: String,
    /// The companion's configuration: a TOML file with the keys of a scenario's
    /// `[companion]` table (at the top level or under `[companion]`); it replaces the
    /// scenario's.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// A scenario whose `[companion]`, depth camera mount, airframe (for the landing disc)
    /// and start position (the default search centre) the companion uses; without one, the
    /// defaults: the thesis airframe, the Kinect's default mount, a search around (0, 0).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Wall-clock bound of each wait (the connection, each frame, each SYSTEM_TIME barrier),
    /// seconds, 0.1 to 3600.
    #[arg(long, value_name = "S", default_value_t = 10.0, value_parser = args::real(TIMEOUT_S))]
    pub timeout: f64,
}

/// Reads a `--config` file: the `[companion]` keys at the top level, or a `[companion]`
/// table.
fn read_config(path: &Path) -> anyhow::Result<CompanionConfig> {
    let text = landsim_files::read_text_limited(path, CONFIG_LIMIT)?;
    let value: toml::Table = toml::from_str(&text)
        .map_err(|e| bad_input(format!("{}: not TOML: {e}", path.display())))?;
    let table = match value.get("companion") {
        Some(toml::Value::Table(t)) if value.len() == 1 => t.clone(),
        _ => value,
    };
    let cfg: CompanionConfig = table
        .try_into()
        .map_err(|e| bad_input(format!("{}: [companion]: {e}", path.display())))?;
    cfg.validate()
        .map_err(|e| bad_input(format!("{}: [companion] {e}", path.display())))?;
    Ok(cfg)
}

/// The companion the arguments describe (configuration, vehicle setup, search centre).
fn build(args: &CompanionArgs) -> anyhow::Result<Companion> {
    let scenario = match &args.scenario {
        Some(path) => Some(format::load_world(path).map_err(|e| bad_input(e.to_string()))?),
        None => None,
    };
    let cfg = match (&args.config, &scenario) {
        (Some(path), _) => read_config(path)?,
        (None, Some(s)) => s.file.companion.clone().unwrap_or_default(),
        (None, None) => CompanionConfig::default(),
    };
    let (camera, airframe, start) = match &scenario {
        Some(s) => (
            s.file.sensors.depth_camera.clone().unwrap_or_default(),
            s.file.vehicle.airframe.clone(),
            s.file.vehicle.start_position_m,
        ),
        None => Default::default(),
    };
    let setup = scenarios::runner::companion_setup(&cfg, &camera, &airframe);
    let target_system = args
        .vehicle
        .parse()
        .unwrap_or(scenarios::link::VEHICLE_SYSTEM_ID);
    let where_ = args
        .config
        .as_ref()
        .or(args.scenario.as_ref())
        .map_or("the default configuration".to_string(), |p| {
            p.display().to_string()
        });
    Companion::new(cfg, setup, target_system, [start[0], start[1]])
        .map_err(|e| bad_input(format!("{where_}: [companion] {e}")))
}

/// Runs `landsim companion`.
pub fn run(args: &CompanionArgs) -> anyhow::Result<Verdict> {
    let endpoint = camera_link::parse_camera_spec(&args.camera)
        .map_err(|e| bad_input(format!("--camera: {e}")))?;
    let keys = camera_link::wire::Keys::new(&args.vehicle)
        .map_err(|e| bad_input(format!("--vehicle: {e}")))?;
    keys.companion(&args.name)
        .map_err(|e| bad_input(format!("--name: {e}")))?;
    scenarios::backend::companion::check_address(&args.mavlink)
        .map_err(|e| bad_input(format!("--mavlink {}: {e}", args.mavlink)))?;
    let companion = build(args)?;
    let options = ProcessOptions {
        mavlink: args.mavlink.clone(),
        endpoint,
        vehicle: args.vehicle.clone(),
        name: args.name.clone(),
        timeout: Duration::from_secs_f64(args.timeout),
    };
    let outcome =
        companion_process::run(companion, &options).map_err(|e| bad_input(e.to_string()))?;
    for d in &outcome.decisions {
        let frame = d
            .frame_index
            .map_or(String::new(), |i| format!(" [frame {i}]"));
        println!(
            "{:8.2} s  companion → {}: {}{frame}",
            d.time_s, d.state, d.reason
        );
    }
    if let Some(p) = outcome.landing_point_m {
        println!("landing point ({:.3}, {:.3}, {:.3}) m", p[0], p[1], p[2]);
    }
    println!(
        "{}; {} frames, {} MAVLink messages sent; mission {}, vehicle {}",
        outcome.detail,
        outcome.frames,
        outcome.mavlink_sent,
        outcome.state.describe(),
        if outcome.disarmed {
            "disarmed"
        } else {
            "armed or unheard"
        }
    );
    Ok(Verdict::from_ok(outcome.succeeded()))
}
