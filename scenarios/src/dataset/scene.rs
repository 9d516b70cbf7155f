//! Dataset scenes (`scenarios/datasets/*.toml`): a `[world]` exactly as in a scenario, a
//! depth camera and the path a ground robot carries it along. Loading checks the meaning of
//! every field and names the file, line, column and field of the first error, as the
//! scenario loader does (errors are [`ScenarioError`]s).
//!
//! ```toml
//! name = "lab_1"
//! seed = 1
//! frames = 300                   # default for `--frames`
//!
//! [world]                        # the scenario [world] schema (no wind)
//! [[world.obstacles]]
//! kind = "box"
//! center_m = [3, 0, 0.4]
//! size_m = [0.6, 0.6, 0.8]
//!
//! [camera]                       # the Kinect, as [sensors.depth_camera]; no `mount`
//!
//! [path]
//! waypoints_m = [[0, 0], [2, 0], [2, 1.5]]
//! height_m = 0.4                 # optical centre above the floor
//! pitch_down_deg = 20            # below the horizon
//! speed_mps = 0.3
//! frame_interval_s = 0.2
//! roll_amplitude_deg = 0         # sinusoidal roll about the optical axis (dataset 3)
//! roll_period_s = 6
//! pitch_amplitude_deg = 0        # sinusoidal pitch about the nominal pitch
//! pitch_period_s = 9
//! ```

use crate::format::location::{line_col, locate_field};
use crate::format::schema::World;
use crate::format::ScenarioError;
use serde::{Deserialize, Serialize};
use sim::limits;
use std::path::{Path, PathBuf};

/// A dataset scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetSceneFile {
    /// Name used in the frames' records; defaults to the file stem.
    #[serde(default)]
    pub name: Option<String>,
    /// One line saying what the set is for.
    #[serde(default)]
    pub description: Option<String>,
    /// Seed of the camera's noise streams (overridden by `--seed`).
    #[serde(default)]
    pub seed: u64,
    /// Frames exported when `--frames` is not given.
    #[serde(default = "default_frames")]
    pub frames: usize,
    /// The scene, in the scenario `[world]` schema (wind is not allowed: nothing flies).
    #[serde(default)]
    pub world: World,
    /// The depth camera (`[camera]`, the fields of `[sensors.depth_camera]` without `mount`).
    #[serde(default)]
    pub camera: sim::kinect::KinectConfig,
    /// The camera path.
    pub path: CameraPath,
}

fn default_frames() -> usize {
    300
}

/// `[path]`: where the robot carries the camera and how it sways.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraPath {
    /// Floor positions [x, y] the robot drives through, in order, metres (at least two).
    pub waypoints_m: Vec<[f64; 2]>,
    /// Drive back to the first waypoint after the last (a loop) instead of turning back.
    #[serde(default)]
    pub closed: bool,
    /// Height of the optical centre above the floor, metres.
    #[serde(default = "default_height")]
    pub height_m: f64,
    /// Nominal pitch below the horizon, degrees (90 = straight down).
    #[serde(default = "default_pitch")]
    pub pitch_down_deg: f64,
    /// Driving speed, m/s.
    #[serde(default = "default_speed")]
    pub speed_mps: f64,
    /// Time between frames, seconds.
    #[serde(default = "default_interval")]
    pub frame_interval_s: f64,
    /// Amplitude of the sinusoidal roll about the optical axis, degrees.
    #[serde(default)]
    pub roll_amplitude_deg: f64,
    /// Period of the roll, seconds.
    #[serde(default = "default_roll_period")]
    pub roll_period_s: f64,
    /// Amplitude of the sinusoidal pitch about `pitch_down_deg`, degrees.
    #[serde(default)]
    pub pitch_amplitude_deg: f64,
    /// Period of the pitch sway, seconds.
    #[serde(default = "default_pitch_period")]
    pub pitch_period_s: f64,
}

fn default_height() -> f64 {
    0.4
}
fn default_pitch() -> f64 {
    20.0
}
fn default_speed() -> f64 {
    0.3
}
fn default_interval() -> f64 {
    0.2
}
fn default_roll_period() -> f64 {
    6.0
}
fn default_pitch_period() -> f64 {
    9.0
}

