//! The built-in landing companion as a program of its own (`landsim companion`): the same
//! [`Companion`] (perception + mission) a run embeds, flying any vehicle over a real MAVLink
//! connection and seeing its depth frames through the camera link (Zenoh,
//! `docs/CAMERA.md`) — the program that would run on the onboard computer.
//!
//! It is a lockstep companion (`landsim serve --lockstep`):
//!
//! ```text
//! connect MAVLink → subscribe to the frames → register (liveliness token)
//! per delivered frame:
//!   read MAVLink up to the SYSTEM_TIME barrier of the frame's delivery time
//!   → telemetry into the companion (world time from the messages' time_boot_ms)
//!   → the frame (when the companion wants it) → mission update at the delivery time
//!   → send its commands → ack the frame with the count of messages sent
//! until the mission is done (landed and disarmed) or failed
//! ```
//!
//! Its clock is world time only (frame times and `time_boot_ms`), never the wall clock; the
//! wall clock only bounds the waits (`timeout`), so a vanished vehicle is an error, not a
//! hang. The companion acts at frame boundaries (30 Hz for the Kinect), where the in-process
//! one runs at the autopilot's 400 Hz: the two fly the same decisions a few milliseconds
//! apart.

use crate::camera_link::{self, wire};
use crate::companion::telemetry::VehicleTelemetry;
use crate::companion::{Companion, Decision, State};
use crate::link::{COMPANION_COMPONENT_ID, COMPANION_SYSTEM_ID};
use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::{MavConnection, MavHeader};
use std::time::{Duration, Instant};

/// Wall time between MAVLink connection attempts.
const RETRY: Duration = Duration::from_millis(200);

/// How the companion program reaches its vehicle.
#[derive(Debug, Clone)]
pub struct ProcessOptions {
    /// MAVLink address as `mavlink::connect` takes it (`tcpout:HOST:PORT`, `udpout:…`,
    /// `udpin:…`).
    pub mavlink: String,
    /// Zenoh endpoint of the camera link (`tcp/127.0.0.1:7447`).
    pub endpoint: camera_link::Endpoint,
    /// The vehicle's name in the keys (`landsim/<vehicle>/…`).
    pub vehicle: String,
    /// This companion's name (its liveliness token and ack key).
    pub name: String,
    /// Wall-clock bound of every wait: the connection, each frame, each barrier.
    pub timeout: Duration,
}

/// Why the companion program stopped before its mission ended.
#[derive(Debug, thiserror::Error)]
pub enum ProcessError {
    /// The MAVLink address could not be used.
    #[error("--mavlink {address}: {reason}")]
    Mavlink {
        /// The address.
        address: String,
        /// What went wrong.
        reason: String,
    },
    /// The camera link could not be opened or used.
    #[error("--camera {endpoint}: {reason}")]
    Camera {
        /// The endpoint.
        endpoint: String,
        /// What went wrong.
        reason: String,
    },
}

/// How the companion's mission ended.
#[derive(Debug, Clone)]
pub struct ProcessOutcome {
    /// The mission's last state.
    pub state: State,
    /// The vehicle reported itself disarmed last.
    pub disarmed: bool,
    /// Why the loop stopped, in words.
    pub detail: String,
    /// Frames received.
    pub frames: u64,
    /// MAVLink messages sent.
    pub mavlink_sent: u64,
    /// Every decision, in order.
    pub decisions: Vec<Decision>,
    /// The landing point the companion committed to.
    pub landing_point_m: Option<[f64; 3]>,
}

impl ProcessOutcome {
    /// The mission ended done with the vehicle disarmed.
    pub fn succeeded(&self) -> bool {
        self.state == State::Done && self.disarmed
    }
}

/// The vehicle's side: a MAVLink connection, counted.
struct Vehicle {
    conn: mavlink::Connection<MavMessage>,
    sequence: u8,
    sent: u64,
    telemetry: VehicleTelemetry,
    /// The latest `SYSTEM_TIME` barrier read (world ms): a barrier read while waiting for
    /// its frame is not waited for again.
    barrier_ms: Option<u32>,
}

