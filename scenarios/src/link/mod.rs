//! The in-process MAVLink link between the autopilot and its clients (the mission script and
//! the companion) inside a run.
//!
//! Nothing crosses it as a Rust value: every message is encoded to MAVLink 2 bytes with the
//! real codec and decoded again on the other side, so every scenario exercises the same
//! framing, CRC and field packing a UDP or serial link would, and the bytes can be logged to a
//! `.tlog` on the way.
//!
//! Both clients have one shape, [`Client`]: messages from the vehicle in, a tick of their
//! own logic, messages to the vehicle out. What they know of the vehicle is
//! [`telemetry::VehicleTelemetry`] (folded from the messages they received, nothing else);
//! their commands go through one [`tracker::CommandTracker`] each (acknowledgement, retry,
//! timeout), and flight modes are `autopilot_shim`'s [`autopilot_shim::Mode`] table.

pub mod commands;
pub mod telemetry;
pub mod tlog;
pub mod tracker;

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::{MavHeader, MavlinkVersion};

/// The system and component ids the autopilot uses (ArduCopter's defaults).
pub const VEHICLE_SYSTEM_ID: u8 = 1;
/// The autopilot's component id (MAV_COMP_ID_AUTOPILOT1).
pub const VEHICLE_COMPONENT_ID: u8 = 1;
/// The system id of the in-process ground-control/mission client (MAVProxy's habit).
pub const GCS_SYSTEM_ID: u8 = 255;
/// The component id of the mission client (MAV_COMP_ID_MISSIONPLANNER).
pub const GCS_COMPONENT_ID: u8 = 190;
/// The system id of the onboard companion computer (same system as the vehicle).
pub const COMPANION_SYSTEM_ID: u8 = 1;
/// The component id of the companion (MAV_COMP_ID_ONBOARD_COMPUTER).
pub const COMPANION_COMPONENT_ID: u8 = 191;

/// A vehicle client: something that talks to the autopilot only in MAVLink (the mission
/// script, the landing companion). The loop that carries the messages calls, every control
/// tick, [`Client::update`], then sends [`Client::take_outbox`]; every message the vehicle
/// sends goes to [`Client::on_message`].
pub trait Client {
    /// Folds one message received from the vehicle in, at simulated time `now_s`.
    fn on_message(&mut self, msg: &MavMessage, now_s: f64);
    /// Advances the client's own logic at simulated time `now_s`.
    fn update(&mut self, now_s: f64);
    /// Takes the messages the client wants sent to the vehicle, oldest first.
    fn take_outbox(&mut self) -> Vec<MavMessage>;
}

/// A failure to carry a message across the link.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The codec refused to encode the message.
    #[error("MAVLink encode failed: {0}")]
    Encode(String),
    /// The bytes did not decode back into a message.
    #[error("MAVLink decode failed: {0}")]
    Decode(String),
    /// The telemetry log could not be written.
    #[error("telemetry log: {0}")]
    Tlog(#[from] std::io::Error),
}

/// One endpoint's sender: numbers its packets and carries them through the codec.
#[derive(Debug)]
pub struct Sender {
    system_id: u8,
    component_id: u8,
    sequence: u8,
    sent: u64,
    scratch: Vec<u8>,
}

impl Sender {
    /// A sender for `system_id` / `component_id`.
    pub fn new(system_id: u8, component_id: u8) -> Self {
        Sender {
            system_id,
            component_id,
            sequence: 0,
            sent: 0,
            scratch: Vec::with_capacity(300),
        }
    }

    /// The header the next packet will carry.
    fn next_header(&mut self) -> MavHeader {
        let header = MavHeader {
            system_id: u32::from(self.system_id),
            component_id: self.component_id,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.sent += 1;
        header
    }

    /// Encodes `msg` as a MAVLink 2 packet, logs it (with `time_us`, microseconds since the
    /// Unix epoch) when a log is given, and returns what the receiver decodes from the bytes.
    pub fn transfer(
        &mut self,
        msg: &MavMessage,
        time_us: u64,
        log: Option<&mut tlog::TlogWriter>,
    ) -> Result<(MavHeader, MavMessage), LinkError> {
        let header = self.next_header();
        self.scratch.clear();
        mavlink::write_versioned_msg(&mut self.scratch, MavlinkVersion::V2, header, msg)
            .map_err(|e| LinkError::Encode(e.to_string()))?;
        if let Some(log) = log {
            log.write_packet(time_us, &self.scratch)?;
        }
        let mut reader = mavlink::MavlinkReader::new(self.scratch.as_slice());
        reader
            .read_message::<MavMessage>(MavlinkVersion::V2)
            .map_err(|e| LinkError::Decode(e.to_string()))
    }

    /// Packets sent so far.
    pub fn packets_sent(&self) -> u64 {
        self.sent
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::{MavCmd, COMMAND_LONG_DATA};

    #[test]
    fn a_command_survives_the_codec_and_headers_count_up() {
        let mut s = Sender::new(GCS_SYSTEM_ID, GCS_COMPONENT_ID);
        let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_NAV_TAKEOFF,
            param7: 2.5,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        });
        let (h0, back) = s.transfer(&msg, 0, None).unwrap();
        assert_eq!(back, msg);
        assert_eq!(h0.system_id, u32::from(GCS_SYSTEM_ID));
        let (h1, _) = s.transfer(&msg, 0, None).unwrap();
        assert_eq!(h1.sequence, h0.sequence.wrapping_add(1));
    }
}
