//! State estimation: what the autopilot believes about its attitude, position and velocity.
//!
//! * [`attitude`]: complementary filter (Mahony form). The gyro is integrated; the specific
//!   force integrated over the interval between two fixes, compared with the fix's velocity
//!   change plus gravity over the same interval, pulls roll and pitch (and, while
//!   accelerating horizontally, yaw) back with time constant `EST_ATT_TC`; without a fix it
//!   is compared with gravity alone, 20× more slowly (nothing then separates acceleration
//!   from tilt). There is no magnetometer: the initial heading
//!   is taken as 0 (body x along world east, ENU yaw 0) unless set with
//!   [`Estimator::set_heading`] (`Autopilot::set_heading`), the stand-in for a compass.
//! * [`inertial`]: per-axis third-order complementary filter (ArduPilot's pre-EKF
//!   AP_InertialNav): accelerometer rotated to ENU drives position and velocity; the position
//!   fix corrects x/y (its latency undone with a history of past estimates), the barometer
//!   corrects z (the fix's z where no baro is fitted), the fix velocity corrects velocity.
//!   An accelerometer bias per axis is estimated. Time constants `EST_POS_TC`, `EST_ALT_TC`.
//! * Rangefinder: range × cos(tilt) = height above the ground below, when 0.15–6 m and the
//!   tilt is under 45°, held for 0.5 s between readings; used by LAND and the land detector, not fused into altitude.

pub mod attitude;
pub mod inertial;

use glam::{DQuat, DVec3};

use crate::control::filter::lowpass_alpha;
use crate::hal::{SensorInput, GRAVITY_MPS2};
use crate::params::{Params, P};

/// How long a fix stays usable, s: older and position modes lose their position.
pub const FIX_TIMEOUT_S: f64 = 1.0;
/// A rangefinder reading stays valid this long, µs (the sensor may run slower than the loop).
pub const RANGEFINDER_TIMEOUT_US: u64 = 500_000;
/// Valid rangefinder window, m.
pub const RANGEFINDER_RANGE_M: (f64, f64) = (0.15, 6.0);

/// Snapshot of the estimate (world ENU, body FLU).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Body → world attitude.
    pub attitude: DQuat,
    /// Body rates from the gyro, rad/s.
    pub gyro: DVec3,
    /// Position, m, in the fix's frame (z from the barometer, aligned to the fix at start).
    pub position: DVec3,
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Inertial (non-gravitational) acceleration, m/s², world, low-passed.
    pub accel: DVec3,
    /// Height above the ground below from the rangefinder, m, when healthy.
    pub rangefinder_alt: Option<f64>,
    /// A fix arrived within [`FIX_TIMEOUT_S`] and the horizontal filter has converged.
    pub position_ok: bool,
    /// The attitude has been initialised.
    pub attitude_ok: bool,
}

/// The estimator.
#[derive(Debug, Clone)]
pub struct Estimator {
    att: attitude::AttitudeFilter,
    nav: inertial::InertialNav,
    accel_lp: DVec3,
    rangefinder: Option<(u64, f64)>,
    last_fix_us: Option<u64>,
    fixes_seen: u32,
    last_baro_us: Option<u64>,
    z_offset: Option<f64>,
    offset_samples: u32,
    last_baro_m: Option<f64>,
    last_time_us: Option<u64>,
    gyro: DVec3,
}

impl Default for Estimator {
    fn default() -> Self {
        Estimator {
            att: attitude::AttitudeFilter::default(),
            nav: inertial::InertialNav::new(),
            accel_lp: DVec3::ZERO,
            rangefinder: None,
            last_fix_us: None,
            fixes_seen: 0,
            last_baro_us: None,
            z_offset: None,
            offset_samples: 0,
            last_baro_m: None,
            last_time_us: None,
            gyro: DVec3::ZERO,
        }
    }
}

fn finite3(v: [f64; 3]) -> Option<DVec3> {
    let d = DVec3::from_array(v);
    d.is_finite().then_some(d)
}

