//! The scenario's built-in landing companion in a firmware session: it flies through the
//! firmware's own MAVLink port (`--companion-mavlink ADDR`, e.g. ArduPilot SITL's
//! `tcpout:127.0.0.1:5762`), sees the scenario's depth camera, and its decisions are judged
//! with the run — the wiring the companion has with `autopilot_shim`, with the firmware in
//! the shim's place.
//!
//! The camera captures at its rate from the plant's truth at the shutter, as in a run; the
//! companion runs at the autopilot's 400 Hz (on the world's clock), reads what the
//! firmware sent without waiting for it, and sends its commands straight away. Until the
//! firmware's port accepts the connection (SITL starts after landsim), it is retried every
//! half second of wall time; the companion waits in its `Connect` state meanwhile.
//!
//! The companion speaks ArduCopter (GUIDED, LAND, its stream requests), so it flies
//! ArduPilot; PX4 needs a companion of its own on PX4's offboard port.

use super::BackendError;
use crate::companion::{Companion, KeyFrame, State};
use crate::format::schema::Outcome;
use crate::format::Scenario;
use crate::link::{COMPANION_COMPONENT_ID, COMPANION_SYSTEM_ID, VEHICLE_SYSTEM_ID};
use crate::report::view::FrameView;
use crate::report::Event;
use crate::runner::{CONTROL_HZ, PHYSICS_HZ};
use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::{MavConnection, MavHeader};
use sim::kinect::{Kinect, RendererChoice};
use sim::plant::Plant;
use std::time::{Duration, Instant};

/// Messages read from the firmware per companion tick at most.
const MESSAGES_PER_TICK: usize = 256;
/// Wall time between connection attempts.
const RETRY: Duration = Duration::from_millis(500);

/// Checks a MAVLink address for the companion's link without opening it.
pub fn check_address(address: &str) -> Result<(), String> {
    mavlink::ConnectionAddress::parse_address(address)
        .map(|_| ())
        .map_err(|e| format!("expected tcpout:HOST:PORT, udpout:HOST:PORT or udpin:HOST:PORT: {e}"))
}

/// The companion, its camera and its link to the firmware.
pub struct CompanionLink {
    pub(crate) companion: Companion,
    camera: Kinect,
    address: String,
    connection: Option<mavlink::Connection<MavMessage>>,
    next_attempt: Instant,
    sequence: u8,
    period_ticks: u64,
    last_tick_s: f64,
    events: Vec<Event>,
    /// Where the camera looked for each decision frame, in order.
    key_views: Vec<FrameView>,
}

/// What the companion leaves when a firmware session ends.
#[derive(Debug, Clone)]
pub struct CompanionEnd {
    /// Its link's events and its decisions (with the frame that caused each).
    pub events: Vec<Event>,
    /// The landing point it committed to.
    pub landing_point_m: Option<[f64; 3]>,
    /// Its decision frames (depth and detector mask).
    pub key_frames: Vec<KeyFrame>,
    /// Where the camera looked for each decision frame.
    pub key_views: Vec<FrameView>,
}

impl std::fmt::Debug for CompanionLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CompanionLink")
            .field("address", &self.address)
            .field("connected", &self.connection.is_some())
            .finish_non_exhaustive()
    }
}

impl CompanionLink {
    /// The companion of `scenario` (`None` when it has no `[companion]` with a depth
    /// camera), to fly through `address` (a MAVLink address as `mavlink::connect` takes:
    /// `tcpout:HOST:PORT`, `udpout:HOST:PORT`, `udpin:HOST:PORT`).
    pub fn new(
        scenario: &Scenario,
        seed: u64,
        address: &str,
    ) -> Result<Option<CompanionLink>, BackendError> {
        let scenario = scenario
            .resolved(seed)
            .map_err(|e| BackendError::Companion(e.to_string()))?;
        let file = &scenario.file;
        let (Some(cfg), Some(camera_cfg)) = (&file.companion, &file.sensors.depth_camera) else {
            return Ok(None);
        };
        let fail = |e: String| BackendError::Companion(e);
        let camera = Kinect::new(&file.world.scene(), camera_cfg, RendererChoice::Auto, seed)
            .map_err(|e| fail(format!("depth camera: {e}")))?;
        let start = file.vehicle.start_position_m;
        let setup = crate::runner::companion_setup(cfg, camera_cfg, &file.vehicle.airframe);
        let companion = Companion::new(cfg.clone(), setup, VEHICLE_SYSTEM_ID, [start[0], start[1]])
            .map_err(fail)?;
        let period_ticks = (camera.period_s() * f64::from(PHYSICS_HZ)).round().max(1.0) as u64;
        Ok(Some(CompanionLink {
            companion,
            camera,
            address: address.to_string(),
            connection: None,
            next_attempt: Instant::now(),
            sequence: 0,
            period_ticks,
            last_tick_s: f64::NEG_INFINITY,
            events: Vec::new(),
            key_views: Vec::new(),
        }))
    }

