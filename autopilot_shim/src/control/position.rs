//! Position controller with AC_PosControl's structure.
//!
//! Horizontal: position error → velocity through [`sqrt_controller`] (`PSC_POSXY_P`) plus
//! the velocity feed-forward → velocity PID (`PSC_VELXY_*`) → acceleration → lean angles.
//! Vertical: altitude error → climb rate (`PSC_POSZ_P`) → acceleration (`PSC_VELZ_P`) →
//! acceleration PID (`PSC_ACCZ_*`, ArduPilot's cm/s² → permille units) + hover throttle.

use glam::DVec2;

use super::filter::lowpass_alpha;
use super::sqrt_controller;
use crate::hal::GRAVITY_MPS2;
use crate::params::{Params, P};

/// Horizontal gains and limits (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct XyConfig {
    /// `PSC_POSXY_P`, 1/s.
    pub pos_p: f64,
    /// `PSC_VELXY_P`, 1/s.
    pub vel_p: f64,
    /// `PSC_VELXY_I`, 1/s².
    pub vel_i: f64,
    /// `PSC_VELXY_D`.
    pub vel_d: f64,
    /// `PSC_VELXY_IMAX` in m/s².
    pub imax: f64,
    /// `PSC_VELXY_FLTE`, Hz.
    pub flte_hz: f64,
    /// `PSC_VELXY_FLTD`, Hz.
    pub fltd_hz: f64,
    /// Acceleration used by the position sqrt controller, m/s².
    pub accel: f64,
    /// Speed limit of the position-derived velocity, m/s.
    pub speed: f64,
    /// Lean-angle limit, rad.
    pub angle_max: f64,
}

impl XyConfig {
    /// From the table; `speed_cms`/`accel_cmss` are the mode's (e.g. `WPNAV_SPEED`).
    pub fn from_params(p: &Params, speed_cms: f64, accel_cmss: f64) -> XyConfig {
        XyConfig {
            pos_p: p.v(P::PSC_POSXY_P),
            vel_p: p.v(P::PSC_VELXY_P),
            vel_i: p.v(P::PSC_VELXY_I),
            vel_d: p.v(P::PSC_VELXY_D),
            imax: p.v(P::PSC_VELXY_IMAX) / 100.0,
            flte_hz: p.v(P::PSC_VELXY_FLTE),
            fltd_hz: p.v(P::PSC_VELXY_FLTD),
            accel: accel_cmss / 100.0,
            speed: speed_cms / 100.0,
            angle_max: (p.v(P::ANGLE_MAX) / 100.0).to_radians(),
        }
    }
}

/// Horizontal controller state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct XyController {
    integrator: DVec2,
    error: DVec2,
    derivative: DVec2,
    initialised: bool,
    last_vel_target: DVec2,
}

impl XyController {
    /// Forget the integrator and filters.
    pub fn reset(&mut self) {
        *self = XyController::default();
    }

    /// Velocity target of the last update, m/s ENU.
    pub fn velocity_target(&self) -> DVec2 {
        self.last_vel_target
    }

    /// One update; returns the horizontal acceleration demand (m/s², ENU), already limited
    /// to what `angle_max` allows. `pos_target = None` flies the velocity `vel_ff` alone.
    pub fn update(
        &mut self,
        cfg: &XyConfig,
        pos_target: Option<DVec2>,
        vel_ff: DVec2,
        pos: DVec2,
        vel: DVec2,
        dt: f64,
    ) -> DVec2 {
        let mut v_t = vel_ff;
        if let Some(pt) = pos_target {
            let e = pt - pos;
            let d = e.length();
            if d > 1e-9 {
                let v = sqrt_controller(d, cfg.pos_p, cfg.accel, dt).min(cfg.speed);
                v_t += e / d * v;
            }
        }
        self.last_vel_target = v_t;
        let err = v_t - vel;
        if !self.initialised {
            self.error = err;
            self.derivative = DVec2::ZERO;
            self.initialised = true;
        } else {
            let last = self.error;
            self.error += lowpass_alpha(cfg.flte_hz, dt) * (err - self.error);
            let d_new = (self.error - last) / dt.max(1e-6);
            self.derivative += lowpass_alpha(cfg.fltd_hz, dt) * (d_new - self.derivative);
        }
        let accel_max = GRAVITY_MPS2 * cfg.angle_max.tan();
        let unlimited = self.error * cfg.vel_p + self.integrator + self.derivative * cfg.vel_d;
        // integrate only while the demand is not limited, or when it unwinds
        let di = self.error * cfg.vel_i * dt;
        if unlimited.length() < accel_max || di.dot(self.integrator) < 0.0 {
            self.integrator = (self.integrator + di).clamp_length_max(cfg.imax);
        }
        let a = self.error * cfg.vel_p + self.integrator + self.derivative * cfg.vel_d;
        a.clamp_length_max(accel_max)
    }
}

