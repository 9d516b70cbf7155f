//! `[companion]`: how the landing companion searches, decides and falls back.

use serde::{Deserialize, Serialize};
use sim::limits::{self, Range};

/// The search altitude: above the ground, within the depth camera's 5 m range cap.
const SEARCH_ALTITUDE_M: Range = Range::above(0.0, 5.0, "m");

/// At most this many points on the search grid (a 1 km radius at 20 m steps).
pub const MAX_SEARCH_POINTS: usize = 10_000;

/// The touchdown margin: non-negative, and far below any sensible landing disc.
const TOUCHDOWN_MARGIN_M: Range = Range::closed(0.0, 5.0, "m");

/// At most this many frames for `consistent_frames` and `abort_frames` (5.5 min at 30 Hz).
const MAX_FRAMES: u32 = 10_000;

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
    /// Detector method, a name of [`detector::Method`]'s registry that runs on a down-facing
    /// camera without a calibration frame: `lz-attitude` (default), `lz`, `ransac`, `a2`,
    /// `a3`.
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
    /// How far from the chosen landing point the vehicle may actually touch down, metres: the
    /// landing disc that must be clear is the airframe's propeller-tip reach plus this
    /// ([`CompanionConfig::landing_disc_radius_m`]). Default 0.10: over the scenario library
    /// (17 scenes × 5 seeds, this disc) the touchdown lay at most 0.077 m from the chosen
    /// point in calm and moderate air (median 0.033 m), which is the estimator's horizontal
    /// error (the position fix's 2 cm σ per axis) plus the position controller's; 0.10 m
    /// adds one more σ. In strong gusts (σ 2 m/s, `gusty_wobble`) the drift reaches 0.27 m:
    /// raise the margin for such air.
    pub touchdown_margin_m: f64,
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
            touchdown_margin_m: 0.10,
        }
    }
}

impl CompanionConfig {
    /// Checks the meaning of every field; errors read `field: what was expected`.
    pub fn validate(&self) -> Result<(), String> {
        let check = |name: &str, range: &Range, values: &[f64]| {
            range
                .check_all(values)
                .map_err(|message| format!("{name}: {message}"))
        };
        companion_method(&self.method).map_err(|e| format!("method: {e}"))?;
        if let Some(t) = self.threshold_mm {
            check("threshold_mm", &limits::DEPTH_MM, &[t])?;
        }
        check(
            "search_altitude_m",
            &SEARCH_ALTITUDE_M,
            &[self.search_altitude_m],
        )?;
        if let Some(c) = self.search_center_m {
            check("search_center_m", &limits::POSITION_M, &c)?;
        }
        check("search_step_m", &limits::SIZE_M, &[self.search_step_m])?;
        check(
            "search_radius_m",
            &limits::DISTANCE_M,
            &[self.search_radius_m],
        )?;
        // The grid of `search_points`: (2n + 1)² candidates, n = ⌊radius / step⌋.
        let across = 2.0 * (self.search_radius_m / self.search_step_m).floor() + 1.0;
        if across * across > MAX_SEARCH_POINTS as f64 {
            return Err(format!(
                "search_radius_m: a {} m radius at {} m steps is more than {MAX_SEARCH_POINTS} \
                 search points; widen search_step_m or narrow the radius",
                self.search_radius_m, self.search_step_m
            ));
        }
        if self.consistent_frames == 0 || self.consistent_frames > MAX_FRAMES {
            return Err(format!("consistent_frames: expected 1..={MAX_FRAMES}"));
        }
        check("consistency_m", &limits::SIZE_M, &[self.consistency_m])?;
        check("max_fit_rms_mm", &limits::DEPTH_MM, &[self.max_fit_rms_mm])?;
        check("budget_s", &limits::DURATION_S, &[self.budget_s])?;
        check("dwell_s", &limits::DURATION_S, &[self.dwell_s])?;
        check(
            "descent_speed_mps",
            &limits::SPEED_MPS,
            &[self.descent_speed_mps],
        )?;
        check("blind_height_m", &limits::SIZE_M, &[self.blind_height_m])?;
        if self.blind_height_m >= self.search_altitude_m {
            return Err("blind_height_m: expected less than search_altitude_m".to_string());
        }
        if self.abort_frames == 0 || self.abort_frames > MAX_FRAMES {
            return Err(format!("abort_frames: expected 1..={MAX_FRAMES}"));
        }
        check(
            "touchdown_margin_m",
            &TOUCHDOWN_MARGIN_M,
            &[self.touchdown_margin_m],
        )?;
        Ok(())
    }

    /// The radius of the disc that must be clear around a landing point for `airframe`, metres:
    /// the propeller tips' reach from the centre (rotor_to_rotor / 2 + propeller radius) plus
    /// `touchdown_margin_m`. The one place the landing disc is derived; the companion's
    /// detector chooses, confirms and checks the descent on it. 0.537 m for the thesis
    /// airframe with the default margin ([`detector::THESIS_LANDING_DISC_RADIUS_M`]).
    pub fn landing_disc_radius_m(&self, airframe: &sim::plant::AirframeParams) -> f64 {
        airframe.tip_reach_m() + self.touchdown_margin_m
    }
}

/// The detector method `name` if the companion can run it: its camera looks down and it has
/// no ground-only frame to calibrate on, so a method whose ground model excludes a down view
/// (V-disparity, the forward-view model) or one needing a calibration (A1) is refused,
/// naming the ones it can run.
pub fn companion_method(name: &str) -> Result<detector::Method, String> {
    let m: detector::Method = name.parse().map_err(|e| format!("{e}"))?;
    let usable = |m: detector::Method| {
        let i = m.info();
        i.models_down_view && !i.needs_calibration
    };
    if usable(m) {
        return Ok(m);
    }
    let ok: Vec<&str> = detector::Method::ALL
        .into_iter()
        .filter(|&m| usable(m))
        .map(detector::Method::name)
        .collect();
    Err(format!(
        "`{name}` cannot run on the companion's down-facing camera ({}; usable: {})",
        if m.info().needs_calibration {
            "it needs a calibration frame"
        } else {
            "its ground model excludes a down view"
        },
        ok.join(", ")
    ))
}