/// The largest dataset scene file read: the scenario file limit,
/// [`crate::format::load::SCENARIO_FILE_LIMIT`] (4 MiB).
pub const DATASET_SCENE_LIMIT: landsim_files::Limit = landsim_files::Limit::new(
    crate::format::load::SCENARIO_FILE_LIMIT.bytes,
    "a dataset scene file",
);

/// A dataset scene that parsed and passed every meaning check.
#[derive(Debug, Clone)]
pub struct DatasetScene {
    /// The file it came from.
    pub path: PathBuf,
    /// Its name: `name` from the file, else the file stem.
    pub name: String,
    /// The parsed contents.
    pub file: DatasetSceneFile,
}

/// Reads and checks the dataset scene at `path` (a regular file of at most
/// [`DATASET_SCENE_LIMIT`]).
pub fn load_scene(path: &Path) -> Result<DatasetScene, ScenarioError> {
    let source = landsim_files::read_text_limited(path, DATASET_SCENE_LIMIT)
        .map_err(|e| ScenarioError::unreadable(&e))?;
    parse_scene(path, &source)
}

/// Parses and checks dataset-scene text; `path` names the file in errors.
pub fn parse_scene(path: &Path, source: &str) -> Result<DatasetScene, ScenarioError> {
    let file: DatasetSceneFile = toml::from_str(source).map_err(|e| ScenarioError {
        path: path.to_path_buf(),
        at: e.span().map(|s| line_col(source, s.start)),
        field: None,
        message: e.message().trim().to_string(),
    })?;
    validate(path, source, &file)?;
    let name = file.name.clone().unwrap_or_else(|| {
        path.file_stem().map_or_else(
            || "dataset".to_string(),
            |s| s.to_string_lossy().into_owned(),
        )
    });
    Ok(DatasetScene {
        path: path.to_path_buf(),
        name,
        file,
    })
}

fn invalid(path: &Path, source: &str, field: &str, message: impl Into<String>) -> ScenarioError {
    ScenarioError {
        path: path.to_path_buf(),
        at: locate_field(source, field),
        field: Some(field.to_string()),
        message: message.into(),
    }
}

fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

