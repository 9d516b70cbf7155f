//! The thesis's ground curve f(y) = a·e^(b·y) + c·e^(d·y) (eq. 3.1) and its least-squares fit
//! by Levenberg–Marquardt.
//!
//! Choices the thesis leaves open (it used Matlab's curve fitting defaults):
//! - The fit runs on normalised coordinates, t = (y − y₀)/span ∈ [0, 1] and depth divided by
//!   its mean, so all four parameters are of order one and the normal equations are well
//!   conditioned; the coefficients are converted back to row units afterwards.
//! - Initial guess: a log-linear least-squares fit ln z = ln A + B·t gives the single
//!   exponential that best matches; the double exponential starts as A/2·e^((B−δ)t) +
//!   A/2·e^((B+δ)t) for δ ∈ {0.5, 2, 5} (a single exponential with added curvature), and the
//!   best converged start wins. A start that already fits within 1 % of the mean depth (20 mm
//!   at 2 m, several times the envelope noise) is accepted at once.
//! - At most [`MAX_FIT_POINTS`] points are used: longer profiles are decimated evenly (the
//!   median-filtered envelope is smooth over a few rows, so this loses nothing but time).
//! - A nearly flat profile (level down-facing camera) needs no special case: the log-linear
//!   slope is ≈ 0 and LM settles in the valley a + c = mean with b, d ≈ 0, at noise-level RMS.
//! - Failure is clean: fewer than [`MIN_FIT_POINTS`] points, a zero row span, non-finite
//!   input, or no start converging within [`MAX_ITERATIONS`] iterations gives a [`FitError`].

use nalgebra::{Matrix4, Vector4};
use thiserror::Error;

/// Largest number of points fitted; longer inputs are decimated evenly.
pub const MAX_FIT_POINTS: usize = 160;
/// Relative RMS below which the first converged start is accepted.
const GOOD_FIT: f64 = 0.01;
/// Fewest points a fit accepts.
pub const MIN_FIT_POINTS: usize = 8;
/// Iteration limit of one LM run.
pub const MAX_ITERATIONS: usize = 200;
/// Largest |exponent| over the normalised row span accepted during the fit (e^60 ≈ 1e26).
const MAX_EXPONENT: f64 = 60.0;
/// Converged when an accepted step lowers the cost by less than this fraction (the RMS then
/// moves by under 5 ppm, far below the sensor's resolution).
const REL_TOL: f64 = 1e-5;

/// The ground curve f(y) = a·e^(b·y) + c·e^(d·y): expected ground depth (mm) at row y.
///
/// ```
/// let c = detector::GroundCurve { a: 1000.0, b: 0.0, c: 1000.0, d: 0.0 };
/// assert_eq!(c.eval(123.0), 2000.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GroundCurve {
    /// First amplitude, mm.
    pub a: f64,
    /// First rate, per row.
    pub b: f64,
    /// Second amplitude, mm.
    pub c: f64,
    /// Second rate, per row.
    pub d: f64,
}

impl GroundCurve {
    /// The curve's value at row `y` (mm).
    pub fn eval(&self, y: f64) -> f64 {
        self.a * (self.b * y).exp() + self.c * (self.d * y).exp()
    }

    /// The curve scaled by `k` (both amplitudes multiplied).
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            a: self.a * k,
            b: self.b,
            c: self.c * k,
            d: self.d,
        }
    }
}

/// A converged fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveFit {
    /// The fitted curve in row units.
    pub curve: GroundCurve,
    /// Root-mean-square residual over the fitted points, mm.
    pub rms_mm: f64,
    /// LM iterations of the winning start.
    pub iterations: usize,
}

/// Why a fit failed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FitError {
    /// Not enough points (or all at one row).
    #[error("too few points to fit the ground curve: {got}, need {need} over more than one row")]
    TooFewPoints {
        /// Points given.
        got: usize,
        /// Points needed.
        need: usize,
    },
    /// A value was not finite or not positive.
    #[error("ground-curve data not finite or not positive")]
    BadData,
    /// No start converged.
    #[error("ground-curve fit did not converge in {iterations} iterations")]
    NotConverged {
        /// Iterations spent in total.
        iterations: usize,
    },
}

