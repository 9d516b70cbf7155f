//! Real autopilot firmware flies landsim's world.
//!
//! The world — the scenario's plant, flight sensors, judge — is the same one
//! `autopilot_shim` flies ([`crate::runner::World`]); here the autopilot is a plug on the
//! other side of the firmware's own simulator interface, and the world steps in lockstep
//! with it:
//!
//! | module | firmware | interface |
//! |---|---|---|
//! | [`ardupilot_json`] | ArduPilot SITL, `--model JSON` | servo packets in, JSON state out, UDP |
//! | [`px4`] | PX4 SITL, `simulator_mavlink` | HIL_SENSOR / HIL_GPS out, HIL_ACTUATOR_CONTROLS in, TCP |
//!
//! [`frames`] holds the only ENU/FLU ↔ NED/FRD conversions, [`magnetic`] the dipole field
//! the magnetometer reads, [`world`] the recorder and the judge. The firmware paces the
//! session (it runs at its own speed-up), so nothing here reads the wall clock except the
//! wait for the firmware's next packet, which ends the run after a timeout.

pub mod ardupilot_json;
pub mod companion;
pub mod frames;
pub mod magnetic;
pub mod px4;
pub mod scripted;
pub mod world;

use crate::format::schema::Outcome;
use crate::format::Scenario;
use crate::runner::{RunError, RunOutput};
use autopilot_shim::mavlink::streams::GeoOrigin;
use std::net::SocketAddr;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};
use world::FirmwareWorld;

/// Which firmware interface to serve, and where.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Firmware {
    /// ArduPilot's JSON backend: listen for servo packets on this UDP address.
    ArduPilotJson(SocketAddr),
    /// PX4's simulator MAVLink API: listen for PX4 on this TCP address.
    Px4(SocketAddr),
}

impl Firmware {
    /// The `autopilot` name in `result.json`.
    pub fn name(&self) -> &'static str {
        match self {
            Firmware::ArduPilotJson(_) => "ardupilot-json",
            Firmware::Px4(_) => "px4",
        }
    }
}

/// Options of a firmware session.
#[derive(Debug, Clone)]
pub struct FirmwareOptions {
    /// The interface.
    pub firmware: Firmware,
    /// Stop after this many simulated seconds (the scenario's `expect.time_limit_s` applies
    /// in any case).
    pub duration_s: Option<f64>,
    /// Overrides the scenario's seed.
    pub seed: Option<u64>,
    /// Where the world origin is on the earth (GPS, magnetic field).
    pub origin: GeoOrigin,
    /// How long to wait for the firmware's next packet once it has connected before the run
    /// ends (outcome `aborted`).
    pub peer_timeout: Duration,
    /// Fly the scenario's `[companion]` (with its depth camera) through the firmware's
    /// MAVLink port at this address (`tcpout:HOST:PORT`, …); `None`: no companion runs.
    pub companion_mavlink: Option<String>,
}

/// Why a firmware session failed.
#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    /// The world could not be built.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The address could not be bound (in use, not local).
    #[error("cannot listen on {address}: {source}")]
    Bind {
        /// The address.
        address: SocketAddr,
        /// The cause.
        source: std::io::Error,
    },
    /// The socket failed while serving.
    #[error("firmware link: {0}")]
    Io(std::io::Error),
    /// The companion or its camera could not be set up.
    #[error("companion: {0}")]
    Companion(String),
}

/// How a backend's loop ended.
#[derive(Debug, Clone, PartialEq)]
pub enum PeerEnd {
    /// The user stopped it.
    Stopped,
    /// The world or the peer ended it, with the outcome and why.
    World((Outcome, String)),
}

/// Serves `scenario`'s world to the firmware of `options` until the world ends (crash,
/// landing, time limit, duration), `stop` is set, or the firmware goes silent for the peer
/// timeout. `ready` is called with the bound address once listening (port 0 picks one).
pub fn serve_firmware(
    scenario: &Scenario,
    options: &FirmwareOptions,
    stop: &AtomicBool,
    ready: impl FnOnce(SocketAddr),
) -> Result<RunOutput, BackendError> {
    let seed = options.seed.unwrap_or(scenario.file.seed);
    let bind = |address: SocketAddr| move |source| BackendError::Bind { address, source };
    let mut world = FirmwareWorld::new(scenario, seed, options.origin, options.duration_s)?;
    if let Some(address) = &options.companion_mavlink {
        match companion::CompanionLink::new(scenario, seed, address)? {
            Some(link) => world.attach_companion(link),
            None => world.event(format!(
                "--companion-mavlink {address}: the scenario has no [companion] with a depth camera; none runs"
            )),
        }
    }
    let wall = Instant::now();
    let end = match options.firmware {
        Firmware::ArduPilotJson(address) => {
            // The socket first: an address in use fails before any other work.
            let socket = std::net::UdpSocket::bind(address).map_err(bind(address))?;
            ready(socket.local_addr().map_err(BackendError::Io)?);
            ardupilot_json::run(&mut world, &socket, options.peer_timeout, stop)?
        }
        Firmware::Px4(address) => {
            let listener = std::net::TcpListener::bind(address).map_err(bind(address))?;
            ready(listener.local_addr().map_err(BackendError::Io)?);
            px4::run(&mut world, &listener, options.peer_timeout, stop)?
        }
    };
    let (outcome, detail) = match end {
        PeerEnd::Stopped => (Outcome::Completed, "stopped by the user".to_string()),
        PeerEnd::World(end) => end,
    };
    let wall_time_s = wall.elapsed().as_secs_f64();
    Ok(world.finish(outcome, detail, wall_time_s, options.firmware.name()))
}
