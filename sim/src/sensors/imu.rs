//! IMU: gyro and accelerometer, each with white noise and a random-walk bias.
//!
//! y = truth + b + σ_n·n,  b ← b + σ_b·√Δt·n' at every sample (Δt = time since the previous
//! sample). The biases start at `*_initial_bias` (a fixed offset, not drawn). All draws come
//! from the [`crate::rng::stream::IMU`] stream.

use glam::DVec3;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{normal3, SensorError};
use crate::plant::TruthState;

/// IMU noise parameters. `Default`: a MEMS IMU of the MPU-6000 class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImuConfig {
    /// Gyro white noise standard deviation per sample, rad/s.
    pub gyro_noise_rps: f64,
    /// Gyro bias random walk, rad/s per √s.
    pub gyro_bias_walk_rps_per_sqrt_s: f64,
    /// Gyro bias at the start, rad/s (body FLU).
    pub gyro_initial_bias_rps: [f64; 3],
    /// Accelerometer white noise standard deviation per sample, m/s².
    pub accel_noise_mps2: f64,
    /// Accelerometer bias random walk, m/s² per √s.
    pub accel_bias_walk_mps2_per_sqrt_s: f64,
    /// Accelerometer bias at the start, m/s² (body FLU).
    pub accel_initial_bias_mps2: [f64; 3],
}

impl Default for ImuConfig {
    fn default() -> Self {
        ImuConfig {
            gyro_noise_rps: 0.003,
            gyro_bias_walk_rps_per_sqrt_s: 1e-4,
            gyro_initial_bias_rps: [0.0; 3],
            accel_noise_mps2: 0.03,
            accel_bias_walk_mps2_per_sqrt_s: 1e-3,
            accel_initial_bias_mps2: [0.0; 3],
        }
    }
}

impl ImuConfig {
    /// All noise and bias zero.
    pub fn ideal() -> Self {
        ImuConfig {
            gyro_noise_rps: 0.0,
            gyro_bias_walk_rps_per_sqrt_s: 0.0,
            gyro_initial_bias_rps: [0.0; 3],
            accel_noise_mps2: 0.0,
            accel_bias_walk_mps2_per_sqrt_s: 0.0,
            accel_initial_bias_mps2: [0.0; 3],
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), SensorError> {
        let p = "imu";
        super::check(p, "gyro_noise_rps", self.gyro_noise_rps, 0.0, 10.0)?;
        super::check(
            p,
            "gyro_bias_walk_rps_per_sqrt_s",
            self.gyro_bias_walk_rps_per_sqrt_s,
            0.0,
            10.0,
        )?;
        for v in self.gyro_initial_bias_rps {
            super::check(p, "gyro_initial_bias_rps", v, -10.0, 10.0)?;
        }
        super::check(p, "accel_noise_mps2", self.accel_noise_mps2, 0.0, 100.0)?;
        super::check(
            p,
            "accel_bias_walk_mps2_per_sqrt_s",
            self.accel_bias_walk_mps2_per_sqrt_s,
            0.0,
            100.0,
        )?;
        for v in self.accel_initial_bias_mps2 {
            super::check(p, "accel_initial_bias_mps2", v, -100.0, 100.0)?;
        }
        Ok(())
    }
}

/// One IMU reading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ImuSample {
    /// Angular rate, body FLU, rad/s.
    pub gyro_rps: DVec3,
    /// Specific force, body FLU, m/s² (+9.81 z at rest).
    pub accel_mps2: DVec3,
}

/// The IMU model.
#[derive(Debug, Clone)]
pub struct Imu {
    config: ImuConfig,
    gyro_bias: DVec3,
    accel_bias: DVec3,
    rng: ChaCha8Rng,
}

impl Imu {
    /// A new IMU drawing from `rng`.
    pub fn new(config: &ImuConfig, rng: ChaCha8Rng) -> Imu {
        Imu {
            config: config.clone(),
            gyro_bias: DVec3::from(config.gyro_initial_bias_rps),
            accel_bias: DVec3::from(config.accel_initial_bias_mps2),
            rng,
        }
    }

    /// Samples `truth`; `dt` is the time since the previous sample (for the bias walks).
    pub fn sample(&mut self, truth: &TruthState, dt: f64) -> ImuSample {
        let c = &self.config;
        let sq = dt.max(0.0).sqrt();
        if c.gyro_bias_walk_rps_per_sqrt_s > 0.0 {
            self.gyro_bias += normal3(&mut self.rng) * (c.gyro_bias_walk_rps_per_sqrt_s * sq);
        }
        if c.accel_bias_walk_mps2_per_sqrt_s > 0.0 {
            self.accel_bias += normal3(&mut self.rng) * (c.accel_bias_walk_mps2_per_sqrt_s * sq);
        }
        let mut gyro = truth.angular_velocity_body_rps + self.gyro_bias;
        if c.gyro_noise_rps > 0.0 {
            gyro += normal3(&mut self.rng) * c.gyro_noise_rps;
        }
        let mut accel = truth.specific_force_body_mps2 + self.accel_bias;
        if c.accel_noise_mps2 > 0.0 {
            accel += normal3(&mut self.rng) * c.accel_noise_mps2;
        }
        ImuSample {
            gyro_rps: gyro,
            accel_mps2: accel,
        }
    }

    /// The present gyro and accelerometer biases.
    pub fn biases(&self) -> (DVec3, DVec3) {
        (self.gyro_bias, self.accel_bias)
    }
}
