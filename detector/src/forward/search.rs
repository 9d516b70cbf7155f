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

/// Support of `line` over the rows of `profile` (see the module doc); rows where the line
/// lies above the horizon or beyond the cap count neither way.
pub fn score(line: &InverseLine, profile: &RowProfile, sc: &Scoring) -> f64 {
    score_upto(line, profile, sc, f64::NEG_INFINITY, &[]).unwrap_or(f64::NEG_INFINITY)
}

/// [`score`], given up (`None`) as soon as it cannot exceed `floor`: `rest[r]` is the
/// number of readings in rows r.. (what the remaining rows could add at most), empty for no
/// early end. A line not given up gets the same score as from [`score`].
fn score_upto(
    line: &InverseLine,
    profile: &RowProfile,
    sc: &Scoring,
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
        let (lo, hi) = band(&sc.threshold, 1.0 / w);
        let (inside, beyond) = profile.band(r, lo, hi);
        s += f64::from(inside) - sc.beyond_weight * f64::from(beyond);
    }
    Some(s)
}

/// Buffers of the search; reused.
#[derive(Debug, Default, Clone)]
pub struct LineSearch {
    cand: Vec<usize>,
    rest: Vec<f64>,
}

impl LineSearch {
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
                if let Some(s) = score_upto(&line, profile, sc, floor, &self.rest) {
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
    use super::*;
    use crate::config::Threshold;
    use crate::frame::{DepthFrame, Intrinsics};
    use crate::rotate::RowMap;

    proptest::proptest! {
        /// Giving up hopeless lines changes nothing: the search finds the line (and score) of
        /// trying every pair in full, and with a bar to beat it finds that line only when it
        /// clears the bar.
        #[test]
        fn the_search_that_gives_up_finds_the_full_search_s_line(
            data in proptest::collection::vec(0u16..6000, 32 * 24),
            beyond_weight in 0.0f64..2.0,
            bar in 0.0f64..1.2,
        ) {
            let (w, h) = (32usize, 24usize);
            let k = Intrinsics::kinect_scaled(w, h);
            let f = DepthFrame::new(&data, w, h, k).unwrap();
            let map = RowMap::identity(w, h);
            let mut p = RowProfile::default();
            p.load(&f, &map, 5000, 1);
            let env: Vec<f64> = (0..p.rows()).map(|r| f64::from(p.envelope(r, 0))).collect();
            let sc = Scoring { threshold: Threshold::default(), max_mm: 5000, beyond_weight };
            let slopes = SlopeRange { min: 0.0, max: 1.0 };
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
                    let s = score(&line, &p, &sc);
                    if full.is_none_or(|(_, bs)| s > bs) {
                        full = Some((line, s));
                    }
                }
            }
            let mut search = LineSearch::default();
            let found = search.best(&env, &p, &sc, slopes, env.len(), f64::NEG_INFINITY);
            proptest::prop_assert_eq!(found, full);
            if let Some((_, s)) = full {
                let beat = s * bar;
                let found = search.best(&env, &p, &sc, slopes, env.len(), beat);
                proptest::prop_assert_eq!(found, full.filter(|(_, s)| *s > beat));
            }
        }
    }
}
