//! The mission script: plays a scenario's `[[mission]]` steps against the autopilot the way a
//! ground-station script would — commands go out as MAVLink messages, progress is judged only
//! from what the vehicle reports over MAVLink at its default stream rates: HEARTBEAT (mode,
//! arming, 1 Hz), COMMAND_ACK, LOCAL_POSITION_NED (4 Hz) and EXTENDED_SYS_STATE (on the
//! ground, 1 Hz), folded into [`VehicleTelemetry`]. Altitudes are above the position reported
//! when arming was accepted.

use crate::format::schema::{FlightModeName, MissionStep};
use crate::link::telemetry::VehicleTelemetry;
use crate::link::tracker::{still_getting_ready, CommandTracker};
use crate::link::{commands, Client};
use glam::DVec3;
use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage};

/// Where the script is.
#[derive(Debug, Clone, PartialEq)]
pub enum MissionState {
    /// Working on step `index`.
    Running {
        /// Index into the mission list.
        index: usize,
    },
    /// Every step finished.
    Done,
    /// A step failed; the reason says which and why.
    Failed {
        /// Why.
        reason: String,
    },
}

/// Progress inside one step.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Nothing sent yet (or a refused command is to be sent again).
    Start,
    /// Waiting for the acknowledgement of the step's command ([`CommandTracker`]).
    AwaitAck,
    /// Waiting for the vehicle to reach the step's goal.
    AwaitGoal { since_s: f64 },
}

/// How long an accepted arm command may take to show in the heartbeat (sent at 1 Hz).
const ARM_TIMEOUT_S: f64 = 3.0;

/// The mission script.
#[derive(Debug)]
pub struct MissionScript {
    steps: Vec<MissionStep>,
    index: usize,
    phase: Phase,
    state: MissionState,
    outbox: Vec<MavMessage>,
    /// What the vehicle reported.
    telemetry: VehicleTelemetry,
    /// The position the vehicle reported when its arming was accepted (altitudes are
    /// judged above it).
    home: Option<DVec3>,
    /// The command awaiting its acknowledgement, and the retry pause.
    commands: CommandTracker,
    log: Vec<(f64, String)>,
    /// Time intervals [start, end) of hover steps with their target, for hover statistics.
    hover_windows: Vec<HoverWindow>,
    target_system: u8,
    /// Whether the arm command of the current `arm` step has gone out.
    arm_sent: bool,
    /// When the current step started, seconds (None until it does).
    step_started_s: Option<f64>,
}

/// A hover step's time window and where the vehicle was meant to be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoverWindow {
    /// Start, seconds.
    pub start_s: f64,
    /// End, seconds (open while the step runs).
    pub end_s: f64,
}

impl MissionScript {
    /// A script for `steps`, commanding system `target_system`.
    pub fn new(steps: Vec<MissionStep>, target_system: u8) -> Self {
        let state = if steps.is_empty() {
            MissionState::Done
        } else {
            MissionState::Running { index: 0 }
        };
        MissionScript {
            steps,
            index: 0,
            phase: Phase::Start,
            state,
            outbox: Vec::new(),
            telemetry: VehicleTelemetry::default(),
            home: None,
            commands: CommandTracker::default(),
            log: Vec::new(),
            hover_windows: Vec::new(),
            target_system,
            arm_sent: false,
            step_started_s: None,
        }
    }

    /// Where the script is.
    pub fn state(&self) -> &MissionState {
        &self.state
    }

    /// Hover windows seen so far.
    pub fn hover_windows(&self) -> &[HoverWindow] {
        &self.hover_windows
    }

    /// Takes what the script has said about its progress (time, text).
    pub fn take_log(&mut self) -> Vec<(f64, String)> {
        std::mem::take(&mut self.log)
    }

    /// What the script knows of the vehicle (from the messages it received).
    pub fn telemetry(&self) -> &VehicleTelemetry {
        &self.telemetry
    }

