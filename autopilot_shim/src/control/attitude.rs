//! Attitude controller with AC_AttitudeControl's structure.
//!
//! 1. **Input shaping**: the desired Euler angles are not applied as steps. The attitude
//!    *target* moves towards them with a rate from [`sqrt_controller`] with gain
//!    `1/ATC_INPUT_TC`, its change limited by `ATC_ACCEL_x_MAX`; the resulting target rate is
//!    kept as feed-forward.
//! 2. **Angle PI**: the rotation from the estimated attitude to the target, per body axis,
//!    goes through [`sqrt_controller`] with `ATC_ANG_xxx_P` and adds the feed-forward rate
//!    and, as the thesis's ArduCopter 2.x did (`STB_RLL_P`, `STB_RLL_I`, `STB_RLL_IMAX` —
//!    its figure 2.14), the integral of the angle error times `ATC_ANG_xxx_I`, limited to
//!    ±`ATC_ANG_xxx_IMAX` (deg/s of rate demand). The integrator holds while the mixer
//!    saturates and is reset on the ground. `ATC_ANG_xxx_I` defaults to 0, ArduCopter 2.9's
//!    `STABILIZE_ROLL_I`: the P-only loop of today's ArduCopter.
//! 3. **Rate PID** per axis on the gyro ([`RatePid`]), outputs scaled by `ATC_TORQUE_SCL`.

use glam::{DQuat, DVec3, EulerRot};

use super::mixer::MixLimits;
use super::rate_pid::{PidGains, RatePid};
use super::sqrt_controller;
use crate::params::{Params, P};

/// Settings read from the `ATC_*` parameters (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeConfig {
    /// `ATC_INPUT_TC`, s.
    pub input_tc: f64,
    /// `ATC_ANG_RLL_P`, `ATC_ANG_PIT_P`, `ATC_ANG_YAW_P`.
    pub angle_p: [f64; 3],
    /// `ATC_ANG_RLL_I`, `ATC_ANG_PIT_I`, `ATC_ANG_YAW_I`, 1/s².
    pub angle_i: [f64; 3],
    /// `ATC_ANG_xxx_IMAX` in rad/s.
    pub angle_imax: [f64; 3],
    /// `ATC_ACCEL_R/P/Y_MAX` in rad/s².
    pub accel_max: [f64; 3],
    /// `ATC_RATE_FF_ENAB`.
    pub rate_ff: bool,
    /// Rate PID gains roll, pitch, yaw.
    pub rate: [PidGains; 3],
    /// `ATC_TORQUE_SCL`.
    pub torque_scale: f64,
}

impl AttitudeConfig {
    /// Read from the parameter table.
    pub fn from_params(p: &Params) -> AttitudeConfig {
        let cdeg = |x: f64| (x / 100.0).to_radians();
        let gains = |pp, i, d, ff, imax, t, e, dd| PidGains {
            p: p.v(pp),
            i: p.v(i),
            d: p.v(d),
            ff: p.v(ff),
            imax: p.v(imax),
            fltt_hz: p.v(t),
            flte_hz: p.v(e),
            fltd_hz: p.v(dd),
        };
        AttitudeConfig {
            input_tc: p.v(P::ATC_INPUT_TC),
            angle_p: [
                p.v(P::ATC_ANG_RLL_P),
                p.v(P::ATC_ANG_PIT_P),
                p.v(P::ATC_ANG_YAW_P),
            ],
            angle_i: [
                p.v(P::ATC_ANG_RLL_I),
                p.v(P::ATC_ANG_PIT_I),
                p.v(P::ATC_ANG_YAW_I),
            ],
            angle_imax: [
                p.v(P::ATC_ANG_RLL_IMAX).to_radians(),
                p.v(P::ATC_ANG_PIT_IMAX).to_radians(),
                p.v(P::ATC_ANG_YAW_IMAX).to_radians(),
            ],
            accel_max: [
                cdeg(p.v(P::ATC_ACCEL_R_MAX)),
                cdeg(p.v(P::ATC_ACCEL_P_MAX)),
                cdeg(p.v(P::ATC_ACCEL_Y_MAX)),
            ],
            rate_ff: p.v(P::ATC_RATE_FF_ENAB) >= 0.5,
            rate: [
                gains(
                    P::ATC_RAT_RLL_P,
                    P::ATC_RAT_RLL_I,
                    P::ATC_RAT_RLL_D,
                    P::ATC_RAT_RLL_FF,
                    P::ATC_RAT_RLL_IMAX,
                    P::ATC_RAT_RLL_FLTT,
                    P::ATC_RAT_RLL_FLTE,
                    P::ATC_RAT_RLL_FLTD,
                ),
                gains(
                    P::ATC_RAT_PIT_P,
                    P::ATC_RAT_PIT_I,
                    P::ATC_RAT_PIT_D,
                    P::ATC_RAT_PIT_FF,
                    P::ATC_RAT_PIT_IMAX,
                    P::ATC_RAT_PIT_FLTT,
                    P::ATC_RAT_PIT_FLTE,
                    P::ATC_RAT_PIT_FLTD,
                ),
                gains(
                    P::ATC_RAT_YAW_P,
                    P::ATC_RAT_YAW_I,
                    P::ATC_RAT_YAW_D,
                    P::ATC_RAT_YAW_FF,
                    P::ATC_RAT_YAW_IMAX,
                    P::ATC_RAT_YAW_FLTT,
                    P::ATC_RAT_YAW_FLTE,
                    P::ATC_RAT_YAW_FLTD,
                ),
            ],
            torque_scale: p.v(P::ATC_TORQUE_SCL),
        }
    }
}

