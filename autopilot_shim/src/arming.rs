//! Arming checks in ArduCopter's two stages, each failure refusing arming with
//! ArduCopter-style text:
//!
//! * [`prearm_check`] ("PreArm: …"): the state of the vehicle (AHRS, position, battery,
//!   level, still). ArduCopter runs these continuously while disarmed; their result is the
//!   MAV_SYS_STATUS_PREARM_CHECK health bit a ground station shows as "Ready to fly".
//! * [`arm_check`] ("Arm: …"): what is checked only when arming is asked for — the mode
//!   allows arming, the throttle is low in a manual-throttle mode (AP_Arming_Copter's
//!   `arm_checks`). They are not part of the pre-arm bit.
//!
//! `ARMING_CHECK = 0` skips all but the mode check; a forced arm (21196) skips both stages
//! except the mode check.

use crate::control::attitude::euler;
use crate::estimator::Estimate;
use crate::modes::{Mode, PilotInput};
use crate::params::{Params, P};

/// Largest body rate at which arming is allowed, rad/s (a vehicle being carried is moving).
pub const ARM_MAX_GYRO_RPS: f64 = 0.2;

/// Everything the checks look at.
#[derive(Debug, Clone, Copy)]
pub struct ArmingInputs<'a> {
    /// Parameters.
    pub p: &'a Params,
    /// Estimate.
    pub est: &'a Estimate,
    /// Mode to arm in.
    pub mode: Mode,
    /// Pilot sticks.
    pub pilot: PilotInput,
    /// Filtered battery voltage, V.
    pub battery_v: f64,
    /// A battery failsafe is active.
    pub battery_failsafe: bool,
}

/// The pre-arm checks (the pre-arm health bit); `Err` carries the STATUSTEXT reason.
pub fn prearm_check(i: &ArmingInputs) -> Result<(), String> {
    if i.p.v(P::ARMING_CHECK) < 0.5 {
        return Ok(());
    }
    if !i.est.attitude_ok {
        return Err("PreArm: AHRS not healthy".into());
    }
    if i.mode.requires_position() && !i.est.position_ok {
        return Err("PreArm: Need Position Estimate".into());
    }
    let arm_v = i.p.v(P::BATT_ARM_VOLT);
    if arm_v > 0.0 && i.battery_v < arm_v {
        return Err(format!(
            "PreArm: Battery {:.2}V below minimum arming voltage {:.2}V",
            i.battery_v, arm_v
        ));
    }
    if i.battery_failsafe {
        return Err("PreArm: Battery failsafe".into());
    }
    let e = euler(i.est.attitude);
    let max = (i.p.v(P::ANGLE_MAX) / 100.0).to_radians();
    if e.x.abs() > max || e.y.abs() > max {
        return Err(format!(
            "PreArm: Leaning {:.0} deg (ANGLE_MAX {:.0})",
            e.x.abs().max(e.y.abs()).to_degrees(),
            max.to_degrees()
        ));
    }
    if i.est.gyro.length() > ARM_MAX_GYRO_RPS {
        return Err("PreArm: Vehicle moving (gyro)".into());
    }
    Ok(())
}

/// The checks made when arming is asked for, after [`prearm_check`]: the mode allows
/// arming (always checked) and, in STABILIZE (manual throttle), the throttle is low.
pub fn arm_check(i: &ArmingInputs) -> Result<(), String> {
    mode_check(i.mode, i.p)?;
    if i.p.v(P::ARMING_CHECK) < 0.5 {
        return Ok(());
    }
    if i.mode == Mode::Stabilize && i.pilot.throttle > 0.05 {
        return Err("Arm: Throttle too high".into());
    }
    Ok(())
}

/// Whether `mode` allows arming ("Arm: Mode … not armable"); AUTO does with `AUTO_OPTIONS`
/// bit 0 (ArduCopter's "allow arming").
pub fn mode_check(mode: Mode, p: &Params) -> Result<(), String> {
    if mode.armable() || (mode == Mode::Auto && (p.v(P::AUTO_OPTIONS) as u32) & 1 != 0) {
        Ok(())
    } else {
        Err(format!("Arm: Mode {} not armable", mode.name()))
    }
}