/// Fits f(y) = a·e^(b·y) + c·e^(d·y) to (`rows[i]`, `depths[i]`) in the least-squares sense.
/// Allocates nothing.
///
/// ```
/// let rows: Vec<f64> = (0..100).map(f64::from).collect();
/// let z: Vec<f64> = rows.iter().map(|&y| 3000.0 * (-0.004 * y).exp() + 500.0).collect();
/// let fit = detector::curve::fit(&rows, &z).unwrap();
/// assert!(fit.rms_mm < 1.0);
/// ```
pub fn fit(rows: &[f64], depths: &[f64]) -> Result<CurveFit, FitError> {
    let n = rows.len().min(depths.len());
    if n < MIN_FIT_POINTS {
        return Err(FitError::TooFewPoints {
            got: n,
            need: MIN_FIT_POINTS,
        });
    }
    let (rows, depths) = (&rows[..n], &depths[..n]);
    let step = n.div_ceil(MAX_FIT_POINTS);
    let mut y0 = f64::INFINITY;
    let mut y1 = f64::NEG_INFINITY;
    let mut sum = 0.0;
    for (&y, &z) in rows.iter().zip(depths) {
        if !y.is_finite() || !z.is_finite() || z <= 0.0 {
            return Err(FitError::BadData);
        }
        y0 = y0.min(y);
        y1 = y1.max(y);
        sum += z;
    }
    let span = y1 - y0;
    if span <= 0.0 {
        return Err(FitError::TooFewPoints {
            got: n,
            need: MIN_FIT_POINTS,
        });
    }
    let scale = sum / n as f64;
    let data = Data {
        rows,
        depths,
        step,
        y0,
        inv_span: 1.0 / span,
        inv_scale: 1.0 / scale,
    };

    // Log-linear single-exponential guess.
    let (mut st, mut sl, mut stt, mut stl) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..data.len() {
        let (t, z) = data.point(i);
        let l = z.ln();
        st += t;
        sl += l;
        stt += t * t;
        stl += t * l;
    }
    let nf = data.len() as f64;
    let den = nf * stt - st * st;
    let slope = if den.abs() > 1e-12 {
        (nf * stl - st * sl) / den
    } else {
        0.0
    };
    let slope = slope.clamp(-MAX_EXPONENT / 2.0, MAX_EXPONENT / 2.0);
    let amp = ((sl - slope * st) / nf).exp();

    let mut best: Option<(Vector4<f64>, f64, usize)> = None;
    let mut spent = 0;
    for delta in [0.5, 2.0, 5.0] {
        let p0 = Vector4::new(amp / 2.0, slope - delta, amp / 2.0, slope + delta);
        match levenberg_marquardt(&data, p0) {
            Ok((p, cost, it)) => {
                spent += it;
                if best.as_ref().is_none_or(|b| cost < b.1) {
                    best = Some((p, cost, it));
                }
                if (cost / nf).sqrt() < GOOD_FIT {
                    break;
                }
            }
            Err(it) => spent += it,
        }
    }
    let Some((p, cost, iterations)) = best else {
        return Err(FitError::NotConverged { iterations: spent });
    };
    // Back to row units: s·a·e^(b·(y − y0)/span) = [s·a·e^(−b·y0/span)]·e^((b/span)·y).
    let b = p[1] * data.inv_span;
    let d = p[3] * data.inv_span;
    let curve = GroundCurve {
        a: scale * p[0] * (-b * y0).exp(),
        b,
        c: scale * p[2] * (-d * y0).exp(),
        d,
    };
    let rms_mm = (cost / nf).sqrt() * scale;
    if !rms_mm.is_finite() || !curve.a.is_finite() || !curve.c.is_finite() {
        return Err(FitError::NotConverged { iterations: spent });
    }
    Ok(CurveFit {
        curve,
        rms_mm,
        iterations,
    })
}

struct Data<'a> {
    rows: &'a [f64],
    depths: &'a [f64],
    step: usize,
    y0: f64,
    inv_span: f64,
    inv_scale: f64,
}

impl Data<'_> {
    fn len(&self) -> usize {
        self.rows.len().div_ceil(self.step)
    }

    /// Normalised (t, z) of (decimated) point `i`.
    fn point(&self, i: usize) -> (f64, f64) {
        let j = i * self.step;
        (
            (self.rows[j] - self.y0) * self.inv_span,
            self.depths[j] * self.inv_scale,
        )
    }

    fn cost(&self, p: &Vector4<f64>) -> f64 {
        if p[1].abs() > MAX_EXPONENT || p[3].abs() > MAX_EXPONENT {
            return f64::INFINITY;
        }
        let mut c = 0.0;
        for i in 0..self.len() {
            let (t, z) = self.point(i);
            let r = p[0] * (p[1] * t).exp() + p[2] * (p[3] * t).exp() - z;
            c += r * r;
        }
        if c.is_finite() {
            c
        } else {
            f64::INFINITY
        }
    }

    /// JᵀJ and Jᵀr at `p`.
    fn normal_equations(&self, p: &Vector4<f64>) -> (Matrix4<f64>, Vector4<f64>) {
        let mut jtj = Matrix4::zeros();
        let mut jtr = Vector4::zeros();
        for i in 0..self.len() {
            let (t, z) = self.point(i);
            let e1 = (p[1] * t).exp();
            let e2 = (p[3] * t).exp();
            let r = p[0] * e1 + p[2] * e2 - z;
            let j = Vector4::new(e1, p[0] * t * e1, e2, p[2] * t * e2);
            jtj += j * j.transpose();
            jtr += j * r;
        }
        (jtj, jtr)
    }
}