    /// Before each physics step: the camera's shutter, at its rate.
    pub fn before_step(&mut self, plant: &Plant) {
        if plant.tick().is_multiple_of(self.period_ticks) {
            let t = plant.truth();
            self.camera
                .capture(t.position_m, t.attitude, plant.time_s());
        }
    }

    /// After a firmware frame: at most 400 times a simulated second, the companion reads
    /// the firmware, sees its frame and sends its commands.
    pub fn after_frame(&mut self, now: f64) {
        if now - self.last_tick_s < 1.0 / f64::from(CONTROL_HZ) - 1e-9 {
            return;
        }
        self.last_tick_s = now;
        self.connect(now);
        if let Some(conn) = &self.connection {
            for _ in 0..MESSAGES_PER_TICK {
                match conn.try_recv() {
                    Ok((_, msg)) => self.companion.on_message(&msg, now),
                    Err(_) => break,
                }
            }
        }
        if self.companion.wants_frames() {
            if let Some(frame) = self.camera.poll(now) {
                // No replay in a firmware session, so nothing to fail.
                let _ = crate::runner::hand_over_frame(
                    &mut self.companion,
                    frame,
                    now,
                    &mut self.key_views,
                    None,
                );
            }
        } else if self.camera.skip_due(now) {
            self.companion.on_frame_ignored();
        }
        self.companion.update(now);
        let outbox = self.companion.take_outbox();
        if let Some(conn) = &self.connection {
            for msg in outbox {
                let header = MavHeader {
                    system_id: u32::from(COMPANION_SYSTEM_ID),
                    component_id: COMPANION_COMPONENT_ID,
                    sequence: self.sequence,
                };
                self.sequence = self.sequence.wrapping_add(1);
                if let Err(e) = conn.send(&header, &msg) {
                    self.events.push(Event {
                        time_s: now,
                        text: format!("companion link {}: {e}; reconnecting", self.address),
                    });
                    self.connection = None;
                    break;
                }
            }
        }
    }

    fn connect(&mut self, now: f64) {
        if self.connection.is_some() || Instant::now() < self.next_attempt {
            return;
        }
        self.next_attempt = Instant::now() + RETRY;
        if let Ok(conn) = mavlink::connect::<MavMessage>(&self.address) {
            self.events.push(Event {
                time_s: now,
                text: format!("companion connected to the firmware at {}", self.address),
            });
            self.connection = Some(conn);
        }
    }

    /// The run's end as the companion sees it: done (landed or not) or failed.
    pub fn end_condition(&self, touched_down: bool) -> Option<(Outcome, String)> {
        match self.companion.state() {
            State::Done => Some(if touched_down {
                (
                    Outcome::Landed,
                    "the companion landed the vehicle".to_string(),
                )
            } else {
                (Outcome::Completed, "the companion finished".to_string())
            }),
            State::Failed => Some((
                Outcome::Aborted,
                self.companion
                    .decisions()
                    .last()
                    .map_or("companion failed".to_string(), |d| d.reason.clone()),
            )),
            _ => None,
        }
    }

    /// The companion's events and decisions (with the frame that caused each), its landing
    /// point and its decision frames with where the camera looked for each.
    pub fn finish(self) -> CompanionEnd {
        let mut events = self.events;
        for d in self.companion.decisions() {
            let frame = d
                .frame_index
                .map_or(String::new(), |i| format!(" [frame {i}]"));
            events.push(Event {
                time_s: d.time_s,
                text: format!("companion → {}: {}{frame}", d.state, d.reason),
            });
        }
        CompanionEnd {
            events,
            landing_point_m: self.companion.chosen_landing_point(),
            key_frames: self.companion.key_frames().to_vec(),
            key_views: self.key_views,
        }
    }
}