fn validate(path: &Path, source: &str, file: &DatasetSceneFile) -> Result<(), ScenarioError> {
    let bad = |field: &str, message: &str| invalid(path, source, field, message);
    if file.frames == 0 || file.frames > 100_000 {
        return Err(bad("frames", "expected 1..=100000 frames"));
    }
    if file.world.wind != sim::plant::WindParams::default() {
        return Err(bad(
            "world.wind",
            "a dataset scene has no wind (nothing flies); remove [world.wind]",
        ));
    }
    file.world.scene().validate().map_err(|e| {
        invalid(
            path,
            source,
            &format!("world.{}", e.field),
            e.message.clone(),
        )
    })?;
    if file.camera.mount != sim::kinect::Mount::default() {
        return Err(bad(
            "camera.mount",
            "the camera pose comes from [path]; remove the mount",
        ));
    }
    file.camera.validate().map_err(|e| {
        let text = e.to_string();
        match text.split_once(": ") {
            Some((f, m)) if !f.contains(' ') => invalid(path, source, &format!("camera.{f}"), m),
            _ => invalid(path, source, "camera", text.clone()),
        }
    })?;
    let p = &file.path;
    if p.waypoints_m.len() < 2 {
        return Err(bad(
            "path.waypoints_m",
            "expected at least two [x, y] waypoints",
        ));
    }
    for (i, w) in p.waypoints_m.iter().enumerate() {
        limits::POSITION_M
            .check_all(w)
            .map_err(|m| bad(&format!("path.waypoints_m[{i}]"), &m))?;
    }
    if p.waypoints_m.windows(2).any(|w| w[0] == w[1]) {
        return Err(bad(
            "path.waypoints_m",
            "two consecutive waypoints are the same point",
        ));
    }
    if !(positive(p.height_m) && p.height_m <= 5.0) {
        return Err(bad("path.height_m", "expected a height in (0, 5] metres"));
    }
    if !(p.pitch_down_deg.is_finite() && p.pitch_down_deg > 0.0 && p.pitch_down_deg <= 90.0) {
        return Err(bad(
            "path.pitch_down_deg",
            "expected an angle in (0, 90] degrees below the horizon",
        ));
    }
    for (field, range, v) in [
        ("path.speed_mps", &limits::SPEED_MPS, p.speed_mps),
        (
            "path.frame_interval_s",
            &limits::DURATION_S,
            p.frame_interval_s,
        ),
        ("path.roll_period_s", &limits::DURATION_S, p.roll_period_s),
        ("path.pitch_period_s", &limits::DURATION_S, p.pitch_period_s),
    ] {
        range.check(v).map_err(|m| bad(field, &m))?;
    }
    if !(p.roll_amplitude_deg.is_finite() && (0.0..=60.0).contains(&p.roll_amplitude_deg)) {
        return Err(bad(
            "path.roll_amplitude_deg",
            "expected an amplitude in [0, 60] degrees",
        ));
    }
    let lowest = p.pitch_down_deg - p.pitch_amplitude_deg;
    let highest = p.pitch_down_deg + p.pitch_amplitude_deg;
    if !(p.pitch_amplitude_deg.is_finite()
        && p.pitch_amplitude_deg >= 0.0
        && lowest > 0.0
        && highest <= 90.0)
    {
        return Err(bad(
            "path.pitch_amplitude_deg",
            "expected an amplitude >= 0 that keeps the pitch within (0, 90] degrees",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "seed = 3\n[path]\nwaypoints_m = [[0, 0], [2, 0]]\n";

    #[test]
    fn defaults_fill_a_minimal_file() {
        let s = parse_scene(Path::new("lab.toml"), GOOD).unwrap();
        assert_eq!(s.name, "lab");
        assert_eq!(s.file.frames, 300);
        assert_eq!(s.file.path.height_m, 0.4);
        assert_eq!(s.file.seed, 3);
    }

    #[test]
    fn errors_name_line_and_field() {
        let text = "seed = 3\n[path]\nwaypoints_m = [[0, 0], [2, 0]]\nheight_m = -1\n";
        let e = parse_scene(Path::new("lab.toml"), text).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("path.height_m"));
        assert_eq!(e.at.map(|a| a.line), Some(4));
        let text = "[path]\nwaypoints_m = [[0, 0], [2, 0]]\nspeed = 1\n";
        let e = parse_scene(Path::new("lab.toml"), text).unwrap_err();
        assert_eq!(e.at.map(|a| a.line), Some(3), "{e}");
        assert!(e.message.contains("unknown field"), "{e}");
    }

    #[test]
    fn rejects_a_mount_and_wind() {
        let text = "[camera.mount]\nrpy_deg = [0, 10, 0]\n[path]\nwaypoints_m = [[0, 0], [2, 0]]\n";
        let e = parse_scene(Path::new("x.toml"), text).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("camera.mount"));
        let text =
            "[world.wind]\nmean_enu_mps = [1, 0, 0]\n[path]\nwaypoints_m = [[0, 0], [2, 0]]\n";
        let e = parse_scene(Path::new("x.toml"), text).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("world.wind"));
    }

    proptest::proptest! {
        #[test]
        fn no_text_panics_the_loader(text in "[\\[\\]a-z_=0-9., \n\"-]{0,200}") {
            let _ = parse_scene(Path::new("x.toml"), &text);
        }

        #[test]
        fn any_numbers_in_the_path_load_or_give_a_located_error(
            h in -10f64..10.0, p in -100f64..100.0, v in -1f64..2.0, a in -30f64..90.0,
        ) {
            let text = format!(
                "[path]\nwaypoints_m = [[0, 0], [1, 0]]\nheight_m = {h}\npitch_down_deg = {p}\nspeed_mps = {v}\nroll_amplitude_deg = {a}\n"
            );
            if let Err(e) = parse_scene(Path::new("x.toml"), &text) {
                proptest::prop_assert!(e.field.as_deref().is_some_and(|f| f.starts_with("path.")));
                proptest::prop_assert!(e.at.is_some());
            }
        }
    }

    #[test]
    fn rejects_a_pitch_sway_beyond_straight_down() {
        let text = "[path]\nwaypoints_m = [[0, 0], [2, 0]]\npitch_down_deg = 80\npitch_amplitude_deg = 15\n";
        let e = parse_scene(Path::new("x.toml"), text).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("path.pitch_amplitude_deg"));
    }
}
