//! The companion's mission state machine. Its inputs are MAVLink telemetry (folded into
//! [`VehicleTelemetry`]), command acknowledgements and the [`Assessment`]s perception makes of
//! frames; its outputs are MAVLink commands and logged decisions. Each state carries its own
//! data (the streak while assessing, the counts while confirming or descending).

use super::config::{CompanionConfig, Fallback};
use super::perception::Assessment;
use crate::link::commands;
use crate::link::telemetry::VehicleTelemetry;
use crate::link::tracker::{still_getting_ready, CommandTracker};
use autopilot_shim::Mode;
use glam::{DVec2, DVec3};
use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage};

/// Consecutive assessments naming about the same disc.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Streak {
    /// Centre of the disc the streak follows, world [x, y] m.
    pub center: DVec2,
    /// Frames in a row.
    pub frames: u32,
}

/// Where the mission is, with the data of that state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum State {
    /// Waiting for the vehicle's heartbeat and position.
    Connect,
    /// Asking for GUIDED.
    SetGuided,
    /// Arming.
    Arm,
    /// Climbing to the search altitude.
    Takeoff,
    /// Flying to search point `index`.
    Transit {
        /// Index into the search points.
        index: usize,
    },
    /// Hovering over search point `index` while the map names a disc consistently.
    Assess {
        /// Index into the search points.
        index: usize,
        /// When the assessment started, seconds.
        since_s: f64,
        /// Frames in a row naming the same disc.
        streak: Streak,
    },
    /// Flying over the landing point at the search altitude.
    Reposition {
        /// The landing point, world [x, y].
        target: DVec2,
        /// The search is over (budget spent): a failed confirmation falls back.
        last: bool,
    },
    /// Hovering over the landing point until the map and the frames confirm its disc.
    Confirm {
        /// The landing point.
        target: DVec2,
        /// Good frames in a row.
        good: u32,
        /// Bad frames since confirming began.
        bad: u32,
        /// See [`State::Reposition`].
        last: bool,
    },
    /// Descending over the landing point while the map and the frames keep its disc clear.
    Descend {
        /// The landing point.
        target: DVec2,
        /// Bad frames in a row.
        bad: u32,
    },
    /// LAND commanded, waiting for touchdown and disarm.
    Land,
    /// Flying back over home for the fallback landing.
    ReturnHome,
    /// The fallback is being carried out (`Hover` holds; RTL/LAND wait for the disarm).
    Fallback(Fallback),
    /// Landed and disarmed.
    Done,
    /// A command was refused and the companion gave up.
    Failed,
}

impl State {
    /// The state in words, for logs and reports.
    pub fn describe(&self) -> String {
        let at = |p: &DVec2| format!("({:.2}, {:.2})", p.x, p.y);
        match self {
            State::Connect => "connect".to_string(),
            State::SetGuided => "set GUIDED".to_string(),
            State::Arm => "arm".to_string(),
            State::Takeoff => "take off".to_string(),
            State::Transit { index } => format!("fly to search point {}", index + 1),
            State::Assess { index, .. } => format!("assess search point {}", index + 1),
            State::Reposition { target, .. } => format!("reposition over {}", at(target)),
            State::Confirm { target, .. } => format!("confirm {}", at(target)),
            State::Descend { target, .. } => format!("descend onto {}", at(target)),
            State::Land => "LAND".to_string(),
            State::ReturnHome => "return home".to_string(),
            State::Fallback(f) => format!("fallback {f:?}"),
            State::Done => "done".to_string(),
            State::Failed => "failed".to_string(),
        }
    }

    /// The landing point this state flies to or over, if any.
    pub fn target(&self) -> Option<DVec2> {
        match *self {
            State::Reposition { target, .. }
            | State::Confirm { target, .. }
            | State::Descend { target, .. } => Some(target),
            _ => None,
        }
    }

    /// Whether frames are of use in this state (they feed the map in flight over the search
    /// area and decide in assess, confirm and descend).
    pub fn wants_frames(&self) -> bool {
        matches!(
            self,
            State::Transit { .. }
                | State::Assess { .. }
                | State::Reposition { .. }
                | State::Confirm { .. }
                | State::Descend { .. }
        )
    }
}

/// One logged decision.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Decision {
    /// Simulated time, seconds.
    pub time_s: f64,
    /// Index of the depth frame that caused it, if a frame did.
    pub frame_index: Option<u64>,
    /// The state it moved to, in words.
    pub state: String,
    /// Why.
    pub reason: String,
    /// Short label of a frame-caused decision ("accept", "abort", …), for its key frame.
    #[serde(skip)]
    pub label: Option<&'static str>,
}

