//! The vehicle's MAVLink endpoint: everything a ground station talks to.
//!
//! [`VehicleEndpoint`] keeps what the autopilot itself does not: the telemetry stream rates
//! ([`crate::mavlink::streams`]), the RC override ([`crate::mavlink::rc_override`]) and the
//! geodetic origin. It routes incoming messages:
//!
//! * REQUEST_DATA_STREAM, MAV_CMD_SET_MESSAGE_INTERVAL (511), MAV_CMD_GET_MESSAGE_INTERVAL
//!   (510), MAV_CMD_REQUEST_MESSAGE (512), MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES (520) and
//!   RC_CHANNELS_OVERRIDE are handled here;
//! * the mission protocol ([`crate::mission::protocol`]), TIMESYNC, MAVFTP (answered at once
//!   with a NAK: no files), MAV_CMD_GET_HOME_POSITION, and what needs the geodetic origin:
//!   MAV_CMD_DO_REPOSITION (COMMAND_INT) and SET_POSITION_TARGET_GLOBAL_INT, turned into the
//!   local targets the autopilot flies;
//! * COMMAND_INT is carried as the equivalent COMMAND_LONG (x, y, z → param5–7);
//! * everything else goes to [`Autopilot::handle_message`].
//!
//! Each control tick, [`VehicleEndpoint::tick`] collects what the vehicle sends on its own:
//! the autopilot's queue (HEARTBEAT, STATUSTEXT) and the streams that are due.
//!
//! The endpoint does not own the autopilot — the simulation loop does and lends it for each
//! call — so one endpoint serves one autopilot for its whole life.
//!
//! ```
//! use autopilot_shim::{Autopilot, params::Params, hal::SensorInput};
//! use autopilot_shim::endpoint::VehicleEndpoint;
//! use autopilot_shim::mavlink::streams::GeoOrigin;
//! let mut ap = Autopilot::new(Params::defaults()).unwrap();
//! let mut ep = VehicleEndpoint::new(GeoOrigin::default());
//! ap.update(&SensorInput::at_rest(0, 12.4));
//! let out = ep.tick(&mut ap, 0);
//! assert!(out.iter().any(|m| matches!(m, mavlink::dialects::ardupilotmega::MavMessage::HEARTBEAT(_))));
//! assert!(out.iter().any(|m| matches!(m, mavlink::dialects::ardupilotmega::MavMessage::SYS_STATUS(_))));
//! ```

use ::mavlink::dialects::ardupilotmega::{
    MavCmd, MavFrame, MavMessage, MavProtocolCapability, MavResult, PositionTargetTypemask,
    AUTOPILOT_VERSION_DATA, COMMAND_ACK_DATA, COMMAND_INT_DATA, COMMAND_LONG_DATA,
    FILE_TRANSFER_PROTOCOL_DATA, HEARTBEAT_DATA, MESSAGE_INTERVAL_DATA,
    SET_POSITION_TARGET_GLOBAL_INT_DATA, SET_POSITION_TARGET_LOCAL_NED_DATA, TIMESYNC_DATA,
};
use ::mavlink::{MavHeader, MessageData};
use glam::DVec3;

use crate::mavlink::frames::enu_to_ned;
use crate::mavlink::rc_override::RcOverride;
use crate::mavlink::streams::{home_position, GeoOrigin, Stream, Streams};
use crate::mavlink::{addressed_to_us, heartbeat, Severity};
use crate::mission::protocol::MissionProtocol;
use crate::modes::Mode;
use crate::Autopilot;

/// The firmware version reported in AUTOPILOT_VERSION: ArduCopter 4.5.0, official release
/// (major << 24 | minor << 16 | patch << 8 | FIRMWARE_VERSION_TYPE_OFFICIAL).
pub const FLIGHT_SW_VERSION: u32 = (4 << 24) | (5 << 16) | 255;

/// HEARTBEAT interval, µs (sent by the autopilot itself, fixed).
pub const HEARTBEAT_INTERVAL_US: u64 = 1_000_000;

/// Endpoint state for one autopilot: stream rates, RC override, geodetic origin.
#[derive(Debug, Clone)]
pub struct VehicleEndpoint {
    /// One schedule per link (ArduPilot's SRn_ rates per serial port).
    streams: Vec<Streams>,
    /// The link the message being handled came in on.
    link: usize,
    rc: RcOverride,
    origin: GeoOrigin,
    missions: MissionProtocol,
}

fn ack(command: MavCmd, result: MavResult) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command,
        result,
        ..Default::default()
    })
}

