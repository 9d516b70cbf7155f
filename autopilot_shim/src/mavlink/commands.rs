//! COMMAND_LONG, SET_MODE and SET_POSITION_TARGET_LOCAL_NED with ArduCopter semantics.
//!
//! Results: ACCEPTED; FAILED when the vehicle refuses (pre-arm, takeoff preconditions — as
//! ArduCopter answers, with a STATUSTEXT giving the reason); TEMPORARILY_REJECTED when a
//! mode needs a position estimate that is not there yet; DENIED for malformed parameters
//! (NaN, infinite, out of range); UNSUPPORTED for commands not implemented.

#[allow(deprecated)] // SET_MODE: deprecated in MAVLink, still sent by pymavlink
use ::mavlink::dialects::ardupilotmega::SET_MODE_DATA;
use ::mavlink::dialects::ardupilotmega::{
    MavCmd, MavFrame, MavMessage, MavModeFlag, MavResult, PositionTargetTypemask, COMMAND_ACK_DATA,
    COMMAND_LONG_DATA, SET_POSITION_TARGET_LOCAL_NED_DATA,
};
use glam::DVec3;

use super::frames::{body_ned_to_enu, ned_to_enu, yaw_ned_to_enu, yaw_rate_ned_to_enu};
use super::Severity;
use crate::control::attitude::euler;
use crate::modes::{GuidedTarget, Mode, YawDemand};
use crate::{Autopilot, ModeChangeError};

/// ArduPilot's magic number for a forced arm/disarm.
pub const FORCE_MAGIC: f32 = 21196.0;

fn ack(command: MavCmd, result: MavResult) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command,
        result,
        ..Default::default()
    })
}

/// Handle COMMAND_LONG; always returns one COMMAND_ACK.
pub fn command_long(ap: &mut Autopilot, c: &COMMAND_LONG_DATA) -> MavMessage {
    use MavResult::*;
    let r = match c.command {
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
            let force = c.param2 == FORCE_MAGIC;
            if c.param1 == 1.0 {
                if ap.arm(force).is_ok() {
                    MAV_RESULT_ACCEPTED
                } else {
                    MAV_RESULT_FAILED
                }
            } else if c.param1 == 0.0 {
                if ap.disarm(force, "GCS command").is_ok() {
                    MAV_RESULT_ACCEPTED
                } else {
                    MAV_RESULT_FAILED
                }
            } else {
                ap.say(Severity::Warning, "ARM_DISARM: param1 must be 0 or 1");
                MAV_RESULT_DENIED
            }
        }
        MavCmd::MAV_CMD_NAV_TAKEOFF => {
            let alt = c.param7 as f64;
            if !alt.is_finite() || alt <= 0.0 {
                ap.say(Severity::Warning, "Takeoff: altitude (param7) must be > 0");
                MAV_RESULT_DENIED
            } else if ap.takeoff(alt).is_ok() {
                MAV_RESULT_ACCEPTED
            } else {
                MAV_RESULT_FAILED
            }
        }
        MavCmd::MAV_CMD_NAV_LAND => mode_result(ap.set_mode(Mode::Land)),
        MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => mode_result(ap.set_mode(Mode::Rtl)),
        MavCmd::MAV_CMD_DO_LAND_START => result(ap.land_start()),
        MavCmd::MAV_CMD_MISSION_START => {
            // param1: first item (0 = from the current one), as ArduCopter
            let first = c.param1;
            let bad = !first.is_finite() || first < 0.0 || first > f32::from(u16::MAX);
            if bad || (first >= 1.0 && !ap.set_mission_current(first as u16)) {
                MAV_RESULT_DENIED
            } else {
                mode_result(ap.set_mode(Mode::Auto))
            }
        }
        MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT => {
            let seq = c.param1;
            if seq.is_finite()
                && (0.0..=f32::from(u16::MAX)).contains(&seq)
                && ap.set_mission_current(seq as u16)
            {
                MAV_RESULT_ACCEPTED
            } else {
                MAV_RESULT_DENIED
            }
        }
        MavCmd::MAV_CMD_DO_CHANGE_SPEED => {
            // param2: speed, m/s (−1: no change)
            if c.param2 == -1.0 {
                MAV_RESULT_ACCEPTED
            } else if !c.param2.is_finite() || c.param2 <= 0.0 {
                ap.say(Severity::Warning, "Change speed: param2 must be > 0");
                MAV_RESULT_DENIED
            } else {
                result(ap.change_speed(f64::from(c.param2)))
            }
        }
        MavCmd::MAV_CMD_CONDITION_YAW => condition_yaw(ap, c),
        MavCmd::MAV_CMD_DO_SET_MODE => {
            if !c.param1.is_finite() || !c.param2.is_finite() {
                ap.say(Severity::Warning, "DO_SET_MODE: bad parameters");
                MAV_RESULT_DENIED
            } else if (c.param1 as u32) & 1 == 0 {
                // only custom modes (MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
                MAV_RESULT_UNSUPPORTED
            } else {
                set_custom_mode(ap, c.param2)
            }
        }
        _ => MAV_RESULT_UNSUPPORTED,
    };
    ack(c.command, r)
}

