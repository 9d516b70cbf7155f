//! What a dataset is made from: a dataset scene (a camera carried along a path) or a landing
//! scenario (flown, with its companion, sampling the down-facing camera), and producing the
//! frames of either.

use super::capture::FrameContext;
use super::error::ExportError;
use super::path;
use super::scene::{self, DatasetScene};
use crate::format::{self, Scenario};
use crate::runner::{RunOptions, Runner};
use sim::kinect::{CameraPose, Kinect, KinectConfig, Mount, RendererChoice};
use std::path::{Path, PathBuf};

/// A flight frame is taken only while the camera is at least this high above the ground
/// under it, metres: below, the Kinect (0.5 m minimum range) sees little of the ground.
pub const MIN_FLIGHT_HEIGHT_M: f64 = 1.0;

/// One input of `landsim dataset`.
#[derive(Debug, Clone)]
pub enum Source {
    /// A dataset scene file (`[path]` at the top level).
    Scene(Box<DatasetScene>),
    /// A scenario file with a depth camera.
    Flight(Box<Scenario>),
}

impl Source {
    /// The scene or scenario name.
    pub fn name(&self) -> &str {
        match self {
            Source::Scene(s) => &s.name,
            Source::Flight(s) => &s.name,
        }
    }

    /// The file it was read from.
    pub fn path(&self) -> &Path {
        match self {
            Source::Scene(s) => &s.path,
            Source::Flight(s) => &s.path,
        }
    }

    /// The frames exported when the user does not say: a dataset scene's `frames`; 100 for
    /// a flight.
    pub fn default_frames(&self) -> usize {
        match self {
            Source::Scene(s) => s.file.frames,
            Source::Flight(_) => 100,
        }
    }
}

/// Whether TOML text is a dataset scene (it has a top-level `path` table) rather than a
/// scenario.
fn is_dataset_scene(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| t.get("path").is_some_and(|v| v.is_table()))
}

/// Reads one file as a dataset scene or a scenario (which must carry a depth camera).
pub fn open_file(file: &Path) -> Result<Source, ExportError> {
    let limit = landsim_files::Limit::new(
        crate::format::load::SCENARIO_FILE_LIMIT.bytes,
        "a dataset scene or scenario file",
    );
    let text = landsim_files::read_text_limited(file, limit)?;
    if is_dataset_scene(&text) {
        return Ok(Source::Scene(Box::new(scene::parse_scene(file, &text)?)));
    }
    let s = format::parse(file, &text)?;
    if s.file.sensors.depth_camera.is_none() {
        return Err(ExportError::NoCamera {
            path: file.to_path_buf(),
        });
    }
    Ok(Source::Flight(Box::new(s)))
}

