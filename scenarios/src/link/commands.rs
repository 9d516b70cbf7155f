//! MAVLink messages a client sends to the vehicle, built the way ArduPilot ground stations
//! and companion computers build them. ENU world coordinates go in; the NED fields the wire
//! format wants come out (north = world y, east = world x, down = −up).

use mavlink::dialects::ardupilotmega::{
    MavCmd, MavFrame, MavMessage, MavModeFlag, PositionTargetTypemask, COMMAND_LONG_DATA,
    SET_POSITION_TARGET_LOCAL_NED_DATA,
};

/// A COMMAND_LONG for `target_system`, component 1.
pub fn command_long(target_system: u8, command: MavCmd, params: [f32; 7]) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: params[0],
        param2: params[1],
        param3: params[2],
        param4: params[3],
        param5: params[4],
        param6: params[5],
        param7: params[6],
        command,
        target_system,
        target_component: 1,
        confirmation: 0,
    })
}

/// MAV_CMD_DO_SET_MODE to ArduCopter custom mode `custom_mode`.
pub fn set_mode(target_system: u8, custom_mode: u32) -> MavMessage {
    command_long(
        target_system,
        MavCmd::MAV_CMD_DO_SET_MODE,
        [
            MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32,
            custom_mode as f32,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
    )
}

/// MAV_CMD_COMPONENT_ARM_DISARM (arm when `arm`).
pub fn arm(target_system: u8, arm: bool) -> MavMessage {
    command_long(
        target_system,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [f32::from(u8::from(arm)), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    )
}

/// MAV_CMD_NAV_TAKEOFF to `altitude_m` above home.
pub fn takeoff(target_system: u8, altitude_m: f64) -> MavMessage {
    command_long(
        target_system,
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, altitude_m as f32],
    )
}

/// SET_POSITION_TARGET_LOCAL_NED (LOCAL_NED) to world ENU `position_m` = [x, y, altitude],
/// with a velocity feed-forward `velocity_mps` (ENU) when given.
pub fn position_target(
    target_system: u8,
    position_m: [f64; 3],
    velocity_mps: Option<[f64; 3]>,
) -> MavMessage {
    let mut mask = PositionTargetTypemask::POSITION_TARGET_TYPEMASK_AX_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_AY_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_AZ_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_YAW_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE;
    let v = velocity_mps.unwrap_or([0.0; 3]);
    if velocity_mps.is_none() {
        mask |= PositionTargetTypemask::POSITION_TARGET_TYPEMASK_VX_IGNORE
            | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_VY_IGNORE
            | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_VZ_IGNORE;
    }
    MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        x: position_m[1] as f32,
        y: position_m[0] as f32,
        z: -position_m[2] as f32,
        vx: v[1] as f32,
        vy: v[0] as f32,
        vz: -v[2] as f32,
        type_mask: mask,
        target_system,
        target_component: 1,
        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enu_position_becomes_ned_fields() {
        let MavMessage::SET_POSITION_TARGET_LOCAL_NED(t) =
            position_target(1, [1.0, 2.0, 3.0], None)
        else {
            panic!("wrong message");
        };
        assert_eq!((t.x, t.y, t.z), (2.0, 1.0, -3.0));
        assert!(t
            .type_mask
            .contains(PositionTargetTypemask::POSITION_TARGET_TYPEMASK_VX_IGNORE));
        assert!(!t
            .type_mask
            .contains(PositionTargetTypemask::POSITION_TARGET_TYPEMASK_X_IGNORE));
    }

    #[test]
    fn velocity_feed_forward_is_not_ignored() {
        let MavMessage::SET_POSITION_TARGET_LOCAL_NED(t) =
            position_target(1, [0.0, 0.0, 1.0], Some([0.0, 0.0, -0.4]))
        else {
            panic!("wrong message");
        };
        assert_eq!(t.vz, 0.4);
        assert!(!t
            .type_mask
            .contains(PositionTargetTypemask::POSITION_TARGET_TYPEMASK_VZ_IGNORE));
    }
}
