//! Obstacle size filter (connected components in metric units) and the verdict for a view.
//!
//! A connected group of obstacle pixels (8-connected) is an obstacle when its metric area,
//! Σ (D/f_x)·(D/f_y) over its pixels, reaches half the area of a square of the minimum size
//! (0.5·(5 cm)² = 12.5 cm² by default). Half, so an object whose edge pixels are lost to
//! dropouts and disparity steps still counts; an isolated noise pixel at 2 m covers 0.12 cm²,
//! so a noise cluster would need about a hundred adjacent outliers to pass.

use crate::frame::DepthFrame;
use crate::mask::OBSTACLE;

/// The verdict for the whole view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// No obstacle of the minimum size in view (the thesis's rule for a safe zone).
    Safe,
    /// At least one obstacle of the minimum size.
    Unsafe,
    /// Too few readings or an untrustworthy fit.
    Unknown,
}

/// Why the verdict is what it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    /// No obstacle found.
    Clear,
    /// An obstacle of the minimum size found.
    Obstacle,
    /// Fewer valid readings than the configured fraction.
    TooFewReadings,
    /// No ground model could be fitted.
    FitFailed,
    /// The fit's RMS error is above the trusted limit.
    FitUntrusted,
    /// `lz-attitude` was given a roll or pitch that is not a finite number: nothing is judged.
    InvalidAttitude,
}

/// Index of the first OBSTACLE byte of `row` at or after `u` (row length when none),
/// skipping 16-byte blocks that hold none.
fn next_obstacle(row: &[u8], mut u: usize) -> usize {
    while u + 16 <= row.len() {
        let block: &[u8; 16] = match row[u..u + 16].try_into() {
            Ok(b) => b,
            Err(_) => break,
        };
        if block
            .iter()
            .fold(0u8, |acc, &b| acc | (b == OBSTACLE) as u8)
            != 0
        {
            break;
        }
        u += 16;
    }
    while u < row.len() && row[u] != OBSTACLE {
        u += 1;
    }
    u
}

/// Index just past the run of OBSTACLE bytes starting at `u`, skipping 16-byte blocks that
/// are all obstacle.
fn run_end(row: &[u8], mut u: usize) -> usize {
    while u + 16 <= row.len() {
        let block: &[u8; 16] = match row[u..u + 16].try_into() {
            Ok(b) => b,
            Err(_) => break,
        };
        if block
            .iter()
            .fold(0u8, |acc, &b| acc | (b != OBSTACLE) as u8)
            != 0
        {
            break;
        }
        u += 16;
    }
    while u < row.len() && row[u] == OBSTACLE {
        u += 1;
    }
    u
}

/// One horizontal run of obstacle pixels.
#[derive(Debug, Clone, Copy)]
struct Run {
    v: u32,
    u0: u32,
    u1: u32,
    label: u32,
}

/// Connected components of obstacle pixels; buffers are reused frame to frame.
#[derive(Debug, Default, Clone)]
pub struct Components {
    runs: Vec<Run>,
    parent: Vec<u32>,
    area: Vec<f64>,
    significant: Vec<bool>,
    /// Number of components at or above the size limit.
    pub count: usize,
    /// Area of the largest component, m².
    pub largest_m2: f64,
}

