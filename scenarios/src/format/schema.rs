//! The scenario file schema (format v0): what a user writes in a `.toml` scenario.
//!
//! Every table denies unknown fields so a misspelt key is an error, not a silent default.
//! Units are SI; angles are degrees only in fields whose name ends in `_deg`.

use serde::{Deserialize, Serialize};
use sim::scene::{Ground, Obstacle, Pit, Scene, SunPatch};
use std::collections::BTreeMap;

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Short name used in reports; defaults to the file's stem.
    #[serde(default)]
    pub name: Option<String>,
    /// One line saying what the scenario exercises.
    #[serde(default)]
    pub description: Option<String>,
    /// The scenario seed every noise stream derives from (overridden by `--seed`).
    #[serde(default)]
    pub seed: u64,
    /// The vehicle: start pose, airframe overrides, ArduCopter parameters.
    #[serde(default)]
    pub vehicle: Vehicle,
    /// The static world and the wind.
    #[serde(default)]
    pub world: World,
    /// Flight sensors and the depth camera.
    #[serde(default)]
    pub sensors: Sensors,
    /// The mission steps, executed in order (empty when a `[companion]` flies the mission).
    #[serde(default)]
    pub mission: Vec<MissionStep>,
    /// A QGC WPL 110 mission file (`wp save` of MAVProxy, QGroundControl's "waypoints"
    /// export), relative to this file, flown in AUTO instead of `[[mission]]` steps: the
    /// runner arms in GUIDED, switches to AUTO and waits until the vehicle has landed and
    /// disarmed (or `expect.time_limit_s` runs out).
    #[serde(default)]
    pub mission_file: Option<String>,
    /// The landing companion: when present it flies the whole mission with the detector in
    /// the loop (needs `[sensors.depth_camera]`, and no `[[mission]]` steps).
    #[serde(default)]
    pub companion: Option<crate::companion::config::CompanionConfig>,
    /// Home position reported over MAVLink (GLOBAL_POSITION_INT, HOME_POSITION): the world
    /// origin's latitude, longitude and altitude.
    #[serde(default)]
    pub home: Option<Home>,
    /// The checks that decide pass or fail.
    #[serde(default)]
    pub expect: Expect,
}

/// `[home]`: the geodetic position of the world origin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Home {
    /// Latitude, degrees north.
    pub latitude_deg: f64,
    /// Longitude, degrees east.
    pub longitude_deg: f64,
    /// Altitude above mean sea level, metres.
    pub altitude_m: f64,
}

/// `[vehicle]`: where the vehicle starts and how it is configured.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Start position [x, y, height of the landing gear above the terrain] in metres.
    #[serde(default)]
    pub start_position_m: [f64; 3],
    /// Start heading, degrees counter-clockwise from world +x (east).
    #[serde(default)]
    pub start_yaw_deg: f64,
    /// Airframe overrides (`[vehicle.airframe]`), defaults are the thesis's quad.
    #[serde(default)]
    pub airframe: sim::plant::AirframeParams,
    /// Battery overrides (`[vehicle.battery]`).
    #[serde(default)]
    pub battery: sim::plant::BatteryParams,
    /// An ArduPilot `.parm` file (`NAME VALUE` lines), relative to the scenario file.
    #[serde(default)]
    pub parm_file: Option<String>,
    /// Individual ArduCopter parameters, applied after `parm_file`.
    #[serde(default)]
    pub params: BTreeMap<String, f64>,
}

/// `[world]`: the scene geometry plus the wind.
///
/// The four geometry fields are [`Scene`]'s, listed again rather than embedded with
/// `#[serde(flatten)]`: serde cannot flatten into a struct that denies unknown fields, and a
/// flattened field's errors lose the line and column a scenario error names.
/// [`World::scene`] is the one place that maps them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct World {
    /// The ground plane.
    #[serde(default)]
    pub ground: Ground,
    /// Static obstacles (`[[world.obstacles]]`).
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// Drop-offs cut into level ground (`[[world.pits]]`).
    #[serde(default)]
    pub pits: Vec<Pit>,
    /// Sunlit patches for the depth sensor (`[[world.sun_patches]]`).
    #[serde(default)]
    pub sun_patches: Vec<SunPatch>,
    /// Steady wind and gusts (`[world.wind]`).
    #[serde(default)]
    pub wind: sim::plant::WindParams,
    /// Seeded clutter (`[[world.random]]`), drawn by the scenario seed before the run
    /// ([`crate::procedural::random`]); a resolved world has none left.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub random: Vec<crate::procedural::random::RandomTable>,
}

