//! The free-flight rigid-body integrator used while the vehicle is clear of every collider.
//!
//! Semi-implicit (symplectic) Euler in f64, the scheme rapier uses: velocities first from the
//! forces, then the pose from the new velocities:
//!
//! v ← v + (F/m + g)·dt,  ω_b ← ω_b + I⁻¹·(τ_b − ω_b × I·ω_b)·dt,
//! p ← p + v·dt,          q ← q · exp(ω_b·dt)  (body-frame rotation vector).
//!
//! Rapier integrates in f32 and splits the step into solver sub-steps, so the two paths are
//! not bit-identical; over 3 s of lively open-loop flight they stay within 5 mm in position
//! and 1 mrad in attitude (measured ≈ 1.1 mm and 0.2 mrad), and a drop through the handover
//! touches down at the same time and speed (`tests/plant_determinism.rs`).

use glam::{DQuat, DVec3};

/// Rigid-body state in world ENU with body-frame (FLU) angular velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidState {
    /// Position of the centre of mass, m.
    pub position: DVec3,
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Attitude, body → world.
    pub attitude: DQuat,
    /// Angular velocity in body axes, rad/s.
    pub angular_velocity_body: DVec3,
}

/// Advances `s` by `dt` under world force `force` (gravity excluded), body torque
/// `torque_body`, with mass `mass` and principal inertia `inertia` (body axes).
#[inline]
pub fn integrate(
    s: &mut RigidState,
    force: DVec3,
    torque_body: DVec3,
    mass: f64,
    inertia: DVec3,
    gravity: DVec3,
    dt: f64,
) {
    s.velocity += (force / mass + gravity) * dt;
    let w = s.angular_velocity_body;
    let gyro = w.cross(inertia * w);
    s.angular_velocity_body = w + (torque_body - gyro) / inertia * dt;
    s.position += s.velocity * dt;
    let rv = s.angular_velocity_body * dt;
    s.attitude = (s.attitude * DQuat::from_scaled_axis(rv)).normalize();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torque_free_spin_about_a_principal_axis_is_steady() {
        let mut s = RigidState {
            position: DVec3::ZERO,
            velocity: DVec3::ZERO,
            attitude: DQuat::IDENTITY,
            angular_velocity_body: DVec3::new(0.0, 0.0, 1.0),
        };
        for _ in 0..1200 {
            integrate(
                &mut s,
                DVec3::ZERO,
                DVec3::ZERO,
                1.0,
                DVec3::new(0.02, 0.03, 0.05),
                DVec3::ZERO,
                1.0 / 1200.0,
            );
        }
        let (axis, angle) = s.attitude.to_axis_angle();
        assert!((angle - 1.0).abs() < 1e-9 && (axis.z - 1.0).abs() < 1e-9);
    }
}
