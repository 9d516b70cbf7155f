//! Quad-X mixer (AP_MotorsMatrix) with attitude priority, and thrust linearisation
//! (AP_MotorsMulticopter: `MOT_THST_EXPO`, `MOT_SPIN_MIN/MAX`, battery voltage compensation).
//!
//! Commands are in body FLU: positive roll lowers the right side, positive pitch lowers the
//! nose, positive yaw turns the nose left. Motor thrust demands are fractions of one motor's
//! full thrust at `MOT_BAT_VOLT_MAX` ("thrust units").

/// Motor layout: angle from the nose, clockwise positive (degrees), and spin direction.
/// Index 0..3 = ArduCopter motors 1..4.
pub const QUAD_X: [(f64, Spin); 4] = [
    (45.0, Spin::Ccw),
    (-135.0, Spin::Ccw),
    (-45.0, Spin::Cw),
    (135.0, Spin::Cw),
];

/// Propeller spin direction seen from above.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spin {
    /// Counter-clockwise: reaction torque turns the body clockwise (negative FLU yaw).
    Ccw,
    /// Clockwise: reaction torque turns the body counter-clockwise.
    Cw,
}

/// Per-motor roll, pitch and yaw factors in FLU, normalised to ±0.5 as AP_MotorsMatrix does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MixFactors {
    /// Roll factor per motor.
    pub roll: [f64; 4],
    /// Pitch factor per motor.
    pub pitch: [f64; 4],
    /// Yaw factor per motor.
    pub yaw: [f64; 4],
}

impl MixFactors {
    /// Factors of [`QUAD_X`]: roll `cos(θ+90°)`, pitch `cos θ` and yaw ±1 of ArduCopter (FRD),
    /// converted to FLU (pitch and yaw change sign), then scaled to a largest magnitude of 0.5.
    pub fn quad_x() -> MixFactors {
        let mut f = MixFactors {
            roll: [0.0; 4],
            pitch: [0.0; 4],
            yaw: [0.0; 4],
        };
        for (i, (deg, spin)) in QUAD_X.iter().enumerate() {
            let a = deg.to_radians();
            f.roll[i] = (a + std::f64::consts::FRAC_PI_2).cos();
            f.pitch[i] = -a.cos();
            f.yaw[i] = match spin {
                Spin::Ccw => -1.0,
                Spin::Cw => 1.0,
            };
        }
        for v in [&mut f.roll, &mut f.pitch, &mut f.yaw] {
            let m = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if m > 0.0 {
                v.iter_mut().for_each(|x| *x *= 0.5 / m);
            }
        }
        f
    }
}

/// Which limits the last mix hit (AP_Motors `limit` flags).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MixLimits {
    /// Roll/pitch demand had to be scaled down.
    pub roll_pitch: bool,
    /// Yaw demand had to be scaled down.
    pub yaw: bool,
    /// Collective was raised above the demand to keep attitude control (or demand ≤ 0).
    pub throttle_lower: bool,
    /// Collective was lowered below the demand to keep attitude control.
    pub throttle_upper: bool,
}

/// Thrust-curve and voltage-compensation settings (`MOT_*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustCurve {
    /// `MOT_THST_EXPO`.
    pub expo: f64,
    /// `MOT_SPIN_MIN`.
    pub spin_min: f64,
    /// `MOT_SPIN_MAX`.
    pub spin_max: f64,
    /// `MOT_BAT_VOLT_MAX` (0 = no compensation).
    pub batt_volt_max: f64,
    /// `MOT_BAT_VOLT_MIN`.
    pub batt_volt_min: f64,
}

impl ThrustCurve {
    /// Normalised thrust of actuator `a`: `(1 − e)·a + e·a²`.
    pub fn curve(&self, a: f64) -> f64 {
        let e = self.expo;
        (1.0 - e) * a + e * a * a
    }

    /// Inverse of [`ThrustCurve::curve`] on [0, 1].
    pub fn curve_inverse(&self, thrust: f64) -> f64 {
        let e = self.expo;
        let t = thrust.clamp(0.0, 1.0);
        if e.abs() < 1e-6 {
            return t;
        }
        (((1.0 - e) * (1.0 - e) + 4.0 * e * t).max(0.0).sqrt() - (1.0 - e)) / (2.0 * e)
    }

