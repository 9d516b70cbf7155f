//! Spatially correlated dropout fields: smooth 3-D value noise evaluated at the surface
//! point's world coordinates, so blobs stay fixed to the world as the camera moves.
//!
//! Raw value noise (trilinear, quintic fade, uniform lattice values) is not uniformly
//! distributed, so each field carries an empirical CDF (sorted samples taken once at
//! construction) and [`BlobField::uniform`] returns a value that *is* close to uniform on
//! [0, 1]: thresholding it at p drops a fraction ≈ p of a large surface.

use glam::DVec3;

use crate::rng::{hash4, mix64, stream, unit_f64};

const CDF_SAMPLES: usize = 2048;

/// The lattice values of the last cell a field was evaluated in (one per field and thread).
#[derive(Debug, Clone, Default)]
pub struct CellCache {
    key: Option<[i64; 3]>,
    corners: [f64; 8],
}

/// One correlated noise field.
#[derive(Debug, Clone)]
pub struct BlobField {
    base: u64,
    inv_scale: f64,
    sorted: Vec<f64>,
}

/// ⌊x⌋ for finite |x| < 2⁶³, exactly: without SSE4.1 `f64::floor` is a library call, and
/// this runs three times a blob evaluation.
#[inline]
fn floor_fast(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

#[inline]
fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

impl BlobField {
    /// A field for `seed`, distinguished from other fields by `salt`, with lattice spacing
    /// `scale_m` metres.
    pub fn new(seed: u64, salt: u64, scale_m: f64) -> Self {
        let mut f = BlobField {
            base: hash4(seed, stream::KINECT_BLOBS, salt, 0),
            inv_scale: 1.0 / scale_m,
            sorted: Vec::new(),
        };
        let mut s: Vec<f64> = (0..CDF_SAMPLES as u64)
            .map(|i| {
                let h = hash4(seed, stream::KINECT_BLOBS, salt, i + 1);
                let p = DVec3::new(
                    unit_f64(h) * 97.0,
                    unit_f64(mix64(h)) * 97.0,
                    unit_f64(mix64(h ^ 0x55)) * 97.0,
                ) * scale_m;
                f.raw(p)
            })
            .collect();
        s.sort_by(f64::total_cmp);
        f.sorted = s;
        f
    }

    #[inline]
    fn lattice(&self, x: i64, y: i64, z: i64) -> f64 {
        let h = mix64(
            self.base
                ^ (x as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
                ^ (y as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f)
                ^ (z as u64).wrapping_mul(0x1656_67b1_9e37_79f9),
        );
        unit_f64(h)
    }

    /// Raw value noise in [0, 1) at world point `p`.
    #[inline]
    pub fn raw(&self, p: DVec3) -> f64 {
        self.raw_cached(p, &mut CellCache::default())
    }

    /// [`BlobField::raw`], reusing the lattice values of `cache` when `p` falls in the cell it
    /// holds (a blob spans tens of pixels, so a row's neighbours mostly do). Same value.
    #[inline]
    pub fn raw_cached(&self, p: DVec3, cache: &mut CellCache) -> f64 {
        let q = p * self.inv_scale;
        let f = DVec3::new(floor_fast(q.x), floor_fast(q.y), floor_fast(q.z));
        let key = [f.x as i64, f.y as i64, f.z as i64];
        if cache.key != Some(key) {
            let [x, y, z] = key;
            cache.corners = [
                self.lattice(x, y, z),
                self.lattice(x + 1, y, z),
                self.lattice(x, y + 1, z),
                self.lattice(x + 1, y + 1, z),
                self.lattice(x, y, z + 1),
                self.lattice(x + 1, y, z + 1),
                self.lattice(x, y + 1, z + 1),
                self.lattice(x + 1, y + 1, z + 1),
            ];
            cache.key = Some(key);
        }
        let c = &cache.corners;
        let (tx, ty, tz) = (fade(q.x - f.x), fade(q.y - f.y), fade(q.z - f.z));
        let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
        let c00 = lerp(c[0], c[1], tx);
        let c10 = lerp(c[2], c[3], tx);
        let c01 = lerp(c[4], c[5], tx);
        let c11 = lerp(c[6], c[7], tx);
        lerp(lerp(c00, c10, ty), lerp(c01, c11, ty), tz)
    }

    /// Approximately uniform value on [0, 1] at world point `p` (the raw noise through the
    /// field's empirical CDF).
    #[inline]
    pub fn uniform(&self, p: DVec3) -> f64 {
        let r = self.raw(p);
        self.sorted.partition_point(|&s| s < r) as f64 / self.sorted.len() as f64
    }

    /// Exactly `self.uniform(p) < prob`, without the CDF search (see
    /// [`BlobField::threshold`]).
    #[inline]
    pub fn below(&self, p: DVec3, prob: f64) -> bool {
        self.below_threshold(p, self.threshold(prob), &mut CellCache::default())
    }

    /// The raw-noise level under which [`BlobField::uniform`] is below `prob`: with c samples
    /// below the raw value r, c/N < prob ⇔ c < ⌈prob·N⌉ = K ⇔ the K-th smallest sample is
    /// ≥ r. −∞ when no point can be below `prob`, +∞ when every point is.
    pub fn threshold(&self, prob: f64) -> f64 {
        let n = self.sorted.len();
        let k = (prob * n as f64).ceil();
        if k.is_nan() || k < 1.0 {
            f64::NEG_INFINITY
        } else if k > n as f64 {
            f64::INFINITY
        } else {
            self.sorted[k as usize - 1]
        }
    }

    /// Whether the field at `p` is under a [`BlobField::threshold`] (the noise is only
    /// evaluated when the threshold is finite, through `cache`).
    #[inline]
    pub fn below_threshold(&self, p: DVec3, threshold: f64, cache: &mut CellCache) -> bool {
        if threshold == f64::NEG_INFINITY {
            false
        } else if threshold == f64::INFINITY {
            true
        } else {
            threshold >= self.raw_cached(p, cache)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_gives_about_the_requested_fraction() {
        let f = BlobField::new(5, 1, 0.2);
        for p in [0.1, 0.3, 0.6] {
            let mut hits = 0;
            let n = 200 * 200;
            for i in 0..200 {
                for j in 0..200 {
                    let q = DVec3::new(i as f64 * 0.031, j as f64 * 0.029, 0.0);
                    if f.uniform(q) < p {
                        hits += 1;
                    }
                }
            }
            let frac = hits as f64 / n as f64;
            assert!((frac - p).abs() < 0.08, "p {p} frac {frac}");
        }
    }

    #[test]
    fn below_is_exactly_uniform_under_the_threshold() {
        let f = BlobField::new(9, 2, 0.15);
        for i in 0..4000 {
            let q = DVec3::new(i as f64 * 0.0137, (i % 17) as f64 * 0.041, 0.3);
            for prob in [0.0, 1e-4, 0.05, 0.3, 0.5, 0.77, 0.999, 1.0, 1.5] {
                assert_eq!(f.below(q, prob), f.uniform(q) < prob, "{q} {prob}");
            }
        }
    }

    #[test]
    fn the_cell_cache_changes_no_value() {
        let f = BlobField::new(3, 1, 0.1);
        let mut cache = CellCache::default();
        for i in 0..3000 {
            // A walk that stays in cells for a while, then jumps back and forth.
            let p = DVec3::new(i as f64 * 0.003, ((i / 40) % 3) as f64 * 0.17, -0.05);
            assert_eq!(f.raw_cached(p, &mut cache).to_bits(), f.raw(p).to_bits());
        }
    }

    #[test]
    fn floor_fast_is_floor() {
        for x in [
            -2.5, -1.0, -0.3, -0.0, 0.0, 0.7, 1.0, 3.999_999, 1e15, -1e15,
        ] {
            assert_eq!(floor_fast(x), x.floor(), "{x}");
        }
    }

    #[test]
    fn neighbouring_points_are_correlated() {
        let f = BlobField::new(5, 1, 0.2);
        let a = f.raw(DVec3::new(1.0, 2.0, 0.0));
        let b = f.raw(DVec3::new(1.005, 2.0, 0.0));
        assert!((a - b).abs() < 0.05);
    }
}
