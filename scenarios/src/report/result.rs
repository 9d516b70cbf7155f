//! `result.json`: the machine-readable truth of a run.

use serde::{Deserialize, Serialize};

/// One named check of the scenario's `[expect]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckResult {
    /// The check's name (the `[expect]` key it came from).
    pub name: String,
    /// Whether it passed.
    pub passed: bool,
    /// The measured value, when the check is numeric.
    pub value: Option<f64>,
    /// The limit it was held to, when numeric.
    pub limit: Option<f64>,
    /// A short human explanation ("touchdown 0.42 m from [0, 0]", "outcome was timeout").
    pub detail: String,
}

/// The touchdown that ended the flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TouchdownReport {
    /// Simulated time of first gear contact, seconds.
    pub time_s: f64,
    /// Vehicle position at contact, world metres.
    pub position_m: [f64; 3],
    /// Vertical speed at contact, m/s, positive downwards.
    pub vertical_speed_mps: f64,
    /// Horizontal speed at contact, m/s.
    pub horizontal_speed_mps: f64,
    /// Tilt from level at contact, degrees.
    pub tilt_deg: f64,
    /// Whether a gear foot touched an obstacle.
    pub on_obstacle: bool,
    /// Whether the gear stands on the scene's main terrain (the ground plane, sloped or not),
    /// and not on an obstacle or a pit's floor. `expect.touchdown_not_on_obstacle` holds
    /// exactly when this is true.
    #[serde(default)]
    pub on_terrain: bool,
    /// The name of what it touched ("ground", "desk", "drop-off").
    pub surface: String,
    /// The exact distance between the vehicle's shape at touchdown (body, arms, propeller
    /// discs, gear legs) and the nearest obstacle or pit volume, metres (0 when touching or
    /// inside a pit): tip-to-obstacle, not centre-to-obstacle (see
    /// `sim::plant::clearance`). Null when the scene has no obstacle and no pit.
    pub clearance_m: Option<f64>,
    /// The vehicle part `clearance_m` was measured from ("propeller 3", "gear leg 1").
    #[serde(default)]
    pub clearance_part: Option<String>,
    /// What `clearance_m` was measured to: the obstacle's or pit's name.
    #[serde(default)]
    pub clearance_to: Option<String>,
}

/// A notable event during the run (mode changes, refusals, failsafes, mission steps).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Simulated time, seconds.
    pub time_s: f64,
    /// What happened.
    pub text: String,
}

/// The whole result of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Scenario name.
    pub scenario: String,
    /// The seed the run used.
    pub seed: u64,
    /// Whether every check passed.
    pub passed: bool,
    /// `landed`, `crashed`, `timeout`, `aborted` or `completed`.
    pub outcome: String,
    /// Why the run ended that way, in words.
    pub outcome_detail: String,
    /// Every check, in `[expect]` order.
    pub checks: Vec<CheckResult>,
    /// The touchdown that ended the flight, if any.
    pub touchdown: Option<TouchdownReport>,
    /// The crash, if one was detected, in words.
    pub crash: Option<String>,
    /// The landing point the companion committed to, world metres (null without one).
    pub landing_point_m: Option<[f64; 3]>,
    /// Radius of the disc the companion required clear around its landing point, metres:
    /// the airframe's propeller-tip reach plus `companion.touchdown_margin_m` (null without a
    /// companion).
    #[serde(default)]
    pub landing_disc_radius_m: Option<f64>,
    /// Simulated seconds flown.
    pub sim_time_s: f64,
    /// Wall-clock seconds the run took (excluded from determinism comparisons).
    pub wall_time_s: f64,
    /// sim_time_s / wall_time_s (excluded from determinism comparisons).
    pub real_time_factor: f64,
    /// SHA-256 of the sampled trajectory's exact bits.
    pub trajectory_sha256: String,
    /// MAVLink packets that crossed the in-process link.
    pub mavlink_packets: u64,
    /// Notable events, in time order.
    pub events: Vec<Event>,
    /// The landsim version that produced the result.
    pub landsim_version: String,
    /// `landsim serve` only: the worst lag of simulated time behind the paced wall clock over
    /// the session, seconds (excluded from determinism comparisons). The mean
    /// `real_time_factor` hides a stall that is caught up later; this does not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_wall_lag_s: Option<f64>,
    /// `landsim serve` only: per network link, what was received, deferred or dropped over
    /// its receive budget, and refused (see `autopilot_shim::transport::budget`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub links: Option<Vec<autopilot_shim::transport::LinkStats>>,
    /// Which autopilot flew: `shim` (landsim's `autopilot_shim`), `ardupilot-json`
    /// (ArduPilot SITL through its JSON backend) or `px4` (PX4 SITL through its simulator
    /// MAVLink API).
    #[serde(default = "shim_name")]
    pub autopilot: String,
    /// Real firmware only: what crossed the lockstep interface and what was refused.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub firmware: Option<FirmwareStats>,
    /// Companion runs: the terrain map fused over the flight (cell size, frames fused, known
    /// ground and obstacle cells and areas) and the landing disc chosen on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<MapReport>,
    /// What the `[[world.random]]` tables placed for this seed (the whole resolved world is
    /// the run folder's `world.toml`); absent without tables.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<crate::procedural::random::Placed>,
    /// The ground-truth oracle's answer and the verdict (`[expect] outcome = "oracle"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub oracle: Option<crate::procedural::OracleReport>,
    /// `suite --companion` only: the external companion that flew the run and how it ended.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub external_companion: Option<ExternalCompanion>,
}

