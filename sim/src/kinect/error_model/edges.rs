//! Which pixels lie within the lateral jitter's reach of a depth discontinuity.
//!
//! Lateral jitter only changes a pixel whose jittered sample lands on another object or across
//! a depth jump. Where a whole (2R+1)² window holds one object id and its depth range is within
//! the discontinuity threshold of its nearest depth, no sample in it can count as a jump, so
//! the pixel keeps its own reading whatever the draw — and the per-pixel jitter work (two
//! draws, a neighbour lookup) can be skipped without changing a single output bit. Flat
//! floors, the bulk of a landing frame, are all such pixels.
//!
//! The window extrema are separable: a horizontal pass of running min/max per row, then a
//! vertical pass over the row results; both loops are written to auto-vectorise.

use rayon::prelude::*;

/// Jitter reach R in pixels: windows are (2R+1)² pixels.
pub const REACH_PX: usize = 3;

/// Flag bit: the pixel is within [`REACH_PX`] of a discontinuity (or of another object).
pub const NEAR_EDGE: u8 = 0b10;

/// Reused buffers of the window passes.
#[derive(Debug, Default, Clone)]
pub struct EdgeScratch {
    zmin: Vec<f32>,
    zmax: Vec<f32>,
    idmin: Vec<u16>,
    idmax: Vec<u16>,
}

#[inline]
fn min_f(a: f32, b: f32) -> f32 {
    if b < a {
        b
    } else {
        a
    }
}

#[inline]
fn max_f(a: f32, b: f32) -> f32 {
    if b > a {
        b
    } else {
        a
    }
}

/// Window extrema along one row (or column set): `out_*[u]` over `src[u−R ..= u+R]`.
fn row_extrema(
    z: &[f32],
    id: &[u16],
    zmin: &mut [f32],
    zmax: &mut [f32],
    idmin: &mut [u16],
    idmax: &mut [u16],
) {
    let w = z.len();
    zmin.copy_from_slice(z);
    zmax.copy_from_slice(z);
    idmin.copy_from_slice(id);
    idmax.copy_from_slice(id);
    for k in 1..=REACH_PX.min(w.saturating_sub(1)) {
        // Neighbour k to the right of u, then k to the left.
        for u in 0..w - k {
            zmin[u] = min_f(zmin[u], z[u + k]);
            zmax[u] = max_f(zmax[u], z[u + k]);
            idmin[u] = idmin[u].min(id[u + k]);
            idmax[u] = idmax[u].max(id[u + k]);
        }
        for u in k..w {
            zmin[u] = min_f(zmin[u], z[u - k]);
            zmax[u] = max_f(zmax[u], z[u - k]);
            idmin[u] = idmin[u].min(id[u - k]);
            idmax[u] = idmax[u].max(id[u - k]);
        }
    }
}

