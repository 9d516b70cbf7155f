//! Downward rangefinder like the thesis's Maxbotix LV-MaxSonar-EZ0: distance along body −z
//! from the centre of mass to the static geometry, 0.15–6 m, with white noise, updated at its
//! own rate and held between updates.
//!
//! reading = d + σ·n, d from [`crate::plant::Plant::ray_cast`] along R·(0, 0, −1); outside
//! [min_m, max_m] (or no hit) the reading is `None`. Draws come from the
//! [`crate::rng::stream::RANGEFINDER`] stream.

use glam::DVec3;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::{Schedule, SensorError};
use crate::plant::Plant;

/// Rangefinder parameters. `Default`: LV-MaxSonar-EZ0, 20 Hz, 1 cm noise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RangefinderConfig {
    /// Update rate, Hz (the reading is held between updates).
    pub rate_hz: f64,
    /// Shortest reported distance, m.
    pub min_m: f64,
    /// Longest reported distance, m.
    pub max_m: f64,
    /// White noise standard deviation, m.
    pub noise_m: f64,
}

impl Default for RangefinderConfig {
    fn default() -> Self {
        RangefinderConfig {
            rate_hz: 20.0,
            min_m: 0.15,
            max_m: 6.0,
            noise_m: 0.01,
        }
    }
}

impl RangefinderConfig {
    /// No noise; same rate and range.
    pub fn ideal() -> Self {
        RangefinderConfig {
            noise_m: 0.0,
            ..RangefinderConfig::default()
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), SensorError> {
        let p = "rangefinder";
        super::check(p, "rate_hz", self.rate_hz, 0.1, 400.0)?;
        super::check(p, "min_m", self.min_m, 0.0, 100.0)?;
        super::check(p, "max_m", self.max_m, self.min_m, 1000.0)?;
        super::check(p, "noise_m", self.noise_m, 0.0, 10.0)
    }
}

/// The rangefinder model.
#[derive(Debug, Clone)]
pub struct Rangefinder {
    config: RangefinderConfig,
    schedule: Schedule,
    held: Option<f64>,
    rng: ChaCha8Rng,
}

impl Rangefinder {
    /// A new rangefinder drawing from `rng`.
    pub fn new(config: &RangefinderConfig, rng: ChaCha8Rng) -> Rangefinder {
        Rangefinder {
            config: config.clone(),
            schedule: Schedule::new(config.rate_hz),
            held: None,
            rng,
        }
    }

    /// The reading at `time_s` (a new one if an update is due, else the held one).
    pub fn sample(&mut self, time_s: f64, plant: &Plant) -> Option<f64> {
        if self.schedule.due(time_s) {
            let t = plant.truth();
            let dir = t.attitude * DVec3::NEG_Z;
            let c = &self.config;
            let reach = c.max_m + 5.0 * c.noise_m + 0.01;
            self.held = plant.ray_cast(t.position_m, dir, reach).and_then(|(d, _)| {
                let mut r = d;
                if c.noise_m > 0.0 {
                    let n: f64 = StandardNormal.sample(&mut self.rng);
                    r += c.noise_m * n;
                }
                (r >= c.min_m && r <= c.max_m).then_some(r)
            });
        }
        self.held
    }
}
