//! Loading a scenario: read, parse, check meaning, resolve parameters. Every error names the
//! file, the line and column, the field, and what was expected.

use super::location::{line_col, locate_field, LineCol};
use super::schema::{MissionStep, ScenarioFile};
use autopilot_shim::params::Params;
use std::fmt;
use std::path::{Path, PathBuf};

/// A scenario that parsed and passed every meaning check, ready to run.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file it came from.
    pub path: PathBuf,
    /// Its report name: `name` from the file, else the file stem.
    pub name: String,
    /// The parsed contents.
    pub file: ScenarioFile,
    /// ArduCopter parameters: defaults, then `parm_file`, then `[vehicle.params]`.
    pub params: Params,
}

/// Why a scenario could not be loaded.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The scenario (or referenced) file.
    pub path: PathBuf,
    /// Where in the file, when known.
    pub at: Option<LineCol>,
    /// The dotted field path, when known (e.g. `world.obstacles[0].size_m`).
    pub field: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(at) = self.at {
            write!(f, ":{}:{}", at.line, at.column)?;
        }
        if let Some(field) = &self.field {
            write!(f, ": {field}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ScenarioError {}

impl ScenarioError {
    /// The file could not be read (missing, not a regular file, over its size limit).
    pub(crate) fn unreadable(e: &landsim_files::ReadError) -> Self {
        ScenarioError {
            path: e.path().to_path_buf(),
            at: None,
            field: None,
            message: e.reason(),
        }
    }

    fn invalid(path: &Path, source: &str, field: &str, message: impl Into<String>) -> Self {
        ScenarioError {
            path: path.to_path_buf(),
            at: locate_field(source, field),
            field: Some(field.to_string()),
            message: message.into(),
        }
    }
}

/// The largest scenario or dataset scene file read: 4 MiB. The library's files are a few
/// KiB; 4 MiB holds some 40 000 obstacles, far more than any scene is meant to carry.
pub const SCENARIO_FILE_LIMIT: landsim_files::Limit =
    landsim_files::Limit::new(4 * landsim_files::MIB, "a scenario file");

/// Reads and checks the scenario at `path` (a regular file of at most
/// [`SCENARIO_FILE_LIMIT`]).
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let source = landsim_files::read_text_limited(path, SCENARIO_FILE_LIMIT)
        .map_err(|e| ScenarioError::unreadable(&e))?;
    parse(path, &source)
}

/// Parses and checks scenario text; `path` is used for messages and to resolve `parm_file`.
pub fn parse(path: &Path, source: &str) -> Result<Scenario, ScenarioError> {
    let file: ScenarioFile = toml::from_str(source).map_err(|e| parse_error(path, source, &e))?;
    validate(path, source, &file)?;
    let params = resolve_params(path, source, &file)?;
    let name = file.name.clone().unwrap_or_else(|| {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".to_string())
    });
    Ok(Scenario {
        path: path.to_path_buf(),
        name,
        file,
        params,
    })
}

fn parse_error(path: &Path, source: &str, e: &toml::de::Error) -> ScenarioError {
    let at = e.span().map(|s| line_col(source, s.start));
    // The field: the key written at the error's span when the span starts on one, else the
    // key of the `key = value` line the span falls in (a wrong value's error points at it).
    let field = e.span().and_then(|s| {
        let text = source.get(s.start..)?;
        let key: String = text
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '-')
            .collect();
        if !key.is_empty() && !key.chars().all(|c| c.is_ascii_digit()) {
            return Some(key);
        }
        let line_start = source.get(..s.start)?.rfind('\n').map_or(0, |i| i + 1);
        let before = source.get(line_start..s.start)?;
        let (k, _) = before.split_once('=')?;
        let k = k.trim();
        (!k.is_empty()).then(|| k.to_string())
    });
    ScenarioError {
        path: path.to_path_buf(),
        at,
        field,
        message: e.message().trim().to_string(),
    }
}