impl Components {
    fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[x as usize];
            self.parent[x as usize] = self.parent[p as usize];
            x = p;
        }
        x
    }

    fn union(&mut self, a: u32, b: u32) -> u32 {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.parent[hi as usize] = lo;
            lo
        } else {
            ra
        }
    }

    /// Labels the obstacle pixels of `mask` and keeps those of at least `min_area_m2`.
    pub fn label(&mut self, frame: &DepthFrame<'_>, mask: &[u8], min_area_m2: f64) {
        self.runs.clear();
        self.parent.clear();
        self.area.clear();
        let w = frame.width();
        let k = frame.intrinsics();
        let px_area = 1e-6 / (k.fx * k.fy);
        let mut prev_start = 0usize;
        for v in 0..frame.height() {
            let mrow = &mask[v * w..(v + 1) * w];
            let drow = frame.row(v);
            let cur_start = self.runs.len();
            let mut u = 0usize;
            while u < w {
                u = next_obstacle(mrow, u);
                if u >= w {
                    break;
                }
                let u0 = u;
                u = run_end(mrow, u);
                let a = drow[u0..u]
                    .iter()
                    .map(|&d| u64::from(u32::from(d) * u32::from(d)))
                    .sum::<u64>() as f64;
                let label = self.parent.len() as u32;
                self.parent.push(label);
                self.area.push(a * px_area);
                self.runs.push(Run {
                    v: v as u32,
                    u0: u0 as u32,
                    u1: (u - 1) as u32,
                    label,
                });
            }
            // Union with overlapping runs of the previous row (8-connectivity).
            let mut p = prev_start;
            for i in cur_start..self.runs.len() {
                let r = self.runs[i];
                while p < cur_start && self.runs[p].u1 + 1 < r.u0 {
                    p += 1;
                }
                let mut q = p;
                while q < cur_start && self.runs[q].u0 <= r.u1 + 1 {
                    let l = self.runs[q].label;
                    self.union(l, r.label);
                    q += 1;
                }
            }
            prev_start = cur_start;
        }
        // Sum areas into roots.
        for l in 0..self.parent.len() as u32 {
            let r = self.find(l);
            if r != l {
                let a = self.area[l as usize];
                self.area[r as usize] += a;
                self.area[l as usize] = 0.0;
            }
        }
        self.significant.clear();
        self.significant.resize(self.parent.len(), false);
        self.count = 0;
        self.largest_m2 = 0.0;
        for l in 0..self.parent.len() {
            if self.parent[l] as usize == l {
                let a = self.area[l];
                self.largest_m2 = self.largest_m2.max(a);
                if a >= min_area_m2 {
                    self.significant[l] = true;
                    self.count += 1;
                }
            }
        }
    }

    /// Calls `f(v, u0, u1)` for every run of a component at or above the size limit.
    pub fn for_each_significant_run(&mut self, mut f: impl FnMut(usize, usize, usize)) {
        for i in 0..self.runs.len() {
            let r = self.runs[i];
            let root = self.find(r.label);
            if self.significant[root as usize] {
                f(r.v as usize, r.u0 as usize, r.u1 as usize);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Intrinsics;
    use crate::mask::GROUND;

    #[test]
    fn a_u_shape_is_one_component_and_noise_is_ignored() {
        let (w, h) = (20usize, 10usize);
        let mut mask = vec![GROUND; w * h];
        for v in 0..8 {
            mask[v * w + 2] = OBSTACLE;
            mask[v * w + 6] = OBSTACLE;
        }
        for u in 2..=6 {
            mask[7 * w + u] = OBSTACLE;
        }
        mask[15] = OBSTACLE; // isolated pixel
        let data = vec![2000u16; w * h];
        let k = Intrinsics {
            fx: 10.0,
            fy: 10.0,
            cx: 10.0,
            cy: 5.0,
        };
        let f = DepthFrame::new(&data, w, h, k).unwrap();
        let mut c = Components::default();
        // Each pixel is (2000/10 mm)² = 0.04 m²; the U has 8+8+3 = 19 pixels.
        c.label(&f, &mask, 0.1);
        assert_eq!(c.count, 1);
        assert!((c.largest_m2 - 19.0 * 0.04).abs() < 1e-9);
        let mut px = 0;
        c.for_each_significant_run(|_, u0, u1| px += u1 - u0 + 1);
        assert_eq!(px, 19);
    }

    #[test]
    fn diagonal_neighbours_join() {
        let (w, h) = (4usize, 4usize);
        let mut mask = vec![GROUND; w * h];
        for i in 0..4 {
            mask[i * w + i] = OBSTACLE;
        }
        let data = vec![1000u16; w * h];
        let f = DepthFrame::new(
            &data,
            w,
            h,
            Intrinsics {
                fx: 1.0,
                fy: 1.0,
                cx: 0.0,
                cy: 0.0,
            },
        )
        .unwrap();
        let mut c = Components::default();
        c.label(&f, &mask, 0.0);
        assert_eq!(c.count, 1);
    }
}
