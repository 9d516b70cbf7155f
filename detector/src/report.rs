//! The machine-readable summary of one detection (what `landsim detect --json` prints).

use crate::curve::GroundCurve;
use crate::landing_point::LandingPoint;
use crate::method::Method;
use crate::result::DetectionResult;
use crate::verdict::{Reason, Verdict};

/// Serialisable summary of a [`DetectionResult`] (everything but the mask).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DetectReport {
    /// `safe`, `unsafe` or `unknown`.
    pub verdict: Verdict,
    /// Why.
    pub reason: Reason,
    /// Method name.
    pub method: Method,
    /// Frame width.
    pub width: usize,
    /// Frame height.
    pub height: usize,
    /// Obstacle pixels / valid readings.
    pub obstacle_fraction: f64,
    /// Valid readings / pixels.
    pub valid_fraction: f64,
    /// Curve (or plane) fit RMS, mm.
    pub fit_rms_mm: Option<f64>,
    /// Rotation found or used, degrees.
    pub roll_deg: f64,
    /// Whether the rows were flipped.
    pub flipped: bool,
    /// Obstacles of at least the minimum size.
    pub obstacles: usize,
    /// Largest obstacle region, m².
    pub largest_obstacle_m2: f64,
    /// The best landing point, if a disc of the landing disc radius fits.
    pub landing_point: Option<LandingPoint>,
    /// The ground curve.
    pub curve: Option<GroundCurve>,
    /// Base threshold T₀ used, mm.
    pub threshold_mm: f64,
}

impl DetectReport {
    /// Builds the report of `r`, detected with base threshold `threshold_mm`.
    pub fn new(r: &DetectionResult, threshold_mm: f64) -> Self {
        Self {
            verdict: r.verdict,
            reason: r.reason,
            method: r.method,
            width: r.width,
            height: r.height,
            obstacle_fraction: r.obstacle_fraction,
            valid_fraction: r.valid_fraction,
            fit_rms_mm: r.fit_rms_mm,
            roll_deg: r.roll_deg,
            flipped: r.flipped,
            obstacles: r.obstacles,
            largest_obstacle_m2: r.largest_obstacle_m2,
            landing_point: r.landing_point,
            curve: r.curve,
            threshold_mm,
        }
    }
}
