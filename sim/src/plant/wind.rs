//! Wind: a steady mean vector plus gusts as first-order Gauss–Markov (coloured) noise per
//! axis.
//!
//! g ← φ·g + σ·√(1 − φ²)·n, φ = e^(−dt/τ), n ~ N(0, 1): the exact discretisation of
//! dg = −g/τ dt + σ√(2/τ) dW, so the stationary standard deviation is σ at any step size and
//! the autocorrelation is e^(−|Δt|/τ) (the low-order shape of a Dryden spectrum). The gust
//! state starts drawn from its stationary distribution. Gusts draw from the
//! [`crate::rng::stream::WIND`] stream.
//!
//! ```
//! let w = sim::plant::WindParams { mean_enu_mps: [3.0, 0.0, 0.0], ..Default::default() };
//! assert!(w.validate("wind").is_ok());
//! ```

use glam::DVec3;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::validate::{self, ParamError};

/// Wind parameters. `Default`: calm (no mean wind, no gusts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindParams {
    /// Mean wind velocity (air moving towards), world ENU, m/s.
    pub mean_enu_mps: [f64; 3],
    /// Standard deviation of the horizontal gust components, m/s.
    pub gust_sigma_mps: f64,
    /// Standard deviation of the vertical gust component, m/s.
    pub gust_sigma_vertical_mps: f64,
    /// Correlation time of the gusts, s (2).
    pub gust_time_constant_s: f64,
}

impl Default for WindParams {
    fn default() -> Self {
        WindParams {
            mean_enu_mps: [0.0; 3],
            gust_sigma_mps: 0.0,
            gust_sigma_vertical_mps: 0.0,
            gust_time_constant_s: 2.0,
        }
    }
}

impl WindParams {
    /// Checks every field; `prefix` is prepended to the field name.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        for v in self.mean_enu_mps {
            validate::in_range(prefix, "mean_enu_mps", v, -100.0, 100.0)?;
        }
        validate::in_range(prefix, "gust_sigma_mps", self.gust_sigma_mps, 0.0, 50.0)?;
        validate::in_range(
            prefix,
            "gust_sigma_vertical_mps",
            self.gust_sigma_vertical_mps,
            0.0,
            50.0,
        )?;
        validate::in_range(
            prefix,
            "gust_time_constant_s",
            self.gust_time_constant_s,
            1e-3,
            1e4,
        )
    }
}

/// The wind state.
#[derive(Debug, Clone)]
pub struct Wind {
    mean: DVec3,
    sigma: DVec3,
    phi: f64,
    gust: DVec3,
    rng: ChaCha8Rng,
}

impl Wind {
    /// Wind for `params`, stepped every `dt` seconds, gusts from `rng`.
    pub fn new(params: &WindParams, dt: f64, mut rng: ChaCha8Rng) -> Wind {
        let sigma = DVec3::new(
            params.gust_sigma_mps,
            params.gust_sigma_mps,
            params.gust_sigma_vertical_mps,
        );
        let gust = if sigma == DVec3::ZERO {
            DVec3::ZERO
        } else {
            sigma * normal3(&mut rng)
        };
        Wind {
            mean: DVec3::from(params.mean_enu_mps),
            sigma,
            phi: (-dt / params.gust_time_constant_s).exp(),
            gust,
            rng,
        }
    }

    /// Advances the gusts one step.
    #[inline]
    pub fn update(&mut self) {
        if self.sigma != DVec3::ZERO {
            let n = normal3(&mut self.rng);
            let k = (1.0 - self.phi * self.phi).sqrt();
            self.gust = self.gust * self.phi + self.sigma * k * n;
        }
    }

    /// The present wind velocity (mean + gust), world ENU, m/s.
    #[inline]
    pub fn velocity(&self) -> DVec3 {
        self.mean + self.gust
    }
}

fn normal3(rng: &mut ChaCha8Rng) -> DVec3 {
    let x: f64 = StandardNormal.sample(rng);
    let y: f64 = StandardNormal.sample(rng);
    let z: f64 = StandardNormal.sample(rng);
    DVec3::new(x, y, z)
}
