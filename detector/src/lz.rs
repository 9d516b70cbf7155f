//! Landing-zone preprocessing (thesis chapter 4) for a down-facing camera: the roll search
//! over ±90° and the flip rule, or — the thesis's proposed future work — the same rotation
//! and flip computed directly from the autopilot's roll and pitch.
//!
//! Search, coarse to fine: every 6° over [−90°, 90°) on an 8-pixel grid, then every 1°
//! within ±5° of the best on a 4-pixel grid, then the vertex of a parabola through the best
//! and its neighbours. The flip (eq. 4.1) is decided after the
//! search from the full-resolution envelope, in [`crate::Detector`].

use crate::config::{Attitude, DetectorConfig};
use crate::frame::{DepthFrame, Intrinsics};
use crate::roll::{angles, RollScorer};
use crate::rotate::RowMap;

/// Sampling stride of the coarse search (1/64 of the pixels: 4800 at 640×480).
pub const COARSE_STRIDE: usize = 8;
/// Sampling stride of the fine search (1/16 of the pixels).
pub const FINE_STRIDE: usize = 4;

/// The LZ roll estimate, degrees in [−90, 90).
pub fn search_roll(scorer: &mut RollScorer, frame: &DepthFrame<'_>, cfg: &DetectorConfig) -> f64 {
    scorer.prepare(frame, COARSE_STRIDE, cfg.histogram_bin_mm, cfg.max_depth_mm);
    if scorer.samples() == 0 {
        return 0.0;
    }
    let coarse = scorer
        .best_of(angles(-90.0, 84.0, 6.0))
        .map_or(0.0, |b| b.0);
    scorer.prepare(frame, FINE_STRIDE, cfg.histogram_bin_mm, cfg.max_depth_mm);
    let fine = scorer
        .best_of(angles(coarse - 5.0, coarse + 5.0, 1.0))
        .map_or(coarse, |b| b.0);
    wrap(scorer.refine(fine, 1.0))
}

/// Wraps degrees into [−90, 90).
pub fn wrap(deg: f64) -> f64 {
    let mut d = (deg + 90.0).rem_euclid(180.0) - 90.0;
    if d >= 90.0 {
        d -= 180.0;
    }
    d
}

/// The rows and flip that the attitude implies, with no search: ground depth falls along
/// (n_x/f_x, n_y/f_y) in the image, n being world down in camera coordinates; rows are taken
/// across that direction and flipped when it points up the image. A level camera (tilt below
/// 0.01°) keeps plain rows.
pub fn attitude_map(att: &Attitude, k: &Intrinsics, width: usize, height: usize) -> RowMap {
    let n = att.down_in_camera();
    let (gx, gy) = (n[0] / k.fx, n[1] / k.fy);
    let norm = (gx * gx + gy * gy).sqrt();
    if !norm.is_finite() || norm * k.fx.min(k.fy) < 1.7e-4 {
        return RowMap::identity(width, height);
    }
    let (gx, gy) = (gx / norm, gy / norm);
    let (theta, flipped) = if gy >= 0.0 {
        ((-gx).atan2(gy), false)
    } else {
        (gx.atan2(-gy), true)
    };
    RowMap::new(theta, flipped, width, height, k.cx, k.cy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_range() {
        assert_eq!(wrap(-95.0), 85.0);
        assert_eq!(wrap(90.0), -90.0);
        assert_eq!(wrap(12.5), 12.5);
    }

    #[test]
    fn attitude_directions() {
        let k = Intrinsics::kinect_640x480();
        // Level: plain rows.
        assert!(attitude_map(&Attitude::default(), &k, 640, 480).is_identity());
        // Nose up: world down leans toward image +y (body backward): rows, no flip.
        let m = attitude_map(&Attitude::from_degrees(0.0, 10.0), &k, 640, 480);
        assert!(m.theta().abs() < 1e-12 && !m.flipped());
        // Nose down: flipped.
        let m = attitude_map(&Attitude::from_degrees(0.0, -10.0), &k, 640, 480);
        assert!(m.theta().abs() < 1e-12 && m.flipped());
        // Right wing down: world down leans toward image +x: rows are columns.
        let m = attitude_map(&Attitude::from_degrees(10.0, 0.0), &k, 640, 480);
        assert!((m.theta().abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }
}
