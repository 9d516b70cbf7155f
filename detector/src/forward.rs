//! Forward-view ground model for A2 and A3 (thesis chapter 3 with a sensor looking ahead
//! rather than down).
//!
//! In a forward or oblique view the envelope E(r) (the row maximum, eq. 3.3) is the floor
//! only on some rows: rows above the floor's far edge see walls and furniture, rows where a
//! shiny floor returns no readings or furniture hides it carry an object's depth, and the
//! far floor is noisy. The thesis's exclusion rules assume one monotone run with a few
//! plateaus; on real rooms they often keep the wrong run. This module keeps the envelope
//! (and the A3 roll search) but replaces the double-exponential fit by the curve a plane
//! actually makes: for a floor at height h below a camera pitched down by θ,
//! 1/z = (sin θ + (v − c_y) cos θ / f_y) / h, so the inverse envelope is a *line* in the
//! (rotated) row index, w(r) = a + b·r, with b > 0 (depth grows toward the top).
//!
//! The line is found by an exhaustive two-row search over a subsample of the valid rows
//! (deterministic), scored by the rows whose envelope lies within the band T(E) of it minus
//! the rows that lie beyond it (the floor is the farthest surface of a row, so a line with
//! readings beyond it is an object plane such as a desk top), with the slope limited to
//! floors between [`ForwardConfig::min_height_m`] and [`ForwardConfig::max_height_m`]
//! below the camera. Walls facing the camera have b < 0 and are never chosen. The best line
//! is refined by least squares on its inliers; then the A2 stages (bias rescale, bands,
//! classification, verdict) run unchanged.

use crate::a2::CurveStage;
use crate::classify::{self, Counts};
use crate::config::DetectorConfig;
use crate::frame::DepthFrame;
use crate::result::DetectionResult;
use crate::roll::RollScorer;
use crate::rotate::RowMap;
use crate::verdict::{Components, Reason, Verdict};
use crate::{a3, Method};

/// Parameters of the forward-view model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ForwardConfig {
    /// Lowest camera height above the floor the slope search admits, m.
    pub min_height_m: f64,
    /// Highest camera height above the floor the slope search admits, m.
    pub max_height_m: f64,
    /// Steepest downward pitch the slope search admits, degrees. A forward view: near 90°
    /// the floor's inverse depth is flat in the rows, like a wall's, and the two cannot be
    /// told apart by slope (use [`crate::Method::Lz`] for a down-facing camera).
    pub max_pitch_down_deg: f64,
    /// Rows sampled for the two-row line hypotheses.
    pub candidate_rows: usize,
    /// Weight of a row beyond the line against a row on it.
    pub beyond_weight: f64,
    /// Fraction of each row's farthest readings ignored by the envelope (at least two):
    /// real frames carry isolated readings beyond the floor (reflections, mixed pixels at
    /// depth edges), which the plain row maximum follows.
    pub drop_fraction: f64,
}

impl Default for ForwardConfig {
    fn default() -> Self {
        Self {
            min_height_m: 0.2,
            max_height_m: 3.0,
            max_pitch_down_deg: 60.0,
            candidate_rows: 120,
            beyond_weight: 1.0,
            drop_fraction: 0.03,
        }
    }
}

/// The fitted inverse-depth line w(r) = a + b·r (1/mm, r in rotated rows).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InverseLine {
    /// Intercept, 1/mm.
    pub a: f64,
    /// Slope, 1/mm per row.
    pub b: f64,
}

impl InverseLine {
    /// Expected depth at row `r`, mm (NaN above the horizon).
    pub fn depth(&self, r: f64) -> f64 {
        let w = self.a + self.b * r;
        if w > 0.0 {
            1.0 / w
        } else {
            f64::NAN
        }
    }
}

/// Buffers and settings of the forward-view detector; reused frame to frame.
#[derive(Debug, Clone, Default)]
pub struct ForwardDetector {
    /// Model parameters.
    pub forward: ForwardConfig,
    stage: CurveStage,
    scorer: RollScorer,
    components: Components,
    rows: Vec<usize>,
    inlier: Vec<bool>,
    per_row: Vec<Vec<u16>>,
    env: Vec<u16>,
    count: Vec<u32>,
    /// The line of the last frame, if one was found.
    pub line: Option<InverseLine>,
}

impl ForwardDetector {
    /// A detector with `forward` parameters.
    pub fn new(forward: ForwardConfig) -> Self {
        Self {
            forward,
            ..Self::default()
        }
    }

