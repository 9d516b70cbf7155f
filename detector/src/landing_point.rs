//! The best landing point: the centre of the largest obstacle-free, hole-aware disc.
//!
//! The mask is reduced to blocks of [`BLOCK`]×[`BLOCK`] pixels. A block is blocked when it
//! holds a pixel of a size-filtered obstacle or when more than half of its pixels (sampled on
//! every fourth row) have no reading (a hole is not known to be free). An exact Euclidean distance transform
//! (Felzenszwalb–Huttenlocher) over the block grid gives each free block's distance to the
//! nearest blocked block, limited by the distance to the image border (the disc must be in
//! view). The clearance in metres is that radius times depth/f at the block. The point is
//! reported when the disc's radius is at least the configured landing-disc radius
//! ([`crate::DetectorConfig::landing_disc_radius_m`]).

use crate::frame::DepthFrame;
use crate::mask::{GROUND, UNKNOWN};

/// Block edge, pixels.
pub const BLOCK: usize = 8;

/// A landing point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LandingPoint {
    /// Pixel (u, v) of the disc centre.
    pub pixel: [f64; 2],
    /// Camera-frame point (x right, y down, z forward), m.
    pub camera_m: [f64; 3],
    /// Radius of the obstacle-free disc, m.
    pub clearance_m: f64,
    /// Radius of the obstacle-free disc, pixels.
    pub clearance_px: f64,
}

/// Reusable buffers.
#[derive(Debug, Default, Clone)]
pub struct LandingSearch {
    blocked: Vec<bool>,
    unknown: Vec<u32>,
    total: Vec<u32>,
    zsum: Vec<u64>,
    zcnt: Vec<u32>,
    dist: Vec<f64>,
    f: Vec<f64>,
    d: Vec<f64>,
    vix: Vec<usize>,
    z: Vec<f64>,
}

impl LandingSearch {
    /// Prepares the block grid from `mask`; obstacles are added with [`Self::block_run`].
    pub fn begin(&mut self, frame: &DepthFrame<'_>, mask: &[u8]) {
        let (w, h) = (frame.width(), frame.height());
        let (gw, gh) = (w.div_ceil(BLOCK), h.div_ceil(BLOCK));
        let n = gw * gh;
        for buf in [&mut self.unknown, &mut self.total, &mut self.zcnt] {
            buf.clear();
            buf.resize(n, 0);
        }
        self.zsum.clear();
        self.zsum.resize(n, 0);
        self.blocked.clear();
        self.blocked.resize(n, false);
        // Block statistics from every fourth row (16 samples per 8×8 block).
        for v in (0..h).step_by(4) {
            let base = (v / BLOCK) * gw;
            let mrow = &mask[v * w..(v + 1) * w];
            let drow = frame.row(v);
            for (bi, (mc, dc)) in mrow.chunks(BLOCK).zip(drow.chunks(BLOCK)).enumerate() {
                let (mut unk, mut zs, mut zc) = (0u32, 0u64, 0u32);
                for (&m, &d) in mc.iter().zip(dc) {
                    unk += (m == UNKNOWN) as u32;
                    let g = (m == GROUND) as u32;
                    zs += u64::from(u32::from(d) * g);
                    zc += g;
                }
                let i = base + bi;
                self.unknown[i] += unk;
                self.total[i] += mc.len() as u32;
                self.zsum[i] += zs;
                self.zcnt[i] += zc;
            }
        }
        for i in 0..n {
            if 2 * self.unknown[i] > self.total[i] {
                self.blocked[i] = true;
            }
        }
    }

    /// Marks the blocks under pixels `u0..=u1` of row `v` as blocked.
    pub fn block_run(&mut self, width: usize, v: usize, u0: usize, u1: usize) {
        let gw = width.div_ceil(BLOCK);
        let base = (v / BLOCK) * gw;
        for b in u0 / BLOCK..=u1 / BLOCK {
            self.blocked[base + b] = true;
        }
    }

