//! STABILIZE: sticks → lean angles and yaw rate; throttle stick → collective thrust through
//! ArduCopter's `get_pilot_desired_throttle` curve (mid stick = hover thrust).

use super::{Ctx, Demand, YawDemand};

/// ArduCopter's throttle-stick curve: piecewise-linear around mid stick, then a cubic expo
/// that puts mid stick at `hover`.
pub fn pilot_desired_throttle(stick: f64, hover: f64) -> f64 {
    let thr_mid = hover.clamp(0.1, 0.9);
    let t = stick.clamp(0.0, 1.0);
    let expo = (-(thr_mid - 0.5) / 0.375).clamp(-0.5, 1.0);
    t * (1.0 - expo) + expo * t * t * t
}

pub(super) fn run(c: &Ctx) -> Demand {
    if c.pilot.throttle <= 0.0 && c.landed {
        return Demand::idle(c.est);
    }
    let (roll, pitch) = c.pilot.lean_angles(c.p);
    Demand {
        roll,
        pitch,
        yaw: YawDemand::Rate(c.pilot.yaw_rate(c.p)),
        throttle: pilot_desired_throttle(c.pilot.throttle, c.hover),
        ground_idle: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mid_stick_is_close_to_hover() {
        for hover in [0.3, 0.35, 0.48, 0.6] {
            let t = pilot_desired_throttle(0.5, hover);
            assert!((t - hover).abs() < 0.03, "{hover}: {t}");
        }
        assert_eq!(pilot_desired_throttle(0.0, 0.4), 0.0);
        assert!((pilot_desired_throttle(1.0, 0.4) - 1.0).abs() < 1e-12);
    }
}
