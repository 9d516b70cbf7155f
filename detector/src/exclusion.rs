//! The exclusion rules that pick which envelope rows the ground curve is fitted to.
//!
//! Rows are in canonical orientation: row 0 at the top (far), depth of the ground falling
//! toward the bottom (near). Rule 3 runs before rule 2, so that a drop-off hill is not taken
//! for the highest peak:
//! 1. Rows with no valid reading (zeros, readings above the range cap) are out (NaN).
//! 2. Past the highest peak: when the envelope still rises into the peak (by more than T/2
//!    over the [`PEAK_SLOPE_ROWS`] rows below it), every row above the peak is out, as in the
//!    thesis (walls and obstacles at the far end). When it arrives flat (a level down-facing
//!    camera, whose envelope maximum lands on a random row), only the rows from the first one
//!    more than T/2 below the peak onward are out; the thesis's strict rule would throw away a
//!    random part of the view.
//! 3. Row-covering objects: scanning upward, a negative jump (the envelope drops by more than
//!    J within [`JUMP_SPAN`] rows) followed by a positive one marks rows covered by an
//!    object; they are out (with up to [`JUMP_SPAN`] rows either side). We treat the mirror
//!    case the same way — a positive jump followed by a negative one is a drop-off (pit, hole,
//!    stairs down) covering those rows, which the thesis notes only raises the fitting error.
//! 4. Any jump still left (an object covering rows at the bottom, which the thesis cannot
//!    locate, or a step to a lower level) splits the rows into segments; the longest one is
//!    kept. Either way the other part reads as non-ground.
//!
//! J(z) = max(2.5·T(z), 0.03·z): several thresholds, and more than the growth of far ground
//! in a forward view over [`JUMP_SPAN`] rows (≈ 40 mm/row at 4 m).

use crate::config::Threshold;

/// Which rules removed rows, for diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct Exclusions {
    /// Rows left for the fit.
    pub kept: usize,
    /// Rows removed past the peak.
    pub past_peak: usize,
    /// Rows removed as row-covering objects or drop-offs.
    pub covering: usize,
    /// Rows removed as shorter segments.
    pub segments: usize,
    /// Rows removed by the refinement after the first fit ([`crate::a2::CurveStage::fit`]).
    pub refit: usize,
}

/// Rows below the peak over which rule 2 decides whether the ground still rises into it.
pub const PEAK_SLOPE_ROWS: usize = 20;

/// Rows over which the envelope derivative of rule 3 is taken.
pub const JUMP_SPAN: usize = 4;

fn jump(th: &Threshold, z: f64) -> f64 {
    (2.5 * th.at(z)).max(0.03 * z)
}