    /// Finds the best landing point; `Some` only when its disc is at least `min_radius_m`.
    pub fn finish(&mut self, frame: &DepthFrame<'_>, min_radius_m: f64) -> Option<LandingPoint> {
        let (w, h) = (frame.width(), frame.height());
        let (gw, gh) = (w.div_ceil(BLOCK), h.div_ceil(BLOCK));
        let n = gw * gh;
        // Larger than any squared distance on the grid, and exact in f64.
        let big = ((gw + gh) * (gw + gh)) as f64 + 1.0;
        self.dist.clear();
        self.dist
            .extend(self.blocked.iter().map(|&b| if b { 0.0 } else { big }));
        let m = gw.max(gh);
        self.f.resize(m, 0.0);
        self.d.resize(m, 0.0);
        self.vix.resize(m, 0);
        self.z.resize(m + 1, 0.0);
        // Columns, then rows.
        for x in 0..gw {
            for y in 0..gh {
                self.f[y] = self.dist[y * gw + x];
            }
            edt_1d(&self.f[..gh], &mut self.d[..gh], &mut self.vix, &mut self.z);
            for y in 0..gh {
                self.dist[y * gw + x] = self.d[y];
            }
        }
        for y in 0..gh {
            self.f[..gw].copy_from_slice(&self.dist[y * gw..(y + 1) * gw]);
            edt_1d(&self.f[..gw], &mut self.d[..gw], &mut self.vix, &mut self.z);
            self.dist[y * gw..(y + 1) * gw].copy_from_slice(&self.d[..gw]);
        }
        let k = frame.intrinsics();
        let mut best: Option<LandingPoint> = None;
        for i in 0..n {
            if self.blocked[i] || self.zcnt[i] == 0 {
                continue;
            }
            let (bx, by) = (i % gw, i / gw);
            let u = ((bx * BLOCK) as f64 + (BLOCK as f64 - 1.0) / 2.0).min(w as f64 - 1.0);
            let v = ((by * BLOCK) as f64 + (BLOCK as f64 - 1.0) / 2.0).min(h as f64 - 1.0);
            let to_obstacle = self.dist[i].sqrt() * BLOCK as f64 - BLOCK as f64 / 2.0;
            let to_border = (u + 0.5)
                .min(w as f64 - u - 0.5)
                .min(v + 0.5)
                .min(h as f64 - v - 0.5);
            let r_px = to_obstacle.min(to_border).max(0.0);
            let z = self.zsum[i] as f64 / f64::from(self.zcnt[i]) * 1e-3;
            let r_m = r_px * z / k.fx.max(k.fy);
            if best.is_none_or(|b| r_m > b.clearance_m) {
                best = Some(LandingPoint {
                    pixel: [u, v],
                    camera_m: k.back_project(u, v, z),
                    clearance_m: r_m,
                    clearance_px: r_px,
                });
            }
        }
        best.filter(|b| b.clearance_m >= min_radius_m)
    }
}

/// 1-D squared Euclidean distance transform of `f` into `d` (Felzenszwalb & Huttenlocher).
pub(crate) fn edt_1d(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let para =
            |p: usize| (f[q] + (q * q) as f64 - f[p] - (p * p) as f64) / (2.0 * (q - p) as f64);
        let mut s = para(v[k]);
        // z[0] = −∞ stops the loop at k = 0.
        while s <= z[k] {
            k -= 1;
            s = para(v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, out) in d.iter_mut().enumerate().take(n) {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f64 - p as f64;
        *out = dq * dq + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Intrinsics;
    use crate::mask::OBSTACLE;

    #[test]
    fn edt_matches_brute_force() {
        let f = [100.0, 0.0, 100.0, 100.0, 100.0, 0.0, 100.0, 100.0];
        let mut d = [0.0; 8];
        let mut v = [0usize; 8];
        let mut z = [0.0; 9];
        edt_1d(&f, &mut d, &mut v, &mut z);
        assert_eq!(d, [1.0, 0.0, 1.0, 4.0, 1.0, 0.0, 1.0, 4.0]);
    }

    #[test]
    fn clear_view_lands_in_the_middle_and_an_obstacle_pushes_it_away() {
        let (w, h) = (64usize, 48usize);
        let data = vec![2000u16; w * h];
        let k = Intrinsics {
            fx: 50.0,
            fy: 50.0,
            cx: 31.5,
            cy: 23.5,
        };
        let f = DepthFrame::new(&data, w, h, k).unwrap();
        let mut mask = vec![GROUND; w * h];
        let mut s = LandingSearch::default();
        s.begin(&f, &mask);
        let p = s.finish(&f, 0.0).unwrap();
        // Largest inscribed disc of a 64×48 frame: radius 24 px, centred in y.
        assert!((p.clearance_px - 20.0).abs() <= 4.0, "{p:?}");
        assert!((p.clearance_m - p.clearance_px * 2.0 / 50.0).abs() < 1e-9);
        // Obstacle on the left third.
        for v in 0..h {
            for u in 0..20 {
                mask[v * w + u] = OBSTACLE;
            }
        }
        s.begin(&f, &mask);
        for v in 0..h {
            s.block_run(w, v, 0, 19);
        }
        let q = s.finish(&f, 0.0).unwrap();
        assert!(q.pixel[0] > 35.0, "{q:?}");
        assert!(s.finish(&f, 10.0).is_none());
    }
}
