//! Cheap per-pixel maths for the error model's hot loop.
//!
//! - [`acos_approx`]: Abramowitz & Stegun 4.4.45, |error| ≤ 7·10⁻⁵ rad.
//! - [`table_normal`]: a standard normal from a 64-bit hash by inverse-CDF table lookup
//!   (4096 equiprobable levels, tails cut at ±3.5σ, variance 0.998). It replaces a
//!   Box–Muller draw (a logarithm, a square root and a cosine per pixel) — about a tenth of
//!   the cost — and stays a pure function of the hash, so results never depend on thread
//!   order.

use std::sync::OnceLock;

const LEVELS: usize = 4096;

/// Nearest integer of a finite `x` (ties away from zero for positive ties), without the
/// `round` library call that baseline x86-64 code makes.
#[inline]
pub fn round_fast(x: f64) -> f64 {
    let y = x + 0.5;
    let t = y as i64 as f64;
    if t > y {
        t - 1.0
    } else {
        t
    }
}

/// 1.5·2⁵²: adding it to |x| < 2⁵¹ leaves round-to-nearest(x) in the low mantissa bits.
const ROUNDING_MAGIC: f64 = 6_755_399_441_055_744.0;

/// Nearest integer of `x` (|x| < 2⁵¹; ties to even), without a float-to-integer conversion:
/// the hardware's own rounding of the magic sum does it, and the integer is read off the bits.
/// The error model's hot loop rounds to the disparity lattice with this; a value that sits
/// exactly on a tie (measure zero for noisy values) may round the other way than
/// [`round_fast`].
#[inline]
pub fn round_to_i64(x: f64) -> i64 {
    (x + ROUNDING_MAGIC).to_bits() as i64 - ROUNDING_MAGIC.to_bits() as i64
}

/// arccos(x) for x in [0, 1], |error| ≤ 7·10⁻⁵ rad.
#[inline]
pub fn acos_approx(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    (1.0 - x).sqrt() * (1.570_728_8 + x * (-0.212_114_4 + x * (0.074_261 - 0.018_729_3 * x)))
}

/// Inverse of the standard normal CDF (Acklam's rational approximation, relative error
/// < 1.2·10⁻⁹), for p in (0, 1).
pub fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let p = p.clamp(1e-300, 1.0 - 1e-16);
    let lo = 0.02425;
    if p < lo {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - lo {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -inverse_normal_cdf(1.0 - p)
    }
}

/// The 4096-level inverse-CDF table behind [`table_normal`] (fetch it once per frame to keep
/// the lazy initialisation check out of per-pixel loops).
pub fn normal_table() -> &'static [f32; LEVELS] {
    table()
}

/// [`table_normal`] with the table fetched beforehand ([`normal_table`]).
#[inline]
pub fn table_normal_in(table: &[f32; LEVELS], h: u64) -> f64 {
    table[(h >> 52) as usize] as f64
}

fn table() -> &'static [f32; LEVELS] {
    static T: OnceLock<Box<[f32; LEVELS]>> = OnceLock::new();
    T.get_or_init(|| {
        let mut t = Box::new([0f32; LEVELS]);
        for (i, v) in t.iter_mut().enumerate() {
            *v = inverse_normal_cdf((i as f64 + 0.5) / LEVELS as f64) as f32;
        }
        t
    })
}

/// The largest |value| [`table_normal`] returns (≈ 3.48).
pub fn max_abs_table_normal() -> f64 {
    table().iter().fold(0.0f64, |m, &v| m.max((v as f64).abs()))
}

/// Standard normal (4096-level inverse-CDF table) from the top 12 bits of a hash.
#[inline]
pub fn table_normal(h: u64) -> f64 {
    table_normal_in(table(), h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::hash4;

    #[test]
    fn round_fast_matches_round_off_ties() {
        for i in -2000..2000 {
            let x = i as f64 * 0.1371 + 0.0013;
            assert_eq!(round_fast(x), x.round(), "{x}");
        }
    }

    #[test]
    fn round_to_i64_matches_round_off_ties() {
        for i in -2000..2000 {
            let x = i as f64 * 0.1371 + 0.0013;
            assert_eq!(round_to_i64(x), x.round() as i64, "{x}");
        }
        for x in [0.0, -0.0, 0.49, -0.49, 1e9 + 0.3, -1e9 - 0.7, 2e15 + 1.0] {
            assert_eq!(round_to_i64(x), x.round() as i64, "{x}");
        }
        // Ties go to even.
        assert_eq!(
            (round_to_i64(0.5), round_to_i64(1.5), round_to_i64(-2.5)),
            (0, 2, -2)
        );
    }

    #[test]
    fn acos_error_is_small() {
        for i in 0..=1000 {
            let x = i as f64 / 1000.0;
            assert!((acos_approx(x) - x.acos()).abs() < 1e-4, "{x}");
        }
    }

    #[test]
    fn inverse_cdf_known_points() {
        assert!(inverse_normal_cdf(0.5).abs() < 1e-9);
        assert!((inverse_normal_cdf(0.975) - 1.959_964).abs() < 1e-5);
        assert!((inverse_normal_cdf(0.001) + 3.090_232).abs() < 1e-5);
    }

    #[test]
    fn table_normal_moments() {
        let n = 200_000u64;
        let (mut s, mut s2) = (0.0, 0.0);
        for i in 0..n {
            let x = table_normal(hash4(1, 2, 3, i));
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.02,
            "{mean} {var}"
        );
    }
}
