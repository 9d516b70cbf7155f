//! The [`Detector`]: owns every buffer, is reused frame to frame, runs the configured method
//! and the verdict.

use crate::a2::CurveStage;
use crate::classify::{self, Counts};
use crate::config::{Attitude, DetectorConfig};
use crate::exclusion::Exclusions;
use crate::forward::{ForwardConfig, ForwardDetector};
use crate::frame::DepthFrame;
use crate::landing_point::LandingSearch;
use crate::method::Method;
use crate::ransac::Ransac;
use crate::result::DetectionResult;
use crate::roll::RollScorer;
use crate::rotate::RowMap;
use crate::vdisparity::VDisparity;
use crate::verdict::{Components, Reason, Verdict};
use crate::{a3, lz, prior};
use thiserror::Error;

/// A configuration the detector cannot run with.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ConfigError {
    /// A1 needs a reference curve.
    #[error("method a1 needs a calibration (a reference ground curve from a ground-only frame)")]
    MissingCalibration,
    /// A parameter out of range.
    #[error("invalid detector parameter: {0}")]
    Invalid(String),
}

/// The ground-plane / landing-zone detector.
///
/// ```
/// use detector::{Detector, DetectorConfig, DepthFrame, Intrinsics, Method, Verdict};
/// let data = vec![2000u16; 640 * 480];
/// let frame = DepthFrame::new(&data, 640, 480, Intrinsics::kinect_640x480()).unwrap();
/// let mut det = Detector::new(DetectorConfig::with_method(Method::A2)).unwrap();
/// assert_eq!(det.detect(&frame).verdict, Verdict::Safe);
/// ```
#[derive(Debug, Clone)]
pub struct Detector {
    config: DetectorConfig,
    attitude: Attitude,
    camera_height_m: Option<f64>,
    near_floor: Vec<f64>,
    result: DetectionResult,
    stage: CurveStage,
    scorer: RollScorer,
    components: Components,
    landing: LandingSearch,
    vdisp: VDisparity,
    ransac: Ransac,
    forward: Box<ForwardDetector>,
}

enum Model {
    /// Per-row bands are in `stage.lo/hi` for this map.
    Rows(RowMap),
    /// The mask is already classified (RANSAC).
    Classified(Counts),
    /// No ground model.
    None,
}

