//! Minimal scripted firmware peers, for measuring the lockstep interfaces without the
//! firmware (`landsim bench`): one plays ArduPilot's servo packets over UDP, one PX4's
//! HIL_ACTUATOR_CONTROLS over TCP, each waiting for the world's answer before the next
//! frame, as the firmware does. The world is the scenario's, started 50 m up so that it
//! flies (falls, motors idle) rather than rests on its gear.

use super::{ardupilot_json, serve_firmware, BackendError, Firmware, FirmwareOptions};
use crate::format::Scenario;
use autopilot_shim::mavlink::streams::GeoOrigin;
use autopilot_shim::transport::{Incoming, StreamDecoder};
use mavlink::dialects::ardupilotmega::{self as mav, MavMessage};
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How long a scripted peer waits for an answer before it gives up.
const ANSWER_TIMEOUT: Duration = Duration::from_secs(5);

/// Which interface to measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// ArduPilot's JSON backend.
    ArduPilotJson,
    /// PX4's simulator MAVLink API.
    Px4,
}

/// Lockstep frames per second over `frames` frames of `interface` against a scripted peer
/// on the loopback interface (the first frame, the handshake, is not timed).
pub fn lockstep_frames_per_s(
    scenario: &Scenario,
    interface: Interface,
    frames: u32,
) -> Result<f64, BackendError> {
    let mut scenario = scenario.clone();
    scenario.file.vehicle.start_position_m[2] = 50.0;
    let any = SocketAddr::from(([127, 0, 0, 1], 0));
    let options = FirmwareOptions {
        firmware: match interface {
            Interface::ArduPilotJson => Firmware::ArduPilotJson(any),
            Interface::Px4 => Firmware::Px4(any),
        },
        duration_s: None,
        seed: None,
        origin: GeoOrigin::default(),
        peer_timeout: ANSWER_TIMEOUT,
        companion_mavlink: None,
    };
    let stop = AtomicBool::new(false);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::scope(|scope| {
        let server = scope.spawn(|| {
            serve_firmware(&scenario, &options, &stop, |a| {
                let _ = tx.send(a);
            })
        });
        let rate = match rx.recv_timeout(ANSWER_TIMEOUT) {
            Ok(addr) => match interface {
                Interface::ArduPilotJson => ardupilot_peer(addr, frames),
                Interface::Px4 => px4_peer(addr, frames),
            }
            .map_err(BackendError::Io),
            Err(_) => Err(BackendError::Io(std::io::Error::other(
                "the world did not start listening",
            ))),
        };
        stop.store(true, Ordering::Relaxed);
        let served = server
            .join()
            .map_err(|_| BackendError::Io(std::io::Error::other("the world's thread panicked")))?;
        served?;
        rate
    })
}

fn ardupilot_peer(addr: SocketAddr, frames: u32) -> std::io::Result<f64> {
    let sock = UdpSocket::bind(("127.0.0.1", 0))?;
    sock.set_read_timeout(Some(ANSWER_TIMEOUT))?;
    let mut pkt = [0u8; ardupilot_json::PACKET_16_LEN];
    pkt[0..2].copy_from_slice(&ardupilot_json::MAGIC_16.to_le_bytes());
    pkt[2..4].copy_from_slice(&1200u16.to_le_bytes());
    for c in 0..16 {
        pkt[8 + 2 * c..10 + 2 * c].copy_from_slice(&ardupilot_json::PWM_MIN_US.to_le_bytes());
    }
    let mut buf = [0u8; 2048];
    let mut start = Instant::now();
    for count in 0..frames.max(2) {
        pkt[4..8].copy_from_slice(&count.to_le_bytes());
        sock.send_to(&pkt, addr)?;
        sock.recv_from(&mut buf)?;
        if count == 0 {
            start = Instant::now();
        }
    }
    Ok(f64::from(frames.max(2) - 1) / start.elapsed().as_secs_f64())
}

fn px4_peer(addr: SocketAddr, frames: u32) -> std::io::Result<f64> {
    let mut stream = TcpStream::connect(addr)?;
    stream.set_nodelay(true)?;
    stream.set_read_timeout(Some(ANSWER_TIMEOUT))?;
    let mut decoder = StreamDecoder::new();
    let mut buf = [0u8; 4096];
    let mut out = Vec::with_capacity(128);
    let mut sensors_waiting = 0u32;
    let mut start = Instant::now();
    for frame in 0..frames.max(2) {
        // One HIL_SENSOR in, one HIL_ACTUATOR_CONTROLS out.
        while sensors_waiting == 0 {
            let n = stream.read(&mut buf)?;
            if n == 0 {
                return Err(std::io::Error::other("the world closed the link"));
            }
            for incoming in decoder.feed(&buf[..n]) {
                if let Incoming::Message {
                    message: MavMessage::HIL_SENSOR(_),
                    ..
                } = incoming
                {
                    sensors_waiting += 1;
                }
            }
        }
        sensors_waiting -= 1;
        out.clear();
        let controls = mav::HIL_ACTUATOR_CONTROLS_DATA {
            mode: mav::MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            flags: mav::HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
            ..Default::default()
        };
        let header = mavlink::MavHeader {
            system_id: 1,
            component_id: 1,
            sequence: frame as u8,
        };
        mavlink::write_v2_msg(
            &mut out,
            header,
            &MavMessage::HIL_ACTUATOR_CONTROLS(controls),
        )
        .map_err(|e| std::io::Error::other(e.to_string()))?;
        stream.write_all(&out)?;
        if frame == 0 {
            // Before its first HIL_ACTUATOR_CONTROLS the world streams sensors on its own
            // (PX4 booting); drain them, so that from here on exactly one answer is
            // outstanding per frame, as in lockstep.
            std::thread::sleep(Duration::from_millis(50));
            stream.set_read_timeout(Some(Duration::from_millis(20)))?;
            loop {
                match stream.read(&mut buf) {
                    Ok(0) => return Err(std::io::Error::other("the world closed the link")),
                    Ok(n) => {
                        decoder.feed(&buf[..n]);
                    }
                    Err(e)
                        if matches!(
                            e.kind(),
                            std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                        ) =>
                    {
                        break
                    }
                    Err(e) => return Err(e),
                }
            }
            stream.set_read_timeout(Some(ANSWER_TIMEOUT))?;
            sensors_waiting = 1;
            start = Instant::now();
        }
    }
    Ok(f64::from(frames.max(2) - 1) / start.elapsed().as_secs_f64())
}