/// Marks in `keep` the rows of `filtered` (NaN = invalid) the curve is fitted to. `order` is
/// scratch. Allocates nothing once `order` has capacity for every row.
pub fn select_rows(
    filtered: &[f64],
    th: &Threshold,
    keep: &mut [bool],
    order: &mut Vec<usize>,
) -> Exclusions {
    let n = filtered.len();
    let keep = &mut keep[..n];
    let mut ex = Exclusions::default();
    for (k, e) in keep.iter_mut().zip(filtered) {
        *k = !e.is_nan();
    }
    // Bottom-to-top order of valid rows.
    order.clear();
    order.extend((0..n).rev().filter(|&r| keep[r]));
    let diff = |order: &[usize], k: usize| filtered[order[k + 1]] - filtered[order[k]];
    // Rule 3 (applied first, so a drop-off hill is not taken for the highest peak). The
    // derivative is taken over JUMP_SPAN rows so that edges seen at an angle, which rise
    // over several rows, still count; consecutive rows over the limit form one event.
    let m = order.len();
    let mut k = 0;
    let event_at = |order: &[usize], k: usize| -> i8 {
        let j = (k + JUMP_SPAN).min(m - 1);
        let d = filtered[order[j]] - filtered[order[k]];
        let lim = jump(th, filtered[order[k]]);
        if d > lim {
            1
        } else if d < -lim {
            -1
        } else {
            0
        }
    };
    while k + 1 < m {
        let sign = event_at(order, k);
        if sign != 0 {
            let start = k;
            let mut end = k;
            while end + 1 < m - 1 && event_at(order, end + 1) == sign {
                end += 1;
            }
            // The next event of the opposite sign.
            let mut q = end + 1;
            let mut close = None;
            while q + 1 < m {
                let sq = event_at(order, q);
                if sq == -sign {
                    let mut qe = q;
                    while qe + 1 < m - 1 && event_at(order, qe + 1) == -sign {
                        qe += 1;
                    }
                    close = Some(qe);
                    break;
                }
                q += 1;
            }
            if let Some(qe) = close {
                let last = (qe + JUMP_SPAN).min(m - 1);
                for &r in &order[start + 1..=last] {
                    if keep[r] {
                        keep[r] = false;
                        ex.covering += 1;
                    }
                }
                k = last + 1;
                continue;
            }
            k = end + 1;
            continue;
        }
        k += 1;
    }
    // Rule 2: past the highest peak.
    let mut peak: Option<usize> = None;
    for (r, &e) in filtered.iter().enumerate() {
        if keep[r] && peak.is_none_or(|p| e > filtered[p]) {
            peak = Some(r);
        }
    }
    let Some(peak) = peak else {
        return ex;
    };
    // Tolerance only where the ground is locally flat at the peak (level down-facing view):
    // if the envelope still rises steeply into the peak, what lies beyond is a wall or a
    // plateau and the thesis's strict rule applies.
    let tol = 0.5 * th.at(filtered[peak]);
    let below = (peak + 1..n).filter(|&r| keep[r]).nth(PEAK_SLOPE_ROWS);
    let rising = below.is_some_and(|r| filtered[peak] - filtered[r] > tol);
    let floor = if rising {
        filtered[peak]
    } else {
        filtered[peak] - tol
    };
    let cut = if rising {
        peak.checked_sub(1)
    } else {
        (0..peak).rev().find(|&r| keep[r] && filtered[r] < floor)
    };
    if let Some(cut) = cut {
        for k in keep.iter_mut().take(cut + 1) {
            if *k {
                *k = false;
                ex.past_peak += 1;
            }
        }
    }
    // Rule 4: longest segment between remaining jumps.
    order.retain(|&r| keep[r]);
    let m = order.len();
    let (mut best_start, mut best_len) = (0, 0);
    let mut start = 0;
    for k in 0..m {
        let end_here = k + 1 == m || diff(order, k).abs() > jump(th, filtered[order[k]]);
        if end_here {
            if k + 1 - start > best_len {
                best_len = k + 1 - start;
                best_start = start;
            }
            start = k + 1;
        }
    }
    for (k, &r) in order.iter().enumerate() {
        if k < best_start || k >= best_start + best_len {
            keep[r] = false;
            ex.segments += 1;
        }
    }
    ex.kept = best_len;
    ex
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(e: &[f64]) -> (Vec<bool>, Exclusions) {
        let mut keep = vec![false; e.len()];
        let mut order = Vec::new();
        let ex = select_rows(e, &Threshold::default(), &mut keep, &mut order);
        (keep, ex)
    }

    #[test]
    fn flat_envelope_keeps_everything() {
        let e: Vec<f64> = (0..100).map(|i| 2000.0 + (i % 3) as f64 * 4.0).collect();
        let (keep, ex) = run(&e);
        assert!(keep.iter().all(|&k| k));
        assert_eq!(ex.kept, 100);
    }

    #[test]
    fn wall_past_the_peak_is_excluded() {
        // rows 0..30 a wall at 3000; rows 30..100 ground as a forward camera sees it,
        // z = 1/(1/4000 + 2.5e-6·(row − 30)) (40 mm/row at 4 m, falling to 2.4 m).
        let e: Vec<f64> = (0..100)
            .map(|i| {
                if i < 30 {
                    3000.0
                } else {
                    1.0 / (1.0 / 4000.0 + 2.5e-6 * (i - 30) as f64)
                }
            })
            .collect();
        let (keep, ex) = run(&e);
        assert!(keep[..30].iter().all(|&k| !k));
        assert!(keep[30..].iter().all(|&k| k));
        assert_eq!(ex.past_peak, 30);
    }

    #[test]
    fn row_covering_beam_is_excluded() {
        let e: Vec<f64> = (0..100)
            .map(|i| {
                if (40..50).contains(&i) {
                    1200.0
                } else {
                    2000.0
                }
            })
            .collect();
        let (keep, ex) = run(&e);
        assert!(keep[40..50].iter().all(|&k| !k));
        // The span derivative may take up to JUMP_SPAN ground rows on each side with it.
        assert!((10..=10 + 2 * JUMP_SPAN).contains(&ex.covering), "{ex:?}");
        assert!(keep[..40 - JUMP_SPAN].iter().all(|&k| k));
        assert!(keep[50 + JUMP_SPAN..].iter().all(|&k| k));
    }

    #[test]
    fn pit_rows_are_excluded() {
        let e: Vec<f64> = (0..100)
            .map(|i| {
                if (40..50).contains(&i) {
                    2600.0
                } else {
                    2000.0
                }
            })
            .collect();
        let (keep, _) = run(&e);
        assert!(keep[40..50].iter().all(|&k| !k));
        assert!(keep[..40 - JUMP_SPAN].iter().all(|&k| k));
        assert!(keep[50 + JUMP_SPAN..].iter().all(|&k| k));
    }

    #[test]
    fn bottom_object_loses_to_the_longer_ground() {
        // rows 80..100 (bottom) covered by an object at 1000, ground 2000 above.
        let e: Vec<f64> = (0..100)
            .map(|i| if i >= 80 { 1000.0 } else { 2000.0 })
            .collect();
        let (keep, ex) = run(&e);
        assert!(keep[80..].iter().all(|&k| !k));
        assert_eq!(ex.kept, 80);
    }

    #[test]
    fn nan_only() {
        let (keep, ex) = run(&[f64::NAN; 5]);
        assert!(keep.iter().all(|&k| !k));
        assert_eq!(ex.kept, 0);
    }
}
