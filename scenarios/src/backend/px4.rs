//! PX4 SITL's simulator MAVLink API (the `simulator_mavlink` module): landsim is the
//! simulator PX4 connects to.
//!
//! As in `src/modules/simulation/simulator_mavlink/SimulatorMavlink.cpp`: landsim listens
//! on TCP (PX4's default port 4560) and PX4 connects, sends a HEARTBEAT and asks for
//! HIL_STATE_QUATERNION with `MAV_CMD_SET_MESSAGE_INTERVAL`. landsim then sends, after every
//! world step of 1/400 s (three 1/1200 s physics steps):
//!
//! - HIL_SENSOR (`id` 0): accelerometer (m/s², body FRD, −9.81 on z at rest) and gyroscope
//!   (rad/s, FRD) from the scenario's IMU model, magnetometer (gauss, FRD) from the dipole
//!   field ([`super::magnetic`]), and — when the barometer model has a new reading — absolute
//!   pressure (hPa, ISA at the origin's altitude plus the barometer's noisy altitude),
//!   pressure altitude (m AMSL), temperature (°C, ISA) and differential pressure (hPa,
//!   ½ρv² of the air speed along body x, signed), with `fields_updated` bits to match;
//!   `time_usec` is the world's time (PX4 sets its lockstep clock from it);
//! - HIL_GPS at 10 Hz from the scenario's position-fix model (its noise, latency, dropouts);
//! - DISTANCE_SENSOR at 20 Hz from the rangefinder model (downward, `PITCH_270`);
//! - HIL_STATE_QUATERNION (truth) at the interval PX4 asked for, once it has.
//!
//! Lockstep: until PX4's first HIL_ACTUATOR_CONTROLS the world steps at the wall clock's
//! pace with the motors off, so PX4's clock runs while it boots; from then on every
//! HIL_ACTUATOR_CONTROLS advances the world one step and is answered with the sensors.
//! `controls[0..4]` (0..1) are motors 1–4 of PX4's quad-X (front right, back left, front
//! left, back right — the same order and spins as ArduPilot's and landsim's), applied only
//! while `mode` has `MAV_MODE_FLAG_SAFETY_ARMED`; a control outside [−1, 1] or not finite
//! is clamped (NaN → 0) and counted.

use super::world::{FirmwareWorld, Warning};
use super::{frames, BackendError, PeerEnd};
use crate::format::schema::Outcome;
use crate::runner::{CONTROL_HZ, PHYSICS_HZ};
use autopilot_shim::transport::{Incoming, StreamDecoder};
use mavlink::dialects::ardupilotmega::{self as mav, MavMessage};
use mavlink::MavHeader;
use sim::sensors::PositionFix;
use std::collections::VecDeque;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// World steps per second (one per HIL_ACTUATOR_CONTROLS).
pub const LOCKSTEP_HZ: u32 = CONTROL_HZ;
/// Physics steps per world step.
pub const STEPS_PER_FRAME: u32 = PHYSICS_HZ / LOCKSTEP_HZ;
/// HIL_GPS rate, Hz.
pub const GPS_HZ: u32 = 10;
/// DISTANCE_SENSOR rate, Hz.
pub const DISTANCE_HZ: u32 = 20;
/// Sea-level air density, kg/m³ (differential pressure).
const AIR_DENSITY: f64 = 1.225;
/// Bytes without a MAVLink frame after which the peer is warned about as not PX4.
const GARBAGE_BYTES: usize = 1024;
/// The system and component id of the simulator's messages.
const SIM_SYSTEM_ID: u8 = 1;
const SIM_COMPONENT_ID: u8 = 51;

/// PX4's side of the link and what it asked for.
struct Link {
    stream: TcpStream,
    decoder: StreamDecoder,
    sequence: u8,
    frame: u64,
    state_interval_frames: Option<u64>,
    last_fix: Option<PositionFix>,
    garbage: usize,
    heartbeat_seen: bool,
    out: Vec<u8>,
}

