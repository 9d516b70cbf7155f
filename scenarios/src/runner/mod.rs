//! The lockstep runner: one deterministic loop of plant, sensors, autopilot and clients.
//!
//! ```text
//! physics 1200 Hz : plant.step(actuators)
//! control  400 Hz : sample = sensors.sample(plant) -> autopilot.update(sample) -> actuators
//!                   mission script <-> autopilot, MAVLink 2 bytes through the in-process link
//! record    50 Hz : trajectory sample (truth)
//! ```
//!
//! Time is the integer physics tick; nothing reads the wall clock except the final
//! `wall_time_s` measurement, which is excluded from every determinism comparison.

pub mod checks;
pub mod mission;
pub mod trajectory;

use crate::format::schema::Outcome;
use crate::format::{plant_config, Scenario};
use crate::link::tlog::{sim_time_to_tlog_us, TlogWriter};
use crate::link::{
    LinkError, Sender, GCS_COMPONENT_ID, GCS_SYSTEM_ID, VEHICLE_COMPONENT_ID, VEHICLE_SYSTEM_ID,
};
use crate::report::{Event, RunResult, TouchdownReport};
use autopilot_shim::hal::{PositionFix as ApFix, SensorInput};
use autopilot_shim::Autopilot;
use mavlink::dialects::ardupilotmega::{MavMessage, MavModeFlag};
use mission::{MissionScript, MissionState, VehicleView};
use sim::plant::Plant;
use sim::sensors::{SensorSample, SensorSuite};
use std::path::PathBuf;
use trajectory::{TrajectorySample, SAMPLE_HZ};

/// Physics steps per second.
pub const PHYSICS_HZ: u32 = 1200;
/// Autopilot loop rate.
pub const CONTROL_HZ: u32 = 400;
/// Physics steps per control loop.
const STEPS_PER_CONTROL: u64 = (PHYSICS_HZ / CONTROL_HZ) as u64;
/// Physics steps per trajectory sample.
const STEPS_PER_SAMPLE: u64 = (PHYSICS_HZ / SAMPLE_HZ) as u64;

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Overrides the scenario's seed.
    pub seed: Option<u64>,
    /// Write the MAVLink stream to this `.tlog`.
    pub tlog: Option<PathBuf>,
}

/// Why a run could not be carried out (as opposed to a check failing).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The plant refused the configuration.
    #[error("plant: {0}")]
    Plant(String),
    /// The sensors refused the configuration.
    #[error("sensors: {0}")]
    Sensors(String),
    /// The autopilot refused the configuration.
    #[error("autopilot: {0}")]
    Autopilot(String),
    /// The in-process MAVLink link failed.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// The telemetry log could not be written.
    #[error("telemetry log {path}: {source}")]
    Tlog {
        /// The log file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// What a finished run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The result (what `result.json` holds).
    pub result: RunResult,
    /// The sampled trajectory.
    pub samples: Vec<TrajectorySample>,
}

/// A run in progress.
pub struct Runner {
    name: String,
    seed: u64,
    expect: crate::format::Expect,
    plant: Plant,
    sensors: SensorSuite,
    autopilot: Autopilot,
    mission: MissionScript,
    gcs: Sender,
    vehicle: Sender,
    tlog: Option<TlogWriter>,
    view: VehicleView,
    actuators: [f64; 4],
    samples: Vec<TrajectorySample>,
    events: Vec<Event>,
    time_limit_ticks: u64,
    /// Set when the run has ended, with the reason.
    ended: Option<(Outcome, String)>,
}

impl std::fmt::Debug for Runner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Runner")
            .field("scenario", &self.name)
            .field("seed", &self.seed)
            .field("tick", &self.plant.tick())
            .finish_non_exhaustive()
    }
}

