//! The outcome of a flight, judged the same way whichever loop flew it (`run`, `suite`,
//! `serve`, a firmware session): the touchdown that ended the flight and its exact clearance,
//! the crash in words (against sim's [`CRASH_SPEED_MPS`] and [`CRASH_TILT_DEG`]), the
//! touchdown-to-disarm delay, and the [`RunResult`] of it all ([`Judgement::result`]).

use super::{Event, RunResult, TouchdownReport};
use crate::format::schema::Outcome;
use crate::runner::trajectory::TrajectorySample;
use sim::plant::touchdown::{CRASH_SPEED_MPS, CRASH_TILT_DEG};
use sim::plant::Plant;

/// What the plant and the recorded samples say of a finished flight.
#[derive(Debug, Clone, PartialEq)]
pub struct Judgement {
    /// The touchdown that ended the flight ([`flight_touchdown`]), reported.
    pub touchdown: Option<TouchdownReport>,
    /// The crash in words ([`describe_crash`]).
    pub crash: Option<String>,
    /// Seconds from the touchdown to the first disarmed sample ([`disarm_delay_s`]).
    pub disarm_delay_s: Option<f64>,
}

impl Judgement {
    /// Judges the flight of `plant` recorded as `samples`.
    pub fn of(plant: &Plant, samples: &[TrajectorySample]) -> Judgement {
        let touchdown = flight_touchdown(plant, samples).map(|t| touchdown_report(plant, t));
        let disarm_delay_s = touchdown.as_ref().and_then(|t| disarm_delay_s(samples, t));
        Judgement {
            crash: plant.crash().map(|c| describe_crash(c, plant.scene())),
            touchdown,
            disarm_delay_s,
        }
    }

    /// The result of the run of `scenario` with `seed` that ended as `ended` after
    /// `sim_time_s` simulated (`wall_time_s` of wall time), with `events`: the times, the
    /// trajectory's hash and the version from [`RunResult::new`], this judgement's touchdown
    /// and crash; passed unless it crashed. Callers add their checks and their loop's parts.
    #[allow(clippy::too_many_arguments)]
    pub fn result(
        &self,
        scenario: String,
        seed: u64,
        ended: (Outcome, String),
        sim_time_s: f64,
        wall_time_s: f64,
        samples: &[TrajectorySample],
        events: Vec<Event>,
    ) -> RunResult {
        RunResult {
            passed: self.crash.is_none(),
            touchdown: self.touchdown.clone(),
            crash: self.crash.clone(),
            events,
            ..RunResult::new(scenario, seed, ended, sim_time_s, wall_time_s, samples)
        }
    }
}

/// The touchdown that ended the flight: the first gear contact after the vehicle was last
/// more than [`AIRBORNE_HEIGHT_M`] above its start height in `samples` (so a bounce after
/// touchdown does not replace the touchdown itself).
pub fn flight_touchdown<'a>(
    plant: &'a Plant,
    samples: &[TrajectorySample],
) -> Option<&'a sim::plant::Touchdown> {
    let start_z = samples.first().map_or(0.0, |s| s.position_m[2]);
    let last_airborne = samples
        .iter()
        .rev()
        .find(|s| s.position_m[2] > start_z + AIRBORNE_HEIGHT_M)?
        .time_s;
    plant
        .touchdowns()
        .iter()
        .find(|t| t.time_s >= last_airborne)
}

/// Seconds from `touchdown` to the first disarmed sample at or after it (none if the
/// vehicle stayed armed).
pub fn disarm_delay_s(samples: &[TrajectorySample], touchdown: &TouchdownReport) -> Option<f64> {
    samples
        .iter()
        .find(|s| s.time_s >= touchdown.time_s && !s.armed)
        .map(|s| s.time_s - touchdown.time_s)
}

/// The report of touchdown `t`: what it touched, by name, whether that is the scene's main
/// terrain, and its clearance from the exact judge ([`sim::plant::clearance`]).
pub fn touchdown_report(plant: &Plant, t: &sim::plant::Touchdown) -> TouchdownReport {
    let clearance = touchdown_clearance(plant, t);
    TouchdownReport {
        time_s: t.time_s,
        position_m: t.position_m,
        vertical_speed_mps: t.vertical_speed_mps,
        horizontal_speed_mps: t.horizontal_speed_mps,
        tilt_deg: t.tilt_deg,
        on_obstacle: t.on_obstacle,
        on_terrain: on_terrain(plant.scene(), t),
        surface: surface_name(plant.scene(), t.object),
        clearance_m: clearance.map(|c| c.distance_m),
        clearance_part: clearance.map(|c| c.part.to_string()),
        clearance_to: clearance.map(|c| c.nearest.name(plant.scene())),
    }
}

/// The exact clearance of the vehicle at touchdown `t`: the minimum distance between its
/// shape (body, arms, propeller discs, gear legs of the plant's airframe) placed at the
/// touchdown pose and every obstacle and pit of the scene; `None` when the scene has none.
pub fn touchdown_clearance(
    plant: &Plant,
    t: &sim::plant::Touchdown,
) -> Option<sim::plant::clearance::Clearance> {
    // The plant was built from this scene, so its shapes build.
    let judge =
        sim::plant::clearance::ClearanceJudge::new(plant.scene(), &plant.config().airframe).ok()?;
    judge.at(glam::DVec3::from_array(t.position_m), t.attitude)
}

/// Whether touchdown `t` stands on the scene's main terrain: the gear touched the ground
/// plane, or the top of a pit's wall outside its footprint (which is ground level); not an
/// obstacle, not a pit's floor.
pub fn on_terrain(scene: &sim::scene::Scene, t: &sim::plant::Touchdown) -> bool {
    use sim::scene::object_id;
    let [x, y, _] = t.contact_point_m;
    match t.object {
        object_id::GROUND => true,
        object_id::DROP_OFF => !scene.pits.iter().any(|p| p.contains(x, y)),
        _ => false,
    }
}

/// Height above the start, metres, above which the vehicle counts as flying.
pub const AIRBORNE_HEIGHT_M: f64 = 0.3;

/// The report name of what object id `id` is.
pub fn surface_name(scene: &sim::scene::Scene, id: u16) -> String {
    use sim::scene::object_id;
    match id {
        object_id::GROUND => "ground".to_string(),
        object_id::DROP_OFF => "drop-off".to_string(),
        object_id::NONE => "nothing".to_string(),
        other => match object_id::obstacle_index(other) {
            Some(i) if i < scene.obstacles.len() => scene.obstacle_name(i),
            _ => format!("object {other}"),
        },
    }
}

/// A crash in words: what happened, where and against what.
pub fn describe_crash(crash: &sim::plant::Crash, scene: &sim::scene::Scene) -> String {
    use sim::plant::CrashReason;
    let what = match &crash.reason {
        CrashReason::HardImpact { vertical_speed_mps } => {
            format!("impact at {vertical_speed_mps:.2} m/s (limit {CRASH_SPEED_MPS} m/s)")
        }
        CrashReason::Tilt { tilt_deg } => {
            format!("tilted {tilt_deg:.0}° on contact (limit {CRASH_TILT_DEG}°)")
        }
        CrashReason::BodyContact { part } => format!("{part:?} touched"),
    };
    format!(
        "{what} on {} at t={:.2} s, ({:.2}, {:.2}, {:.2}) m",
        surface_name(scene, crash.object),
        crash.time_s,
        crash.position_m[0],
        crash.position_m[1],
        crash.position_m[2]
    )
}
