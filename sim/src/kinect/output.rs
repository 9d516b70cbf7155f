//! Writers: 16-bit depth PNG (Kinect convention, millimetres), colourised preview PNG, label
//! PNG (0 ground, 1 obstacle or drop-off, 2 no reading) and a JSON sidecar.
//!
//! Every file is written under a temporary name in the target directory and renamed into
//! place, so an interrupted run never leaves a half-written file that looks whole.

use std::path::Path;

use landsim_files::png::{encode_png, gray16_bytes, PngKind};

use serde::Serialize;

use super::camera::Intrinsics;
use super::frame::DepthFrame;
use super::KinectError;
use crate::scene::object_id;

fn io_err(path: &Path, e: impl std::fmt::Display) -> KinectError {
    KinectError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Writes `bytes` to `path` atomically (temporary sibling + rename; the temporary file is
/// removed on any error).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), KinectError> {
    landsim_files::write_atomic(path, bytes)
        .map_err(|e| io_err(path, format!("cannot {}: {}", e.action, e.cause)))
}

/// 16-bit greyscale PNG of the depth in millimetres (big-endian samples, as PNG requires).
pub fn depth_png(frame: &DepthFrame) -> std::io::Result<Vec<u8>> {
    encode_png(
        frame.width,
        frame.height,
        PngKind::Gray16,
        &gray16_bytes(&frame.depth_mm),
    )
}

/// Turbo-like colour ramp for t in [0, 1] (near = red, far = blue), black for no reading.
fn ramp(t: f64) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0);
    // Piecewise-linear red → yellow → green → cyan → blue.
    let stops: [[f64; 3]; 5] = [
        [220.0, 40.0, 30.0],
        [240.0, 220.0, 40.0],
        [60.0, 200.0, 70.0],
        [40.0, 200.0, 220.0],
        [40.0, 60.0, 200.0],
    ];
    let x = t * 4.0;
    let i = (x.floor() as usize).min(3);
    let f = x - i as f64;
    let mut c = [0u8; 3];
    for k in 0..3 {
        c[k] = (stops[i][k] + (stops[i + 1][k] - stops[i][k]) * f).round() as u8;
    }
    c
}

/// Colourised 8-bit RGB preview: 0.5 m red … 5 m blue, black = no reading.
pub fn preview_png(frame: &DepthFrame) -> std::io::Result<Vec<u8>> {
    let data: Vec<u8> = frame
        .depth_mm
        .iter()
        .flat_map(|&d| {
            if d == 0 {
                [0, 0, 0]
            } else {
                ramp((d as f64 - 500.0) / 4500.0)
            }
        })
        .collect();
    encode_png(frame.width, frame.height, PngKind::Rgb8, &data)
}

/// Label class of one pixel: 0 ground, 1 obstacle or drop-off, 2 no reading.
pub fn label_class(depth_mm: u16, id: u16) -> u8 {
    if depth_mm == 0 || id == object_id::NONE {
        2
    } else if id == object_id::GROUND {
        0
    } else {
        1
    }
}

/// 8-bit greyscale label PNG (values 0, 1, 2; see [`label_class`]).
pub fn label_png(frame: &DepthFrame, labels: &[u16]) -> std::io::Result<Vec<u8>> {
    let data: Vec<u8> = frame
        .depth_mm
        .iter()
        .enumerate()
        .map(|(i, &d)| label_class(d, labels.get(i).copied().unwrap_or(object_id::NONE)))
        .collect();
    encode_png(frame.width, frame.height, PngKind::Gray8, &data)
}

/// The JSON sidecar's content.
#[derive(Debug, Clone, Serialize)]
pub struct FrameSidecar {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Intrinsics, pixels.
    pub intrinsics: Intrinsics,
    /// Depth unit of `depth.png`.
    pub depth_unit: &'static str,
    /// Shutter counter.
    pub frame_index: u64,
    /// Shutter time, seconds.
    pub capture_time_s: f64,
    /// Delivery time, seconds.
    pub delivered_time_s: f64,
    /// Whether the data is a stale re-delivery.
    pub stale: bool,
    /// Camera optical centre in the world (ENU), metres.
    pub camera_position_m: [f64; 3],
    /// Rotation optical → world as [x, y, z, w].
    pub camera_orientation_xyzw: [f64; 4],
    /// Vehicle attitude [roll, pitch, yaw], degrees.
    pub vehicle_attitude_rpy_deg: [f64; 3],
    /// Fraction of pixels with a reading.
    pub valid_fraction: f64,
}

impl FrameSidecar {
    /// The sidecar of `frame`.
    pub fn of(frame: &DepthFrame) -> Self {
        FrameSidecar {
            width: frame.width,
            height: frame.height,
            intrinsics: frame.intrinsics,
            depth_unit: "mm",
            frame_index: frame.frame_index,
            capture_time_s: frame.capture_time_s,
            delivered_time_s: frame.delivered_time_s,
            stale: frame.stale,
            camera_position_m: frame.camera_position_m.to_array(),
            camera_orientation_xyzw: frame.camera_orientation.to_array(),
            vehicle_attitude_rpy_deg: frame.vehicle_attitude_rpy_deg,
            valid_fraction: frame.valid_fraction(),
        }
    }
}

/// Writes `depth.png`, `preview.png`, `labels.png` and `frame.json` into `dir` (created if
/// missing), each atomically. Errors name the offending path.
pub fn write_frame_bundle(
    dir: &Path,
    frame: &DepthFrame,
    labels: &[u16],
) -> Result<(), KinectError> {
    let n = frame.width as usize * frame.height as usize;
    if frame.depth_mm.len() != n {
        return Err(io_err(
            dir,
            format!("frame has {} pixels, expected {n}", frame.depth_mm.len()),
        ));
    }
    if labels.len() != n {
        return Err(io_err(
            dir,
            format!("label buffer has {} pixels, expected {n}", labels.len()),
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
    let depth = dir.join("depth.png");
    write_atomic(&depth, &depth_png(frame).map_err(|e| io_err(&depth, e))?)?;
    let preview = dir.join("preview.png");
    write_atomic(
        &preview,
        &preview_png(frame).map_err(|e| io_err(&preview, e))?,
    )?;
    let lab = dir.join("labels.png");
    write_atomic(
        &lab,
        &label_png(frame, labels).map_err(|e| io_err(&lab, e))?,
    )?;
    let json = dir.join("frame.json");
    let text = serde_json::to_vec_pretty(&FrameSidecar::of(frame)).map_err(|e| io_err(&json, e))?;
    write_atomic(&json, &text)
}