impl Link {
    fn queue(&mut self, msg: &MavMessage) {
        let header = MavHeader {
            system_id: u32::from(SIM_SYSTEM_ID),
            component_id: SIM_COMPONENT_ID,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        // Writing into a Vec cannot fail.
        let _ = mavlink::write_v2_msg(&mut self.out, header, msg);
    }

    fn flush(&mut self) -> Result<(), std::io::Error> {
        let r = self.stream.write_all(&self.out);
        self.out.clear();
        r
    }

    /// Every message due after the world's last step.
    fn send_sensors(&mut self, world: &FirmwareWorld) -> Result<(), std::io::Error> {
        self.frame += 1;
        let time_usec = (world.time_s() * 1e6).round() as u64;
        let s = *world.sensors();
        if let Some(fix) = s.position_fix {
            self.last_fix = Some(fix);
        }
        self.queue(&MavMessage::HIL_SENSOR(hil_sensor(world, time_usec)));
        if self.frame.is_multiple_of(u64::from(LOCKSTEP_HZ / GPS_HZ)) {
            if let Some(fix) = self.last_fix {
                self.queue(&MavMessage::HIL_GPS(hil_gps(world, &fix, time_usec)));
            }
        }
        if self
            .frame
            .is_multiple_of(u64::from(LOCKSTEP_HZ / DISTANCE_HZ))
        {
            self.queue(&MavMessage::DISTANCE_SENSOR(distance(world, time_usec)));
        }
        if let Some(every) = self.state_interval_frames {
            if self.frame.is_multiple_of(every) {
                self.queue(&MavMessage::HIL_STATE_QUATERNION(state(world, time_usec)));
            }
        }
        self.flush()
    }
}

fn f(x: f64) -> f32 {
    x as f32
}

/// HIL_SENSOR of the world's present sample.
pub fn hil_sensor(world: &FirmwareWorld, time_usec: u64) -> mav::HIL_SENSOR_DATA {
    use mav::HilSensorUpdatedFlags as F;
    let s = world.sensors();
    let accel = frames::body_frd(s.imu.accel_mps2);
    let gyro = frames::body_frd(s.imu.gyro_rps);
    let mag = world.magnetic_field_frd_gauss();
    let mut fields = F::HIL_SENSOR_UPDATED_XACC
        | F::HIL_SENSOR_UPDATED_YACC
        | F::HIL_SENSOR_UPDATED_ZACC
        | F::HIL_SENSOR_UPDATED_XGYRO
        | F::HIL_SENSOR_UPDATED_YGYRO
        | F::HIL_SENSOR_UPDATED_ZGYRO
        | F::HIL_SENSOR_UPDATED_XMAG
        | F::HIL_SENSOR_UPDATED_YMAG
        | F::HIL_SENSOR_UPDATED_ZMAG;
    let (mut abs_hpa, mut diff_hpa, mut alt_m, mut temp_c) = (0.0, 0.0, 0.0, 0.0);
    if let Some(b) = s.baro {
        let amsl = world.origin().alt_m + b.altitude_m;
        abs_hpa = sim::sensors::baro::isa_pressure_pa(amsl) / 100.0;
        alt_m = amsl;
        temp_c = 15.0 - 0.0065 * amsl;
        let truth = world.plant().truth();
        let air = truth.velocity_mps - world.plant().wind_mps();
        let forward = (truth.attitude.inverse() * air).x;
        diff_hpa = 0.5 * AIR_DENSITY * forward * forward.abs() / 100.0;
        fields |= F::HIL_SENSOR_UPDATED_ABS_PRESSURE
            | F::HIL_SENSOR_UPDATED_DIFF_PRESSURE
            | F::HIL_SENSOR_UPDATED_PRESSURE_ALT
            | F::HIL_SENSOR_UPDATED_TEMPERATURE;
    }
    mav::HIL_SENSOR_DATA {
        time_usec,
        xacc: f(accel.x),
        yacc: f(accel.y),
        zacc: f(accel.z),
        xgyro: f(gyro.x),
        ygyro: f(gyro.y),
        zgyro: f(gyro.z),
        xmag: f(mag.x),
        ymag: f(mag.y),
        zmag: f(mag.z),
        abs_pressure: f(abs_hpa),
        diff_pressure: f(diff_hpa),
        pressure_alt: f(alt_m),
        temperature: f(temp_c),
        fields_updated: fields,
        ..Default::default()
    }
}

fn cm_i16(x: f64) -> i16 {
    (x * 100.0)
        .round()
        .clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16
}

fn cm_u16(x: f64) -> u16 {
    (x * 100.0).round().clamp(0.0, f64::from(u16::MAX - 1)) as u16
}

/// HIL_GPS of a position fix.
pub fn hil_gps(world: &FirmwareWorld, fix: &PositionFix, time_usec: u64) -> mav::HIL_GPS_DATA {
    let (lat, lon, alt) = world.origin().to_mavlink(fix.position_m);
    let v = frames::ned(fix.velocity_mps);
    let ground = v.x.hypot(v.y);
    let cog_deg = v.y.atan2(v.x).to_degrees().rem_euclid(360.0);
    mav::HIL_GPS_DATA {
        time_usec,
        lat,
        lon,
        alt,
        eph: 30,
        epv: 40,
        vel: cm_u16(ground),
        vn: cm_i16(v.x),
        ve: cm_i16(v.y),
        vd: cm_i16(v.z),
        cog: if ground > 0.05 {
            cm_u16(cog_deg).min(35_999)
        } else {
            u16::MAX
        },
        fix_type: 3,
        satellites_visible: 12,
        ..Default::default()
    }
}

/// DISTANCE_SENSOR of the rangefinder (downward); out of range reads one past the maximum.
pub fn distance(world: &FirmwareWorld, time_usec: u64) -> mav::DISTANCE_SENSOR_DATA {
    let (min_m, max_m) = world.rangefinder_range_m();
    let reading = world.sensors().rangefinder.unwrap_or(max_m + 0.01);
    mav::DISTANCE_SENSOR_DATA {
        time_boot_ms: (time_usec / 1000) as u32,
        min_distance: cm_u16(min_m),
        max_distance: cm_u16(max_m),
        current_distance: cm_u16(reading),
        mavtype: mav::MavDistanceSensor::MAV_DISTANCE_SENSOR_ULTRASOUND,
        id: 0,
        orientation: mav::MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270,
        covariance: 0,
        ..Default::default()
    }
}

/// HIL_STATE_QUATERNION: the truth (PX4's ground-truth topics).
pub fn state(world: &FirmwareWorld, time_usec: u64) -> mav::HIL_STATE_QUATERNION_DATA {
    let t = world.plant().truth();
    let q = frames::wxyz(frames::attitude_ned_frd(t.attitude));
    let w = frames::body_frd(t.angular_velocity_body_rps);
    let v = frames::ned(t.velocity_mps);
    let a = frames::body_frd(t.specific_force_body_mps2) / 9.806_65 * 1000.0;
    let (lat, lon, alt) = world.origin().to_mavlink(t.position_m);
    let milli = |x: f64| x.round().clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16;
    let air = (t.velocity_mps - world.plant().wind_mps()).length();
    mav::HIL_STATE_QUATERNION_DATA {
        time_usec,
        attitude_quaternion: [f(q[0]), f(q[1]), f(q[2]), f(q[3])],
        rollspeed: f(w.x),
        pitchspeed: f(w.y),
        yawspeed: f(w.z),
        lat,
        lon,
        alt,
        vx: cm_i16(v.x),
        vy: cm_i16(v.y),
        vz: cm_i16(v.z),
        ind_airspeed: cm_u16(air),
        true_airspeed: cm_u16(air),
        xacc: milli(a.x),
        yacc: milli(a.y),
        zacc: milli(a.z),
    }
}

/// Motor commands of one HIL_ACTUATOR_CONTROLS, counting controls out of range.
fn motors_of(world: &mut FirmwareWorld, c: &mav::HIL_ACTUATOR_CONTROLS_DATA) -> ([f64; 4], bool) {
    let armed = c
        .mode
        .contains(mav::MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
    let mut motors = [0.0; 4];
    for (i, m) in motors.iter_mut().enumerate() {
        let u = f64::from(c.controls[i]);
        if !u.is_finite() || !(-1.0..=1.0).contains(&u) {
            world.warn(
                Warning::OutOfRange,
                format!(
                    "PX4 control {} = {u} outside [-1, 1]: clamped (NaN → 0)",
                    i + 1
                ),
            );
        }
        let u = if u.is_finite() { u } else { 0.0 };
        *m = if armed { u.clamp(0.0, 1.0) } else { 0.0 };
    }
    (motors, armed)
}

/// Waits for PX4 to connect to `listener`, then serves it until the world ends, `stop` is
/// set, PX4 closes the link, or it sends nothing for `peer_timeout`.
pub fn run(
    world: &mut FirmwareWorld,
    listener: &TcpListener,
    peer_timeout: Duration,
    stop: &AtomicBool,
) -> Result<PeerEnd, BackendError> {
    listener.set_nonblocking(true).map_err(BackendError::Io)?;
    let (stream, from) = loop {
        if stop.load(Ordering::Relaxed) {
            return Ok(PeerEnd::Stopped);
        }
        match listener.accept() {
            Ok(got) => break got,
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(10));
            }
            Err(e) => return Err(BackendError::Io(e)),
        }
    };
    let setup = |s: &TcpStream| -> std::io::Result<()> {
        s.set_nonblocking(false)?;
        s.set_nodelay(true)?;
        s.set_read_timeout(Some(Duration::from_millis(1)))
    };
    setup(&stream).map_err(BackendError::Io)?;
    world.event(format!("PX4 connected from {from}"));
    world.stats.peer = Some(from.to_string());
    let mut link = Link {
        stream,
        decoder: StreamDecoder::new(),
        sequence: 0,
        frame: 0,
        state_interval_frames: None,
        last_fix: None,
        garbage: 0,
        heartbeat_seen: false,
        out: Vec::with_capacity(512),
    };
    let frame_period = Duration::from_secs_f64(1.0 / f64::from(LOCKSTEP_HZ));
    let mut lockstep = false;
    let mut next_free_step = Instant::now();
    let mut last_heard = Instant::now();
    let mut pending: VecDeque<mav::HIL_ACTUATOR_CONTROLS_DATA> = VecDeque::new();
    let mut buf = [0u8; 4096];
    let io = BackendError::Io;
    loop {
        if stop.load(Ordering::Relaxed) {
            return Ok(PeerEnd::Stopped);
        }
        if let Some(end) = world.end_condition() {
            return Ok(PeerEnd::World(end));
        }
        match link.stream.read(&mut buf) {
            Ok(0) => {
                return Ok(PeerEnd::World((
                    Outcome::Aborted,
                    format!("PX4 closed the simulator link at t={:.3} s", world.time_s()),
                )))
            }
            Ok(n) => {
                let waited = last_heard.elapsed().as_secs_f64();
                world.stats.max_wait_s = world.stats.max_wait_s.max(waited);
                last_heard = Instant::now();
                let frames_in = link.decoder.feed(&buf[..n]);
                if frames_in.is_empty() {
                    link.garbage += n;
                    if link.garbage >= GARBAGE_BYTES {
                        world.warn(
                            Warning::Ignored,
                            format!(
                                "{} bytes from {from} without a MAVLink frame: not PX4's simulator protocol",
                                link.garbage
                            ),
                        );
                        link.garbage = 0;
                    }
                } else {
                    link.garbage = 0;
                }
                for incoming in frames_in {
                    world.stats.packets_received += 1;
                    if let Incoming::Message { message, .. } = incoming {
                        handle(world, &mut link, &mut pending, message);
                    }
                }
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(e) => return Err(io(e)),
        }
        if !lockstep && !pending.is_empty() {
            lockstep = true;
            world.event("PX4 lockstep started (first HIL_ACTUATOR_CONTROLS)".to_string());
        }
        if lockstep {
            if pending.is_empty() {
                let waited = last_heard.elapsed();
                if waited >= peer_timeout {
                    return Ok(PeerEnd::World((
                        Outcome::Aborted,
                        format!(
                            "PX4 sent no HIL_ACTUATOR_CONTROLS for {:.1} s (lockstep: the world waited at t={:.3} s)",
                            waited.as_secs_f64(),
                            world.time_s()
                        ),
                    )));
                }
            }
            while let Some(c) = pending.pop_front() {
                let (motors, armed) = motors_of(world, &c);
                world.advance(motors, armed, STEPS_PER_FRAME);
                link.send_sensors(world).map_err(io)?;
                if world.end_condition().is_some() {
                    break;
                }
            }
        } else {
            if last_heard.elapsed() >= peer_timeout && !link.heartbeat_seen {
                return Ok(PeerEnd::World((
                    Outcome::Aborted,
                    format!(
                        "PX4 connected but sent nothing for {:.1} s",
                        last_heard.elapsed().as_secs_f64()
                    ),
                )));
            }
            // Booting: the world runs at the wall clock's pace, motors off.
            let now = Instant::now();
            if now >= next_free_step {
                world.advance([0.0; 4], false, STEPS_PER_FRAME);
                world.stats.frames_stepped -= 1;
                link.send_sensors(world).map_err(io)?;
                next_free_step = (next_free_step + frame_period).max(now);
            }
        }
    }
}

fn handle(
    world: &mut FirmwareWorld,
    link: &mut Link,
    pending: &mut VecDeque<mav::HIL_ACTUATOR_CONTROLS_DATA>,
    message: MavMessage,
) {
    match message {
        MavMessage::HIL_ACTUATOR_CONTROLS(c) => pending.push_back(c),
        MavMessage::HEARTBEAT(_) if !link.heartbeat_seen => {
            link.heartbeat_seen = true;
            world.event("PX4 heartbeat".to_string());
        }
        MavMessage::COMMAND_LONG(c)
            if c.command == mav::MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL && c.param1 as u32 == 115 =>
        {
            let us = f64::from(c.param2);
            link.state_interval_frames =
                (us > 0.0).then(|| (us * 1e-6 * f64::from(LOCKSTEP_HZ)).round().max(1.0) as u64);
            world.event(format!("PX4 asked for HIL_STATE_QUATERNION every {us} µs"));
        }
        _ => {}
    }
}
