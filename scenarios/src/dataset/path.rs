//! The camera pose of frame `k` along a dataset scene's [`CameraPath`].
//!
//! The robot drives the waypoint polyline at constant speed, turning back at its ends (or
//! looping when `closed`); the camera looks along the direction of travel. Its orientation
//! (optical → world) is `R = R_level(heading) · Rx(−pitch) · Rz(roll)`: a level forward
//! camera (optical x right, y down, z along the heading), pitched down about its x axis,
//! then rolled about its optical axis. Positive roll turns the image's right side down.

use super::scene::CameraPath;
use glam::{DMat3, DQuat, DVec3};

/// One camera pose of the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPose {
    /// Time along the path, seconds (`k · frame_interval_s`).
    pub time_s: f64,
    /// Optical centre, world metres.
    pub position_m: DVec3,
    /// Rotation optical → world.
    pub orientation: DQuat,
    /// Heading of travel, degrees counter-clockwise from world +x.
    pub heading_deg: f64,
    /// Pitch below the horizon, degrees.
    pub pitch_down_deg: f64,
    /// Roll about the optical axis, degrees.
    pub roll_deg: f64,
}

fn legs(path: &CameraPath) -> Vec<([f64; 2], [f64; 2])> {
    let w = &path.waypoints_m;
    let mut out: Vec<([f64; 2], [f64; 2])> = w.windows(2).map(|p| (p[0], p[1])).collect();
    if path.closed {
        if let (Some(&last), Some(&first)) = (w.last(), w.first()) {
            if last != first {
                out.push((last, first));
            }
        }
    } else {
        // Back along the same legs: the robot turns round at the end.
        let back: Vec<_> = out.iter().rev().map(|&(a, b)| (b, a)).collect();
        out.extend(back);
    }
    out
}

fn length(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[0] - a[0]).hypot(b[1] - a[1])
}

/// The point [x, y] and heading (radians) at arc length `s` along the (repeating) path.
fn along(path: &CameraPath, s: f64) -> ([f64; 2], f64) {
    let legs = legs(path);
    let total: f64 = legs.iter().map(|&(a, b)| length(a, b)).sum();
    let mut s = if total > 0.0 {
        s.rem_euclid(total)
    } else {
        0.0
    };
    for &(a, b) in &legs {
        let l = length(a, b);
        let heading = (b[1] - a[1]).atan2(b[0] - a[0]);
        if s <= l || l == 0.0 {
            let f = if l > 0.0 { s / l } else { 0.0 };
            return (
                [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])],
                heading,
            );
        }
        s -= l;
    }
    let (a, b) = legs.last().copied().unwrap_or(([0.0; 2], [1.0, 0.0]));
    (b, (b[1] - a[1]).atan2(b[0] - a[0]))
}

/// Rotation optical → world of a camera with `heading`, `pitch_down` and `roll` (radians).
pub fn camera_orientation(heading: f64, pitch_down: f64, roll: f64) -> DQuat {
    let (sh, ch) = heading.sin_cos();
    let level = DMat3::from_cols(
        DVec3::new(sh, -ch, 0.0),
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::new(ch, sh, 0.0),
    );
    let m = level * DMat3::from_rotation_x(-pitch_down) * DMat3::from_rotation_z(roll);
    DQuat::from_mat3(&m).normalize()
}

/// The pose of frame `k`; `terrain` gives the floor height under a world (x, y).
pub fn pose(path: &CameraPath, k: usize, terrain: impl Fn(f64, f64) -> f64) -> PathPose {
    let t = k as f64 * path.frame_interval_s;
    let (xy, heading) = along(path, path.speed_mps * t);
    let tau = std::f64::consts::TAU;
    let roll_deg = path.roll_amplitude_deg * (tau * t / path.roll_period_s).sin();
    let pitch_down_deg =
        path.pitch_down_deg + path.pitch_amplitude_deg * (tau * t / path.pitch_period_s).sin();
    let z = terrain(xy[0], xy[1]) + path.height_m;
    PathPose {
        time_s: t,
        position_m: DVec3::new(xy[0], xy[1], z),
        orientation: camera_orientation(
            heading,
            pitch_down_deg.to_radians(),
            roll_deg.to_radians(),
        ),
        heading_deg: heading.to_degrees(),
        pitch_down_deg,
        roll_deg,
    }
}

