//! Row profiles of inverse depth: for every row of a (rotated) image, the cumulative
//! histogram of its readings' inverse depth w = 1/D.
//!
//! Why inverse depth: a plane's w is linear in the row coordinate (see [`super`]), and the
//! Kinect's depth noise, which grows as D² (disparity is quantised), is a constant width in
//! w. With the cumulative counts, the number of a row's readings inside any band, or beyond
//! (farther than) any depth, is two lookups — what the line search scores thousands of
//! hypotheses with.

use crate::frame::DepthFrame;
use crate::rotate::RowMap;

/// Width of one inverse-depth bin, 1/mm (1e-6/mm: 4 mm at 2 m, 25 mm at 5 m, a third of
/// the ground threshold there).
pub const BIN_W: f64 = 1e-6;
/// Nearest depth the profile holds, mm; nearer readings go to the last bin.
pub const MIN_DEPTH_MM: f64 = 300.0;

/// Which readings a [`RowProfile`] holds and how finely it splits them into rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sampling {
    /// Every `cols`-th column.
    pub cols: usize,
    /// Every `rows`-th image row.
    pub rows: usize,
    /// Profile row = map row >> `shift` (1: two map rows a profile row).
    pub shift: u32,
    /// Bins 2^`bin_shift` times [`BIN_W`] wide.
    pub bin_shift: u32,
}

impl Sampling {
    /// Every `cols`-th column of every image row, one profile row a map row.
    pub const fn columns(cols: usize) -> Self {
        Self {
            cols,
            rows: 1,
            shift: 0,
            bin_shift: 0,
        }
    }

    /// Map rows per profile row.
    pub fn rows_per_row(&self) -> f64 {
        f64::from(1u32 << self.shift.min(8))
    }
}

/// Cumulative inverse-depth histograms of every row of a [`RowMap`]; buffers are reused.
///
/// Each row keeps only the bins from its nearest-but-one to its farthest reading (below the
/// first the count is 0, above the last it is the row's total), which holds the same counts
/// as a full histogram per row in a fraction of the memory to clear, sum and look up.
#[derive(Debug, Default, Clone)]
pub struct RowProfile {
    rows: usize,
    bins: usize,
    w0: f64,
    bin_w: f64,
    /// Row r's counts: `cum[start[r] + j]` = readings of row r in bins below `first[r] + j`
    /// (farther than that bin), j = 0..=`len[r]`.
    cum: Vec<u32>,
    start: Vec<usize>,
    first: Vec<u16>,
    last: Vec<u16>,
    lut: Vec<u16>,
    lut_max: u16,
}

impl RowProfile {
    /// Number of rows held.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Loads the valid readings (0 < D ≤ `max_mm`) of `frame` that `sampling` takes into
    /// the rows of `map` (merged `sampling.shift` times in pairs).
    pub fn load(&mut self, frame: &DepthFrame<'_>, map: &RowMap, max_mm: u16, sampling: Sampling) {
        let max_mm = max_mm.max(1);
        self.w0 = 1.0 / f64::from(max_mm);
        let w_top = 1.0 / MIN_DEPTH_MM.min(f64::from(max_mm));
        let bin_w = BIN_W * f64::from(1u32 << sampling.bin_shift.min(8));
        self.bins = (((w_top - self.w0) / bin_w).ceil() as usize).max(1);
        if self.lut_max != max_mm
            || self.lut.len() != usize::from(max_mm) + 1
            || self.bin_w != bin_w
        {
            self.lut_max = max_mm;
            self.bin_w = bin_w;
            // Refilled in place: once grown to the largest range seen, no allocation.
            let mut lut = std::mem::take(&mut self.lut);
            lut.clear();
            lut.extend((0..=max_mm).map(|d| self.bin_of_depth(f64::from(d.max(1)))));
            self.lut = lut;
        }
        let sampling = Sampling {
            cols: sampling.cols.max(1),
            rows: sampling.rows.max(1),
            shift: sampling.shift.min(8),
            bin_shift: sampling.bin_shift,
        };
        self.rows = map.rows().div_ceil(1 << sampling.shift);
        // Pass 1: the bin range of every row (and of the one past the last, which takes
        // the invalid readings so that the loops do not branch on them).
        self.first.clear();
        self.first.resize(self.rows + 1, u16::MAX);
        self.last.clear();
        self.last.resize(self.rows + 1, 0);
        let (first, last, lut) = (&mut self.first, &mut self.last, &self.lut);
        for_each_reading(frame, map, max_mm, sampling, |r, d| {
            let b = lut[usize::from(d)];
            first[r] = first[r].min(b);
            last[r] = last[r].max(b);
        });
        self.start.clear();
        let mut total = 0usize;
        for r in 0..=self.rows {
            if self.first[r] > self.last[r] {
                (self.first[r], self.last[r]) = (0, 0);
                self.start.push(total);
                total += 1;
            } else {
                self.start.push(total);
                total += usize::from(self.last[r] - self.first[r]) + 2;
            }
        }
        self.start.push(total);
        // Pass 2: the histograms, then their running sums.
        self.cum.clear();
        self.cum.resize(total, 0);
        let (cum, start, first) = (&mut self.cum, &self.start, &self.first);
        for_each_reading(frame, map, max_mm, sampling, |r, d| {
            let b = lut[usize::from(d)];
            cum[start[r] + usize::from(b - first[r]) + 1] += 1;
        });
        for r in 0..=self.rows {
            let mut acc = 0u32;
            for c in self.cum[self.start[r]..self.start[r + 1]].iter_mut() {
                acc += *c;
                *c = acc;
            }
        }
    }

