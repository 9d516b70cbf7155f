//! The earth's magnetic field as a tilted dipole: the degree-1 terms of the International
//! Geomagnetic Reference Field (IGRF-13, epoch 2020: g₁⁰ = −29 404.8 nT, g₁¹ = −1 450.9 nT,
//! h₁¹ = 4 652.5 nT), which hold about 90 % of the field at the surface.
//!
//! With colatitude θ and longitude λ (spherical earth, radius a, at r = a + altitude):
//!
//! ```text
//! B_r = 2 (a/r)³ [g₁⁰ cos θ + (g₁¹ cos λ + h₁¹ sin λ) sin θ]
//! B_θ =   (a/r)³ [g₁⁰ sin θ − (g₁¹ cos λ + h₁¹ sin λ) cos θ]
//! B_λ =   (a/r)³ [g₁¹ sin λ − h₁¹ cos λ]
//! north = −B_θ, east = B_λ, down = −B_r
//! ```
//!
//! The dipole gets the field's size and inclination right to within some 10–25 % and the
//! declination to within several degrees of the full model (a compass calibrated on it
//! agrees with itself, which is what a simulated vehicle needs); the firmware is told the
//! same field through its own world magnetic model only approximately, so heading is fused
//! with a small, constant offset. Over a scenario's few hundred metres it is constant.
//!
//! ```
//! use scenarios::backend::magnetic::field_ned_gauss;
//! // Canberra (ArduPilot SITL's home): 0.46 G pointing up and north (southern
//! // hemisphere); the full model gives 0.57 G there.
//! let b = field_ned_gauss(-35.363261, 149.165230, 584.0);
//! assert!(b.z < 0.0 && b.x > 0.0);
//! assert!((b.length() - 0.456).abs() < 0.005);
//! ```

use glam::DVec3;

/// IGRF-13 (2020) degree-1 Gauss coefficients, nT.
const G10_NT: f64 = -29_404.8;
const G11_NT: f64 = -1_450.9;
const H11_NT: f64 = 4_652.5;
/// The IGRF reference radius, m.
const REFERENCE_RADIUS_M: f64 = 6_371_200.0;
/// Nanotesla per gauss.
const NT_PER_GAUSS: f64 = 100_000.0;

/// The dipole field at latitude, longitude (degrees) and altitude (m), earth NED, gauss.
pub fn field_ned_gauss(lat_deg: f64, lon_deg: f64, alt_m: f64) -> DVec3 {
    let theta = (90.0 - lat_deg).to_radians();
    let lambda = lon_deg.to_radians();
    let ratio = REFERENCE_RADIUS_M / (REFERENCE_RADIUS_M + alt_m.max(-1_000.0));
    let k = ratio.powi(3);
    let (st, ct) = theta.sin_cos();
    let (sl, cl) = lambda.sin_cos();
    let equatorial = G11_NT * cl + H11_NT * sl;
    let b_r = 2.0 * k * (G10_NT * ct + equatorial * st);
    let b_theta = k * (G10_NT * st - equatorial * ct);
    let b_lambda = k * (G11_NT * sl - H11_NT * cl);
    DVec3::new(-b_theta, b_lambda, -b_r) / NT_PER_GAUSS
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axial_part_matches_the_textbook_dipole() {
        // On the geographic equator at λ = 0 the field is horizontal-ish, about 0.29 G north.
        let b = field_ned_gauss(0.0, 0.0, 0.0);
        assert!((b.x - 0.294).abs() < 0.01, "{b:?}");
        // Near the north pole it points down with about twice the equatorial strength.
        let p = field_ned_gauss(89.999, 0.0, 0.0);
        assert!(p.z > 0.55 && p.x.abs() < 0.05, "{p:?}");
    }

    #[test]
    fn weakens_with_the_cube_of_distance() {
        let a = field_ned_gauss(45.0, 10.0, 0.0).length();
        let b = field_ned_gauss(45.0, 10.0, REFERENCE_RADIUS_M).length();
        assert!((a / b - 8.0).abs() < 1e-9);
    }
}
