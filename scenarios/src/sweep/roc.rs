//! The threshold sweep over a labelled dataset: every method × frame × threshold, the ROC,
//! its area, the best-accuracy threshold and the per-frame accuracy and fit RMS there (the
//! thesis's figs. 3.5–3.6, panels (a), (b), (c)).
//!
//! Scoring is [`detector::eval`]'s: floor is the positive class; TDR = floor pixels called
//! ground / floor pixels, FDR = non-floor pixels called ground / non-floor pixels; pixels
//! without a reading or unlabelled are not scored; accuracy over the scored pixels. The
//! swept value is the base threshold T₀ of T(z) = max(T₀, k·z²).
//!
//! Work is spread over (method, frame) pairs with rayon; each pair owns its detector and
//! runs the thresholds in order, and the results are collected in pair order, so the
//! report does not depend on the number of threads.

use detector::dataset::LabelledFrame;
use detector::eval::{self, Confusion, RocPoint};
use detector::{realeval, DepthFrame, DetectorConfig, GroundCurve, Method};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Why a sweep could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// No frame carries a floor mask.
    #[error("no labelled frame (with floor.png or floor_weak.png) in the dataset")]
    NoLabels,
    /// A1 found no frame to calibrate on.
    #[error("a1: no frame to calibrate the reference curve on (its fit failed)")]
    NoCalibration,
    /// `lz-attitude` on a frame without a vehicle attitude.
    #[error("lz-attitude: frame {0} has no vehicle attitude (capture.vehicle_attitude_rpy_deg in meta.json); only frames from a flight have one")]
    NoAttitude(String),
    /// A frame's pixels and intrinsics do not make a depth frame.
    #[error("{name}: {message}")]
    Frame {
        /// The frame.
        name: String,
        /// Why.
        message: String,
    },
    /// A threshold or growth that is not a positive finite number.
    #[error("{0}")]
    Parameter(String),
    /// The detector refused the configuration.
    #[error("{method}: {message}")]
    Config {
        /// The method.
        method: String,
        /// Why.
        message: String,
    },
}

/// What the sweep runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepConfig {
    /// The methods, in report order.
    pub methods: Vec<Method>,
    /// The base thresholds T₀, mm, ascending.
    pub thresholds_mm: Vec<f64>,
    /// The depth growth k of T(z), mm/m² (the detector's default is 7).
    pub growth_mm_per_m2: f64,
}

/// One ROC point with its counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RocRow {
    /// T₀, mm.
    pub threshold_mm: f64,
    /// False detection rate.
    pub fdr: f64,
    /// True detection rate.
    pub tdr: f64,
    /// Accuracy over scored pixels.
    pub accuracy: f64,
    /// The pixel counts over all frames.
    pub confusion: Confusion,
}

/// One frame at the method's best threshold (panel (c)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameRow {
    /// Frame folder name.
    pub frame: String,
    /// Accuracy over the frame's scored pixels.
    pub accuracy: f64,
    /// True detection rate.
    pub tdr: f64,
    /// False detection rate.
    pub fdr: f64,
    /// The fit RMS the method reports, mm (none for a failed fit).
    pub fit_rms_mm: Option<f64>,
    /// The verdict, lower case.
    pub verdict: String,
}

/// The sweep of one method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodSweep {
    /// The method's CLI name.
    pub method: String,
    /// Area under the ROC (trapezoids, closed with (0, 0) and (1, 1)).
    pub auc: f64,
    /// The threshold with the highest accuracy (the lowest such threshold on ties), mm.
    pub best_threshold_mm: f64,
    /// The accuracy there.
    pub best_accuracy: f64,
    /// TDR there.
    pub best_tdr: f64,
    /// FDR there.
    pub best_fdr: f64,
    /// Pearson correlation of per-frame fit RMS and accuracy at the best threshold (the
    /// thesis's confidence signal: expect it negative); none with fewer than three fitted
    /// frames or no spread.
    pub rms_accuracy_correlation: Option<f64>,
    /// The ROC, one row per threshold, ascending.
    pub roc: Vec<RocRow>,
    /// Every labelled frame at the best threshold.
    pub frames: Vec<FrameRow>,
}

/// The whole sweep: what `sweep.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepReport {
    /// The dataset folder as given.
    pub dataset: String,
    /// Frames read.
    pub frames: usize,
    /// Frames with a floor mask (the ones scored).
    pub labelled_frames: usize,
    /// The swept T₀ values, mm.
    pub thresholds_mm: Vec<f64>,
    /// k of T(z), mm/m².
    pub growth_mm_per_m2: f64,
    /// The frame A1's reference curve was calibrated on (when A1 ran).
    pub a1_calibrated_on: Option<String>,
    /// One entry per method, in the order asked.
    pub methods: Vec<MethodSweep>,
}

