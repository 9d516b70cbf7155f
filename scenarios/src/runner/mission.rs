//! The mission script: plays a scenario's `[[mission]]` steps against the autopilot the way a
//! ground-station script would — commands go out as MAVLink messages, progress is judged from
//! what the vehicle reports (its heartbeat, acknowledgements and position).

use crate::format::schema::{FlightModeName, MissionStep};
use crate::link::commands;
use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, MavResult};

/// What the script knows of the vehicle: the latest reported state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VehicleView {
    /// Simulated time, seconds.
    pub time_s: f64,
    /// Motors armed (from HEARTBEAT base_mode).
    pub armed: bool,
    /// ArduCopter custom_mode (from HEARTBEAT).
    pub mode: u32,
    /// Estimated position, world ENU metres, z = altitude above home.
    pub position_m: [f64; 3],
    /// Estimated speed, m/s.
    pub speed_mps: f64,
    /// The autopilot reports the vehicle on the ground.
    pub landed: bool,
    /// At least one HEARTBEAT has arrived.
    pub heartbeat_seen: bool,
}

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
    /// Nothing sent yet.
    Start,
    /// Waiting for the COMMAND_ACK of `command` (or the mode change of SET_MODE).
    AwaitAck { command: MavCmd, sent_s: f64 },
    /// Waiting for the vehicle to reach the step's goal.
    AwaitGoal { since_s: f64 },
    /// A command was refused while the vehicle was still getting ready: start the step
    /// again at `until_s`.
    Backoff { until_s: f64 },
}

/// How long to wait for an acknowledgement before the step fails.
const ACK_TIMEOUT_S: f64 = 3.0;
/// How long the `arm` step keeps retrying while the vehicle is not ready yet (estimator
/// converging, no position fix, pre-arm checks failing), as a ground-station script waits
/// for a vehicle to become armable.
const ARM_READY_TIMEOUT_S: f64 = 30.0;
/// Pause between retries of a refused command.
const RETRY_PAUSE_S: f64 = 1.0;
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

    /// Takes the messages the script wants sent to the vehicle.
    pub fn take_outbox(&mut self) -> Vec<MavMessage> {
        std::mem::take(&mut self.outbox)
    }

    /// Feeds one message received from the vehicle.
    pub fn on_message(&mut self, msg: &MavMessage, now_s: f64) {
        if let (Phase::AwaitAck { command, .. }, MavMessage::COMMAND_ACK(ack)) = (self.phase, msg) {
            if ack.command == command {
                let started = self.step_started_s.unwrap_or(now_s);
                let retryable = matches!(self.steps[self.index], MissionStep::Arm { .. })
                    && now_s - started < ARM_READY_TIMEOUT_S;
                if ack.result == MavResult::MAV_RESULT_ACCEPTED {
                    self.phase = Phase::AwaitGoal { since_s: now_s };
                } else if retryable {
                    self.arm_sent = false;
                    self.phase = Phase::Backoff {
                        until_s: now_s + RETRY_PAUSE_S,
                    };
                } else {
                    self.fail(now_s, format!("{command:?} refused: {:?}", ack.result));
                }
            }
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

    fn command(&mut self, command: MavCmd, params: [f32; 7], now_s: f64) {
        self.outbox
            .push(commands::command_long(self.target_system, command, params));
        self.phase = Phase::AwaitAck {
            command,
            sent_s: now_s,
        };
    }

    fn set_mode(&mut self, mode: FlightModeName, now_s: f64) {
        self.outbox
            .push(commands::set_mode(self.target_system, mode.custom_mode()));
        self.phase = Phase::AwaitAck {
            command: MavCmd::MAV_CMD_DO_SET_MODE,
            sent_s: now_s,
        };
    }

    fn goto(&mut self, position_m: [f64; 3]) {
        self.outbox.push(commands::position_target(
            self.target_system,
            position_m,
            None,
        ));
    }

    /// Advances the script at simulated time `v.time_s` given the vehicle's reported state.
    pub fn update(&mut self, v: &VehicleView) {
        let MissionState::Running { .. } = self.state else {
            return;
        };
        let now = v.time_s;
        if !v.heartbeat_seen {
            // Nothing is commanded before the vehicle has been heard from.
            return;
        }
        self.step_started_s.get_or_insert(now);
        if let Phase::Backoff { until_s } = self.phase {
            if now >= until_s {
                self.phase = Phase::Start;
            }
            return;
        }
        if let Phase::AwaitAck { command, sent_s } = self.phase {
            if now - sent_s > ACK_TIMEOUT_S {
                self.fail(now, format!("no acknowledgement of {command:?}"));
            }
            return;
        }
        let step = self.steps[self.index].clone();
        match (step, self.phase) {
            (MissionStep::Arm { mode }, Phase::Start) => {
                if !self.arm_sent && self.step_started_s == Some(now) {
                    self.log.push((now, format!("arm in {mode:?}")));
                }
                if v.mode != mode.custom_mode() {
                    // Mode first; the arm command follows once the mode is reported.
                    self.set_mode(mode, now);
                } else {
                    self.phase = Phase::AwaitGoal { since_s: now };
                }
            }
            (MissionStep::Arm { .. }, Phase::AwaitGoal { since_s }) => {
                if v.armed {
                    self.next_step(now);
                } else if !self.arm_sent {
                    self.arm_sent = true;
                    self.command(
                        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                        now,
                    );
                } else if now - since_s > ARM_TIMEOUT_S {
                    // Accepted but the heartbeat never showed the motors armed.
                    self.fail(now, "the vehicle did not report armed".to_string());
                }
            }
            (MissionStep::Takeoff { altitude_m, .. }, Phase::Start) => {
                self.log.push((now, format!("take off to {altitude_m} m")));
                self.command(
                    MavCmd::MAV_CMD_NAV_TAKEOFF,
                    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, altitude_m as f32],
                    now,
                );
            }
            (
                MissionStep::Takeoff {
                    altitude_m,
                    timeout_s,
                },
                Phase::AwaitGoal { since_s },
            ) => {
                // Done within 5 % (at least 10 cm) of the target, as takeoff scripts wait.
                if v.position_m[2] >= altitude_m - (0.05 * altitude_m).max(0.1) {
                    self.next_step(now);
                } else if now - since_s > timeout_s {
                    self.fail(now, format!("altitude {altitude_m} m not reached"));
                }
            }
            (MissionStep::Goto { position_m, .. }, Phase::Start) => {
                self.log.push((now, format!("go to {position_m:?}")));
                if v.mode != FlightModeName::Guided.custom_mode() {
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
                let d = distance(v.position_m, position_m);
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
                if v.mode != mode.custom_mode() {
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
                if !v.armed && v.landed {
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
                if !v.armed && v.landed {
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
            (_, Phase::AwaitAck { .. } | Phase::Backoff { .. }) => {}
        }
    }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}
