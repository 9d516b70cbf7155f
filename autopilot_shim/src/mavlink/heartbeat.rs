//! HEARTBEAT as ArduCopter sends it: type QUADROTOR, autopilot ARDUPILOTMEGA, base_mode
//! CUSTOM_MODE_ENABLED | STABILIZE_ENABLED | MANUAL_INPUT_ENABLED, + GUIDED_ENABLED in
//! GUIDED/LOITER/RTL/AUTO, + SAFETY_ARMED when armed; custom_mode = ArduCopter mode number.

use ::mavlink::dialects::ardupilotmega::{
    MavAutopilot, MavMessage, MavModeFlag, MavState, MavType, HEARTBEAT_DATA,
};

use crate::modes::Mode;

/// The base_mode bits for `mode` and `armed`.
pub fn base_mode(mode: Mode, armed: bool) -> MavModeFlag {
    let mut f = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED
        | MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED;
    if mode.guided_flag() {
        f |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED;
    }
    if armed {
        f |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    f
}

/// A HEARTBEAT; `failsafe` reports MAV_STATE_CRITICAL.
pub fn heartbeat(mode: Mode, armed: bool, failsafe: bool) -> MavMessage {
    let system_status = if failsafe && armed {
        MavState::MAV_STATE_CRITICAL
    } else if armed {
        MavState::MAV_STATE_ACTIVE
    } else {
        MavState::MAV_STATE_STANDBY
    };
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: mode.custom_mode(),
        mavtype: MavType::MAV_TYPE_QUADROTOR,
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        base_mode: base_mode(mode, armed),
        system_status,
        mavlink_version: 3,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_match_arducopter() {
        assert_eq!(base_mode(Mode::Stabilize, false).bits(), 1 | 16 | 64);
        assert_eq!(base_mode(Mode::Guided, true).bits(), 1 | 16 | 64 | 8 | 128);
        assert_eq!(base_mode(Mode::Land, true).bits(), 1 | 16 | 64 | 128);
    }
}
