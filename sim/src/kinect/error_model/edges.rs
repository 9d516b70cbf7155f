//! Which pixels lie within the lateral jitter's reach of a depth discontinuity.
//!
//! Lateral jitter only changes a pixel whose jittered sample lands on another object or across
//! a depth jump. Where a window of R pixels around it holds one object id and its depth range
//! is within the discontinuity threshold of its nearest depth, no sample in it can count as a
//! jump, so the pixel keeps its own reading whatever the draw — and the per-pixel jitter work
//! (two draws, a neighbour lookup) can be skipped without changing a single output bit. Flat
//! floors, the bulk of a landing frame, are all such pixels.
//!
//! The test is made per block of [`BLOCK`]×[`BLOCK`] pixels over the block grown by R on every
//! side (about three reads a pixel); a block that fails it marks all its pixels.

use rayon::prelude::*;

/// Jitter reach R in pixels: a pixel's window reaches R pixels each way.
pub const REACH_PX: usize = 3;

/// Block edge, pixels.
pub const BLOCK: usize = 8;

/// Per-block verdicts of one frame: `true` where a jitter draw may change a pixel.
#[derive(Debug, Default, Clone)]
pub struct EdgeBlocks {
    near: Vec<bool>,
    /// Smallest |cos θ| of each block's own pixels (largest jitter σ, which grows with θ).
    min_cos: Vec<f32>,
    blocks_x: usize,
}

impl EdgeBlocks {
    /// Whether pixel (u, v) may change under a jitter within [`REACH_PX`].
    #[inline]
    pub fn near_edge(&self, u: usize, v: usize) -> bool {
        self.near[(v / BLOCK) * self.blocks_x + u / BLOCK]
    }

    /// Judges every block of a `width`-wide render (`z_m`, `id`, `cos` row-major): near an
    /// edge when its grown window fails the smoothness test, or when `wide(min cos θ)` says a
    /// pixel of it jitters further than [`REACH_PX`] (`wide` must be monotone: true for all
    /// cos below some value).
    pub fn mark(
        &mut self,
        z_m: &[f32],
        id: &[u16],
        cos: &[f32],
        width: usize,
        discontinuity: f64,
        wide: impl Fn(f32) -> bool + Sync,
    ) {
        let n = z_m.len();
        self.near.clear();
        self.min_cos.clear();
        self.blocks_x = 0;
        if width == 0 || n == 0 {
            return;
        }
        let height = n / width;
        let (bw, bh) = (width.div_ceil(BLOCK), height.div_ceil(BLOCK));
        self.blocks_x = bw;
        self.near.resize(bw * bh, false);
        self.min_cos.resize(bw * bh, 1.0);
        self.near
            .par_chunks_mut(bw)
            .zip(self.min_cos.par_chunks_mut(bw))
            .enumerate()
            .for_each(|(by, (row, cos_row))| {
                let v0 = (by * BLOCK).saturating_sub(REACH_PX);
                let v1 = ((by + 1) * BLOCK + REACH_PX).min(height);
                for (bx, (out, min_cos)) in row.iter_mut().zip(cos_row.iter_mut()).enumerate() {
                    let u0 = (bx * BLOCK).saturating_sub(REACH_PX);
                    let u1 = ((bx + 1) * BLOCK + REACH_PX).min(width);
                    let first = id[v0 * width + u0];
                    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
                    let mut one_id = true;
                    for v in v0..v1 {
                        let zr = &z_m[v * width + u0..v * width + u1];
                        let ir = &id[v * width + u0..v * width + u1];
                        for (&z, &i) in zr.iter().zip(ir) {
                            lo = if z < lo { z } else { lo };
                            hi = if z > hi { z } else { hi };
                            one_id &= i == first;
                        }
                    }
                    // Same comparison as the per-pixel jump test, in the same precision: any
                    // two depths in the window differ by at most hi − lo.
                    let smooth = one_id && (hi as f64 - lo as f64) <= discontinuity * lo as f64;
                    let mut c = f32::INFINITY;
                    for v in by * BLOCK..((by + 1) * BLOCK).min(height) {
                        let r = v * width;
                        for &x in &cos[r + bx * BLOCK..r + ((bx + 1) * BLOCK).min(width)] {
                            c = if x < c { x } else { c };
                        }
                    }
                    *min_cos = c;
                    *out = !smooth || wide(c);
                }
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blocks_of(z: &[f32], id: &[u16], w: usize) -> EdgeBlocks {
        let mut b = EdgeBlocks::default();
        let cos = vec![1.0f32; z.len()];
        b.mark(z, id, &cos, w, 0.03, |c| c < 0.2);
        b
    }

    #[test]
    fn a_flat_plane_has_no_edges() {
        let (w, h) = (40, 30);
        let z: Vec<f32> = (0..w * h).map(|i| 2.0 + 0.001 * (i % w) as f32).collect();
        let id = vec![0u16; w * h];
        let b = blocks_of(&z, &id, w);
        assert!((0..h).all(|v| (0..w).all(|u| !b.near_edge(u, v))));
    }

    #[test]
    fn a_box_edge_marks_the_blocks_within_reach() {
        let (w, h) = (40, 30);
        let mut z = vec![2.0f32; w * h];
        let mut id = vec![0u16; w * h];
        // A box over columns 20.. (nearer, another id): blocks 2 (16..24) holds the edge,
        // block 1 (8..16) is 4 px away (beyond R = 3), block 3 (24..32) is 4 px inside.
        for v in 0..h {
            for u in 20..w {
                z[v * w + u] = 1.5;
                id[v * w + u] = 1;
            }
        }
        let b = blocks_of(&z, &id, w);
        for v in 0..h {
            for u in 0..w {
                let near = (16..24).contains(&u);
                assert_eq!(b.near_edge(u, v), near, "pixel ({u}, {v})");
            }
        }
    }

    #[test]
    fn a_steep_surface_counts_even_when_smooth() {
        let (w, h) = (16, 16);
        let z = vec![2.0f32; w * h];
        let id = vec![0u16; w * h];
        let mut cos = vec![1.0f32; w * h];
        cos[9 * w + 12] = 0.1; // one grazing pixel in block (1, 1)
        let mut b = EdgeBlocks::default();
        b.mark(&z, &id, &cos, w, 0.03, |c| c < 0.2);
        assert!(b.near_edge(8, 8) && b.near_edge(15, 15));
        assert!(!b.near_edge(0, 0) && !b.near_edge(12, 0));
    }

    #[test]
    fn a_gradual_depth_ramp_beyond_the_threshold_counts_as_an_edge() {
        // No single step is a jump, but the window spans more than 3 %.
        let (w, h) = (16, 8);
        let z: Vec<f32> = (0..w * h).map(|i| 1.0 + 0.01 * (i % w) as f32).collect();
        let id = vec![0u16; w * h];
        let b = blocks_of(&z, &id, w);
        assert!(b.near_edge(0, 0) && b.near_edge(15, 7));
    }
}