/// Position targets are re-sent at this interval, seconds (companions stream at ~10 Hz).
const TARGET_PERIOD_S: f64 = 0.1;
/// Arrival tolerance over a target point, metres.
const ARRIVAL_M: f64 = 0.15;
/// Speed below which the vehicle counts as settled, m/s.
const SETTLED_MPS: f64 = 0.25;
/// Streams the companion asks for once it hears the vehicle: (message id, interval µs).
/// Pose at 50 Hz so every 30 Hz frame is mapped with a fresh estimate.
const STREAMS: [(u32, f32); 3] = [(30, 20_000.0), (32, 20_000.0), (245, 100_000.0)];

/// The mission.
#[derive(Debug)]
pub struct Mission {
    cfg: CompanionConfig,
    target_system: u8,
    state: State,
    outbox: Vec<MavMessage>,
    decisions: Vec<Decision>,
    search_points: Vec<DVec2>,
    home: Option<DVec3>,
    search_started_s: Option<f64>,
    /// The command awaiting its acknowledgement, and the retry pause.
    commands: CommandTracker,
    started_s: Option<f64>,
    last_target_s: f64,
    streams_requested: bool,
    /// The map's latest best disc (for the end of the search).
    latest_candidate: Option<DVec2>,
    /// The search point the current landing point came from.
    search_index: usize,
    /// The landing point committed to (world x, y, ground z).
    committed: Option<DVec3>,
    /// Whether the fallback was taken (no landing point within the budget).
    fell_back: bool,
}

/// Search points: a square grid of `step` around `center` within `radius`, nearest first.
pub fn search_points(center: DVec2, radius: f64, step: f64) -> Vec<DVec2> {
    let n = (radius / step).floor() as i64;
    let mut pts: Vec<DVec2> = (-n..=n)
        .flat_map(|i| (-n..=n).map(move |j| DVec2::new(i as f64, j as f64) * step))
        .filter(|d| d.length() <= radius + 1e-9)
        .map(|d| center + d)
        .collect();
    pts.sort_by(|a, b| {
        (*a - center)
            .length_squared()
            .total_cmp(&(*b - center).length_squared())
            .then(a.x.total_cmp(&b.x))
            .then(a.y.total_cmp(&b.y))
    });
    pts
}

impl Mission {
    /// A mission for vehicle `target_system` searching around `center`.
    pub fn new(cfg: CompanionConfig, target_system: u8, center: DVec2) -> Mission {
        let points = search_points(center, cfg.search_radius_m, cfg.search_step_m);
        Mission {
            cfg,
            target_system,
            state: State::Connect,
            outbox: Vec::new(),
            decisions: Vec::new(),
            search_points: points,
            home: None,
            search_started_s: None,
            commands: CommandTracker::default(),
            started_s: None,
            last_target_s: f64::NEG_INFINITY,
            streams_requested: false,
            latest_candidate: None,
            search_index: 0,
            committed: None,
            fell_back: false,
        }
    }

    /// Whether the fallback was taken (no landing point within the budget).
    pub fn used_fallback(&self) -> bool {
        self.fell_back
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.state
    }

    /// Every decision so far.
    pub fn decisions(&self) -> &[Decision] {
        &self.decisions
    }

    /// The vehicle position reported when it armed.
    pub fn home(&self) -> Option<DVec3> {
        self.home
    }

    /// The landing point committed to for the descent, world metres.
    pub fn committed(&self) -> Option<DVec3> {
        self.committed
    }

    /// Takes the messages to send to the vehicle.
    pub fn take_outbox(&mut self) -> Vec<MavMessage> {
        std::mem::take(&mut self.outbox)
    }

    fn decide(
        &mut self,
        now: f64,
        frame: Option<u64>,
        label: Option<&'static str>,
        state: State,
        reason: impl Into<String>,
    ) {
        self.state = state;
        self.decisions.push(Decision {
            time_s: now,
            frame_index: frame,
            state: state.describe(),
            reason: reason.into(),
            label,
        });
    }

    fn send_command(&mut self, msg: MavMessage, now: f64) {
        self.commands.send(&mut self.outbox, msg, now);
    }

    fn set_mode(&mut self, mode: Mode, now: f64) {
        self.send_command(
            commands::set_mode(self.target_system, mode.custom_mode()),
            now,
        );
    }

