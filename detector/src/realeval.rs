//! Evaluation of detectors on labelled frames ([`crate::dataset`]): per-frame metrics,
//! overlay images, the A1 calibration on the emptiest frame, and the targets check.
//!
//! Scoring follows [`crate::eval`]: floor is the positive class; pixels without a reading
//! or unlabelled are not scored; a reading the detector calls unknown (e.g. beyond the
//! range cap) counts as "not floor".

use crate::config::DetectorConfig;
use crate::curve::GroundCurve;
use crate::dataset::{DatasetError, LabelledFrame};
use crate::eval::Confusion;
use crate::frame::{DepthFrame, FrameError};
use crate::mask::{GROUND, OBSTACLE};
use crate::method::Method;
use crate::result::DetectionResult;
use crate::verdict::Verdict;
use crate::{ConfigError, Detector};
use std::path::Path;
use thiserror::Error;

/// The methods `--method all` runs on `frames`: every method of the registry, except those
/// needing an attitude when a frame carries none (real recordings do not).
pub fn methods_for(frames: &[LabelledFrame]) -> Vec<Method> {
    let attitudes = frames.iter().all(|f| f.vehicle_attitude().is_some());
    Method::ALL
        .into_iter()
        .filter(|m| attitudes || !m.info().needs_attitude)
        .collect()
}

/// Why an evaluation could not run.
#[derive(Debug, Error)]
pub enum EvalError {
    /// A frame could not be read.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// A frame's depth and intrinsics do not make a frame.
    #[error("{name}: {source}")]
    Frame {
        /// Frame name.
        name: String,
        /// Cause.
        source: FrameError,
    },
    /// The detector configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The method needs the vehicle's attitude and the frame carries none.
    #[error("{frame}: method {method} needs the vehicle attitude (capture.vehicle_attitude_rpy_deg in meta.json)")]
    NoAttitude {
        /// Frame name.
        frame: String,
        /// The method.
        method: Method,
    },
    /// An overlay could not be written.
    #[error("{path}: {message}")]
    Write {
        /// The file.
        path: String,
        /// Cause.
        message: String,
    },
}

/// The metrics of one method on one frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameMetrics {
    /// Frame folder name.
    pub frame: String,
    /// Method.
    pub method: Method,
    /// TP / (TP + FP + FN) over labelled pixels with a reading; `None` without a mask.
    pub floor_iou: Option<f64>,
    /// TP / (TP + FN).
    pub floor_recall: Option<f64>,
    /// Pixels called obstacle that are labelled not floor / pixels called obstacle.
    pub obstacle_precision: Option<f64>,
    /// Valid readings / all pixels.
    pub valid_fraction: f64,
    /// The fit RMS the method reports, mm.
    pub fit_rms_mm: Option<f64>,
    /// Roll found, degrees.
    pub roll_deg: f64,
    /// Distance from the camera to the fitted ground plane, m (the camera height when the
    /// plane is the floor); `None` for methods that fit no plane (the forward model and
    /// RANSAC do).
    pub ground_distance_m: Option<f64>,
    /// Verdict.
    pub verdict: Verdict,
    /// For a frame without a mask: whether the verdict is allowed by its `expect` note.
    pub expect_met: Option<bool>,
    /// Detection time, ms (wall clock of this machine; for orientation only).
    pub time_ms: f64,
}

/// Floor IoU, floor recall and obstacle precision of `predicted` against label classes.
pub fn score(predicted: &[u8], labels: &[u8]) -> (f64, f64, f64) {
    let c = Confusion::from_masks(predicted, labels);
    let (mut called_obst, mut called_obst_right) = (0u64, 0u64);
    for (&p, &l) in predicted.iter().zip(labels) {
        if p == OBSTACLE && (l == GROUND || l == OBSTACLE) {
            called_obst += 1;
            called_obst_right += u64::from(l == OBSTACLE);
        }
    }
    let iou = c.tp as f64 / ((c.tp + c.fp + c.fn_) as f64).max(1.0);
    let recall = c.tp as f64 / ((c.tp + c.fn_) as f64).max(1.0);
    let prec = if called_obst > 0 {
        called_obst_right as f64 / called_obst as f64
    } else {
        1.0
    };
    (iou, recall, prec)
}

/// A1's reference curve calibrated on the frame with the largest labelled floor fraction,
/// using only its floor pixels (the stand-in for a ground-only frame). `None` when no frame
/// has a mask or the fit fails.
pub fn calibrate_a1(frames: &[LabelledFrame], max_mm: u16) -> Option<(String, GroundCurve)> {
    let best = frames
        .iter()
        .filter(|f| f.floor.is_some())
        .max_by(|a, b| a.floor_pixels().cmp(&b.floor_pixels()))?;
    let mask = best.floor.as_ref()?;
    let floor_only: Vec<u16> = best
        .depth
        .iter()
        .zip(mask)
        .map(|(&d, &m)| {
            if m == crate::dataset::MASK_FLOOR {
                d
            } else {
                0
            }
        })
        .collect();
    let view = DepthFrame::new(&floor_only, best.width, best.height, best.meta.intrinsics).ok()?;
    let fit = crate::a1::calibrate(&view, max_mm).ok()?;
    Some((best.name.clone(), fit.curve))
}