/// Copies the plant's sensor sample into the autopilot's input (the HIL boundary).
fn to_autopilot_input(s: &SensorSample) -> SensorInput {
    let us = |t: f64| (t.max(0.0) * 1e6).round() as u64;
    SensorInput {
        time_us: us(s.time_s),
        gyro_rps: s.imu.gyro_rps.to_array(),
        accel_mps2: s.imu.accel_mps2.to_array(),
        baro_altitude_m: s.baro.as_ref().map(|b| b.altitude_m),
        position_fix: s.position_fix.as_ref().map(|f| ApFix {
            position_m: f.position_m.to_array(),
            velocity_mps: f.velocity_mps.to_array(),
            measured_at_us: us(f.measured_at_s),
        }),
        rangefinder_m: s.rangefinder,
        battery_voltage_v: s.battery.voltage_v,
        battery_current_a: s.battery.current_a,
        battery_consumed_mah: s.battery.consumed_mah,
    }
}

/// Roll, pitch, yaw in degrees of a body→world (FLU→ENU) quaternion, aviation sense:
/// positive roll = right side down, positive pitch = nose up, yaw counter-clockwise from east.
pub fn attitude_deg(q: glam::DQuat) -> [f64; 3] {
    let (yaw, pitch, roll) = q.to_euler(glam::EulerRot::ZYX);
    // FLU: a rotation about +x lifts the left side (right side down) = roll right;
    // a rotation about +y (left) dips the nose = pitch down, so pitch flips sign.
    [roll.to_degrees(), -pitch.to_degrees(), yaw.to_degrees()]
}

impl Runner {
    /// Builds the world, the vehicle and the clients of `scenario`.
    pub fn new(scenario: &Scenario, options: &RunOptions) -> Result<Runner, RunError> {
        let file = &scenario.file;
        let seed = options.seed.unwrap_or(file.seed);
        let scene = file.world.scene();
        let plant = Plant::new(&scene, &plant_config(file), seed)
            .map_err(|e| RunError::Plant(e.to_string()))?;
        let sensors = SensorSuite::new(&file.sensors.flight_config(), seed)
            .map_err(|e| RunError::Sensors(e.to_string()))?;
        let autopilot = Autopilot::new(scenario.params.clone())
            .map_err(|e| RunError::Autopilot(e.to_string()))?;
        let tlog = match &options.tlog {
            Some(path) => Some(TlogWriter::create(path).map_err(|source| RunError::Tlog {
                path: path.clone(),
                source,
            })?),
            None => None,
        };
        let time_limit_ticks = (file.expect.time_limit_s * f64::from(PHYSICS_HZ)).ceil() as u64;
        Ok(Runner {
            name: scenario.name.clone(),
            seed,
            expect: file.expect.clone(),
            plant,
            sensors,
            autopilot,
            mission: MissionScript::new(file.mission.clone(), VEHICLE_SYSTEM_ID),
            gcs: Sender::new(GCS_SYSTEM_ID, GCS_COMPONENT_ID),
            vehicle: Sender::new(VEHICLE_SYSTEM_ID, VEHICLE_COMPONENT_ID),
            tlog,
            view: VehicleView::default(),
            actuators: [0.0; 4],
            samples: Vec::with_capacity(
                (file.expect.time_limit_s * f64::from(SAMPLE_HZ)).min(1e6) as usize + 1,
            ),
            events: Vec::new(),
            time_limit_ticks,
            ended: None,
        })
    }

    /// The plant (truth, scene, touchdowns).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The autopilot.
    pub fn autopilot(&self) -> &Autopilot {
        &self.autopilot
    }

    /// Simulated time, seconds.
    pub fn time_s(&self) -> f64 {
        self.plant.time_s()
    }

    /// How the run ended, once it has.
    pub fn ended(&self) -> Option<&(Outcome, String)> {
        self.ended.as_ref()
    }

    fn event(&mut self, text: String) {
        self.events.push(Event {
            time_s: self.plant.time_s(),
            text,
        });
    }