    fn send_target(&mut self, xy: DVec2, altitude: f64, velocity: Option<[f64; 3]>, now: f64) {
        if now - self.last_target_s >= TARGET_PERIOD_S {
            self.last_target_s = now;
            let home_z = self.home.map_or(0.0, |h| h.z);
            self.outbox.push(commands::position_target(
                self.target_system,
                [xy.x, xy.y, altitude + home_z],
                velocity,
            ));
        }
    }

    /// Folds an acknowledgement into the mission (`t` is the telemetry after the message).
    pub fn on_message(&mut self, msg: &MavMessage, t: &VehicleTelemetry, now: f64) {
        let Some(ack) = self.commands.on_message(msg) else {
            return;
        };
        if !ack.accepted() {
            let started = self.started_s.unwrap_or(now);
            let getting_ready = matches!(self.state, State::SetGuided | State::Arm)
                && still_getting_ready(started, now);
            if getting_ready {
                self.commands.retry_later(now);
            } else {
                let state = self.state;
                self.decide(
                    now,
                    None,
                    None,
                    State::Failed,
                    format!(
                        "{:?} refused ({:?}) in {}",
                        ack.command,
                        ack.result,
                        state.describe()
                    ),
                );
            }
        } else if self.state == State::Arm {
            self.home = Some(t.position_m);
        }
    }

    fn altitude(&self, t: &VehicleTelemetry) -> f64 {
        t.position_m.z - self.home.map_or(0.0, |h| h.z)
    }

    fn over(t: &VehicleTelemetry, xy: DVec2) -> bool {
        let p = t.position_m;
        DVec2::new(p.x, p.y).distance(xy) <= ARRIVAL_M && t.velocity_mps.length() <= SETTLED_MPS
    }

    fn budget_spent(&self, now: f64) -> bool {
        self.search_started_s
            .is_some_and(|t| now - t > self.cfg.budget_s)
    }

    /// The search is over: land on the map's best disc if there is one, else fall back.
    fn end_search(&mut self, now: f64, frame: Option<u64>) {
        if let Some(c) = self.latest_candidate {
            return self.decide(
                now,
                frame,
                None,
                State::Reposition {
                    target: c,
                    last: true,
                },
                format!(
                    "search budget of {:.0} s spent: the map's clearest disc is at ({:.2}, {:.2})",
                    self.cfg.budget_s, c.x, c.y
                ),
            );
        }
        self.start_fallback(now, frame);
    }

    fn start_fallback(&mut self, now: f64, frame: Option<u64>) {
        self.fell_back = true;
        let reason = format!(
            "no safe landing zone found within {:.0} s: falling back to {:?}",
            self.cfg.budget_s, self.cfg.fallback
        );
        match self.cfg.fallback {
            Fallback::Rtl => {
                self.set_mode(Mode::Rtl, now);
                self.decide(now, frame, None, State::Fallback(Fallback::Rtl), reason);
            }
            Fallback::Hover => {
                self.decide(now, frame, None, State::Fallback(Fallback::Hover), reason)
            }
            Fallback::LandHome => self.decide(now, frame, None, State::ReturnHome, reason),
        }
    }

    fn command_land(&mut self, now: f64) {
        self.set_mode(Mode::Land, now);
    }

