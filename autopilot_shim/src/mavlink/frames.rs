//! Frame conversions between MAVLink (NED world, FRD body) and the autopilot's internal
//! frames (ENU world, FLU body). Nothing outside this module converts frames.
//!
//! NED ↔ ENU swaps x and y and negates z; FRD ↔ FLU negates y and z. Headings: NED yaw is
//! clockwise from north, ENU yaw counter-clockwise from east: `yaw_enu = π/2 − yaw_ned`.

use glam::DVec3;

/// NED vector → ENU.
///
/// ```
/// use autopilot_shim::mavlink::frames::{ned_to_enu, enu_to_ned};
/// let v = glam::DVec3::new(1.0, 2.0, 3.0); // 1 north, 2 east, 3 down
/// assert_eq!(ned_to_enu(v), glam::DVec3::new(2.0, 1.0, -3.0));
/// assert_eq!(enu_to_ned(ned_to_enu(v)), v);
/// ```
pub fn ned_to_enu(v: DVec3) -> DVec3 {
    DVec3::new(v.y, v.x, -v.z)
}

/// ENU vector → NED.
pub fn enu_to_ned(v: DVec3) -> DVec3 {
    DVec3::new(v.y, v.x, -v.z)
}

/// FRD body vector → FLU.
pub fn frd_to_flu(v: DVec3) -> DVec3 {
    DVec3::new(v.x, -v.y, -v.z)
}

/// FLU body vector → FRD.
pub fn flu_to_frd(v: DVec3) -> DVec3 {
    DVec3::new(v.x, -v.y, -v.z)
}

/// NED heading (rad, clockwise from north) → ENU yaw (counter-clockwise from east), wrapped.
pub fn yaw_ned_to_enu(yaw: f64) -> f64 {
    wrap_pi(std::f64::consts::FRAC_PI_2 - yaw)
}

/// ENU yaw → NED heading, wrapped to (−π, π].
pub fn yaw_enu_to_ned(yaw: f64) -> f64 {
    wrap_pi(std::f64::consts::FRAC_PI_2 - yaw)
}

/// NED yaw rate (clockwise positive) → ENU/FLU yaw rate.
pub fn yaw_rate_ned_to_enu(rate: f64) -> f64 {
    -rate
}

/// A vector in the heading-aligned frame of MAVLink's BODY_NED frames (x forward,
/// y right, z down, levelled) → ENU, for heading `yaw_enu`.
pub fn body_ned_to_enu(v: DVec3, yaw_enu: f64) -> DVec3 {
    let (s, c) = yaw_enu.sin_cos();
    // forward = (c, s), right = (s, −c) in ENU
    DVec3::new(v.x * c + v.y * s, v.x * s - v.y * c, -v.z)
}

fn wrap_pi(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let x = (a + std::f64::consts::PI).rem_euclid(t) - std::f64::consts::PI;
    if x <= -std::f64::consts::PI {
        x + t
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headings_map_north_to_ninety_degrees() {
        assert!((yaw_ned_to_enu(0.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(yaw_ned_to_enu(std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        for k in -20..20 {
            let y = k as f64 * 0.3;
            let back = yaw_enu_to_ned(yaw_ned_to_enu(y));
            assert!((wrap_pi(back - y)).abs() < 1e-9);
        }
    }

    #[test]
    fn body_frame_forward_follows_heading() {
        // facing north (ENU yaw 90°): forward 1 m = +y ENU; right 1 m = +x (east)
        let yaw = std::f64::consts::FRAC_PI_2;
        let f = body_ned_to_enu(DVec3::new(1.0, 0.0, 0.0), yaw);
        assert!((f - DVec3::new(0.0, 1.0, 0.0)).length() < 1e-12);
        let r = body_ned_to_enu(DVec3::new(0.0, 1.0, 0.0), yaw);
        assert!((r - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12);
        assert_eq!(body_ned_to_enu(DVec3::new(0.0, 0.0, 2.0), yaw).z, -2.0);
    }
}