/// COMMAND_INT as the COMMAND_LONG a handler understands: x and y (integers, degE7 or
/// local ×1e4 depending on the frame) become param5/param6 unscaled, z becomes param7.
pub fn command_int_as_long(c: &COMMAND_INT_DATA) -> COMMAND_LONG_DATA {
    COMMAND_LONG_DATA {
        param1: c.param1,
        param2: c.param2,
        param3: c.param3,
        param4: c.param4,
        param5: c.x as f32,
        param6: c.y as f32,
        param7: c.z,
        command: c.command,
        target_system: c.target_system,
        target_component: c.target_component,
        confirmation: 0,
    }
}

/// A MAVLink message id from a float command parameter: finite, integral, in u32 range.
fn message_id_param(p: f32) -> Option<u32> {
    (p.is_finite() && p >= 0.0 && p.fract() == 0.0 && p <= u32::MAX as f32).then_some(p as u32)
}

impl VehicleEndpoint {
    /// An endpoint with default stream rates whose world origin is at `origin`.
    pub fn new(origin: GeoOrigin) -> VehicleEndpoint {
        VehicleEndpoint::with_links(origin, 1)
    }

    /// An endpoint serving `links` links (at least one), each with its own stream rates
    /// (ArduPilot's `SRn_*`): a REQUEST_DATA_STREAM or SET_MESSAGE_INTERVAL changes the rates
    /// of the link it came in on only. Use [`VehicleEndpoint::handle_from`] and
    /// [`VehicleEndpoint::tick_links`].
    pub fn with_links(origin: GeoOrigin, links: usize) -> VehicleEndpoint {
        VehicleEndpoint {
            streams: vec![Streams::new(); links.max(1)],
            link: 0,
            rc: RcOverride::new(),
            origin,
            missions: MissionProtocol::new(),
        }
    }

    /// The stream schedule of the first link.
    pub fn streams(&self) -> &Streams {
        &self.streams[0]
    }

    /// The stream schedule of link `index`.
    pub fn link_streams(&self, index: usize) -> Option<&Streams> {
        self.streams.get(index)
    }

    fn current_streams(&mut self) -> &mut Streams {
        let i = self.link.min(self.streams.len() - 1);
        &mut self.streams[i]
    }

    /// As [`VehicleEndpoint::handle`], for a message that came in on link `link`.
    pub fn handle_from(
        &mut self,
        link: usize,
        ap: &mut Autopilot,
        header: &MavHeader,
        msg: &MavMessage,
    ) -> Vec<MavMessage> {
        self.link = link;
        let out = self.handle(ap, header, msg);
        self.link = 0;
        out
    }

    /// The RC override state.
    pub fn rc_override(&self) -> &RcOverride {
        &self.rc
    }

    /// The geodetic origin of the world frame.
    pub fn origin(&self) -> &GeoOrigin {
        &self.origin
    }

    /// Handles one incoming message from `header`; returns the direct replies.
    #[allow(deprecated)] // REQUEST_DATA_STREAM: still what QGroundControl and MAVProxy send
    pub fn handle(
        &mut self,
        ap: &mut Autopilot,
        header: &MavHeader,
        msg: &MavMessage,
    ) -> Vec<MavMessage> {
        if let Some(replies) = self.missions.handle(ap, header, msg, &self.origin) {
            return replies;
        }
        match msg {
            MavMessage::TIMESYNC(t) => {
                // a request (tc1 = 0) is answered with our time in ns; answers are ignored
                if t.tc1 == 0 {
                    vec![MavMessage::TIMESYNC(TIMESYNC_DATA {
                        tc1: (ap.time_us() as i64).saturating_mul(1000),
                        ts1: t.ts1,
                        target_system: header.system_id as u8,
                        target_component: header.component_id,
                    })]
                } else {
                    Vec::new()
                }
            }
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => {
                if addressed_to_us(ap, f.target_system, f.target_component) {
                    vec![ftp_nak(header, f)]
                } else {
                    Vec::new()
                }
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) => {
                if addressed_to_us(ap, t.target_system, t.target_component) {
                    self.global_target(ap, header, t)
                } else {
                    Vec::new()
                }
            }
            MavMessage::COMMAND_INT(c) if c.command == MavCmd::MAV_CMD_DO_REPOSITION => {
                if addressed_to_us(ap, c.target_system, c.target_component) {
                    vec![ack(c.command, self.reposition(ap, c))]
                } else {
                    Vec::new()
                }
            }
            MavMessage::REQUEST_DATA_STREAM(r) => {
                if addressed_to_us(ap, r.target_system, r.target_component) {
                    self.current_streams().request_data_stream(
                        r.req_stream_id,
                        r.req_message_rate,
                        r.start_stop != 0,
                    );
                }
                Vec::new()
            }
            MavMessage::RC_CHANNELS_OVERRIDE(r) => {
                if addressed_to_us(ap, r.target_system, r.target_component) {
                    let input = self.rc.apply(r, ap.time_us());
                    ap.set_pilot_input(input);
                }
                Vec::new()
            }
            MavMessage::COMMAND_LONG(c) => self.command(ap, header, c),
            MavMessage::COMMAND_INT(c) => self.command(ap, header, &command_int_as_long(c)),
            other => ap.handle_message(header, other),
        }
    }

