//! LOITER: sticks → horizontal velocity (up to `LOIT_SPEED`, in the heading frame); centred
//! sticks → hold the point where the vehicle stops. Vertical as ALT_HOLD.

use glam::{DVec2, DVec3};

use super::{pilot_speed_down, Controllers, Ctx, Demand, YawDemand};
use crate::params::P;

/// LOITER state: the held point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoiterState {
    target: DVec3,
    repositioning: bool,
}

impl LoiterState {
    pub(super) fn new(c: &Ctx) -> LoiterState {
        LoiterState {
            target: c.est.position,
            repositioning: false,
        }
    }

    /// The held point, m.
    pub fn target(&self) -> DVec3 {
        self.target
    }

    pub(super) fn run(&mut self, c: &Ctx, ctl: &mut Controllers) -> Demand {
        let climb = c.pilot.climb_rate(c.p);
        if c.landed && climb <= 0.0 {
            self.target = c.est.position;
            return Demand::idle(c.est);
        }
        let speed = c.p.v(P::LOIT_SPEED);
        let accel = c.p.v(P::LOIT_ACC_MAX);
        let (s, co) = c.yaw().sin_cos();
        // stick forward (pitch −1) → forward; stick right → right
        let fwd = -c.pilot.pitch * speed / 100.0;
        let right = c.pilot.roll * speed / 100.0;
        let vel = DVec2::new(fwd * co + right * s, fwd * s - right * co);
        let (roll, pitch) = if vel.length() > 1e-3 {
            self.repositioning = true;
            self.target.x = c.est.position.x;
            self.target.y = c.est.position.y;
            ctl.xy(c, None, vel, speed, accel)
        } else {
            if self.repositioning {
                // stop where the braking at LOIT_ACC_MAX would end
                let v = c.est.velocity.truncate();
                let stop = v * v.length() / (2.0 * accel / 100.0);
                self.target.x = c.est.position.x + stop.x;
                self.target.y = c.est.position.y + stop.y;
                self.repositioning = false;
            }
            ctl.xy(c, Some(self.target.truncate()), DVec2::ZERO, speed, accel)
        };
        self.target.z += climb * c.dt;
        self.target.z = self
            .target
            .z
            .clamp(c.est.position.z - 1.0, c.est.position.z + 1.0);
        let throttle = ctl.z(
            c,
            Some(self.target.z),
            climb,
            c.p.v(P::PILOT_SPEED_UP),
            pilot_speed_down(c.p) * 100.0,
            c.p.v(P::PILOT_ACCEL_Z),
        );
        Demand {
            roll,
            pitch,
            yaw: YawDemand::Rate(c.pilot.yaw_rate(c.p)),
            throttle,
            ground_idle: false,
        }
    }
}
