//! One simulated depth frame → a labelled frame of the `detector::dataset` format and its
//! line in `frames.jsonl`.

use super::labels::floor_mask;
use super::path::pitch_and_roll_deg;
use detector::dataset::{Capture, DatasetError, LabelledFrame, Meta, MASK_FLOOR};
use serde::Serialize;

/// Sensor name written into every frame's `meta.json`.
pub const SENSOR: &str = "Kinect v1 (landsim emulator)";

/// What the frame is, beyond the pixels.
#[derive(Debug, Clone)]
pub struct FrameContext<'a> {
    /// Scene or scenario name.
    pub scene: &'a str,
    /// One line about the scene.
    pub description: Option<&'a str>,
    /// Where the scene came from (the file as given), for `meta.json`'s `source`.
    pub source: &'a str,
    /// Seed of the camera noise.
    pub seed: u64,
    /// Height of the optical centre above the floor under it, metres.
    pub camera_height_m: f64,
    /// Vehicle attitude for frames from a flight.
    pub vehicle_attitude_rpy_deg: Option<[f64; 3]>,
}

/// One line of `frames.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameRecord {
    /// The frame's folder name.
    pub frame: String,
    /// Pinhole intrinsics, pixels.
    pub intrinsics: detector::Intrinsics,
    /// Pose, attitude, scene and seed.
    #[serde(flatten)]
    pub capture: Capture,
    /// Height of the optical centre above the floor, metres.
    pub camera_height_m: f64,
    /// Pixels with a reading / all pixels.
    pub valid_fraction: f64,
    /// Floor-labelled pixels with a reading / all pixels.
    pub floor_fraction: f64,
}

/// Rounded to 6 decimals (the records are for people and diffs; 1 µm, 1 µrad), with −0
/// written as 0.
fn round6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6 + 0.0
}

/// Builds the labelled frame named `name` and its record from a sim frame and its ids.
pub fn labelled_frame(
    name: &str,
    frame: &sim::kinect::DepthFrame,
    ids: &[u16],
    ctx: &FrameContext<'_>,
) -> Result<(LabelledFrame, FrameRecord), DatasetError> {
    let k = frame.intrinsics;
    let intrinsics = detector::Intrinsics {
        fx: k.fx,
        fy: k.fy,
        cx: k.cx,
        cy: k.cy,
    };
    let q = frame.camera_orientation.normalize();
    // q and −q are the same rotation: write the one with w >= 0.
    let q = if q.w < 0.0 { -q } else { q };
    let (pitch, roll) = pitch_and_roll_deg(q);
    let p = frame.camera_position_m;
    let capture = Capture {
        scene: ctx.scene.to_string(),
        seed: ctx.seed,
        time_s: round6(frame.capture_time_s),
        camera_position_m: [round6(p.x), round6(p.y), round6(p.z)],
        camera_orientation_wxyz: [round6(q.w), round6(q.x), round6(q.y), round6(q.z)],
        camera_roll_deg: round6(roll),
        camera_pitch_down_deg: round6(pitch),
        vehicle_attitude_rpy_deg: ctx
            .vehicle_attitude_rpy_deg
            .map(|a| [round6(a[0]), round6(a[1]), round6(a[2])]),
    };
    let mask = floor_mask(ids);
    let n = frame.depth_mm.len().max(1) as f64;
    let valid = frame.depth_mm.iter().filter(|&&d| d != 0).count() as f64 / n;
    let floor = mask
        .iter()
        .zip(&frame.depth_mm)
        .filter(|(&m, &d)| m == MASK_FLOOR && d != 0)
        .count() as f64
        / n;
    let mut meta = Meta::new(intrinsics);
    meta.sensor = Some(SENSOR.to_string());
    meta.source = Some(format!("landsim dataset {}", ctx.source));
    meta.scene = Some(match ctx.description {
        Some(d) => format!("{}: {d}", ctx.scene),
        None => ctx.scene.to_string(),
    });
    meta.approx_camera_height_m = Some(round6(ctx.camera_height_m));
    meta.approx_pitch_down_deg = Some(capture.camera_pitch_down_deg);
    meta.approx_roll_deg = Some(capture.camera_roll_deg);
    meta.valid_fraction = Some(round6(valid));
    meta.floor_mask = Some("exact (rendered object ids)".to_string());
    meta.capture = Some(capture.clone());
    let mut lf = LabelledFrame::new(
        meta,
        frame.width as usize,
        frame.height as usize,
        frame.depth_mm.clone(),
        Some(mask),
    )?;
    lf.name = name.to_string();
    let record = FrameRecord {
        frame: name.to_string(),
        intrinsics,
        capture,
        camera_height_m: round6(ctx.camera_height_m),
        valid_fraction: round6(valid),
        floor_fraction: round6(floor),
    };
    Ok((lf, record))
}
