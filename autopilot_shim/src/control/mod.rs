//! Control laws with ArduCopter's structure (AC_AttitudeControl, AC_PID, AC_PosControl,
//! AP_MotorsMatrix).
//!
//! Chain, outermost first: [`position`] (position P → velocity PID → acceleration → lean angles
//! and collective thrust) → [`attitude`] (input shaping, angle P through [`sqrt_controller`])
//! → [`rate_pid`] (per axis) → [`mixer`] (quad X, attitude priority, thrust linearisation).

pub mod airframe;
pub mod attitude;
pub mod filter;
pub mod mixer;
pub mod position;
pub mod rate_pid;

/// ArduPilot's square-root controller (`AP_Math/control.cpp`, `sqrt_controller`).
///
/// Linear (`error·p`) near zero; beyond `second_ord_lim / p²` the output grows as the square
/// root of the error so that the commanded derivative can be stopped by a constant
/// deceleration `second_ord_lim`. The result never exceeds `|error| / dt`, so it cannot
/// overshoot within one step.
///
/// ```
/// use autopilot_shim::control::sqrt_controller;
/// assert_eq!(sqrt_controller(0.01, 4.5, 10.0, 0.0025), 0.045);
/// // far from target: v = sqrt(2·a·(e − a/(2p²)))
/// let v = sqrt_controller(1.0, 4.5, 10.0, 0.0025);
/// assert!((v - (2.0f64 * 10.0 * (1.0 - 10.0 / (2.0 * 4.5 * 4.5))).sqrt()).abs() < 1e-12);
/// ```
pub fn sqrt_controller(error: f64, p: f64, second_ord_lim: f64, dt: f64) -> f64 {
    let correction = if second_ord_lim <= 0.0 || !second_ord_lim.is_finite() {
        error * p
    } else if p <= 0.0 {
        // pure square-root shape
        error.signum() * (2.0 * second_ord_lim * error.abs()).sqrt()
    } else {
        let linear_dist = second_ord_lim / (p * p);
        if error > linear_dist {
            (2.0 * second_ord_lim * (error - linear_dist / 2.0)).sqrt()
        } else if error < -linear_dist {
            -(2.0 * second_ord_lim * (-error - linear_dist / 2.0)).sqrt()
        } else {
            error * p
        }
    };
    if dt > 0.0 {
        let lim = error.abs() / dt;
        correction.clamp(-lim, lim)
    } else {
        correction
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sqrt_controller_is_continuous_at_the_knee() {
        let (p, a) = (4.5, 20.0);
        let knee = a / (p * p);
        let below = sqrt_controller(knee * (1.0 - 1e-9), p, a, 0.0);
        let above = sqrt_controller(knee * (1.0 + 1e-9), p, a, 0.0);
        assert!((below - above).abs() < 1e-6);
        assert!((below - knee * p).abs() < 1e-6);
    }

    #[test]
    fn sqrt_controller_is_odd_and_monotonic() {
        let mut last = f64::NEG_INFINITY;
        for i in -100..=100 {
            let e = i as f64 * 0.05;
            let v = sqrt_controller(e, 3.0, 5.0, 0.0);
            assert!((v + sqrt_controller(-e, 3.0, 5.0, 0.0)).abs() < 1e-12);
            assert!(v >= last);
            last = v;
        }
    }
}
