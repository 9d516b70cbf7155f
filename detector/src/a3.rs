//! A3, pitch and roll compensated (thesis 3.1.2, eq. 3.2): the rotation θ in
//! {−30°, −28°, …, +30°} that maximises Σ_r max_i h_r(i, D_θ) is undone before A2.
//!
//! The score is computed on every second row and column (a quarter of the pixels): the row
//! histograms of a 640×480 frame still hold up to 400 samples per row, and the search costs
//! a quarter as much.

use crate::config::DetectorConfig;
use crate::frame::DepthFrame;
use crate::roll::{angles, RollScorer};

/// Sampling stride of the A3 score.
pub const STRIDE: usize = 2;

/// The A3 roll estimate, degrees (from the configured set; 0 when the frame has no reading).
pub fn search_roll(scorer: &mut RollScorer, frame: &DepthFrame<'_>, cfg: &DetectorConfig) -> f64 {
    scorer.prepare(frame, STRIDE, cfg.histogram_bin_mm, cfg.max_depth_mm);
    if scorer.samples() == 0 {
        return 0.0;
    }
    let max = cfg.a3_max_deg.abs();
    scorer
        .best_of(angles(-max, max, cfg.a3_step_deg))
        .map_or(0.0, |(deg, _)| deg)
}
