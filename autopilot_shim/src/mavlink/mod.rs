//! MAVLink interface (ardupilotmega dialect): the autopilot's command surface.
//!
//! [`handle`] routes one incoming message to its handler module and returns the direct
//! replies; unsolicited messages (HEARTBEAT, STATUSTEXT) are queued by the autopilot and
//! drained with [`crate::Autopilot::take_outgoing`].
//!
//! Layout, one job per module — new ones slot in beside these:
//! * [`commands`]: COMMAND_LONG (ARM_DISARM, NAV_TAKEOFF, NAV_LAND, DO_SET_MODE), SET_MODE,
//!   SET_POSITION_TARGET_LOCAL_NED.
//! * [`params_protocol`]: PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET → PARAM_VALUE.
//! * [`heartbeat`]: the 1 Hz HEARTBEAT.
//! * [`frames`]: NED/FRD ↔ ENU/FLU, the only place MAVLink's frames meet the internal ones.
//!
//! Telemetry streams (SYS_STATUS, ATTITUDE, GLOBAL_POSITION_INT, …) read the
//! [`crate::Status`] snapshot (`Autopilot::status()`), which carries everything they need in
//! internal units; a `streams` module converts it with [`frames`]. A handler for a new
//! message type is one more arm in [`handle`].

pub mod commands;
pub mod frames;
pub mod heartbeat;
pub mod params_protocol;
pub mod rc_override;
pub mod streams;

use ::mavlink::dialects::ardupilotmega::{MavMessage, MavSeverity, STATUSTEXT_DATA};
use ::mavlink::Message;

use crate::params::P;
use crate::Autopilot;

/// Component id of the autopilot.
pub const COMPONENT_ID: u8 = 1;

/// STATUSTEXT severities used here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// MAV_SEVERITY_CRITICAL: refusals of arming, failsafes.
    Critical,
    /// MAV_SEVERITY_WARNING: refused commands.
    Warning,
    /// MAV_SEVERITY_INFO: mode changes, arming, disarming.
    Info,
}

/// A STATUSTEXT (text cut to 50 bytes).
pub fn statustext(severity: Severity, text: &str) -> MavMessage {
    let severity = match severity {
        Severity::Critical => MavSeverity::MAV_SEVERITY_CRITICAL,
        Severity::Warning => MavSeverity::MAV_SEVERITY_WARNING,
        Severity::Info => MavSeverity::MAV_SEVERITY_INFO,
    };
    let mut cut = text;
    while cut.len() > 50 {
        let mut end = 50;
        while !cut.is_char_boundary(end) {
            end -= 1;
        }
        cut = &cut[..end];
    }
    MavMessage::STATUSTEXT(STATUSTEXT_DATA {
        severity,
        text: cut.into(),
        ..Default::default()
    })
}

/// The text of a STATUSTEXT message, `None` for any other message.
pub fn statustext_of(msg: &MavMessage) -> Option<String> {
    match msg {
        MavMessage::STATUSTEXT(s) => s.text.to_str().ok().map(str::to_string),
        _ => None,
    }
}

/// Whether a message addressed to (`system`, `component`) is for us: system 0 (broadcast)
/// or ours, component 0 (broadcast, as pymavlink sends) or 1.
pub fn addressed_to_us(ap: &Autopilot, system: u8, component: u8) -> bool {
    let me = ap.params().v(P::SYSID_THISMAV) as u8;
    (system == 0 || system == me) && (component == 0 || component == COMPONENT_ID)
}

/// Handle one message; returns direct replies. Messages for other systems are ignored.
#[allow(deprecated)] // SET_MODE
pub fn handle(
    ap: &mut Autopilot,
    _header: &::mavlink::MavHeader,
    msg: &MavMessage,
) -> Vec<MavMessage> {
    let me = ap.params().v(P::SYSID_THISMAV) as u8;
    if let Some(sys) = msg.target_system_id() {
        let comp = msg.target_component_id().unwrap_or(0);
        if !(sys == 0 || sys == me) || !(comp == 0 || comp == COMPONENT_ID) {
            return Vec::new();
        }
    }
    match msg {
        MavMessage::COMMAND_LONG(c) => vec![commands::command_long(ap, c)],
        MavMessage::SET_MODE(m) => vec![commands::set_mode_message(ap, m)],
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(t) => commands::set_position_target(ap, t),
        MavMessage::PARAM_REQUEST_LIST(_) => params_protocol::request_list(ap),
        MavMessage::PARAM_REQUEST_READ(r) => params_protocol::request_read(ap, r),
        MavMessage::PARAM_SET(s) => params_protocol::set(ap, s),
        _ => Vec::new(),
    }
}
