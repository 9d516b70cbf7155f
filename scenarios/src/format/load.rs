//! Loading a scenario: read, parse, check meaning, resolve parameters. Every error names the
//! file, the line and column, the field, and what was expected.

use super::location::{line_col, locate_field, LineCol};
use super::schema::{MissionStep, ScenarioFile};
use autopilot_shim::mavlink::streams::GeoOrigin;
use autopilot_shim::mission::{wpl, MissionItem};
use autopilot_shim::params::{ParamError, Params};
use sim::limits::{self, Range};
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
    /// The items of `mission_file` (home, item 0, left out), checked and converted with
    /// [`Scenario::origin`]; empty without one.
    pub mission_items: Vec<MissionItem>,
    /// What the `[[world.random]]` tables placed, once drawn ([`Scenario::resolved`]);
    /// `None` for a scenario without tables or not yet drawn.
    pub placed: Option<crate::procedural::random::Placed>,
}

impl Scenario {
    /// Where the world origin is on the earth: `[home]`, else ArduPilot SITL's home.
    pub fn origin(&self) -> GeoOrigin {
        origin_of(&self.file)
    }

    /// The `[[mission]]` steps to play: the file's, or for a `mission_file` scenario arm
    /// (GUIDED) and fly the stored mission in AUTO.
    pub fn mission_steps(&self) -> Vec<MissionStep> {
        if self.file.mission_file.is_some() {
            vec![
                MissionStep::Arm {
                    mode: super::schema::FlightModeName::Guided,
                },
                MissionStep::Auto {
                    timeout_s: self.file.expect.time_limit_s,
                },
            ]
        } else {
            self.file.mission.clone()
        }
    }
}

fn origin_of(file: &ScenarioFile) -> GeoOrigin {
    file.home.map_or_else(GeoOrigin::default, |h| GeoOrigin {
        lat_deg: h.latitude_deg,
        lon_deg: h.longitude_deg,
        alt_m: h.altitude_m,
    })
}

/// The largest `mission_file` read: 1 MiB (a full 700-item mission is some 60 KiB).
pub const MISSION_FILE_LIMIT: landsim_files::Limit =
    landsim_files::Limit::new(landsim_files::MIB, "a mission file");

/// Reads, parses and checks `mission_file`: an error names the mission file and its line.
fn resolve_mission(path: &Path, file: &ScenarioFile) -> Result<Vec<MissionItem>, ScenarioError> {
    let Some(name) = &file.mission_file else {
        return Ok(Vec::new());
    };
    let wpl_path = path.parent().unwrap_or(Path::new(".")).join(name);
    let text = landsim_files::read_text_limited(&wpl_path, MISSION_FILE_LIMIT)
        .map_err(|e| ScenarioError::unreadable(&e))?;
    let at_line = |line: usize, message: String| ScenarioError {
        path: wpl_path.clone(),
        at: Some(LineCol { line, column: 1 }),
        field: None,
        message,
    };
    let raw = wpl::parse(&text).map_err(|e| at_line(e.line, e.message))?;
    if raw.len() > autopilot_shim::mission::MAX_ITEMS + 1 {
        return Err(at_line(
            1,
            format!(
                "{} items, the vehicle holds at most {} besides home",
                raw.len().saturating_sub(1),
                autopilot_shim::mission::MAX_ITEMS
            ),
        ));
    }
    let origin = origin_of(file);
    let mut items = Vec::with_capacity(raw.len());
    // the line of item n: the header, then one line per item (blank lines skipped)
    let item_lines: Vec<usize> = text
        .lines()
        .enumerate()
        .skip(1)
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, _)| i + 1)
        .collect();
    for (n, r) in raw.into_iter().enumerate().skip(1) {
        let line = item_lines.get(n).copied().unwrap_or(1);
        let command = r.command;
        let frame = r.frame;
        let item = MissionItem::from_raw(r, &origin).map_err(|e| {
            at_line(
                line,
                format!("item {n} ({command:?} in {frame:?}) cannot be flown: {e:?}"),
            )
        })?;
        items.push(item);
    }
    if items.is_empty() {
        return Err(at_line(1, "no items besides home: nothing to fly".into()));
    }
    Ok(items)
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
/// [`SCENARIO_FILE_LIMIT`]). A scenario with nothing to fly (no `[[mission]]` steps and no
/// `[companion]`) is an error; see [`load_world`] for `serve`.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    load_as(path, Needs::Mission)
}

/// Like [`load`], for a scenario whose mission is flown by someone else (`serve`: the ground
/// station flies): a scenario that only describes the world and the vehicle is accepted.
pub fn load_world(path: &Path) -> Result<Scenario, ScenarioError> {
    load_as(path, Needs::World)
}

fn load_as(path: &Path, needs: Needs) -> Result<Scenario, ScenarioError> {
    let source = landsim_files::read_text_limited(path, SCENARIO_FILE_LIMIT)
        .map_err(|e| ScenarioError::unreadable(&e))?;
    parse_as(path, &source, needs)
}

