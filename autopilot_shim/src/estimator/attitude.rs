//! Complementary attitude filter (Mahony form, proportional correction plus gyro-bias
//! integral).

use glam::{DQuat, DVec3};

use crate::hal::GRAVITY_MPS2;

/// History of the integrated specific force: 0.75 s at 400 Hz.
const HISTORY: usize = 300;
/// Shortest interval between the two fixes compared, s.
const BASELINE_S: f64 = 0.5;

/// Attitude filter state.
///
/// With a fix, the correction compares like with like: the velocity change the fix saw
/// between two of its (delayed) measurement times, plus gravity, against the specific force
/// the accelerometer integrated (rotated to world) over exactly that interval — ArduPilot
/// DCM's GPS acceleration compensation. Their misalignment is the attitude error (roll,
/// pitch, and yaw when accelerating horizontally). Without a fix, the specific force is
/// compared with gravity alone, 20× more slowly.
#[derive(Debug, Clone, PartialEq)]
pub struct AttitudeFilter {
    q: DQuat,
    gyro_bias: DVec3,
    initialised: bool,
    cum_sf: DVec3,
    hist: Vec<(u64, DVec3)>,
    head: usize,
    last_fix: Option<(u64, DVec3, DVec3)>,
    err_world: DVec3,
    initial_yaw: f64,
}

impl Default for AttitudeFilter {
    fn default() -> Self {
        AttitudeFilter {
            q: DQuat::IDENTITY,
            gyro_bias: DVec3::ZERO,
            initialised: false,
            cum_sf: DVec3::ZERO,
            hist: vec![(0, DVec3::ZERO); HISTORY],
            head: 0,
            last_fix: None,
            err_world: DVec3::ZERO,
            initial_yaw: 0.0,
        }
    }
}

impl AttitudeFilter {
    /// Body → world attitude.
    pub fn attitude(&self) -> DQuat {
        self.q
    }

    /// Whether the first accelerometer sample has levelled the filter.
    pub fn initialised(&self) -> bool {
        self.initialised
    }

    /// Replace the heading (ENU yaw, rad), keeping roll and pitch.
    pub fn set_yaw(&mut self, yaw: f64) {
        use crate::control::attitude::{euler, from_euler};
        self.initial_yaw = yaw;
        let mut e = euler(self.q);
        e.z = yaw;
        self.q = from_euler(e);
    }

    /// Estimated gyro bias, rad/s.
    pub fn gyro_bias(&self) -> DVec3 {
        self.gyro_bias
    }

    fn cum_at(&self, t: u64) -> Option<DVec3> {
        for k in 0..HISTORY {
            let i = (self.head + HISTORY - 1 - k) % HISTORY;
            let (ht, c) = self.hist[i];
            if ht != 0 && ht <= t {
                return Some(c);
            }
        }
        None
    }

