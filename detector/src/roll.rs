//! The row-histogram roll score of eq. 3.2: Σ_r max_i h_r(i, D_θ), computed on a subsampled
//! grid of the frame with the virtual rotation of [`crate::rotate`].

use crate::frame::DepthFrame;

/// Reusable buffers for scoring rotations of one frame.
#[derive(Debug, Default, Clone)]
pub struct RollScorer {
    xs: Vec<f32>,
    ys: Vec<f32>,
    bins: Vec<u16>,
    counts: Vec<u16>,
    cells: Vec<u32>,
    rowmax: Vec<u16>,
    stride: usize,
    nbins: usize,
    half_rows: usize,
}

impl RollScorer {
    /// Loads the valid readings of `frame` on a grid of `stride` pixels, binned by
    /// `bin_mm`-wide depth bins up to `max_mm`.
    pub fn prepare(&mut self, frame: &DepthFrame<'_>, stride: usize, bin_mm: f64, max_mm: u16) {
        let stride = stride.max(1);
        let k = frame.intrinsics();
        let bin_mm = bin_mm.max(1.0);
        self.xs.clear();
        self.ys.clear();
        self.bins.clear();
        self.stride = stride;
        self.nbins = (f64::from(max_mm) / bin_mm) as usize + 1;
        let inv = 1.0 / bin_mm;
        let mut far = 0.0f64;
        for v in (stride / 2..frame.height()).step_by(stride) {
            let row = frame.row(v);
            let y = v as f64 - k.cy;
            for u in (stride / 2..frame.width()).step_by(stride) {
                let d = row[u];
                let x = u as f64 - k.cx;
                far = far.max(x.abs().max(y.abs()));
                if d != 0 && d <= max_mm {
                    self.xs.push(x as f32);
                    self.ys.push(y as f32);
                    self.bins.push((f64::from(d) * inv) as u16);
                }
            }
        }
        // |ρ| ≤ √2 · max(|x|, |y|).
        self.half_rows = (far * std::f64::consts::SQRT_2 / stride as f64) as usize + 2;
        let rows = 2 * self.half_rows + 1;
        self.counts.clear();
        self.counts.resize(rows * self.nbins, 0);
        self.rowmax.clear();
        self.rowmax.resize(rows, 0);
        self.cells.resize(self.bins.len(), 0);
    }

    /// Number of samples loaded.
    pub fn samples(&self) -> usize {
        self.bins.len()
    }

    /// The score of rotation `theta` (radians): the sum over rotated rows of the row
    /// histogram's peak count.
    pub fn score(&mut self, theta: f64) -> u64 {
        let (s, c) = theta.sin_cos();
        let inv = 1.0 / self.stride as f32;
        let (a, b) = (-s as f32 * inv, c as f32 * inv);
        let off = self.half_rows as f32 + 0.5;
        let nb = self.nbins;
        let last = self.rowmax.len() - 1;
        for i in 0..self.bins.len() {
            let r = ((a * self.xs[i] + b * self.ys[i] + off).max(0.0) as usize).min(last);
            let cell = r * nb + self.bins[i] as usize;
            self.cells[i] = cell as u32;
            let n = self.counts[cell].saturating_add(1);
            self.counts[cell] = n;
            if n > self.rowmax[r] {
                self.rowmax[r] = n;
            }
        }
        let score = self.rowmax.iter().map(|&m| u64::from(m)).sum();
        // Undo only the touched cells (cheaper than clearing the whole table).
        for &c in &self.cells {
            self.counts[c as usize] = 0;
        }
        self.rowmax.fill(0);
        score
    }

    /// The best angle (radians) among `angles_deg`, with the score of each best.
    pub fn best_of(&mut self, angles_deg: impl Iterator<Item = f64>) -> Option<(f64, u64)> {
        let mut best: Option<(f64, u64)> = None;
        for deg in angles_deg {
            let sc = self.score(deg.to_radians());
            if best.is_none_or(|b| sc > b.1) {
                best = Some((deg, sc));
            }
        }
        best
    }

    /// Parabolic refinement of a peak at `deg` sampled every `step_deg`: returns the vertex
    /// of the parabola through the three scores, clamped to ±step/2.
    pub fn refine(&mut self, deg: f64, step_deg: f64) -> f64 {
        let s0 = self.score(deg.to_radians()) as f64;
        let sm = self.score((deg - step_deg).to_radians()) as f64;
        let sp = self.score((deg + step_deg).to_radians()) as f64;
        let den = sm - 2.0 * s0 + sp;
        if den >= 0.0 {
            return deg;
        }
        let off = 0.5 * (sm - sp) / den;
        deg + off.clamp(-0.5, 0.5) * step_deg
    }
}

/// Inclusive range of angles `from..=to` in `step` degrees.
pub fn angles(from: f64, to: f64, step: f64) -> impl Iterator<Item = f64> {
    let step = if step > 0.0 { step } else { 1.0 };
    let n = ((to - from) / step).floor().max(0.0) as usize;
    (0..=n).map(move |i| from + i as f64 * step)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Intrinsics;

    #[test]
    fn depth_constant_along_a_diagonal_scores_best_at_that_angle() {
        // Depth depends only on −sin θ·x + cos θ·y with θ = 20°.
        let (w, h) = (160usize, 120usize);
        let k = Intrinsics::kinect_scaled(w, h);
        let th = 20f64.to_radians();
        let data: Vec<u16> = (0..w * h)
            .map(|i| {
                let (u, v) = ((i % w) as f64 - k.cx, (i / w) as f64 - k.cy);
                (2000.0 + 8.0 * (-th.sin() * u + th.cos() * v)) as u16
            })
            .collect();
        let f = DepthFrame::new(&data, w, h, k).unwrap();
        let mut s = RollScorer::default();
        s.prepare(&f, 1, 20.0, 5000);
        let (best, _) = s.best_of(angles(-30.0, 30.0, 2.0)).unwrap();
        assert_eq!(best, 20.0);
    }

    #[test]
    fn angles_are_inclusive() {
        let v: Vec<f64> = angles(-30.0, 30.0, 2.0).collect();
        assert_eq!(v.len(), 31);
        assert_eq!(v[30], 30.0);
    }
}