/// One LM run from `p0`: Ok((params, cost, iterations)) or Err(iterations) when it does not
/// converge.
fn levenberg_marquardt(
    data: &Data<'_>,
    mut p: Vector4<f64>,
) -> Result<(Vector4<f64>, f64, usize), usize> {
    let mut cost = data.cost(&p);
    if !cost.is_finite() {
        return Err(0);
    }
    let mut lambda = 1e-3;
    for it in 1..=MAX_ITERATIONS {
        let (jtj, jtr) = data.normal_equations(&p);
        if jtr.amax() <= 1e-13 * (1.0 + cost) {
            return Ok((p, cost, it));
        }
        let floor = 1e-9 * (jtj.trace() / 4.0).max(1e-30);
        loop {
            let mut a = jtj;
            for k in 0..4 {
                a[(k, k)] += lambda * (jtj[(k, k)] + floor);
            }
            let step = a.cholesky().map(|ch| ch.solve(&(-jtr)));
            if let Some(step) = step.filter(|s| s.iter().all(|v| v.is_finite())) {
                let q = p + step;
                let c = data.cost(&q);
                if c < cost {
                    let decrease = cost - c;
                    p = q;
                    cost = c;
                    lambda = (lambda / 3.0).max(1e-12);
                    if decrease <= REL_TOL * cost || cost <= 1e-20 * data.len() as f64 {
                        return Ok((p, cost, it));
                    }
                    break;
                }
            }
            lambda *= 4.0;
            if lambda > 1e12 {
                // No direction lowers the cost any more: a stationary point to precision.
                return Ok((p, cost, it));
            }
        }
    }
    Err(MAX_ITERATIONS)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(f: impl Fn(f64) -> f64, n: usize) -> (Vec<f64>, Vec<f64>) {
        let rows: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let z = rows.iter().map(|&y| f(y)).collect();
        (rows, z)
    }

    #[test]
    fn recovers_an_exact_double_exponential() {
        let (rows, z) = sample(
            |y| 4000.0 * (-0.01 * y).exp() + 800.0 * (-0.001 * y).exp(),
            480,
        );
        let fit = fit(&rows, &z).unwrap();
        assert!(fit.rms_mm < 0.5, "rms {}", fit.rms_mm);
        for y in [0.0f64, 100.0, 479.0] {
            let want = 4000.0 * (-0.01 * y).exp() + 800.0 * (-0.001 * y).exp();
            assert!((fit.curve.eval(y) - want).abs() < 2.0);
        }
    }

    #[test]
    fn fits_the_rational_profile_of_a_tilted_plane() {
        // Plane seen 2 m away with 15° tilt: z = h / (cos φ + sin φ · (y − 239.5)/580).
        let (c, s) = (15f64.to_radians().cos(), 15f64.to_radians().sin());
        let (rows, z) = sample(|y| 2000.0 / (c + s * (239.5 - y) / 580.0), 480);
        let fit = fit(&rows, &z).unwrap();
        assert!(fit.rms_mm < 1.0, "rms {}", fit.rms_mm);
    }

    #[test]
    fn a_flat_profile_fits_flat() {
        let (rows, z) = sample(
            |y| {
                2000.0
                    + if (y as usize).is_multiple_of(2) {
                        3.0
                    } else {
                        -3.0
                    }
            },
            480,
        );
        let fit = fit(&rows, &z).unwrap();
        assert!((fit.rms_mm - 3.0).abs() < 0.1, "rms {}", fit.rms_mm);
        assert!((fit.curve.eval(0.0) - 2000.0).abs() < 2.0);
        assert!((fit.curve.eval(479.0) - 2000.0).abs() < 2.0);
    }

    #[test]
    fn offset_rows_convert_back() {
        let rows: Vec<f64> = (200..400).map(f64::from).collect();
        let z: Vec<f64> = rows.iter().map(|&y| 5000.0 * (-0.003 * y).exp()).collect();
        let fit = fit(&rows, &z).unwrap();
        assert!((fit.curve.eval(300.0) - 5000.0 * (-0.9f64).exp()).abs() < 1.0);
    }

    #[test]
    fn fails_cleanly() {
        assert!(matches!(
            fit(&[1.0; 3], &[1.0; 3]),
            Err(FitError::TooFewPoints { .. })
        ));
        assert!(matches!(
            fit(&[5.0; 20], &[1.0; 20]),
            Err(FitError::TooFewPoints { .. })
        ));
        let rows: Vec<f64> = (0..20).map(f64::from).collect();
        let mut z = vec![1000.0; 20];
        z[3] = f64::NAN;
        assert_eq!(fit(&rows, &z), Err(FitError::BadData));
        z[3] = 0.0;
        assert_eq!(fit(&rows, &z), Err(FitError::BadData));
    }
}