    /// Carries vehicle-bound messages through the link and the replies back.
    fn exchange(&mut self, to_vehicle: Vec<MavMessage>) -> Result<(), RunError> {
        let now = self.plant.time_s();
        let stamp = sim_time_to_tlog_us(now);
        for msg in to_vehicle {
            let (header, decoded) = self.gcs.transfer(&msg, stamp, self.tlog.as_mut())?;
            let replies = self.autopilot.handle_message(&header, &decoded);
            for reply in replies {
                self.deliver_to_clients(&reply, stamp)?;
            }
        }
        for msg in self.autopilot.take_outgoing() {
            self.deliver_to_clients(&msg, stamp)?;
        }
        Ok(())
    }

    fn deliver_to_clients(&mut self, msg: &MavMessage, stamp: u64) -> Result<(), RunError> {
        let (_, decoded) = self.vehicle.transfer(msg, stamp, self.tlog.as_mut())?;
        let now = self.plant.time_s();
        match &decoded {
            MavMessage::HEARTBEAT(hb) => {
                self.view.armed = hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                self.view.mode = hb.custom_mode;
                self.view.heartbeat_seen = true;
            }
            MavMessage::STATUSTEXT(st) => {
                let text = String::from_utf8_lossy(st.text.as_ref())
                    .trim_end_matches('\0')
                    .to_string();
                self.event(format!("autopilot: {text}"));
            }
            _ => {}
        }
        self.mission.on_message(&decoded, now);
        Ok(())
    }

    fn control_tick(&mut self) -> Result<(), RunError> {
        let sample = self.sensors.sample(&self.plant);
        let input = to_autopilot_input(&sample);
        let status = self.autopilot.status();
        self.view.time_s = self.plant.time_s();
        let home_z = status.home.map_or(0.0, |h| h.z);
        self.view.position_m = [status.position.x, status.position.y, status.position.z - home_z];
        self.view.speed_mps = status.velocity.length();
        self.view.landed = status.landed_state == autopilot_shim::LandedState::OnGround;
        self.mission.update(&self.view);
        let outbox = self.mission.take_outbox();
        self.exchange(outbox)?;
        for (t, text) in self.mission.take_log() {
            self.events.push(Event { time_s: t, text });
        }
        self.actuators = self.autopilot.update(&input);
        Ok(())
    }

    fn record(&mut self) {
        let truth = self.plant.truth();
        let battery = self.plant.battery();
        // Mode and arming straight from the autopilot, not from the 1 Hz heartbeat, so that
        // timings such as touchdown-to-disarm are exact.
        let status = self.autopilot.status();
        self.samples.push(TrajectorySample {
            time_s: self.plant.time_s(),
            position_m: truth.position_m.to_array(),
            velocity_mps: truth.velocity_mps.to_array(),
            attitude_deg: attitude_deg(truth.attitude),
            mode: status.mode.custom_mode(),
            armed: status.armed,
            battery_v: battery.voltage_v,
            target_m: status
                .target_position
                .map_or([f64::NAN; 3], |t| t.to_array()),
        });
    }

    /// Advances one physics step (and the control loop and recorder when due). Does nothing
    /// once the run has ended.
    pub fn step(&mut self) -> Result<(), RunError> {
        if self.ended.is_some() {
            return Ok(());
        }
        let tick = self.plant.tick();
        if tick % STEPS_PER_CONTROL == 0 {
            self.control_tick()?;
        }
        if tick % STEPS_PER_SAMPLE == 0 {
            self.record();
        }
        self.plant.step(self.actuators);
        self.ended = self.end_condition();
        Ok(())
    }

    fn end_condition(&self) -> Option<(Outcome, String)> {
        if let Some(crash) = self.plant.crash() {
            return Some((Outcome::Crashed, describe_crash(crash, self.plant.scene())));
        }
        match self.mission.state() {
            MissionState::Failed { reason } => {
                return Some((Outcome::Aborted, reason.clone()));
            }
            MissionState::Done => {
                let landed = !self.view.armed && self.flight_touchdown().is_some();
                return Some(if landed {
                    (Outcome::Landed, "landed and disarmed".to_string())
                } else {
                    (Outcome::Completed, "mission complete".to_string())
                });
            }
            MissionState::Running { .. } => {}
        }
        if self.plant.tick() >= self.time_limit_ticks {
            return Some((Outcome::Timeout, "time limit reached".to_string()));
        }
        None
    }

