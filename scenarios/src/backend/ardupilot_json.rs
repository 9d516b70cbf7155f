//! ArduPilot SITL's JSON physics backend (`--model JSON`): landsim is the physics.
//!
//! The protocol is that of `libraries/SITL/SIM_JSON.cpp` and `examples/JSON/readme.md`:
//!
//! - ArduPilot sends one UDP datagram per physics frame to port 9002 (by default), little
//!   endian: `u16 magic, u16 frame_rate, u32 frame_count, u16 pwm[N]` with magic 18458 and
//!   N = 16 (40 bytes), or magic 29569 and N = 32 (72 bytes, `SERVO_32_ENABLE = 1`).
//! - The physics answers each to the address it came from with one line of JSON, preceded
//!   and followed by `\n`: `timestamp` (s, the world's time), `imu.gyro` (rad/s, body FRD),
//!   `imu.accel_body` (m/s², body FRD, the specific force: −9.81 on z at rest), `position`
//!   (m, NED from the world origin), `velocity` (m/s, NED), `quaternion` (`[w, x, y, z]`,
//!   body FRD → NED) and `rng_1` (m, the downward rangefinder; −1 without a reading).
//!   ArduPilot's parser finds keys with `strstr` and reads vectors with
//!   `sscanf("[%f, %f, %f]")`, so the line is written compactly with plain decimals.
//!
//! Lockstep: the world steps once per new `frame_count`, by `1/frame_rate` (rounded to whole
//! 1/1200 s physics steps, at least one). A repeated count (ArduPilot re-sends its frame
//! after a second without an answer) is answered with the last state without stepping; a
//! gap is stepped once and logged; a count that goes backwards (SITL restarted) is logged
//! and stepped. Gyro, accelerometer and rangefinder come from the scenario's sensor models
//! (its noise); position, velocity and attitude are the plant's truth, as the JSON interface
//! defines them (ArduPilot derives its GPS, barometer and compass from them with its own
//! `SIM_*` noise).
//!
//! PWM → motor: throttle = (pwm − 1000) / 1000 clamped to [0, 1] (ArduPilot SITL's
//! `SERVO1..4_MIN/MAX` defaults, 1000 / 2000 µs); channels 1–4 are motors 1–4 of quad-X
//! (`FRAME_CLASS 1`, `FRAME_TYPE 1`): 1 front right (CCW), 2 back left (CCW), 3 front left
//! (CW), 4 back right (CW), landsim's own motor order. A motor PWM outside 800–2200 µs is
//! clamped and counted. The firmware counts as armed while any motor turns.

use super::world::{FirmwareWorld, Warning};
use super::{BackendError, PeerEnd};
use crate::format::schema::Outcome;
use crate::runner::PHYSICS_HZ;
use std::fmt::Write as _;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Magic of the 16-channel servo packet.
pub const MAGIC_16: u16 = 18458;
/// Magic of the 32-channel servo packet.
pub const MAGIC_32: u16 = 29569;
/// Bytes of the 16-channel packet.
pub const PACKET_16_LEN: usize = 8 + 2 * 16;
/// Bytes of the 32-channel packet.
pub const PACKET_32_LEN: usize = 8 + 2 * 32;
/// PWM of a stopped motor, µs (`SERVOn_MIN` default).
pub const PWM_MIN_US: u16 = 1000;
/// PWM of a motor at full throttle, µs (`SERVOn_MAX` default).
pub const PWM_MAX_US: u16 = 2000;
/// The plausible PWM range; a motor channel outside it is counted.
pub const PWM_VALID_US: std::ops::RangeInclusive<u16> = 800..=2200;

/// One servo packet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServoPacket {
    /// The physics rate ArduPilot asks for, Hz (`SIM_RATE_HZ`).
    pub frame_rate: u16,
    /// The frame counter.
    pub frame_count: u32,
    /// PWM of every channel, µs (16 or 32).
    pub pwm: Vec<u16>,
}

/// Why a datagram is not a servo packet.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PacketError {
    /// Neither 40 nor 72 bytes long.
    #[error(
        "a {0}-byte datagram is not a servo packet (40 bytes with magic 18458, 72 with 29569)"
    )]
    Size(usize),
    /// The magic is not ArduPilot's.
    #[error("wrong magic {0} (expected 18458 or 29569): not ArduPilot's JSON protocol")]
    Magic(u16),
    /// The magic does not match the length.
    #[error(
        "magic {magic} with {len} bytes: the 16-channel packet is 40 bytes, the 32-channel one 72"
    )]
    Mismatch {
        /// The magic.
        magic: u16,
        /// The length.
        len: usize,
    },
    /// A zero frame rate (the world cannot step by 1/0 s).
    #[error("frame_rate 0")]
    ZeroRate,
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}

