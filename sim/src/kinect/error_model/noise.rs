//! Closed-form noise terms: axial σ_z, lateral σ_L and disparity quantisation.

use std::f64::consts::FRAC_PI_2;

use super::{AxialNoiseModel, LateralJitterModel};

/// Axial σ_z(z, θ) in metres (Nguyen, Izadi & Lovell 2012): a + b·(z − z0)², plus
/// c·θ²/(√z·(π/2 − θ)²) for θ > 60°. `theta` is the incidence angle in radians.
#[inline]
pub fn axial_sigma_m(m: &AxialNoiseModel, z: f64, theta: f64) -> f64 {
    let mut s = m.a_m + m.b_per_m * (z - m.z0_m).powi(2);
    if theta > 60f64.to_radians() {
        let g = (FRAC_PI_2 - theta).max(1e-3);
        s += m.angle_coeff * theta * theta / (z.max(1e-3).sqrt() * g * g);
    }
    s
}

/// Lateral σ_L(θ) in pixels: base + 0.035·θ/(π/2 − θ).
#[inline]
pub fn lateral_sigma_px(m: &LateralJitterModel, theta: f64) -> f64 {
    m.base_px + 0.035 * theta / (FRAC_PI_2 - theta).max(1e-3)
}

/// Depth after rounding the disparity f·b/z to 1/`subpixel` px; `None` when the rounded
/// disparity is 0 (infinitely far).
#[inline]
pub fn quantise_depth_m(z: f64, focal_px: f64, baseline_m: f64, subpixel: f64) -> Option<f64> {
    // In 1/subpixel px units: n = round(f·b·subpixel / z), z = f·b·subpixel / n.
    let fbs = focal_px * baseline_m * subpixel;
    let n = super::fastmath::round_fast(fbs / z);
    (n > 0.0).then(|| fbs / n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sigma_matches_the_paper_figures() {
        let m = AxialNoiseModel::default();
        assert!((axial_sigma_m(&m, 1.0, 0.3) - 0.001884).abs() < 1e-6);
        assert!((axial_sigma_m(&m, 2.0, 0.3) - 0.006064).abs() < 1e-6);
        assert!(axial_sigma_m(&m, 2.0, 1.3) > axial_sigma_m(&m, 2.0, 0.3));
    }

    #[test]
    fn quantisation_step_at_two_metres() {
        // Δz = z²/(8·f·b) ≈ 11.5 mm at 2 m.
        let a = quantise_depth_m(2.0, 580.0, 0.075, 8.0).unwrap();
        let b = quantise_depth_m(a + 0.0116, 580.0, 0.075, 8.0).unwrap();
        assert!((b - a - 0.0115).abs() < 0.001, "{}", b - a);
    }
}