impl World {
    /// The static scene this world describes: the one geometry physics and rendering share.
    /// Only the fixed objects: draw the `[[world.random]]` tables first
    /// ([`crate::format::Scenario::resolved`]).
    pub fn scene(&self) -> Scene {
        Scene {
            ground: self.ground.clone(),
            obstacles: self.obstacles.clone(),
            pits: self.pits.clone(),
            sun_patches: self.sun_patches.clone(),
        }
    }
}

/// `[sensors]`: the flight sensors and the optional depth camera.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensors {
    /// Zero every flight-sensor noise source (an ideal IMU, baro, fix and rangefinder).
    #[serde(default)]
    pub ideal: bool,
    /// `[sensors.imu]`.
    #[serde(default)]
    pub imu: sim::sensors::ImuConfig,
    /// `[sensors.baro]`.
    #[serde(default)]
    pub baro: sim::sensors::BaroConfig,
    /// `[sensors.position_fix]`.
    #[serde(default)]
    pub position_fix: sim::sensors::PositionFixConfig,
    /// `[sensors.rangefinder]`.
    #[serde(default)]
    pub rangefinder: sim::sensors::RangefinderConfig,
    /// `[sensors.depth_camera]`: the downward Kinect v1; absent = no camera on board.
    #[serde(default)]
    pub depth_camera: Option<sim::kinect::KinectConfig>,
}

impl Sensors {
    /// The flight-sensor configuration the plant's sensor suite takes.
    pub fn flight_config(&self) -> sim::sensors::SensorsConfig {
        if self.ideal {
            sim::sensors::SensorsConfig::ideal()
        } else {
            sim::sensors::SensorsConfig {
                imu: self.imu.clone(),
                baro: self.baro.clone(),
                position_fix: self.position_fix.clone(),
                rangefinder: self.rangefinder.clone(),
            }
        }
    }
}

/// One step of the `[[mission]]` list, tagged by `step`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "step", rename_all = "snake_case", deny_unknown_fields)]
pub enum MissionStep {
    /// Arm the motors (GUIDED mode is set first unless `mode` says otherwise).
    Arm {
        /// Flight mode to arm in: `guided` (default), `loiter`, `stabilize`, `alt_hold`.
        #[serde(default = "default_arm_mode")]
        mode: FlightModeName,
    },
    /// Take off in GUIDED to `altitude_m` above home and wait until it is reached.
    Takeoff {
        /// Target altitude above home, metres.
        altitude_m: f64,
        /// Give up after this long, seconds.
        #[serde(default = "default_step_timeout")]
        timeout_s: f64,
    },
    /// Fly to a world position (GUIDED position target) and wait until within `tolerance_m`.
    Goto {
        /// Target [x, y, altitude above home] in world metres (ENU).
        position_m: [f64; 3],
        /// Arrival radius, metres.
        #[serde(default = "default_goto_tolerance")]
        tolerance_m: f64,
        /// Give up after this long, seconds.
        #[serde(default = "default_step_timeout")]
        timeout_s: f64,
    },
    /// Hold position for `duration_s`; hover error statistics are collected over this step.
    Hover {
        /// How long to hover, seconds.
        duration_s: f64,
        /// Mode to hover in: `loiter` (default) or `guided`.
        #[serde(default = "default_hover_mode")]
        mode: FlightModeName,
    },
    /// Switch to LAND and wait until the vehicle has landed and disarmed.
    Land {
        /// Give up after this long, seconds.
        #[serde(default = "default_land_timeout")]
        timeout_s: f64,
    },
    /// Let time pass without commands.
    Wait {
        /// How long, seconds.
        duration_s: f64,
    },
    /// Fly the vehicle's stored mission (`mission_file`) in AUTO and wait until it has
    /// landed and disarmed.
    Auto {
        /// Give up after this long, seconds.
        #[serde(default = "default_auto_timeout")]
        timeout_s: f64,
    },
}

fn default_auto_timeout() -> f64 {
    600.0
}

/// Flight modes a scenario may name, by the snake_case of their ArduCopter name; the mode
/// each stands for, and its number, are [`autopilot_shim::Mode`]'s.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlightModeName {
    /// STABILIZE.
    Stabilize,
    /// ALT_HOLD.
    AltHold,
    /// GUIDED.
    Guided,
    /// LOITER.
    Loiter,
    /// AUTO.
    Auto,
    /// RTL.
    Rtl,
    /// LAND.
    Land,
}

impl FlightModeName {
    /// The autopilot's mode of this name (its number is in [`autopilot_shim::Mode`]).
    pub fn mode(self) -> autopilot_shim::Mode {
        use autopilot_shim::Mode;
        match self {
            FlightModeName::Stabilize => Mode::Stabilize,
            FlightModeName::AltHold => Mode::AltHold,
            FlightModeName::Auto => Mode::Auto,
            FlightModeName::Guided => Mode::Guided,
            FlightModeName::Loiter => Mode::Loiter,
            FlightModeName::Rtl => Mode::Rtl,
            FlightModeName::Land => Mode::Land,
        }
    }
}