    fn bin_of_depth(&self, d: f64) -> u16 {
        let w = 1.0 / d;
        (((w - self.w0) / self.bin_w).max(0.0) as usize).min(self.bins - 1) as u16
    }

    /// The bin boundary index at inverse depth `w` (0 at 1/max, `bins` at 1/min).
    pub fn edge(&self, w: f64) -> usize {
        let x = (w - self.w0) / self.bin_w;
        if x <= 0.0 {
            0
        } else {
            // x + 0.5 truncated is x rounded for x > 0, without the libm call.
            ((x + 0.5) as usize).min(self.bins)
        }
    }

    fn row_slice(&self, r: usize) -> &[u32] {
        &self.cum[self.start[r]..self.start[r + 1]]
    }

    /// Readings of row `r` in bins below boundary `e`.
    #[inline]
    fn below(&self, r: usize, e: usize) -> u32 {
        let s = self.row_slice(r);
        let j = e
            .saturating_sub(usize::from(self.first[r]))
            .min(s.len() - 1);
        s[j]
    }

    /// Readings in row `r`.
    #[inline]
    pub fn count(&self, r: usize) -> u32 {
        self.cum[self.start[r + 1] - 1]
    }

    /// Readings of row `r` with inverse depth in (`w_lo`, `w_hi`) and readings farther
    /// than the band (w ≤ `w_lo`), to the resolution of [`BIN_W`].
    pub fn band(&self, r: usize, w_lo: f64, w_hi: f64) -> (u32, u32) {
        self.band_edges(r, self.edge(w_lo), self.edge(w_hi))
    }

    /// [`Self::band`] between bin boundaries `lo` and `hi` (from [`Self::edge`]).
    #[inline]
    pub fn band_edges(&self, r: usize, lo: usize, hi: usize) -> (u32, u32) {
        let beyond = self.below(r, lo);
        (self.below(r, hi.max(lo)) - beyond, beyond)
    }

    /// Inverse depth of the profile's farthest bin edge (the range cap), 1/mm.
    pub fn w0(&self) -> f64 {
        self.w0
    }

    /// Width of one inverse-depth bin, 1/mm.
    pub fn bin_w(&self) -> f64 {
        self.bin_w
    }

    /// Number of inverse-depth bins.
    pub fn bins(&self) -> usize {
        self.bins
    }

    /// The depth (mm, bin centre) below which all but the farthest `drop` readings of row
    /// `r` lie — the envelope that ignores `drop` far outliers; 0 when the row holds no
    /// more than `drop` readings.
    pub fn envelope(&self, r: usize, drop: u32) -> u16 {
        let s = self.row_slice(r);
        if self.count(r) <= drop {
            return 0;
        }
        // The first boundary i with more than `drop` readings below it: bin i − 1 holds
        // the envelope reading (boundaries below the row's first bin count 0).
        let i = usize::from(self.first[r]) + s.partition_point(|&c| c <= drop);
        let b = i.saturating_sub(1);
        let w = self.w0 + (b as f64 + 0.5) * self.bin_w;
        (1.0 / w).round().clamp(1.0, 65535.0) as u16
    }
}

