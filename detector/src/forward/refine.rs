//! Least-squares refinement of the ground model on the readings inside its band.
//!
//! The forward model with roll is w = a + b·ρ, ρ = −sin θ·x + cos θ·y + ρ₀ (x = u − c_x,
//! y = v − c_y): the inverse depth is linear in the pixel coordinates, w = α·x + β·y + γ.
//! The line search gives a, b at the searched θ from envelope rows; here the three
//! coefficients are refitted on every reading inside the band (iteratively: the band moves
//! with the fit), which also turns the searched roll step into a continuous angle. Residuals
//! in w have about the same spread at every range for a disparity sensor, so the fit is
//! unweighted.

use super::search::{band, Scoring};
use crate::frame::DepthFrame;
use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

/// The ground as w = α·x + β·y + γ (1/mm; x, y in pixels from the principal point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InversePlane {
    /// Coefficient of x, 1/mm per pixel.
    pub alpha: f64,
    /// Coefficient of y, 1/mm per pixel.
    pub beta: f64,
    /// Inverse depth at the principal point, 1/mm.
    pub gamma: f64,
}

impl InversePlane {
    /// Inverse depth at (`x`, `y`), 1/mm.
    pub fn at(&self, x: f64, y: f64) -> f64 {
        self.alpha * x + self.beta * y + self.gamma
    }

    /// The row angle θ (radians, as [`crate::rotate::RowMap`] takes it) along which w is
    /// constant, and the slope b = |∇w| (1/mm per row).
    pub fn angle_and_slope(&self) -> (f64, f64) {
        ((-self.alpha).atan2(self.beta), self.alpha.hypot(self.beta))
    }

    /// The plane in camera coordinates, metres: unit normal n (pointing from the camera
    /// toward the plane) and distance d with n·P = d.
    pub fn camera_plane(&self, fx: f64, fy: f64) -> Option<[f64; 4]> {
        // 1/Z = α·fx·X/Z + β·fy·Y/Z + γ  ⇔  (α·fx, β·fy, γ)·P = 1 (P in mm).
        let n = [self.alpha * fx, self.beta * fy, self.gamma];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        (len > 0.0 && len.is_finite())
            .then(|| [n[0] / len, n[1] / len, n[2] / len, 1.0 / (len * 1000.0)])
    }
}

/// Refits `plane` on the readings of `frame` (every `stride`-th pixel each way, valid and
/// within the cap of `sc`) inside its band, up to `rounds` times; with `roll` false α stays 0. Each round
/// is a Tukey-weighted least-squares fit (weight (1 − (e/t)²)² for a residual e in a band
/// of half-width t, so readings at the band's edge — object feet, wall bases — pull little);
/// the step to it (or half or a quarter of it) is taken only where the support (readings
/// inside the band minus the weighted readings beyond it, the search's score) does not
/// fall. Returns the refined plane, or `None` when no step was taken.
pub fn refine(
    frame: &DepthFrame<'_>,
    plane: InversePlane,
    sc: &Scoring,
    roll: bool,
    stride: usize,
    rounds: usize,
) -> Option<InversePlane> {
    let stride = stride.max(1);
    let mut cur = plane;
    let mut acc = accumulate(frame, &cur, sc, stride);
    let mut kept = None;
    'rounds: for _ in 0..rounds {
        if acc.n < 100 {
            break;
        }
        let Some(full) = solve(&acc, roll) else { break };
        // The full step, else a half and a quarter of it, whichever first keeps the support.
        for t in [1.0, 0.5, 0.25] {
            let next = InversePlane {
                alpha: cur.alpha + t * (full.alpha - cur.alpha),
                beta: cur.beta + t * (full.beta - cur.beta),
                gamma: cur.gamma + t * (full.gamma - cur.gamma),
            };
            let a = accumulate(frame, &next, sc, stride);
            if a.support >= acc.support {
                cur = next;
                acc = a;
                kept = Some(cur);
                continue 'rounds;
            }
        }
        break;
    }
    kept
}

/// Weighted normal equations and support of one plane.
struct Accumulated {
    m: [[f64; 3]; 3],
    rhs: [f64; 3],
    n: usize,
    support: f64,
}