/// Lean angles (roll, pitch; FLU, rad) that produce horizontal acceleration `accel` (ENU)
/// at heading `yaw` (AC_PosControl `accel_to_lean_angles`).
///
/// ```
/// use autopilot_shim::control::position::accel_to_lean_angles;
/// // heading east (yaw 0), accelerate east at g·tan(10°): nose down 10°
/// let a = 9.80665 * 10f64.to_radians().tan();
/// let (roll, pitch) = accel_to_lean_angles(glam::DVec2::new(a, 0.0), 0.0);
/// assert!(roll.abs() < 1e-12 && (pitch - 10f64.to_radians()).abs() < 1e-12);
/// ```
pub fn accel_to_lean_angles(accel: DVec2, yaw: f64) -> (f64, f64) {
    let (s, c) = yaw.sin_cos();
    let fwd = accel.x * c + accel.y * s;
    let left = -accel.x * s + accel.y * c;
    let pitch = (fwd / GRAVITY_MPS2).atan();
    let roll = (-left * pitch.cos() / GRAVITY_MPS2).atan();
    (roll, pitch)
}

/// Vertical gains and limits (SI except the ArduPilot-unit accel PID).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZConfig {
    /// `PSC_POSZ_P`.
    pub pos_p: f64,
    /// `PSC_VELZ_P`.
    pub vel_p: f64,
    /// `PSC_VELZ_I`.
    pub vel_i: f64,
    /// `PSC_ACCZ_P` (permille per cm/s²).
    pub acc_p: f64,
    /// `PSC_ACCZ_I`.
    pub acc_i: f64,
    /// `PSC_ACCZ_D`.
    pub acc_d: f64,
    /// `PSC_ACCZ_IMAX`, permille.
    pub acc_imax: f64,
    /// `PSC_ACCZ_FLTE`, Hz.
    pub acc_flte_hz: f64,
    /// Climb-rate limit, m/s (positive).
    pub speed_up: f64,
    /// Descent-rate limit, m/s (positive).
    pub speed_down: f64,
    /// Vertical acceleration of the altitude sqrt controller, m/s².
    pub accel: f64,
}

impl ZConfig {
    /// From the table with the mode's speed limits (cm/s) and acceleration (cm/s²).
    pub fn from_params(p: &Params, up_cms: f64, down_cms: f64, accel_cmss: f64) -> ZConfig {
        ZConfig {
            pos_p: p.v(P::PSC_POSZ_P),
            vel_p: p.v(P::PSC_VELZ_P),
            vel_i: p.v(P::PSC_VELZ_I),
            acc_p: p.v(P::PSC_ACCZ_P),
            acc_i: p.v(P::PSC_ACCZ_I),
            acc_d: p.v(P::PSC_ACCZ_D),
            acc_imax: p.v(P::PSC_ACCZ_IMAX),
            acc_flte_hz: p.v(P::PSC_ACCZ_FLTE),
            speed_up: up_cms / 100.0,
            speed_down: down_cms / 100.0,
            accel: accel_cmss / 100.0,
        }
    }
}

/// Vertical controller state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ZController {
    vel_integrator: f64,
    acc_error: f64,
    acc_last_error: f64,
    acc_integrator: f64,
    initialised: bool,
    last_vel_target: f64,
}

impl ZController {
    /// Forget filters; start the throttle integrator at `integrator` (thrust units).
    pub fn reset(&mut self, integrator: f64) {
        *self = ZController::default();
        self.acc_integrator = integrator * 1000.0;
    }

    /// Accel-PID integrator in thrust units.
    pub fn throttle_integrator(&self) -> f64 {
        self.acc_integrator / 1000.0
    }