    fn on_ack(&mut self, ack: crate::link::tracker::Ack, now_s: f64) {
        if ack.accepted() {
            if ack.command == MavCmd::MAV_CMD_COMPONENT_ARM_DISARM {
                self.home = Some(self.telemetry.position_m);
            }
            self.phase = Phase::AwaitGoal { since_s: now_s };
            return;
        }
        let started = self.step_started_s.unwrap_or(now_s);
        let retryable = matches!(self.steps.get(self.index), Some(MissionStep::Arm { .. }))
            && still_getting_ready(started, now_s);
        if retryable {
            self.arm_sent = false;
            self.phase = Phase::Start;
            self.commands.retry_later(now_s);
        } else {
            self.fail(
                now_s,
                format!("{:?} refused: {:?}", ack.command, ack.result),
            );
        }
    }

    fn fail(&mut self, now_s: f64, reason: String) {
        self.log.push((
            now_s,
            format!("mission step {} failed: {reason}", self.index + 1),
        ));
        self.state = MissionState::Failed { reason };
    }

    fn next_step(&mut self, now_s: f64) {
        if let Some(w) = self.hover_windows.last_mut() {
            if w.end_s.is_infinite() {
                w.end_s = now_s;
            }
        }
        self.index += 1;
        self.phase = Phase::Start;
        self.arm_sent = false;
        self.step_started_s = None;
        self.state = if self.index < self.steps.len() {
            MissionState::Running { index: self.index }
        } else {
            self.log.push((now_s, "mission complete".to_string()));
            MissionState::Done
        };
    }

    fn command(&mut self, msg: MavMessage, now_s: f64) {
        self.commands.send(&mut self.outbox, msg, now_s);
        self.phase = Phase::AwaitAck;
    }

    fn set_mode(&mut self, mode: FlightModeName, now_s: f64) {
        let msg = commands::set_mode(self.target_system, mode.mode().custom_mode());
        self.command(msg, now_s);
    }

    fn goto(&mut self, position_m: [f64; 3]) {
        self.outbox.push(commands::position_target(
            self.target_system,
            position_m,
            None,
        ));
    }

    /// The reported position with z as the altitude above home (world ENU metres).
    fn position(&self) -> [f64; 3] {
        let p = self.telemetry.position_m - DVec3::Z * self.home.map_or(0.0, |h| h.z);
        p.to_array()
    }

    /// Whether the vehicle reports flight mode `mode`.
    fn in_mode(&self, mode: FlightModeName) -> bool {
        self.telemetry.in_mode(mode.mode())
    }

    /// Whether the vehicle reports itself on the ground and disarmed.
    fn landed_and_disarmed(&self) -> bool {
        !self.telemetry.armed && self.telemetry.on_ground
    }