impl Detector {
    /// A detector for `config`.
    pub fn new(config: DetectorConfig) -> Result<Self, ConfigError> {
        let th = &config.threshold;
        if !(th.base_mm.is_finite()
            && th.base_mm > 0.0
            && th.growth_mm_per_m2.is_finite()
            && th.growth_mm_per_m2 >= 0.0)
        {
            return Err(ConfigError::Invalid(format!("threshold {th:?}")));
        }
        if config.max_depth_mm == 0 {
            return Err(ConfigError::Invalid("max_depth_mm = 0".into()));
        }
        if !(config.histogram_bin_mm.is_finite() && config.histogram_bin_mm >= 1.0) {
            return Err(ConfigError::Invalid(format!(
                "histogram_bin_mm {}",
                config.histogram_bin_mm
            )));
        }
        if !(config.a3_step_deg.is_finite()
            && config.a3_step_deg > 0.0
            && config.a3_max_deg.is_finite())
        {
            return Err(ConfigError::Invalid("a3 angle set".into()));
        }
        if !(config.landing_disc_radius_m.is_finite() && config.landing_disc_radius_m > 0.0) {
            return Err(ConfigError::Invalid(format!(
                "landing_disc_radius_m {} (expected a finite radius > 0 m)",
                config.landing_disc_radius_m
            )));
        }
        if config.method == Method::A1 && config.calibration.is_none() {
            return Err(ConfigError::MissingCalibration);
        }
        Ok(Self {
            result: DetectionResult::empty(config.method),
            config,
            attitude: Attitude::default(),
            camera_height_m: None,
            near_floor: Vec::new(),
            stage: CurveStage::default(),
            scorer: RollScorer::default(),
            components: Components::default(),
            landing: LandingSearch::default(),
            vdisp: VDisparity::default(),
            ransac: Ransac::default(),
            forward: Box::new(ForwardDetector::new(ForwardConfig::default())),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DetectorConfig {
        &self.config
    }

    /// Sets T₀ (for threshold sweeps); ignores values that are not finite and positive.
    pub fn set_threshold_mm(&mut self, t: f64) {
        if t.is_finite() && t > 0.0 {
            self.config.threshold.base_mm = t;
        }
    }

    /// Sets the attitude the `lz-attitude` method uses for following frames.
    pub fn set_attitude(&mut self, attitude: Attitude) {
        self.attitude = attitude;
    }

    /// Sets the camera's height above the ground for following frames (`None`: unknown, the
    /// default). A height that is not finite and positive is taken as unknown. See
    /// [`crate::prior`] for what the prior changes.
    pub fn set_camera_height_m(&mut self, height_m: Option<f64>) {
        self.camera_height_m = height_m.filter(|h| h.is_finite() && *h > 0.0);
    }

    /// The camera height prior in use, m.
    pub fn camera_height_m(&self) -> Option<f64> {
        self.camera_height_m
    }

    /// The last result.
    pub fn result(&self) -> &DetectionResult {
        &self.result
    }

    /// Runs `lz-attitude` (whatever the configured method) with the vehicle's attitude at
    /// capture time. A roll or pitch that is not finite is refused: the verdict is
    /// [`Verdict::Unknown`] with [`Reason::InvalidAttitude`] and every pixel unknown.
    pub fn detect_with_attitude(
        &mut self,
        frame: &DepthFrame<'_>,
        attitude: Attitude,
    ) -> &DetectionResult {
        self.attitude = attitude;
        self.run(frame, Method::LzAttitude)
    }

    /// Runs the configured method on `frame`. Allocates nothing once the buffers have grown
    /// to the frame size.
    pub fn detect(&mut self, frame: &DepthFrame<'_>) -> &DetectionResult {
        self.run(frame, self.config.method)
    }

    /// The forward-view model's state after a `forward` or `forward-level` frame (its line
    /// and plane).
    pub fn forward_model(&self) -> &ForwardDetector {
        &self.forward
    }

    fn run(&mut self, frame: &DepthFrame<'_>, method: Method) -> &DetectionResult {
        if method.is_forward_model() {
            let roll = method == Method::Forward;
            self.forward
                .detect_into(frame, &self.config, roll, &mut self.result);
            return &self.result;
        }
        let (w, h) = (frame.width(), frame.height());
        // lz-attitude with a roll or pitch that is not finite fits nothing and says why.
        let invalid_attitude = method == Method::LzAttitude && !self.attitude.is_finite();
        let cfg = &self.config;
        let r = &mut self.result;
        r.method = method;
        r.width = w;
        r.height = h;
        r.mask.resize(w * h, crate::mask::UNKNOWN);
        r.curve = None;
        r.fit_rms_mm = None;
        r.roll_deg = 0.0;
        r.flipped = false;
        r.obstacles = 0;
        r.largest_obstacle_m2 = 0.0;
        r.landing_point = None;
        r.exclusions = Exclusions::default();
        r.plane = None;

        let model = match method {
            Method::A1 => match cfg.calibration {
                Some(c) => {
                    let map = RowMap::identity(w, h);
                    self.stage.envelope(frame, &map, cfg);
                    self.stage.expect_curve(&c, h);
                    self.stage.bands(h, cfg);
                    r.curve = Some(c);
                    Model::Rows(map)
                }
                None => Model::None,
            },
            Method::A2 => {
                let map = RowMap::identity(w, h);
                curve_model(&mut self.stage, frame, map, false, cfg, r)
            }
            Method::A3 => {
                let deg = a3::search_roll(&mut self.scorer, frame, cfg);
                let k = frame.intrinsics();
                let map = RowMap::new(deg.to_radians(), false, w, h, k.cx, k.cy);
                curve_model(&mut self.stage, frame, map, false, cfg, r)
            }
            Method::Lz => {
                let deg = lz::search_roll(&mut self.scorer, frame, cfg);
                let k = frame.intrinsics();
                let map = RowMap::new(deg.to_radians(), false, w, h, k.cx, k.cy);
                curve_model(&mut self.stage, frame, map, true, cfg, r)
            }
            Method::LzAttitude if invalid_attitude => Model::None,
            Method::LzAttitude => {
                let map = lz::attitude_map(&self.attitude, frame.intrinsics(), w, h);
                curve_model(&mut self.stage, frame, map, false, cfg, r)
            }
            Method::VDisparity => {
                let map = RowMap::identity(w, h);
                self.stage.envelope(frame, &map, cfg);
                match self.vdisp.run(frame, cfg, &mut self.stage.expected) {
                    Some(_) => {
                        self.stage.bands(h, cfg);
                        Model::Rows(map)
                    }
                    None => Model::None,
                }
            }
            // Handled above.
            Method::Forward | Method::ForwardLevel => Model::None,
            Method::Ransac => match self.ransac.fit(frame, cfg) {
                Some((plane, rms)) => {
                    r.plane = Some(plane);
                    r.fit_rms_mm = Some(rms);
                    let (valid, obstacle) = self.ransac.classify(frame, cfg, &plane, &mut r.mask);
                    Model::Classified(Counts { valid, obstacle })
                }
                None => Model::None,
            },
        };
        let mut counts = match &model {
            Model::Rows(map) => classify::classify(
                frame,
                map,
                &self.stage.lo,
                &self.stage.hi,
                cfg.max_depth_mm,
                &mut r.mask,
            ),
            Model::Classified(c) => *c,
            Model::None => Counts {
                valid: classify::all_unknown(frame, cfg.max_depth_mm, &mut r.mask),
                obstacle: 0,
            },
        };
        let classified = !matches!(model, Model::None);
        if let (true, Some(height_m)) = (classified, self.camera_height_m) {
            if let Some(c) = prior::apply(frame, &mut r.mask, cfg, height_m, &mut self.near_floor) {
                counts = c;
            }
        }
        r.set_fractions(&counts, w * h);

        if classified {
            let min = cfg.min_obstacle_m;
            self.components.label(frame, &r.mask, 0.5 * min * min);
            r.obstacles = self.components.count;
            r.largest_obstacle_m2 = self.components.largest_m2;
            self.landing.begin(frame, &r.mask);
            let landing = &mut self.landing;
            self.components
                .for_each_significant_run(|v, u0, u1| landing.block_run(w, v, u0, u1));
            r.landing_point = self.landing.finish(frame, cfg.landing_disc_radius_m);
        }
        (r.verdict, r.reason) = if invalid_attitude {
            (Verdict::Unknown, Reason::InvalidAttitude)
        } else {
            r.judged(cfg, counts.valid, classified)
        };
        &self.result
    }
}

/// Envelope → (flip) → exclusion → fit → bias rescale → bands, on the rows of `map`.
fn curve_model(
    stage: &mut CurveStage,
    frame: &DepthFrame<'_>,
    mut map: RowMap,
    decide_flip: bool,
    cfg: &DetectorConfig,
    r: &mut DetectionResult,
) -> Model {
    let rows = map.rows();
    stage.envelope(frame, &map, cfg);
    if decide_flip && stage.slope_sum(rows) > 0.0 {
        stage.reverse(rows);
        map = map.toggled_flip(frame.width(), frame.height());
    }
    r.roll_deg = map.theta().to_degrees();
    r.flipped = map.flipped();
    let (fit, ex) = stage.fit(rows, cfg);
    r.exclusions = ex;
    let Ok(fit) = fit else {
        return Model::None;
    };
    stage.expect_curve(&fit.curve, rows);
    let k = stage.bias_factor(frame, &map, cfg);
    let curve = fit.curve.scaled(k);
    stage.expect_curve(&curve, rows);
    stage.bands(rows, cfg);
    r.curve = Some(curve);
    r.fit_rms_mm = Some(fit.rms_mm);
    Model::Rows(map)
}

impl Detector {
    /// The envelope, kept rows and expected depths of the last curve fit (diagnostics).
    pub fn curve_stage(&self) -> &CurveStage {
        &self.stage
    }
}