/// Attitude controller state.
#[derive(Debug, Clone, PartialEq)]
pub struct AttitudeController {
    /// Target attitude, body → world (FLU → ENU).
    target: DQuat,
    /// Shaped Euler-rate target (roll, pitch, yaw rates), rad/s.
    euler_rate_target: DVec3,
    /// Last body-rate target sent to the rate loops, rad/s.
    rate_target: DVec3,
    /// Angle-error integrator per body axis (the rate it adds), rad/s.
    angle_integrator: DVec3,
    pids: [RatePid; 3],
}

impl Default for AttitudeController {
    fn default() -> Self {
        AttitudeController {
            target: DQuat::IDENTITY,
            euler_rate_target: DVec3::ZERO,
            rate_target: DVec3::ZERO,
            angle_integrator: DVec3::ZERO,
            pids: [RatePid::default(); 3],
        }
    }
}

/// Euler angles (roll, pitch, yaw), ZYX order, of a body → world quaternion.
pub fn euler(q: DQuat) -> DVec3 {
    let (yaw, pitch, roll) = q.to_euler(EulerRot::ZYX);
    DVec3::new(roll, pitch, yaw)
}

/// Body → world quaternion from (roll, pitch, yaw), ZYX order.
pub fn from_euler(rpy: DVec3) -> DQuat {
    DQuat::from_euler(EulerRot::ZYX, rpy.z, rpy.y, rpy.x)
}

fn wrap_pi(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let mut x = a % t;
    if x > std::f64::consts::PI {
        x -= t;
    } else if x < -std::f64::consts::PI {
        x += t;
    }
    x
}

/// Euler rates → body rates at Euler angles `e` (ZYX).
fn euler_rate_to_body(e: DVec3, r: DVec3) -> DVec3 {
    let (sr, cr) = e.x.sin_cos();
    let (sp, cp) = e.y.sin_cos();
    DVec3::new(
        r.x - sp * r.z,
        cr * r.y + sr * cp * r.z,
        -sr * r.y + cr * cp * r.z,
    )
}

/// Limit a rate change to `accel·dt` (ArduPilot `input_shaping_ang_vel`).
fn shape_rate(current: f64, desired: f64, accel_max: f64, dt: f64) -> f64 {
    if accel_max > 0.0 {
        let d = accel_max * dt;
        desired.clamp(current - d, current + d)
    } else {
        desired
    }
}

impl AttitudeController {
    /// Current attitude target (body → world).
    pub fn target(&self) -> DQuat {
        self.target
    }

    /// Last body-rate target, rad/s.
    pub fn rate_target(&self) -> DVec3 {
        self.rate_target
    }

    /// Put the target at `attitude` (level it if `level`) and zero the shaped rates — used
    /// while on the ground and on mode entry.
    pub fn reset_target(&mut self, attitude: DQuat, level: bool) {
        let mut e = euler(attitude);
        if level {
            e.x = 0.0;
            e.y = 0.0;
        }
        self.target = from_euler(e);
        self.euler_rate_target = DVec3::ZERO;
    }

    /// Decay the rate integrators and the angle integrator (on the ground, as ArduCopter's
    /// `relax_attitude_controllers`; 2.x reset its stabilize I on the ground too).
    pub fn relax_integrators(&mut self, factor: f64) {
        self.pids.iter_mut().for_each(|p| p.relax(factor));
        self.angle_integrator *= factor;
    }

    /// The angle integrator's rate demand per body axis, rad/s.
    pub fn angle_integrator(&self) -> DVec3 {
        self.angle_integrator
    }

