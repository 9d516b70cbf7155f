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
//! side, in two separable passes (rows, then each window's rows; under two reads a pixel); a
//! block that fails it marks all its pixels. A block that passes also knows its one object id,
//! which lets the error model skip the material lookup for diffuse objects.

use rayon::prelude::*;

/// Jitter reach R in pixels: a pixel's window reaches R pixels each way.
pub const REACH_PX: usize = 3;

/// Block edge, pixels.
pub const BLOCK: usize = 8;

/// Per-block verdicts of one frame: `true` where a jitter draw may change a pixel.
#[derive(Debug, Default, Clone)]
pub struct EdgeBlocks {
    near: Vec<bool>,
    /// Per row and block column: the row's stretch of the block's grown window.
    spans: Vec<RowSpan>,
    /// The object id of each block's grown window (meaningful where `near` is false: the
    /// window then holds that one id).
    ids: Vec<u16>,
    /// Nearest and farthest depth of each block's grown window (0 where a pixel has none).
    depths: Vec<(f32, f32)>,
    blocks_x: usize,
}

impl EdgeBlocks {
    /// Whether pixel (u, v) may change under a jitter within [`REACH_PX`].
    #[inline]
    pub fn near_edge(&self, u: usize, v: usize) -> bool {
        self.near[(v / BLOCK) * self.blocks_x + u / BLOCK]
    }

    /// The one object id of block (bx, by) when no jitter can change its pixels (see
    /// [`EdgeBlocks::near_edge`]); `None` near an edge.
    #[inline]
    pub fn smooth_id(&self, bx: usize, by: usize) -> Option<u16> {
        let b = by * self.blocks_x + bx;
        (!self.near[b]).then(|| self.ids[b])
    }

    /// Nearest and farthest depth in block (bx, by)'s grown window, metres.
    #[inline]
    pub fn depth_range(&self, bx: usize, by: usize) -> (f32, f32) {
        self.depths[by * self.blocks_x + bx]
    }

    /// Judges every block of a `width`-wide render (`z_m`, `id`, `cos` row-major): near an
    /// edge when its grown window fails the smoothness test, or when `wide(min cos θ)` says a
    /// pixel of it jitters further than [`REACH_PX`] (`wide` must be monotone: true for all
    /// cos below some value).
    ///
    /// Separable: one pass summarises, per row and block column, the row's stretch of the
    /// grown window; a second combines the window's rows. Minima, maxima and id equality
    /// compose exactly, so the verdicts are those of scanning each window whole, at about half
    /// the reads.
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
        self.ids.clear();
        self.depths.clear();
        self.blocks_x = 0;
        if width == 0 || n == 0 {
            return;
        }
        let height = n / width;
        let (bw, bh) = (width.div_ceil(BLOCK), height.div_ceil(BLOCK));
        self.blocks_x = bw;
        self.near.resize(bw * bh, false);
        self.ids.resize(bw * bh, 0);
        self.depths.resize(bw * bh, (0.0, 0.0));
        self.spans.resize(height * bw, RowSpan::default());
        self.spans
            .par_chunks_mut(bw)
            .enumerate()
            .for_each(|(v, spans)| {
                let r = v * width;
                for (bx, span) in spans.iter_mut().enumerate() {
                    let u0 = (bx * BLOCK).saturating_sub(REACH_PX);
                    let u1 = ((bx + 1) * BLOCK + REACH_PX).min(width);
                    let first = id[r + u0];
                    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
                    let mut uniform = true;
                    for (&z, &i) in z_m[r + u0..r + u1].iter().zip(&id[r + u0..r + u1]) {
                        lo = if z < lo { z } else { lo };
                        hi = if z > hi { z } else { hi };
                        uniform &= i == first;
                    }
                    let mut c = f32::INFINITY;
                    for &x in &cos[r + bx * BLOCK..r + ((bx + 1) * BLOCK).min(width)] {
                        c = if x < c { x } else { c };
                    }
                    *span = RowSpan {
                        lo,
                        hi,
                        first,
                        uniform,
                        min_cos: c,
                    };
                }
            });
        let spans = &self.spans;
        self.near
            .par_chunks_mut(bw)
            .zip(self.ids.par_chunks_mut(bw))
            .zip(self.depths.par_chunks_mut(bw))
            .enumerate()
            .for_each(|(by, ((row, id_row), depth_row))| {
                let v0 = (by * BLOCK).saturating_sub(REACH_PX);
                let v1 = ((by + 1) * BLOCK + REACH_PX).min(height);
                let own = by * BLOCK..((by + 1) * BLOCK).min(height);
                for (bx, ((out, block_id), depth)) in row
                    .iter_mut()
                    .zip(id_row.iter_mut())
                    .zip(depth_row.iter_mut())
                    .enumerate()
                {
                    let first = spans[v0 * bw + bx].first;
                    *block_id = first;
                    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
                    let mut one_id = true;
                    let mut c = f32::INFINITY;
                    for v in v0..v1 {
                        let s = &spans[v * bw + bx];
                        lo = if s.lo < lo { s.lo } else { lo };
                        hi = if s.hi > hi { s.hi } else { hi };
                        one_id &= s.uniform && s.first == first;
                        if own.contains(&v) {
                            c = if s.min_cos < c { s.min_cos } else { c };
                        }
                    }
                    // Same comparison as the per-pixel jump test, in the same precision: any
                    // two depths in the window differ by at most hi − lo.
                    let smooth = one_id && (hi as f64 - lo as f64) <= discontinuity * lo as f64;
                    *out = !smooth || wide(c);
                    *depth = (lo, hi);
                }
            });
    }
}