/// Pitch below the horizon and roll about the optical axis (degrees) of any camera
/// orientation; the roll is 0 for a camera looking straight down, where it is undefined.
pub fn pitch_and_roll_deg(orientation: DQuat) -> (f64, f64) {
    let x = orientation * DVec3::X;
    let y = orientation * DVec3::Y;
    let z = orientation * DVec3::Z;
    let pitch = (-z.z).clamp(-1.0, 1.0).asin().to_degrees();
    let roll = if x.z.abs() < 1e-9 && y.z.abs() < 1e-9 {
        0.0
    } else {
        (-x.z).atan2(-y.z).to_degrees()
    };
    (pitch, roll)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path() -> CameraPath {
        CameraPath {
            waypoints_m: vec![[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]],
            closed: false,
            height_m: 0.5,
            pitch_down_deg: 30.0,
            speed_mps: 1.0,
            frame_interval_s: 0.5,
            roll_amplitude_deg: 0.0,
            roll_period_s: 4.0,
            pitch_amplitude_deg: 0.0,
            pitch_period_s: 4.0,
        }
    }

    #[test]
    fn the_optical_axis_points_along_the_heading_and_down_by_the_pitch() {
        let q = camera_orientation(0.0, 30f64.to_radians(), 0.0);
        let z = q * DVec3::Z;
        let s = 0.5;
        assert!(
            (z - DVec3::new(3f64.sqrt() / 2.0, 0.0, -s)).length() < 1e-12,
            "{z}"
        );
        // Level image rows: the camera's x axis stays horizontal, pointing right (−y world).
        let x = q * DVec3::X;
        assert!((x - DVec3::new(0.0, -1.0, 0.0)).length() < 1e-12, "{x}");
        let (p, r) = pitch_and_roll_deg(q);
        assert!((p - 30.0).abs() < 1e-9 && r.abs() < 1e-9);
    }

    #[test]
    fn positive_roll_puts_the_image_right_side_down() {
        let q = camera_orientation(0.0, 20f64.to_radians(), 15f64.to_radians());
        let x = q * DVec3::X;
        assert!(x.z < 0.0, "right side down: {x}");
        let (p, r) = pitch_and_roll_deg(q);
        assert!((p - 20.0).abs() < 1e-9, "pitch {p}");
        assert!((r - 15.0).abs() < 1e-9, "roll {r}");
    }

    #[test]
    fn drives_the_legs_and_turns_back_at_the_end() {
        let p = path();
        let flat = |_: f64, _: f64| 0.0;
        // 1 m/s, 0.5 s per frame: frame 2 is 1 m along the first leg.
        let a = pose(&p, 2, flat);
        assert!((a.position_m - DVec3::new(1.0, 0.0, 0.5)).length() < 1e-12);
        assert!(a.heading_deg.abs() < 1e-9);
        // Frame 5: 2.5 m, half-way up the second leg, heading +y.
        let b = pose(&p, 5, flat);
        assert!((b.position_m - DVec3::new(2.0, 0.5, 0.5)).length() < 1e-12);
        assert!((b.heading_deg - 90.0).abs() < 1e-9);
        // Frame 7: 3.5 m, on the way back down the second leg, heading −y.
        let c = pose(&p, 7, flat);
        assert!((c.position_m - DVec3::new(2.0, 0.5, 0.5)).length() < 1e-12);
        assert!((c.heading_deg + 90.0).abs() < 1e-9);
        // The whole round trip is 6 m: frame 12 is back at the start.
        let d = pose(&p, 12, flat);
        assert!((d.position_m - DVec3::new(0.0, 0.0, 0.5)).length() < 1e-12);
    }

    #[test]
    fn roll_and_pitch_sway_are_sinusoids() {
        let mut p = path();
        p.roll_amplitude_deg = 20.0;
        p.pitch_amplitude_deg = 10.0;
        // t = 1 s is a quarter of both 4 s periods: the peaks.
        let a = pose(&p, 2, |_, _| 0.0);
        assert!((a.roll_deg - 20.0).abs() < 1e-9);
        assert!((a.pitch_down_deg - 40.0).abs() < 1e-9);
        let (pitch, roll) = pitch_and_roll_deg(a.orientation);
        assert!((pitch - 40.0).abs() < 1e-9 && (roll - 20.0).abs() < 1e-9);
    }

    #[test]
    fn the_height_follows_the_terrain() {
        let a = pose(&path(), 2, |x, _| 0.1 * x);
        assert!((a.position_m.z - 0.6).abs() < 1e-12);
    }
}