/// Parses and checks scenario text; `path` is used for messages and to resolve `parm_file`.
/// A scenario with nothing to fly is an error, as in [`load`].
pub fn parse(path: &Path, source: &str) -> Result<Scenario, ScenarioError> {
    parse_as(path, source, Needs::Mission)
}

/// Parses and checks scenario text as [`load_world`] does (no mission needed).
pub fn parse_world(path: &Path, source: &str) -> Result<Scenario, ScenarioError> {
    parse_as(path, source, Needs::World)
}

fn parse_as(path: &Path, source: &str, needs: Needs) -> Result<Scenario, ScenarioError> {
    let file: ScenarioFile = toml::from_str(source).map_err(|e| parse_error(path, source, &e))?;
    validate(path, source, &file, needs)?;
    let params = resolve_params(path, source, &file)?;
    let mission_items = resolve_mission(path, &file)?;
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
        mission_items,
        placed: None,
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

/// Range checks of one scenario text: every field goes through [`Fields::check`], so a new
/// field is one line and every message reads `file:line:col: field: expected a value in …`.
struct Fields<'a> {
    path: &'a Path,
    source: &'a str,
}

impl Fields<'_> {
    /// Every value of `values` (one number, or the components of a vector) must lie in
    /// `range`.
    fn check(&self, field: &str, range: &Range, values: &[f64]) -> Result<(), ScenarioError> {
        range
            .check_all(values)
            .map_err(|message| ScenarioError::invalid(self.path, self.source, field, message))
    }

    /// [`Fields::check`] for an optional field.
    fn check_opt(
        &self,
        field: &str,
        range: &Range,
        value: Option<f64>,
    ) -> Result<(), ScenarioError> {
        value.map_or(Ok(()), |v| self.check(field, range, &[v]))
    }
}

/// Whether a scenario must give the vehicle something to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Needs {
    /// `run`, `suite`, `render`, `dataset`: a `[[mission]]` or a `[companion]` flies.
    Mission,
    /// `serve`: a ground station flies, the scenario supplies only the world and vehicle.
    World,
}

/// Meaning checks that the schema cannot express.
fn validate(
    path: &Path,
    source: &str,
    file: &ScenarioFile,
    needs: Needs,
) -> Result<(), ScenarioError> {
    let f = Fields { path, source };
    if needs == Needs::Mission
        && file.mission.is_empty()
        && file.companion.is_none()
        && file.mission_file.is_none()
    {
        return Err(ScenarioError::invalid(
            path,
            source,
            "mission",
            "no mission, no companion: the scenario has nothing to fly; add [[mission]] \
             steps, a mission_file or a [companion] table",
        ));
    }
    if file.mission_file.is_some() && (!file.mission.is_empty() || file.companion.is_some()) {
        return Err(ScenarioError::invalid(
            path,
            source,
            "mission_file",
            "a mission_file is flown in AUTO instead of [[mission]] steps or a [companion]: \
             give one of them",
        ));
    }
    let v = &file.vehicle;
    let [x, y, z] = v.start_position_m;
    f.check("vehicle.start_position_m", &limits::POSITION_M, &[x, y])?;
    f.check("vehicle.start_position_m", &START_HEIGHT_M, &[z])?;
    f.check(
        "vehicle.start_yaw_deg",
        &limits::ANGLE_DEG,
        &[v.start_yaw_deg],
    )?;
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
    for (i, table) in file.world.random.iter().enumerate() {
        table.validate().map_err(|e| {
            ScenarioError::invalid(
                path,
                source,
                &format!("world.random[{i}].{}", e.field),
                e.message,
            )
        })?;
    }
    // The tables are drawn once here with the file's seed: a count that cannot fit its
    // region is an error at load, after a bounded number of placement tries.
    let (resolved, _) = crate::procedural::resolve_file(file, file.seed).map_err(|(i, e)| {
        ScenarioError::invalid(
            path,
            source,
            &format!("world.random[{i}].{}", e.field),
            format!("with seed {}: {}", file.seed, e.message),
        )
    })?;
    let file = &resolved;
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
    validate_mission(&f, &file.mission)?;
    if oracle_without_companion(file) {
        return Err(ScenarioError::invalid(
            path,
            source,
            "expect.outcome",
            "outcome = \"oracle\" judges a companion's decision: add a [companion] table",
        ));
    }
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
        f.check(
            "home.latitude_deg",
            &limits::LATITUDE_DEG,
            &[home.latitude_deg],
        )?;
        f.check(
            "home.longitude_deg",
            &limits::LONGITUDE_DEG,
            &[home.longitude_deg],
        )?;
        f.check("home.altitude_m", &limits::AMSL_M, &[home.altitude_m])?;
    }
    let x = &file.expect;
    f.check(
        "expect.time_limit_s",
        &limits::DURATION_S,
        &[x.time_limit_s],
    )?;
    f.check_opt(
        "expect.max_touchdown_vertical_speed_mps",
        &limits::SPEED_MPS,
        x.max_touchdown_vertical_speed_mps,
    )?;
    f.check_opt(
        "expect.disarmed_within_s",
        &limits::DURATION_S,
        x.disarmed_within_s,
    )?;
    f.check_opt(
        "expect.hover_horizontal_rms_max_m",
        &limits::SIZE_M,
        x.hover_horizontal_rms_max_m,
    )?;
    f.check_opt(
        "expect.hover_altitude_rms_max_m",
        &limits::SIZE_M,
        x.hover_altitude_rms_max_m,
    )?;
    f.check_opt(
        "expect.min_obstacle_clearance_m",
        &limits::SIZE_M,
        x.min_obstacle_clearance_m,
    )?;
    if x.fallback.is_some() && file.companion.is_none() {
        return Err(ScenarioError::invalid(
            path,
            source,
            "expect.fallback",
            "only a [companion] has a fallback; remove the key or add a [companion] table",
        ));
    }
    for (i, text) in x.forbid_events.iter().enumerate() {
        if text.is_empty() {
            return Err(ScenarioError::invalid(
                path,
                source,
                "expect.forbid_events",
                format!("entry {i} is empty: every event contains the empty text"),
            ));
        }
    }
    if let Some(zone) = &x.touchdown_within {
        f.check(
            "expect.touchdown_within.center_m",
            &limits::POSITION_M,
            &zone.center_m,
        )?;
        f.check(
            "expect.touchdown_within.radius_m",
            &limits::SIZE_M,
            &[zone.radius_m],
        )?;
    }
    // The start pose must be clear of every obstacle: the plant checks it on construction.
    let plant_config = super::plant_config(file);
    sim::plant::Plant::new(&scene, &plant_config, file.seed)
        .map_err(|e| prefixed_error(path, source, "vehicle.start_position_m", &e))?;
    Ok(())
}

