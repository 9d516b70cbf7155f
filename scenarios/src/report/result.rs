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
    /// Whether the gear touched an obstacle (or a drop-off) instead of the ground.
    pub on_obstacle: bool,
    /// The name of what it touched ("ground", "desk", "pit 1").
    pub surface: String,
    /// Horizontal distance from the touchdown point to the nearest obstacle or drop-off,
    /// metres; null when none is within the probe range (5 m).
    pub clearance_m: Option<f64>,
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
    /// Companion runs: the terrain map fused over the flight (cell size, frames fused, known
    /// ground and obstacle cells and areas) and the landing disc chosen on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<MapReport>,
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
    /// The JSON text of the result, pretty-printed, with a trailing newline.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        let mut s = serde_json::to_string_pretty(self)?;
        s.push('\n');
        Ok(s)
    }
}
