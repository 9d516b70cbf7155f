//! The vehicle's MAVLink endpoint: everything a ground station talks to.
//!
//! [`VehicleEndpoint`] keeps what the autopilot itself does not: the telemetry stream rates
//! ([`crate::mavlink::streams`]), the RC override ([`crate::mavlink::rc_override`]) and the
//! geodetic origin. It routes incoming messages:
//!
//! * REQUEST_DATA_STREAM, MAV_CMD_SET_MESSAGE_INTERVAL (511), MAV_CMD_GET_MESSAGE_INTERVAL
//!   (510), MAV_CMD_REQUEST_MESSAGE (512), MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES (520) and
//!   RC_CHANNELS_OVERRIDE are handled here;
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
    MavCmd, MavMessage, MavProtocolCapability, MavResult, AUTOPILOT_VERSION_DATA, COMMAND_ACK_DATA,
    COMMAND_INT_DATA, COMMAND_LONG_DATA, HEARTBEAT_DATA, MESSAGE_INTERVAL_DATA,
};
use ::mavlink::{MavHeader, MessageData};

use crate::mavlink::rc_override::RcOverride;
use crate::mavlink::streams::{GeoOrigin, Stream, Streams};
use crate::mavlink::{addressed_to_us, heartbeat, Severity};
use crate::Autopilot;

/// The firmware version reported in AUTOPILOT_VERSION: ArduCopter 4.5.0, official release
/// (major << 24 | minor << 16 | patch << 8 | FIRMWARE_VERSION_TYPE_OFFICIAL).
pub const FLIGHT_SW_VERSION: u32 = (4 << 24) | (5 << 16) | 255;

/// HEARTBEAT interval, µs (sent by the autopilot itself, fixed).
pub const HEARTBEAT_INTERVAL_US: u64 = 1_000_000;

/// Endpoint state for one autopilot: stream rates, RC override, geodetic origin.
#[derive(Debug, Clone)]
pub struct VehicleEndpoint {
    streams: Streams,
    rc: RcOverride,
    origin: GeoOrigin,
}

fn ack(command: MavCmd, result: MavResult) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA { command, result })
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
        VehicleEndpoint {
            streams: Streams::new(),
            rc: RcOverride::new(),
            origin,
        }
    }

    /// The stream schedule.
    pub fn streams(&self) -> &Streams {
        &self.streams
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
        match msg {
            MavMessage::REQUEST_DATA_STREAM(r) => {
                if addressed_to_us(ap, r.target_system, r.target_component) {
                    self.streams.request_data_stream(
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
            MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => vec![
                ack(c.command, MavResult::MAV_RESULT_ACCEPTED),
                autopilot_version(),
            ],
            _ => ap.handle_message(header, &MavMessage::COMMAND_LONG(c.clone())),
        }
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
        self.streams.set_interval_us(stream, setting);
        ack(c.command, MavResult::MAV_RESULT_ACCEPTED)
    }

    /// MAV_CMD_GET_MESSAGE_INTERVAL: ACK, then MESSAGE_INTERVAL (−1 stopped, 0 unavailable).
    fn get_message_interval(&self, ap: &mut Autopilot, c: &COMMAND_LONG_DATA) -> Vec<MavMessage> {
        let Some(id) = message_id_param(c.param1).filter(|id| *id <= u32::from(u16::MAX)) else {
            ap.say(Severity::Warning, "GET_MESSAGE_INTERVAL: bad message id");
            return vec![ack(c.command, MavResult::MAV_RESULT_DENIED)];
        };
        let interval_us = if id == HEARTBEAT_DATA::ID {
            HEARTBEAT_INTERVAL_US as i32
        } else {
            match Stream::from_message_id(id) {
                Some(s) => self
                    .streams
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

    /// The stream messages due at `time_us` (µs, autopilot time). Costs one comparison on
    /// ticks where nothing is due; the status snapshot is taken only when something is.
    pub fn poll(&mut self, autopilot: &Autopilot, time_us: u64) -> Vec<MavMessage> {
        if !self.streams.any_due(time_us) {
            return Vec::new();
        }
        let status = autopilot.status();
        self.streams.poll(&status, &self.origin, time_us)
    }

    /// One control tick: lapse a stale RC override, then return everything the vehicle
    /// sends unprompted — the autopilot's queue (HEARTBEAT, STATUSTEXT) followed by the
    /// streams due at `time_us`.
    pub fn tick(&mut self, autopilot: &mut Autopilot, time_us: u64) -> Vec<MavMessage> {
        if let Some(input) = self.rc.expire(time_us) {
            autopilot.set_pilot_input(input);
            autopilot.say(Severity::Info, "RC override timed out");
        }
        let mut out = autopilot.take_outgoing();
        out.extend(self.poll(autopilot, time_us));
        out
    }
}

/// AUTOPILOT_VERSION: ArduCopter 4.5.0 with MAVLink 2, float parameters, COMMAND_INT and
/// SET_POSITION_TARGET_LOCAL_NED.
#[allow(deprecated)] // PARAM_FLOAT: ArduPilot still advertises it
pub fn autopilot_version() -> MavMessage {
    MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
        capabilities: MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MAVLINK2
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED,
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