    /// Advances the mission at simulated time `now` with telemetry `t` (every control tick).
    pub fn update(&mut self, t: &VehicleTelemetry, now: f64) {
        if let Some(command) = self.commands.timed_out(now) {
            return self.decide(
                now,
                None,
                None,
                State::Failed,
                format!("no acknowledgement of {command:?}"),
            );
        }
        if self.commands.busy(now) {
            return;
        }
        let flying = !matches!(
            self.state,
            State::Connect | State::SetGuided | State::Arm | State::Done | State::Failed
        );
        let guided_states = self.state.wants_frames() || self.state == State::ReturnHome;
        if guided_states && !t.in_mode(Mode::Guided) {
            // A failsafe or a ground station took over: stop steering, wait for the landing.
            let m = t.mode;
            return self.decide(
                now,
                None,
                None,
                State::Land,
                format!("the autopilot left GUIDED (mode {m}): standing aside"),
            );
        }
        if flying && self.state != State::Takeoff && !t.armed && t.on_ground {
            // The autopilot landed on its own (a failsafe, or a ground station's command).
            return self.decide(
                now,
                None,
                None,
                State::Done,
                "the vehicle landed and disarmed",
            );
        }
        let search_alt = self.cfg.search_altitude_m;
        match self.state {
            State::Connect => {
                if t.heartbeat_seen && !self.streams_requested {
                    // Fire-and-forget, as companions do: the streams' arrival is the answer.
                    self.streams_requested = true;
                    for (id, interval_us) in STREAMS {
                        self.outbox.push(commands::command_long(
                            self.target_system,
                            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
                            [id as f32, interval_us, 0.0, 0.0, 0.0, 0.0, 0.0],
                        ));
                    }
                }
                if t.heartbeat_seen && t.position_seen && t.attitude_seen {
                    self.started_s = Some(now);
                    self.decide(
                        now,
                        None,
                        None,
                        State::SetGuided,
                        "vehicle heard; asking for GUIDED",
                    );
                }
            }
            State::SetGuided => {
                if t.in_mode(Mode::Guided) {
                    self.decide(now, None, None, State::Arm, "GUIDED; arming");
                } else {
                    self.set_mode(Mode::Guided, now);
                }
            }
            State::Arm => {
                if t.armed {
                    self.send_command(commands::takeoff(self.target_system, search_alt), now);
                    self.decide(
                        now,
                        None,
                        None,
                        State::Takeoff,
                        format!("armed; taking off to {search_alt} m"),
                    );
                } else {
                    self.send_command(commands::arm(self.target_system, true), now);
                }
            }
            State::Takeoff => {
                if self.altitude(t) >= search_alt - (0.05 * search_alt).max(0.1) {
                    self.search_started_s = Some(now);
                    self.decide(
                        now,
                        None,
                        None,
                        State::Transit { index: 0 },
                        "at search altitude",
                    );
                }
            }
            State::Transit { index } => {
                if self.budget_spent(now) {
                    return self.end_search(now, None);
                }
                let p = self.search_points[index];
                self.send_target(p, search_alt, None, now);
                if Self::over(t, p) {
                    self.decide(
                        now,
                        None,
                        None,
                        State::Assess {
                            index,
                            since_s: now,
                            streak: Streak::default(),
                        },
                        format!("over search point {} ({:.2}, {:.2})", index + 1, p.x, p.y),
                    );
                }
            }
            State::Assess { index, since_s, .. } => {
                if self.budget_spent(now) {
                    return self.end_search(now, None);
                }
                self.send_target(self.search_points[index], search_alt, None, now);
                if now - since_s > self.cfg.dwell_s {
                    let next = (index + 1) % self.search_points.len().max(1);
                    self.decide(
                        now,
                        None,
                        None,
                        State::Transit { index: next },
                        "no consistent landing point here; next search point",
                    );
                }
            }
            State::Reposition { target, last } => {
                self.send_target(target, search_alt, None, now);
                if Self::over(t, target) {
                    self.decide(
                        now,
                        None,
                        None,
                        State::Confirm {
                            target,
                            good: 0,
                            bad: 0,
                            last,
                        },
                        "over the landing point",
                    );
                }
            }
            State::Confirm {
                target,
                good,
                bad,
                last,
            } => {
                if !last && self.budget_spent(now) {
                    // The map's disc is already being confirmed: that is the last try.
                    let reason = format!(
                        "search budget of {:.0} s spent: confirming ({:.2}, {:.2}) as the last try",
                        self.cfg.budget_s, target.x, target.y
                    );
                    let last_try = State::Confirm {
                        target,
                        good,
                        bad,
                        last: true,
                    };
                    self.decide(now, None, None, last_try, reason);
                }
                self.send_target(target, search_alt, None, now);
            }
            State::Descend { target, .. } => {
                let v = self.cfg.descent_speed_mps;
                let next_alt = (self.altitude(t) - v).max(0.0);
                self.send_target(target, next_alt, Some([0.0, 0.0, -v]), now);
            }
            State::ReturnHome => {
                let home = self.home.map_or(DVec2::ZERO, |h| DVec2::new(h.x, h.y));
                self.send_target(home, search_alt, None, now);
                if Self::over(t, home) {
                    self.command_land(now);
                    self.decide(
                        now,
                        None,
                        None,
                        State::Fallback(Fallback::LandHome),
                        "over home; LAND",
                    );
                }
            }
            State::Land | State::Fallback(Fallback::Rtl | Fallback::LandHome) => {
                if !t.armed && t.on_ground {
                    self.decide(now, None, None, State::Done, "landed and disarmed");
                }
            }
            State::Fallback(Fallback::Hover) | State::Done | State::Failed => {}
        }
    }

