//! The line search: the inverse-depth line w(r) = a + b·r of the ground, from hypotheses
//! through pairs of envelope rows, scored by the readings the line explains.
//!
//! Score of a line = readings within the ground band T of it − `beyond_weight` × readings
//! farther than the band, summed over all rows. The floor is the farthest surface of every
//! row it appears in (a reading beyond it would be below the floor), so an object's plane —
//! a desk top, a stair tread, a table — has the floor's own readings beyond it and loses;
//! rows where the floor lies beyond the range cap are simply neither for nor against. Walls
//! and ceilings have the wrong slope sign and furniture fronts the wrong slope size: the
//! slope is limited to the range a floor within the configured heights and pitches makes.
//! Counting readings rather than rows is what keeps a partly hidden floor: a row where the
//! floor shows between chair legs still gives it a few hundred readings, while a line
//! through the envelope of wall and furniture rows collects only what lies at that depth.

use super::profile::RowProfile;
use super::InverseLine;
use crate::config::Threshold;

/// The slopes a floor can have, 1/mm per row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlopeRange {
    /// Smallest slope (highest camera, steepest pitch admitted).
    pub min: f64,
    /// Largest slope (lowest camera, level view).
    pub max: f64,
}

impl SlopeRange {
    /// Whether `b` is admitted.
    pub fn contains(&self, b: f64) -> bool {
        b >= self.min && b <= self.max
    }
}

/// The band of the ground around expected depth `c` (mm) in inverse depth: (1/(c+T),
/// 1/(c−T)), the upper edge infinite when T ≥ c.
pub fn band(th: &Threshold, c: f64) -> (f64, f64) {
    let t = th.at(c);
    let hi = if c > t { 1.0 / (c - t) } else { f64::INFINITY };
    (1.0 / (c + t), hi)
}

/// What a ground hypothesis is scored with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scoring {
    /// The ground band T(z).
    pub threshold: Threshold,
    /// The range cap, mm: readings beyond it are no readings.
    pub max_mm: u16,
    /// Weight of a reading beyond the band against a reading inside it.
    pub beyond_weight: f64,
}

impl Scoring {
    /// Whether ground at inverse depth `w` (1/mm) lies in range: below the horizon and
    /// nearer than the cap (no reading can be ground that lies beyond it).
    pub fn in_range(&self, w: f64) -> bool {
        w * f64::from(self.max_mm.max(1)) > 1.0
    }
}

/// Sub-steps of a profile bin at which [`BandTable`] tabulates the band.
const BAND_STEPS_PER_BIN: f64 = 8.0;

/// The ground band's edges as profile bin boundaries, tabulated over the ground's inverse
/// depth in steps of an eighth of a bin: a line's score then costs a multiply-add and
/// three lookups a row instead of the band's divisions. Built once per threshold and range
/// cap and kept frame to frame.
#[derive(Debug, Default, Clone)]
pub struct BandTable {
    key: Option<(Threshold, u16, usize, u64)>,
    w0: f64,
    scale: f64,
    edges: Vec<[u16; 2]>,
}

impl BandTable {
    /// Tabulates the band of `sc` for the bins of `profile` (no work when it already is).
    pub fn update(&mut self, profile: &RowProfile, sc: &Scoring) {
        let key = (
            sc.threshold,
            sc.max_mm,
            profile.bins(),
            profile.bin_w().to_bits(),
        );
        if self.key == Some(key) {
            return;
        }
        self.key = Some(key);
        self.w0 = profile.w0();
        self.scale = BAND_STEPS_PER_BIN / profile.bin_w();
        let n = (profile.bins() as f64 * BAND_STEPS_PER_BIN) as usize;
        self.edges.clear();
        self.edges.extend((0..n).map(|j| {
            let w = self.w0 + (j as f64 + 0.5) / self.scale;
            let (lo, hi) = band(&sc.threshold, 1.0 / w);
            [profile.edge(lo), profile.edge(hi)].map(|e| e.min(usize::from(u16::MAX)) as u16)
        }));
    }