    #[allow(deprecated)] // GET_MESSAGE_INTERVAL, REQUEST_AUTOPILOT_CAPABILITIES: still sent by GCSs
    fn command(
        &mut self,
        ap: &mut Autopilot,
        header: &MavHeader,
        c: &COMMAND_LONG_DATA,
    ) -> Vec<MavMessage> {
        if !addressed_to_us(ap, c.target_system, c.target_component) {
            return Vec::new();
        }
        match c.command {
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => vec![self.set_message_interval(ap, c)],
            MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL => self.get_message_interval(ap, c),
            MavCmd::MAV_CMD_REQUEST_MESSAGE => self.request_message(ap, c),
            MavCmd::MAV_CMD_GET_HOME_POSITION => match home_position(&ap.status(), &self.origin) {
                Some(h) => vec![ack(c.command, MavResult::MAV_RESULT_ACCEPTED), h],
                None => vec![ack(c.command, MavResult::MAV_RESULT_FAILED)],
            },
            MavCmd::MAV_CMD_DO_REPOSITION => {
                // lat/lon need integer precision: COMMAND_INT only, as ArduPilot
                vec![ack(c.command, MavResult::MAV_RESULT_UNSUPPORTED)]
            }
            MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => vec![
                ack(c.command, MavResult::MAV_RESULT_ACCEPTED),
                autopilot_version(),
            ],
            _ => ap.handle_message(header, &MavMessage::COMMAND_LONG(c.clone())),
        }
    }

    /// The world z of an altitude `alt` given in `frame` (GLOBAL: AMSL, RELATIVE: above
    /// home); `None` for frames without a defined height here (terrain).
    #[allow(deprecated)] // the _INT frames: what GCSs send
    fn world_z(&self, ap: &Autopilot, frame: MavFrame, alt: f64) -> Option<f64> {
        use MavFrame::*;
        match frame {
            MAV_FRAME_GLOBAL | MAV_FRAME_GLOBAL_INT => Some(alt - self.origin.alt_m),
            MAV_FRAME_GLOBAL_RELATIVE_ALT | MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => {
                Some(ap.home().map_or(0.0, |h| h.z) + alt)
            }
            _ => None,
        }
    }