    /// Folds what perception made of one frame into the mission.
    pub fn on_assessment(&mut self, a: &Assessment, now: f64) {
        let frame = Some(a.frame_index);
        let candidate = a.candidate.map(|d| DVec2::from_array(d.center_m));
        // The map's latest disc, kept through frames that show none (the end of the search
        // flies to it and confirms it there, so a stale one is checked before any descent).
        if candidate.is_some() {
            self.latest_candidate = candidate;
        }
        match self.state {
            State::Assess {
                index,
                since_s,
                streak,
            } => {
                let streak = match candidate {
                    Some(c) if a.trustworthy => {
                        if streak.frames > 0 && streak.center.distance(c) <= self.cfg.consistency_m
                        {
                            Streak {
                                center: c,
                                frames: streak.frames + 1,
                            }
                        } else {
                            Streak {
                                center: c,
                                frames: 1,
                            }
                        }
                    }
                    _ => Streak::default(),
                };
                if streak.frames >= self.cfg.consistent_frames {
                    self.search_index = index;
                    let clearance = a.candidate.map_or(0.0, |d| d.clearance_m);
                    self.decide(
                        now,
                        frame,
                        Some("accept"),
                        State::Reposition {
                            target: streak.center,
                            last: false,
                        },
                        format!(
                            "landing point ({:.2}, {:.2}) on the map over {} frames \
                             (known-ground disc {clearance:.2} m)",
                            streak.center.x, streak.center.y, self.cfg.consistent_frames
                        ),
                    );
                } else {
                    self.state = State::Assess {
                        index,
                        since_s,
                        streak,
                    };
                }
            }
            State::Confirm {
                target,
                good,
                bad,
                last,
            } => {
                // While the target's disc is known ground on the map it is kept (a roomier
                // disc elsewhere does not move it: that made the choice jump as more ground
                // became known); once it no longer fits, move over the map's candidate.
                let target_clear_on_map = a.target.is_some_and(|t| t.map_clear);
                if let Some(c) = candidate.filter(|_| !target_clear_on_map) {
                    if c.distance(target) > self.cfg.consistency_m {
                        return self.decide(
                            now,
                            frame,
                            Some("recentre"),
                            State::Reposition { target: c, last },
                            format!(
                                "the map prefers ({:.2}, {:.2}) to ({:.2}, {:.2})",
                                c.x, c.y, target.x, target.y
                            ),
                        );
                    }
                }
                let ok = a
                    .target
                    .is_some_and(|t| t.map_clear && t.frame_clear && a.trustworthy);
                let (good, bad) = if ok { (good + 1, bad) } else { (0, bad + 1) };
                if good >= self.cfg.consistent_frames {
                    self.committed = Some(DVec3::new(
                        target.x,
                        target.y,
                        self.home.map_or(0.0, |h| h.z),
                    ));
                    self.decide(
                        now,
                        frame,
                        Some("descend"),
                        State::Descend { target, bad: 0 },
                        format!(
                            "landing disc clear on the map and from above over {} frames; \
                             descending at {} m/s",
                            self.cfg.consistent_frames, self.cfg.descent_speed_mps
                        ),
                    );
                } else if bad >= 3 * self.cfg.abort_frames {
                    if last {
                        self.start_fallback(now, frame);
                    } else {
                        let next = (self.search_index + 1) % self.search_points.len().max(1);
                        self.decide(
                            now,
                            frame,
                            Some("reject"),
                            State::Transit { index: next },
                            "landing point not clear from above; next search point",
                        );
                    }
                } else {
                    self.state = State::Confirm {
                        target,
                        good,
                        bad,
                        last,
                    };
                }
            }
            State::Descend { target, bad } => {
                if a.height_above_ground_m <= self.cfg.blind_height_m {
                    self.command_land(now);
                    return self.decide(
                        now,
                        frame,
                        Some("land"),
                        State::Land,
                        "below the camera's minimum range: holding the last assessment, LAND",
                    );
                }
                let check = a.target;
                let clear = check.is_some_and(|t| t.map_obstacle_cells == 0 && t.frame_clear);
                let bad = if clear && a.trustworthy { 0 } else { bad + 1 };
                if bad >= self.cfg.abort_frames {
                    self.committed = None;
                    self.decide(
                        now,
                        frame,
                        Some("abort"),
                        State::Reposition {
                            target,
                            last: false,
                        },
                        if a.trustworthy {
                            "obstacle under the descent: climbing back"
                        } else {
                            "confidence dropped during the descent: climbing back"
                        },
                    );
                } else {
                    self.state = State::Descend { target, bad };
                }
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests;