/// One (method, frame) pair's results, one entry per threshold.
struct PairResult {
    confusion: Vec<Confusion>,
    rms: Vec<Option<f64>>,
    verdict: Vec<String>,
}

fn run_pair(
    method: Method,
    frame: &LabelledFrame,
    labels: &[u8],
    config: &SweepConfig,
    base: &DetectorConfig,
    a1: Option<GroundCurve>,
) -> Result<PairResult, SweepError> {
    let view = DepthFrame::new(
        &frame.depth,
        frame.width,
        frame.height,
        frame.meta.intrinsics,
    )
    .map_err(|e| SweepError::Frame {
        name: frame.name.clone(),
        message: e.to_string(),
    })?;
    let mut det = realeval::detector_for(method, base, a1).map_err(|e| SweepError::Config {
        method: method.name().to_string(),
        message: e.to_string(),
    })?;
    let n = config.thresholds_mm.len();
    let mut out = PairResult {
        confusion: Vec::with_capacity(n),
        rms: Vec::with_capacity(n),
        verdict: Vec::with_capacity(n),
    };
    for &t in &config.thresholds_mm {
        det.set_threshold_mm(t);
        let r = realeval::detect_frame(&mut det, frame, &view)
            .map_err(|_| SweepError::NoAttitude(frame.name.clone()))?;
        let mask = Confusion::from_masks(&r.mask, labels);
        let (rms, verdict) = (r.fit_rms_mm, r.verdict);
        out.confusion.push(mask);
        out.rms.push(rms);
        out.verdict.push(format!("{verdict:?}").to_lowercase());
    }
    Ok(out)
}

fn pearson(xs: &[f64], ys: &[f64]) -> Option<f64> {
    let n = xs.len();
    if n < 3 {
        return None;
    }
    let mx = xs.iter().sum::<f64>() / n as f64;
    let my = ys.iter().sum::<f64>() / n as f64;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (x, y) in xs.iter().zip(ys) {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx) * (x - mx);
        syy += (y - my) * (y - my);
    }
    let r = sxy / (sxx * syy).sqrt();
    r.is_finite().then_some(r)
}

fn sum(c: &mut Confusion, o: &Confusion) {
    c.tp += o.tp;
    c.fn_ += o.fn_;
    c.fp += o.fp;
    c.tn += o.tn;
    c.unknown += o.unknown;
}

/// The index of the highest accuracy (the first on ties; NaN never wins).
fn best_index(points: &[RocPoint]) -> usize {
    let mut best = 0;
    for (i, p) in points.iter().enumerate() {
        let b = points[best].accuracy;
        if p.accuracy > b || (b.is_nan() && !p.accuracy.is_nan()) {
            best = i;
        }
    }
    best
}

fn summarise(
    method: Method,
    config: &SweepConfig,
    names: &[&str],
    pairs: &[PairResult],
) -> MethodSweep {
    let n = config.thresholds_mm.len();
    let totals: Vec<Confusion> = (0..n)
        .map(|i| {
            let mut c = Confusion::default();
            for p in pairs {
                sum(&mut c, &p.confusion[i]);
            }
            c
        })
        .collect();
    let points: Vec<RocPoint> = config
        .thresholds_mm
        .iter()
        .zip(&totals)
        .map(|(&t, c)| RocPoint {
            threshold: t,
            fdr: c.false_detection_rate(),
            tdr: c.true_detection_rate(),
            accuracy: c.accuracy(),
        })
        .collect();
    let best = best_index(&points);
    let roc: Vec<RocRow> = points
        .iter()
        .zip(&totals)
        .map(|(p, c)| RocRow {
            threshold_mm: p.threshold,
            fdr: p.fdr,
            tdr: p.tdr,
            accuracy: p.accuracy,
            confusion: *c,
        })
        .collect();
    let frames: Vec<FrameRow> = names
        .iter()
        .zip(pairs)
        .map(|(name, p)| {
            let c = p.confusion[best];
            FrameRow {
                frame: name.to_string(),
                accuracy: c.accuracy(),
                tdr: c.true_detection_rate(),
                fdr: c.false_detection_rate(),
                fit_rms_mm: p.rms[best],
                verdict: p.verdict[best].clone(),
            }
        })
        .collect();
    let (xs, ys): (Vec<f64>, Vec<f64>) = frames
        .iter()
        .filter_map(|f| {
            let r = f.fit_rms_mm?;
            (r.is_finite() && f.accuracy.is_finite()).then_some((r, f.accuracy))
        })
        .unzip();
    let p = points[best];
    MethodSweep {
        method: method.name().to_string(),
        auc: eval::auc(&points),
        best_threshold_mm: p.threshold,
        best_accuracy: p.accuracy,
        best_tdr: p.tdr,
        best_fdr: p.fdr,
        rms_accuracy_correlation: pearson(&xs, &ys),
        roc,
        frames,
    }
}