/// The detector `method` runs as in an evaluation: `base` with `method`, A1 calibrated with
/// `a1`. Shared by `landsim eval` and the threshold sweep.
pub fn detector_for(
    method: Method,
    base: &DetectorConfig,
    a1: Option<GroundCurve>,
) -> Result<Detector, ConfigError> {
    let mut cfg = base.clone();
    cfg.method = method;
    if method.info().needs_calibration {
        cfg.calibration = a1;
    }
    Detector::new(cfg)
}

/// Runs the detector on `frame` with the frame's vehicle attitude when the method needs one.
pub fn detect_frame<'d>(
    det: &'d mut Detector,
    frame: &LabelledFrame,
    view: &DepthFrame<'_>,
) -> Result<&'d DetectionResult, EvalError> {
    let method = det.config().method;
    if method.info().needs_attitude {
        let a = frame
            .vehicle_attitude()
            .ok_or_else(|| EvalError::NoAttitude {
                frame: frame.name.clone(),
                method,
            })?;
        Ok(det.detect_with_attitude(view, a))
    } else {
        Ok(det.detect(view))
    }
}

/// Runs the methods on frames; owns every detector.
#[derive(Debug)]
pub struct Evaluator {
    config: DetectorConfig,
    detectors: Vec<Detector>,
    a1: Option<GroundCurve>,
}

impl Evaluator {
    /// An evaluator with base threshold `threshold_mm` and A1's reference `a1`.
    pub fn new(threshold_mm: f64, a1: Option<GroundCurve>) -> Result<Self, EvalError> {
        let mut config = DetectorConfig::default();
        if !(threshold_mm.is_finite() && threshold_mm > 0.0) {
            return Err(ConfigError::Invalid(format!("threshold {threshold_mm} mm")).into());
        }
        config.threshold.base_mm = threshold_mm;
        Ok(Self {
            config,
            detectors: Vec::new(),
            a1,
        })
    }

    /// Runs `method` on `frame`: the result and its metrics.
    pub fn run(
        &mut self,
        frame: &LabelledFrame,
        method: Method,
    ) -> Result<(DetectionResult, FrameMetrics), EvalError> {
        let view = DepthFrame::new(
            &frame.depth,
            frame.width,
            frame.height,
            frame.meta.intrinsics,
        )
        .map_err(|source| EvalError::Frame {
            name: frame.name.clone(),
            source,
        })?;
        let start = std::time::Instant::now();
        let i = match self
            .detectors
            .iter()
            .position(|d| d.config().method == method)
        {
            Some(i) => i,
            None => {
                self.detectors
                    .push(detector_for(method, &self.config, self.a1)?);
                self.detectors.len() - 1
            }
        };
        let result = detect_frame(&mut self.detectors[i], frame, &view)?.clone();
        let time_ms = start.elapsed().as_secs_f64() * 1e3;
        let (floor_iou, floor_recall, obstacle_precision) = match frame.label_classes() {
            Some(l) => {
                let (a, b, c) = score(&result.mask, &l);
                (Some(a), Some(b), Some(c))
            }
            None => (None, None, None),
        };
        let expect_met = if frame.floor.is_none() {
            frame
                .meta
                .expect
                .as_ref()
                .map(|e| !e.forbidden().contains(&result.verdict))
        } else {
            None
        };
        let m = FrameMetrics {
            frame: frame.name.clone(),
            method,
            floor_iou,
            floor_recall,
            obstacle_precision,
            valid_fraction: result.valid_fraction,
            fit_rms_mm: result.fit_rms_mm,
            roll_deg: result.roll_deg,
            ground_distance_m: result.plane.map(|p| p[3]),
            verdict: result.verdict,
            expect_met,
            time_ms,
        };
        Ok((result, m))
    }
}

/// Summary of one method over a dataset.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MethodSummary {
    /// Method.
    pub method: Method,
    /// Mean floor IoU over frames with a mask.
    pub mean_floor_iou: f64,
    /// Lowest floor IoU and its frame.
    pub min_floor_iou: f64,
    /// Frame with the lowest IoU.
    pub worst_frame: String,
    /// Mean floor recall.
    pub mean_floor_recall: f64,
    /// Mean obstacle precision.
    pub mean_obstacle_precision: f64,
    /// Frames without a mask whose expectation holds / all such frames.
    pub negatives_met: usize,
    /// Frames without a mask.
    pub negatives: usize,
}

