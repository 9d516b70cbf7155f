//! Four motors: first-order lag on the actuator state, the `MOT_THST_EXPO` thrust curve, and
//! the battery-voltage scaling.
//!
//! For motor i with ESC command uᵢ ∈ [0, 1] (clamped; NaN → 0), the lagged actuator state
//! follows ȧ = (u − a)/τ, discretised exactly for a command held over the step:
//! a ← a + (u − a)·(1 − e^(−dt/τ)). Thrust:
//!
//! T = T_max · ((1 − e)·a + e·a²) · (V_loaded / V_nominal)²,  T_max = max_thrust_g · g,
//!
//! with e = `MOT_THST_EXPO` and V_nominal = 11.1 V. The yaw reaction torque is τz = ∓k·T
//! (− for the CCW motors 1 and 2, + for the CW motors 3 and 4, see [`super::airframe`]).
//!
//! ```
//! use sim::plant::{AirframeParams, motors::Motors};
//! let p = AirframeParams::default();
//! let mut m = Motors::new(&p, 1.0 / 1200.0);
//! for _ in 0..2400 { m.update([1.0; 4]); }
//! let t = m.thrusts_n(p.nominal_voltage_v);
//! assert!((t[0] - 0.970 * 9.80665).abs() < 1e-6);
//! ```

use super::airframe::AirframeParams;

/// Normalised thrust (0..1 of the maximum) for actuator `a` with expo `e`.
#[inline]
pub fn thrust_curve(a: f64, expo: f64) -> f64 {
    (1.0 - expo) * a + expo * a * a
}

/// Inverse of [`thrust_curve`]: the actuator giving normalised thrust `t` ∈ [0, 1].
pub fn actuator_for_normalised_thrust(t: f64, expo: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    if expo < 1e-9 {
        t
    } else {
        let b = 1.0 - expo;
        (-b + (b * b + 4.0 * expo * t).sqrt()) / (2.0 * expo)
    }
}

/// The motor set: lag states and the thrust model.
#[derive(Debug, Clone)]
pub struct Motors {
    state: [f64; 4],
    alpha: f64,
    max_thrust_n: f64,
    expo: f64,
    nominal_v: f64,
}

impl Motors {
    /// Motors at rest (a = 0) for airframe `p`, stepped every `dt` seconds.
    pub fn new(p: &AirframeParams, dt: f64) -> Motors {
        let alpha = if p.motor_time_constant_s > 0.0 {
            1.0 - (-dt / p.motor_time_constant_s).exp()
        } else {
            1.0
        };
        Motors {
            state: [0.0; 4],
            alpha,
            max_thrust_n: p.max_thrust_n(),
            expo: p.thrust_expo,
            nominal_v: p.nominal_voltage_v,
        }
    }

    /// Advances the lag one step towards `commands` (clamped to [0, 1], NaN treated as 0).
    #[inline]
    pub fn update(&mut self, commands: [f64; 4]) {
        for (s, u) in self.state.iter_mut().zip(commands) {
            let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
            *s += (u - *s) * self.alpha;
        }
    }

    /// The lagged actuator states a.
    pub fn actuator_states(&self) -> [f64; 4] {
        self.state
    }

    /// Thrust of each rotor at battery voltage `voltage_v`, N.
    #[inline]
    pub fn thrusts_n(&self, voltage_v: f64) -> [f64; 4] {
        let scale = self.max_thrust_n * (voltage_v.max(0.0) / self.nominal_v).powi(2);
        self.state.map(|a| scale * thrust_curve(a, self.expo))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_curve_round_trips() {
        for e in [0.0, 0.3, 0.65, 1.0] {
            for i in 0..=10 {
                let a = i as f64 / 10.0;
                let t = thrust_curve(a, e);
                assert!((actuator_for_normalised_thrust(t, e) - a).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn nan_and_out_of_range_commands_are_clamped() {
        let p = AirframeParams {
            motor_time_constant_s: 0.0,
            ..AirframeParams::default()
        };
        let mut m = Motors::new(&p, 1e-3);
        m.update([f64::NAN, -3.0, 7.0, 0.5]);
        assert_eq!(m.actuator_states(), [0.0, 0.0, 1.0, 0.5]);
    }
}
