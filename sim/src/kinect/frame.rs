//! [`DepthFrame`]: one Kinect depth image with its metadata.

use glam::{DQuat, DVec3};

use super::camera::Intrinsics;

/// A depth image as the Kinect delivers it: u16 millimetres, 0 = no reading, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthFrame {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Depth along the optical axis, millimetres; 0 = no reading.
    pub depth_mm: Vec<u16>,
    /// Camera intrinsics.
    pub intrinsics: Intrinsics,
    /// Shutter counter (0-based; dropped frames leave gaps).
    pub frame_index: u64,
    /// Shutter time, seconds.
    pub capture_time_s: f64,
    /// Delivery time, seconds (capture time + latency).
    pub delivered_time_s: f64,
    /// Camera optical centre in the world, metres.
    pub camera_position_m: DVec3,
    /// Rotation optical → world.
    pub camera_orientation: DQuat,
    /// Vehicle attitude at the shutter: [roll, pitch, yaw] degrees (ZYX).
    pub vehicle_attitude_rpy_deg: [f64; 3],
    /// `true` when this is an earlier frame's data delivered again.
    pub stale: bool,
}

impl DepthFrame {
    /// An all-zero frame of the given size.
    pub fn blank(width: u32, height: u32, intrinsics: Intrinsics) -> Self {
        DepthFrame {
            width,
            height,
            depth_mm: vec![0; width as usize * height as usize],
            intrinsics,
            frame_index: 0,
            capture_time_s: 0.0,
            delivered_time_s: 0.0,
            camera_position_m: DVec3::ZERO,
            camera_orientation: DQuat::IDENTITY,
            vehicle_attitude_rpy_deg: [0.0; 3],
            stale: false,
        }
    }

    /// Fraction of pixels with a reading.
    pub fn valid_fraction(&self) -> f64 {
        if self.depth_mm.is_empty() {
            return 0.0;
        }
        self.depth_mm.iter().filter(|&&d| d != 0).count() as f64 / self.depth_mm.len() as f64
    }
}
