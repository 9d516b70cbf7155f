//! Frame-level faults: dropped frames (in bursts), stale re-deliveries and delivery latency.
//!
//! Decisions are drawn in capture order from the seeded sequential stream
//! [`crate::rng::stream::KINECT_FRAMES`], a fixed number of draws per capture, so the fault
//! sequence of a seed never depends on anything else.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::KinectError;
use crate::rng::{stream, stream_rng};

/// Frame-level fault parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrameFaults {
    /// Apply frame faults (off: every frame arrives at its capture time).
    pub enabled: bool,
    /// Probability that a capture starts a burst of dropped frames.
    pub drop_probability: f64,
    /// Longest burst of consecutive dropped frames; a burst's length is uniform in
    /// 1..=max_burst_frames.
    pub max_burst_frames: u32,
    /// Probability that a capture re-delivers the previous frame's data (flagged stale).
    pub stale_probability: f64,
    /// Mean delivery latency after the shutter, seconds.
    pub latency_s: f64,
    /// Latency jitter, seconds: the latency is uniform in `latency_s ± latency_jitter_s`.
    /// Delivery order is preserved (a frame never arrives before the previous one).
    pub latency_jitter_s: f64,
}

impl Default for FrameFaults {
    fn default() -> Self {
        FrameFaults {
            enabled: true,
            drop_probability: 0.01,
            max_burst_frames: 3,
            stale_probability: 0.005,
            latency_s: 0.045,
            latency_jitter_s: 0.005,
        }
    }
}

impl FrameFaults {
    /// No faults, no latency.
    pub fn off() -> Self {
        FrameFaults {
            enabled: false,
            ..FrameFaults::default()
        }
    }

    /// Checks every parameter; the error names the field.
    pub fn validate(&self) -> Result<(), KinectError> {
        let e = |f: &str, m: &str| KinectError::Config {
            field: format!("faults.{f}"),
            message: m.to_string(),
        };
        let prob = |v: f64| v.is_finite() && (0.0..=1.0).contains(&v);
        if !prob(self.drop_probability) {
            return Err(e("drop_probability", "expected a probability in [0, 1]"));
        }
        if self.max_burst_frames == 0 {
            return Err(e("max_burst_frames", "expected at least 1"));
        }
        if !prob(self.stale_probability) {
            return Err(e("stale_probability", "expected a probability in [0, 1]"));
        }
        if !(self.latency_s.is_finite() && (0.0..=10.0).contains(&self.latency_s)) {
            return Err(e("latency_s", "expected 0..=10 s"));
        }
        if !(self.latency_jitter_s.is_finite()
            && self.latency_jitter_s >= 0.0
            && self.latency_jitter_s <= self.latency_s)
        {
            return Err(e("latency_jitter_s", "expected 0..=latency_s"));
        }
        Ok(())
    }
}

/// What happens to one capture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fate {
    /// The frame never arrives.
    Dropped,
    /// The previous frame's data arrives again, flagged stale, at `delivered_s`.
    Stale {
        /// Delivery time, seconds.
        delivered_s: f64,
    },
    /// The frame arrives at `delivered_s`.
    Delivered {
        /// Delivery time, seconds.
        delivered_s: f64,
    },
}

/// The fault process: decides each capture's fate, in capture order.
#[derive(Debug, Clone)]
pub struct FaultProcess {
    cfg: FrameFaults,
    rng: ChaCha8Rng,
    burst_left: u32,
    last_delivery_s: f64,
}

impl FaultProcess {
    /// A process for `cfg` seeded with `seed`.
    pub fn new(cfg: &FrameFaults, seed: u64) -> Self {
        FaultProcess {
            cfg: cfg.clone(),
            rng: stream_rng(seed, stream::KINECT_FRAMES),
            burst_left: 0,
            last_delivery_s: f64::NEG_INFINITY,
        }
    }

    /// The fate of the capture at `capture_s`. `have_previous`: whether a previous frame
    /// exists to re-deliver.
    pub fn next(&mut self, capture_s: f64, have_previous: bool) -> Fate {
        if !self.cfg.enabled {
            return Fate::Delivered {
                delivered_s: capture_s,
            };
        }
        // Always four draws, so the stream stays aligned whatever happens.
        let u_drop: f64 = self.rng.random();
        let u_burst: f64 = self.rng.random();
        let u_stale: f64 = self.rng.random();
        let u_lat: f64 = self.rng.random();
        if self.burst_left > 0 {
            self.burst_left -= 1;
            return Fate::Dropped;
        }
        if u_drop < self.cfg.drop_probability {
            let len = 1
                + ((u_burst * self.cfg.max_burst_frames as f64) as u32)
                    .min(self.cfg.max_burst_frames - 1);
            self.burst_left = len - 1;
            return Fate::Dropped;
        }
        let latency = self.cfg.latency_s + self.cfg.latency_jitter_s * (2.0 * u_lat - 1.0);
        let delivered_s = (capture_s + latency.max(0.0)).max(self.last_delivery_s);
        self.last_delivery_s = delivered_s;
        if have_previous && u_stale < self.cfg.stale_probability {
            Fate::Stale { delivered_s }
        } else {
            Fate::Delivered { delivered_s }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drop_rate_and_bursts() {
        let cfg = FrameFaults {
            drop_probability: 0.1,
            max_burst_frames: 1,
            stale_probability: 0.0,
            ..FrameFaults::default()
        };
        let mut p = FaultProcess::new(&cfg, 3);
        let n = 20_000;
        let drops = (0..n)
            .filter(|&k| matches!(p.next(k as f64 / 30.0, true), Fate::Dropped))
            .count();
        let frac = drops as f64 / n as f64;
        assert!((frac - 0.1).abs() < 0.01, "{frac}");
    }

    #[test]
    fn latency_within_bounds_and_ordered() {
        let cfg = FrameFaults {
            drop_probability: 0.0,
            stale_probability: 0.0,
            latency_s: 0.05,
            latency_jitter_s: 0.02,
            ..FrameFaults::default()
        };
        let mut p = FaultProcess::new(&cfg, 1);
        let mut last = f64::NEG_INFINITY;
        for k in 0..1000 {
            let t = k as f64 / 30.0;
            match p.next(t, true) {
                Fate::Delivered { delivered_s } => {
                    assert!(delivered_s >= t + 0.03 - 1e-12 && delivered_s <= t + 0.07 + 1e-12);
                    assert!(delivered_s >= last);
                    last = delivered_s;
                }
                other => panic!("unexpected {other:?}"),
            }
        }
    }
}