/// Splits a library validation message of the form `field: message` into its parts.
fn split_field_message(text: &str) -> (Option<&str>, &str) {
    match text.split_once(": ") {
        Some((field, msg)) if !field.contains(' ') => (Some(field), msg),
        _ => (None, text),
    }
}

fn prefixed_error(
    path: &Path,
    source: &str,
    prefix: &str,
    error: &dyn fmt::Display,
) -> ScenarioError {
    let text = error.to_string();
    let (field, message) = split_field_message(&text);
    let field = match field {
        Some(f) => format!("{prefix}.{f}"),
        None => prefix.to_string(),
    };
    ScenarioError::invalid(path, source, &field, message)
}

fn positive_finite(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// Meaning checks that the schema cannot express.
fn validate(path: &Path, source: &str, file: &ScenarioFile) -> Result<(), ScenarioError> {
    let v = &file.vehicle;
    if !v.start_position_m.iter().all(|x| x.is_finite()) || v.start_position_m[2] < 0.0 {
        return Err(ScenarioError::invalid(
            path,
            source,
            "vehicle.start_position_m",
            "expected finite [x, y, height] with height >= 0",
        ));
    }
    if !v.start_yaw_deg.is_finite() {
        return Err(ScenarioError::invalid(
            path,
            source,
            "vehicle.start_yaw_deg",
            "expected a finite angle in degrees",
        ));
    }
    let param_error =
        |e: sim::plant::ParamError| ScenarioError::invalid(path, source, &e.field, e.message);
    v.airframe
        .validate("vehicle.airframe")
        .map_err(param_error)?;
    v.battery.validate("vehicle.battery").map_err(param_error)?;
    file.world
        .wind
        .validate("world.wind")
        .map_err(param_error)?;
    let scene = file.world.scene();
    scene.validate().map_err(|e| {
        ScenarioError::invalid(path, source, &format!("world.{}", e.field), &e.message)
    })?;
    file.sensors
        .flight_config()
        .validate()
        .map_err(|e| prefixed_error(path, source, "sensors", &e))?;
    if let Some(camera) = &file.sensors.depth_camera {
        camera
            .validate()
            .map_err(|e| prefixed_error(path, source, "sensors.depth_camera", &e))?;
    }
    validate_mission(path, source, &file.mission)?;
    if let Some(companion) = &file.companion {
        companion
            .validate()
            .map_err(|e| prefixed_error(path, source, "companion", &e))?;
        if !file.mission.is_empty() {
            return Err(ScenarioError::invalid(
                path,
                source,
                "mission",
                "a scenario with a [companion] has no [[mission]] steps: the companion flies",
            ));
        }
        if file.sensors.depth_camera.is_none() {
            return Err(ScenarioError::invalid(
                path,
                source,
                "sensors.depth_camera",
                "the companion needs a [sensors.depth_camera] table (it may be empty)",
            ));
        }
    }
    if let Some(home) = &file.home {
        let ok = (-90.0..=90.0).contains(&home.latitude_deg)
            && (-180.0..=180.0).contains(&home.longitude_deg)
            && home.altitude_m.is_finite();
        if !ok {
            return Err(ScenarioError::invalid(
                path,
                source,
                "home",
                "expected latitude_deg in [-90, 90], longitude_deg in [-180, 180], finite altitude_m",
            ));
        }
    }
    let x = &file.expect;
    if !positive_finite(x.time_limit_s) {
        return Err(ScenarioError::invalid(
            path,
            source,
            "expect.time_limit_s",
            "expected a time > 0 seconds",
        ));
    }
    let optional_limits = [
        (
            "expect.max_touchdown_vertical_speed_mps",
            x.max_touchdown_vertical_speed_mps,
        ),
        ("expect.disarmed_within_s", x.disarmed_within_s),
        (
            "expect.hover_horizontal_rms_max_m",
            x.hover_horizontal_rms_max_m,
        ),
        (
            "expect.hover_altitude_rms_max_m",
            x.hover_altitude_rms_max_m,
        ),
        (
            "expect.min_obstacle_clearance_m",
            x.min_obstacle_clearance_m,
        ),
    ];
    for (field, value) in optional_limits {
        if let Some(value) = value {
            if !positive_finite(value) {
                return Err(ScenarioError::invalid(
                    path,
                    source,
                    field,
                    "expected a limit > 0",
                ));
            }
        }
    }
    if let Some(zone) = &x.touchdown_within {
        if !positive_finite(zone.radius_m) || !zone.center_m.iter().all(|c| c.is_finite()) {
            return Err(ScenarioError::invalid(
                path,
                source,
                "expect.touchdown_within",
                "expected a finite center_m and radius_m > 0",
            ));
        }
    }
    // The start pose must be clear of every obstacle: the plant checks it on construction.
    let plant_config = super::plant_config(file);
    sim::plant::Plant::new(&scene, &plant_config, file.seed)
        .map_err(|e| prefixed_error(path, source, "vehicle.start_position_m", &e))?;
    Ok(())
}

fn validate_mission(
    path: &Path,
    source: &str,
    mission: &[MissionStep],
) -> Result<(), ScenarioError> {
    let mut armed = false;
    for (i, step) in mission.iter().enumerate() {
        let field = |name: &str| format!("mission[{i}].{name}");
        let bad = |name: &str, msg: &str| ScenarioError::invalid(path, source, &field(name), msg);
        match step {
            MissionStep::Arm { .. } => armed = true,
            MissionStep::Takeoff {
                altitude_m,
                timeout_s,
            } => {
                if !armed {
                    return Err(bad("step", "takeoff needs an earlier `arm` step"));
                }
                if !positive_finite(*altitude_m) || *altitude_m > 100.0 {
                    return Err(bad("altitude_m", "expected an altitude in (0, 100] metres"));
                }
                if !positive_finite(*timeout_s) {
                    return Err(bad("timeout_s", "expected a time > 0 seconds"));
                }
            }
            MissionStep::Goto {
                position_m,
                tolerance_m,
                timeout_s,
            } => {
                if !position_m.iter().all(|x| x.is_finite()) || position_m[2] <= 0.0 {
                    return Err(bad(
                        "position_m",
                        "expected finite [x, y, altitude] with altitude > 0",
                    ));
                }
                if !positive_finite(*tolerance_m) {
                    return Err(bad("tolerance_m", "expected a distance > 0 metres"));
                }
                if !positive_finite(*timeout_s) {
                    return Err(bad("timeout_s", "expected a time > 0 seconds"));
                }
            }
            MissionStep::Hover { duration_s, mode } => {
                if !positive_finite(*duration_s) {
                    return Err(bad("duration_s", "expected a time > 0 seconds"));
                }
                use super::schema::FlightModeName as M;
                if !matches!(mode, M::Loiter | M::Guided) {
                    return Err(bad("mode", "expected `loiter` or `guided`"));
                }
            }
            MissionStep::Land { timeout_s } => {
                if !positive_finite(*timeout_s) {
                    return Err(bad("timeout_s", "expected a time > 0 seconds"));
                }
            }
            MissionStep::Wait { duration_s } => {
                if !positive_finite(*duration_s) {
                    return Err(bad("duration_s", "expected a time > 0 seconds"));
                }
            }
        }
    }
    Ok(())
}

fn resolve_params(path: &Path, source: &str, file: &ScenarioFile) -> Result<Params, ScenarioError> {
    let mut params = Params::defaults();
    if let Some(parm) = &file.vehicle.parm_file {
        let parm_path = path.parent().unwrap_or(Path::new(".")).join(parm);
        params
            .load_parm_file(&parm_path)
            .map_err(|e| ScenarioError {
                path: parm_path.clone(),
                at: None,
                field: None,
                message: e.to_string(),
            })?;
    }
    for (name, value) in &file.vehicle.params {
        params.set(name, *value).map_err(|e| {
            ScenarioError::invalid(
                path,
                source,
                &format!("vehicle.params.{name}"),
                e.to_string(),
            )
        })?;
    }
    Ok(params)
}