    /// Advances the script at simulated time `now` from what the vehicle reported.
    fn advance(&mut self, now: f64) {
        let MissionState::Running { .. } = self.state else {
            return;
        };
        if !self.telemetry.heartbeat_seen {
            // Nothing is commanded before the vehicle has been heard from.
            return;
        }
        self.step_started_s.get_or_insert(now);
        if let Some(command) = self.commands.timed_out(now) {
            return self.fail(now, format!("no acknowledgement of {command:?}"));
        }
        if self.commands.busy(now) {
            return;
        }
        let step = self.steps[self.index].clone();
        match (step, self.phase) {
            (MissionStep::Arm { mode }, Phase::Start) => {
                if !self.arm_sent && self.step_started_s == Some(now) {
                    self.log.push((now, format!("arm in {mode:?}")));
                }
                if !self.in_mode(mode) {
                    // Mode first; the arm command follows once the mode is reported.
                    self.set_mode(mode, now);
                } else {
                    self.phase = Phase::AwaitGoal { since_s: now };
                }
            }
            (MissionStep::Arm { .. }, Phase::AwaitGoal { since_s }) => {
                if self.telemetry.armed {
                    self.next_step(now);
                } else if !self.arm_sent {
                    self.arm_sent = true;
                    self.command(commands::arm(self.target_system, true), now);
                } else if now - since_s > ARM_TIMEOUT_S {
                    // Accepted but the heartbeat never showed the motors armed.
                    self.fail(now, "the vehicle did not report armed".to_string());
                }
            }
            (MissionStep::Takeoff { altitude_m, .. }, Phase::Start) => {
                self.log.push((now, format!("take off to {altitude_m} m")));
                self.command(commands::takeoff(self.target_system, altitude_m), now);
            }
            (
                MissionStep::Takeoff {
                    altitude_m,
                    timeout_s,
                },
                Phase::AwaitGoal { since_s },
            ) => {
                // Done within 5 % (at least 10 cm) of the target, as takeoff scripts wait.
                if self.position()[2] >= altitude_m - (0.05 * altitude_m).max(0.1) {
                    self.next_step(now);
                } else if now - since_s > timeout_s {
                    self.fail(now, format!("altitude {altitude_m} m not reached"));
                }
            }
            (MissionStep::Goto { position_m, .. }, Phase::Start) => {
                self.log.push((now, format!("go to {position_m:?}")));
                if !self.in_mode(FlightModeName::Guided) {
                    self.set_mode(FlightModeName::Guided, now);
                } else {
                    self.phase = Phase::AwaitGoal { since_s: now };
                }
                self.goto(position_m);
            }
            (
                MissionStep::Goto {
                    position_m,
                    tolerance_m,
                    timeout_s,
                },
                Phase::AwaitGoal { since_s },
            ) => {
                let d = distance(self.position(), position_m);
                if d <= tolerance_m {
                    self.next_step(now);
                } else if now - since_s > timeout_s {
                    self.fail(now, format!("{position_m:?} not reached ({d:.2} m away)"));
                }
            }
            (MissionStep::Hover { mode, duration_s }, Phase::Start) => {
                self.log
                    .push((now, format!("hover {duration_s} s in {mode:?}")));
                self.hover_windows.push(HoverWindow {
                    start_s: now,
                    end_s: f64::INFINITY,
                });
                if !self.in_mode(mode) {
                    self.set_mode(mode, now);
                } else {
                    self.phase = Phase::AwaitGoal { since_s: now };
                }
            }
            (MissionStep::Hover { duration_s, .. }, Phase::AwaitGoal { .. }) => {
                let started = self.hover_windows.last().map_or(now, |w| w.start_s);
                if now - started >= duration_s {
                    self.next_step(now);
                }
            }
            (MissionStep::Land { .. }, Phase::Start) => {
                self.log.push((now, "land".to_string()));
                self.set_mode(FlightModeName::Land, now);
            }
            (MissionStep::Land { timeout_s }, Phase::AwaitGoal { since_s }) => {
                if self.landed_and_disarmed() {
                    self.next_step(now);
                } else if now - since_s > timeout_s {
                    self.fail(now, "not landed and disarmed in time".to_string());
                }
            }
            (MissionStep::Auto { .. }, Phase::Start) => {
                self.log.push((now, "fly the mission in AUTO".to_string()));
                self.set_mode(FlightModeName::Auto, now);
            }
            (MissionStep::Auto { timeout_s }, Phase::AwaitGoal { since_s }) => {
                if self.landed_and_disarmed() {
                    self.next_step(now);
                } else if now - since_s > timeout_s {
                    self.fail(
                        now,
                        "the AUTO mission did not end landed and disarmed".into(),
                    );
                }
            }
            (MissionStep::Wait { .. }, Phase::Start) => {
                self.phase = Phase::AwaitGoal { since_s: now };
            }
            (MissionStep::Wait { duration_s }, Phase::AwaitGoal { since_s }) => {
                if now - since_s >= duration_s {
                    self.next_step(now);
                }
            }
            (_, Phase::AwaitAck) => {}
        }
    }
}

impl Client for MissionScript {
    fn on_message(&mut self, msg: &MavMessage, now_s: f64) {
        self.telemetry.update(msg);
        if let Some(ack) = self.commands.on_message(msg) {
            if matches!(self.state, MissionState::Running { .. }) {
                self.on_ack(ack, now_s);
            }
        }
    }

    fn update(&mut self, now_s: f64) {
        self.advance(now_s);
    }

    fn take_outbox(&mut self) -> Vec<MavMessage> {
        std::mem::take(&mut self.outbox)
    }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}
