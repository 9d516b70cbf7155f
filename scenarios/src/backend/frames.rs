//! The one place where landsim's frames meet the firmware's: world ENU ↔ earth NED, body
//! FLU ↔ body FRD.
//!
//! landsim keeps world ENU (x east, y north, z up) and body FLU (x forward, y left, z up);
//! ArduPilot's JSON backend and PX4's simulator messages use earth NED (x north, y east,
//! z down) and body FRD (x forward, y right, z down). Both changes of axes are 180° turns:
//! ENU → NED about (1, 1, 0)/√2, FLU → FRD about x. Every backend converts through these
//! functions and nowhere else.
//!
//! ```
//! use glam::{DQuat, DVec3};
//! use scenarios::backend::frames;
//! // Level, nose east (landsim yaw 0): in NED the nose points east, a heading of +90°.
//! let q = frames::attitude_ned_frd(DQuat::IDENTITY);
//! let nose = q * DVec3::X;
//! assert!((nose - DVec3::new(0.0, 1.0, 0.0)).length() < 1e-12);
//! // At rest the accelerometer reads +g up in FLU, so −g on FRD z.
//! assert_eq!(frames::body_frd(DVec3::new(0.0, 0.0, 9.81)).z, -9.81);
//! ```

use glam::{DQuat, DVec3};
use std::f64::consts::FRAC_1_SQRT_2;

/// A world ENU vector (position, velocity) in earth NED.
pub fn ned(enu: DVec3) -> DVec3 {
    DVec3::new(enu.y, enu.x, -enu.z)
}

/// An earth NED vector in world ENU (the same swap: it is its own inverse).
pub fn enu(ned: DVec3) -> DVec3 {
    DVec3::new(ned.y, ned.x, -ned.z)
}

/// A body FLU vector (rate, specific force, field) in body FRD.
pub fn body_frd(flu: DVec3) -> DVec3 {
    DVec3::new(flu.x, -flu.y, -flu.z)
}

/// A body FRD vector in body FLU (its own inverse too).
pub fn body_flu(frd: DVec3) -> DVec3 {
    body_frd(frd)
}

/// The ENU → NED axis change as a rotation (180° about (1, 1, 0)/√2).
const NED_FROM_ENU: DQuat = DQuat::from_xyzw(FRAC_1_SQRT_2, FRAC_1_SQRT_2, 0.0, 0.0);
/// The FRD → FLU axis change as a rotation (180° about x).
const FLU_FROM_FRD: DQuat = DQuat::from_xyzw(1.0, 0.0, 0.0, 0.0);

/// landsim's attitude (body FLU → world ENU) as the firmware's (body FRD → earth NED).
pub fn attitude_ned_frd(flu_to_enu: DQuat) -> DQuat {
    (NED_FROM_ENU * flu_to_enu * FLU_FROM_FRD).normalize()
}

/// A quaternion as `[w, x, y, z]`, the order of ArduPilot's `quaternion` field and of
/// MAVLink's `attitude_quaternion`, with w ≥ 0.
pub fn wxyz(q: DQuat) -> [f64; 4] {
    let q = if q.w < 0.0 { -q } else { q };
    [q.w, q.x, q.y, q.z]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn attitude_maps_body_vectors_consistently(
            yaw in -3.2f64..3.2, pitch in -1.5f64..1.5, roll in -3.2f64..3.2,
            v in proptest::array::uniform3(-10.0f64..10.0),
        ) {
            let q = DQuat::from_euler(glam::EulerRot::ZYX, yaw, pitch, roll);
            let v = DVec3::from(v);
            // Rotating in landsim's frames then converting equals converting then rotating
            // in the firmware's.
            let a = ned(q * v);
            let b = attitude_ned_frd(q) * body_frd(v);
            prop_assert!((a - b).length() < 1e-9);
            prop_assert!((enu(ned(v)) - v).length() < 1e-12);
            prop_assert!((body_flu(body_frd(v)) - v).length() < 1e-12);
        }
    }

    #[test]
    fn yaw_north_is_heading_zero() {
        // landsim yaw +90° (counter-clockwise from east) points the nose north.
        let q = attitude_ned_frd(DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2));
        let [w, x, y, z] = wxyz(q);
        assert!((w - 1.0).abs() < 1e-12 && x.abs() < 1e-12 && y.abs() < 1e-12 && z.abs() < 1e-12);
    }
}
