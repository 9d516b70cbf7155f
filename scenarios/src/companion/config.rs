//! `[companion]`: how the landing companion searches, decides and falls back.

use serde::{Deserialize, Serialize};

/// What the companion does when no safe zone is found within its budget.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fallback {
    /// Switch to RTL: return over home and land there.
    Rtl,
    /// Hold position at the search altitude until the run ends.
    Hover,
    /// Fly back over home and LAND there.
    LandHome,
}

/// The landing companion's settings. Defaults follow the thesis's landing scenes (search from
/// about 2 m) and the detector's defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CompanionConfig {
    /// Detector method: `lz-attitude` (default), `lz`, `a2`, `a3`, `vdisp`, `ransac`.
    pub method: String,
    /// Ground threshold T₀ override, millimetres (detector default when absent).
    pub threshold_mm: Option<f64>,
    /// Altitude above home at which the search flies, metres.
    pub search_altitude_m: f64,
    /// Centre of the search area, world [x, y] metres (default: the start position).
    pub search_center_m: Option<[f64; 2]>,
    /// Search points lie on a square grid of this spacing within `search_radius_m`, metres.
    pub search_step_m: f64,
    /// Radius of the search area around its centre, metres.
    pub search_radius_m: f64,
    /// Consecutive consistent frames needed to accept a landing point.
    pub consistent_frames: u32,
    /// Two landing points are consistent when closer than this, metres.
    pub consistency_m: f64,
    /// A frame counts only if its fit RMS is below this, millimetres.
    pub max_fit_rms_mm: f64,
    /// Seconds, from reaching the search altitude, to find a landing point.
    pub budget_s: f64,
    /// Seconds spent assessing one search point before moving on.
    pub dwell_s: f64,
    /// What to do when the budget runs out.
    pub fallback: Fallback,
    /// Descent speed over the landing point, m/s.
    pub descent_speed_mps: f64,
    /// Below this height above the landing surface the camera is blind (Kinect minimum range
    /// plus the mount offset): hold the last good assessment and LAND, metres.
    pub blind_height_m: f64,
    /// Consecutive bad frames during the descent that make the companion climb back.
    pub abort_frames: u32,
}

impl Default for CompanionConfig {
    fn default() -> Self {
        CompanionConfig {
            method: "lz-attitude".to_string(),
            threshold_mm: None,
            search_altitude_m: 2.0,
            search_center_m: None,
            search_step_m: 1.0,
            search_radius_m: 2.0,
            consistent_frames: 5,
            consistency_m: 0.25,
            max_fit_rms_mm: 60.0,
            budget_s: 60.0,
            dwell_s: 2.0,
            fallback: Fallback::LandHome,
            descent_speed_mps: 0.4,
            blind_height_m: 0.75,
            abort_frames: 4,
        }
    }
}

impl CompanionConfig {
    /// Checks the meaning of every field; errors read `field: what was expected`.
    pub fn validate(&self) -> Result<(), String> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name}: expected a value > 0"))
            }
        };
        self.method
            .parse::<detector::Method>()
            .map_err(|e| format!("method: {e}"))?;
        if let Some(t) = self.threshold_mm {
            positive("threshold_mm", t)?;
        }
        positive("search_altitude_m", self.search_altitude_m)?;
        if self.search_altitude_m > 5.0 {
            return Err(
                "search_altitude_m: expected at most 5 m (the depth camera's range cap)"
                    .to_string(),
            );
        }
        if let Some(c) = self.search_center_m {
            if !c.iter().all(|v| v.is_finite()) {
                return Err("search_center_m: expected finite [x, y]".to_string());
            }
        }
        positive("search_step_m", self.search_step_m)?;
        if !(self.search_radius_m.is_finite() && self.search_radius_m >= 0.0) {
            return Err("search_radius_m: expected a value >= 0".to_string());
        }
        if self.consistent_frames == 0 {
            return Err("consistent_frames: expected at least 1".to_string());
        }
        positive("consistency_m", self.consistency_m)?;
        positive("max_fit_rms_mm", self.max_fit_rms_mm)?;
        positive("budget_s", self.budget_s)?;
        positive("dwell_s", self.dwell_s)?;
        positive("descent_speed_mps", self.descent_speed_mps)?;
        positive("blind_height_m", self.blind_height_m)?;
        if self.blind_height_m >= self.search_altitude_m {
            return Err("blind_height_m: expected less than search_altitude_m".to_string());
        }
        if self.abort_frames == 0 {
            return Err("abort_frames: expected at least 1".to_string());
        }
        Ok(())
    }
}
