//! A2, pitch compensated (thesis 3.1.2): envelope → median → exclusion rules → curve fit →
//! per-pixel band. A3 and the LZ variants run the same stages on rotated/flipped rows.
//!
//! One addition to the thesis: the envelope is a row *maximum*, so on noisy ground it sits
//! above the mean ground depth by the noise's upper tail (≈ +20 mm at 2 m for a Kinect:
//! the row maximum of 640 readings with σ = 6 mm and 11.5 mm disparity steps). Compared with
//! T = 30 mm that bias alone would mark a third of the ground as obstacle. After the fit we
//! therefore rescale the curve by the median of D/C over readings near it (within
//! (C − 3T, C + T), on every second row and fourth column): one multiplicative factor, which keeps
//! the double-exponential form and follows the noise's growth with depth. The reported
//! `fit_rms_mm` is still the RMS of the envelope fit, the thesis's confidence signal.

use crate::classify;
use crate::config::DetectorConfig;
use crate::curve::{self, CurveFit, FitError, GroundCurve};
use crate::envelope;
use crate::exclusion::{self, Exclusions};
use crate::frame::DepthFrame;
use crate::rotate::RowMap;

const RATIO_LO: f64 = 0.9;
const RATIO_STEP: f64 = 0.0005;
const RATIO_BINS: usize = 300;
/// Refinement rounds of [`CurveStage::fit`].
pub const REFIT_ROUNDS: usize = 3;

/// Buffers of the curve stages, reused frame to frame.
#[derive(Debug, Default, Clone)]
pub struct CurveStage {
    /// Envelope per row (0 = none).
    pub env: Vec<u16>,
    /// Valid readings per row.
    pub count: Vec<u32>,
    /// Median-filtered envelope (NaN = excluded).
    pub filtered: Vec<f64>,
    /// Rows kept for the fit.
    pub keep: Vec<bool>,
    order: Vec<usize>,
    keep_backup: Vec<bool>,
    fit_rows: Vec<f64>,
    fit_z: Vec<f64>,
    /// Expected ground depth per row, mm.
    pub expected: Vec<f64>,
    /// Lower band edge per row.
    pub lo: Vec<u16>,
    /// Upper band edge per row.
    pub hi: Vec<u16>,
    inv_c: Vec<f32>,
    hist: Vec<u32>,
}

impl CurveStage {
    fn size(&mut self, rows: usize) {
        self.env.resize(rows, 0);
        self.count.resize(rows, 0);
        self.filtered.resize(rows, f64::NAN);
        self.keep.resize(rows, false);
        if self.keep_backup.capacity() < rows {
            self.keep_backup.reserve(rows - self.keep_backup.len());
        }
        self.expected.resize(rows, f64::NAN);
        self.lo.resize(rows, 0);
        self.hi.resize(rows, 0);
        self.inv_c.resize(rows, 0.0);
        if self.order.capacity() < rows {
            self.order.reserve(rows - self.order.len());
        }
        if self.fit_rows.capacity() < rows {
            self.fit_rows.reserve(rows - self.fit_rows.len());
            self.fit_z.reserve(rows - self.fit_z.len());
        }
        self.hist.resize(RATIO_BINS, 0);
    }

    /// Computes the envelope of `frame` along the rows of `map` and its median filter.
    pub fn envelope(&mut self, frame: &DepthFrame<'_>, map: &RowMap, cfg: &DetectorConfig) {
        let rows = map.rows();
        self.size(rows);
        envelope::row_envelope(frame, map, cfg.max_depth_mm, &mut self.env, &mut self.count);
        let max_count = self.count[..rows].iter().copied().max().unwrap_or(0);
        let min_count = (max_count / 50).max(2).min(max_count.max(1));
        envelope::median_filter(
            &self.env[..rows],
            &self.count[..rows],
            min_count,
            cfg.median_window,
            &mut self.filtered[..rows],
        );
    }

    /// S of eq. 4.1 over the filtered envelope.
    pub fn slope_sum(&self, rows: usize) -> f64 {
        envelope::slope_sum(&self.filtered[..rows])
    }

    /// Reverses the rows (a flip upside down).
    pub fn reverse(&mut self, rows: usize) {
        self.env[..rows].reverse();
        self.count[..rows].reverse();
        self.filtered[..rows].reverse();
    }