fn result(r: Result<(), String>) -> MavResult {
    match r {
        Ok(()) => MavResult::MAV_RESULT_ACCEPTED,
        Err(_) => MavResult::MAV_RESULT_FAILED,
    }
}

/// CONDITION_YAW: param1 angle (deg), param3 direction (−1 ccw, 1 cw, 0 shortest),
/// param4 relative (1) or absolute (0, clockwise from north).
fn condition_yaw(ap: &mut Autopilot, c: &COMMAND_LONG_DATA) -> MavResult {
    if !(c.param1.is_finite() && c.param3.is_finite() && c.param4.is_finite()) {
        ap.say(Severity::Warning, "Condition yaw: bad parameters");
        return MavResult::MAV_RESULT_DENIED;
    }
    let angle = f64::from(c.param1).to_radians();
    let now = euler(ap.estimate().attitude).z;
    let yaw = if c.param4 != 0.0 {
        // relative: clockwise positive unless direction says counter-clockwise
        let dir = if c.param3 < 0.0 { -1.0 } else { 1.0 };
        now - dir * angle
    } else {
        yaw_ned_to_enu(angle)
    };
    match ap.condition_yaw(yaw) {
        Ok(()) => MavResult::MAV_RESULT_ACCEPTED,
        Err(why) => {
            ap.say(Severity::Warning, &why);
            MavResult::MAV_RESULT_FAILED
        }
    }
}

fn mode_result(r: Result<(), ModeChangeError>) -> MavResult {
    match r {
        Ok(()) => MavResult::MAV_RESULT_ACCEPTED,
        Err(ModeChangeError::NeedsPosition(_)) => MavResult::MAV_RESULT_TEMPORARILY_REJECTED,
        Err(ModeChangeError::Refused(..)) => MavResult::MAV_RESULT_FAILED,
    }
}

fn set_custom_mode(ap: &mut Autopilot, value: f32) -> MavResult {
    if !value.is_finite() || value < 0.0 || value.fract() != 0.0 {
        ap.say(Severity::Warning, "Set mode: bad custom mode");
        return MavResult::MAV_RESULT_DENIED;
    }
    match Mode::from_custom_mode(value as u32) {
        Some(m) => mode_result(ap.set_mode(m)),
        None => {
            ap.say(
                Severity::Warning,
                &format!("Set mode: unknown mode {value}"),
            );
            MavResult::MAV_RESULT_DENIED
        }
    }
}

/// The SET_MODE message (deprecated in MAVLink, still sent by pymavlink's `set_mode`);
/// ArduCopter answers it with a COMMAND_ACK for DO_SET_MODE.
#[allow(deprecated)]
pub fn set_mode_message(ap: &mut Autopilot, m: &SET_MODE_DATA) -> MavMessage {
    let r = if m
        .base_mode
        .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
    {
        set_custom_mode(ap, m.custom_mode as f32)
    } else {
        MavResult::MAV_RESULT_UNSUPPORTED
    };
    ack(MavCmd::MAV_CMD_DO_SET_MODE, r)
}

