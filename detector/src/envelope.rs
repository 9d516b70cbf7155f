//! The depth envelope E(r) = max over row r (eq. 3.3), its median filter, and the envelope
//! slope sum S (eq. 4.1) behind the flip rule.

use crate::frame::DepthFrame;
use crate::rotate::RowMap;

/// Fills `env[r]` with the largest valid reading (0 < D ≤ `max_mm`) of row `r` of `map`
/// (0 when the row has none) and `count[r]` with its number of valid readings. Plain rows use
/// every pixel; rotated rows every second pixel of every second image row. Both slices
/// must hold `map.rows()` entries.
pub fn row_envelope(
    frame: &DepthFrame<'_>,
    map: &RowMap,
    max_mm: u16,
    env: &mut [u16],
    count: &mut [u32],
) {
    let rows = map.rows();
    let env = &mut env[..rows];
    let count = &mut count[..rows];
    env.fill(0);
    count.fill(0);
    if map.is_identity() {
        for (v, (e, n)) in env
            .iter_mut()
            .zip(count.iter_mut())
            .enumerate()
            .take(frame.height())
        {
            let mut m = 0u16;
            let mut c = 0u32;
            for &d in frame.row(v) {
                let ok = d != 0 && d <= max_mm;
                m = m.max(if ok { d } else { 0 });
                c += ok as u32;
            }
            *e = m;
            *n = c;
        }
        return;
    }
    // Rotated rows: every second image row and column (each rotated row still collects
    // up to ~200 readings; a quarter of the memory traffic).
    let last = rows - 1;
    for v in (0..frame.height()).step_by(2) {
        let (start, step) = map.fixed_point_row(v);
        let mut acc = start;
        let step2 = 2 * step;
        for &d in frame.row(v).iter().step_by(2) {
            let r = ((acc.max(0) >> 16) as usize).min(last);
            acc += step2;
            if d != 0 && d <= max_mm {
                env[r] = env[r].max(d);
                count[r] += 1;
            }
        }
    }
}

/// Median filter of the envelope over a window of `window` rows (made odd), using only rows
/// with at least `min_count` readings; rows without such a reading, or whose window holds
/// none, become NaN (excluded). `out` must hold `env.len()` entries.
pub fn median_filter(env: &[u16], count: &[u32], min_count: u32, window: usize, out: &mut [f64]) {
    let n = env.len();
    let half = window.max(1) / 2;
    let mut buf = [0u16; 64];
    let half = half.min(31);
    for r in 0..n {
        if count[r] < min_count || env[r] == 0 {
            out[r] = f64::NAN;
            continue;
        }
        let lo = r.saturating_sub(half);
        let hi = (r + half).min(n - 1);
        let mut k = 0;
        for i in lo..=hi {
            if count[i] >= min_count && env[i] != 0 {
                // insertion sort
                let x = env[i];
                let mut j = k;
                while j > 0 && buf[j - 1] > x {
                    buf[j] = buf[j - 1];
                    j -= 1;
                }
                buf[j] = x;
                k += 1;
            }
        }
        out[r] = if k % 2 == 1 {
            f64::from(buf[k / 2])
        } else {
            0.5 * (f64::from(buf[k / 2 - 1]) + f64::from(buf[k / 2]))
        };
    }
}

/// S = Σ dE/dr over neighbouring valid rows of the filtered envelope (NaN = invalid), with r
/// the row index from top to bottom. S > 0 means the ground gets farther toward the bottom of
/// the image, which the chapter-3 model (depth rising toward the top) cannot fit: flip.
pub fn slope_sum(filtered: &[f64]) -> f64 {
    let mut s = 0.0;
    let mut prev: Option<f64> = None;
    for &e in filtered {
        if e.is_nan() {
            continue;
        }
        if let Some(p) = prev {
            s += e - p;
        }
        prev = Some(e);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Intrinsics;

    #[test]
    fn envelope_is_the_row_maximum_of_valid_readings() {
        let data = [0, 7000, 1200, 900, 3000, 0, 0, 0];
        let f = DepthFrame::new(&data, 4, 2, Intrinsics::kinect_scaled(4, 2)).unwrap();
        let mut env = [0u16; 2];
        let mut cnt = [0u32; 2];
        row_envelope(&f, &RowMap::identity(4, 2), 5000, &mut env, &mut cnt);
        assert_eq!(env, [1200, 3000]);
        assert_eq!(cnt, [2, 1]);
    }

    #[test]
    fn rotated_envelope_of_a_quarter_turn_is_the_column_maximum() {
        let data = [1, 2, 3, 4, 5, 6];
        let f = DepthFrame::new(&data, 3, 2, Intrinsics::kinect_scaled(3, 2)).unwrap();
        let m = RowMap::new(std::f64::consts::FRAC_PI_2, false, 3, 2, 1.0, 0.5);
        let mut env = [0u16; 3];
        let mut cnt = [0u32; 3];
        row_envelope(&f, &m, 5000, &mut env, &mut cnt);
        // Row 0 is the rightmost column; rotated rows sample every second row and column,
        // so only image row 0, columns 0 and 2, are read.
        assert_eq!(env, [3, 0, 1]);
        assert_eq!(cnt, [1, 0, 1]);
    }

    #[test]
    fn median_removes_a_spike_and_keeps_a_step() {
        let env = [100u16, 100, 900, 100, 100, 500, 500, 500, 500];
        let cnt = [10u32; 9];
        let mut out = [0.0; 9];
        median_filter(&env, &cnt, 1, 3, &mut out);
        assert_eq!(out[2], 100.0);
        assert_eq!(out[4], 100.0);
        assert_eq!(out[5], 500.0);
    }

    #[test]
    fn slope_sum_sign() {
        assert!(slope_sum(&[1.0, f64::NAN, 2.0, 3.0]) > 0.0);
        assert!(slope_sum(&[3.0, 2.0, f64::NAN]) < 0.0);
    }
}
