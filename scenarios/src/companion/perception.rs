//! The companion's perception: a depth frame and the pose estimated from MAVLink telemetry
//! in, the terrain map updated and an [`Assessment`] out. It knows nothing of the mission.
//!
//! Each trustworthy frame (fit RMS under the companion's limit) is classified by the detector
//! (with the camera's height above the take-off ground as its height prior) and fused into
//! the [`TerrainMap`]; the map then names the best landing disc (with hysteresis against the
//! mission's current target), and the newest frame's mask is checked over the target disc.

use super::config::CompanionConfig;
use detector::map::{CameraPose, Disc, MapConfig, TerrainMap};
use detector::{Attitude, DepthFrame, Detector, DetectorConfig};
use glam::{DQuat, DVec2, DVec3, EulerRot};

/// Where the depth camera sits on the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraMount {
    /// Optical centre in the body frame (FLU), m.
    pub position_m: DVec3,
    /// Rotation optical (x right, y down, z forward) → body FLU.
    pub body_from_optical: DQuat,
}

/// The vehicle's pose as the companion estimates it from telemetry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehiclePose {
    /// Position, world ENU m.
    pub position_m: DVec3,
    /// Attitude, body FLU → world ENU.
    pub attitude: DQuat,
}

/// What one frame said.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assessment {
    /// Index of the frame.
    pub frame_index: u64,
    /// The detector's fit was within the companion's RMS limit (the frame was fused).
    pub trustworthy: bool,
    /// The map's best landing disc after this frame (with hysteresis against the target).
    pub candidate: Option<Disc>,
    /// The mission's target disc, when there is one.
    pub target: Option<TargetCheck>,
    /// The vehicle's estimated height above the take-off ground, m.
    pub height_above_ground_m: f64,
}

/// The target disc as the map and the newest frame see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetCheck {
    /// The disc is all known ground on the map.
    pub map_clear: bool,
    /// Obstacle cells of the map inside the disc.
    pub map_obstacle_cells: usize,
    /// The newest frame shows no obstacle inside the disc (holes and the image outside it do
    /// not count against it).
    pub frame_clear: bool,
}

/// Detector + terrain map.
#[derive(Debug)]
pub struct Perception {
    detector: Detector,
    map: TerrainMap,
    mount: CameraMount,
    max_fit_rms_mm: f64,
    /// Height of the vehicle's reference point above its feet, m: the take-off ground lies
    /// this far below the position reported at arming.
    ground_below_vehicle_m: f64,
    ground_z_m: Option<f64>,
    mask: Vec<u8>,
    /// Centre of the search area, world [x, y].
    center: DVec2,
    /// Landing points are chosen within this distance of the centre, m.
    area_m: f64,
}

impl Perception {
    /// A perception for the companion configuration `cfg` searching around `center`, with the
    /// landing disc radius `disc_radius_m`.
    pub fn new(
        cfg: &CompanionConfig,
        mount: CameraMount,
        center: DVec2,
        disc_radius_m: f64,
        ground_below_vehicle_m: f64,
    ) -> Result<Perception, String> {
        let method = super::config::companion_method(&cfg.method)?;
        let mut det_cfg = DetectorConfig::with_method(method);
        if let Some(t) = cfg.threshold_mm {
            det_cfg.threshold.base_mm = t;
        }
        det_cfg.landing_disc_radius_m = disc_radius_m;
        let max_depth_mm = det_cfg.max_depth_mm;
        let detector = Detector::new(det_cfg).map_err(|e| format!("detector: {e}"))?;
        // The map covers the search area, what the camera sees from the search altitude
        // beyond it (the Kinect's half field of view is under 45°, so at most the altitude
        // again, tilt included) and a disc of margin.
        let half_extent_m = cfg.search_radius_m + cfg.search_altitude_m + 2.0 * disc_radius_m;
        let map = TerrainMap::new(MapConfig {
            center_m: center.to_array(),
            half_extent_m,
            max_depth_mm,
            ..MapConfig::default()
        })
        .map_err(|e| e.to_string())?;
        Ok(Perception {
            detector,
            map,
            mount,
            max_fit_rms_mm: cfg.max_fit_rms_mm,
            ground_below_vehicle_m,
            ground_z_m: None,
            mask: Vec::new(),
            center,
            // The search area and half a step beyond its outer points.
            area_m: cfg.search_radius_m + 0.5 * cfg.search_step_m,
        })
    }

    /// The landing disc radius, m.
    pub fn disc_radius_m(&self) -> f64 {
        self.detector.config().landing_disc_radius_m
    }

    /// The map.
    pub fn map(&self) -> &TerrainMap {
        &self.map
    }

    /// The map's clearest disc in the search area now (no hysteresis).
    pub fn best_disc(&mut self) -> Option<Disc> {
        let r = self.disc_radius_m();
        self.map
            .best_disc(r, None, self.center.to_array(), self.area_m)
    }