    /// SET_POSITION_TARGET_GLOBAL_INT: the same target in LOCAL_NED, handled as
    /// SET_POSITION_TARGET_LOCAL_NED (GUIDED, no ACK, STATUSTEXT on trouble).
    fn global_target(
        &mut self,
        ap: &mut Autopilot,
        header: &MavHeader,
        t: &SET_POSITION_TARGET_GLOBAL_INT_DATA,
    ) -> Vec<MavMessage> {
        let pos_ignored = t.type_mask.intersects(
            PositionTargetTypemask::POSITION_TARGET_TYPEMASK_X_IGNORE
                | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_Y_IGNORE
                | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_Z_IGNORE,
        );
        let mut local = DVec3::ZERO;
        if !pos_ignored {
            let Some(z) = self
                .world_z(ap, t.coordinate_frame, f64::from(t.alt))
                .filter(|z| z.is_finite())
            else {
                ap.say(
                    Severity::Warning,
                    &format!(
                        "Guided: frame {:?} or altitude not supported",
                        t.coordinate_frame
                    ),
                );
                return Vec::new();
            };
            let xy = self
                .origin
                .enu_of(f64::from(t.lat_int) * 1e-7, f64::from(t.lon_int) * 1e-7);
            local = enu_to_ned(DVec3::new(xy.x, xy.y, z));
        }
        let m = MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            time_boot_ms: t.time_boot_ms,
            x: local.x as f32,
            y: local.y as f32,
            z: local.z as f32,
            vx: t.vx,
            vy: t.vy,
            vz: t.vz,
            afx: t.afx,
            afy: t.afy,
            afz: t.afz,
            yaw: t.yaw,
            yaw_rate: t.yaw_rate,
            type_mask: t.type_mask,
            target_system: t.target_system,
            target_component: t.target_component,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
        });
        ap.handle_message(header, &m)
    }

    /// MAV_CMD_DO_REPOSITION (COMMAND_INT): fly to x/y (degE7; 0, 0 = stay) at z in the
    /// command's frame, in GUIDED — switching to it when param2 bit 0 asks
    /// (MAV_DO_REPOSITION_FLAGS_CHANGE_MODE), else FAILED outside GUIDED; param1 speed
    /// (m/s, −1 = unchanged), param4 yaw (deg, NaN = unchanged).
    fn reposition(&mut self, ap: &mut Autopilot, c: &COMMAND_INT_DATA) -> MavResult {
        if !c.z.is_finite() || !c.param1.is_finite() || !c.param2.is_finite() {
            ap.say(Severity::Warning, "Reposition: bad parameters");
            return MavResult::MAV_RESULT_DENIED;
        }
        let Some(z) = self.world_z(ap, c.frame, f64::from(c.z)) else {
            return MavResult::MAV_RESULT_UNSUPPORTED;
        };
        if ap.mode() != Mode::Guided {
            if (c.param2 as u32) & 1 == 0 {
                ap.say(Severity::Warning, "Reposition: not in GUIDED");
                return MavResult::MAV_RESULT_FAILED;
            }
            if ap.set_mode(Mode::Guided).is_err() {
                return MavResult::MAV_RESULT_FAILED;
            }
        }
        let here = ap.estimate().position;
        let xy = if c.x == 0 && c.y == 0 {
            here.truncate()
        } else {
            self.origin
                .enu_of(f64::from(c.x) * 1e-7, f64::from(c.y) * 1e-7)
        };
        let yaw = c.param4.is_finite().then(|| {
            crate::modes::YawDemand::Heading(crate::mavlink::frames::yaw_ned_to_enu(
                f64::from(c.param4).to_radians(),
            ))
        });
        if let Err(why) = ap.set_guided_target(
            crate::modes::GuidedTarget::Position(DVec3::new(xy.x, xy.y, z)),
            yaw,
        ) {
            ap.say(Severity::Warning, &format!("Reposition: {why}"));
            return MavResult::MAV_RESULT_FAILED;
        }
        if c.param1 > 0.0 {
            let _ = ap.change_speed(f64::from(c.param1));
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// MAV_CMD_SET_MESSAGE_INTERVAL: param1 message id, param2 interval µs (−1 stop,
    /// 0 default). DENIED (with a STATUSTEXT) for malformed parameters, FAILED for a
    /// message this vehicle does not stream.
    fn set_message_interval(&mut self, ap: &mut Autopilot, c: &COMMAND_LONG_DATA) -> MavMessage {
        let deny = |ap: &mut Autopilot, why: &str| {
            ap.say(Severity::Warning, why);
            ack(c.command, MavResult::MAV_RESULT_DENIED)
        };
        let Some(id) = message_id_param(c.param1) else {
            return deny(ap, "SET_MESSAGE_INTERVAL: bad message id");
        };
        let interval = c.param2;
        if !interval.is_finite() || (interval < 0.0 && interval != -1.0) {
            return deny(ap, "SET_MESSAGE_INTERVAL: bad interval");
        }
        let Some(stream) = Stream::from_message_id(id) else {
            return ack(c.command, MavResult::MAV_RESULT_FAILED);
        };
        let setting = if interval == -1.0 {
            None
        } else if interval == 0.0 {
            Some(stream.default_interval_us())
        } else {
            Some(interval.round() as u64)
        };
        self.current_streams().set_interval_us(stream, setting);
        ack(c.command, MavResult::MAV_RESULT_ACCEPTED)
    }

    /// MAV_CMD_GET_MESSAGE_INTERVAL: ACK, then MESSAGE_INTERVAL (−1 stopped, 0 unavailable).
    fn get_message_interval(
        &mut self,
        ap: &mut Autopilot,
        c: &COMMAND_LONG_DATA,
    ) -> Vec<MavMessage> {
        let Some(id) = message_id_param(c.param1).filter(|id| *id <= u32::from(u16::MAX)) else {
            ap.say(Severity::Warning, "GET_MESSAGE_INTERVAL: bad message id");
            return vec![ack(c.command, MavResult::MAV_RESULT_DENIED)];
        };
        let interval_us = if id == HEARTBEAT_DATA::ID {
            HEARTBEAT_INTERVAL_US as i32
        } else {
            match Stream::from_message_id(id) {
                Some(s) => self
                    .current_streams()
                    .interval_us(s)
                    .map_or(-1, |i| i.min(i32::MAX as u64) as i32),
                None => 0,
            }
        };
        vec![
            ack(c.command, MavResult::MAV_RESULT_ACCEPTED),
            MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
                interval_us,
                message_id: id as u16,
            }),
        ]
    }

    /// MAV_CMD_REQUEST_MESSAGE: ACK, then the message once. Streams, HEARTBEAT and
    /// AUTOPILOT_VERSION can be requested; anything else (or HOME_POSITION before home is
    /// set) is FAILED.
    fn request_message(&self, ap: &mut Autopilot, c: &COMMAND_LONG_DATA) -> Vec<MavMessage> {
        let Some(id) = message_id_param(c.param1) else {
            ap.say(Severity::Warning, "REQUEST_MESSAGE: bad message id");
            return vec![ack(c.command, MavResult::MAV_RESULT_DENIED)];
        };
        let reply = if id == HEARTBEAT_DATA::ID {
            let s = ap.status();
            Some(heartbeat::heartbeat(
                s.mode,
                s.armed,
                !s.failsafes.is_empty(),
            ))
        } else if id == AUTOPILOT_VERSION_DATA::ID {
            Some(autopilot_version())
        } else {
            Stream::from_message_id(id).and_then(|st| st.build(&ap.status(), &self.origin))
        };
        match reply {
            Some(m) => vec![ack(c.command, MavResult::MAV_RESULT_ACCEPTED), m],
            None => vec![ack(c.command, MavResult::MAV_RESULT_FAILED)],
        }
    }

    /// The stream messages of the first link due at `time_us` (µs, autopilot time). Costs
    /// one comparison on ticks where nothing is due; the status snapshot is taken only when
    /// something is.
    pub fn poll(&mut self, autopilot: &Autopilot, time_us: u64) -> Vec<MavMessage> {
        self.poll_links(autopilot, time_us)
            .into_iter()
            .next()
            .unwrap_or_default()
    }

    /// The stream messages due at `time_us` on each link, in link order.
    pub fn poll_links(&mut self, autopilot: &Autopilot, time_us: u64) -> Vec<Vec<MavMessage>> {
        if !self.streams.iter().any(|s| s.any_due(time_us)) {
            return vec![Vec::new(); self.streams.len()];
        }
        let status = autopilot.status();
        self.streams
            .iter_mut()
            .map(|s| s.poll(&status, &self.origin, time_us))
            .collect()
    }

    /// One control tick: lapse a stale RC override, then return everything the vehicle
    /// sends unprompted — the autopilot's queue (HEARTBEAT, STATUSTEXT) followed by the
    /// streams due at `time_us`.
    /// With several links, [`VehicleEndpoint::tick_links`] keeps their streams apart; this
    /// sends the first link's.
    pub fn tick(&mut self, autopilot: &mut Autopilot, time_us: u64) -> Vec<MavMessage> {
        let (mut out, streams) = self.tick_links(autopilot, time_us);
        out.extend(streams.into_iter().next().unwrap_or_default());
        out
    }

    /// One control tick with several links: what every link gets (the autopilot's queue,
    /// mission-protocol resends) and, per link, its streams due at `time_us`.
    pub fn tick_links(
        &mut self,
        autopilot: &mut Autopilot,
        time_us: u64,
    ) -> (Vec<MavMessage>, Vec<Vec<MavMessage>>) {
        if let Some(input) = self.rc.expire(time_us) {
            autopilot.set_pilot_input(input);
            autopilot.say(Severity::Info, "RC override timed out");
        }
        let mut out = autopilot.take_outgoing();
        out.extend(self.missions.tick(time_us));
        (out, self.poll_links(autopilot, time_us))
    }
}