    /// Runs A2 (`roll` false) or A3 (`roll` true) with the forward-view model on `frame`,
    /// using `cfg` for thresholds and verdict limits.
    pub fn detect(
        &mut self,
        frame: &DepthFrame<'_>,
        cfg: &DetectorConfig,
        roll: bool,
    ) -> DetectionResult {
        let (w, h) = (frame.width(), frame.height());
        let mut r = DetectionResult::empty(if roll { Method::A3 } else { Method::A2 });
        r.width = w;
        r.height = h;
        r.mask.resize(w * h, crate::mask::UNKNOWN);
        let map = if roll {
            let deg = a3::search_roll(&mut self.scorer, frame, cfg);
            let k = frame.intrinsics();
            RowMap::new(deg.to_radians(), false, w, h, k.cx, k.cy)
        } else {
            RowMap::identity(w, h)
        };
        r.roll_deg = map.theta().to_degrees();
        let rows = map.rows();
        self.stage.envelope(frame, &map, cfg);
        self.robust_envelope(frame, &map, cfg);
        self.line = self.fit_line(rows, cfg, frame.intrinsics().fy);
        let counts = match self.line {
            Some(line) => {
                let mut se = 0.0;
                let mut n = 0usize;
                for i in 0..rows {
                    let e = self.stage.filtered[i];
                    let c = line.depth(i as f64);
                    self.stage.expected[i] = if c.is_finite() && c <= f64::from(cfg.max_depth_mm) {
                        c
                    } else {
                        f64::NAN
                    };
                    if c.is_finite()
                        && c <= f64::from(cfg.max_depth_mm)
                        && (e - c).abs() < cfg.threshold.at(c)
                    {
                        se += (e - c) * (e - c);
                        n += 1;
                    }
                }
                r.fit_rms_mm = Some(if n > 0 { (se / n as f64).sqrt() } else { 0.0 });
                let k = self.stage.bias_factor(frame, &map, cfg);
                for e in self.stage.expected[..rows].iter_mut() {
                    *e *= k;
                }
                self.stage.bands(rows, cfg);
                Some(classify::classify(
                    frame,
                    &map,
                    &self.stage.lo,
                    &self.stage.hi,
                    cfg.max_depth_mm,
                    &mut r.mask,
                ))
            }
            None => None,
        };
        let classified = counts.is_some();
        let counts = counts.unwrap_or_else(|| Counts {
            valid: classify::all_unknown(frame, cfg.max_depth_mm, &mut r.mask),
            obstacle: 0,
        });
        let total = (w * h).max(1) as f64;
        r.valid_fraction = counts.valid as f64 / total;
        r.obstacle_fraction = if counts.valid > 0 {
            counts.obstacle as f64 / counts.valid as f64
        } else {
            0.0
        };
        if classified {
            let min = cfg.min_obstacle_m;
            self.components.label(frame, &r.mask, 0.5 * min * min);
            r.obstacles = self.components.count;
            r.largest_obstacle_m2 = self.components.largest_m2;
        }
        let (verdict, reason) =
            if r.valid_fraction < cfg.min_valid_fraction || counts.valid < cfg.min_valid_pixels {
                (Verdict::Unknown, Reason::TooFewReadings)
            } else if !classified {
                (Verdict::Unknown, Reason::FitFailed)
            } else if r
                .fit_rms_mm
                .is_some_and(|e| e.is_nan() || e > cfg.max_fit_rms_mm)
            {
                (Verdict::Unknown, Reason::FitUntrusted)
            } else if r.obstacles > 0 {
                (Verdict::Unsafe, Reason::Obstacle)
            } else {
                (Verdict::Safe, Reason::Clear)
            };
        r.verdict = verdict;
        r.reason = reason;
        r
    }