    /// The band edges of ground at table coordinate `x` = (w − w₀)·scale, if tabulated.
    #[inline]
    fn at(&self, x: f64) -> Option<(usize, usize)> {
        self.edges
            .get(x as usize)
            .map(|e| (usize::from(e[0]), usize::from(e[1])))
    }
}

/// Support of `line` over the rows of `profile` (see the module doc); rows where the line
/// lies above the horizon or beyond the cap count neither way. With `table` (built for this
/// profile and `sc`) the band of each row is looked up for the ground's inverse depth to an
/// eighth of a bin, else computed exactly.
pub fn score(
    line: &InverseLine,
    profile: &RowProfile,
    sc: &Scoring,
    table: Option<&BandTable>,
) -> f64 {
    score_upto(line, profile, sc, table, f64::NEG_INFINITY, &[]).unwrap_or(f64::NEG_INFINITY)
}

/// [`score`], given up (`None`) as soon as it cannot exceed `floor`: `rest[r]` is the
/// number of readings in rows r.. (what the remaining rows could add at most), empty for no
/// early end. A line not given up gets the same score as from [`score`].
fn score_upto(
    line: &InverseLine,
    profile: &RowProfile,
    sc: &Scoring,
    table: Option<&BandTable>,
    floor: f64,
    rest: &[f64],
) -> Option<f64> {
    let mut s = 0.0;
    // With b > 0 the rows above the one where the line comes into range count nothing:
    // start a row before it (the test below still decides each row).
    let first = if line.b > 0.0 {
        let r0 = (1.0 / f64::from(sc.max_mm.max(1)) - line.a) / line.b;
        if r0.is_finite() {
            (r0.floor().max(1.0) - 1.0).min(profile.rows() as f64) as usize
        } else {
            0
        }
    } else {
        0
    };
    // The table coordinate of the line's ground is linear in the row too.
    let (xa, xb) = table.map_or((0.0, 0.0), |t| {
        ((line.a - t.w0) * t.scale, line.b * t.scale)
    });
    for r in first..profile.rows() {
        if let Some(&left) = rest.get(r) {
            if s + left <= floor {
                return None;
            }
        }
        let w = line.a + line.b * r as f64;
        if !sc.in_range(w) {
            continue;
        }
        let edges = table.and_then(|t| t.at(xa + xb * r as f64));
        let (inside, beyond) = match edges {
            Some((lo, hi)) => profile.band_edges(r, lo, hi),
            None => {
                let (lo, hi) = band(&sc.threshold, 1.0 / w);
                profile.band(r, lo, hi)
            }
        };
        s += f64::from(inside) - sc.beyond_weight * f64::from(beyond);
    }
    Some(s)
}

/// The band table for `profile` and `sc` (`None` when `exact`). One table is kept for each
/// of two profile resolutions (the coarse roll search and the full-resolution search
/// alternate).
fn table<'t>(
    tables: &'t mut [BandTable; 2],
    exact: bool,
    profile: &RowProfile,
    sc: &Scoring,
) -> Option<&'t BandTable> {
    let key = (
        sc.threshold,
        sc.max_mm,
        profile.bins(),
        profile.bin_w().to_bits(),
    );
    if tables[0].key != Some(key) {
        tables.swap(0, 1);
    }
    tables[0].update(profile, sc);
    (!exact).then_some(&tables[0])
}

/// Buffers of the search; reused.
#[derive(Debug, Default, Clone)]
pub struct LineSearch {
    cand: Vec<usize>,
    rest: Vec<f64>,
    tables: [BandTable; 2],
    /// Compute every row's band exactly instead of looking it up in a [`BandTable`] (the
    /// reference the table is checked against).
    pub exact: bool,
}