/// MAVFTP's NAK for any request: opcode 129 (NAK), size 1, error 10 (FileNotFound) — no
/// files here (no `@PARAM/param.pck`), so MAVProxy and QGroundControl fall back to the
/// parameter protocol at once instead of waiting for their FTP timeout.
fn ftp_nak(header: &MavHeader, f: &FILE_TRANSFER_PROTOCOL_DATA) -> MavMessage {
    const NAK: u8 = 129;
    const FILE_NOT_FOUND: u8 = 10;
    let mut payload = [0u8; 251];
    // seq_number (u16) = request's + 1, session, opcode, size, req_opcode, burst, pad, offset
    let seq = u16::from_le_bytes([f.payload[0], f.payload[1]]).wrapping_add(1);
    payload[0..2].copy_from_slice(&seq.to_le_bytes());
    payload[2] = f.payload[2];
    payload[3] = NAK;
    payload[4] = 1;
    payload[5] = f.payload[3];
    payload[12] = FILE_NOT_FOUND;
    MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: header.system_id as u8,
        target_component: header.component_id,
        payload,
    })
}

/// AUTOPILOT_VERSION: ArduCopter 4.5.0 with what is implemented: MAVLink 2, float
/// parameters, COMMAND_INT, the mission protocol (float and int items),
/// SET_POSITION_TARGET_LOCAL_NED and _GLOBAL_INT. Not advertised: FTP (answered with a
/// NAK), fences and rally points (answered as empty lists), terrain.
#[allow(deprecated)] // PARAM_FLOAT, MISSION_FLOAT: ArduPilot still advertises them
pub fn autopilot_version() -> MavMessage {
    MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
        capabilities: MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MAVLINK2
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_INT
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT,
        flight_sw_version: FLIGHT_SW_VERSION,
        ..Default::default()
    })
}

