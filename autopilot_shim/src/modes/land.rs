//! LAND with ArduCopter's descent profile (`land_run_vertical_control`): the descent rate is
//! the square-root-controller rate towards `LAND_ALT_LOW`, clamped between
//! `LAND_SPEED_HIGH` (or `WPNAV_SPEED_DN`) and `LAND_SPEED` — fast high up, a smooth
//! slow-down into the final `LAND_SPEED` (50 cm/s) descent. Height above ground is the
//! rangefinder's when healthy, else height above home. With a position estimate the
//! horizontal position is held; without one the vehicle lands level in place. When the
//! descent stalls within 1 m of the ground the collective is cut (touchdown).

use glam::{DVec2, DVec3};

use super::{Controllers, Ctx, Demand, YawDemand};
use crate::control::sqrt_controller;
use crate::params::P;

/// LAND state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandState {
    xy: Option<DVec2>,
    heading: f64,
    climb_target: f64,
    stalled_s: f64,
    throttle_scale: f64,
}

/// Touchdown suspicion: descending demanded (below this climb rate, m/s) …
const TOUCHDOWN_DEMAND: f64 = -0.3;
/// … but the vehicle is not moving down (above this, m/s) …
const TOUCHDOWN_STALL: f64 = -0.2;
/// … for this long (s), within this height above ground (m).
const TOUCHDOWN_TIME_S: f64 = 0.2;
const TOUCHDOWN_HEIGHT_M: f64 = 1.0;
/// Rate at which the collective is then cut, per second.
const TOUCHDOWN_CUT_PER_S: f64 = 3.0;

/// LAND descent rate (m/s, negative down) at height `hag` above ground.
pub fn land_descent_rate(p: &crate::params::Params, hag: f64, dt: f64) -> f64 {
    let high = if p.v(P::LAND_SPEED_HIGH) > 0.0 {
        p.v(P::LAND_SPEED_HIGH)
    } else {
        p.v(P::WPNAV_SPEED_DN)
    } / 100.0;
    let low = p.v(P::LAND_SPEED) / 100.0;
    let alt_low = (p.v(P::LAND_ALT_LOW) / 100.0).max(1.0);
    let rate = sqrt_controller(
        alt_low - hag,
        p.v(P::PSC_POSZ_P),
        p.v(P::WPNAV_ACCEL_Z) / 100.0,
        dt,
    );
    rate.clamp(-high.max(low), -low)
}

impl LandState {
    pub(super) fn new(c: &Ctx) -> LandState {
        LandState {
            xy: c.est.position_ok.then(|| c.est.position.truncate()),
            heading: c.yaw(),
            climb_target: 0.0,
            stalled_s: 0.0,
            throttle_scale: 1.0,
        }
    }

    /// Landing point (x, y) if the position is held; z is not controlled in LAND and is
    /// reported as NaN.
    pub fn target(&self) -> Option<DVec3> {
        self.xy.map(|p| DVec3::new(p.x, p.y, f64::NAN))
    }

    /// Whether the horizontal position is held (false: landing level in place).
    pub fn holds_position(&self) -> bool {
        self.xy.is_some()
    }

    /// Drop the horizontal hold (the position estimate was lost).
    pub fn release_position(&mut self) {
        self.xy = None;
    }

    pub(super) fn run(&mut self, c: &Ctx, ctl: &mut Controllers) -> Demand {
        if c.landed {
            return Demand::idle(c.est);
        }
        if !c.est.position_ok {
            self.xy = None;
        }
        let (roll, pitch) = match self.xy {
            Some(p) => ctl.xy(
                c,
                Some(p),
                DVec2::ZERO,
                c.p.v(P::WPNAV_SPEED),
                c.p.v(P::WPNAV_ACCEL),
            ),
            None => (0.0, 0.0),
        };
        let want = land_descent_rate(c.p, c.height_above_ground(), c.dt);
        // the climb-rate demand changes at most at WPNAV_ACCEL_Z
        let a = c.p.v(P::WPNAV_ACCEL_Z) / 100.0 * c.dt;
        self.climb_target += (want - self.climb_target).clamp(-a, a);
        let throttle = ctl.z(
            c,
            None,
            self.climb_target,
            c.p.v(P::WPNAV_SPEED_UP),
            c.p.v(P::WPNAV_SPEED_DN).max(c.p.v(P::LAND_SPEED_HIGH)),
            c.p.v(P::WPNAV_ACCEL_Z),
        );
        // On the ground the descent stalls; cut the collective so the motors reach their
        // lower limit quickly and the land detector can run (ArduCopter gets there by the
        // accel-PID integrator alone, which takes 1–2 s longer on this airframe).
        let stalled = self.climb_target < TOUCHDOWN_DEMAND
            && c.est.velocity.z > TOUCHDOWN_STALL
            && c.height_above_ground() < TOUCHDOWN_HEIGHT_M;
        self.stalled_s = if stalled { self.stalled_s + c.dt } else { 0.0 };
        if self.stalled_s >= TOUCHDOWN_TIME_S || c.maybe_landed {
            self.throttle_scale = (self.throttle_scale - TOUCHDOWN_CUT_PER_S * c.dt).max(0.0);
        } else {
            self.throttle_scale = (self.throttle_scale + TOUCHDOWN_CUT_PER_S * c.dt).min(1.0);
        }
        Demand {
            roll,
            pitch,
            yaw: YawDemand::Heading(self.heading),
            throttle: throttle * self.throttle_scale,
            ground_idle: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    #[test]
    fn descent_profile_is_fast_high_and_land_speed_low() {
        let p = Params::defaults();
        assert!((land_descent_rate(&p, 50.0, 0.0025) + 1.5).abs() < 1e-9);
        assert!((land_descent_rate(&p, 3.0, 0.0025) + 0.5).abs() < 1e-9);
        assert!((land_descent_rate(&p, 0.3, 0.0025) + 0.5).abs() < 1e-9);
        let mid = land_descent_rate(&p, 11.2, 0.0025);
        assert!(mid < -0.5 && mid > -1.5, "{mid}");
    }
}
