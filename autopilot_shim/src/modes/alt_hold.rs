//! ALT_HOLD: sticks → lean angles and yaw rate; throttle stick → climb rate (dead zone
//! `THR_DZ`, limits `PILOT_SPEED_UP/DN`); the altitude is held when the stick is centred.

use super::{pilot_speed_down, Controllers, Ctx, Demand, YawDemand};
use crate::params::P;

/// ALT_HOLD state: the altitude target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AltHoldState {
    alt: f64,
}

impl AltHoldState {
    pub(super) fn new(c: &Ctx) -> AltHoldState {
        AltHoldState {
            alt: c.est.position.z,
        }
    }

    /// The altitude being held, m.
    pub fn altitude(&self) -> f64 {
        self.alt
    }

    pub(super) fn run(&mut self, c: &Ctx, ctl: &mut Controllers) -> Demand {
        let climb = c.pilot.climb_rate(c.p);
        if c.landed && climb <= 0.0 {
            self.alt = c.est.position.z;
            return Demand::idle(c.est);
        }
        let up = c.p.v(P::PILOT_SPEED_UP);
        let dn = pilot_speed_down(c.p) * 100.0;
        let acc = c.p.v(P::PILOT_ACCEL_Z);
        // the target moves with the stick; the controller closes on it
        self.alt += climb * c.dt;
        let lim = 1.0; // keep the target within 1 m of the vehicle (no runaway while saturated)
        self.alt = self
            .alt
            .clamp(c.est.position.z - lim, c.est.position.z + lim);
        let throttle = ctl.z(c, Some(self.alt), climb, up, dn, acc);
        let (roll, pitch) = c.pilot.lean_angles(c.p);
        Demand {
            roll,
            pitch,
            yaw: YawDemand::Rate(c.pilot.yaw_rate(c.p)),
            throttle,
            ground_idle: false,
        }
    }
}