/// COMMAND_LONG's and COMMAND_INT's message ids.
const COMMAND_LONG_ID: u32 = 76;
const COMMAND_INT_ID: u32 = 75;
/// Offsets in both commands' payloads (fields sorted by size, MAVLink wire order).
const COMMAND_ID_OFFSET: usize = 28;
const TARGET_SYSTEM_OFFSET: usize = 30;
const TARGET_COMPONENT_OFFSET: usize = 31;

/// The command id and target of a COMMAND_LONG or COMMAND_INT payload whose command this
/// dialect does not know (MAVLink 2 trims trailing zeros: missing bytes are zero).
pub fn undecodable_command(message_id: u32, payload: &[u8]) -> Option<(u16, u8, u8)> {
    if message_id != COMMAND_LONG_ID && message_id != COMMAND_INT_ID {
        return None;
    }
    let at = |i: usize| payload.get(i).copied().unwrap_or(0);
    let command = u16::from_le_bytes([at(COMMAND_ID_OFFSET), at(COMMAND_ID_OFFSET + 1)]);
    Some((
        command,
        at(TARGET_SYSTEM_OFFSET),
        at(TARGET_COMPONENT_OFFSET),
    ))
}

/// The encoded MAVLink 2 COMMAND_ACK (UNSUPPORTED) for a command id the dialect has no
/// name for — the typed COMMAND_ACK cannot carry it, so the frame is patched: the command
/// field is rewritten and the CRC recomputed. `None` when the frame is not such a command
/// or not addressed to this vehicle.
pub fn unsupported_command_ack(
    ap: &Autopilot,
    message_id: u32,
    payload: &[u8],
    sequence: u8,
) -> Option<Vec<u8>> {
    use ::mavlink::Message;
    let (command, sys, comp) = undecodable_command(message_id, payload)?;
    if !addressed_to_us(ap, sys, comp) {
        return None;
    }
    let me = MavHeader {
        system_id: ap.params().v(crate::params::P::SYSID_THISMAV) as u32,
        component_id: crate::mavlink::COMPONENT_ID,
        sequence,
    };
    let placeholder = ack(
        MavCmd::MAV_CMD_NAV_WAYPOINT,
        MavResult::MAV_RESULT_UNSUPPORTED,
    );
    let mut bytes = Vec::with_capacity(16);
    ::mavlink::write_versioned_msg(&mut bytes, ::mavlink::MavlinkVersion::V2, me, &placeholder)
        .ok()?;
    // STX, len, incompat, compat, seq, sysid, compid, msgid[3] = 10 header bytes
    let len = usize::from(*bytes.get(1)?);
    if len < 3 || bytes.len() < 10 + len + 2 {
        return None;
    }
    bytes[10..12].copy_from_slice(&command.to_le_bytes());
    let crc = ::mavlink::calculate_crc(
        &bytes[1..10 + len],
        MavMessage::extra_crc(COMMAND_ACK_DATA::ID),
    );
    bytes[10 + len..12 + len].copy_from_slice(&crc.to_le_bytes());
    Some(bytes)
}
