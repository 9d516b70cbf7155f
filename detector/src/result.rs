//! What one detection produces.

use crate::curve::GroundCurve;
use crate::exclusion::Exclusions;
use crate::landing_point::LandingPoint;
use crate::method::Method;
use crate::verdict::{Reason, Verdict};

/// The result of [`crate::Detector::detect`]; owned by the detector and overwritten by the
/// next frame.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionResult {
    /// The method that produced it.
    pub method: Method,
    /// Frame width, pixels.
    pub width: usize,
    /// Frame height, pixels.
    pub height: usize,
    /// Per-pixel classes, row-major, in the input image's coordinates: [`crate::mask::GROUND`],
    /// [`crate::mask::OBSTACLE`] or [`crate::mask::UNKNOWN`].
    pub mask: Vec<u8>,
    /// The fitted ground curve, in rows of the rotated and flipped image (`roll_deg`,
    /// `flipped`); `None` for RANSAC or when no fit was possible.
    pub curve: Option<GroundCurve>,
    /// RMS error of the curve fit to the envelope (A2 family), of the calibration (A1), or of
    /// the plane inliers (RANSAC), mm. The thesis's confidence signal.
    pub fit_rms_mm: Option<f64>,
    /// Angle of the lines that became rows, degrees from image +x toward image +y; a camera
    /// rolled by φ about its optical axis gives −φ.
    pub roll_deg: f64,
    /// Whether the rows were flipped upside down.
    pub flipped: bool,
    /// The verdict.
    pub verdict: Verdict,
    /// Why.
    pub reason: Reason,
    /// Valid readings / all pixels.
    pub valid_fraction: f64,
    /// Obstacle pixels / valid readings (before the size filter).
    pub obstacle_fraction: f64,
    /// Obstacles at or above the minimum size.
    pub obstacles: usize,
    /// Area of the largest connected obstacle region, m².
    pub largest_obstacle_m2: f64,
    /// The best landing point, when a disc of the landing-disc radius fits.
    pub landing_point: Option<LandingPoint>,
    /// Which exclusion rules removed envelope rows.
    pub exclusions: Exclusions,
    /// The RANSAC plane (n_x, n_y, n_z, d) with n·P = d in camera metres.
    pub plane: Option<[f64; 4]>,
}

impl DetectionResult {
    /// The verdict rule every method shares: too few readings or no fit → unknown, a fit RMS
    /// above the limit (or NaN) → unknown, any obstacle → unsafe, else safe. `valid` is the
    /// number of pixels with a reading, `classified` whether a ground model was found.
    pub(crate) fn judged(
        &self,
        cfg: &crate::config::DetectorConfig,
        valid: usize,
        classified: bool,
    ) -> (Verdict, Reason) {
        if self.valid_fraction < cfg.min_valid_fraction || valid < cfg.min_valid_pixels {
            (Verdict::Unknown, Reason::TooFewReadings)
        } else if !classified {
            (Verdict::Unknown, Reason::FitFailed)
        } else if self
            .fit_rms_mm
            .is_some_and(|e| e.is_nan() || e > cfg.max_fit_rms_mm)
        {
            (Verdict::Unknown, Reason::FitUntrusted)
        } else if self.obstacles > 0 {
            (Verdict::Unsafe, Reason::Obstacle)
        } else {
            (Verdict::Safe, Reason::Clear)
        }
    }

    pub(crate) fn empty(method: Method) -> Self {
        Self {
            method,
            width: 0,
            height: 0,
            mask: Vec::new(),
            curve: None,
            fit_rms_mm: None,
            roll_deg: 0.0,
            flipped: false,
            verdict: Verdict::Unknown,
            reason: Reason::TooFewReadings,
            valid_fraction: 0.0,
            obstacle_fraction: 0.0,
            obstacles: 0,
            largest_obstacle_m2: 0.0,
            landing_point: None,
            exclusions: Exclusions::default(),
            plane: None,
        }
    }

    /// Sets `valid_fraction` (of all `pixels`) and `obstacle_fraction` (of the valid ones)
    /// from the classification counts.
    pub(crate) fn set_fractions(&mut self, counts: &crate::classify::Counts, pixels: usize) {
        self.valid_fraction = counts.valid as f64 / pixels.max(1) as f64;
        self.obstacle_fraction = if counts.valid > 0 {
            counts.obstacle as f64 / counts.valid as f64
        } else {
            0.0
        };
    }
}