    /// Pilot-style input: roll and pitch angles (rad, FLU) and a yaw rate (rad/s).
    pub fn input_angle_and_yaw_rate(
        &mut self,
        cfg: &AttitudeConfig,
        roll: f64,
        pitch: f64,
        yaw_rate: f64,
        dt: f64,
    ) {
        let e = euler(self.target);
        if cfg.rate_ff {
            let k = 1.0 / cfg.input_tc.max(0.01);
            let dr = sqrt_controller(wrap_pi(roll - e.x), k, cfg.accel_max[0], dt);
            let dp = sqrt_controller(wrap_pi(pitch - e.y), k, cfg.accel_max[1], dt);
            self.euler_rate_target.x =
                shape_rate(self.euler_rate_target.x, dr, cfg.accel_max[0], dt);
            self.euler_rate_target.y =
                shape_rate(self.euler_rate_target.y, dp, cfg.accel_max[1], dt);
            self.euler_rate_target.z =
                shape_rate(self.euler_rate_target.z, yaw_rate, cfg.accel_max[2], dt);
            let new = e + self.euler_rate_target * dt;
            self.target = from_euler(DVec3::new(new.x, new.y, wrap_pi(new.z)));
        } else {
            self.euler_rate_target = DVec3::new(0.0, 0.0, yaw_rate);
            self.target = from_euler(DVec3::new(roll, pitch, wrap_pi(e.z + yaw_rate * dt)));
        }
    }

    /// Position-mode input: roll and pitch angles and an absolute yaw (rad).
    pub fn input_angle_and_yaw(
        &mut self,
        cfg: &AttitudeConfig,
        roll: f64,
        pitch: f64,
        yaw: f64,
        dt: f64,
    ) {
        let e = euler(self.target);
        let k = 1.0 / cfg.input_tc.max(0.01);
        let yaw_rate = sqrt_controller(wrap_pi(yaw - e.z), k, cfg.accel_max[2], dt);
        self.input_angle_and_yaw_rate(cfg, roll, pitch, yaw_rate, dt);
    }

    /// Run angle P and the rate PIDs against the estimate; returns normalised roll, pitch
    /// and yaw outputs for the mixer. `limits` are the mixer's flags from the previous loop.
    pub fn run(
        &mut self,
        cfg: &AttitudeConfig,
        attitude: DQuat,
        gyro: DVec3,
        dt: f64,
        limits: MixLimits,
    ) -> DVec3 {
        let mut q_err = attitude.inverse() * self.target;
        if q_err.w < 0.0 {
            q_err = -q_err;
        }
        let err = q_err.to_scaled_axis();
        let e_target = euler(self.target);
        let ff = q_err * euler_rate_to_body(e_target, self.euler_rate_target);
        let mut rate = DVec3::ZERO;
        let saturated = [limits.roll_pitch, limits.roll_pitch, limits.yaw];
        for i in 0..3 {
            rate[i] = sqrt_controller(err[i], cfg.angle_p[i], cfg.accel_max[i], dt) + ff[i];
            if cfg.angle_i[i] > 0.0 {
                if !saturated[i] {
                    let imax = cfg.angle_imax[i];
                    self.angle_integrator[i] = (self.angle_integrator[i]
                        + cfg.angle_i[i] * err[i] * dt)
                        .clamp(-imax, imax);
                }
                rate[i] += self.angle_integrator[i];
            }
        }
        self.rate_target = rate;
        let mut out = DVec3::ZERO;
        let lim = [limits.roll_pitch, limits.roll_pitch, limits.yaw];
        for i in 0..3 {
            out[i] =
                cfg.torque_scale * self.pids[i].update(&cfg.rate[i], rate[i], gyro[i], dt, lim[i]);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_round_trip() {
        let e = DVec3::new(0.1, -0.2, 2.5);
        let back = euler(from_euler(e));
        assert!((back - e).length() < 1e-12);
    }

    #[test]
    fn shaped_target_follows_a_first_order_lag_of_input_tc() {
        // A small step stays in the linear region of the sqrt controller: the target then
        // follows 1 − exp(−t/TC) apart from the first few ms of acceleration limiting.
        let cfg = AttitudeConfig::from_params(&Params::defaults());
        let mut c = AttitudeController::default();
        let dt = 1.0 / 400.0;
        let step = 0.05;
        let n = (cfg.input_tc / dt).round() as usize;
        for _ in 0..n {
            c.input_angle_and_yaw_rate(&cfg, step, 0.0, 0.0, dt);
        }
        let frac = euler(c.target()).x / step;
        assert!((frac - (1.0 - (-1.0f64).exp())).abs() < 0.05, "{frac}");
    }

    #[test]
    fn roll_error_commands_positive_roll_rate() {
        let cfg = AttitudeConfig::from_params(&Params::defaults());
        let mut c = AttitudeController::default();
        c.reset_target(from_euler(DVec3::new(0.1, 0.0, 0.0)), false);
        let out = c.run(
            &cfg,
            DQuat::IDENTITY,
            DVec3::ZERO,
            0.0025,
            MixLimits::default(),
        );
        assert!(
            out.x > 0.0 && out.y.abs() < 1e-9 && out.z.abs() < 1e-9,
            "{out}"
        );
        assert!((c.rate_target().x - 0.45).abs() < 1e-6);
    }
}
