//! Detector parameters, with the defaults chosen where the thesis leaves a choice open.

use crate::curve::GroundCurve;
use crate::method::Method;

/// The vehicle's attitude at capture time, ArduPilot convention: roll positive right wing
/// down, pitch positive nose up (radians). The camera looks straight down from under the
/// vehicle: optical z = body down, image x = body right, image y = body backward.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Attitude {
    /// Roll, rad.
    pub roll_rad: f64,
    /// Pitch, rad.
    pub pitch_rad: f64,
}

impl Attitude {
    /// From degrees.
    pub fn from_degrees(roll_deg: f64, pitch_deg: f64) -> Self {
        Self {
            roll_rad: roll_deg.to_radians(),
            pitch_rad: pitch_deg.to_radians(),
        }
    }

    /// Whether roll and pitch are both finite numbers. The detector refuses to use an attitude
    /// that is not (`lz-attitude` answers `unknown` with reason `invalid_attitude`) rather than
    /// read NaN as level.
    pub fn is_finite(&self) -> bool {
        self.roll_rad.is_finite() && self.pitch_rad.is_finite()
    }

    /// The world down direction in camera coordinates (x right, y down, z forward).
    pub fn down_in_camera(&self) -> [f64; 3] {
        let (sr, cr) = self.roll_rad.sin_cos();
        let (sp, cp) = self.pitch_rad.sin_cos();
        // Down in body FRD is (−sin θ, sin φ cos θ, cos φ cos θ); camera = (y, −x, z) of FRD.
        [sr * cp, sp, cr * cp]
    }
}

/// The ground threshold T as a function of depth: T(z) = max(T₀, k·z²).
///
/// Why depth-adaptive: Kinect depth comes from disparity quantised to 1/8 px, so the depth
/// step grows as z²/348 m (11.5 mm at 2 m, 26 mm at 3 m, 72 mm at 5 m) and the axial noise
/// grows the same way. A fixed T either floods far ground with false obstacles or misses
/// near objects. Default T₀ = 30 mm (at 2 m the ground residual stays within ±(5.75 mm
/// quantisation + 3.3·6 mm noise) ≈ 25 mm, while a 5 cm object stands 50 mm off the curve)
/// and k = 7 mm/m² (about 2.4 disparity steps, the 99.9 % bound of uniform rounding plus
/// the axial noise, which is about half a step at every range), which takes over beyond 2.07 m. `--threshold`
/// sets T₀.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Threshold {
    /// T₀, mm.
    pub base_mm: f64,
    /// k, mm per m² of depth.
    pub growth_mm_per_m2: f64,
}

impl Default for Threshold {
    fn default() -> Self {
        Self {
            base_mm: 30.0,
            growth_mm_per_m2: 7.0,
        }
    }
}

impl Threshold {
    /// T at depth `z_mm`, mm.
    pub fn at(&self, z_mm: f64) -> f64 {
        let zm = z_mm * 1e-3;
        self.base_mm.max(self.growth_mm_per_m2 * zm * zm)
    }
}

/// The landing-disc radius of the thesis airframe, m: its propeller tips reach 0.437 m from
/// the centre (0.31 m arm + 0.127 m, half of a 10" propeller) and 0.10 m is added for where
/// the vehicle actually touches down relative to the chosen point (the landing companion's
/// default `touchdown_margin_m`, which derives this figure from the airframe it flies).
pub const THESIS_LANDING_DISC_RADIUS_M: f64 = 0.537;

/// All detector parameters. `Default` holds the documented defaults.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DetectorConfig {
    /// The algorithm.
    pub method: Method,
    /// The ground threshold.
    pub threshold: Threshold,
    /// Readings above this are treated as no reading (the thesis's 5000 mm).
    pub max_depth_mm: u16,
    /// Median window over the envelope, rows (odd). Default 7: wide enough to remove the
    /// one-row spikes that 1/8-px disparity steps and dropouts leave in a row maximum, narrow
    /// enough to keep the edges of a row-covering object (a 5 cm object at 2 m spans 14 rows).
    pub median_window: usize,
    /// Row-histogram bin width for the roll search, mm. Default 20: about two disparity steps
    /// at 2 m, so an aligned noisy row lands in one or two bins while a row misaligned by a
    /// few degrees over a tilted plane spreads over several.
    pub histogram_bin_mm: f64,
    /// A3 search: largest |angle|, degrees (thesis: 30).
    pub a3_max_deg: f64,
    /// A3 search: step, degrees (thesis: 2).
    pub a3_step_deg: f64,
    /// A view with fewer valid pixels than this fraction is `unknown`.
    pub min_valid_fraction: f64,
    /// A view with fewer valid readings than this is `unknown` whatever its size (a handful
    /// of pixels cannot certify a landing area).
    pub min_valid_pixels: usize,
    /// A fit with a larger envelope RMS than this is not trusted (`unknown`), mm. Default 60:
    /// down-facing fits at 2 m give 3–8 mm, forward views reaching 4–5 m (one disparity step
    /// is 46–72 mm there) 15–45 mm, while fits that absorbed a drop-off or a wall gave 65 mm
    /// and more on the evaluation scenes.
    pub max_fit_rms_mm: f64,
    /// Smallest obstacle that makes a view unsafe, m.
    pub min_obstacle_m: f64,
    /// Radius of the disc around a landing point that must be clear of obstacles, m: the
    /// landing point is reported only when this disc fits, and a companion confirms and
    /// descends on the same disc. The caller derives it from its airframe (propeller-tip
    /// reach plus a touchdown margin); the default, [`THESIS_LANDING_DISC_RADIUS_M`], is the
    /// thesis airframe's.
    pub landing_disc_radius_m: f64,
    /// Reference curve for A1 (from [`crate::a1::calibrate`]).
    pub calibration: Option<GroundCurve>,
    /// RANSAC hypotheses.
    pub ransac_iterations: usize,
    /// Seed of the RANSAC sampler.
    pub seed: u64,
    /// V-disparity Hough angle range, degrees (Matlab `hough` convention; thesis [−60, −30]).
    pub vdisp_theta_deg: (f64, f64),
}

impl Default for DetectorConfig {
    fn default() -> Self {
        Self {
            method: Method::Lz,
            threshold: Threshold::default(),
            max_depth_mm: 5000,
            median_window: 7,
            histogram_bin_mm: 20.0,
            a3_max_deg: 30.0,
            a3_step_deg: 2.0,
            min_valid_fraction: 0.25,
            min_valid_pixels: 500,
            max_fit_rms_mm: 60.0,
            min_obstacle_m: 0.05,
            landing_disc_radius_m: THESIS_LANDING_DISC_RADIUS_M,
            calibration: None,
            ransac_iterations: 200,
            seed: 0x5eed,
            vdisp_theta_deg: (-60.0, -30.0),
        }
    }
}

impl DetectorConfig {
    /// The default configuration with `method`.
    pub fn with_method(method: Method) -> Self {
        Self {
            method,
            ..Self::default()
        }
    }
}
