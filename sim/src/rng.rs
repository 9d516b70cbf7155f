//! Deterministic randomness.
//!
//! One scenario seed feeds every noise source, and each source draws from its own stream so
//! that adding or removing a source never shifts the numbers another one sees:
//!
//! - sequential sources (IMU, barometer, wind, …) use [`stream_rng`]: a ChaCha8 generator
//!   seeded with the scenario seed and switched to the source's stream id;
//! - per-pixel noise computed in parallel uses the counter-based [`hash4`] family: a pure
//!   function of (seed, stream, frame, pixel), so the result never depends on thread order.
//!
//! ```
//! use rand::RngExt;
//! let mut a = sim::rng::stream_rng(7, sim::rng::stream::IMU);
//! let mut b = sim::rng::stream_rng(7, sim::rng::stream::IMU);
//! assert_eq!(a.random::<u64>(), b.random::<u64>());
//! assert_eq!(sim::rng::hash4(1, 2, 3, 4), sim::rng::hash4(1, 2, 3, 4));
//! ```

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Stream ids of the noise sources. Never renumber one: results for a seed would change.
pub mod stream {
    /// Gyro and accelerometer noise and bias walks.
    pub const IMU: u64 = 1;
    /// Barometer noise and drift.
    pub const BARO: u64 = 2;
    /// Position fix noise and dropouts.
    pub const POSITION_FIX: u64 = 3;
    /// Rangefinder noise.
    pub const RANGEFINDER: u64 = 4;
    /// Wind gusts.
    pub const WIND: u64 = 5;
    /// Battery cell variation.
    pub const BATTERY: u64 = 6;
    /// Depth camera per-pixel noise (counter-based).
    pub const KINECT_PIXELS: u64 = 16;
    /// Depth camera frame-level faults (drops, stale frames, latency jitter).
    pub const KINECT_FRAMES: u64 = 17;
    /// Depth camera spatially correlated dropout fields (materials, sunlight).
    pub const KINECT_BLOBS: u64 = 18;
    /// The first procedural-world table (`[[world.random]]`): table `i` draws from stream
    /// `WORLD_RANDOM + i`, so adding a table changes no other stream.
    pub const WORLD_RANDOM: u64 = 32;
}

/// A sequential generator for one noise source: ChaCha8 seeded by `seed`, on stream `stream`.
pub fn stream_rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// SplitMix64 finaliser: a bijective, well-mixed 64-bit hash step.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Counter-based hash of four words, e.g. (seed, stream, frame index, pixel index).
#[inline]
pub fn hash4(a: u64, b: u64, c: u64, d: u64) -> u64 {
    hash4_last(hash3_prefix(a, b, c), d)
}

/// The part of [`hash4`] that depends only on its first three words: hoist it out of a loop
/// over the fourth (e.g. the pixels of one frame) and finish with [`hash4_last`].
#[inline]
pub fn hash3_prefix(a: u64, b: u64, c: u64) -> u64 {
    let h = mix64(a ^ 0x9e37_79b9_7f4a_7c15);
    let h = mix64(h ^ b.wrapping_mul(0xd6e8_feb8_6659_fd93));
    mix64(h ^ c.wrapping_mul(0xa076_1d64_78bd_642f))
}

/// [`hash4`]`(a, b, c, d)` from `prefix` = [`hash3_prefix`]`(a, b, c)`.
#[inline]
pub fn hash4_last(prefix: u64, d: u64) -> u64 {
    mix64(prefix ^ d.wrapping_mul(0xe703_7ed1_a0b4_28db))
}

/// Uniform number in [0, 1) from a 64-bit hash (53 significant bits).
#[inline]
pub fn unit_f64(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Standard normal sample from a 64-bit hash (Box–Muller on two halves of a re-mixed word).
#[inline]
pub fn normal_from_hash(h: u64) -> f64 {
    let u1 = unit_f64(h).max(f64::MIN_POSITIVE);
    let u2 = unit_f64(mix64(h));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_are_independent_of_each_other() {
        let mut imu = stream_rng(3, stream::IMU);
        let mut baro = stream_rng(3, stream::BARO);
        let a: u64 = imu.random();
        let b: u64 = baro.random();
        assert_ne!(a, b);
    }

    #[test]
    fn seeds_differ() {
        assert_ne!(hash4(1, 0, 0, 0), hash4(2, 0, 0, 0));
        assert_ne!(hash4(1, 0, 0, 0), hash4(1, 0, 0, 1));
    }

    #[test]
    fn normal_has_unit_variance() {
        let n = 200_000u64;
        let (mut s, mut s2) = (0.0, 0.0);
        for i in 0..n {
            let x = normal_from_hash(hash4(9, 1, 0, i));
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "var {var}");
    }

    #[test]
    fn unit_is_in_range() {
        for i in 0..10_000 {
            let u = unit_f64(hash4(0, 0, 0, i));
            assert!((0.0..1.0).contains(&u));
        }
    }
}