/// Runs the sweep over `frames` (those without a floor mask are read but not scored);
/// `progress` is called once per finished (method, frame) pair, from any thread.
pub fn sweep(
    dataset: &str,
    frames: &[LabelledFrame],
    config: &SweepConfig,
    progress: &(dyn Fn() + Sync),
) -> Result<SweepReport, SweepError> {
    let t = &config.thresholds_mm;
    if t.is_empty() || !t.iter().all(|x| x.is_finite() && *x > 0.0) {
        return Err(SweepError::Parameter(
            "thresholds must be positive millimetres".into(),
        ));
    }
    if !(config.growth_mm_per_m2.is_finite() && config.growth_mm_per_m2 >= 0.0) {
        return Err(SweepError::Parameter(format!(
            "growth {} mm/m²: expected a finite value >= 0",
            config.growth_mm_per_m2
        )));
    }
    let labelled: Vec<(&LabelledFrame, Vec<u8>)> = frames
        .iter()
        .filter_map(|f| f.label_classes().map(|l| (f, l)))
        .collect();
    if labelled.is_empty() {
        return Err(SweepError::NoLabels);
    }
    let mut base = DetectorConfig::default();
    base.threshold.growth_mm_per_m2 = config.growth_mm_per_m2;
    let wants_a1 = config.methods.iter().any(|m| m.info().needs_calibration);
    let a1 = if wants_a1 {
        Some(realeval::calibrate_a1(frames, base.max_depth_mm).ok_or(SweepError::NoCalibration)?)
    } else {
        None
    };
    if config.methods.iter().any(|m| m.info().needs_attitude) {
        if let Some((f, _)) = labelled
            .iter()
            .find(|(f, _)| f.vehicle_attitude().is_none())
        {
            return Err(SweepError::NoAttitude(f.name.clone()));
        }
    }
    let curve = a1.as_ref().map(|(_, c)| *c);
    let tasks: Vec<(usize, usize)> = (0..config.methods.len())
        .flat_map(|m| (0..labelled.len()).map(move |f| (m, f)))
        .collect();
    let results: Vec<Result<PairResult, SweepError>> = tasks
        .par_iter()
        .map(|&(m, f)| {
            let (frame, labels) = &labelled[f];
            let r = run_pair(config.methods[m], frame, labels, config, &base, curve);
            progress();
            r
        })
        .collect();
    let mut results = results.into_iter();
    let names: Vec<&str> = labelled.iter().map(|(f, _)| f.name.as_str()).collect();
    let mut methods = Vec::with_capacity(config.methods.len());
    for &m in &config.methods {
        let pairs: Vec<PairResult> = results
            .by_ref()
            .take(labelled.len())
            .collect::<Result<_, _>>()?;
        methods.push(summarise(m, config, &names, &pairs));
    }
    Ok(SweepReport {
        dataset: dataset.to_string(),
        frames: frames.len(),
        labelled_frames: labelled.len(),
        thresholds_mm: config.thresholds_mm.clone(),
        growth_mm_per_m2: config.growth_mm_per_m2,
        a1_calibrated_on: a1.map(|(name, _)| name),
        methods,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pearson_of_a_line_is_one() {
        let r = pearson(&[1.0, 2.0, 3.0, 4.0], &[2.0, 4.0, 6.0, 8.0]).unwrap();
        assert!((r - 1.0).abs() < 1e-12);
        let r = pearson(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]).unwrap();
        assert!((r + 1.0).abs() < 1e-12);
        assert_eq!(pearson(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]), None);
        assert_eq!(pearson(&[1.0, 2.0], &[1.0, 2.0]), None);
    }

    #[test]
    fn best_is_the_first_highest_accuracy() {
        let p = |t, a| RocPoint {
            threshold: t,
            fdr: 0.0,
            tdr: 0.0,
            accuracy: a,
        };
        assert_eq!(best_index(&[p(1.0, 0.5), p(2.0, 0.9), p(3.0, 0.9)]), 1);
        assert_eq!(best_index(&[p(1.0, f64::NAN), p(2.0, 0.1)]), 1);
    }
}
