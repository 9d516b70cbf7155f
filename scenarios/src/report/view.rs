//! Where a decision frame looked: the camera's pose and intrinsics at its shutter, to draw
//! the chosen landing disc into the frame's preview and the frame's footprint on the ground
//! into the top-down view.

use glam::{DQuat, DVec3};
use sim::kinect::camera::Intrinsics;

/// The camera of one depth frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameView {
    /// Frame index (as [`crate::companion::KeyFrame::frame_index`]).
    pub frame_index: u64,
    /// Optical centre, world metres.
    pub position_m: DVec3,
    /// Rotation optical → world (x right, y down, z along the optical axis).
    pub orientation: DQuat,
    /// Pinhole intrinsics, pixels.
    pub intrinsics: Intrinsics,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
}

impl FrameView {
    /// The view of `frame`.
    pub fn of(frame: &sim::kinect::DepthFrame) -> FrameView {
        FrameView {
            frame_index: frame.frame_index,
            position_m: frame.camera_position_m,
            orientation: frame.camera_orientation,
            intrinsics: frame.intrinsics,
            width: frame.width,
            height: frame.height,
        }
    }

    /// Pixel coordinates of world point `p`, if it lies in front of the camera.
    pub fn project(&self, p: DVec3) -> Option<(f64, f64)> {
        let local = self.orientation.inverse() * (p - self.position_m);
        (local.z > 1e-6).then(|| self.intrinsics.project(local))
    }

    /// Where the ray through pixel `(u, v)` meets the horizontal plane at height `z`, if it
    /// does in front of the camera.
    pub fn ground_point(&self, u: f64, v: f64, z: f64) -> Option<DVec3> {
        let dir = self.orientation * self.intrinsics.ray(u, v);
        let t = (z - self.position_m.z) / dir.z;
        (dir.z.abs() > 1e-9 && t > 0.0 && t.is_finite()).then(|| self.position_m + t * dir)
    }

    /// The image's outline on the horizontal plane at height `z`, world (x, y), closed; empty
    /// when a corner ray misses the plane (the camera looks above the horizon) or lands
    /// further than `max_range_m` from the camera.
    pub fn footprint(&self, z: f64, max_range_m: f64) -> Vec<(f64, f64)> {
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h), (0.0, 0.0)];
        let mut out = Vec::with_capacity(corners.len());
        for (u, v) in corners {
            match self.ground_point(u, v, z) {
                Some(p) if p.distance(self.position_m) <= max_range_m => out.push((p.x, p.y)),
                _ => return Vec::new(),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A camera `height` above the origin looking straight down (image top toward +x).
    fn down(height: f64) -> FrameView {
        // optical z = world −z, optical x = world −y, optical y = world −x.
        let m = glam::DMat3::from_cols(
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(0.0, 0.0, -1.0),
        );
        FrameView {
            frame_index: 0,
            position_m: DVec3::new(0.0, 0.0, height),
            orientation: DQuat::from_mat3(&m),
            intrinsics: Intrinsics {
                fx: 290.0,
                fy: 290.0,
                cx: 160.0,
                cy: 120.0,
            },
            width: 320,
            height: 240,
        }
    }

    #[test]
    fn the_point_below_projects_to_the_principal_point_and_behind_is_none() {
        let v = down(2.0);
        let (u, w) = v.project(DVec3::ZERO).unwrap();
        assert!((u - 160.0).abs() < 1e-9 && (w - 120.0).abs() < 1e-9);
        assert!(v.project(DVec3::new(0.0, 0.0, 3.0)).is_none());
    }

    #[test]
    fn the_footprint_of_a_downward_camera_is_its_field_of_view_on_the_ground() {
        let fp = down(2.0).footprint(0.0, 100.0);
        assert_eq!(fp.len(), 5);
        // 320 px at f = 290 from 2 m: 2 × 2 × 160 / 290 = 2.21 m across (along world y).
        let ys: Vec<f64> = fp.iter().map(|p| p.1).collect();
        let span = ys.iter().cloned().fold(f64::MIN, f64::max)
            - ys.iter().cloned().fold(f64::MAX, f64::min);
        assert!((span - 2.0 * 2.0 * 160.0 / 290.0).abs() < 1e-9, "{span}");
        assert!(down(2.0).footprint(0.0, 1.0).is_empty(), "beyond range");
        assert!(down(-1.0).footprint(0.0, 100.0).is_empty(), "plane behind");
    }

    proptest! {
        #[test]
        fn ground_points_project_back_to_their_pixel(u in 0.0f64..320.0, w in 0.0f64..240.0, h in 0.3f64..20.0) {
            let v = down(h);
            let p = v.ground_point(u, w, 0.0).unwrap();
            prop_assert!(p.z.abs() < 1e-9);
            let (u2, w2) = v.project(p).unwrap();
            prop_assert!((u2 - u).abs() < 1e-6 && (w2 - w).abs() < 1e-6);
        }
    }
}