/// SET_POSITION_TARGET_LOCAL_NED in GUIDED (as ArduCopter, no ACK; problems are reported
/// by STATUSTEXT). Frames LOCAL_NED (1) and LOCAL_OFFSET_NED (7), BODY_NED (8),
/// BODY_OFFSET_NED (9); the type_mask selects position and/or velocity and yaw or yaw rate.
pub fn set_position_target(
    ap: &mut Autopilot,
    t: &SET_POSITION_TARGET_LOCAL_NED_DATA,
) -> Vec<MavMessage> {
    match target_from_message(ap, t) {
        Ok((target, yaw)) => {
            if let Err(why) = ap.set_guided_target(target, yaw) {
                ap.say(Severity::Warning, &format!("Guided: {why}"));
            }
        }
        Err(why) => ap.say(Severity::Warning, &format!("Guided: {why}")),
    }
    Vec::new()
}

#[allow(deprecated)] // BODY_NED / BODY_OFFSET_NED: still what ArduCopter and companions use
fn target_from_message(
    ap: &Autopilot,
    t: &SET_POSITION_TARGET_LOCAL_NED_DATA,
) -> Result<(GuidedTarget, Option<YawDemand>), String> {
    let m = t.type_mask;
    let pos_ignored = m.intersects(
        PositionTargetTypemask::POSITION_TARGET_TYPEMASK_X_IGNORE
            | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_Y_IGNORE
            | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_Z_IGNORE,
    );
    let vel_ignored = m.intersects(
        PositionTargetTypemask::POSITION_TARGET_TYPEMASK_VX_IGNORE
            | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_VY_IGNORE
            | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_VZ_IGNORE,
    );
    if pos_ignored && vel_ignored {
        return Err("target has neither position nor velocity".into());
    }
    let p = DVec3::new(t.x as f64, t.y as f64, t.z as f64);
    let v = DVec3::new(t.vx as f64, t.vy as f64, t.vz as f64);
    if (!pos_ignored && !p.is_finite()) || (!vel_ignored && !v.is_finite()) {
        return Err("non-finite target".into());
    }
    let status = ap.estimate();
    let here = status.position;
    let yaw_now = euler(status.attitude).z;
    let (pos, vel) = match t.coordinate_frame {
        MavFrame::MAV_FRAME_LOCAL_NED => (ned_to_enu(p), ned_to_enu(v)),
        MavFrame::MAV_FRAME_LOCAL_OFFSET_NED => (here + ned_to_enu(p), ned_to_enu(v)),
        MavFrame::MAV_FRAME_BODY_NED | MavFrame::MAV_FRAME_BODY_OFFSET_NED => (
            here + body_ned_to_enu(p, yaw_now),
            body_ned_to_enu(v, yaw_now),
        ),
        other => return Err(format!("frame {other:?} not supported")),
    };
    let now = ap.time_us();
    let target = match (pos_ignored, vel_ignored) {
        (false, true) => GuidedTarget::Position(pos),
        (true, false) => GuidedTarget::Velocity {
            velocity: vel,
            received_us: now,
        },
        _ => GuidedTarget::PositionVelocity {
            position: pos,
            velocity: vel,
            received_us: now,
        },
    };
    let yaw = if !m.contains(PositionTargetTypemask::POSITION_TARGET_TYPEMASK_YAW_IGNORE)
        && t.yaw.is_finite()
    {
        let y = t.yaw as f64;
        let y = match t.coordinate_frame {
            MavFrame::MAV_FRAME_BODY_NED | MavFrame::MAV_FRAME_BODY_OFFSET_NED => {
                yaw_now - y // relative heading, clockwise positive
            }
            _ => yaw_ned_to_enu(y),
        };
        Some(YawDemand::Heading(y))
    } else if !m.contains(PositionTargetTypemask::POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE)
        && t.yaw_rate.is_finite()
    {
        Some(YawDemand::Rate(yaw_rate_ned_to_enu(t.yaw_rate as f64)))
    } else {
        None
    };
    Ok((target, yaw))
}
