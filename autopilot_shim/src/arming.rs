//! Pre-arm checks: each failure refuses arming with ArduCopter-style text
//! ("PreArm: …" / "Arm: …"). `ARMING_CHECK = 0` or a forced arm (21196) skips them.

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

/// Run the checks; `Err` carries the STATUSTEXT reason.
pub fn prearm_check(i: &ArmingInputs) -> Result<(), String> {
    if !i.mode.armable() {
        return Err(format!("Arm: Mode {} not armable", i.mode.name()));
    }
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
    if i.mode == Mode::Stabilize && i.pilot.throttle > 0.05 {
        return Err("Arm: Throttle too high".into());
    }
    Ok(())
}
