//! Physical ranges: the one place that says which numbers make sense for a length, a position,
//! a size, an angle or a duration, and the one check every field goes through.
//!
//! A value is accepted when it is finite and inside its [`Range`]; the error message names the
//! range and the value given, e.g. `expected a value in (0, 1000] m, got 1e308`. A new field
//! is one line: `limits::SIZE_M.check(value)`. Scenario files, dataset scenes and the
//! command line all check against these constants, so the README's table of ranges is this
//! module.
//!
//! ```
//! use sim::limits::{DURATION_S, SIZE_M};
//! assert!(SIZE_M.check(0.6).is_ok());
//! assert_eq!(
//!     SIZE_M.check(1e308).unwrap_err(),
//!     "expected a value in (0, 1000] m, got 1e308"
//! );
//! assert!(DURATION_S.check(f64::NAN).is_err());
//! ```

use std::fmt;

/// An interval a number must lie in: `[min, max]`, or `(min, max]` when `min_exclusive`.
/// Every range also refuses NaN and ±∞.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower bound.
    pub min: f64,
    /// Upper bound (always included).
    pub max: f64,
    /// Whether `min` itself is refused (a size or a duration must be > 0).
    pub min_exclusive: bool,
    /// The unit printed after the interval (`m`, `s`, `°`; empty for a plain number).
    pub unit: &'static str,
}

impl Range {
    /// The closed interval `[min, max]`.
    pub const fn closed(min: f64, max: f64, unit: &'static str) -> Self {
        Range {
            min,
            max,
            min_exclusive: false,
            unit,
        }
    }

    /// The half-open interval `(min, max]`.
    pub const fn above(min: f64, max: f64, unit: &'static str) -> Self {
        Range {
            min,
            max,
            min_exclusive: true,
            unit,
        }
    }

    /// Whether `value` is finite and inside the range.
    pub fn contains(&self, value: f64) -> bool {
        let above_min = if self.min_exclusive {
            value > self.min
        } else {
            value >= self.min
        };
        value.is_finite() && above_min && value <= self.max
    }

    /// `Ok` when `value` is inside the range, else the message `expected a value in …, got …`.
    pub fn check(&self, value: f64) -> Result<(), String> {
        if self.contains(value) {
            Ok(())
        } else {
            Err(format!("expected a value in {self}, got {}", Shown(value)))
        }
    }

    /// [`Range::check`] for every value of a vector (`[x, y, z]` of a position or a size).
    pub fn check_all(&self, values: &[f64]) -> Result<(), String> {
        values.iter().try_for_each(|v| self.check(*v))
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let open = if self.min_exclusive { '(' } else { '[' };
        write!(f, "{open}{}, {}]", Shown(self.min), Shown(self.max))?;
        match self.unit {
            "" => {}
            "°" => f.write_str("°")?,
            unit => write!(f, " {unit}")?,
        }
        Ok(())
    }
}

/// A number as a person reads it: `1e308` rather than 309 digits.
struct Shown(f64);

impl fmt::Display for Shown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if v.is_finite() && v != 0.0 && !(1e-4..1e7).contains(&v.abs()) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

/// A world position coordinate (obstacle, pit and sun-patch centres, mission targets, the
/// companion's search centre, the touchdown zone): within ±10 km of the origin.
pub const POSITION_M: Range = Range::closed(-10_000.0, 10_000.0, "m");

/// A size, length, radius, height, distance or tolerance: more than 0, at most 1 km.
pub const SIZE_M: Range = Range::above(0.0, 1_000.0, "m");

/// A radius or distance that may be zero (the companion's search radius): at most 1 km.
pub const DISTANCE_M: Range = Range::closed(0.0, 1_000.0, "m");

/// A coordinate relative to a shape's centre (mesh vertices): within ±1 km.
pub const OFFSET_M: Range = Range::closed(-1_000.0, 1_000.0, "m");

/// A pit's depth below the ground: more than 0, at most 1 km.
pub const DEPTH_M: Range = Range::above(0.0, 1_000.0, "m");

/// An altitude above home (a `goto` target): more than 0, at most 1 km.
pub const ALTITUDE_M: Range = Range::above(0.0, 1_000.0, "m");

/// An orientation angle (roll, pitch, yaw, heading): within ±360°.
pub const ANGLE_DEG: Range = Range::closed(-360.0, 360.0, "°");

/// A duration, wait, timeout or time limit: more than 0, at most 24 h.
pub const DURATION_S: Range = Range::above(0.0, 86_400.0, "s");

/// A moment of simulated time (`render --at`) or a run length (`serve --duration`): 0 to 24 h.
pub const TIME_S: Range = Range::closed(0.0, 86_400.0, "s");

/// A speed (descent, driving, touchdown limit): more than 0, at most 100 m/s.
pub const SPEED_MPS: Range = Range::above(0.0, 100.0, "m/s");

/// A friction coefficient: 0 to 10.
pub const FRICTION: Range = Range::closed(0.0, 10.0, "");

/// Solar irradiance: 0 to 10 000 W/m² (direct summer sun ≈ 1000).
pub const IRRADIANCE_W_M2: Range = Range::closed(0.0, 10_000.0, "W/m²");

/// A depth threshold or depth error in millimetres: more than 0, at most 10 m.
pub const DEPTH_MM: Range = Range::above(0.0, 10_000.0, "mm");

/// A focal length in pixels (the Kinect's is 580 at 640×480).
pub const FOCAL_PX: Range = Range::above(0.0, 100_000.0, "px");

/// Latitude of the world origin.
pub const LATITUDE_DEG: Range = Range::closed(-90.0, 90.0, "°");

/// Longitude of the world origin.
pub const LONGITUDE_DEG: Range = Range::closed(-180.0, 180.0, "°");

/// Altitude of the world origin above mean sea level (Dead Sea to above Everest).
pub const AMSL_M: Range = Range::closed(-1_000.0, 10_000.0, "m");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_inclusive_unless_open() {
        assert!(SIZE_M.contains(1_000.0));
        assert!(!SIZE_M.contains(0.0));
        assert!(DISTANCE_M.contains(0.0));
        assert!(POSITION_M.contains(-10_000.0));
        assert!(!POSITION_M.contains(-10_000.1));
    }

    #[test]
    fn non_finite_is_never_inside() {
        let wide = Range::closed(f64::MIN, f64::MAX, "");
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(!wide.contains(v), "{v}");
            assert!(wide.check(v).unwrap_err().contains("got"), "{v}");
        }
    }

    #[test]
    fn message_names_the_range_and_the_value() {
        assert_eq!(
            DURATION_S.check(1e12).unwrap_err(),
            "expected a value in (0, 86400] s, got 1e12"
        );
        assert_eq!(
            ANGLE_DEG.check(f64::NAN).unwrap_err(),
            "expected a value in [-360, 360]°, got NaN"
        );
        assert_eq!(FRICTION.to_string(), "[0, 10]");
    }

    #[test]
    fn check_all_reports_the_first_bad_value() {
        let e = POSITION_M.check_all(&[1.0, 2e4, f64::NAN]).unwrap_err();
        assert!(e.ends_with("got 20000"), "{e}");
    }
}