fn default_arm_mode() -> FlightModeName {
    FlightModeName::Guided
}
fn default_hover_mode() -> FlightModeName {
    FlightModeName::Loiter
}
fn default_step_timeout() -> f64 {
    60.0
}
fn default_land_timeout() -> f64 {
    120.0
}
fn default_goto_tolerance() -> f64 {
    0.3
}

/// The outcome a scenario expects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Touched down without crashing and disarmed.
    Landed,
    /// A crash was detected.
    Crashed,
    /// The time limit ran out before the mission finished.
    Timeout,
    /// A mission step failed (refused command, step timeout).
    Aborted,
    /// The mission finished without landing (e.g. a hover test).
    Completed,
    /// Only in `[expect]`: what the ground-truth oracle says the vehicle should do — land
    /// safely in the search area if a clear disc exists there, else take the fallback
    /// without touching anything ([`crate::procedural`]). Needs a `[companion]`.
    Oracle,
}

impl Outcome {
    /// The snake_case name used in result files.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Landed => "landed",
            Outcome::Crashed => "crashed",
            Outcome::Timeout => "timeout",
            Outcome::Aborted => "aborted",
            Outcome::Completed => "completed",
            Outcome::Oracle => "oracle",
        }
    }
}

/// A circle on the ground the touchdown must fall in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TouchdownZone {
    /// Centre [x, y] in world metres.
    pub center_m: [f64; 2],
    /// Radius in metres.
    pub radius_m: f64,
}

/// `[expect]`: the checks. Every present field becomes one named check in `result.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expect {
    /// The expected outcome.
    #[serde(default)]
    pub outcome: Option<Outcome>,
    /// Simulated time limit for the whole run, seconds.
    #[serde(default = "default_time_limit")]
    pub time_limit_s: f64,
    /// Fail on any crash (default true).
    #[serde(default = "default_true")]
    pub no_crash: bool,
    /// Maximum touchdown vertical speed, m/s.
    #[serde(default)]
    pub max_touchdown_vertical_speed_mps: Option<f64>,
    /// The touchdown must fall inside this circle.
    #[serde(default)]
    pub touchdown_within: Option<TouchdownZone>,
    /// The vehicle must be disarmed within this many seconds of touchdown.
    #[serde(default)]
    pub disarmed_within_s: Option<f64>,
    /// Maximum RMS horizontal position error over `hover` steps, metres.
    #[serde(default)]
    pub hover_horizontal_rms_max_m: Option<f64>,
    /// Maximum RMS altitude error over `hover` steps, metres.
    #[serde(default)]
    pub hover_altitude_rms_max_m: Option<f64>,
    /// The touchdown must be on the scene's main terrain: not on an obstacle, not on a pit's
    /// floor (default true).
    #[serde(default = "default_true")]
    pub touchdown_not_on_obstacle: bool,
    /// Minimum distance between the vehicle's shape at touchdown (body, arms, propeller
    /// discs, gear legs) and every obstacle and pit, metres: tip-to-obstacle, measured
    /// exactly (`sim::plant::clearance`).
    #[serde(default)]
    pub min_obstacle_clearance_m: Option<f64>,
    /// Texts that must each appear in some event of the run (autopilot STATUSTEXTs, mission
    /// steps, companion decisions), e.g. `"Battery failsafe"`.
    #[serde(default)]
    pub events_include: Vec<String>,
    /// Texts that must not appear in any event of the run (substrings, as `events_include`),
    /// e.g. `"climbing back"`.
    #[serde(default)]
    pub forbid_events: Vec<String>,
    /// Whether the companion must (`true`) or must not (`false`) take its fallback (no landing
    /// point found within its budget). Needs a `[companion]`.
    #[serde(default)]
    pub fallback: Option<bool>,
}

fn default_time_limit() -> f64 {
    300.0
}
fn default_true() -> bool {
    true
}

impl Default for Expect {
    fn default() -> Self {
        Expect {
            outcome: None,
            time_limit_s: default_time_limit(),
            no_crash: true,
            max_touchdown_vertical_speed_mps: None,
            touchdown_within: None,
            disarmed_within_s: None,
            hover_horizontal_rms_max_m: None,
            hover_altitude_rms_max_m: None,
            touchdown_not_on_obstacle: true,
            min_obstacle_clearance_m: None,
            events_include: Vec::new(),
            forbid_events: Vec::new(),
            fallback: None,
        }
    }
}
