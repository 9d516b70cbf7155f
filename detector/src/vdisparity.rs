//! Baseline: V-disparity (Labayrade et al., as the thesis ran it on Kinect depth).
//!
//! Disparity is computed from depth as d = S/D with S = 400 000 mm·bin (so a bin is about
//! one Kinect disparity pixel/1.1 at the thesis's 0.6 m forward mount, which puts the ground
//! line of that setup near −45° in the Hough angle range), clipped to 1024 bins. The
//! V-disparity image holds, for every image row, the histogram of the row's disparities. A
//! Hough transform over cells with at least max(3, width/40) votes (weighted by the count)
//! finds the ground line, with θ constrained to the thesis's [−60°, −30°] (Matlab convention:
//! ρ = d·cos θ + r·sin θ). Each row's expected ground depth is S/d(r) on that line; pixels are
//! then classified with the same band as the other methods, so the threshold sweep is
//! comparable.

use crate::config::DetectorConfig;
use crate::frame::DepthFrame;

/// Disparity scale S, mm·bin.
pub const DISPARITY_SCALE: f64 = 400_000.0;
/// Number of disparity bins.
pub const DISPARITY_BINS: usize = 1024;
const THETA_STEP_DEG: f64 = 0.5;

/// Reusable buffers.
#[derive(Debug, Default, Clone)]
pub struct VDisparity {
    image: Vec<u16>,
    acc: Vec<u32>,
}

impl VDisparity {
    /// Finds the ground line and fills `expected` (one entry per image row) with the ground
    /// depth it implies (NaN where the line leaves the disparity range). Returns the line
    /// (θ degrees, ρ) or `None` when nothing voted.
    pub fn run(
        &mut self,
        frame: &DepthFrame<'_>,
        cfg: &DetectorConfig,
        expected: &mut [f64],
    ) -> Option<(f64, f64)> {
        let (w, h) = (frame.width(), frame.height());
        self.image.clear();
        self.image.resize(h * DISPARITY_BINS, 0);
        for v in 0..h {
            let out = &mut self.image[v * DISPARITY_BINS..(v + 1) * DISPARITY_BINS];
            for &d in frame.row(v) {
                if d != 0 && d <= cfg.max_depth_mm {
                    let b = ((DISPARITY_SCALE / f64::from(d)) as usize).min(DISPARITY_BINS - 1);
                    out[b] = out[b].saturating_add(1);
                }
            }
        }
        let (t0, t1) = cfg.vdisp_theta_deg;
        let (t0, t1) = (t0.min(t1), t0.max(t1));
        let n_theta = ((t1 - t0) / THETA_STEP_DEG).floor() as usize + 1;
        let rho_off = (h + DISPARITY_BINS) as f64;
        let n_rho = 2 * (h + DISPARITY_BINS) + 1;
        self.acc.clear();
        self.acc.resize(n_theta * n_rho, 0);
        let min_votes = ((w / 40) as u16).max(3);
        for v in 0..h {
            for (b, &c) in self.image[v * DISPARITY_BINS..(v + 1) * DISPARITY_BINS]
                .iter()
                .enumerate()
            {
                if c < min_votes {
                    continue;
                }
                for t in 0..n_theta {
                    let th = (t0 + t as f64 * THETA_STEP_DEG).to_radians();
                    let rho = b as f64 * th.cos() + v as f64 * th.sin();
                    let i = ((rho + rho_off).round().max(0.0) as usize).min(n_rho - 1);
                    self.acc[t * n_rho + i] += u32::from(c);
                }
            }
        }
        let (best, &votes) = self.acc.iter().enumerate().max_by_key(|&(_, &a)| a)?;
        if votes == 0 {
            expected[..h].fill(f64::NAN);
            return None;
        }
        let th = (t0 + (best / n_rho) as f64 * THETA_STEP_DEG).to_radians();
        let rho = (best % n_rho) as f64 - rho_off;
        for (v, e) in expected[..h].iter_mut().enumerate() {
            let d = (rho - v as f64 * th.sin()) / th.cos();
            *e = if d > 0.5 {
                DISPARITY_SCALE / d
            } else {
                f64::NAN
            };
        }
        Some((th.to_degrees(), rho))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Intrinsics;

    #[test]
    fn finds_a_planted_ground_line() {
        // Row v has disparity bin 100 + v (dr/dd = 1, θ = −45°): depth S/(100.5 + v).
        let (w, h) = (80usize, 200usize);
        let data: Vec<u16> = (0..w * h)
            .map(|i| (DISPARITY_SCALE / (100.5 + (i / w) as f64)).round() as u16)
            .collect();
        let f = DepthFrame::new(&data, w, h, Intrinsics::kinect_scaled(w, h)).unwrap();
        let mut vd = VDisparity::default();
        let mut e = vec![0.0; h];
        let (th, _) = vd.run(&f, &DetectorConfig::default(), &mut e).unwrap();
        assert!((th + 45.0).abs() < 1.0, "theta {th}");
        for v in [0usize, 100, 199] {
            let want = f64::from(data[v * w]);
            assert!(
                (e[v] - want).abs() / want < 0.02,
                "row {v}: {} vs {want}",
                e[v]
            );
        }
    }
}
