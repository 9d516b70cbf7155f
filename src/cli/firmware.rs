//! `landsim serve SCENARIO --ardupilot-json ADDR | --px4 tcpin:ADDR`: real autopilot
//! firmware (ArduPilot SITL, PX4 SITL) flies the scenario's world through its own
//! simulator interface instead of `autopilot_shim` (see `scenarios::backend`).

use super::serve::ServeArgs;
use super::{args, bad_input, Verdict};
use anyhow::Context;
use scenarios::backend::{self, BackendError, Firmware, FirmwareOptions};
use scenarios::format;
use sim::limits::Range;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// `--peer-timeout`: seconds the world waits for the firmware's next packet.
pub const PEER_TIMEOUT_S: Range = Range::closed(0.1, 3_600.0, "s");

/// The firmware flags of `landsim serve`.
#[derive(clap::Args, Debug, Clone)]
pub struct FirmwareArgs {
    /// Let ArduPilot SITL fly, through its JSON physics backend: listen for its servo
    /// packets on this UDP address (ArduPilot's default 127.0.0.1:9002; start SITL with
    /// `--model JSON`). See docs/FIRMWARE.md.
    #[arg(long, value_name = "HOST:PORT", conflicts_with_all = ["px4", "mavlink"])]
    pub ardupilot_json: Option<SocketAddr>,
    /// Let PX4 SITL fly, through its simulator MAVLink API: listen for PX4's
    /// simulator_mavlink on tcpin:HOST:PORT (PX4's default tcpin:127.0.0.1:4560).
    #[arg(long, value_name = "tcpin:HOST:PORT", value_parser = parse_tcpin, conflicts_with = "mavlink")]
    pub px4: Option<SocketAddr>,
    /// With --ardupilot-json or --px4: end the run (outcome `aborted`) when the firmware has
    /// sent nothing for this many seconds after it connected, 0.1 to 3600.
    #[arg(long, value_name = "S", default_value_t = 10.0, value_parser = args::real(PEER_TIMEOUT_S))]
    pub peer_timeout: f64,
    /// With --ardupilot-json: fly the scenario's [companion] and depth camera through the
    /// firmware's own MAVLink port at this address, e.g. tcpout:127.0.0.1:5762 (ArduPilot
    /// SITL's SERIAL1); retried until the firmware accepts it.
    #[arg(long, value_name = "ADDR", requires = "ardupilot_json", value_parser = parse_mavlink_address)]
    pub companion_mavlink: Option<String>,
}

/// A MAVLink address as the companion's link takes it (checked, not opened).
fn parse_mavlink_address(s: &str) -> Result<String, String> {
    backend::companion::check_address(s).map(|()| s.to_string())
}

impl FirmwareArgs {
    /// The firmware asked for, if any.
    pub fn firmware(&self) -> Option<Firmware> {
        self.ardupilot_json
            .map(Firmware::ArduPilotJson)
            .or(self.px4.map(Firmware::Px4))
    }
}

/// `tcpin:HOST:PORT` as a socket address (the only form PX4's simulator_mavlink connects to).
fn parse_tcpin(s: &str) -> Result<SocketAddr, String> {
    let rest = s
        .strip_prefix("tcpin:")
        .ok_or_else(|| "expected tcpin:HOST:PORT (PX4 connects to landsim over TCP)".to_string())?;
    rest.parse()
        .map_err(|e| format!("expected tcpin:HOST:PORT with a numeric host, got {rest:?}: {e}"))
}

/// Runs a firmware session of `landsim serve`.
pub fn run(args: &ServeArgs, firmware: Firmware) -> anyhow::Result<Verdict> {
    if let (Firmware::Px4(_), Some(_)) = (firmware, &args.firmware.companion_mavlink) {
        return Err(bad_input(
            "--companion-mavlink needs --ardupilot-json: the built-in companion speaks ArduCopter \
             (GUIDED, LAND); PX4 is flown by an offboard companion of its own on PX4's port \
             (udp:14540), see docs/FIRMWARE.md",
        ));
    }
    let scenario = format::load_world(&args.scenario).map_err(|e| bad_input(e.to_string()))?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{}-serve", scenario.name)));
    landsim_files::prepare_output_dir(&out)?;
    let options = FirmwareOptions {
        firmware,
        duration_s: args.duration,
        seed: args.seed,
        origin: args
            .home
            .or(scenario
                .file
                .home
                .map(|h| autopilot_shim::mavlink::streams::GeoOrigin {
                    lat_deg: h.latitude_deg,
                    lon_deg: h.longitude_deg,
                    alt_m: h.altitude_m,
                }))
            .unwrap_or_default(),
        peer_timeout: Duration::from_secs_f64(args.firmware.peer_timeout),
        companion_mavlink: args.firmware.companion_mavlink.clone(),
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the Ctrl-C handler")?;
    }
    let what = match firmware {
        Firmware::ArduPilotJson(_) => "ArduPilot's servo packets (UDP)",
        Firmware::Px4(_) => "PX4's simulator_mavlink (TCP)",
    };
    let served = backend::serve_firmware(&scenario, &options, &stop, |bound| {
        println!("listening {bound} for {what}");
        println!(
            "serving {} to {}; Ctrl-C stops",
            scenario.name,
            firmware.name()
        );
        use std::io::Write;
        let _ = std::io::stdout().flush();
    });
    let output = match served {
        Ok(output) => output,
        // An address that cannot be bound is bad input, found before the flight starts.
        Err(e @ BackendError::Bind { .. }) => return Err(bad_input(e.to_string())),
        Err(e) => {
            return Err(
                anyhow::Error::new(e).context(format!("serving {}", args.scenario.display()))
            )
        }
    };
    // The artifacts of `landsim run`: with a companion, its decision frames and map too.
    scenarios::suite::write_artifacts(&out, &scenario.file.world.scene(), &output)
        .map_err(|e| anyhow::anyhow!("writing the outputs into {}: {e}", out.display()))?;
    super::run::print_summary(&output.result);
    if let Some(fw) = &output.result.firmware {
        println!(
            "{}: {} packets, {} frames stepped, {} repeated, {} skipped, {} resets, {} ignored, {} commands out of range, longest wait {:.3} s",
            output.result.autopilot,
            fw.packets_received,
            fw.frames_stepped,
            fw.repeated_frames,
            fw.skipped_frames,
            fw.resets,
            fw.ignored_packets,
            fw.out_of_range_commands,
            fw.max_wait_s
        );
    }
    println!("wrote {}", out.join("result.json").display());
    if !output.key_frames.is_empty() {
        println!(
            "      {} decision frames (depth, preview and detector mask PNGs)",
            output.key_frames.len()
        );
    }
    Ok(Verdict::from_ok(output.result.passed))
}
