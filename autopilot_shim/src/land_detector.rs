//! ArduCopter's land detector (`land_detector.cpp`).
//!
//! Landed when, continuously for `LAND_DETECTOR_TRIGGER_S` (1 s): the motors sit at their
//! lower limit (the mixer raised the collective above the demand, or the demand is ≤ the
//! idle thrust), the 1 Hz-filtered earth-frame acceleration is ≤ 1 m/s², the climb rate is
//! under 1 m/s, and, when the rangefinder is healthy, it reads under 2 m. "Maybe landed"
//! comes after 0.2 s of the same.

use glam::DVec3;

use crate::control::filter::lowpass_alpha;

/// Seconds the conditions must hold.
pub const LAND_DETECTOR_TRIGGER_S: f64 = 1.0;
/// Seconds for "maybe landed".
pub const LAND_DETECTOR_MAYBE_S: f64 = 0.2;
/// Acceleration threshold, m/s².
pub const LAND_DETECTOR_ACCEL_MAX: f64 = 1.0;
/// Climb-rate threshold, m/s.
pub const LAND_DETECTOR_VEL_MAX: f64 = 1.0;
/// Rangefinder threshold, m.
pub const LAND_RANGEFINDER_MIN_ALT: f64 = 2.0;

/// Inputs of one detector step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandInputs {
    /// Motors at their lower limit.
    pub motors_at_lower_limit: bool,
    /// Inertial acceleration, m/s², world.
    pub accel: DVec3,
    /// Climb rate, m/s.
    pub climb_rate: f64,
    /// Rangefinder height when healthy.
    pub rangefinder_alt: Option<f64>,
}

/// Detector state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LandDetector {
    accel_filt: DVec3,
    held_s: f64,
    landed: bool,
    maybe: bool,
}

impl LandDetector {
    /// Landed (ArduCopter `ap.land_complete`).
    pub fn landed(&self) -> bool {
        self.landed
    }

    /// Conditions held for 0.2 s (`ap.land_complete_maybe`).
    pub fn maybe_landed(&self) -> bool {
        self.maybe || self.landed
    }

    /// Force the state (true while disarmed; false at takeoff).
    pub fn set_landed(&mut self, landed: bool) {
        self.landed = landed;
        self.maybe = landed;
        self.held_s = if landed { LAND_DETECTOR_TRIGGER_S } else { 0.0 };
    }

    /// One step while armed.
    pub fn update(&mut self, i: &LandInputs, dt: f64) {
        self.accel_filt += lowpass_alpha(1.0, dt) * (i.accel - self.accel_filt);
        let ok = i.motors_at_lower_limit
            && self.accel_filt.length() <= LAND_DETECTOR_ACCEL_MAX
            && i.climb_rate.abs() < LAND_DETECTOR_VEL_MAX
            && i.rangefinder_alt
                .is_none_or(|r| r < LAND_RANGEFINDER_MIN_ALT);
        if ok {
            self.held_s += dt;
        } else {
            self.held_s = 0.0;
            self.maybe = false;
            // ArduCopter clears land_complete as soon as the throttle comes off the limit
            if !i.motors_at_lower_limit {
                self.landed = false;
            }
        }
        if self.held_s >= LAND_DETECTOR_MAYBE_S {
            self.maybe = true;
        }
        if self.held_s >= LAND_DETECTOR_TRIGGER_S {
            self.landed = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(lower: bool, vz: f64) -> LandInputs {
        LandInputs {
            motors_at_lower_limit: lower,
            accel: DVec3::ZERO,
            climb_rate: vz,
            rangefinder_alt: Some(0.2),
        }
    }

    #[test]
    fn needs_one_second_of_all_conditions() {
        let mut d = LandDetector::default();
        let dt = 0.0025;
        for _ in 0..399 {
            d.update(&inputs(true, 0.0), dt);
        }
        assert!(!d.landed() && d.maybe_landed());
        d.update(&inputs(true, 0.0), dt);
        d.update(&inputs(true, 0.0), dt);
        assert!(d.landed());
    }

    #[test]
    fn descending_or_throttle_up_prevents_landing() {
        let mut d = LandDetector::default();
        for _ in 0..1000 {
            d.update(&inputs(true, -1.5), 0.0025);
        }
        assert!(!d.landed());
        for _ in 0..1000 {
            d.update(&inputs(false, 0.0), 0.0025);
        }
        assert!(!d.landed());
    }
}