/// Calls `f(row, depth)` for every reading of `frame` that `sampling` takes: a valid one
/// (0 < D ≤ `max_mm`) with its row of `map` shifted right by `sampling.shift`, an invalid
/// one with depth 0 and the row past the last (without a branch: real frames hold invalid
/// readings scattered among valid ones).
fn for_each_reading(
    frame: &DepthFrame<'_>,
    map: &RowMap,
    max_mm: u16,
    sampling: Sampling,
    mut f: impl FnMut(usize, u16),
) {
    let last = (map.rows() - 1) >> sampling.shift;
    let invalid = last + 1;
    let shift = 16 + sampling.shift;
    for v in (0..frame.height()).step_by(sampling.rows) {
        let (start, step) = map.fixed_point_row(v);
        let mut acc = start;
        let st = step * sampling.cols as i64;
        for &d in frame.row(v).iter().step_by(sampling.cols) {
            let r = ((acc.max(0) >> shift) as usize).min(last);
            acc += st;
            let valid = d != 0 && d <= max_mm;
            f(if valid { r } else { invalid }, if valid { d } else { 0 });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Intrinsics;

    #[test]
    fn band_and_envelope_count_the_readings_of_a_row() {
        // One row: 1000 mm ×3, 2000 mm ×2, 4000 mm ×1.
        let data = [1000u16, 1000, 1000, 2000, 2000, 4000, 0, 6000];
        let f = DepthFrame::new(&data, 8, 1, Intrinsics::kinect_scaled(8, 1)).unwrap();
        let mut p = RowProfile::default();
        p.load(&f, &RowMap::identity(8, 1), 5000, Sampling::columns(1));
        assert_eq!(p.count(0), 6, "0 and readings beyond the cap are not held");
        let (inside, beyond) = p.band(0, 1.0 / 2100.0, 1.0 / 1900.0);
        assert_eq!((inside, beyond), (2, 1));
        // Envelope: with no reading dropped the farthest (4000), with one dropped 2000.
        assert!((f64::from(p.envelope(0, 0)) - 4000.0).abs() < 4000.0 * 4000.0 * BIN_W);
        assert!((f64::from(p.envelope(0, 1)) - 2000.0).abs() < 2000.0 * 2000.0 * BIN_W);
        assert_eq!(p.envelope(0, 6), 0);
    }

    proptest::proptest! {
        /// The compact rows hold the counts of a full histogram per row: every band and
        /// envelope query equals a count over the row's readings.
        #[test]
        fn compact_rows_count_like_a_full_histogram(
            data in proptest::collection::vec(0u16..7000, 24 * 12),
            deg in -20.0f64..20.0,
            cols in 1usize..3,
            rows in 1usize..3,
            shift in 0u32..2,
            bin_shift in 0u32..3,
            w_lo in 1e-4f64..4e-3,
            width in 0.0f64..1e-3,
            drop in 0u32..6,
        ) {
            let (w, h) = (24usize, 12usize);
            let k = Intrinsics::kinect_scaled(w, h);
            let f = DepthFrame::new(&data, w, h, k).unwrap();
            let map = RowMap::new(deg.to_radians(), false, w, h, k.cx, k.cy);
            let mut p = RowProfile::default();
            let sampling = Sampling { cols, rows, shift, bin_shift };
            p.load(&f, &map, 5000, sampling);
            let mut bins: Vec<Vec<usize>> = vec![Vec::new(); p.rows()];
            // Invalid readings come with depth 0 and the row past the last.
            let mut invalid_ok = true;
            for_each_reading(&f, &map, 5000, sampling, |r, d| {
                if r == p.rows() {
                    invalid_ok &= d == 0;
                } else {
                    invalid_ok &= d != 0 && d <= 5000;
                    bins[r].push(usize::from(p.lut[usize::from(d)]));
                }
            });
            proptest::prop_assert!(invalid_ok);
            let (lo, hi) = (p.edge(w_lo), p.edge(w_lo + width));
            for (r, b) in bins.iter().enumerate() {
                let below = |e: usize| b.iter().filter(|&&x| x < e).count() as u32;
                proptest::prop_assert_eq!(p.count(r), b.len() as u32);
                let beyond = below(lo);
                proptest::prop_assert_eq!(
                    p.band(r, w_lo, w_lo + width),
                    (below(hi.max(lo)) - beyond, beyond)
                );
                let mut sorted = b.clone();
                sorted.sort_unstable();
                let expected = if b.len() as u32 <= drop {
                    0
                } else {
                    let bin = sorted[drop as usize];
                    (1.0 / (p.w0 + (bin as f64 + 0.5) * p.bin_w)).round() as u16
                };
                proptest::prop_assert_eq!(p.envelope(r, drop), expected);
            }
        }
    }
}