impl Estimator {
    /// Feed one loop of sensor data; `dt` is the loop period.
    pub fn update(&mut self, p: &Params, input: &SensorInput, dt: f64) {
        let now = input.time_us;
        self.last_time_us = Some(now);
        let (Some(gyro), Some(accel)) = (finite3(input.gyro_rps), finite3(input.accel_mps2)) else {
            return; // a corrupt IMU sample: coast on the previous estimate
        };
        self.gyro = gyro;
        let fix = input.position_fix.filter(|f| {
            finite3(f.position_m).is_some()
                && finite3(f.velocity_mps).is_some()
                && f.measured_at_us <= now
        });
        let fix_fresh = fix.is_some()
            || self
                .last_fix_us
                .is_some_and(|t| (now.saturating_sub(t) as f64) * 1e-6 < FIX_TIMEOUT_S);
        let fix_vel = fix.map(|f| (f.measured_at_us, DVec3::from_array(f.velocity_mps)));
        self.att
            .update(gyro, accel, fix_vel, fix_fresh, now, p.v(P::EST_ATT_TC), dt);
        let q = self.att.attitude();
        let f_world = q * accel;
        let a_inertial = f_world - DVec3::new(0.0, 0.0, GRAVITY_MPS2);
        self.accel_lp += lowpass_alpha(10.0, dt) * (a_inertial - self.accel_lp);

        // measurements
        let baro = input.baro_altitude_m.filter(|b| b.is_finite());
        if let Some(b) = baro {
            self.last_baro_m = Some(b);
        }
        if let Some(f) = &fix {
            // baro (above home) → fix frame: running mean of (fix z − baro) over the first
            // 50 fixes, then a slow (200-fix) average that follows baro drift
            if let Some(b) = self.last_baro_m {
                let d = f.position_m[2] - b;
                self.offset_samples = (self.offset_samples + 1).min(200);
                let k = 1.0 / f64::from(self.offset_samples.clamp(1, 50));
                let k = if self.offset_samples >= 50 {
                    1.0 / 200.0
                } else {
                    k
                };
                let o = self.z_offset.get_or_insert(d);
                *o += k * (d - *o);
            }
            self.last_fix_us = Some(now);
            self.fixes_seen = self.fixes_seen.saturating_add(1);
        }
        if baro.is_some() {
            self.last_baro_us = Some(now);
        }
        let baro_fresh = self
            .last_baro_us
            .is_some_and(|t| now.saturating_sub(t) < 500_000);
        let z_meas = match (baro, fix) {
            (Some(b), _) => Some(b + self.z_offset.unwrap_or(0.0)),
            (None, Some(f)) if !baro_fresh => Some(f.position_m[2]),
            _ => None,
        };
        self.nav.update(
            a_inertial,
            fix.as_ref(),
            z_meas,
            now,
            p.v(P::EST_POS_TC),
            p.v(P::EST_ALT_TC),
            dt,
        );

        // rangefinder → height above ground
        let tilt_cos = (q * DVec3::Z).z;
        if let Some(r) = input.rangefinder_m {
            let ok = r.is_finite()
                && r >= RANGEFINDER_RANGE_M.0
                && r <= RANGEFINDER_RANGE_M.1
                && tilt_cos > std::f64::consts::FRAC_1_SQRT_2;
            self.rangefinder = ok.then_some((now, r * tilt_cos));
        }
    }

    /// Align the heading to an external reference (ENU yaw, rad): the stand-in for a
    /// compass, which this sensor set lacks.
    pub fn set_heading(&mut self, yaw: f64) {
        if yaw.is_finite() {
            self.att.set_yaw(yaw);
        }
    }

    /// Current estimate.
    pub fn estimate(&self) -> Estimate {
        let now = self.last_time_us.unwrap_or(0);
        let fresh = self
            .last_fix_us
            .is_some_and(|t| (now.saturating_sub(t) as f64) * 1e-6 < FIX_TIMEOUT_S);
        Estimate {
            attitude: self.att.attitude(),
            gyro: self.gyro,
            position: self.nav.position(),
            velocity: self.nav.velocity(),
            accel: self.accel_lp,
            rangefinder_alt: self
                .rangefinder
                .filter(|(t, _)| now.saturating_sub(*t) < RANGEFINDER_TIMEOUT_US)
                .map(|(_, h)| h),
            position_ok: fresh && self.fixes_seen >= 3,
            attitude_ok: self.att.initialised(),
        }
    }

    /// Time since the last fix in seconds (`None` if never).
    pub fn fix_age_s(&self) -> Option<f64> {
        let now = self.last_time_us?;
        self.last_fix_us
            .map(|t| now.saturating_sub(t) as f64 * 1e-6)
    }
}