    /// Thrust available now relative to full thrust at `MOT_BAT_VOLT_MAX`: `(V/V_max)²`
    /// with V clamped to [`MOT_BAT_VOLT_MIN`, `MOT_BAT_VOLT_MAX`]; 1 when compensation is off.
    pub fn lift_scale(&self, volts_filtered: f64) -> f64 {
        if self.batt_volt_max <= 0.0 || !volts_filtered.is_finite() || volts_filtered <= 0.0 {
            return 1.0;
        }
        let lo = self.batt_volt_min.clamp(0.0, self.batt_volt_max);
        let r = volts_filtered.clamp(lo.max(0.25 * self.batt_volt_max), self.batt_volt_max)
            / self.batt_volt_max;
        r * r
    }

    /// Thrust units available between `MOT_SPIN_MIN` and `MOT_SPIN_MAX` at `lift_scale`.
    pub fn thrust_range(&self, lift_scale: f64) -> (f64, f64) {
        (
            self.curve(self.spin_min) * lift_scale,
            self.curve(self.spin_max) * lift_scale,
        )
    }

    /// ESC command for a thrust demand (thrust units): invert the curve after compensating
    /// for the battery, then clamp into [`MOT_SPIN_MIN`, `MOT_SPIN_MAX`].
    pub fn actuator(&self, thrust: f64, lift_scale: f64) -> f64 {
        let a = self.curve_inverse(thrust / lift_scale.max(1e-3));
        a.clamp(self.spin_min, self.spin_max)
    }
}

/// Mix roll/pitch/yaw commands and a collective `throttle` (thrust units, before angle boost
/// or after, as given) into per-motor thrust demands inside `[lo, hi]`.
///
/// Priority as ArduCopter: roll and pitch first, then yaw, then throttle is moved (up or
/// down) so the attitude demand fits.
pub fn mix(
    f: &MixFactors,
    roll: f64,
    pitch: f64,
    yaw: f64,
    throttle: f64,
    lo: f64,
    hi: f64,
) -> ([f64; 4], MixLimits) {
    let mut limits = MixLimits::default();
    let range = (hi - lo).max(0.0);
    let (roll, pitch, yaw, throttle) = (
        finite_or_zero(roll),
        finite_or_zero(pitch),
        finite_or_zero(yaw),
        finite_or_zero(throttle),
    );
    let mut rp: [f64; 4] = std::array::from_fn(|i| roll * f.roll[i] + pitch * f.pitch[i]);
    let rp_span = span(&rp);
    let mut yaw = yaw;
    if rp_span > range {
        let k = if rp_span > 0.0 { range / rp_span } else { 0.0 };
        rp.iter_mut().for_each(|x| *x *= k);
        limits.roll_pitch = true;
        if yaw != 0.0 {
            limits.yaw = true;
        }
        yaw = 0.0;
    }
    let with_yaw = |k: f64| -> [f64; 4] {
        let mut out = rp;
        for (o, fy) in out.iter_mut().zip(f.yaw) {
            *o += k * yaw * fy;
        }
        out
    };
    let mut rpy = with_yaw(1.0);
    if span(&rpy) > range + 1e-12 {
        // span(rp + k·yaw) is convex in k with span(rp) ≤ range: bisect the largest k.
        let (mut a, mut b) = (0.0, 1.0);
        for _ in 0..30 {
            let m = 0.5 * (a + b);
            if span(&with_yaw(m)) <= range {
                a = m;
            } else {
                b = m;
            }
        }
        rpy = with_yaw(a);
        limits.yaw = true;
    }
    let min = rpy.iter().cloned().fold(f64::INFINITY, f64::min);
    let max = rpy.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let c_lo = lo - min;
    let c_hi = (hi - max).max(c_lo);
    let c = if throttle <= c_lo {
        limits.throttle_lower = true;
        c_lo
    } else if throttle > c_hi {
        limits.throttle_upper = true;
        c_hi
    } else {
        throttle
    };
    (rpy.map(|r| (c + r).clamp(lo, hi)), limits)
}

