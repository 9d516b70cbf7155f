//! `run.mcap`: a replay of one run for Foxglove, in its well-known schemas (JSON encoding).
//!
//! | topic | schema | when |
//! |---|---|---|
//! | `/scene` | `foxglove.SceneUpdate` | t = 0: the ground, obstacles (boxes as cubes, cylinders and cones as cylinders, ramps and meshes as triangles) and pits |
//! | `/tf` | `foxglove.FrameTransform` | `world → base_link` at every trajectory sample (50 Hz); `world → camera` at every rendered depth frame |
//! | `/track` | `foxglove.PosesInFrame` | t = 0: the whole flown track in `world` |
//! | `/camera/depth` | `foxglove.RawImage` `16UC1` | every rendered depth frame (millimetres, 0 = no reading) |
//! | `/camera/mask` | `foxglove.RawImage` `mono8` | the companion's detector mask of every depth frame it classified (255 floor, 127 unknown, 0 obstacle), beside its depth frame |
//! | `/events` | `foxglove.Log` | every event of `result.json` at its time |
//! | `/checks` | `foxglove.Log` | at the end: one message per check (INFO passed, ERROR failed) with value and limit |
//!
//! Every `log_time` and `publish_time` is simulated time in nanoseconds, so a replay scrubs on
//! the simulation's own clock; per topic they never decrease. Frames are written as they are
//! rendered (the writer buffers one chunk, never a run's frames), in zstd-compressed chunks,
//! into a temporary file that is renamed into place by [`McapRecorder::finish`]: a run that
//! fails leaves no `run.mcap`.

use crate::report::RunResult;
use crate::runner::trajectory::TrajectorySample;
use glam::{DQuat, DVec3};
use landsim_files::AtomicFile;
use mcap::records::MessageHeader;
use serde_json::{json, Value};
use sim::scene::{Scene, Shape};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The replay's file name in a run folder.
pub const MCAP_FILE: &str = "run.mcap";

/// The frame every world-fixed message is in.
pub const WORLD_FRAME: &str = "world";
/// The vehicle's body frame (FLU).
pub const BODY_FRAME: &str = "base_link";
/// The depth camera's optical frame (x right, y down, z along the optical axis).
pub const CAMERA_FRAME: &str = "camera";

/// Topics of the replay, in the order of the table above.
pub const TOPICS: [&str; 7] = [
    "/scene",
    "/tf",
    "/track",
    "/camera/depth",
    "/camera/mask",
    "/events",
    "/checks",
];

/// Writing the replay failed.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct McapError {
    /// The replay file.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

/// Channel ids of the replay's topics.
#[derive(Debug, Clone, Copy)]
struct Channels {
    scene: u16,
    tf: u16,
    track: u16,
    depth: u16,
    mask: u16,
    events: u16,
    checks: u16,
}

/// A replay being written; see the [module documentation](self).
pub struct McapRecorder {
    writer: mcap::Writer<mcap::write::NoSeek<AtomicFile>>,
    channels: Channels,
    path: PathBuf,
    sequence: u32,
}

impl std::fmt::Debug for McapRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapRecorder")
            .field("path", &self.path)
            .field("messages", &self.sequence)
            .finish_non_exhaustive()
    }
}

/// Simulated seconds as nanoseconds (negative and non-finite times clamp to 0).
pub fn sim_time_ns(time_s: f64) -> u64 {
    if time_s.is_finite() && time_s > 0.0 {
        (time_s * 1e9).round() as u64
    } else {
        0
    }
}