/// One row's stretch of a block's grown window.
#[derive(Debug, Default, Clone, Copy)]
struct RowSpan {
    lo: f32,
    hi: f32,
    /// The id at the stretch's first pixel.
    first: u16,
    /// Every id of the stretch equals `first`.
    uniform: bool,
    /// Smallest |cos θ| of the block's own columns in this row.
    min_cos: f32,
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The verdict of one block by scanning its whole grown window (the definition).
    fn near_by_full_scan(
        z: &[f32],
        id: &[u16],
        cos: &[f32],
        w: usize,
        (bx, by): (usize, usize),
        discontinuity: f64,
        wide: impl Fn(f32) -> bool,
    ) -> bool {
        let h = z.len() / w;
        let (u0, u1) = (
            (bx * BLOCK).saturating_sub(REACH_PX),
            ((bx + 1) * BLOCK + REACH_PX).min(w),
        );
        let (v0, v1) = (
            (by * BLOCK).saturating_sub(REACH_PX),
            ((by + 1) * BLOCK + REACH_PX).min(h),
        );
        let first = id[v0 * w + u0];
        let window = (v0..v1).flat_map(|v| (u0..u1).map(move |u| v * w + u));
        let lo = window.clone().map(|i| z[i]).fold(f32::INFINITY, f32::min);
        let hi = window
            .clone()
            .map(|i| z[i])
            .fold(f32::NEG_INFINITY, f32::max);
        let one_id = window.clone().all(|i| id[i] == first);
        let own = (by * BLOCK..((by + 1) * BLOCK).min(h))
            .flat_map(|v| (bx * BLOCK..((bx + 1) * BLOCK).min(w)).map(move |u| v * w + u));
        let c = own.map(|i| cos[i]).fold(f32::INFINITY, f32::min);
        let smooth = one_id && (hi as f64 - lo as f64) <= discontinuity * lo as f64;
        !smooth || wide(c)
    }

    proptest! {
        /// The separable passes give every block the verdict of scanning its window whole.
        #[test]
        fn separable_marking_equals_the_full_window_scan(
            w in 1usize..40,
            h in 1usize..30,
            seed in any::<u64>(),
            boxes in proptest::collection::vec((0usize..40, 0usize..30, 1usize..12, 1usize..12), 0..4),
        ) {
            let n = w * h;
            // A gently sloped floor with a little hashed roughness, boxes of other ids and
            // depths, and a few steep pixels.
            let mut z: Vec<f32> = (0..n)
                .map(|i| {
                    let r = crate::rng::mix64(seed ^ i as u64);
                    2.0 + 0.002 * (i % w) as f32 + 0.0005 * (r >> 60) as f32
                })
                .collect();
            let mut id = vec![0u16; n];
            let mut cos = vec![0.9f32; n];
            for (k, &(bu, bv, bw_, bh_)) in boxes.iter().enumerate() {
                for v in bv.min(h)..(bv + bh_).min(h) {
                    for u in bu.min(w)..(bu + bw_).min(w) {
                        z[v * w + u] = 1.2 + 0.1 * k as f32;
                        id[v * w + u] = k as u16 + 1;
                    }
                }
            }
            for i in (0..n).filter(|i| crate::rng::mix64(seed.wrapping_add(*i as u64)).is_multiple_of(97)) {
                cos[i] = 0.1;
            }
            let wide = |c: f32| c < 0.2;
            let mut b = EdgeBlocks::default();
            b.mark(&z, &id, &cos, w, 0.03, wide);
            for by in 0..h.div_ceil(BLOCK) {
                for bx in 0..w.div_ceil(BLOCK) {
                    let expected = near_by_full_scan(&z, &id, &cos, w, (bx, by), 0.03, wide);
                    prop_assert_eq!(b.near_edge(bx * BLOCK, by * BLOCK), expected, "block ({}, {})", bx, by);
                }
            }
        }
    }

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
