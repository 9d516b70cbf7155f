//! Inertial navigation: third-order complementary filter per axis (position, velocity,
//! accelerometer bias), gains `3/τ`, `3/τ²`, `1/τ³` as ArduPilot's AP_InertialNav.

use glam::DVec3;

use crate::hal::PositionFix;

/// History length for latency compensation: 0.5 s at 400 Hz.
const HISTORY: usize = 200;

/// Filter state.
#[derive(Debug, Clone)]
pub struct InertialNav {
    pos: DVec3,
    vel: DVec3,
    bias: DVec3,
    pos_err: DVec3,
    vel_err: DVec3,
    have_xy: bool,
    have_z: bool,
    /// ring buffer of (time_us, position, velocity)
    hist: Vec<(u64, DVec3, DVec3)>,
    head: usize,
}

impl InertialNav {
    /// A filter at the origin, waiting for its first measurements.
    pub fn new() -> InertialNav {
        InertialNav {
            pos: DVec3::ZERO,
            vel: DVec3::ZERO,
            bias: DVec3::ZERO,
            pos_err: DVec3::ZERO,
            vel_err: DVec3::ZERO,
            have_xy: false,
            have_z: false,
            hist: vec![(0, DVec3::ZERO, DVec3::ZERO); HISTORY],
            head: 0,
        }
    }

    /// Position estimate, m.
    pub fn position(&self) -> DVec3 {
        self.pos
    }

    /// Velocity estimate, m/s.
    pub fn velocity(&self) -> DVec3 {
        self.vel
    }

    fn history_at(&self, t: u64) -> Option<(DVec3, DVec3)> {
        // newest first
        for k in 0..HISTORY {
            let i = (self.head + HISTORY - 1 - k) % HISTORY;
            let (ht, p, v) = self.hist[i];
            if ht != 0 && ht <= t {
                return Some((p, v));
            }
        }
        None
    }

    /// One step with world inertial acceleration `accel` and any new measurements.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        accel: DVec3,
        fix: Option<&PositionFix>,
        z_meas: Option<f64>,
        now_us: u64,
        tc_xy: f64,
        tc_z: f64,
        dt: f64,
    ) {
        if let Some(f) = fix {
            let p = DVec3::from_array(f.position_m);
            let v = DVec3::from_array(f.velocity_mps);
            if !self.have_xy {
                self.pos.x = p.x;
                self.pos.y = p.y;
                self.vel.x = v.x;
                self.vel.y = v.y;
                self.have_xy = true;
            }
            let (hp, hv) = self
                .history_at(f.measured_at_us)
                .unwrap_or((self.pos, self.vel));
            self.pos_err.x = p.x - hp.x;
            self.pos_err.y = p.y - hp.y;
            self.vel_err = v - hv;
        }
        if let Some(z) = z_meas {
            if !self.have_z {
                self.pos.z = z;
                self.have_z = true;
            }
            self.pos_err.z = z - self.pos.z;
        }
        let tc = DVec3::new(tc_xy, tc_xy, tc_z).max(DVec3::splat(0.05));
        let k1 = 3.0 / tc;
        let k2 = 3.0 / (tc * tc);
        let k3 = 1.0 / (tc * tc * tc);
        // corrections act on the held innovation; velocity innovation corrects velocity
        let kv = DVec3::new(
            1.0 / tc_xy.max(0.05),
            1.0 / tc_xy.max(0.05),
            0.5 / tc_z.max(0.05),
        );
        self.bias -= self.pos_err * k3 * dt;
        self.bias = self.bias.clamp(DVec3::splat(-2.0), DVec3::splat(2.0));
        let a = accel - self.bias;
        let dv = self.pos_err * k2 * dt + self.vel_err * kv * dt;
        let dp = self.pos_err * k1 * dt;
        self.vel += a * dt + dv;
        self.pos += self.vel * dt + dp;
        // the innovation decays as the corrections apply it (keeps the hold from overshooting)
        self.pos_err -= dp;
        self.vel_err -= self.vel_err * (kv * dt);
        self.head = (self.head + 1) % HISTORY;
        let slot = (self.head + HISTORY - 1) % HISTORY;
        self.hist[slot] = (now_us.max(1), self.pos, self.vel);
    }
}

impl Default for InertialNav {
    fn default() -> Self {
        InertialNav::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converges_to_a_fixed_position_and_estimates_an_accel_bias() {
        let mut nav = InertialNav::new();
        let dt = 0.0025;
        let bias = DVec3::new(0.2, -0.1, 0.3);
        let target = DVec3::new(3.0, -2.0, 1.0);
        for k in 0..(400 * 30) {
            let t = (k as u64 + 1) * 2500;
            let fix = (k % 40 == 0).then(|| PositionFix {
                position_m: target.to_array(),
                velocity_mps: [0.0; 3],
                measured_at_us: t.saturating_sub(100_000),
            });
            let z = (k % 8 == 0).then_some(target.z);
            nav.update(bias, fix.as_ref(), z, t, 1.0, 1.0, dt);
        }
        assert!(
            (nav.position() - target).length() < 0.01,
            "{}",
            nav.position()
        );
        assert!(nav.velocity().length() < 0.01);
        assert!((nav.bias - bias).length() < 0.02, "{}", nav.bias);
    }
}