fn span(v: &[f64; 4]) -> f64 {
    let min = v.iter().cloned().fold(f64::INFINITY, f64::min);
    let max = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    max - min
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// FLU positions of the motors for an arm `l`.
    fn positions(l: f64) -> [[f64; 2]; 4] {
        let mut p = [[0.0; 2]; 4];
        for (i, (deg, _)) in QUAD_X.iter().enumerate() {
            let a = deg.to_radians();
            p[i] = [l * a.cos(), -l * a.sin()];
        }
        p
    }

    #[test]
    fn factors_produce_torques_of_the_commanded_sign_only() {
        let f = MixFactors::quad_x();
        let pos = positions(0.31);
        let k = 0.016;
        for (axis, cmd) in [
            (0usize, [1.0, 0.0, 0.0]),
            (1, [0.0, 1.0, 0.0]),
            (2, [0.0, 0.0, 1.0]),
        ] {
            let mut tau = [0.0f64; 3];
            let mut sum = 0.0;
            for i in 0..4 {
                let dt = cmd[0] * f.roll[i] + cmd[1] * f.pitch[i] + cmd[2] * f.yaw[i];
                sum += dt;
                tau[0] += pos[i][1] * dt; // τx = y·T
                tau[1] += -pos[i][0] * dt; // τy = −x·T
                tau[2] += match QUAD_X[i].1 {
                    Spin::Ccw => -k * dt,
                    Spin::Cw => k * dt,
                };
            }
            assert!(sum.abs() < 1e-12, "pure torque, no net thrust");
            for j in 0..3 {
                if j == axis {
                    assert!(tau[j] > 0.0, "axis {axis}: {tau:?}");
                } else {
                    assert!(tau[j].abs() < 1e-12, "axis {axis} leaks into {j}: {tau:?}");
                }
            }
        }
        // magnitudes normalised to 0.5
        assert!(f.roll.iter().all(|x| (x.abs() - 0.5).abs() < 1e-12));
        assert!(f.yaw.iter().all(|x| (x.abs() - 0.5).abs() < 1e-12));
    }

    #[test]
    fn attitude_has_priority_over_throttle() {
        let f = MixFactors::quad_x();
        // full throttle demand with a roll demand: collective is lowered, roll kept
        let (out, lim) = mix(&f, 0.2, 0.0, 0.0, 1.0, 0.05, 0.7);
        assert!(lim.throttle_upper && !lim.roll_pitch);
        let diff = out[2] - out[0]; // front-left minus front-right
        assert!((diff - 0.2).abs() < 1e-12, "{out:?}");
        assert!(out.iter().all(|t| *t <= 0.7 + 1e-12));
        // zero throttle: collective raised so attitude still acts
        let (out, lim) = mix(&f, 0.1, 0.0, 0.0, 0.0, 0.05, 0.7);
        assert!(lim.throttle_lower);
        assert!((out[2] - out[0] - 0.1).abs() < 1e-12);
    }

    #[test]
    fn yaw_is_cut_before_roll_and_pitch() {
        let f = MixFactors::quad_x();
        let (out, lim) = mix(&f, 0.5, 0.0, 1.0, 0.4, 0.05, 0.7);
        assert!(lim.yaw && !lim.roll_pitch);
        assert!((out[2] - out[0]).abs() > 0.49, "roll preserved: {out:?}");
    }

    #[test]
    fn thrust_curve_inverse_round_trips_and_hover_matches_the_airframe() {
        let c = ThrustCurve {
            expo: 0.65,
            spin_min: 0.15,
            spin_max: 0.95,
            batt_volt_max: 12.6,
            batt_volt_min: 9.9,
        };
        for i in 0..=100 {
            let a = i as f64 / 100.0;
            assert!((c.curve_inverse(c.curve(a)) - a).abs() < 1e-9);
        }
        // 2.4 kg on four 9.51 N (at 11.1 V) motors: per-motor thrust 5.886 N
        let t_ref = 9.51 * (12.6f64 / 11.1).powi(2);
        let hover = 2.4 * 9.81 / 4.0 / t_ref;
        let a = c.actuator(hover, c.lift_scale(11.1));
        let plant = 9.51 * c.curve(a);
        assert!((plant - 5.886).abs() < 0.01, "{plant}");
    }
}