/// Sets [`NEAR_EDGE`] in `flags` (one byte a pixel, other bits kept) for every pixel whose
/// window holds more than one id or a depth range above `discontinuity` × its nearest depth.
pub fn mark_near_edges(
    z_m: &[f32],
    id: &[u16],
    width: usize,
    discontinuity: f64,
    scratch: &mut EdgeScratch,
    flags: &mut [u8],
) {
    let n = z_m.len();
    if width == 0 || n == 0 {
        return;
    }
    let height = n / width;
    let s = scratch;
    s.zmin.resize(n, 0.0);
    s.zmax.resize(n, 0.0);
    s.idmin.resize(n, 0);
    s.idmax.resize(n, 0);
    s.zmin
        .par_chunks_mut(width)
        .zip(s.zmax.par_chunks_mut(width))
        .zip(s.idmin.par_chunks_mut(width))
        .zip(s.idmax.par_chunks_mut(width))
        .zip(z_m.par_chunks(width).zip(id.par_chunks(width)))
        .for_each(|((((a, b), c), d), (zr, ir))| row_extrema(zr, ir, a, b, c, d));
    let (zmin, zmax, idmin, idmax) = (&s.zmin, &s.zmax, &s.idmin, &s.idmax);
    flags.par_chunks_mut(width).enumerate().for_each_init(
        || RowWindow::new(width),
        |acc, (v, frow)| {
            let lo = v.saturating_sub(REACH_PX);
            let hi = (v + REACH_PX).min(height - 1);
            acc.zmin.copy_from_slice(row_of(zmin, lo, width));
            acc.zmax.copy_from_slice(row_of(zmax, lo, width));
            acc.idmin.copy_from_slice(row_of(idmin, lo, width));
            acc.idmax.copy_from_slice(row_of(idmax, lo, width));
            for r in lo + 1..=hi {
                let (a, b) = (row_of(zmin, r, width), row_of(zmax, r, width));
                let (c, d) = (row_of(idmin, r, width), row_of(idmax, r, width));
                for u in 0..width {
                    acc.zmin[u] = min_f(acc.zmin[u], a[u]);
                    acc.zmax[u] = max_f(acc.zmax[u], b[u]);
                    acc.idmin[u] = acc.idmin[u].min(c[u]);
                    acc.idmax[u] = acc.idmax[u].max(d[u]);
                }
            }
            for (u, f) in frow.iter_mut().enumerate() {
                // Same comparison as the per-pixel jump test, in the same precision: any two
                // depths in the window differ by at most max − min.
                let (z0, z1) = (acc.zmin[u] as f64, acc.zmax[u] as f64);
                let smooth = acc.idmin[u] == acc.idmax[u] && z1 - z0 <= discontinuity * z0;
                *f = (*f & !NEAR_EDGE) | if smooth { 0 } else { NEAR_EDGE };
            }
        },
    );
}

/// Row `r` of an image `width` wide.
fn row_of<T>(buf: &[T], r: usize, width: usize) -> &[T] {
    &buf[r * width..(r + 1) * width]
}

/// One row's running window extrema (per rayon worker).
struct RowWindow {
    zmin: Vec<f32>,
    zmax: Vec<f32>,
    idmin: Vec<u16>,
    idmax: Vec<u16>,
}

impl RowWindow {
    fn new(width: usize) -> Self {
        RowWindow {
            zmin: vec![0.0; width],
            zmax: vec![0.0; width],
            idmin: vec![0; width],
            idmax: vec![0; width],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flags_of(z: &[f32], id: &[u16], w: usize) -> Vec<u8> {
        let mut flags = vec![0u8; z.len()];
        mark_near_edges(z, id, w, 0.03, &mut EdgeScratch::default(), &mut flags);
        flags
    }

    #[test]
    fn a_flat_plane_has_no_edges() {
        let (w, h) = (40, 30);
        let z: Vec<f32> = (0..w * h).map(|i| 2.0 + 0.001 * (i % w) as f32).collect();
        let id = vec![0u16; w * h];
        assert!(flags_of(&z, &id, w).iter().all(|&f| f & NEAR_EDGE == 0));
    }

    #[test]
    fn a_box_edge_marks_exactly_its_reach() {
        let (w, h) = (40, 30);
        let mut z = vec![2.0f32; w * h];
        let mut id = vec![0u16; w * h];
        // A box over columns 20.. (nearer, another id).
        for v in 0..h {
            for u in 20..w {
                z[v * w + u] = 1.5;
                id[v * w + u] = 1;
            }
        }
        let f = flags_of(&z, &id, w);
        for v in 0..h {
            for u in 0..w {
                let near = (17..=22).contains(&u);
                assert_eq!(f[v * w + u] & NEAR_EDGE != 0, near, "pixel ({u}, {v})");
            }
        }
    }

    #[test]
    fn other_flag_bits_are_kept() {
        let (w, h) = (10, 10);
        let z = vec![1.0f32; w * h];
        let id = vec![0u16; w * h];
        let mut flags = vec![1u8; w * h];
        mark_near_edges(&z, &id, w, 0.03, &mut EdgeScratch::default(), &mut flags);
        assert!(flags.iter().all(|&f| f == 1));
    }
}