/// Decodes one datagram.
pub fn parse_servo_packet(bytes: &[u8]) -> Result<ServoPacket, PacketError> {
    if bytes.len() != PACKET_16_LEN && bytes.len() != PACKET_32_LEN {
        if bytes.len() >= 2 && ![MAGIC_16, MAGIC_32].contains(&u16_at(bytes, 0)) {
            return Err(PacketError::Magic(u16_at(bytes, 0)));
        }
        return Err(PacketError::Size(bytes.len()));
    }
    let magic = u16_at(bytes, 0);
    let channels = match (magic, bytes.len()) {
        (MAGIC_16, PACKET_16_LEN) => 16,
        (MAGIC_32, PACKET_32_LEN) => 32,
        (MAGIC_16 | MAGIC_32, len) => return Err(PacketError::Mismatch { magic, len }),
        _ => return Err(PacketError::Magic(magic)),
    };
    let frame_rate = u16_at(bytes, 2);
    if frame_rate == 0 {
        return Err(PacketError::ZeroRate);
    }
    let frame_count = u32::from_le_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]);
    let pwm = (0..channels).map(|c| u16_at(bytes, 8 + 2 * c)).collect();
    Ok(ServoPacket {
        frame_rate,
        frame_count,
        pwm,
    })
}

/// Motor throttle 0..1 of a PWM value (clamped to `SERVOn_MIN..MAX`).
pub fn pwm_to_throttle(pwm_us: u16) -> f64 {
    let span = f64::from(PWM_MAX_US - PWM_MIN_US);
    ((f64::from(pwm_us) - f64::from(PWM_MIN_US)) / span).clamp(0.0, 1.0)
}

/// Physics steps per frame at `frame_rate` Hz: 1/frame_rate in whole 1/1200 s steps.
pub fn steps_per_frame(frame_rate: u16) -> u32 {
    (f64::from(PHYSICS_HZ) / f64::from(frame_rate.max(1)))
        .round()
        .clamp(1.0, f64::from(PHYSICS_HZ)) as u32
}

fn push_vec(out: &mut String, v: &[f64]) {
    out.push('[');
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        // Plain decimals (Rust never writes an exponent for `{}`); never NaN.
        let x = if x.is_finite() { *x } else { 0.0 };
        let _ = write!(out, "{x}");
    }
    out.push(']');
}

/// The JSON state line ArduPilot parses, `\n{…}\n`, for the world's present state.
pub fn state_json(world: &FirmwareWorld) -> String {
    use super::frames;
    let s = world.sensors();
    let truth = world.plant().truth();
    let mut out = String::with_capacity(320);
    let _ = write!(
        out,
        "\n{{\"timestamp\":{},\"imu\":{{\"gyro\":",
        world.time_s()
    );
    push_vec(&mut out, &frames::body_frd(s.imu.gyro_rps).to_array());
    out.push_str(",\"accel_body\":");
    push_vec(&mut out, &frames::body_frd(s.imu.accel_mps2).to_array());
    out.push_str("},\"position\":");
    push_vec(&mut out, &frames::ned(truth.position_m).to_array());
    out.push_str(",\"velocity\":");
    push_vec(&mut out, &frames::ned(truth.velocity_mps).to_array());
    out.push_str(",\"quaternion\":");
    push_vec(
        &mut out,
        &frames::wxyz(frames::attitude_ned_frd(truth.attitude)),
    );
    let _ = writeln!(out, ",\"rng_1\":{}}}", s.rangefinder.unwrap_or(-1.0));
    out
}

/// Motor commands of a packet, counting PWM outside [`PWM_VALID_US`].
fn motors_of(world: &mut FirmwareWorld, pkt: &ServoPacket) -> [f64; 4] {
    let mut motors = [0.0; 4];
    for (i, m) in motors.iter_mut().enumerate() {
        let pwm = pkt.pwm[i];
        if !PWM_VALID_US.contains(&pwm) {
            world.warn(
                Warning::OutOfRange,
                format!(
                    "ArduPilot frame {}: motor {} PWM {pwm} µs outside 800–2200 µs, clamped",
                    pkt.frame_count,
                    i + 1
                ),
            );
        }
        *m = pwm_to_throttle(pwm);
    }
    motors
}

