//! The disparity lattice of one frame, tabulated: the error model's fast path.
//!
//! The Kinect measures disparity, not depth: d = f·b/z, rounded to 1/`subpixel` px. Working in
//! lattice units (n = f·b·subpixel/z) turns the per-pixel chain "add σ_z noise, divide to get
//! the disparity, round, divide back, round to mm, range-check" into one division, a rounded
//! sum and two table reads:
//! - `mm[n]`: the millimetre reading of lattice step n, already 0 outside the valid range;
//! - `sigma[n]`: the axial noise σ_z of the depth at step n, in lattice units, less the
//!   variance the rounding itself adds (so the total spread still matches σ_z).
//!
//! Noise in lattice units is σ_z·n/z: the first-order image of depth noise, and the domain
//! where the sensor's noise physically lives. Steps outside the tabulated span (readings the
//! range model does not clip) fall back to the same formulas evaluated directly.

use super::fastmath::round_fast;
use super::noise::axial_sigma_m;
use super::ErrorModel;

/// Nearest and farthest depths tabulated when the range model is off, metres.
const UNCLIPPED_SPAN_M: (f64, f64) = (0.3, 12.0);

/// Tables of one (focal length, baseline, model) combination.
#[derive(Debug, Clone)]
pub struct Lattice {
    /// f·b·subpixel: depth (m) × lattice step = this.
    fbs: f64,
    /// First tabulated step.
    n_lo: i64,
    /// Reading per step from `n_lo`, mm (0 = no reading).
    mm: Vec<u16>,
    /// Noise per step from `n_lo`, lattice units, at incidence ≤ 60°.
    sigma: Vec<f64>,
    range: Option<(f64, f64)>,
    noise: Option<super::AxialNoiseModel>,
}

impl Lattice {
    /// Tabulates the lattice for focal length `fx_px`, baseline `baseline_m` and `model`
    /// (quantisation must be on; its `subpixel` sets the step).
    pub fn new(model: &ErrorModel, fx_px: f64, baseline_m: f64) -> Self {
        let fbs = fx_px * baseline_m * model.quantisation.subpixel;
        let range = model
            .range
            .enabled
            .then_some((model.range.min_m * 1000.0, model.range.max_m * 1000.0));
        let (near, far) = match range {
            Some((lo, hi)) => (lo / 1000.0, hi / 1000.0),
            None => UNCLIPPED_SPAN_M,
        };
        // One step of margin either side so the rounding never lands outside the table.
        let n_lo = ((fbs / far).floor() as i64 - 1).max(1);
        let n_hi = (fbs / near).ceil() as i64 + 1;
        let noise = model.axial_noise.enabled.then(|| model.axial_noise.clone());
        let mut lattice = Lattice {
            fbs,
            n_lo,
            mm: Vec::new(),
            sigma: Vec::new(),
            range,
            noise,
        };
        let (mm, sigma) = (n_lo..=n_hi)
            .map(|n| {
                let centre = n as f64 + 0.5;
                (lattice.mm_direct(n), lattice.sigma_direct(centre, 0.0))
            })
            .unzip();
        lattice.mm = mm;
        lattice.sigma = sigma;
        lattice
    }

    /// Lattice coordinate (continuous) of depth `z_m`.
    #[inline]
    pub fn steps(&self, z_m: f64) -> f64 {
        self.fbs / z_m
    }

    /// Noise σ in lattice units at continuous step `d`, incidence angle `theta` (radians);
    /// tabulated when θ ≤ 60° (where σ_z has no angle term).
    #[inline]
    pub fn sigma(&self, d: f64, theta: f64) -> f64 {
        if theta <= 0.0 {
            let i = d as i64 - self.n_lo;
            if i >= 0 && (i as usize) < self.sigma.len() {
                return self.sigma[i as usize];
            }
        }
        self.sigma_direct(d, theta)
    }

    /// The reading of lattice step `n`, mm (0 = no reading).
    #[inline]
    pub fn mm(&self, n: i64) -> u16 {
        let i = n - self.n_lo;
        if i >= 0 && (i as usize) < self.mm.len() {
            self.mm[i as usize]
        } else {
            self.mm_direct(n)
        }
    }

    fn mm_direct(&self, n: i64) -> u16 {
        if n <= 0 {
            return 0; // zero disparity: infinitely far
        }
        let mm = round_fast(self.fbs / n as f64 * 1000.0);
        if let Some((lo, hi)) = self.range {
            if mm < lo || mm > hi {
                return 0;
            }
        }
        if (1.0..65535.0).contains(&mm) {
            mm as u16
        } else {
            0
        }
    }

    fn sigma_direct(&self, d: f64, theta: f64) -> f64 {
        let Some(noise) = &self.noise else {
            return 0.0;
        };
        let z = self.fbs / d;
        let s = axial_sigma_m(noise, z, theta) * d / z;
        // The rounding adds a uniform 1/12 step² of variance: take it out of the noise
        // (keeping at least half the σ, where the step dominates).
        (s * s - 1.0 / 12.0).max(0.25 * s * s).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_reading_equals_the_direct_formula() {
        let model = ErrorModel::default();
        let l = Lattice::new(&model, 580.0, 0.075);
        for n in -5..2000 {
            assert_eq!(l.mm(n), l.mm_direct(n), "step {n}");
        }
        // 2 m is 174 steps at f = 580 px, b = 7.5 cm, 1/8 px.
        assert_eq!(l.mm(174), 2000);
        assert_eq!(l.mm(60), 0, "beyond 5 m");
        assert_eq!(l.mm(800), 0, "nearer than 0.5 m");
    }

    #[test]
    fn quantisation_step_at_two_metres() {
        // Δz = z²/(8·f·b) ≈ 11.5 mm at 2 m.
        let l = Lattice::new(&ErrorModel::default(), 580.0, 0.075);
        let n = round_fast(l.steps(2.0)) as i64;
        let step = i64::from(l.mm(n)) - i64::from(l.mm(n + 1));
        assert!((step - 11).abs() <= 1, "{step} mm");
    }

    #[test]
    fn tabulated_sigma_is_close_to_the_direct_one() {
        let model = ErrorModel::default();
        let l = Lattice::new(&model, 580.0, 0.075);
        for i in 0..600 {
            let d = 70.0 + i as f64 + 0.37;
            let (t, e) = (l.sigma(d, 0.0), l.sigma_direct(d, 0.0));
            assert!((t - e).abs() <= 0.02 * e, "{d}: {t} vs {e}");
        }
    }

    #[test]
    fn without_range_clipping_far_steps_still_read() {
        let mut model = ErrorModel::default();
        model.range.enabled = false;
        let l = Lattice::new(&model, 580.0, 0.075);
        // 20 m: beyond the table, evaluated directly.
        assert_eq!(l.mm(17), round_fast(348.0 / 17.0 * 1000.0) as u16);
    }
}
