//! Per-pixel classification against a per-row ground band.

use crate::config::Threshold;
use crate::frame::DepthFrame;
use crate::mask::{GROUND, OBSTACLE, UNKNOWN};
use crate::rotate::RowMap;

/// Fills `lo`/`hi` so that a reading D of row r is ground when `lo[r] < D < hi[r]`, i.e.
/// `|D − expected[r]| < T(expected[r])`. NaN or non-positive expectations admit no ground.
pub fn bands(expected: &[f64], th: &Threshold, lo: &mut [u16], hi: &mut [u16]) {
    for ((&c, l), h) in expected.iter().zip(lo.iter_mut()).zip(hi.iter_mut()) {
        if c.is_finite() && c > 0.0 {
            let t = th.at(c);
            *l = (c - t).floor().clamp(0.0, 65535.0) as u16;
            *h = (c + t).ceil().clamp(0.0, 65535.0) as u16;
        } else {
            *l = u16::MAX;
            *h = 0;
        }
    }
}

/// Branch-free mask byte: UNKNOWN (128) when not `ok`, OBSTACLE (255) when `obstacle`,
/// GROUND (0) otherwise.
#[inline(always)]
fn code(ok: bool, obstacle: bool) -> u8 {
    (obstacle as u8).wrapping_neg() | ((!ok as u8) << 7)
}

const _: () = assert!(GROUND == 0 && UNKNOWN == 128 && OBSTACLE == 255);

/// Pixel counts of a classification.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counts {
    /// Pixels with a valid reading.
    pub valid: usize,
    /// Valid pixels off the ground band.
    pub obstacle: usize,
}

/// Classifies every pixel of `frame` into `mask` with the bands of its row under `map`.
pub fn classify(
    frame: &DepthFrame<'_>,
    map: &RowMap,
    lo: &[u16],
    hi: &[u16],
    max_mm: u16,
    mask: &mut [u8],
) -> Counts {
    let w = frame.width();
    let mut counts = Counts::default();
    let last = map.rows() - 1;
    for v in 0..frame.height() {
        let row = frame.row(v);
        let out = &mut mask[v * w..(v + 1) * w];
        let (mut valid, mut obst) = (0usize, 0usize);
        if map.is_identity() {
            let (l, h) = (lo[v], hi[v]);
            let (mut vc, mut oc) = (0u32, 0u32);
            for (m, &d) in out.iter_mut().zip(row) {
                let ok = (d != 0) & (d <= max_mm);
                let g = (d > l) & (d < h);
                let o = ok & !g;
                *m = code(ok, o);
                vc += ok as u32;
                oc += o as u32;
            }
            valid += vc as usize;
            obst += oc as usize;
        } else {
            let (start, step) = map.fixed_point_row(v);
            let mut acc = start;
            for (m, &d) in out.iter_mut().zip(row) {
                let r = ((acc.max(0) >> 16) as usize).min(last);
                acc += step;
                let ok = (d != 0) & (d <= max_mm);
                let g = (d > lo[r]) & (d < hi[r]);
                let o = ok & !g;
                *m = code(ok, o);
                valid += ok as usize;
                obst += o as usize;
            }
        }
        counts.valid += valid;
        counts.obstacle += obst;
    }
    counts
}

/// Marks valid pixels unknown too (used when no ground model could be built), returning the
/// number of valid pixels.
pub fn all_unknown(frame: &DepthFrame<'_>, max_mm: u16, mask: &mut [u8]) -> usize {
    mask.fill(UNKNOWN);
    frame
        .data()
        .iter()
        .filter(|&&d| d != 0 && d <= max_mm)
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Intrinsics;

    #[test]
    fn band_edges() {
        let th = Threshold {
            base_mm: 30.0,
            growth_mm_per_m2: 0.0,
        };
        let (mut lo, mut hi) = ([0u16; 2], [0u16; 2]);
        bands(&[2000.0, f64::NAN], &th, &mut lo, &mut hi);
        let data = [1970, 1971, 2029, 2030, 2000, 0];
        let f = DepthFrame::new(&data, 3, 2, Intrinsics::kinect_scaled(3, 2)).unwrap();
        let mut lo2 = [lo[0]; 2];
        let mut hi2 = [hi[0]; 2];
        lo2[1] = lo[1];
        hi2[1] = hi[1];
        let mut mask = [9u8; 6];
        let c = classify(&f, &RowMap::identity(3, 2), &lo2, &hi2, 5000, &mut mask);
        // |D − 2000| < 30: 1970 no, 1971 yes, 2029 yes; row 1 has no ground.
        assert_eq!(
            mask,
            [OBSTACLE, GROUND, GROUND, OBSTACLE, OBSTACLE, UNKNOWN]
        );
        assert_eq!(
            c,
            Counts {
                valid: 5,
                obstacle: 3
            }
        );
    }
}
