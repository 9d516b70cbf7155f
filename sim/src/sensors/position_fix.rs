//! Position fix in the style of motion capture or optical flow + rangefinder fusion: position
//! and velocity with white noise, at a fixed rate, delivered after a latency, with random
//! dropouts.
//!
//! A measurement is taken at every rate tick (`measured_at_s`); with probability
//! `dropout_probability` it is lost; otherwise it is queued and delivered by the first
//! [`super::SensorSuite::sample`] at or after `measured_at_s + latency_s`. When several become
//! due at once the newest is delivered. Draws come from the
//! [`crate::rng::stream::POSITION_FIX`] stream.

use std::collections::VecDeque;

use glam::DVec3;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{normal3, Schedule, SensorError};

/// Position fix parameters. `Default`: a 50 Hz external fix, 2 cm noise, 40 ms latency.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PositionFixConfig {
    /// Measurement rate, Hz.
    pub rate_hz: f64,
    /// Delay from measurement to delivery, s.
    pub latency_s: f64,
    /// Position white noise standard deviation per axis, m.
    pub position_noise_m: f64,
    /// Velocity white noise standard deviation per axis, m/s.
    pub velocity_noise_mps: f64,
    /// Probability that a measurement is lost, 0..1.
    pub dropout_probability: f64,
}

impl Default for PositionFixConfig {
    fn default() -> Self {
        PositionFixConfig {
            rate_hz: 50.0,
            latency_s: 0.04,
            position_noise_m: 0.02,
            velocity_noise_mps: 0.05,
            dropout_probability: 0.01,
        }
    }
}

impl PositionFixConfig {
    /// No noise and no dropouts; same rate and latency.
    pub fn ideal() -> Self {
        PositionFixConfig {
            position_noise_m: 0.0,
            velocity_noise_mps: 0.0,
            dropout_probability: 0.0,
            ..PositionFixConfig::default()
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), SensorError> {
        let p = "position_fix";
        super::check(p, "rate_hz", self.rate_hz, 0.1, 400.0)?;
        super::check(p, "latency_s", self.latency_s, 0.0, 10.0)?;
        super::check(p, "position_noise_m", self.position_noise_m, 0.0, 100.0)?;
        super::check(p, "velocity_noise_mps", self.velocity_noise_mps, 0.0, 100.0)?;
        super::check(p, "dropout_probability", self.dropout_probability, 0.0, 1.0)
    }
}

/// One delivered fix.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PositionFix {
    /// Position, world ENU, m.
    pub position_m: DVec3,
    /// Velocity, world ENU, m/s.
    pub velocity_mps: DVec3,
    /// When the measurement was taken, s (earlier than delivery by the latency).
    pub measured_at_s: f64,
}

/// The position-fix model.
#[derive(Debug, Clone)]
pub struct PositionFixSensor {
    config: PositionFixConfig,
    schedule: Schedule,
    pending: VecDeque<PositionFix>,
    rng: ChaCha8Rng,
}

impl PositionFixSensor {
    /// A new sensor drawing from `rng`.
    pub fn new(config: &PositionFixConfig, rng: ChaCha8Rng) -> PositionFixSensor {
        let depth = (config.latency_s * config.rate_hz).ceil() as usize + 2;
        PositionFixSensor {
            config: config.clone(),
            schedule: Schedule::new(config.rate_hz),
            pending: VecDeque::with_capacity(depth.min(4096)),
            rng,
        }
    }

    /// Measures if due at `time_s` and returns the newest fix whose delivery time has come.
    pub fn sample(&mut self, time_s: f64, position: DVec3, velocity: DVec3) -> Option<PositionFix> {
        let c = &self.config;
        if self.schedule.due(time_s) {
            let dropped =
                c.dropout_probability > 0.0 && self.rng.random::<f64>() < c.dropout_probability;
            if !dropped {
                let mut p = position;
                let mut v = velocity;
                if c.position_noise_m > 0.0 {
                    p += normal3(&mut self.rng) * c.position_noise_m;
                }
                if c.velocity_noise_mps > 0.0 {
                    v += normal3(&mut self.rng) * c.velocity_noise_mps;
                }
                self.pending.push_back(PositionFix {
                    position_m: p,
                    velocity_mps: v,
                    measured_at_s: time_s,
                });
            }
        }
        let mut out = None;
        while let Some(f) = self.pending.front() {
            if f.measured_at_s + self.config.latency_s <= time_s + 1e-9 {
                out = self.pending.pop_front();
            } else {
                break;
            }
        }
        out
    }
}