    /// Climb-rate target of the last update, m/s.
    pub fn velocity_target(&self) -> f64 {
        self.last_vel_target
    }

    /// One update; returns collective thrust demand (thrust units, before angle boost).
    ///
    /// `alt_target = None` flies `climb_ff` alone. `accel_up` is the estimated vertical
    /// inertial acceleration, `hover` the hover thrust; `limit_up`/`limit_down` are the
    /// mixer's throttle saturation flags (they stop the integrator winding further).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        cfg: &ZConfig,
        alt_target: Option<f64>,
        climb_ff: f64,
        alt: f64,
        climb: f64,
        accel_up: f64,
        hover: f64,
        dt: f64,
        limit_up: bool,
        limit_down: bool,
    ) -> f64 {
        let mut v_t = climb_ff;
        if let Some(zt) = alt_target {
            v_t += sqrt_controller(zt - alt, cfg.pos_p, cfg.accel, dt);
        }
        v_t = v_t.clamp(-cfg.speed_down, cfg.speed_up);
        self.last_vel_target = v_t;
        let ve = v_t - climb;
        if !(limit_up && ve > 0.0 || limit_down && ve < 0.0) {
            self.vel_integrator = (self.vel_integrator + ve * cfg.vel_i * dt).clamp(-5.0, 5.0);
        }
        let a_target = ve * cfg.vel_p + self.vel_integrator;
        // ArduPilot units from here: cm/s² in, permille out
        let e_cm = (a_target - accel_up) * 100.0;
        if !self.initialised {
            self.acc_error = e_cm;
            self.acc_last_error = e_cm;
            self.initialised = true;
        } else {
            self.acc_last_error = self.acc_error;
            self.acc_error += lowpass_alpha(cfg.acc_flte_hz, dt) * (e_cm - self.acc_error);
        }
        let di = self.acc_error * cfg.acc_i * dt;
        let blocked = limit_up && di > 0.0 || limit_down && di < 0.0;
        if !blocked {
            self.acc_integrator = (self.acc_integrator + di).clamp(-cfg.acc_imax, cfg.acc_imax);
        }
        let d = (self.acc_error - self.acc_last_error) / dt.max(1e-6);
        let out = self.acc_error * cfg.acc_p + self.acc_integrator + d * cfg.acc_d;
        hover + out * 0.001
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lean_angles_point_the_thrust_along_the_demanded_acceleration() {
        // heading north (yaw 90° in ENU), accelerate east = to the right: roll right (+)
        let (roll, pitch) = accel_to_lean_angles(DVec2::new(1.0, 0.0), std::f64::consts::FRAC_PI_2);
        assert!(roll > 0.0 && pitch.abs() < 1e-12);
        assert!((roll - (1.0 / GRAVITY_MPS2).atan()).abs() < 1e-12);
    }

    #[test]
    fn altitude_hold_at_rest_outputs_hover() {
        let p = Params::defaults();
        let cfg = ZConfig::from_params(&p, 250.0, 150.0, 100.0);
        let mut z = ZController::default();
        let out = z.update(
            &cfg,
            Some(5.0),
            0.0,
            5.0,
            0.0,
            0.0,
            0.42,
            0.0025,
            false,
            false,
        );
        assert!((out - 0.42).abs() < 1e-12);
        // 1 m low: climb target POSZ_P·1 → accel 5·1 m/s² → 0.5·500 cm/s² permille = +0.25
        let out = ZController::default().update(
            &cfg,
            Some(6.0),
            0.0,
            5.0,
            0.0,
            0.0,
            0.42,
            0.0,
            false,
            false,
        );
        let v = sqrt_controller(1.0, 1.0, 1.0, 0.0);
        assert!(
            (out - (0.42 + v * 5.0 * 100.0 * 0.5 * 0.001)).abs() < 1e-9,
            "{out}"
        );
    }

    #[test]
    fn xy_demand_is_limited_by_angle_max() {
        let p = Params::defaults();
        let cfg = XyConfig::from_params(&p, 1000.0, 250.0);
        let mut c = XyController::default();
        let a = c.update(
            &cfg,
            None,
            DVec2::new(100.0, 0.0),
            DVec2::ZERO,
            DVec2::ZERO,
            0.0025,
        );
        assert!((a.length() - GRAVITY_MPS2 * 30f64.to_radians().tan()).abs() < 1e-9);
    }
}