/// Summarises the metrics of one method.
pub fn summarise(method: Method, rows: &[FrameMetrics]) -> MethodSummary {
    let labelled: Vec<&FrameMetrics> = rows
        .iter()
        .filter(|r| r.method == method && r.floor_iou.is_some())
        .collect();
    let n = labelled.len().max(1) as f64;
    let mean = |f: &dyn Fn(&FrameMetrics) -> f64| labelled.iter().map(|r| f(r)).sum::<f64>() / n;
    let (mut min, mut worst) = (f64::INFINITY, String::new());
    for r in &labelled {
        let v = r.floor_iou.unwrap_or(0.0);
        if v < min {
            min = v;
            worst = r.frame.clone();
        }
    }
    let neg: Vec<&FrameMetrics> = rows
        .iter()
        .filter(|r| r.method == method && r.expect_met.is_some())
        .collect();
    MethodSummary {
        method,
        mean_floor_iou: mean(&|r| r.floor_iou.unwrap_or(0.0)),
        min_floor_iou: if labelled.is_empty() { 0.0 } else { min },
        worst_frame: worst,
        mean_floor_recall: mean(&|r| r.floor_recall.unwrap_or(0.0)),
        mean_obstacle_precision: mean(&|r| r.obstacle_precision.unwrap_or(0.0)),
        negatives_met: neg.iter().filter(|r| r.expect_met == Some(true)).count(),
        negatives: neg.len(),
    }
}

/// The targets `landsim eval --check` enforces.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Targets {
    /// Lowest acceptable mean floor IoU (0.6).
    pub mean_floor_iou: f64,
    /// Lowest acceptable per-frame floor IoU (0.3).
    pub min_floor_iou: f64,
}

impl Default for Targets {
    fn default() -> Self {
        Self {
            mean_floor_iou: 0.6,
            min_floor_iou: 0.3,
        }
    }
}

impl Targets {
    /// What `s` misses, one line each (empty when every target is met).
    pub fn misses(&self, s: &MethodSummary) -> Vec<String> {
        let mut out = Vec::new();
        if s.mean_floor_iou < self.mean_floor_iou {
            out.push(format!(
                "{}: mean floor IoU {:.3} < {:.2}",
                s.method.name(),
                s.mean_floor_iou,
                self.mean_floor_iou
            ));
        }
        if s.min_floor_iou < self.min_floor_iou {
            out.push(format!(
                "{}: floor IoU {:.3} on {} < {:.2}",
                s.method.name(),
                s.min_floor_iou,
                s.worst_frame,
                self.min_floor_iou
            ));
        }
        if s.negatives_met < s.negatives {
            out.push(format!(
                "{}: {} of {} negative frames came out as forbidden",
                s.method.name(),
                s.negatives - s.negatives_met,
                s.negatives
            ));
        }
        out
    }
}

/// Renders the overlay: a shaded depth preview (near bright, far dark, no reading black)
/// tinted green where detected ground agrees with the label, red where ground was detected
/// on a non-floor pixel, blue where labelled floor was missed; without a label, detected
/// ground is tinted green. RGB bytes, row-major.
pub fn render_overlay(frame: &LabelledFrame, predicted: &[u8]) -> Vec<u8> {
    let labels = frame.label_classes();
    let mut out = Vec::with_capacity(frame.depth.len() * 3);
    for (i, &d) in frame.depth.iter().enumerate() {
        let g = if d == 0 {
            0.0
        } else {
            230.0 - 180.0 * (f64::from(d.min(6000)) / 6000.0)
        };
        let p = predicted.get(i).copied().unwrap_or(OBSTACLE);
        let l = labels.as_ref().map(|l| l[i]);
        let tint: Option<[f64; 3]> = match (p == GROUND, l) {
            (true, Some(GROUND)) | (true, None) => Some([40.0, 220.0, 60.0]),
            (true, Some(OBSTACLE)) => Some([240.0, 40.0, 40.0]),
            (false, Some(GROUND)) => Some([50.0, 90.0, 255.0]),
            _ => None,
        };
        let px = match tint {
            Some(t) => [
                0.45 * g + 0.55 * t[0],
                0.45 * g + 0.55 * t[1],
                0.45 * g + 0.55 * t[2],
            ],
            None => [g, g, g],
        };
        out.extend(px.iter().map(|&c| c.clamp(0.0, 255.0) as u8));
    }
    out
}

/// Writes an 8-bit RGB PNG (temporary name, then renamed).
pub fn write_rgb_png(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[u8],
) -> Result<(), EvalError> {
    let (w, h) = (
        u32::try_from(width).unwrap_or(u32::MAX),
        u32::try_from(height).unwrap_or(u32::MAX),
    );
    let rgb = rgb.get(..width * height * 3).unwrap_or(rgb);
    landsim_files::png::write_png(path, w, h, landsim_files::png::PngKind::Rgb8, rgb).map_err(|e| {
        EvalError::Write {
            path: path.display().to_string(),
            message: format!("cannot {}: {}", e.action, e.cause),
        }
    })
}
