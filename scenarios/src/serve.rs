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
//! With [`ServeOptions::camera`] the scenario's depth camera is published over Zenoh
//! ([`crate::camera_link`], `docs/CAMERA.md`); in lockstep each delivered frame is a
//! barrier: `SYSTEM_TIME` on every link, the frame, then the wait for every registered
//! companion's ack and the MAVLink messages it counts (bounded by the timeout; then a
//! `companion_late` event), processed at the frame's world time. There is no wall-clock
//! pacing in lockstep, so the same companion gives the same trajectory.
//!
//! The serve loop is the one place here that reads the wall clock — for pacing only; the
//! simulation itself stays deterministic in its inputs, and those now include packet arrival
//! ticks, which depend on the wall clock.

use crate::camera_link::wire::Keys;
use crate::camera_link::{CameraFeed, CameraLinkError, CameraServer, Endpoint};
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
use mavlink::dialects::ardupilotmega::SYSTEM_TIME_DATA;
use mavlink::MavHeader;
use sim::kinect::{Kinect, RendererChoice};
use std::collections::{BTreeMap, BTreeSet};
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
    /// Publish the depth camera over Zenoh (`--camera zenoh[:ENDPOINT]`).
    pub camera: Option<CameraOptions>,
}

/// The camera link of a served session.
#[derive(Debug, Clone)]
pub struct CameraOptions {
    /// Where to listen.
    pub endpoint: Endpoint,
    /// The `<vehicle>` of the keys.
    pub vehicle: String,
    /// Wait for the companions' acks at every frame.
    pub lockstep: Option<LockstepOptions>,
}

/// `--lockstep`: the world waits for its companions.
#[derive(Debug, Clone, Copy)]
pub struct LockstepOptions {
    /// Companions to wait for before the first step.
    pub companions: usize,
    /// Longest wall-clock wait, for the companions to register and for each frame's acks
    /// and MAVLink messages.
    pub timeout: Duration,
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
    /// The camera link could not be opened or failed.
    #[error(transparent)]
    Camera(#[from] CameraLinkError),
    /// A camera link was asked for and the scenario has no depth camera.
    #[error("scenario {0} has no [sensors.depth_camera] to publish")]
    NoCamera(String),
    /// The depth camera could not be built.
    #[error("depth camera: {0}")]
    Kinect(String),
}

/// What a served session produced.
#[derive(Debug, Clone)]
pub struct ServeOutput {
    /// The report (`result.json`); `passed` means no crash.
    pub result: RunResult,
    /// The sampled trajectory (truth).
    pub samples: Vec<TrajectorySample>,
    /// Depth frames published on the camera link (`None` without one).
    pub camera_frames: Option<u64>,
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
    /// MAVLink messages received per (system, component), since the start.
    received: BTreeMap<(u32, u8), u64>,
    camera: Option<CameraFeed>,
    lockstep: Option<LockstepOptions>,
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

    /// One control tick: everything received in, everything due out, then the camera frame
    /// due (with its barrier and, in lockstep, the wait for the acks).
    fn control_tick(&mut self, ap: &mut Autopilot, now: f64) -> Result<(), ServeError> {
        let stamp = sim_time_to_tlog_us(now);
        let time_us = (now * 1e6).round() as u64;
        self.receive(ap, now)?;
        let (common, streams) = self.endpoint.tick_links(ap, time_us);
        for msg in common {
            self.send(&msg, stamp, now)?;
        }
        for (link, msgs) in streams.into_iter().enumerate() {
            for msg in msgs {
                self.send_on(Some(link), &msg, stamp, now)?;
            }
        }
        if let Some(mut feed) = self.camera.take() {
            let delivered = self.deliver_frame(&mut feed, ap, now);
            self.camera = Some(feed);
            delivered?;
        }
        Ok(())
    }

