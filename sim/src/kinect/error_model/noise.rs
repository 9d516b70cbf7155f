//! Closed-form noise terms: axial σ_z and lateral σ_L (the disparity lattice is in
//! `lattice`).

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
}