    /// One step at `now_us`. `fix` is a new fix's (measurement time, velocity) if any;
    /// `fix_fresh` says fixes are arriving.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        gyro: DVec3,
        accel: DVec3,
        fix: Option<(u64, DVec3)>,
        fix_fresh: bool,
        now_us: u64,
        tc: f64,
        dt: f64,
    ) {
        if !self.initialised {
            if accel.length() > 0.5 * GRAVITY_MPS2 {
                // roll/pitch from gravity, heading as set (default 0)
                let roll = accel.y.atan2(accel.z);
                let pitch = (-accel.x).atan2((accel.y * accel.y + accel.z * accel.z).sqrt());
                self.q = super::super::control::attitude::from_euler(DVec3::new(
                    roll,
                    pitch,
                    self.initial_yaw,
                ));
                self.initialised = true;
            }
            return;
        }
        let f_world = self.q * accel;
        self.cum_sf += f_world * dt;
        self.hist[self.head] = (now_us.max(1), self.cum_sf);
        self.head = (self.head + 1) % HISTORY;
        let g = DVec3::new(0.0, 0.0, GRAVITY_MPS2);
        if let Some((t, v)) = fix {
            if let Some(c) = self.cum_at(t) {
                match self.last_fix {
                    Some((t0, v0, c0)) if t > t0 => {
                        let span = (t - t0) as f64 * 1e-6;
                        if span >= BASELINE_S {
                            if span < 1.5 {
                                let sf_imu = (c - c0) / span;
                                let sf_fix = (v - v0) / span + g;
                                self.err_world =
                                    sf_imu.normalize_or_zero().cross(sf_fix.normalize_or_zero());
                            }
                            self.last_fix = Some((t, v, c));
                        }
                    }
                    _ => self.last_fix = Some((t, v, c)),
                }
            }
        }
        if !fix_fresh {
            self.last_fix = None;
            self.err_world = DVec3::ZERO;
        }
        let kp = 1.0 / tc.max(0.05);
        let n = accel.length();
        let corr = if fix_fresh {
            let e = self.q.inverse() * self.err_world;
            // the held error shrinks as the correction is applied
            self.err_world *= 1.0 - (kp * dt).min(1.0);
            let ki = kp * kp * 0.05;
            self.gyro_bias = (self.gyro_bias - e * ki * dt).clamp_length_max(0.1);
            e * kp
        } else if n > 0.5 * GRAVITY_MPS2 && n < 1.5 * GRAVITY_MPS2 {
            let e = f_world.normalize_or_zero().cross(DVec3::Z);
            self.q.inverse() * e * (0.05 * kp)
        } else {
            DVec3::ZERO
        };
        let w = gyro - self.gyro_bias + corr;
        let dq = DQuat::from_scaled_axis(w * dt);
        self.q = (self.q * dq).normalize();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::attitude::{euler, from_euler};

    #[test]
    fn levels_from_a_tilted_start_and_integrates_the_gyro() {
        let mut f = AttitudeFilter::default();
        // tilted 10° roll, at rest: specific force = R^T·(0,0,g)
        let truth = from_euler(DVec3::new(10f64.to_radians(), 0.0, 0.0));
        let acc = truth.inverse() * DVec3::new(0.0, 0.0, GRAVITY_MPS2);
        f.update(DVec3::ZERO, acc, None, false, 2500, 2.0, 0.0025);
        assert!((euler(f.attitude()).x - 10f64.to_radians()).abs() < 1e-9);
        // a pure yaw rotation at 1 rad/s for 1 s (accel along z stays)
        let mut f = AttitudeFilter::default();
        let up = DVec3::new(0.0, 0.0, GRAVITY_MPS2);
        f.update(DVec3::ZERO, up, None, false, 2500, 2.0, 0.0025);
        for _ in 0..400 {
            f.update(
                DVec3::new(0.0, 0.0, 1.0),
                up,
                None,
                false,
                2500,
                2.0,
                0.0025,
            );
        }
        assert!((euler(f.attitude()).z - 1.0).abs() < 1e-6);
    }

    #[test]
    fn accelerometer_pulls_out_a_roll_error() {
        let mut f = AttitudeFilter::default();
        let up = DVec3::new(0.0, 0.0, GRAVITY_MPS2);
        f.update(DVec3::ZERO, up, None, true, 2500, 1.0, 0.0025);
        // inject a 5° roll error through a gyro pulse, then let it converge for 10 TC with a
        // fix at rest every 0.1 s
        for k in 0..40u64 {
            let w = DVec3::new(5f64.to_radians() * 10.0, 0.0, 0.0);
            f.update(w, up, None, true, 5000 + k * 2500, 1.0, 0.0025);
        }
        assert!(euler(f.attitude()).x > 4f64.to_radians());
        for k in 0..4000u64 {
            let t = 200_000 + k * 2500;
            let fix = (k % 40 == 0).then_some((t - 50_000, DVec3::ZERO));
            f.update(DVec3::ZERO, up, fix, true, t, 1.0, 0.0025);
        }
        assert!(
            euler(f.attitude()).x.abs() < 0.5f64.to_radians(),
            "{}",
            euler(f.attitude()).x
        );
    }
}