    /// A frame due now: the SYSTEM_TIME barrier on every link, the publication, and in
    /// lockstep the wait for the acks and the MAVLink messages they count.
    fn deliver_frame(
        &mut self,
        feed: &mut CameraFeed,
        ap: &mut Autopilot,
        now: f64,
    ) -> Result<(), ServeError> {
        let stamp = sim_time_to_tlog_us(now);
        let seq = feed.deliver(now, |delivery_time_us| {
            let barrier = MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
                time_unix_usec: 0,
                time_boot_ms: (delivery_time_us / 1000) as u32,
            });
            self.send(&barrier, stamp, now)
        })?;
        match (seq, self.lockstep) {
            (Some(seq), Some(lockstep)) => self.await_acks(feed, ap, now, seq, lockstep),
            _ => Ok(()),
        }
    }

    /// Waits (at most `lockstep.timeout` of wall time) for an ack of `seq` from every
    /// registered companion and for the MAVLink messages each ack counts, processing them
    /// at world time `now`. What does not come in time is a `companion_late` event.
    fn await_acks(
        &mut self,
        feed: &mut CameraFeed,
        ap: &mut Autopilot,
        now: f64,
        seq: u64,
        lockstep: LockstepOptions,
    ) -> Result<(), ServeError> {
        let deadline = Instant::now() + lockstep.timeout;
        let mut waiting: BTreeSet<String> = feed.server().companions().clone();
        // Acked, still to receive: (name, (system, component), messages sent in total).
        let mut counted: Vec<(String, (u32, u8), u64)> = Vec::new();
        loop {
            if !counted.is_empty() {
                let got = self.receive(ap, now)?;
                counted.retain(|(_, from, sent)| {
                    self.received.get(from).copied().unwrap_or(0) < *sent
                });
                if got == 0 && !counted.is_empty() {
                    std::thread::sleep(Duration::from_micros(50));
                }
            }
            // A companion that dropped its token is no longer waited for.
            let alive = feed.server().companions();
            waiting.retain(|n| alive.contains(n));
            if waiting.is_empty() && counted.is_empty() {
                return Ok(());
            }
            if Instant::now() >= deadline {
                break;
            }
            if waiting.is_empty() {
                continue;
            }
            let until = if counted.is_empty() {
                deadline
            } else {
                (Instant::now() + Duration::from_millis(1)).min(deadline)
            };
            match feed.server().next_ack(until) {
                Some((name, Ok(ack))) if ack.delivery_seq == seq && waiting.remove(&name) => {
                    let from = (u32::from(ack.mavlink_system), ack.mavlink_component);
                    if ack.mavlink_sent > self.received.get(&from).copied().unwrap_or(0) {
                        counted.push((name, from, ack.mavlink_sent));
                    }
                }
                Some((name, Err(e))) => self.events.push(Event {
                    time_s: now,
                    text: format!("camera link: ack from {name} refused: {e}"),
                }),
                // An ack of an earlier frame (after its timeout), or a repeat.
                _ => {}
            }
        }
        let secs = lockstep.timeout.as_secs_f64();
        for name in waiting {
            self.events.push(Event {
                time_s: now,
                text: format!("companion_late: {name} delivery_seq {seq}: no ack within {secs} s"),
            });
        }
        for (name, from, sent) in counted {
            let got = self.received.get(&from).copied().unwrap_or(0);
            self.events.push(Event {
                time_s: now,
                text: format!(
                    "companion_late: {name} delivery_seq {seq}: acked with {sent} MAVLink \
                     messages sent by {}/{}, {got} arrived within {secs} s",
                    from.0, from.1
                ),
            });
        }
        Ok(())
    }

    /// Receives what the links hold and answers it; how many messages came.
    fn receive(&mut self, ap: &mut Autopilot, now: f64) -> Result<usize, ServeError> {
        let stamp = sim_time_to_tlog_us(now);
        let received = self.transports.receive_tagged();
        let count = received.len();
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
                    *self
                        .received
                        .entry((header.system_id, header.component_id))
                        .or_default() += 1;
                    self.log(stamp, &raw)?;
                    for reply in self.endpoint.handle_from(link, ap, &header, &message) {
                        self.send(&reply, stamp, now)?;
                    }
                }
                Incoming::Undecodable {
                    header,
                    message_id,
                    payload,
                    raw,
                } => {
                    self.packets += 1;
                    *self
                        .received
                        .entry((header.system_id, header.component_id))
                        .or_default() += 1;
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
        Ok(count)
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
    // Then the camera link: a malformed vehicle name, an endpoint that cannot be bound, or
    // a scenario without a camera fail before the world is built.
    let server = match &options.camera {
        Some(c) => {
            if scenario.file.sensors.depth_camera.is_none() {
                return Err(ServeError::NoCamera(scenario.name.clone()));
            }
            Keys::new(&c.vehicle).map_err(CameraLinkError::from)?;
            Some(CameraServer::open(
                &c.endpoint,
                &c.vehicle,
                c.lockstep.is_some(),
            )?)
        }
        None => None,
    };
    let mut sim = VehicleSim::new(scenario, seed)?;
    let camera = match (server, &scenario.file.sensors.depth_camera) {
        (Some(server), Some(config)) => {
            let kinect = Kinect::new(
                &scenario.file.world.scene(),
                config,
                RendererChoice::Auto,
                seed,
            )
            .map_err(|e| ServeError::Kinect(e.to_string()))?;
            Some(CameraFeed::new(server, kinect, config))
        }
        _ => None,
    };
    let lockstep = options.camera.as_ref().and_then(|c| c.lockstep);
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
        received: BTreeMap::new(),
        camera,
        lockstep,
    };
    let mut bound = session.transports.local_addresses();
    if let Some(feed) = session.camera.as_mut() {
        bound.push(format!("zenoh {}", feed.server().endpoint()));
    }
    ready(&bound);
    // In lockstep the world starts once its companions have registered (or the timeout
    // has passed), and stops at the scenario's time limit unless told otherwise.
    let mut registered = 0;
    if let (Some(l), Some(feed)) = (lockstep, session.camera.as_mut()) {
        let alive = feed
            .server()
            .wait_for_companions(l.companions, Instant::now() + l.timeout)
            .len();
        registered = alive;
        if alive < l.companions {
            session.events.push(Event {
                time_s: 0.0,
                text: format!(
                    "companion_absent: {alive} of {} companions registered within {} s",
                    l.companions,
                    l.timeout.as_secs_f64()
                ),
            });
        }
    }
    let duration_s = options
        .duration_s
        .or(lockstep.map(|_| scenario.file.expect.time_limit_s));
    let limit_ticks = duration_s.map(|d| (d.max(0.0) * f64::from(PHYSICS_HZ)).ceil() as u64);
    let mut was_armed = false;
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
        if lockstep.is_some() {
            let armed = sim.autopilot().armed();
            if was_armed
                && !armed
                && crate::report::outcome::flight_touchdown(sim.plant(), &samples).is_some()
            {
                stop_reason = "landed and disarmed".into();
                // The last words on every link: the disarmed HEARTBEAT and the landed state,
                // so a companion hears of the landing before the links close (their streams
                // may be a second off).
                let now = sim.time_s();
                let ap = sim.autopilot();
                let last = [
                    ap.current_heartbeat(),
                    autopilot_shim::mavlink::streams::extended_sys_state(&ap.status()),
                ];
                for msg in &last {
                    session.send(msg, sim_time_to_tlog_us(now), now)?;
                }
                break;
            }
            was_armed = armed;
            if tick % STEPS_PER_SAMPLE == 0 {
                if let Some(feed) = session.camera.as_mut() {
                    let alive = feed.server().companions().len();
                    if alive > 0 {
                        registered = alive;
                    } else if registered > 0 {
                        stop_reason = "the companions left".into();
                        break;
                    }
                }
            }
        }
        if let Some(feed) = session.camera.as_mut() {
            let truth = sim.plant().truth();
            feed.capture_if_due(tick, truth.position_m, truth.attitude, sim.time_s());
        }
        let control = sim.is_control_tick();
        sim.step(|ap, now| session.control_tick(ap, now))?;
        if control && lockstep.is_none() {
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
        let detail = if stop_reason == "landed and disarmed" {
            stop_reason
        } else {
            format!("landed and disarmed; {stop_reason}")
        };
        (Outcome::Landed, detail)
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
    Ok(ServeOutput {
        result,
        samples,
        camera_frames: session.camera.as_ref().map(CameraFeed::published),
    })
}
