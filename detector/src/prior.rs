//! The camera height prior: with the camera's height above the ground known (the flight
//! controller's height above its take-off point, or a tape measure), a down-facing frame whose
//! largest plane is an elevated surface — a table top, a platform, a desk filling the view —
//! or the lower floor of a drop-off is no longer taken for the ground.
//!
//! After the method has classified the frame, a plane is fitted (least squares on a grid of
//! the ground pixels' back-projected points) and its distance D from the camera compared with
//! the prior H. When D < H − [`ELEVATED_M`] the "ground" is a surface at least that far above
//! the floor (and when D > H + [`ELEVATED_M`] the floor of a drop-off below it): the floor is
//! looked for at the prior's height along the plane's normal (readings
//! within [`SEARCH_M`] of H; their median distance is the floor), and every reading is
//! relabelled: ground within the detector's threshold T(z) of the floor, obstacle otherwise.
//! With no floor in view, every reading is an obstacle. When the fitted plane agrees with the
//! prior the mask is left as the method made it.

use crate::classify::Counts;
use crate::config::DetectorConfig;
use crate::frame::DepthFrame;
use crate::mask::{GROUND, OBSTACLE};
use nalgebra::{Matrix3, Vector3};

/// A fitted ground this much nearer (or farther) than the prior is not the floor, m. 10 cm: four
/// times the ground threshold at 2 m, well under the 25 cm of the lowest platform to catch,
/// and above the few centimetres a flight controller's height estimate is off by.
pub const ELEVATED_M: f64 = 0.1;
/// The floor is looked for this far either side of the prior, m (the prior's own error).
pub const SEARCH_M: f64 = 0.15;
/// Pixels sampled per row and column for the plane fit and the floor search.
const STRIDE: usize = 4;

fn point(frame: &DepthFrame<'_>, u: usize, v: usize, d: u16) -> Vector3<f64> {
    let p = frame
        .intrinsics()
        .back_project(u as f64, v as f64, f64::from(d) * 1e-3);
    Vector3::new(p[0], p[1], p[2])
}

/// The plane Z = aX + bY + c through the ground pixels of `mask`, as (unit normal n, distance
/// D) with n·P = D for points P on it; `None` with too few ground pixels or a degenerate fit.
fn ground_plane(frame: &DepthFrame<'_>, mask: &[u8], max_mm: u16) -> Option<(Vector3<f64>, f64)> {
    let (w, h) = (frame.width(), frame.height());
    let mut ata = Matrix3::<f64>::zeros();
    let mut atb = Vector3::<f64>::zeros();
    let mut n = 0usize;
    for v in (0..h).step_by(STRIDE) {
        let row = frame.row(v);
        for u in (0..w).step_by(STRIDE) {
            let d = row[u];
            if d == 0 || d > max_mm || mask[v * w + u] != GROUND {
                continue;
            }
            let p = point(frame, u, v, d);
            let a = Vector3::new(p.x, p.y, 1.0);
            ata += a * a.transpose();
            atb += a * p.z;
            n += 1;
        }
    }
    if n < 16 {
        return None;
    }
    let x = ata.lu().solve(&atb)?;
    let normal = Vector3::new(-x[0], -x[1], 1.0);
    let len = normal.norm();
    let d = x[2] / len;
    (d.is_finite() && d > 0.0).then(|| (normal / len, d))
}

/// Applies the prior `height_m` to `mask` (see the module doc); returns the new counts when
/// it relabelled the frame. `near_floor` is a reused buffer.
pub(crate) fn apply(
    frame: &DepthFrame<'_>,
    mask: &mut [u8],
    cfg: &DetectorConfig,
    height_m: f64,
    near_floor: &mut Vec<f64>,
) -> Option<Counts> {
    let max = cfg.max_depth_mm;
    let (normal, d) = ground_plane(frame, mask, max)?;
    if (d - height_m).abs() < ELEVATED_M {
        return None;
    }
    let (w, h) = (frame.width(), frame.height());
    near_floor.clear();
    for v in (0..h).step_by(STRIDE) {
        let row = frame.row(v);
        for u in (0..w).step_by(STRIDE) {
            let r = row[u];
            if r == 0 || r > max {
                continue;
            }
            let along = normal.dot(&point(frame, u, v, r));
            if (along - height_m).abs() <= SEARCH_M {
                near_floor.push(along);
            }
        }
    }
    let floor = if near_floor.len() * STRIDE * STRIDE >= cfg.min_valid_pixels {
        let mid = near_floor.len() / 2;
        let (_, m, _) = near_floor.select_nth_unstable_by(mid, f64::total_cmp);
        Some(*m)
    } else {
        None
    };
    let mut counts = Counts::default();
    for v in 0..h {
        let row = frame.row(v);
        for u in 0..w {
            let r = row[u];
            if r == 0 || r > max {
                continue;
            }
            counts.valid += 1;
            let ground = floor.is_some_and(|f| {
                let along = normal.dot(&point(frame, u, v, r));
                (along - f).abs() * 1e3 <= cfg.threshold.at(f64::from(r))
            });
            mask[v * w + u] = if ground { GROUND } else { OBSTACLE };
            counts.obstacle += usize::from(!ground);
        }
    }
    Some(counts)
}
