//! Flight sensors sampled from the plant's truth: IMU, barometer, position fix, downward
//! rangefinder, battery monitor.
//!
//! [`SensorSuite::sample`] is called at the 400 Hz control rate (every third physics step).
//! The IMU reads every call; the barometer, position fix and rangefinder keep their own rates
//! (see each module). Every noise source draws from its own seeded stream
//! ([`crate::rng::stream`]: `IMU`, `BARO`, `POSITION_FIX`, `RANGEFINDER`), so adding a source
//! never shifts another, and every one can be set to zero ([`SensorsConfig::ideal`]). The
//! battery monitor reports the plant's battery state without noise.
//!
//! ```
//! use sim::plant::{Plant, PlantConfig};
//! use sim::sensors::{SensorSuite, SensorsConfig};
//! let plant = Plant::new(&sim::scene::Scene::default(), &PlantConfig::default(), 3).unwrap();
//! let mut s = SensorSuite::new(&SensorsConfig::ideal(), 3).unwrap();
//! let sample = s.sample(&plant);
//! assert!((sample.imu.accel_mps2.z - 9.80665).abs() < 1e-9); // at rest on the ground
//! ```

pub mod baro;
pub mod imu;
pub mod position_fix;
pub mod rangefinder;

pub use baro::{BaroConfig, BaroSample};
pub use imu::{ImuConfig, ImuSample};
pub use position_fix::{PositionFix, PositionFixConfig};
pub use rangefinder::RangefinderConfig;

use glam::DVec3;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::plant::{validate, ParamError, Plant};
use crate::rng::{stream, stream_rng};

/// Configuration of every sensor. `Default`: realistic noise; [`SensorsConfig::ideal`]: none.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorsConfig {
    /// Gyro and accelerometer.
    pub imu: ImuConfig,
    /// Barometer.
    pub baro: BaroConfig,
    /// External position fix.
    pub position_fix: PositionFixConfig,
    /// Downward rangefinder.
    pub rangefinder: RangefinderConfig,
}

impl SensorsConfig {
    /// All noise, bias, drift and dropouts zero (rates and latency as in `Default`).
    pub fn ideal() -> Self {
        SensorsConfig {
            imu: ImuConfig::ideal(),
            baro: BaroConfig::ideal(),
            position_fix: PositionFixConfig::ideal(),
            rangefinder: RangefinderConfig::ideal(),
        }
    }

    /// Checks every field; the error names it (e.g. `sensors.imu.gyro_noise_rps`).
    pub fn validate(&self) -> Result<(), SensorError> {
        self.imu.validate()?;
        self.baro.validate()?;
        self.position_fix.validate()?;
        self.rangefinder.validate()
    }
}

/// Why a sensor suite could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensorError {
    /// A parameter is out of range.
    #[error("{0}")]
    InvalidParam(#[from] ParamError),
}

fn check(prefix: &str, name: &str, v: f64, lo: f64, hi: f64) -> Result<(), SensorError> {
    Ok(validate::in_range(
        &format!("sensors.{prefix}"),
        name,
        v,
        lo,
        hi,
    )?)
}

fn normal3(rng: &mut ChaCha8Rng) -> DVec3 {
    let x: f64 = StandardNormal.sample(rng);
    let y: f64 = StandardNormal.sample(rng);
    let z: f64 = StandardNormal.sample(rng);
    DVec3::new(x, y, z)
}

/// A fixed-rate schedule: due at t = 0, T, 2T, … (checked against the caller's clock).
#[derive(Debug, Clone)]
pub(crate) struct Schedule {
    period: f64,
    next: u64,
}

impl Schedule {
    pub(crate) fn new(rate_hz: f64) -> Schedule {
        Schedule {
            period: 1.0 / rate_hz,
            next: 0,
        }
    }

    pub(crate) fn period_s(&self) -> f64 {
        self.period
    }

    /// Whether a reading is due at `t`; advances past `t` if so.
    pub(crate) fn due(&mut self, t: f64) -> bool {
        if t + 1e-9 >= self.next as f64 * self.period {
            self.next = ((t + 1e-9) / self.period).floor() as u64 + 1;
            true
        } else {
            false
        }
    }
}

/// The battery monitor's reading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BatterySample {
    /// Terminal voltage, V.
    pub voltage_v: f64,
    /// Current, A.
    pub current_a: f64,
    /// Charge drawn, mAh.
    pub consumed_mah: f64,
}

/// Everything the autopilot sees at one control tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorSample {
    /// Plant time of the sample, s.
    pub time_s: f64,
    /// IMU reading (every sample).
    pub imu: ImuSample,
    /// Barometer reading, when one is due.
    pub baro: Option<BaroSample>,
    /// Position fix delivered at this sample (rate, latency, dropouts), if any.
    pub position_fix: Option<PositionFix>,
    /// Distance along body −z, m, when within the rangefinder's range.
    pub rangefinder: Option<f64>,
    /// Battery monitor.
    pub battery: BatterySample,
}

/// The sensor models with their noise streams.
#[derive(Debug, Clone)]
pub struct SensorSuite {
    imu: imu::Imu,
    baro: baro::Baro,
    position_fix: position_fix::PositionFixSensor,
    rangefinder: rangefinder::Rangefinder,
    last_time_s: Option<f64>,
}

impl SensorSuite {
    /// A suite for `config`, noise streams derived from `seed`.
    pub fn new(config: &SensorsConfig, seed: u64) -> Result<SensorSuite, SensorError> {
        config.validate()?;
        Ok(SensorSuite {
            imu: imu::Imu::new(&config.imu, stream_rng(seed, stream::IMU)),
            baro: baro::Baro::new(&config.baro, stream_rng(seed, stream::BARO)),
            position_fix: position_fix::PositionFixSensor::new(
                &config.position_fix,
                stream_rng(seed, stream::POSITION_FIX),
            ),
            rangefinder: rangefinder::Rangefinder::new(
                &config.rangefinder,
                stream_rng(seed, stream::RANGEFINDER),
            ),
            last_time_s: None,
        })
    }

    /// Samples every sensor from `plant`'s present state.
    pub fn sample(&mut self, plant: &Plant) -> SensorSample {
        let t = plant.time_s();
        let truth = plant.truth();
        let dt = match self.last_time_s {
            Some(last) => (t - last).max(0.0),
            None => 1.0 / 400.0,
        };
        self.last_time_s = Some(t);
        let b = plant.battery();
        SensorSample {
            time_s: t,
            imu: self.imu.sample(&truth, dt),
            baro: self.baro.sample(t, truth.position_m.z),
            position_fix: self
                .position_fix
                .sample(t, truth.position_m, truth.velocity_mps),
            rangefinder: self.rangefinder.sample(t, plant),
            battery: BatterySample {
                voltage_v: b.voltage_v,
                current_a: b.current_a,
                consumed_mah: b.consumed_mah,
            },
        }
    }
}