fn accumulate(
    frame: &DepthFrame<'_>,
    cur: &InversePlane,
    sc: &Scoring,
    stride: usize,
) -> Accumulated {
    let k = frame.intrinsics();
    let mut a = Accumulated {
        m: [[0.0; 3]; 3],
        rhs: [0.0; 3],
        n: 0,
        support: 0.0,
    };
    for v in (0..frame.height()).step_by(stride) {
        let y = v as f64 - k.cy;
        let row = frame.row(v);
        for u in (0..frame.width()).step_by(stride) {
            let d = row[u];
            if d == 0 || d > sc.max_mm {
                continue;
            }
            let x = u as f64 - k.cx;
            let w = cur.at(x, y);
            if !sc.in_range(w) {
                continue;
            }
            // The band (1/(c+T), 1/(c−T)) of ground at depth c = 1/w, decided on the depth
            // (1/D ≤ 1/(c+T) ⇔ D ≥ c+T): the reciprocals are needed only inside it.
            let c = 1.0 / w;
            let t = sc.threshold.at(c);
            let dd = f64::from(d);
            if dd >= c + t {
                a.support -= sc.beyond_weight;
                continue;
            }
            if c > t && dd <= c - t {
                continue;
            }
            let (lo, hi) = band(&sc.threshold, c);
            let wd = 1.0 / dd;
            a.support += 1.0;
            let half = if wd < w { w - lo } else { hi.min(2.0 * w) - w };
            let e = (wd - w) / half.max(f64::MIN_POSITIVE);
            let q = 1.0 - e * e;
            let wt = q * q;
            // Scaled to O(1) (x, y in kilo-pixels, w in 1/m) for a well-conditioned system.
            let p = [x * 1e-3, y * 1e-3, 1.0];
            for i in 0..3 {
                for j in 0..3 {
                    a.m[i][j] += wt * p[i] * p[j];
                }
                a.rhs[i] += wt * p[i] * wd * 1e3;
            }
            a.n += 1;
        }
    }
    a
}

fn solve(a: &Accumulated, roll: bool) -> Option<InversePlane> {
    let m = Matrix3::from_fn(|i, j| a.m[i][j]);
    let rhs = Vector3::from_column_slice(&a.rhs);
    // Unscale: w[1/mm] = 1e-3·(s₀·x/1e3 + s₁·y/1e3 + s₂).
    let p = if roll {
        let s = m.lu().solve(&rhs)?;
        InversePlane {
            alpha: s[0] * 1e-6,
            beta: s[1] * 1e-6,
            gamma: s[2] * 1e-3,
        }
    } else {
        // α = 0: the 2×2 system in (β, γ).
        let m2 = Matrix2::new(a.m[1][1], a.m[1][2], a.m[2][1], a.m[2][2]);
        let s = m2.lu().solve(&Vector2::new(a.rhs[1], a.rhs[2]))?;
        InversePlane {
            alpha: 0.0,
            beta: s[0] * 1e-6,
            gamma: s[1] * 1e-3,
        }
    };
    (p.alpha.is_finite() && p.beta.is_finite() && p.gamma.is_finite()).then_some(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Threshold;
    use crate::frame::Intrinsics;

    fn scoring() -> Scoring {
        Scoring {
            threshold: Threshold::default(),
            max_mm: 5000,
            beyond_weight: 1.0,
        }
    }

    /// Depth of a floor h mm below a camera pitched down by p and rolled by `roll` (both
    /// radians): w = (sin p + (−sin θ·x + cos θ·y)·cos p / f)/h with θ the row angle.
    fn floor_frame(w: usize, h: usize, k: &Intrinsics, hmm: f64, p: f64, th: f64) -> Vec<u16> {
        (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64 - k.cx, (i / w) as f64 - k.cy);
                let rho = -th.sin() * x + th.cos() * y;
                let inv = (p.sin() + rho * p.cos() / k.fy) / hmm;
                if inv > 0.0 {
                    (1.0 / inv).round().min(65535.0) as u16
                } else {
                    0
                }
            })
            .collect()
    }

    #[test]
    fn recovers_roll_and_height_of_a_tilted_floor_from_a_nearby_start() {
        let (w, h) = (160usize, 120usize);
        let k = Intrinsics::kinect_scaled(w, h);
        let (hmm, p, th) = (1400.0, 25f64.to_radians(), 7f64.to_radians());
        let data = floor_frame(w, h, &k, hmm, p, th);
        let f = DepthFrame::new(&data, w, h, k).unwrap();
        // Start: right pitch and height, no roll.
        let start = InversePlane {
            alpha: 0.0,
            beta: p.cos() / (k.fy * hmm),
            gamma: p.sin() / hmm,
        };
        let fit = refine(&f, start, &scoring(), true, 1, 6).unwrap();
        let (theta, b) = fit.angle_and_slope();
        assert!(
            (theta.to_degrees() - 7.0).abs() < 0.2,
            "{}",
            theta.to_degrees()
        );
        assert!((b - p.cos() / (k.fy * hmm)).abs() < 0.02 * b);
        let plane = fit.camera_plane(k.fx, k.fy).unwrap();
        assert!((plane[3] - 1.4).abs() < 0.02, "height {}", plane[3]);
    }

    #[test]
    fn without_roll_alpha_stays_zero() {
        let (w, h) = (160usize, 120usize);
        let k = Intrinsics::kinect_scaled(w, h);
        let data = floor_frame(w, h, &k, 1000.0, 30f64.to_radians(), 0.0);
        let f = DepthFrame::new(&data, w, h, k).unwrap();
        let start = InversePlane {
            alpha: 0.0,
            beta: 30f64.to_radians().cos() / (k.fy * 1030.0),
            gamma: 30f64.to_radians().sin() / 1030.0,
        };
        let fit = refine(&f, start, &scoring(), false, 1, 6).unwrap();
        assert_eq!(fit.alpha, 0.0);
        assert!((fit.camera_plane(k.fx, k.fy).unwrap()[3] - 1.0).abs() < 0.01);
    }
}