impl Vehicle {
    fn connect(options: &ProcessOptions) -> Result<Vehicle, ProcessError> {
        let fail = |reason: String| ProcessError::Mavlink {
            address: options.mavlink.clone(),
            reason,
        };
        crate::backend::companion::check_address(&options.mavlink).map_err(fail)?;
        let deadline = Instant::now() + options.timeout;
        loop {
            match mavlink::connect::<MavMessage>(&options.mavlink) {
                Ok(conn) => {
                    return Ok(Vehicle {
                        conn,
                        sequence: 0,
                        sent: 0,
                        telemetry: VehicleTelemetry::default(),
                        barrier_ms: None,
                    })
                }
                Err(e) if Instant::now() >= deadline => {
                    return Err(fail(format!(
                        "no vehicle within {:.1} s: {e}",
                        options.timeout.as_secs_f64()
                    )))
                }
                Err(_) => std::thread::sleep(RETRY),
            }
        }
    }

    fn send(&mut self, msg: &MavMessage) -> Result<(), String> {
        let header = MavHeader {
            system_id: u32::from(COMPANION_SYSTEM_ID),
            component_id: COMPANION_COMPONENT_ID,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.conn.send(&header, msg).map_err(|e| e.to_string())?;
        self.sent += 1;
        Ok(())
    }
}

/// World time of a message that carries one (`time_boot_ms`), seconds.
fn message_time_s(msg: &MavMessage) -> Option<f64> {
    let ms = match msg {
        MavMessage::ATTITUDE(m) => m.time_boot_ms,
        MavMessage::LOCAL_POSITION_NED(m) => m.time_boot_ms,
        MavMessage::GLOBAL_POSITION_INT(m) => m.time_boot_ms,
        MavMessage::SYSTEM_TIME(m) => m.time_boot_ms,
        _ => return None,
    };
    Some(f64::from(ms) / 1000.0)
}

/// Wall time of one wait for a frame before looking at the MAVLink link again.
const FRAME_SLICE: Duration = Duration::from_millis(100);

/// Feeds the companion what the vehicle has sent, without waiting; `false` once the link
/// has closed.
fn drain(vehicle: &mut Vehicle, companion: &mut Companion, clock: &mut f64) -> bool {
    matches!(
        read_to_barrier(vehicle, companion, clock, u32::MAX, Instant::now()),
        Err(_) | Ok(true)
    )
}

/// Reads the vehicle's messages into the companion until the `SYSTEM_TIME` barrier at
/// `barrier_ms` (or later) has arrived; `clock` is the world time of the latest message.
/// `Ok(false)`: the link closed.
fn read_to_barrier(
    vehicle: &mut Vehicle,
    companion: &mut Companion,
    clock: &mut f64,
    barrier_ms: u32,
    deadline: Instant,
) -> Result<bool, String> {
    let mut idle = 0u32;
    loop {
        if vehicle.barrier_ms.is_some_and(|b| b >= barrier_ms) {
            return Ok(true);
        }
        match vehicle.conn.try_recv() {
            Ok((header, msg)) => {
                idle = 0;
                if let Some(t) = message_time_s(&msg) {
                    *clock = clock.max(t);
                }
                if header.system_id == u32::from(crate::link::VEHICLE_SYSTEM_ID)
                    && header.component_id == crate::link::VEHICLE_COMPONENT_ID
                {
                    vehicle.telemetry.update(&msg);
                }
                companion.on_message(&msg, *clock);
                if let MavMessage::SYSTEM_TIME(s) = &msg {
                    vehicle.barrier_ms = vehicle.barrier_ms.max(Some(s.time_boot_ms));
                }
            }
            Err(mavlink::error::MessageReadError::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                if Instant::now() >= deadline {
                    return Err(format!(
                        "no SYSTEM_TIME barrier for world time {barrier_ms} ms in time"
                    ));
                }
                // Spin briefly (the barrier is usually on its way), then sleep.
                idle += 1;
                if idle < 64 {
                    std::thread::yield_now();
                } else {
                    std::thread::sleep(Duration::from_micros(100));
                }
            }
            Err(mavlink::error::MessageReadError::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::UnexpectedEof
                        | std::io::ErrorKind::ConnectionReset
                        | std::io::ErrorKind::ConnectionAborted
                        | std::io::ErrorKind::BrokenPipe
                ) =>
            {
                return Ok(false)
            }
            Err(mavlink::error::MessageReadError::Io(e)) => return Err(e.to_string()),
            // A message this dialect cannot parse: skip it.
            Err(_) => {}
        }
    }
}

/// Rescales depth counts of `unit_m` metres to millimetres in place (saturating; nothing to
/// do for the Kinect's millimetres).
fn to_millimetres(depth: &mut [u16], unit_m: f32) {
    if unit_m == wire::DEPTH_UNIT_M {
        return;
    }
    let scale = f64::from(unit_m) * 1000.0;
    for d in depth.iter_mut() {
        *d = (f64::from(*d) * scale).round().min(f64::from(u16::MAX)) as u16;
    }
}

/// Runs `companion` against the vehicle and camera of `options` until its mission ends
/// (done or failed), the vehicle goes away, or a wait passes `options.timeout`.
pub fn run(
    mut companion: Companion,
    options: &ProcessOptions,
) -> Result<ProcessOutcome, ProcessError> {
    let camera_fail = |reason: String| ProcessError::Camera {
        endpoint: options.endpoint.to_string(),
        reason,
    };
    let mut camera =
        camera_link::CameraClient::connect(&options.endpoint, &options.vehicle, &options.name)
            .map_err(|e| camera_fail(e.to_string()))?;
    let mut vehicle = Vehicle::connect(options)?;
    // Registered only now: the world starts when the token appears, and the MAVLink link
    // must be up by then.
    camera.register().map_err(|e| camera_fail(e.to_string()))?;
    let mut clock = 0.0f64;
    let mut frames = 0u64;
    let mut depth = Vec::new();
    let detail = loop {
        // Wait for the frame in slices, reading what the vehicle sends meanwhile: when the
        // world ends (the vehicle landed and disarmed) its last messages and the closed link
        // are how the companion learns it.
        let wait_until = Instant::now() + options.timeout;
        let next = loop {
            match camera.next_frame(FRAME_SLICE, &mut depth) {
                Some(r) => break Some(r),
                None if Instant::now() >= wait_until => break None,
                None => {
                    if !drain(&mut vehicle, &mut companion, &mut clock) {
                        companion.update(clock);
                        break None;
                    }
                }
            }
        };
        let h = match next {
            Some(Ok(header)) => header,
            None => {
                drain(&mut vehicle, &mut companion, &mut clock);
                companion.update(clock);
                break format!("no more frames (the world ended after {clock:.2} s of world time)");
            }
            Some(Err(e)) => return Err(camera_fail(e.to_string())),
        };
        frames += 1;
        let barrier_ms = u32::try_from(h.delivery_time_us / 1000).unwrap_or(u32::MAX);
        let deadline = Instant::now() + options.timeout;
        match read_to_barrier(
            &mut vehicle,
            &mut companion,
            &mut clock,
            barrier_ms,
            deadline,
        ) {
            Ok(true) => {}
            Ok(false) => break "the vehicle closed the MAVLink link".to_string(),
            Err(e) => {
                return Err(ProcessError::Mavlink {
                    address: options.mavlink.clone(),
                    reason: e,
                })
            }
        }
        let now = h.delivery_time_us as f64 / 1e6;
        clock = clock.max(now);
        if companion.wants_frames() {
            to_millimetres(&mut depth, h.depth_unit_m);
            crate::runner::feed_depth(
                &mut companion,
                &depth,
                [h.width, h.height],
                [h.fx, h.fy, h.cx, h.cy],
                (h.frame_index, h.capture_time_us as f64 / 1e6),
                now,
            );
        } else {
            companion.on_frame_ignored();
        }
        companion.update(now);
        for msg in companion.take_outbox() {
            vehicle.send(&msg).map_err(|reason| ProcessError::Mavlink {
                address: options.mavlink.clone(),
                reason,
            })?;
        }
        camera
            .ack(&wire::Ack {
                delivery_seq: h.delivery_seq,
                mavlink_system: COMPANION_SYSTEM_ID,
                mavlink_component: COMPANION_COMPONENT_ID,
                mavlink_sent: vehicle.sent,
            })
            .map_err(|e| camera_fail(e.to_string()))?;
        match companion.state() {
            State::Done => break "the mission is done".to_string(),
            State::Failed => break "the mission failed".to_string(),
            _ => {}
        }
    };
    Ok(ProcessOutcome {
        state: companion.state(),
        disarmed: vehicle.telemetry.heartbeat_seen && !vehicle.telemetry.armed,
        detail,
        frames,
        mavlink_sent: vehicle.sent,
        decisions: companion.decisions().to_vec(),
        landing_point_m: companion.chosen_landing_point(),
    })
}
