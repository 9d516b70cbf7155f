//! Body drag: linear (rotor induced drag, blade flapping) plus quadratic (form drag), per body
//! axis, on the air-relative velocity; and a linear rotational damping torque.
//!
//! F_body,i = −(c1_i · v_i + c2_i · |v_i| · v_i), with v = R⁻¹ (v_world − wind) in body FLU.
//! τ_body = −c_ω ∘ ω_body.
//!
//! ```
//! use glam::DVec3;
//! let d = sim::plant::DragParams::default();
//! let f = d.force_body(DVec3::new(2.0, 0.0, 0.0));
//! assert!(f.x < 0.0 && f.y == 0.0);
//! ```

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::validate::{self, ParamError};

/// Drag coefficients in body axes [x, y, z].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DragParams {
    /// Linear coefficients, N per (m/s).
    pub linear_n_per_mps: [f64; 3],
    /// Quadratic coefficients ½ρ·Cd·A, N per (m/s)².
    pub quadratic_n_per_mps2: [f64; 3],
    /// Rotational damping, N·m per (rad/s).
    pub angular_nm_per_rps: [f64; 3],
}

impl Default for DragParams {
    fn default() -> Self {
        DragParams {
            // Rotor drag of four 10" props at hover, roughly 0.06 N/(m/s) each in-plane.
            linear_n_per_mps: [0.25, 0.25, 0.1],
            // ½·1.225·Cd·A with Cd ≈ 1: frontal ≈ 0.06 m², plan ≈ 0.1 m².
            quadratic_n_per_mps2: [0.04, 0.04, 0.06],
            angular_nm_per_rps: [0.003, 0.003, 0.003],
        }
    }
}

impl DragParams {
    /// Zero drag (for analytic free-fall checks).
    pub fn none() -> Self {
        DragParams {
            linear_n_per_mps: [0.0; 3],
            quadratic_n_per_mps2: [0.0; 3],
            angular_nm_per_rps: [0.0; 3],
        }
    }

    /// Checks every coefficient is finite and ≥ 0.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        for v in self.linear_n_per_mps {
            validate::in_range(prefix, "linear_n_per_mps", v, 0.0, 1e3)?;
        }
        for v in self.quadratic_n_per_mps2 {
            validate::in_range(prefix, "quadratic_n_per_mps2", v, 0.0, 1e3)?;
        }
        for v in self.angular_nm_per_rps {
            validate::in_range(prefix, "angular_nm_per_rps", v, 0.0, 1e3)?;
        }
        Ok(())
    }

    /// Drag force in body axes for the air-relative body velocity `v_body`, N.
    #[inline]
    pub fn force_body(&self, v_body: DVec3) -> DVec3 {
        let c1 = DVec3::from(self.linear_n_per_mps);
        let c2 = DVec3::from(self.quadratic_n_per_mps2);
        -(c1 * v_body + c2 * v_body.abs() * v_body)
    }

    /// Damping torque in body axes for the body rate `w_body`, N·m.
    #[inline]
    pub fn torque_body(&self, w_body: DVec3) -> DVec3 {
        -DVec3::from(self.angular_nm_per_rps) * w_body
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_term_scales_with_square() {
        let d = DragParams {
            linear_n_per_mps: [0.0; 3],
            ..DragParams::default()
        };
        let f1 = d.force_body(DVec3::new(0.0, 0.0, -1.0));
        let f2 = d.force_body(DVec3::new(0.0, 0.0, -2.0));
        assert!((f2.z / f1.z - 4.0).abs() < 1e-12);
        assert!(f1.z > 0.0, "drag opposes a descent");
    }
}
