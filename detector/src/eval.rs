//! Evaluation against label images: confusion matrix, the thesis's detection rates,
//! accuracy, ROC over a threshold sweep and its area.
//!
//! Ground is the positive class, as in the thesis's ROC (figs. 3.5–3.6): the true detection
//! rate is ground pixels detected as ground over all ground pixels; the false detection rate
//! is obstacle pixels detected as ground over all obstacle pixels. (The thesis's sentence
//! defines the false rate over ground pixels, which would make it 1 − TDR and the ROC a
//! line; we take the standard reading its curves show.) Pixels labelled unknown are not
//! scored; a labelled pixel the detector calls unknown counts as "not ground".

use crate::mask::{GROUND, OBSTACLE};

/// Pixel counts, ground = positive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct Confusion {
    /// Ground detected as ground.
    pub tp: u64,
    /// Ground not detected as ground.
    pub fn_: u64,
    /// Obstacle detected as ground.
    pub fp: u64,
    /// Obstacle not detected as ground.
    pub tn: u64,
    /// Labelled pixels the detector called unknown.
    pub unknown: u64,
}

impl Confusion {
    /// Counts `predicted` against `labels` (mask bytes, same length).
    pub fn from_masks(predicted: &[u8], labels: &[u8]) -> Self {
        let mut c = Confusion::default();
        c.add(predicted, labels);
        c
    }

    /// Adds the counts of another pair of masks.
    pub fn add(&mut self, predicted: &[u8], labels: &[u8]) {
        for (&p, &l) in predicted.iter().zip(labels) {
            let pg = p == GROUND;
            let known = p == GROUND || p == OBSTACLE;
            match l {
                GROUND => {
                    if pg {
                        self.tp += 1
                    } else {
                        self.fn_ += 1
                    }
                }
                OBSTACLE => {
                    if pg {
                        self.fp += 1
                    } else {
                        self.tn += 1
                    }
                }
                _ => continue,
            }
            if !known {
                self.unknown += 1;
            }
        }
    }

    /// True detection rate TP/(TP+FN) (NaN without ground pixels).
    pub fn true_detection_rate(&self) -> f64 {
        self.tp as f64 / (self.tp + self.fn_) as f64
    }

    /// False detection rate FP/(FP+TN) (NaN without obstacle pixels).
    pub fn false_detection_rate(&self) -> f64 {
        self.fp as f64 / (self.fp + self.tn) as f64
    }

    /// Obstacle recall TN/(FP+TN): obstacle pixels not called ground.
    pub fn obstacle_recall(&self) -> f64 {
        self.tn as f64 / (self.fp + self.tn) as f64
    }

    /// (TP+TN)/all scored pixels.
    pub fn accuracy(&self) -> f64 {
        (self.tp + self.tn) as f64 / (self.tp + self.tn + self.fp + self.fn_) as f64
    }
}

/// One ROC point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RocPoint {
    /// Threshold that produced it.
    pub threshold: f64,
    /// False detection rate (x).
    pub fdr: f64,
    /// True detection rate (y).
    pub tdr: f64,
    /// Accuracy at that threshold.
    pub accuracy: f64,
}

/// Runs `confusion_at` for every threshold and returns the ROC points in threshold order.
pub fn roc_sweep(
    thresholds: &[f64],
    mut confusion_at: impl FnMut(f64) -> Confusion,
) -> Vec<RocPoint> {
    thresholds
        .iter()
        .map(|&t| {
            let c = confusion_at(t);
            RocPoint {
                threshold: t,
                fdr: c.false_detection_rate(),
                tdr: c.true_detection_rate(),
                accuracy: c.accuracy(),
            }
        })
        .collect()
}

/// Area under the ROC by the trapezoid rule over the points sorted by FDR, closed with
/// (0, 0) and (1, 1). Points with NaN rates are skipped.
pub fn auc(points: &[RocPoint]) -> f64 {
    let mut pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.fdr.is_finite() && p.tdr.is_finite())
        .map(|p| (p.fdr, p.tdr))
        .collect();
    pts.push((0.0, 0.0));
    pts.push((1.0, 1.0));
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.windows(2)
        .map(|w| (w[1].0 - w[0].0) * (w[1].1 + w[0].1) / 2.0)
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mask::UNKNOWN;

    #[test]
    fn counts_and_rates() {
        let labels = [GROUND, GROUND, GROUND, GROUND, OBSTACLE, OBSTACLE, UNKNOWN];
        let pred = [GROUND, GROUND, GROUND, UNKNOWN, GROUND, OBSTACLE, GROUND];
        let c = Confusion::from_masks(&pred, &labels);
        assert_eq!(
            c,
            Confusion {
                tp: 3,
                fn_: 1,
                fp: 1,
                tn: 1,
                unknown: 1
            }
        );
        assert_eq!(c.true_detection_rate(), 0.75);
        assert_eq!(c.false_detection_rate(), 0.5);
        assert!((c.accuracy() - 4.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn auc_of_perfect_diagonal_and_step() {
        let p = |fdr, tdr| RocPoint {
            threshold: 0.0,
            fdr,
            tdr,
            accuracy: 0.0,
        };
        assert!((auc(&[p(0.0, 1.0)]) - 1.0).abs() < 1e-12);
        assert!((auc(&[p(0.5, 0.5)]) - 0.5).abs() < 1e-12);
        assert!((auc(&[p(0.2, 0.8)]) - (0.2 * 0.4 + 0.8 * 0.9)).abs() < 1e-12);
    }
}