fn oracle_without_companion(file: &ScenarioFile) -> bool {
    file.expect.outcome == Some(super::schema::Outcome::Oracle) && file.companion.is_none()
}

/// Height of the landing gear above the terrain at the start: resting (0) to 100 m.
const START_HEIGHT_M: Range = Range::closed(0.0, 100.0, "m");

/// A `takeoff` altitude above home.
const TAKEOFF_ALTITUDE_M: Range = Range::above(0.0, 100.0, "m");

fn validate_mission(f: &Fields<'_>, mission: &[MissionStep]) -> Result<(), ScenarioError> {
    let mut armed = false;
    for (i, step) in mission.iter().enumerate() {
        let field = |name: &str| format!("mission[{i}].{name}");
        let check =
            |name: &str, range: &Range, values: &[f64]| f.check(&field(name), range, values);
        let bad =
            |name: &str, msg: &str| ScenarioError::invalid(f.path, f.source, &field(name), msg);
        match step {
            MissionStep::Arm { .. } => armed = true,
            MissionStep::Takeoff {
                altitude_m,
                timeout_s,
            } => {
                if !armed {
                    return Err(bad("step", "takeoff needs an earlier `arm` step"));
                }
                check("altitude_m", &TAKEOFF_ALTITUDE_M, &[*altitude_m])?;
                check("timeout_s", &limits::DURATION_S, &[*timeout_s])?;
            }
            MissionStep::Goto {
                position_m,
                tolerance_m,
                timeout_s,
            } => {
                let [x, y, altitude] = *position_m;
                check("position_m", &limits::POSITION_M, &[x, y])?;
                check("position_m", &limits::ALTITUDE_M, &[altitude])?;
                check("tolerance_m", &limits::SIZE_M, &[*tolerance_m])?;
                check("timeout_s", &limits::DURATION_S, &[*timeout_s])?;
            }
            MissionStep::Hover { duration_s, mode } => {
                check("duration_s", &limits::DURATION_S, &[*duration_s])?;
                use super::schema::FlightModeName as M;
                if !matches!(mode, M::Loiter | M::Guided) {
                    return Err(bad("mode", "expected `loiter` or `guided`"));
                }
            }
            MissionStep::Land { timeout_s } => {
                check("timeout_s", &limits::DURATION_S, &[*timeout_s])?;
            }
            MissionStep::Wait { duration_s } => {
                check("duration_s", &limits::DURATION_S, &[*duration_s])?;
            }
            MissionStep::Auto { timeout_s } => {
                if !armed {
                    return Err(bad("step", "auto needs an earlier `arm` step"));
                }
                check("timeout_s", &limits::DURATION_S, &[*timeout_s])?;
            }
        }
    }
    Ok(())
}

fn resolve_params(path: &Path, source: &str, file: &ScenarioFile) -> Result<Params, ScenarioError> {
    let mut params = Params::defaults();
    if let Some(parm) = &file.vehicle.parm_file {
        let parm_path = path.parent().unwrap_or(Path::new(".")).join(parm);
        params.load_parm_file(&parm_path).map_err(|e| {
            // The parm file's own path and line go into the error's location, so the
            // message does not name the file a second time.
            let (at, message) = match e {
                ParamError::Line { line, message, .. } => {
                    (Some(LineCol { line, column: 1 }), message)
                }
                ParamError::Io { message, .. } => (None, message),
                other => (None, other.to_string()),
            };
            ScenarioError {
                path: parm_path.clone(),
                at,
                field: None,
                message,
            }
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