    /// Replaces the stage's filtered envelope by the median-filtered row quantile that
    /// ignores the farthest [`ForwardConfig::drop_fraction`] of each row's readings.
    fn robust_envelope(&mut self, frame: &DepthFrame<'_>, map: &RowMap, cfg: &DetectorConfig) {
        let rows = map.rows();
        self.per_row.resize_with(rows, Vec::new);
        for r in self.per_row.iter_mut() {
            r.clear();
        }
        let last = rows - 1;
        for v in 0..frame.height() {
            let (start, step) = map.fixed_point_row(v);
            for (u, &d) in frame.row(v).iter().enumerate() {
                if d != 0 && d <= cfg.max_depth_mm {
                    let r = (((start + u as i64 * step).max(0) >> 16) as usize).min(last);
                    self.per_row[r].push(d);
                }
            }
        }
        self.env.resize(rows, 0);
        self.count.resize(rows, 0);
        for (i, r) in self.per_row.iter_mut().enumerate() {
            self.count[i] = r.len() as u32;
            if r.is_empty() {
                self.env[i] = 0;
                continue;
            }
            r.sort_unstable();
            let drop = ((r.len() as f64 * self.forward.drop_fraction) as usize)
                .max(2)
                .min(r.len() - 1);
            self.env[i] = r[r.len() - 1 - drop];
        }
        let max_count = self.count.iter().copied().max().unwrap_or(0);
        let min_count = (max_count / 50).max(2).min(max_count.max(1));
        crate::envelope::median_filter(
            &self.env,
            &self.count,
            min_count,
            cfg.median_window,
            &mut self.stage.filtered[..rows],
        );
    }

    /// The two-row line search and least-squares refinement on the filtered envelope.
    fn fit_line(&mut self, rows: usize, cfg: &DetectorConfig, fy: f64) -> Option<InverseLine> {
        let env = &self.stage.filtered[..rows];
        self.rows.clear();
        self.rows
            .extend((0..rows).filter(|&i| env[i].is_finite() && env[i] > 0.0));
        self.inlier.clear();
        self.inlier.resize(rows, false);
        if self.rows.len() < 10 {
            return None;
        }
        // b = cos θ / (h · f_y) (1/mm per row) for h in [min, max] and θ up to the steepest pitch.
        let b_max = 1.0 / (self.forward.min_height_m * 1000.0 * fy);
        let b_min = self.forward.max_pitch_down_deg.to_radians().cos().max(0.0)
            / (self.forward.max_height_m * 1000.0 * fy);
        let n = self.rows.len();
        let step = (n / self.forward.candidate_rows.max(2)).max(1);
        let th = cfg.threshold;
        // Support of a line: rows whose envelope lies within the band T(c) of it, minus the
        // weighted rows whose envelope lies beyond it (the floor is the farthest surface of
        // its row, so a line with readings beyond it is an object plane).
        let beyond_weight = self.forward.beyond_weight;
        let score = |line: &InverseLine| -> f64 {
            let mut s = 0.0;
            for &i in &self.rows {
                let c = line.depth(i as f64);
                let e = env[i];
                if !c.is_finite() {
                    s -= beyond_weight;
                    continue;
                }
                let t = th.at(c);
                if (e - c).abs() < t {
                    s += 1.0;
                } else if e > c + t {
                    s -= beyond_weight;
                }
            }
            s
        };
        let mut best: Option<(f64, InverseLine)> = None;
        let cand: Vec<usize> = self.rows.iter().copied().step_by(step).collect();
        for (ia, &ra) in cand.iter().enumerate() {
            for &rb in &cand[ia + 1..] {
                let (wa, wb) = (1.0 / env[ra], 1.0 / env[rb]);
                let b = (wb - wa) / (rb as f64 - ra as f64);
                if !(b >= b_min && b <= b_max) {
                    continue;
                }
                let line = InverseLine {
                    a: wa - b * ra as f64,
                    b,
                };
                let s = score(&line);
                if best.is_none_or(|(bs, _)| s > bs) {
                    best = Some((s, line));
                }
            }
        }
        let (_, mut line) = best?;
        for _ in 0..3 {
            let (mut sx, mut sy, mut sxx, mut sxy, mut m) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for &i in &self.rows {
                let c = line.depth(i as f64);
                let ok = c.is_finite() && (env[i] - c).abs() < th.at(c);
                self.inlier[i] = ok;
                if ok {
                    let (x, y) = (i as f64, 1.0 / env[i]);
                    sx += x;
                    sy += y;
                    sxx += x * x;
                    sxy += x * y;
                    m += 1.0;
                }
            }
            let den = m * sxx - sx * sx;
            if m < 3.0 || den.abs() < 1e-9 {
                break;
            }
            let b = (m * sxy - sx * sy) / den;
            if !(b >= b_min && b <= b_max) {
                break;
            }
            line = InverseLine {
                a: (sy - b * sx) / m,
                b,
            };
        }
        Some(line)
    }
}
