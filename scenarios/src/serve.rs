//! `landsim serve`: the scenario's world paced against the wall clock, with the autopilot
//! listening on network MAVLink links so a ground station flies it.
//!
//! The loop is [`crate::runner::VehicleSim`] (the same plant, sensors and firmware as a
//! run), with a [`VehicleEndpoint`] and [`Transports`] in place of the mission script: the
//! scenario's `[[mission]]` is not played. Each 400 Hz control tick receives whatever the
//! links hold, hands it to the endpoint, and sends the replies, the autopilot's own messages
//! and the due telemetry streams. Between ticks the loop sleeps so that simulated time runs
//! at `speedup` × wall time (it never runs ahead; when the machine cannot keep up it runs as
//! fast as it can). The worst lag behind that paced clock is reported (`max_wall_lag_s`),
//! with what each link received, deferred, dropped and refused (`links`) and a
//! `link_flooded` event whenever a link reaches its receive budget after a quiet second.
//! The links read a bounded amount per tick whatever peers send
//! ([`autopilot_shim::transport::budget`]), so a flood on one cannot hold up the loop.
//!
//! The serve loop is the one place here that reads the wall clock — for pacing only; the
//! simulation itself stays deterministic in its inputs, and those now include packet arrival
//! ticks, which depend on the wall clock.

use crate::format::schema::Outcome;
use crate::format::Scenario;
use crate::link::tlog::{sim_time_to_tlog_us, TlogWriter};
use crate::link::{VEHICLE_COMPONENT_ID, VEHICLE_SYSTEM_ID};
use crate::report::outcome::Judgement;
use crate::report::{Event, RunResult};
use crate::runner::trajectory::{TrajectorySample, STEPS_PER_SAMPLE};
use crate::runner::{RunError, VehicleSim, PHYSICS_HZ};
use autopilot_shim::endpoint::VehicleEndpoint;
use autopilot_shim::mavlink::streams::GeoOrigin;
use autopilot_shim::transport::{Address, Incoming, Signing, TransportError, Transports};
use autopilot_shim::Autopilot;
use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::MavHeader;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Options of `landsim serve`.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// Links to open (default in the CLI: `tcpin:127.0.0.1:5760`).
    pub addresses: Vec<Address>,
    /// Simulated seconds per wall second (1 = real time).
    pub speedup: f64,
    /// Stop after this many simulated seconds (`None`: until stopped).
    pub duration_s: Option<f64>,
    /// Overrides the scenario's seed.
    pub seed: Option<u64>,
    /// Write every packet, both directions, to this `.tlog`.
    pub tlog: Option<PathBuf>,
    /// Where the world origin is on the earth.
    pub origin: GeoOrigin,
    /// MAVLink 2 signing.
    pub signing: Option<Signing>,
}

