//! What every renderer shares about a camera ray: the depth limits and a hit.

use glam::DVec3;

/// Nearest depth any renderer reports; closer surfaces are clipped (matches the GPU near plane).
pub const NEAR_M: f64 = 0.05;
/// Farthest depth any renderer reports; farther surfaces read as "no hit".
pub const FAR_M: f64 = 100.0;

/// A ray–scene intersection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Ray parameter (the optical-axis depth when `dir` has unit optical z).
    pub t: f64,
    /// Unit surface normal in the world frame (either orientation).
    pub normal: DVec3,
    /// Object id ([`crate::scene::object_id`]).
    pub id: u16,
}