impl LineSearch {
    /// [`Self::best`] — the same line — sped up by `hint`, a line near the best one: what
    /// the hint scores, less a hair, is the bar to beat, so that hopeless pairs are given up
    /// sooner while every pair scoring at least as much is still scored in full and the
    /// first best kept; where no pair clears that bar the plain search runs.
    #[allow(clippy::too_many_arguments)]
    pub fn best_with_hint(
        &mut self,
        env: &[f64],
        profile: &RowProfile,
        sc: &Scoring,
        slopes: SlopeRange,
        candidates: usize,
        beat: f64,
        hint: &InverseLine,
    ) -> Option<(InverseLine, f64)> {
        let h = score(
            hint,
            profile,
            sc,
            table(&mut self.tables, self.exact, profile, sc),
        );
        let bar = h - 1e-9 * (1.0 + h.abs());
        if bar > beat {
            if let Some(found) = self.best(env, profile, sc, slopes, candidates, bar) {
                return Some(found);
            }
        }
        self.best(env, profile, sc, slopes, candidates, beat)
    }

    /// The best line through two of `candidates` evenly spaced valid rows of `env` (depth per
    /// row, mm; NaN or ≤ 0 = no envelope), with its [`score`]; `None` when fewer than two
    /// valid rows or no pair has an admitted slope. Only lines scoring above `beat` are
    /// looked for (`None` when none does): a line that cannot is given up part way, which
    /// is what makes the roll search fast once one roll has found the floor.
    pub fn best(
        &mut self,
        env: &[f64],
        profile: &RowProfile,
        sc: &Scoring,
        slopes: SlopeRange,
        candidates: usize,
        beat: f64,
    ) -> Option<(InverseLine, f64)> {
        // What rows r.. can add at most: their readings (a score term never exceeds them).
        let rows = profile.rows();
        let table = table(&mut self.tables, self.exact, profile, sc);
        self.rest.clear();
        self.rest.resize(rows + 1, 0.0);
        for r in (0..rows).rev() {
            self.rest[r] = self.rest[r + 1] + f64::from(profile.count(r));
        }
        self.cand.clear();
        let valid = env.iter().filter(|e| e.is_finite() && **e > 0.0).count();
        let step = (valid / candidates.max(2)).max(1);
        self.cand.extend(
            env.iter()
                .enumerate()
                .filter(|(_, e)| e.is_finite() && **e > 0.0)
                .map(|(i, _)| i)
                .step_by(step),
        );
        let mut best: Option<(InverseLine, f64)> = None;
        for (ia, &ra) in self.cand.iter().enumerate() {
            for &rb in &self.cand[ia + 1..] {
                let (wa, wb) = (1.0 / env[ra], 1.0 / env[rb]);
                let b = (wb - wa) / (rb as f64 - ra as f64);
                if !slopes.contains(b) {
                    continue;
                }
                let line = InverseLine {
                    a: wa - b * ra as f64,
                    b,
                };
                let floor = best.map_or(beat, |(_, bs)| bs);
                if let Some(s) = score_upto(&line, profile, sc, table, floor, &self.rest) {
                    if s > floor {
                        best = Some((line, s));
                    }
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::super::profile::Sampling;
    use super::*;
    use crate::config::Threshold;
    use crate::frame::{DepthFrame, Intrinsics};
    use crate::rotate::RowMap;

    proptest::proptest! {
        /// Giving up hopeless lines changes nothing: the search finds the line (and score) of
        /// trying every pair in full, with the band computed exactly or looked up alike and
        /// with or without a hint, and with a bar to beat it finds that line only when it
        /// clears the bar.
        #[test]
        fn the_search_that_gives_up_finds_the_full_search_s_line(
            data in proptest::collection::vec(0u16..6000, 32 * 24),
            beyond_weight in 0.0f64..2.0,
            bar in 0.0f64..1.2,
            exact in proptest::bool::ANY,
            hint_a in -1e-3f64..2e-3,
            hint_b in 0.0f64..1e-4,
        ) {
            let (w, h) = (32usize, 24usize);
            let k = Intrinsics::kinect_scaled(w, h);
            let f = DepthFrame::new(&data, w, h, k).unwrap();
            let map = RowMap::identity(w, h);
            let mut p = RowProfile::default();
            p.load(&f, &map, 5000, Sampling::columns(1));
            let env: Vec<f64> = (0..p.rows()).map(|r| f64::from(p.envelope(r, 0))).collect();
            let sc = Scoring { threshold: Threshold::default(), max_mm: 5000, beyond_weight };
            let slopes = SlopeRange { min: 0.0, max: 1.0 };
            let mut table = BandTable::default();
            table.update(&p, &sc);
            let table = (!exact).then_some(&table);
            // Every pair in full, the first best kept.
            let rows: Vec<usize> = (0..env.len()).filter(|&r| env[r] > 0.0).collect();
            let mut full: Option<(InverseLine, f64)> = None;
            for (i, &ra) in rows.iter().enumerate() {
                for &rb in &rows[i + 1..] {
                    let (wa, wb) = (1.0 / env[ra], 1.0 / env[rb]);
                    let b = (wb - wa) / (rb as f64 - ra as f64);
                    if !slopes.contains(b) {
                        continue;
                    }
                    let line = InverseLine { a: wa - b * ra as f64, b };
                    let s = score(&line, &p, &sc, table);
                    if full.is_none_or(|(_, bs)| s > bs) {
                        full = Some((line, s));
                    }
                }
            }
            let mut search = LineSearch { exact, ..LineSearch::default() };
            let found = search.best(&env, &p, &sc, slopes, env.len(), f64::NEG_INFINITY);
            proptest::prop_assert_eq!(found, full);
            // A hint, however poor, changes nothing either.
            let hint = InverseLine { a: hint_a, b: hint_b };
            let hinted =
                search.best_with_hint(&env, &p, &sc, slopes, env.len(), f64::NEG_INFINITY, &hint);
            proptest::prop_assert_eq!(hinted, full);
            if let Some((line, _)) = full {
                let hinted =
                    search.best_with_hint(&env, &p, &sc, slopes, env.len(), f64::NEG_INFINITY, &line);
                proptest::prop_assert_eq!(hinted, full);
            }
            if let Some((_, s)) = full {
                let beat = s * bar;
                let found = search.best(&env, &p, &sc, slopes, env.len(), beat);
                proptest::prop_assert_eq!(found, full.filter(|(_, s)| *s > beat));
            }
        }

        /// The tabulated band is the exact one to within a bin at either edge: a looked-up
        /// score differs from the exact one by no more than the readings of the two edge
        /// bins of each row.
        #[test]
        fn the_tabulated_band_is_the_exact_band_to_a_bin(
            data in proptest::collection::vec(300u16..6000, 16 * 64),
            a in 1e-4f64..2e-3,
            b in 1e-7f64..2e-5,
        ) {
            let (w, h) = (16usize, 64usize);
            let f = DepthFrame::new(&data, w, h, Intrinsics::kinect_scaled(w, h)).unwrap();
            let mut p = RowProfile::default();
            p.load(&f, &RowMap::identity(w, h), 5000, Sampling::columns(1));
            let sc = Scoring { threshold: Threshold::default(), max_mm: 5000, beyond_weight: 1.0 };
            let mut table = BandTable::default();
            table.update(&p, &sc);
            for r in 0..p.rows() {
                let wr = a + b * r as f64;
                if !sc.in_range(wr) {
                    continue;
                }
                let (lo, hi) = band(&sc.threshold, 1.0 / wr);
                let (el, eh) = (p.edge(lo), p.edge(hi).max(p.edge(lo)));
                if let Some((tl, th)) = table.at((wr - table.w0) * table.scale) {
                    proptest::prop_assert!(tl.abs_diff(el) <= 1 && th.abs_diff(eh) <= 1);
                }
            }
        }
    }
}
