//! Camera geometry: pinhole intrinsics, the body mount and the pose maths.
//!
//! Frames: world ENU (z up), body FLU, camera optical (x right, y down, z forward). Pixel
//! `(u, v)` (column, row, 0-based) has its centre at image coordinate `(u, v)`, so a principal
//! point of `((w − 1)/2, (h − 1)/2)` is the image centre. Depth is the optical-axis distance `z`
//! of the surface point, as a Kinect reports it, not the ray length.

use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// Pinhole intrinsics in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x (column), pixels.
    pub cx: f64,
    /// Principal point y (row), pixels.
    pub cy: f64,
}

impl Intrinsics {
    /// Direction in the optical frame, scaled so that its z component is 1, of the ray
    /// through the centre of pixel `(u, v)`.
    #[inline]
    pub fn ray(&self, u: f64, v: f64) -> DVec3 {
        DVec3::new((u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0)
    }

    /// Pixel coordinates of an optical-frame point (z > 0).
    #[inline]
    pub fn project(&self, p: DVec3) -> (f64, f64) {
        (self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy)
    }
}

/// Where the camera sits on the body.
///
/// The default is the thesis's landing set-up: 5 cm below the body origin, looking straight
/// down, image top toward the nose (optical z = body −z, optical x = body −y, optical y =
/// body −x). `rpy_deg` rotates the camera away from that default about the body axes,
/// R = Rz(yaw)·Ry(pitch)·Rx(roll) applied to the default orientation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Mount {
    /// Camera optical centre in the body frame (FLU), metres.
    pub position_m: [f64; 3],
    /// Rotation [roll, pitch, yaw] in degrees about the body axes, applied to the default
    /// downward orientation.
    pub rpy_deg: [f64; 3],
}

impl Default for Mount {
    fn default() -> Self {
        Mount {
            position_m: [0.0, 0.0, -0.05],
            rpy_deg: [0.0; 3],
        }
    }
}

impl Mount {
    /// Rotation optical → body.
    pub fn body_from_optical(&self) -> DQuat {
        // Columns: images of the optical x, y, z axes in the body frame.
        let down = DMat3::from_cols(
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(0.0, 0.0, -1.0),
        );
        let r = crate::scene::rotation_from_rpy_deg(self.rpy_deg);
        let offset = DMat3::from_cols(
            DVec3::new(r[0][0], r[1][0], r[2][0]),
            DVec3::new(r[0][1], r[1][1], r[2][1]),
            DVec3::new(r[0][2], r[1][2], r[2][2]),
        );
        DQuat::from_mat3(&(offset * down)).normalize()
    }
}

/// The camera's pose in the world: optical centre and rotation optical → world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    /// Optical centre, world metres.
    pub position_m: DVec3,
    /// Rotation optical → world.
    pub orientation: DQuat,
}

impl CameraPose {
    /// The camera pose for a vehicle at `vehicle_position_m` with attitude `vehicle_attitude`
    /// (body → world).
    pub fn from_vehicle(mount: &Mount, vehicle_position_m: DVec3, vehicle_attitude: DQuat) -> Self {
        let q = vehicle_attitude.normalize();
        CameraPose {
            position_m: vehicle_position_m + q * DVec3::from_array(mount.position_m),
            orientation: (q * mount.body_from_optical()).normalize(),
        }
    }

    /// The same pose shifted by `offset_m` along its own optical x axis (the projector).
    pub fn shifted_along_x(&self, offset_m: f64) -> Self {
        CameraPose {
            position_m: self.position_m + self.orientation * DVec3::new(offset_m, 0.0, 0.0),
            orientation: self.orientation,
        }
    }

    /// Rotation matrix optical → world.
    pub fn rotation(&self) -> DMat3 {
        DMat3::from_quat(self.orientation)
    }
}

/// Roll, pitch, yaw in degrees (ZYX convention) of a body → world attitude.
pub fn attitude_rpy_deg(q: DQuat) -> [f64; 3] {
    let (yaw, pitch, roll) = q.normalize().to_euler(glam::EulerRot::ZYX);
    [roll.to_degrees(), pitch.to_degrees(), yaw.to_degrees()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_mount_looks_down_with_image_top_forward() {
        let pose = CameraPose::from_vehicle(
            &Mount::default(),
            DVec3::new(0.0, 0.0, 2.0),
            DQuat::IDENTITY,
        );
        let z = pose.orientation * DVec3::Z;
        let y = pose.orientation * DVec3::Y;
        let x = pose.orientation * DVec3::X;
        assert!((z - DVec3::new(0.0, 0.0, -1.0)).length() < 1e-12);
        // Image "up" (−y) toward the nose (+x body).
        assert!((-y - DVec3::X).length() < 1e-12);
        assert!((x - DVec3::new(0.0, -1.0, 0.0)).length() < 1e-12);
        assert!((pose.position_m.z - 1.95).abs() < 1e-12);
    }

    #[test]
    fn project_inverts_ray() {
        let k = Intrinsics {
            fx: 580.0,
            fy: 580.0,
            cx: 319.5,
            cy: 239.5,
        };
        let p = k.ray(100.0, 50.0) * 2.5;
        let (u, v) = k.project(p);
        assert!((u - 100.0).abs() < 1e-9 && (v - 50.0).abs() < 1e-9);
    }
}