    /// The touchdown that ended the flight: the first gear contact after the vehicle was last
    /// more than [`AIRBORNE_HEIGHT_M`] above its start height (so a bounce after touchdown does
    /// not replace the touchdown itself).
    fn flight_touchdown(&self) -> Option<&sim::plant::Touchdown> {
        let start_z = self.samples.first().map_or(0.0, |s| s.position_m[2]);
        let last_airborne = self
            .samples
            .iter()
            .rev()
            .find(|s| s.position_m[2] > start_z + AIRBORNE_HEIGHT_M)?
            .time_s;
        self.plant
            .touchdowns()
            .iter()
            .find(|t| t.time_s >= last_airborne)
    }

    /// Runs until the end condition, then evaluates the checks.
    pub fn run_to_end(mut self) -> Result<RunOutput, RunError> {
        let wall = std::time::Instant::now();
        while self.ended.is_none() {
            self.step()?;
        }
        // One last sample at the final state.
        self.record();
        let wall_time_s = wall.elapsed().as_secs_f64();
        self.finish(wall_time_s)
    }

    fn finish(mut self, wall_time_s: f64) -> Result<RunOutput, RunError> {
        let (outcome, detail) = self
            .ended
            .clone()
            .unwrap_or((Outcome::Timeout, "stopped".to_string()));
        let scene = self.plant.scene().clone();
        let touchdown = self.flight_touchdown().map(|t| TouchdownReport {
            time_s: t.time_s,
            position_m: t.position_m,
            vertical_speed_mps: t.vertical_speed_mps,
            horizontal_speed_mps: t.horizontal_speed_mps,
            tilt_deg: t.tilt_deg,
            on_obstacle: t.on_obstacle,
            surface: surface_name(&scene, t.object),
        });
        let disarm_delay_s = touchdown.as_ref().and_then(|t| {
            self.samples
                .iter()
                .find(|s| s.time_s >= t.time_s && !s.armed)
                .map(|s| s.time_s - t.time_s)
        });
        let sim_time_s = self.plant.time_s();
        let crash = self.plant.crash().map(|c| describe_crash(c, &scene));
        let checks = checks::evaluate(
            &self.expect,
            &checks::Observed {
                outcome,
                sim_time_s,
                crashed: crash.is_some(),
                touchdown: touchdown.as_ref(),
                disarm_delay_s,
                samples: &self.samples,
                hover_windows: self.mission.hover_windows(),
            },
        );
        if let Some(log) = self.tlog.take() {
            let path = log.path().to_path_buf();
            log.finish()
                .map_err(|source| RunError::Tlog { path, source })?;
        }
        let passed = checks.iter().all(|c| c.passed);
        let result = RunResult {
            scenario: self.name.clone(),
            seed: self.seed,
            passed,
            outcome: outcome.as_str().to_string(),
            outcome_detail: detail,
            checks,
            touchdown,
            crash,
            sim_time_s,
            wall_time_s,
            real_time_factor: if wall_time_s > 0.0 {
                sim_time_s / wall_time_s
            } else {
                f64::INFINITY
            },
            trajectory_sha256: trajectory::trajectory_sha256(&self.samples),
            mavlink_packets: self.gcs.packets_sent() + self.vehicle.packets_sent(),
            events: std::mem::take(&mut self.events),
            landsim_version: env!("CARGO_PKG_VERSION").to_string(),
        };
        Ok(RunOutput {
            result,
            samples: self.samples,
        })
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
            format!("impact at {vertical_speed_mps:.2} m/s (limit 3 m/s)")
        }
        CrashReason::Tilt { tilt_deg } => format!("tilted {tilt_deg:.0}° on contact (limit 60°)"),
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

/// Loads nothing, runs `scenario` to the end with `options`.
pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<RunOutput, RunError> {
    Runner::new(scenario, options)?.run_to_end()
}