/// Serves ArduPilot on `socket` until the world ends, `stop` is set, or ArduPilot has been
/// silent for `peer_timeout` after it was first heard.
pub fn run(
    world: &mut FirmwareWorld,
    socket: &UdpSocket,
    peer_timeout: Duration,
    stop: &AtomicBool,
) -> Result<PeerEnd, BackendError> {
    socket
        .set_read_timeout(Some(Duration::from_millis(50)))
        .map_err(BackendError::Io)?;
    let mut buf = [0u8; 2048];
    let mut last_count: Option<u32> = None;
    let mut reply = state_json(world);
    let mut peer: Option<SocketAddr> = None;
    let mut last_heard = Instant::now();
    loop {
        if stop.load(Ordering::Relaxed) {
            return Ok(PeerEnd::Stopped);
        }
        if let Some(end) = world.end_condition() {
            return Ok(PeerEnd::World(end));
        }
        let (n, from) = match socket.recv_from(&mut buf) {
            Ok(got) => got,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                let waited = last_heard.elapsed();
                if peer.is_some() && waited >= peer_timeout {
                    return Ok(PeerEnd::World((
                        Outcome::Aborted,
                        format!(
                            "ArduPilot sent no servo packet for {:.1} s (lockstep: the world waited at t={:.3} s)",
                            waited.as_secs_f64(),
                            world.time_s()
                        ),
                    )));
                }
                continue;
            }
            // A previous answer bounced (ICMP port unreachable): the peer went away.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => continue,
            Err(e) => return Err(BackendError::Io(e)),
        };
        if peer.is_some() {
            let waited = last_heard.elapsed().as_secs_f64();
            world.stats.max_wait_s = world.stats.max_wait_s.max(waited);
        }
        last_heard = Instant::now();
        world.stats.packets_received += 1;
        let pkt = match parse_servo_packet(&buf[..n]) {
            Ok(p) => p,
            Err(e) => {
                world.warn(
                    Warning::Ignored,
                    format!("ignored a datagram from {from}: {e}"),
                );
                continue;
            }
        };
        if peer != Some(from) {
            world.event(format!(
                "ArduPilot connected from {from} ({} channels, frame_rate {} Hz)",
                pkt.pwm.len(),
                pkt.frame_rate
            ));
            world.stats.peer = Some(from.to_string());
            peer = Some(from);
        }
        match last_count {
            Some(c) if pkt.frame_count == c => {
                world.stats.repeated_frames += 1;
                world.warn(
                    Warning::Repeat,
                    format!("ArduPilot repeated frame {c}: answered again, not stepped"),
                );
                send(socket, &reply, from)?;
                continue;
            }
            Some(c) if pkt.frame_count < c => {
                world.stats.resets += 1;
                world.warn(
                    Warning::Reset,
                    format!(
                        "ArduPilot's frame count went back from {c} to {} (SITL restarted); the world carries on",
                        pkt.frame_count
                    ),
                );
            }
            Some(c) if pkt.frame_count > c + 1 => {
                let missed = u64::from(pkt.frame_count - c - 1);
                world.stats.skipped_frames += missed;
                world.warn(
                    Warning::Gap,
                    format!(
                        "ArduPilot frames {}..{} never arrived ({missed} lost); stepped once",
                        c + 1,
                        pkt.frame_count - 1
                    ),
                );
            }
            _ => {}
        }
        last_count = Some(pkt.frame_count);
        let motors = motors_of(world, &pkt);
        let armed = motors.iter().any(|&m| m > 0.0);
        world.advance(motors, armed, steps_per_frame(pkt.frame_rate));
        reply = state_json(world);
        send(socket, &reply, from)?;
    }
}

fn send(socket: &UdpSocket, reply: &str, to: SocketAddr) -> Result<(), BackendError> {
    match socket.send_to(reply.as_bytes(), to) {
        Ok(_) => Ok(()),
        // The peer's port is gone for now; the lockstep wait notices if it stays gone.
        Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => Ok(()),
        Err(e) => Err(BackendError::Io(e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn packet(magic: u16, rate: u16, count: u32, pwm: &[u16]) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(&magic.to_le_bytes());
        b.extend_from_slice(&rate.to_le_bytes());
        b.extend_from_slice(&count.to_le_bytes());
        for p in pwm {
            b.extend_from_slice(&p.to_le_bytes());
        }
        b
    }

    #[test]
    fn both_packet_forms_decode() {
        let p16 = parse_servo_packet(&packet(MAGIC_16, 1200, 7, &[1500; 16])).unwrap();
        assert_eq!(
            (p16.frame_rate, p16.frame_count, p16.pwm.len()),
            (1200, 7, 16)
        );
        let p32 = parse_servo_packet(&packet(MAGIC_32, 400, 9, &[1100; 32])).unwrap();
        assert_eq!(
            (p32.frame_rate, p32.frame_count, p32.pwm.len()),
            (400, 9, 32)
        );
        assert_eq!(
            parse_servo_packet(&packet(MAGIC_32, 400, 9, &[1100; 16])),
            Err(PacketError::Mismatch {
                magic: MAGIC_32,
                len: 40
            })
        );
        assert_eq!(
            parse_servo_packet(&packet(1234, 400, 9, &[1100; 16])),
            Err(PacketError::Magic(1234))
        );
        assert_eq!(
            parse_servo_packet(&packet(MAGIC_16, 0, 9, &[1100; 16])),
            Err(PacketError::ZeroRate)
        );
    }

    #[test]
    fn pwm_and_rate_mapping() {
        assert_eq!(pwm_to_throttle(1000), 0.0);
        assert_eq!(pwm_to_throttle(1500), 0.5);
        assert_eq!(pwm_to_throttle(2200), 1.0);
        assert_eq!(pwm_to_throttle(0), 0.0);
        assert_eq!(steps_per_frame(1200), 1);
        assert_eq!(steps_per_frame(400), 3);
        assert_eq!(steps_per_frame(5000), 1);
        assert_eq!(steps_per_frame(1), 1200);
    }

    proptest! {
        #[test]
        fn any_datagram_decodes_or_is_refused(bytes in proptest::collection::vec(any::<u8>(), 0..100)) {
            if let Ok(p) = parse_servo_packet(&bytes) {
                prop_assert!(p.pwm.len() == 16 || p.pwm.len() == 32);
                prop_assert!(p.frame_rate > 0);
            }
        }
    }
}
