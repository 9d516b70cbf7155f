//! Barometer: altitude with white noise and a slow random-walk drift, at its own rate, and
//! the matching ISA pressure.
//!
//! altitude = z + d + σ·n, d ← d + σ_d·√Δt·n' (Δt = time between readings);
//! pressure = 101325·(1 − 2.25577·10⁻⁵·altitude)^5.25588 Pa (ISA troposphere, sea-level
//! datum at world z = 0). Draws come from the [`crate::rng::stream::BARO`] stream.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::{Schedule, SensorError};

/// Barometer parameters. `Default`: an MS5611-class sensor at 50 Hz.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BaroConfig {
    /// Reading rate, Hz.
    pub rate_hz: f64,
    /// White noise standard deviation of the altitude, m.
    pub noise_m: f64,
    /// Drift random walk, m per √s.
    pub drift_m_per_sqrt_s: f64,
}

impl Default for BaroConfig {
    fn default() -> Self {
        BaroConfig {
            rate_hz: 50.0,
            noise_m: 0.1,
            drift_m_per_sqrt_s: 0.01,
        }
    }
}

impl BaroConfig {
    /// No noise, no drift, same rate.
    pub fn ideal() -> Self {
        BaroConfig {
            noise_m: 0.0,
            drift_m_per_sqrt_s: 0.0,
            ..BaroConfig::default()
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), SensorError> {
        super::check("baro", "rate_hz", self.rate_hz, 0.1, 400.0)?;
        super::check("baro", "noise_m", self.noise_m, 0.0, 100.0)?;
        super::check(
            "baro",
            "drift_m_per_sqrt_s",
            self.drift_m_per_sqrt_s,
            0.0,
            10.0,
        )
    }
}

/// One barometer reading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BaroSample {
    /// Pressure altitude above the world z = 0 datum, m.
    pub altitude_m: f64,
    /// Static pressure, Pa.
    pub pressure_pa: f64,
}

/// ISA pressure at `altitude_m` above sea level, Pa.
pub fn isa_pressure_pa(altitude_m: f64) -> f64 {
    101_325.0 * (1.0 - 2.255_77e-5 * altitude_m).max(0.0).powf(5.255_88)
}

/// The barometer model.
#[derive(Debug, Clone)]
pub struct Baro {
    config: BaroConfig,
    schedule: Schedule,
    drift: f64,
    rng: ChaCha8Rng,
}

impl Baro {
    /// A new barometer drawing from `rng`.
    pub fn new(config: &BaroConfig, rng: ChaCha8Rng) -> Baro {
        Baro {
            config: config.clone(),
            schedule: Schedule::new(config.rate_hz),
            drift: 0.0,
            rng,
        }
    }

    /// A reading if one is due at `time_s`, for true height `z_m`.
    pub fn sample(&mut self, time_s: f64, z_m: f64) -> Option<BaroSample> {
        if !self.schedule.due(time_s) {
            return None;
        }
        let c = &self.config;
        if c.drift_m_per_sqrt_s > 0.0 {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            self.drift += c.drift_m_per_sqrt_s * self.schedule.period_s().sqrt() * n;
        }
        let mut alt = z_m + self.drift;
        if c.noise_m > 0.0 {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            alt += c.noise_m * n;
        }
        Some(BaroSample {
            altitude_m: alt,
            pressure_pa: isa_pressure_pa(alt),
        })
    }
}