/// Why serving failed.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The vehicle could not be built.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A link could not be opened or a message not encoded.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The speed-up is not a positive finite number.
    #[error("speedup must be a positive number, got {0}")]
    Speedup(f64),
    /// The telemetry log could not be written.
    #[error("telemetry log {path}: {source}")]
    Tlog {
        /// The log file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// What a served session produced.
#[derive(Debug, Clone)]
pub struct ServeOutput {
    /// The report (`result.json`); `passed` means no crash.
    pub result: RunResult,
    /// The sampled trajectory (truth).
    pub samples: Vec<TrajectorySample>,
}

/// The network side of the session: links, endpoint, sequence numbers, log, events.
struct Session {
    transports: Transports,
    endpoint: VehicleEndpoint,
    sequence: u8,
    packets: u64,
    tlog: Option<TlogWriter>,
    tlog_path: Option<PathBuf>,
    events: Vec<Event>,
}

impl Session {
    fn log(&mut self, stamp: u64, bytes: &[u8]) -> Result<(), ServeError> {
        if let Some(t) = self.tlog.as_mut() {
            t.write_packet(stamp, bytes)
                .map_err(|source| ServeError::Tlog {
                    path: self.tlog_path.clone().unwrap_or_default(),
                    source,
                })?;
        }
        Ok(())
    }

    /// Sends `msg` on every link (`link = None`) or on one.
    fn send(&mut self, msg: &MavMessage, stamp: u64, now: f64) -> Result<(), ServeError> {
        self.send_on(None, msg, stamp, now)
    }

    fn send_on(
        &mut self,
        link: Option<usize>,
        msg: &MavMessage,
        stamp: u64,
        now: f64,
    ) -> Result<(), ServeError> {
        let header = MavHeader {
            system_id: u32::from(VEHICLE_SYSTEM_ID),
            component_id: VEHICLE_COMPONENT_ID,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.packets += 1;
        if let MavMessage::STATUSTEXT(st) = msg {
            let text = String::from_utf8_lossy(st.text.as_ref())
                .trim_end_matches('\0')
                .to_string();
            self.events.push(Event {
                time_s: now,
                text: format!("autopilot: {text}"),
            });
        }
        let bytes = match link {
            Some(i) => self.transports.send_to(i, header, msg)?.to_vec(),
            None => self.transports.send(header, msg)?.to_vec(),
        };
        self.log(stamp, &bytes)
    }

    /// One control tick: everything received in, everything due out.
    fn control_tick(&mut self, ap: &mut Autopilot, now: f64) -> Result<(), ServeError> {
        let stamp = sim_time_to_tlog_us(now);
        let time_us = (now * 1e6).round() as u64;
        let received = self.transports.receive_tagged();
        for onset in self.transports.take_flood_onsets() {
            self.events.push(Event {
                time_s: now,
                text: onset.to_string(),
            });
        }
        for (link, incoming) in received {
            match incoming {
                Incoming::Message {
                    header,
                    message,
                    raw,
                } => {
                    self.packets += 1;
                    self.log(stamp, &raw)?;
                    for reply in self.endpoint.handle_from(link, ap, &header, &message) {
                        self.send(&reply, stamp, now)?;
                    }
                }
                Incoming::Undecodable {
                    message_id,
                    payload,
                    raw,
                    ..
                } => {
                    self.packets += 1;
                    self.log(stamp, &raw)?;
                    let seq = self.sequence;
                    if let Some(bytes) = autopilot_shim::endpoint::unsupported_command_ack(
                        ap, message_id, &payload, seq,
                    ) {
                        self.sequence = self.sequence.wrapping_add(1);
                        self.packets += 1;
                        self.transports.send_raw(&bytes);
                        self.log(stamp, &bytes)?;
                    }
                }
            }
        }
        let (common, streams) = self.endpoint.tick_links(ap, time_us);
        for msg in common {
            self.send(&msg, stamp, now)?;
        }
        for (link, msgs) in streams.into_iter().enumerate() {
            for msg in msgs {
                self.send_on(Some(link), &msg, stamp, now)?;
            }
        }
        Ok(())
    }
}

/// Serves `scenario` until `stop` is set, `duration_s` of simulated time has passed, or the
/// vehicle crashes. `ready` is called once the links are open, with their bound addresses
/// (so a caller that asked for port 0 learns the port).
pub fn serve(
    scenario: &Scenario,
    options: &ServeOptions,
    stop: &AtomicBool,
    ready: impl FnOnce(&[String]),
) -> Result<ServeOutput, ServeError> {
    if !(options.speedup.is_finite() && options.speedup > 0.0) {
        return Err(ServeError::Speedup(options.speedup));
    }
    let seed = options.seed.unwrap_or(scenario.file.seed);
    // The links first: a port already taken fails before any other work.
    let transports = Transports::open(&options.addresses, options.signing.as_ref())?;
    let mut sim = VehicleSim::new(scenario, seed)?;
    let tlog = match &options.tlog {
        Some(path) => Some(TlogWriter::create(path).map_err(|source| ServeError::Tlog {
            path: path.clone(),
            source,
        })?),
        None => None,
    };
    let mut session = Session {
        transports,
        endpoint: VehicleEndpoint::with_links(options.origin, options.addresses.len()),
        sequence: 0,
        packets: 0,
        tlog,
        tlog_path: options.tlog.clone(),
        events: Vec::new(),
    };
    ready(&session.transports.local_addresses());
    let limit_ticks = options
        .duration_s
        .map(|d| (d.max(0.0) * f64::from(PHYSICS_HZ)).ceil() as u64);
    let mut samples = Vec::new();
    let wall = Instant::now();
    let mut max_lag_s: f64 = 0.0;
    let mut stop_reason = "stopped".to_string();
    loop {
        let tick = sim.plant().tick();
        if tick % STEPS_PER_SAMPLE == 0 {
            samples.push(sim.sample());
        }
        if stop.load(Ordering::Relaxed) {
            stop_reason = "stopped by the user".into();
            break;
        }
        if limit_ticks.is_some_and(|l| tick >= l) {
            stop_reason = "duration reached".into();
            break;
        }
        if sim.plant().crash().is_some() {
            break;
        }
        let control = sim.is_control_tick();
        sim.step(|ap, now| session.control_tick(ap, now))?;
        if control {
            let ahead = sim.time_s() / options.speedup - wall.elapsed().as_secs_f64();
            if ahead > 0.0 {
                std::thread::sleep(Duration::from_secs_f64(ahead.min(0.1)));
            } else {
                // Behind the paced clock: the simulated world is late by this much.
                max_lag_s = max_lag_s.max(-ahead);
            }
        }
    }
    samples.push(sim.sample());
    let wall_time_s = wall.elapsed().as_secs_f64();
    if let Some(log) = session.tlog.take() {
        let path = log.path().to_path_buf();
        log.finish()
            .map_err(|source| ServeError::Tlog { path, source })?;
    }
    let judged = Judgement::of(sim.plant(), &samples);
    let (outcome, detail) = if let Some(c) = &judged.crash {
        (Outcome::Crashed, c.clone())
    } else if judged.touchdown.is_some() && !sim.autopilot().armed() {
        (
            Outcome::Landed,
            format!("landed and disarmed; {stop_reason}"),
        )
    } else {
        (Outcome::Completed, stop_reason)
    };
    let result = RunResult {
        mavlink_packets: session.packets,
        max_wall_lag_s: Some(max_lag_s),
        links: Some(session.transports.stats()),
        ..judged.result(
            scenario.name.clone(),
            seed,
            (outcome, detail),
            sim.time_s(),
            wall_time_s,
            &samples,
            session.events,
        )
    };
    Ok(ServeOutput { result, samples })
}