/// The external companion of a `suite --companion` run (`result.json`
/// `external_companion`); its output is the run folder's `companion.log`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ExternalCompanion {
    /// The command as run, with the addresses substituted (words joined by spaces).
    pub command: String,
    /// How it ended: `exit 0`, `exit 1`, `signal 9`, `killed after the run ended`, or why it
    /// could not be started.
    pub exit_status: String,
    /// Its exit code, when it exited by itself.
    pub exit_code: Option<i32>,
}

fn shim_name() -> String {
    SHIM_AUTOPILOT.to_string()
}

/// `autopilot` of a run flown by landsim's own `autopilot_shim`.
pub const SHIM_AUTOPILOT: &str = "shim";

/// The lockstep interface to real firmware, counted (`result.json` `firmware`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FirmwareStats {
    /// The firmware's address (where its packets came from), once it was heard.
    pub peer: Option<String>,
    /// Packets (ArduPilot servo datagrams, PX4 MAVLink frames) received.
    pub packets_received: u64,
    /// Lockstep frames that advanced the world.
    pub frames_stepped: u64,
    /// Servo packets with the frame count already stepped: answered again, not stepped.
    pub repeated_frames: u64,
    /// Frame counts skipped over in gaps (the frames ArduPilot sent that never arrived).
    pub skipped_frames: u64,
    /// Times the frame count went backwards (the firmware restarted).
    pub resets: u64,
    /// Packets ignored: wrong size, wrong magic, not MAVLink, a zero frame rate.
    pub ignored_packets: u64,
    /// Motor commands outside their range (PWM outside 800–2200 µs, a control outside
    /// [−1, 1]) or not finite: clamped (non-finite → 0) and counted.
    pub out_of_range_commands: u64,
    /// The longest wall-clock wait for the firmware's next packet once it had connected, s.
    pub max_wait_s: f64,
}

/// The companion's terrain map at the end of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapReport {
    /// Counts over the map.
    #[serde(flatten)]
    pub summary: detector::map::MapSummary,
    /// Radius of the disc that had to be known ground around the landing point, m.
    pub landing_disc_radius_m: f64,
    /// The map's clearest disc in the search area at the end, if any: centre and clearance.
    pub best_disc: Option<detector::map::Disc>,
}

impl RunResult {
    /// The result of a run of `scenario` with `seed` that ended with `outcome`, from what
    /// every loop (`run`, `serve`, a firmware session) records the same way: the times, the
    /// trajectory's hash and this build's version. It has passed, with no checks, events,
    /// touchdown, crash or companion parts, flown by the shim: callers fill in what they
    /// have.
    pub fn new(
        scenario: String,
        seed: u64,
        (outcome, outcome_detail): (crate::format::schema::Outcome, String),
        sim_time_s: f64,
        wall_time_s: f64,
        samples: &[crate::runner::trajectory::TrajectorySample],
    ) -> RunResult {
        RunResult {
            scenario,
            seed,
            passed: true,
            outcome: outcome.as_str().to_string(),
            outcome_detail,
            checks: Vec::new(),
            touchdown: None,
            crash: None,
            landing_point_m: None,
            landing_disc_radius_m: None,
            sim_time_s,
            wall_time_s,
            real_time_factor: if wall_time_s > 0.0 {
                sim_time_s / wall_time_s
            } else {
                f64::INFINITY
            },
            trajectory_sha256: crate::runner::trajectory::trajectory_sha256(samples),
            mavlink_packets: 0,
            events: Vec::new(),
            landsim_version: env!("CARGO_PKG_VERSION").to_string(),
            max_wall_lag_s: None,
            links: None,
            autopilot: SHIM_AUTOPILOT.to_string(),
            firmware: None,
            map: None,
            world: None,
            oracle: None,
            external_companion: None,
        }
    }

    /// The JSON text of the result, pretty-printed, with a trailing newline.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        let mut s = serde_json::to_string_pretty(self)?;
        s.push('\n');
        Ok(s)
    }
}