    /// The last frame's detector mask.
    pub fn mask(&self) -> &[u8] {
        &self.mask
    }

    /// Sets the take-off point from the vehicle position reported at arming.
    pub fn set_home(&mut self, home: DVec3) {
        let z = home.z - self.ground_below_vehicle_m;
        self.ground_z_m = Some(z);
        self.map.set_ground_z(z);
    }

    /// The camera pose for vehicle pose `v`.
    pub fn camera_pose(&self, v: &VehiclePose) -> (DVec3, DQuat) {
        let q = v.attitude.normalize();
        (
            v.position_m + q * self.mount.position_m,
            (q * self.mount.body_from_optical).normalize(),
        )
    }

    /// Classifies `frame` (taken at pose `pose`), fuses it and assesses the map and the
    /// mission's `target`. Landing points lie in the search area; ties between equally roomy
    /// discs go to the one nearest its centre.
    pub fn assess(
        &mut self,
        frame: &DepthFrame<'_>,
        frame_index: u64,
        pose: &VehiclePose,
        target: Option<DVec2>,
    ) -> Assessment {
        let ground_z = self.ground_z_m.unwrap_or(0.0);
        let height_above_ground_m = pose.position_m.z - ground_z;
        let (cam_pos, cam_q) = self.camera_pose(pose);
        // The detector wants aviation roll (right side down) and pitch (nose up).
        let (_, pitch_flu, roll) = pose.attitude.normalize().to_euler(EulerRot::ZYX);
        let attitude = Attitude::from_degrees(roll.to_degrees(), -pitch_flu.to_degrees());
        self.detector
            .set_camera_height_m(self.ground_z_m.map(|g| cam_pos.z - g));
        let result = if self.detector.config().method.info().needs_attitude {
            self.detector.detect_with_attitude(frame, attitude)
        } else {
            self.detector.detect(frame)
        };
        let trustworthy = result.fit_rms_mm.is_some_and(|r| r <= self.max_fit_rms_mm);
        self.mask.clear();
        self.mask.extend_from_slice(&result.mask);
        let axes = [cam_q * DVec3::X, cam_q * DVec3::Y, cam_q * DVec3::Z].map(|a| a.to_array());
        let map_pose = CameraPose {
            position: cam_pos.to_array(),
            axes,
        };
        if trustworthy {
            self.map.update(frame, &self.mask, &map_pose);
        }
        let radius = self.disc_radius_m();
        let candidate = self.map.best_disc(
            radius,
            target.map(|t| t.to_array()),
            self.center.to_array(),
            self.area_m,
        );
        let target = target.map(|t| {
            let check = self.map.check_disc(t.to_array(), radius);
            TargetCheck {
                map_clear: check.ground == check.cells && check.cells > 0,
                map_obstacle_cells: check.obstacle,
                frame_clear: trustworthy
                    && frame_disc_clear(frame, &self.mask, t, ground_z, cam_pos, cam_q, radius),
            }
        });
        Assessment {
            frame_index,
            trustworthy,
            candidate,
            target,
            height_above_ground_m,
        }
    }
}

/// Whether the disc of `radius_m` around world point (`target`, `ground_z`) is free of
/// obstacle pixels in `mask` (holes and the image outside it do not count against it; a few
/// percent of stray pixels are noise the detector's size filter would also ignore).
fn frame_disc_clear(
    frame: &DepthFrame<'_>,
    mask: &[u8],
    target: DVec2,
    ground_z: f64,
    cam_pos: DVec3,
    cam_q: DQuat,
    radius_m: f64,
) -> bool {
    let world = DVec3::new(target.x, target.y, ground_z);
    let cam = cam_q.inverse() * (world - cam_pos);
    if cam.z <= 0.05 {
        return true;
    }
    let k = frame.intrinsics();
    let (u0, v0) = (k.fx * cam.x / cam.z + k.cx, k.fy * cam.y / cam.z + k.cy);
    let r_px = radius_m * k.fx / cam.z;
    let (w, h) = (frame.width() as i64, frame.height() as i64);
    let (mut inside, mut obstacle) = (0u32, 0u32);
    let step = (r_px / 20.0).max(1.0) as usize;
    let lo_v = ((v0 - r_px).floor() as i64).max(0);
    let hi_v = ((v0 + r_px).ceil() as i64).min(h - 1);
    let lo_u = ((u0 - r_px).floor() as i64).max(0);
    let hi_u = ((u0 + r_px).ceil() as i64).min(w - 1);
    for v in (lo_v..=hi_v).step_by(step) {
        for u in (lo_u..=hi_u).step_by(step) {
            let (du, dv) = (u as f64 - u0, v as f64 - v0);
            if du * du + dv * dv > r_px * r_px {
                continue;
            }
            inside += 1;
            if mask[(v * w + u) as usize] == detector::mask::OBSTACLE {
                obstacle += 1;
            }
        }
    }
    inside == 0 || f64::from(obstacle) <= 0.03 * f64::from(inside)
}