/// The sources of a file, or of every `*.toml` directly in a folder (sorted by name;
/// scenarios without a depth camera are skipped and named in the second list).
pub fn open(path: &Path) -> Result<(Vec<Source>, Vec<PathBuf>), ExportError> {
    if !path.is_dir() {
        return Ok((vec![open_file(path)?], Vec::new()));
    }
    let files = crate::suite::discover(path).map_err(|source| ExportError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let (mut sources, mut skipped) = (Vec::new(), Vec::new());
    for f in files {
        match open_file(&f) {
            Ok(s) => sources.push(s),
            Err(ExportError::NoCamera { path }) => skipped.push(path),
            Err(e) => return Err(e),
        }
    }
    if sources.is_empty() {
        return Err(ExportError::NoSources {
            path: path.to_path_buf(),
        });
    }
    Ok((sources, skipped))
}

/// How frames are taken.
#[derive(Debug, Clone, Copy)]
pub struct CaptureOptions {
    /// Overrides the scene's or scenario's seed.
    pub seed: Option<u64>,
    /// Depth renderer.
    pub renderer: RendererChoice,
    /// Time between frames of a flight, seconds.
    pub flight_interval_s: f64,
    /// Clean depth (no error model).
    pub ideal: bool,
}

/// The sink frames go to: the frame, its object ids and its context.
pub type Sink<'a> =
    dyn FnMut(&sim::kinect::DepthFrame, &[u16], &FrameContext<'_>) -> Result<(), ExportError> + 'a;

fn camera_config(cfg: &KinectConfig, ideal: bool) -> KinectConfig {
    if ideal {
        cfg.clone().into_ideal()
    } else {
        cfg.clone()
    }
}

/// Produces up to `frames` frames of `source` into `sink`, in order; returns how many.
pub fn produce(
    source: &Source,
    frames: usize,
    options: &CaptureOptions,
    sink: &mut Sink<'_>,
) -> Result<usize, ExportError> {
    match source {
        Source::Scene(s) => produce_scene(s, frames, options, sink),
        Source::Flight(s) => produce_flight(s, frames, options, sink),
    }
}

fn produce_scene(
    s: &DatasetScene,
    frames: usize,
    options: &CaptureOptions,
    sink: &mut Sink<'_>,
) -> Result<usize, ExportError> {
    let scene = s.file.world.scene();
    let mut cfg = camera_config(&s.file.camera, options.ideal);
    // The path gives the optical centre itself: no offset from a body.
    cfg.mount = Mount {
        position_m: [0.0; 3],
        rpy_deg: [0.0; 3],
    };
    let seed = options.seed.unwrap_or(s.file.seed);
    let mut kinect = Kinect::new(&scene, &cfg, options.renderer, seed)
        .map_err(|e| ExportError::Camera(e.to_string()))?;
    let body_from_optical = cfg.mount.body_from_optical();
    let source = s.path.display().to_string();
    for k in 0..frames {
        let pose = path::pose(&s.file.path, k, |x, y| scene.terrain_height_at(x, y));
        // The vehicle attitude whose mount puts the optical frame at the path's orientation.
        let attitude = (pose.orientation * body_from_optical.inverse()).normalize();
        let (frame, ids) = kinect.capture_now(pose.position_m, attitude, pose.time_s);
        let ctx = FrameContext {
            scene: &s.name,
            description: s.file.description.as_deref(),
            source: &source,
            seed,
            camera_height_m: s.file.path.height_m,
            vehicle_attitude_rpy_deg: None,
        };
        sink(frame, ids, &ctx)?;
    }
    Ok(frames)
}

fn produce_flight(
    s: &Scenario,
    frames: usize,
    options: &CaptureOptions,
    sink: &mut Sink<'_>,
) -> Result<usize, ExportError> {
    let Some(camera) = &s.file.sensors.depth_camera else {
        return Err(ExportError::NoCamera {
            path: s.path.clone(),
        });
    };
    let cfg = camera_config(camera, options.ideal);
    let seed = options.seed.unwrap_or(s.file.seed);
    let run_options = RunOptions {
        seed: Some(seed),
        tlog: None,
        renderer: options.renderer,
        mcap: None,
    };
    let mut runner =
        Runner::new(s, &run_options).map_err(|e| ExportError::Flight(e.to_string()))?;
    let scene = runner.plant().scene().clone();
    let mut kinect = Kinect::new(&scene, &cfg, options.renderer, seed)
        .map_err(|e| ExportError::Camera(e.to_string()))?;
    let source = s.path.display().to_string();
    let mut taken = 0;
    let mut next_s = 0.0;
    while taken < frames && runner.ended().is_none() {
        while runner.time_s() + 1e-9 < next_s && runner.ended().is_none() {
            runner
                .step()
                .map_err(|e| ExportError::Flight(e.to_string()))?;
        }
        next_s += options.flight_interval_s;
        let truth = runner.plant().truth();
        let pose = CameraPose::from_vehicle(&cfg.mount, truth.position_m, truth.attitude);
        let height =
            pose.position_m.z - scene.terrain_height_at(pose.position_m.x, pose.position_m.y);
        if height < MIN_FLIGHT_HEIGHT_M || runner.ended().is_some() {
            continue;
        }
        let rpy = sim::kinect::camera::attitude_rpy_deg(truth.attitude);
        let (frame, ids) = kinect.capture_now(truth.position_m, truth.attitude, runner.time_s());
        let ctx = FrameContext {
            scene: &s.name,
            description: s.file.description.as_deref(),
            source: &source,
            seed,
            camera_height_m: height,
            // ArduPilot signs: roll right wing down, pitch nose up (FLU pitch is nose down).
            vehicle_attitude_rpy_deg: Some([rpy[0], -rpy[1], rpy[2]]),
        };
        sink(frame, ids, &ctx)?;
        taken += 1;
    }
    Ok(taken)
}
