//! Baseline: a RANSAC plane through the back-projected points, with a depth-adaptive band.
//!
//! Points: valid readings on a 4-pixel grid, back-projected with the intrinsics (metres).
//! Hypotheses: planes through three distinct random points (a seeded SplitMix64 stream, so
//! runs repeat), scored by the number of points within the band T(z) of the plane, measured
//! along the normal; the best is refined by least squares (smallest eigenvector of the
//! inliers' covariance). A pixel is ground when its point lies within T(z) of the plane.

use crate::config::DetectorConfig;
use crate::frame::DepthFrame;
use crate::mask::{GROUND, OBSTACLE, UNKNOWN};
use nalgebra::{Matrix3, Vector3};

/// Sampling stride for the RANSAC points.
pub const STRIDE: usize = 4;

/// Reusable buffers.
#[derive(Debug, Default, Clone)]
pub struct Ransac {
    pts: Vec<[f64; 3]>,
    xs: Vec<f64>,
}

fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Ransac {
    /// Fits the plane; returns (n, d) with n·P = d (unit n, d > 0, metres) and the inlier RMS
    /// distance in mm, or `None` with fewer than 3 points or no non-degenerate hypothesis.
    pub fn fit(&mut self, frame: &DepthFrame<'_>, cfg: &DetectorConfig) -> Option<([f64; 4], f64)> {
        let k = *frame.intrinsics();
        self.pts.clear();
        for v in (STRIDE / 2..frame.height()).step_by(STRIDE) {
            for u in (STRIDE / 2..frame.width()).step_by(STRIDE) {
                let d = frame.get(u, v);
                if d != 0 && d <= cfg.max_depth_mm {
                    self.pts
                        .push(k.back_project(u as f64, v as f64, f64::from(d) * 1e-3));
                }
            }
        }
        let n = self.pts.len();
        if n < 3 {
            return None;
        }
        let band = |z: f64| cfg.threshold.at(z * 1e3) * 1e-3;
        let mut rng = cfg.seed;
        let mut best: Option<(Vector3<f64>, f64, usize)> = None;
        for _ in 0..cfg.ransac_iterations {
            let i = (splitmix(&mut rng) % n as u64) as usize;
            let j = (splitmix(&mut rng) % n as u64) as usize;
            let l = (splitmix(&mut rng) % n as u64) as usize;
            if i == j || j == l || i == l {
                continue;
            }
            let (a, b, c) = (
                Vector3::from(self.pts[i]),
                Vector3::from(self.pts[j]),
                Vector3::from(self.pts[l]),
            );
            let nrm = (b - a).cross(&(c - a));
            let len = nrm.norm();
            if len < 1e-9 {
                continue;
            }
            let nrm = nrm / len;
            let d = nrm.dot(&a);
            let score = self
                .pts
                .iter()
                .step_by(2)
                .filter(|p| (nrm.dot(&Vector3::from(**p)) - d).abs() < band(p[2]))
                .count();
            if best.as_ref().is_none_or(|b| score > b.2) {
                best = Some((nrm, d, score));
            }
        }
        let (nrm, d, _) = best?;
        // Least-squares refinement on the inliers.
        let mut centroid = Vector3::zeros();
        let mut m = 0usize;
        for p in &self.pts {
            let p = Vector3::from(*p);
            if (nrm.dot(&p) - d).abs() < band(p[2]) {
                centroid += p;
                m += 1;
            }
        }
        let (mut nrm, mut d) = (nrm, d);
        if m >= 3 {
            centroid /= m as f64;
            let mut cov = Matrix3::zeros();
            for p in &self.pts {
                let p = Vector3::from(*p);
                if (nrm.dot(&p) - d).abs() < band(p[2]) {
                    let q = p - centroid;
                    cov += q * q.transpose();
                }
            }
            let eig = cov.symmetric_eigen();
            let imin = eig.eigenvalues.imin();
            let cand = eig.eigenvectors.column(imin).into_owned();
            if cand.iter().all(|x| x.is_finite()) && cand.norm() > 0.5 {
                nrm = cand.normalize();
                d = nrm.dot(&centroid);
            }
        }
        if d < 0.0 {
            nrm = -nrm;
            d = -d;
        }
        let (mut ss, mut cnt) = (0.0, 0usize);
        for p in &self.pts {
            let p = Vector3::from(*p);
            let r = nrm.dot(&p) - d;
            if r.abs() < band(p[2]) {
                ss += r * r;
                cnt += 1;
            }
        }
        let rms = if cnt > 0 {
            (ss / cnt as f64).sqrt() * 1e3
        } else {
            f64::NAN
        };
        Some(([nrm[0], nrm[1], nrm[2], d], rms))
    }

    /// Classifies every pixel against `plane` into `mask`; returns (valid, obstacle) counts.
    pub fn classify(
        &mut self,
        frame: &DepthFrame<'_>,
        cfg: &DetectorConfig,
        plane: &[f64; 4],
        mask: &mut [u8],
    ) -> (usize, usize) {
        let k = *frame.intrinsics();
        let w = frame.width();
        self.xs.clear();
        self.xs
            .extend((0..w).map(|u| plane[0] * (u as f64 - k.cx) / k.fx));
        let (mut valid, mut obst) = (0, 0);
        for v in 0..frame.height() {
            let by = plane[1] * (v as f64 - k.cy) / k.fy + plane[2];
            for (u, &dm) in frame.row(v).iter().enumerate() {
                let m = &mut mask[v * w + u];
                if dm == 0 || dm > cfg.max_depth_mm {
                    *m = UNKNOWN;
                    continue;
                }
                let z = f64::from(dm);
                let dist = (z * (self.xs[u] + by) - plane[3] * 1e3).abs();
                valid += 1;
                if dist < cfg.threshold.at(z) {
                    *m = GROUND;
                } else {
                    *m = OBSTACLE;
                    obst += 1;
                }
            }
        }
        (valid, obst)
    }
}