/// A foxglove `time` of simulated seconds.
fn stamp(time_s: f64) -> Value {
    let ns = sim_time_ns(time_s);
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

fn vec3(v: DVec3) -> Value {
    json!({ "x": v.x, "y": v.y, "z": v.z })
}

fn quat(q: DQuat) -> Value {
    json!({ "x": q.x, "y": q.y, "z": q.z, "w": q.w })
}

fn colour(rgba: [f64; 4]) -> Value {
    json!({ "r": rgba[0], "g": rgba[1], "b": rgba[2], "a": rgba[3] })
}

/// The rotation of a shape's `rpy_deg` (R = Rz(yaw)·Ry(pitch)·Rx(roll), as
/// [`sim::scene::rotation_from_rpy_deg`]).
fn rpy_quat(rpy_deg: [f64; 3]) -> DQuat {
    DQuat::from_euler(
        glam::EulerRot::ZYX,
        rpy_deg[2].to_radians(),
        rpy_deg[1].to_radians(),
        rpy_deg[0].to_radians(),
    )
}

/// The body → world rotation of a trajectory sample's aviation attitude (the inverse of
/// [`crate::runner::attitude_deg`]).
fn sample_quat(s: &TrajectorySample) -> DQuat {
    let [roll, pitch, yaw] = s.attitude_deg;
    DQuat::from_euler(
        glam::EulerRot::ZYX,
        yaw.to_radians(),
        -pitch.to_radians(),
        roll.to_radians(),
    )
}

/// Standard base64 (RFC 4648, padded): `bytes` fields of foxglove's JSON schemas.
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for (k, shift) in [18u32, 12, 6, 0].into_iter().enumerate() {
            if k <= chunk.len() {
                out.push(char::from(ALPHABET[((n >> shift) & 63) as usize]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The JSON schema of a foxglove message (the field names and types the panels read).
fn schema(name: &str) -> Value {
    let num = json!({ "type": "number" });
    let int = json!({ "type": "integer", "minimum": 0 });
    let string = json!({ "type": "string" });
    let xyz = json!({ "type": "object", "properties": { "x": num, "y": num, "z": num } });
    let xyzw =
        json!({ "type": "object", "properties": { "x": num, "y": num, "z": num, "w": num } });
    let time = json!({ "type": "object", "properties": { "sec": int, "nsec": int } });
    let rgba =
        json!({ "type": "object", "properties": { "r": num, "g": num, "b": num, "a": num } });
    let pose = json!({ "type": "object", "properties": { "position": xyz, "orientation": xyzw } });
    let array = |item: Value| json!({ "type": "array", "items": item });
    let properties = match name {
        "foxglove.FrameTransform" => json!({
            "timestamp": time, "parent_frame_id": string, "child_frame_id": string,
            "translation": xyz, "rotation": xyzw,
        }),
        "foxglove.PosesInFrame" => json!({
            "timestamp": time, "frame_id": string, "poses": array(pose.clone()),
        }),
        "foxglove.RawImage" => json!({
            "timestamp": time, "frame_id": string, "width": int, "height": int,
            "encoding": string, "step": int,
            "data": { "type": "string", "contentEncoding": "base64" },
        }),
        "foxglove.Log" => json!({
            "timestamp": time, "level": { "type": "integer", "enum": [0, 1, 2, 3, 4, 5] },
            "message": string, "name": string, "file": string, "line": int,
        }),
        _ => {
            let cube = json!({ "type": "object", "properties": {
                "pose": pose, "size": xyz, "color": rgba } });
            let cylinder = json!({ "type": "object", "properties": {
                "pose": pose, "size": xyz, "bottom_scale": num, "top_scale": num, "color": rgba } });
            let triangles = json!({ "type": "object", "properties": {
                "pose": pose, "points": array(xyz.clone()), "color": rgba,
                "colors": array(rgba.clone()), "indices": array(int.clone()) } });
            let entity = json!({ "type": "object", "properties": {
                "timestamp": time, "frame_id": string, "id": string, "lifetime": time,
                "frame_locked": { "type": "boolean" },
                "metadata": array(json!({ "type": "object", "properties": { "key": string, "value": string } })),
                "arrows": array(json!({})), "cubes": array(cube), "spheres": array(json!({})),
                "cylinders": array(cylinder), "lines": array(json!({})),
                "triangles": array(triangles), "texts": array(json!({})), "models": array(json!({})),
            } });
            json!({ "deletions": array(json!({})), "entities": array(entity) })
        }
    };
    json!({ "title": name, "type": "object", "properties": properties })
}

/// A scene entity with its primitives (every array present, as the panels expect).
fn entity(
    id: &str,
    name: &str,
    cubes: Vec<Value>,
    cylinders: Vec<Value>,
    triangles: Vec<Value>,
) -> Value {
    json!({
        "timestamp": stamp(0.0), "frame_id": WORLD_FRAME, "id": id,
        "lifetime": { "sec": 0, "nsec": 0 }, "frame_locked": false,
        "metadata": [{ "key": "name", "value": name }],
        "arrows": [], "cubes": cubes, "spheres": [], "cylinders": cylinders, "lines": [],
        "triangles": triangles, "texts": [], "models": [],
    })
}

const OBSTACLE_RGBA: [f64; 4] = [0.85, 0.45, 0.2, 0.85];
const GROUND_RGBA: [f64; 4] = [0.55, 0.6, 0.55, 1.0];
const PIT_RGBA: [f64; 4] = [0.1, 0.1, 0.12, 0.9];

/// The scene as one `foxglove.SceneUpdate`.
pub fn scene_update(scene: &Scene) -> Value {
    let mut entities = Vec::with_capacity(scene.obstacles.len() + scene.pits.len() + 1);
    // The ground: a thin slab of 40 m, tilted to the scene's slope, its top at z = 0 under
    // the origin.
    let normal = DVec3::from_array(scene.ground.normal());
    let tilt = DQuat::from_rotation_arc(DVec3::Z, normal.normalize_or(DVec3::Z));
    let slab = 0.02;
    entities.push(entity(
        "ground",
        "ground",
        vec![json!({
            "pose": { "position": vec3(-0.5 * slab * normal), "orientation": quat(tilt) },
            "size": vec3(DVec3::new(40.0, 40.0, slab)), "color": colour(GROUND_RGBA),
        })],
        Vec::new(),
        Vec::new(),
    ));
    for (i, o) in scene.obstacles.iter().enumerate() {
        let center = DVec3::from_array(o.shape.center());
        let pose =
            json!({ "position": vec3(center), "orientation": quat(rpy_quat(o.shape.rpy_deg())) });
        let (mut cubes, mut cylinders, mut triangles) = (Vec::new(), Vec::new(), Vec::new());
        match &o.shape {
            Shape::Box { size_m, .. } => cubes.push(json!({
                "pose": pose, "size": vec3(DVec3::from_array(*size_m)), "color": colour(OBSTACLE_RGBA),
            })),
            Shape::Cylinder {
                radius_m, length_m, ..
            } => cylinders.push(json!({
                "pose": pose, "size": vec3(DVec3::new(2.0 * radius_m, 2.0 * radius_m, *length_m)),
                "bottom_scale": 1.0, "top_scale": 1.0, "color": colour(OBSTACLE_RGBA),
            })),
            Shape::Cone {
                radius_m, height_m, ..
            } => cylinders.push(json!({
                "pose": pose, "size": vec3(DVec3::new(2.0 * radius_m, 2.0 * radius_m, *height_m)),
                "bottom_scale": 1.0, "top_scale": 0.0, "color": colour(OBSTACLE_RGBA),
            })),
            Shape::Ramp { size_m, .. } => {
                let [a, b, c] = size_m.map(|v| 0.5 * v);
                // The wedge: a bottom rectangle and the top edge over local +x.
                let points = [
                    [-a, -b, -c],
                    [a, -b, -c],
                    [a, b, -c],
                    [-a, b, -c],
                    [a, -b, c],
                    [a, b, c],
                ];
                let faces: [[u32; 3]; 8] = [
                    [0, 2, 1],
                    [0, 3, 2],
                    [1, 2, 5],
                    [1, 5, 4],
                    [0, 4, 5],
                    [0, 5, 3],
                    [0, 1, 4],
                    [3, 5, 2],
                ];
                triangles.push(triangle_list(pose, &points, &faces));
            }
            Shape::Mesh {
                vertices_m,
                triangles: faces,
                ..
            } => triangles.push(triangle_list(pose, vertices_m, faces)),
        }
        entities.push(entity(
            &format!("obstacle {i}"),
            &scene.obstacle_name(i),
            cubes,
            cylinders,
            triangles,
        ));
    }
    for (i, p) in scene.pits.iter().enumerate() {
        let name = p.name.clone().unwrap_or_else(|| format!("pit {i}"));
        entities.push(entity(
            &format!("pit {i}"),
            &name,
            vec![json!({
                "pose": {
                    "position": vec3(DVec3::new(p.center_m[0], p.center_m[1], -0.5 * p.depth_m)),
                    "orientation": quat(rpy_quat([0.0, 0.0, p.yaw_deg])),
                },
                "size": vec3(DVec3::new(p.size_m[0], p.size_m[1], p.depth_m)),
                "color": colour(PIT_RGBA),
            })],
            Vec::new(),
            Vec::new(),
        ));
    }
    json!({ "deletions": [], "entities": entities })
}

/// A `foxglove.TriangleListPrimitive` of indexed triangles.
fn triangle_list(pose: Value, points: &[[f64; 3]], faces: &[[u32; 3]]) -> Value {
    let points: Vec<Value> = points.iter().map(|p| vec3(DVec3::from_array(*p))).collect();
    let indices: Vec<u32> = faces.iter().flatten().copied().collect();
    json!({
        "pose": pose, "points": points, "color": colour(OBSTACLE_RGBA), "colors": [],
        "indices": indices,
    })
}

/// A `foxglove.FrameTransform` of `child` in `parent` at `time_s`.
fn frame_transform(time_s: f64, parent: &str, child: &str, at: DVec3, rotation: DQuat) -> Value {
    json!({
        "timestamp": stamp(time_s), "parent_frame_id": parent, "child_frame_id": child,
        "translation": vec3(at), "rotation": quat(rotation),
    })
}

/// A `foxglove.RawImage`.
fn raw_image(
    time_s: f64,
    width: u32,
    height: u32,
    encoding: &str,
    step: u32,
    data: &[u8],
) -> Value {
    json!({
        "timestamp": stamp(time_s), "frame_id": CAMERA_FRAME, "width": width, "height": height,
        "encoding": encoding, "step": step, "data": base64(data),
    })
}

/// Foxglove log levels.
mod level {
    pub const INFO: u8 = 2;
    pub const WARNING: u8 = 3;
    pub const ERROR: u8 = 4;
}

/// A `foxglove.Log`.
fn log(time_s: f64, level: u8, name: &str, message: &str) -> Value {
    json!({
        "timestamp": stamp(time_s), "level": level, "message": message, "name": name,
        "file": "", "line": 0,
    })
}

impl McapRecorder {
    /// Starts `path` (its folder must exist) with the schemas, channels and the scene.
    pub fn create(path: &Path, scene: &Scene) -> Result<McapRecorder, McapError> {
        let fail = |message: String| McapError {
            path: path.to_path_buf(),
            message,
        };
        let file = AtomicFile::create(path).map_err(|e| fail(e.to_string()))?;
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            // No worker threads: a suite already runs one replay per core, and one thread
            // gives the same bytes on every machine.
            .compression_threads(0)
            .disable_seeking(true)
            .profile("")
            .library(concat!("landsim ", env!("CARGO_PKG_VERSION")))
            .create(mcap::write::NoSeek::new(file))
            .map_err(|e| fail(e.to_string()))?;
        let mut schemas = BTreeMap::new();
        for name in [
            "foxglove.SceneUpdate",
            "foxglove.FrameTransform",
            "foxglove.PosesInFrame",
            "foxglove.RawImage",
            "foxglove.Log",
        ] {
            let id = writer
                .add_schema(name, "jsonschema", schema(name).to_string().as_bytes())
                .map_err(|e| fail(e.to_string()))?;
            schemas.insert(name, id);
        }
        let mut channel = |topic: &str, schema: &str| {
            writer
                .add_channel(schemas[schema], topic, "json", &BTreeMap::new())
                .map_err(|e| fail(e.to_string()))
        };
        let channels = Channels {
            scene: channel(TOPICS[0], "foxglove.SceneUpdate")?,
            tf: channel(TOPICS[1], "foxglove.FrameTransform")?,
            track: channel(TOPICS[2], "foxglove.PosesInFrame")?,
            depth: channel(TOPICS[3], "foxglove.RawImage")?,
            mask: channel(TOPICS[4], "foxglove.RawImage")?,
            events: channel(TOPICS[5], "foxglove.Log")?,
            checks: channel(TOPICS[6], "foxglove.Log")?,
        };
        let mut recorder = McapRecorder {
            writer,
            channels,
            path: path.to_path_buf(),
            sequence: 0,
        };
        recorder.write(channels.scene, 0.0, &scene_update(scene))?;
        Ok(recorder)
    }

    /// The file the replay becomes once finished.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write(&mut self, channel_id: u16, time_s: f64, message: &Value) -> Result<(), McapError> {
        self.sequence = self.sequence.wrapping_add(1);
        let t = sim_time_ns(time_s);
        self.writer
            .write_to_known_channel(
                &MessageHeader {
                    channel_id,
                    sequence: self.sequence,
                    log_time: t,
                    publish_time: t,
                },
                message.to_string().as_bytes(),
            )
            .map_err(|e| McapError {
                path: self.path.clone(),
                message: e.to_string(),
            })
    }

    /// The vehicle's true pose at `time_s`: `world → base_link`.
    pub fn pose(
        &mut self,
        time_s: f64,
        position_m: DVec3,
        attitude: DQuat,
    ) -> Result<(), McapError> {
        let msg = frame_transform(time_s, WORLD_FRAME, BODY_FRAME, position_m, attitude);
        self.write(self.channels.tf, time_s, &msg)
    }

    /// A rendered depth frame delivered at `time_s`: its camera pose (`world → camera`), the
    /// image (`16UC1`, little-endian millimetres) and, when the companion classified it, its
    /// detector mask `mask` (`detector::mask` classes, one per pixel) as `mono8` in the
    /// polarity of the decision-frame PNGs (255 floor, 127 unknown, 0 obstacle). Image and
    /// mask carry the frame's shutter time as their `timestamp`, so the two pair up.
    pub fn depth_frame(
        &mut self,
        frame: &sim::kinect::DepthFrame,
        mask: Option<&[u8]>,
        time_s: f64,
    ) -> Result<(), McapError> {
        let tf = frame_transform(
            time_s,
            WORLD_FRAME,
            CAMERA_FRAME,
            frame.camera_position_m,
            frame.camera_orientation,
        );
        self.write(self.channels.tf, time_s, &tf)?;
        let bytes: Vec<u8> = frame
            .depth_mm
            .iter()
            .flat_map(|d| d.to_le_bytes())
            .collect();
        let image = raw_image(
            frame.capture_time_s,
            frame.width,
            frame.height,
            "16UC1",
            frame.width * 2,
            &bytes,
        );
        self.write(self.channels.depth, time_s, &image)?;
        // A mask of another size than the frame's is not this frame's: left out.
        let Some(mask) = mask.filter(|m| m.len() == frame.depth_mm.len()) else {
            return Ok(());
        };
        let bytes: Vec<u8> = mask
            .iter()
            .map(|&c| crate::suite::floor_polarity(c))
            .collect();
        let image = raw_image(
            frame.capture_time_s,
            frame.width,
            frame.height,
            "mono8",
            frame.width,
            &bytes,
        );
        self.write(self.channels.mask, time_s, &image)
    }

    /// Writes the track, the events and the checks of the finished run and renames the file
    /// into place.
    pub fn finish(
        mut self,
        result: &RunResult,
        samples: &[TrajectorySample],
    ) -> Result<PathBuf, McapError> {
        let poses: Vec<Value> = samples
            .iter()
            .map(|s| json!({ "position": vec3(DVec3::from_array(s.position_m)), "orientation": quat(sample_quat(s)) }))
            .collect();
        let track = json!({ "timestamp": stamp(0.0), "frame_id": WORLD_FRAME, "poses": poses });
        self.write(self.channels.track, 0.0, &track)?;
        for e in &result.events {
            let lvl = if e.text.contains("fallback") || e.text.contains("abort") {
                level::WARNING
            } else {
                level::INFO
            };
            let name = e.text.split(':').next().unwrap_or("").trim().to_string();
            self.write(
                self.channels.events,
                e.time_s,
                &log(e.time_s, lvl, &name, &e.text),
            )?;
        }
        let end = result.sim_time_s;
        for c in &result.checks {
            let numbers = match (c.value, c.limit) {
                (Some(v), Some(l)) => format!(" (value {v:.3}, limit {l:.3})"),
                (Some(v), None) => format!(" (value {v:.3})"),
                _ => String::new(),
            };
            let text = format!(
                "{} {}{numbers}: {}",
                if c.passed { "PASS" } else { "FAIL" },
                c.name,
                c.detail
            );
            let lvl = if c.passed { level::INFO } else { level::ERROR };
            self.write(self.channels.checks, end, &log(end, lvl, &c.name, &text))?;
        }
        let path = self.path.clone();
        let fail = |message: String| McapError {
            path: path.clone(),
            message,
        };
        self.writer.finish().map_err(|e| fail(e.to_string()))?;
        let file = self.writer.into_inner().into_inner();
        file.commit().map_err(|e| fail(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn base64_matches_the_rfc_vectors() {
        for (plain, encoded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), encoded, "{plain}");
        }
    }

    proptest! {
        #[test]
        fn base64_has_the_padded_length(bytes in proptest::collection::vec(any::<u8>(), 0..64)) {
            let e = base64(&bytes);
            prop_assert_eq!(e.len(), bytes.len().div_ceil(3) * 4);
            prop_assert!(e.trim_end_matches('=').bytes().all(|b| b.is_ascii_alphanumeric() || b == b'+' || b == b'/'));
        }

        #[test]
        fn sim_time_ns_is_monotonic_and_never_negative(a in -10.0f64..1e6, b in 0.0f64..1e3) {
            prop_assert!(sim_time_ns(a + b) >= sim_time_ns(a));
        }
    }

    #[test]
    fn sample_quat_inverts_attitude_deg() {
        let q = DQuat::from_euler(glam::EulerRot::ZYX, 0.4, -0.2, 0.1);
        let s = TrajectorySample {
            time_s: 0.0,
            position_m: [0.0; 3],
            velocity_mps: [0.0; 3],
            attitude_deg: crate::runner::attitude_deg(q),
            mode: 0,
            armed: false,
            battery_v: 0.0,
            target_m: [0.0; 3],
        };
        assert!(sample_quat(&s).angle_between(q) < 1e-9);
    }
}
