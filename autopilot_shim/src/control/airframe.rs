//! How ArduPilot's normalised rate-PID outputs map onto this airframe.
//!
//! The rate PIDs output ArduPilot's normalised units: a roll output `u` adds `u·f_i` to motor
//! `i`'s thrust demand, with mixer factors `f_i = ±0.5` (see [`super::mixer`]), and thrust
//! demands are fractions of one motor's full thrust `T_ref` (at `MOT_BAT_VOLT_MAX`). The body
//! torque per unit output therefore follows from the geometry alone:
//!
//! * roll/pitch: `4 · 0.5 · T_ref · L·sin 45°` (every motor contributes, lever `L sin 45°`);
//! * yaw: `4 · 0.5 · T_ref · k` with `k` the prop torque-to-thrust ratio.
//!
//! For the thesis airframe (`T_ref` = 9.51 N·(12.6/11.1)² = 12.25 N, `L` = 0.31 m, `k` = 0.016 m,
//! mass 2.4 kg) that is ≈ 5.4 N·m per unit roll and ≈ 0.39 N·m per unit yaw. With roll inertia
//! of a few 0.01 kg·m² the default `ATC_RAT_RLL_P` = 0.135 gives an inner-loop crossover of
//! `0.135 · 5.4 / I` ≈ 20–35 rad/s, under the 25 rad/s motor lag pole only in its lower half,
//! the same range ArduPilot's defaults target on a generic 450–650 mm quad; so roll/pitch keep
//! ArduPilot's defaults. Yaw authority is ≈ 14× weaker than roll, the usual ratio for small
//! props; the yaw defaults still hold heading, slowly. `ATC_TORQUE_SCL` multiplies all
//! three rate outputs for frames whose authority differs from this one.

/// Body torque (N·m) per unit roll or pitch rate-PID output.
///
/// ```
/// let t = autopilot_shim::control::airframe::roll_torque_per_unit(12.25, 0.31);
/// assert!((t - 5.37).abs() < 0.01);
/// ```
pub fn roll_torque_per_unit(motor_full_thrust_n: f64, arm_m: f64) -> f64 {
    4.0 * 0.5 * motor_full_thrust_n * arm_m * std::f64::consts::FRAC_1_SQRT_2
}

/// Body torque (N·m) per unit yaw rate-PID output, `k` = prop torque / thrust in metres.
pub fn yaw_torque_per_unit(motor_full_thrust_n: f64, k_m: f64) -> f64 {
    4.0 * 0.5 * motor_full_thrust_n * k_m
}