    /// Applies the exclusion rules and fits the curve to the kept rows, then refines: rows
    /// whose envelope is more than 2·T off the fitted curve are dropped and the curve refitted,
    /// up to [`REFIT_ROUNDS`] times, while fewer than a quarter of the rows would go and the
    /// RMS falls (the iterative refinement the thesis proposes as future
    /// work; it removes drop-off and object rows whose edges are too gradual for the jump
    /// rules).
    pub fn fit(
        &mut self,
        rows: usize,
        cfg: &DetectorConfig,
    ) -> (Result<CurveFit, FitError>, Exclusions) {
        let mut ex = exclusion::select_rows(
            &self.filtered[..rows],
            &cfg.threshold,
            &mut self.keep,
            &mut self.order,
        );
        let mut result = self.fit_kept(rows);
        for _ in 0..REFIT_ROUNDS {
            let Ok(f) = &result else { break };
            let (curve, rms) = (f.curve, f.rms_mm);
            let off = |r: usize, z: f64| {
                let c = curve.eval(r as f64);
                (z - c).abs() > 2.0 * cfg.threshold.at(c)
            };
            let dropped = (0..rows)
                .filter(|&r| self.keep[r] && off(r, self.filtered[r]))
                .count();
            // Nothing to drop, or the fit is off over much of the profile (refining would
            // chase it further): stop.
            if dropped == 0 || 4 * dropped > ex.kept {
                break;
            }
            self.keep_backup.clear();
            self.keep_backup.extend_from_slice(&self.keep[..rows]);
            for r in 0..rows {
                if self.keep[r] && off(r, self.filtered[r]) {
                    self.keep[r] = false;
                }
            }
            let refit = self.fit_kept(rows);
            if refit.as_ref().is_ok_and(|g| g.rms_mm < rms) {
                ex.refit += dropped;
                ex.kept -= dropped.min(ex.kept);
                result = refit;
            } else {
                self.keep[..rows].copy_from_slice(&self.keep_backup);
                break;
            }
        }
        (result, ex)
    }

    fn fit_kept(&mut self, rows: usize) -> Result<CurveFit, FitError> {
        self.fit_rows.clear();
        self.fit_z.clear();
        for r in 0..rows {
            if self.keep[r] {
                self.fit_rows.push(r as f64);
                self.fit_z.push(self.filtered[r]);
            }
        }
        curve::fit(&self.fit_rows, &self.fit_z)
    }

    /// Sets the expected depth of every row from `curve`.
    pub fn expect_curve(&mut self, curve: &GroundCurve, rows: usize) {
        for (r, e) in self.expected[..rows].iter_mut().enumerate() {
            *e = curve.eval(r as f64);
        }
    }

    /// The median of D/C over readings near the expected depth (see the module doc), or 1
    /// when fewer than 50 readings are near it.
    pub fn bias_factor(
        &mut self,
        frame: &DepthFrame<'_>,
        map: &RowMap,
        cfg: &DetectorConfig,
    ) -> f64 {
        let rows = map.rows();
        for r in 0..rows {
            let c = self.expected[r];
            if c.is_finite() && c > 0.0 {
                let t = cfg.threshold.at(c);
                self.lo[r] = (c - 3.0 * t).clamp(0.0, 65535.0) as u16;
                self.hi[r] = (c + t).clamp(0.0, 65535.0) as u16;
                self.inv_c[r] = (1.0 / c) as f32;
            } else {
                self.lo[r] = u16::MAX;
                self.hi[r] = 0;
                self.inv_c[r] = 0.0;
            }
        }
        self.hist.fill(0);
        let scale = (1.0 / RATIO_STEP) as f32;
        let last_bin = RATIO_BINS - 1;
        let last = rows - 1;
        let mut n = 0u32;
        for v in (0..frame.height()).step_by(2) {
            let row = frame.row(v);
            let (start, step) = map.fixed_point_row(v);
            for u in (0..frame.width()).step_by(4) {
                let d = row[u];
                let r = (((start + u as i64 * step).max(0) >> 16) as usize).min(last);
                if d > self.lo[r] && d < self.hi[r] && d <= cfg.max_depth_mm {
                    let ratio = f32::from(d) * self.inv_c[r];
                    let b = (((ratio - RATIO_LO as f32) * scale).max(0.0) as usize).min(last_bin);
                    self.hist[b] += 1;
                    n += 1;
                }
            }
        }
        if n < 50 {
            return 1.0;
        }
        let half = n.div_ceil(2);
        let mut acc = 0;
        for (b, &h) in self.hist.iter().enumerate() {
            acc += h;
            if acc >= half {
                return RATIO_LO + (b as f64 + 0.5) * RATIO_STEP;
            }
        }
        1.0
    }

    /// Turns the expected depths into ground bands.
    pub fn bands(&mut self, rows: usize, cfg: &DetectorConfig) {
        classify::bands(
            &self.expected[..rows],
            &cfg.threshold,
            &mut self.lo[..rows],
            &mut self.hi[..rows],
        );
    }
}
