//! The landing companion: the onboard computer that lands the vehicle with the detector in
//! the loop, talking to the autopilot only in MAVLink.
//!
//! ```text
//! connect → GUIDED → arm → take off to the search altitude → fly to a search point
//!   → assess  (N consecutive consistent frames: the landing disc around the landing point is
//!              free of obstacles and the fit RMS is under its limit)
//!   → reposition over the landing point (GUIDED position target) → assess again
//!   → descend while re-assessing (climb back and resume the search when the disc stops
//!              being clear or confidence drops)
//!   → below the camera's minimum range: hold the last good assessment → LAND → disarmed
//! no landing point within the budget → the scenario's fallback (RTL, hover, land at home)
//! ```
//!
//! Every decision is logged with the index of the frame that caused it, and the depth and
//! detector mask of each decision frame are kept for the artifacts.

pub mod config;
pub mod telemetry;

use crate::link::commands;
use config::{CompanionConfig, Fallback};
use detector::{Attitude, Detector, DetectorConfig, Method, Verdict};
use glam::{DVec2, DVec3};
use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, MavResult};
use sim::kinect::camera::{CameraPose, Mount};
use telemetry::VehicleTelemetry;

/// ArduCopter custom modes the companion uses.
mod mode {
    pub const GUIDED: u32 = 4;
    pub const RTL: u32 = 6;
    pub const LAND: u32 = 9;
}

/// Where the companion is in its mission.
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
    /// Hovering over search point `index`, judging frames.
    Assess {
        /// Index into the search points.
        index: usize,
        /// When the assessment started, seconds.
        since_s: f64,
    },
    /// Flying over the accepted landing point at the search altitude.
    Reposition {
        /// The landing point, world [x, y].
        target: DVec2,
    },
    /// Hovering over the landing point, confirming it before the descent.
    Confirm {
        /// The landing point.
        target: DVec2,
    },
    /// Descending over the landing point while re-assessing.
    Descend {
        /// The landing point.
        target: DVec2,
    },
    /// Below the camera's minimum range: LAND commanded, waiting for touchdown and disarm.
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
            State::Reposition { target } => format!("reposition over {}", at(target)),
            State::Confirm { target } => format!("confirm {}", at(target)),
            State::Descend { target } => format!("descend onto {}", at(target)),
            State::Land => "LAND".to_string(),
            State::ReturnHome => "return home".to_string(),
            State::Fallback(f) => format!("fallback {f:?}"),
            State::Done => "done".to_string(),
            State::Failed => "failed".to_string(),
        }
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
}

/// The depth frame and detector mask of a decision, for the artifacts folder.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyFrame {
    /// Frame index.
    pub frame_index: u64,
    /// Short label of the decision ("accept", "abort", …).
    pub label: String,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Depth, mm.
    pub depth_mm: Vec<u16>,
    /// Detector mask (detector::mask classes).
    pub mask: Vec<u8>,
}

/// What one frame said about a candidate landing point.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Assessment {
    /// Landing point, world.
    point: DVec3,
    /// Height of the camera above the surface there, metres.
    height_m: f64,
    /// Radius of the obstacle-free disc around it, as the detector saw it, metres.
    clearance_m: f64,
}

/// Re-centre during confirm when a landing point this much roomier is seen from above...
const RECENTRE_GAIN_M: f64 = 0.1;
/// ...and it lies at least this far from the current target, metres.
const RECENTRE_MIN_SHIFT_M: f64 = 0.1;

/// Keep at most this many key frames (a long search would otherwise hoard memory).
const MAX_KEY_FRAMES: usize = 24;
/// Position targets are re-sent at this interval, seconds (companions stream at ~10 Hz).
const TARGET_PERIOD_S: f64 = 0.1;
/// Arrival tolerance over a target point, metres.
const ARRIVAL_M: f64 = 0.15;
/// Speed below which the vehicle counts as settled, m/s.
const SETTLED_MPS: f64 = 0.25;
/// Wait this long for an acknowledgement, seconds.
const ACK_TIMEOUT_S: f64 = 3.0;
/// Retry a command refused while the vehicle is still getting ready for this long, seconds.
const READY_TIMEOUT_S: f64 = 30.0;

/// The companion computer.
pub struct Companion {
    cfg: CompanionConfig,
    detector: Detector,
    mount: Mount,
    target_system: u8,
    telemetry: VehicleTelemetry,
    state: State,
    outbox: Vec<MavMessage>,
    decisions: Vec<Decision>,
    key_frames: Vec<KeyFrame>,
    search_points: Vec<DVec2>,
    home: Option<DVec3>,
    search_started_s: Option<f64>,
    pending: Option<(MavCmd, f64)>,
    started_s: Option<f64>,
    last_target_s: f64,
    streak: Vec<Assessment>,
    bad_frames: u32,
    last_good: Option<Assessment>,
    frames_seen: u64,
    /// Whether the current candidate was already re-centred once during confirm.
    recentred: bool,
    streams_requested: bool,
    /// A refused command is retried no earlier than this, seconds.
    retry_at_s: f64,
    /// The landing point accepted from the search altitude.
    candidate: Option<Assessment>,
    /// The search point the current candidate came from.
    search_index: usize,
    /// Good frames in a row while confirming.
    good_frames: u32,
    /// Whether the fallback was taken.
    fell_back: bool,
}

/// Pause before retrying a command refused while the vehicle gets ready, seconds.
const RETRY_PAUSE_S: f64 = 1.0;

/// Streams the companion asks for once it hears the vehicle: (message id, interval µs).
/// Pose at 50 Hz so every 30 Hz frame is mapped with a fresh estimate.
const STREAMS: [(u32, f32); 3] = [(30, 20_000.0), (32, 20_000.0), (245, 100_000.0)];

impl std::fmt::Debug for Companion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Companion")
            .field("state", &self.state)
            .field("frames_seen", &self.frames_seen)
            .finish_non_exhaustive()
    }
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

impl Companion {
    /// A companion for the vehicle `target_system` with the camera on `mount`, searching
    /// around `start_xy` unless the configuration names a centre, requiring a clear disc of
    /// `landing_disc_radius_m` (from [`CompanionConfig::landing_disc_radius_m`]) around its
    /// landing point.
    pub fn new(
        cfg: CompanionConfig,
        landing_disc_radius_m: f64,
        mount: Mount,
        target_system: u8,
        start_xy: [f64; 2],
    ) -> Result<Companion, String> {
        cfg.validate()?;
        let method: Method = cfg.method.parse()?;
        let mut det_cfg = DetectorConfig::with_method(method);
        det_cfg.landing_disc_radius_m = landing_disc_radius_m;
        if let Some(t) = cfg.threshold_mm {
            det_cfg.threshold.base_mm = t;
        }
        let detector = Detector::new(det_cfg).map_err(|e| format!("detector: {e}"))?;
        let center = DVec2::from_array(cfg.search_center_m.unwrap_or(start_xy));
        let points = search_points(center, cfg.search_radius_m, cfg.search_step_m);
        Ok(Companion {
            cfg,
            detector,
            mount,
            target_system,
            telemetry: VehicleTelemetry::default(),
            state: State::Connect,
            outbox: Vec::new(),
            decisions: Vec::new(),
            key_frames: Vec::new(),
            search_points: points,
            home: None,
            search_started_s: None,
            pending: None,
            started_s: None,
            last_target_s: f64::NEG_INFINITY,
            streak: Vec::new(),
            bad_frames: 0,
            last_good: None,
            frames_seen: 0,
            recentred: false,
            streams_requested: false,
            retry_at_s: f64::NEG_INFINITY,
            candidate: None,
            search_index: 0,
            good_frames: 0,
            fell_back: false,
        })
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.state
    }

    /// Every decision so far.
    pub fn decisions(&self) -> &[Decision] {
        &self.decisions
    }

    /// The key frames kept so far.
    pub fn key_frames(&self) -> &[KeyFrame] {
        &self.key_frames
    }

    /// Radius of the disc that must be clear around the landing point, metres.
    pub fn landing_disc_radius_m(&self) -> f64 {
        self.detector.config().landing_disc_radius_m
    }

    /// Whether the companion has taken its fallback (no landing point within the budget).
    pub fn used_fallback(&self) -> bool {
        self.fell_back
    }

    /// The landing point the companion committed to, if any (world metres).
    pub fn chosen_landing_point(&self) -> Option<[f64; 3]> {
        self.last_good.map(|a| a.point.to_array())
    }

    /// Takes the messages to send to the vehicle.
    pub fn take_outbox(&mut self) -> Vec<MavMessage> {
        std::mem::take(&mut self.outbox)
    }

    fn decide(&mut self, now: f64, frame: Option<u64>, state: State, reason: impl Into<String>) {
        self.state = state;
        self.streak.clear();
        self.bad_frames = 0;
        self.good_frames = 0;
        self.decisions.push(Decision {
            time_s: now,
            frame_index: frame,
            state: state.describe(),
            reason: reason.into(),
        });
    }

    fn send_command(&mut self, msg: MavMessage, command: MavCmd, now: f64) {
        self.outbox.push(msg);
        self.pending = Some((command, now));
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

    /// Feeds one message received from the vehicle.
    pub fn on_message(&mut self, msg: &MavMessage, now: f64) {
        self.telemetry.update(msg);
        if let (Some((command, _)), MavMessage::COMMAND_ACK(ack)) = (self.pending, msg) {
            if ack.command != command {
                return;
            }
            self.pending = None;
            if ack.result != MavResult::MAV_RESULT_ACCEPTED {
                let started = self.started_s.unwrap_or(now);
                let getting_ready = matches!(self.state, State::SetGuided | State::Arm)
                    && now - started < READY_TIMEOUT_S;
                if getting_ready {
                    self.retry_at_s = now + RETRY_PAUSE_S;
                } else {
                    let state = self.state;
                    self.decide(
                        now,
                        None,
                        State::Failed,
                        format!("{command:?} refused ({:?}) in {state:?}", ack.result),
                    );
                }
            } else if self.state == State::Arm {
                self.home = Some(self.telemetry.position_m);
            }
        }
    }

    fn altitude(&self) -> f64 {
        self.telemetry.position_m.z - self.home.map_or(0.0, |h| h.z)
    }

    fn over(&self, xy: DVec2) -> bool {
        let p = self.telemetry.position_m;
        DVec2::new(p.x, p.y).distance(xy) <= ARRIVAL_M
            && self.telemetry.velocity_mps.length() <= SETTLED_MPS
    }

    fn budget_spent(&self, now: f64) -> bool {
        self.search_started_s
            .is_some_and(|t| now - t > self.cfg.budget_s)
    }

    fn start_fallback(&mut self, now: f64, frame: Option<u64>) {
        self.fell_back = true;
        let reason = format!(
            "no safe landing zone found within {:.0} s: falling back to {:?}",
            self.cfg.budget_s, self.cfg.fallback
        );
        match self.cfg.fallback {
            Fallback::Rtl => {
                self.send_command(
                    commands::set_mode(self.target_system, mode::RTL),
                    MavCmd::MAV_CMD_DO_SET_MODE,
                    now,
                );
                self.decide(now, frame, State::Fallback(Fallback::Rtl), reason);
            }
            Fallback::Hover => self.decide(now, frame, State::Fallback(Fallback::Hover), reason),
            Fallback::LandHome => self.decide(now, frame, State::ReturnHome, reason),
        }
    }

    /// Advances the mission at simulated time `now` (call every control tick).
    pub fn update(&mut self, now: f64) {
        let t = self.telemetry;
        if let Some((command, sent)) = self.pending {
            if now - sent > ACK_TIMEOUT_S {
                self.pending = None;
                self.decide(
                    now,
                    None,
                    State::Failed,
                    format!("no acknowledgement of {command:?}"),
                );
            }
            return;
        }
        if now < self.retry_at_s {
            return;
        }
        let flying = !matches!(
            self.state,
            State::Connect | State::SetGuided | State::Arm | State::Done | State::Failed
        );
        let guided_states = matches!(
            self.state,
            State::Transit { .. }
                | State::Assess { .. }
                | State::Reposition { .. }
                | State::Confirm { .. }
                | State::Descend { .. }
                | State::ReturnHome
        );
        if guided_states && t.mode != mode::GUIDED {
            // A failsafe or a ground station took over: stop steering, wait for the landing.
            let m = t.mode;
            self.decide(
                now,
                None,
                State::Land,
                format!("the autopilot left GUIDED (mode {m}): standing aside"),
            );
            return;
        }
        if flying && self.state != State::Takeoff && !t.armed && t.on_ground {
            // The autopilot landed on its own (a failsafe, or a ground station's command).
            self.decide(now, None, State::Done, "the vehicle landed and disarmed");
            return;
        }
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
                        State::SetGuided,
                        "vehicle heard; asking for GUIDED",
                    );
                }
            }
            State::SetGuided => {
                if t.mode == mode::GUIDED {
                    self.decide(now, None, State::Arm, "GUIDED; arming");
                } else {
                    self.send_command(
                        commands::set_mode(self.target_system, mode::GUIDED),
                        MavCmd::MAV_CMD_DO_SET_MODE,
                        now,
                    );
                }
            }
            State::Arm => {
                if t.armed {
                    self.send_command(
                        commands::takeoff(self.target_system, self.cfg.search_altitude_m),
                        MavCmd::MAV_CMD_NAV_TAKEOFF,
                        now,
                    );
                    let alt = self.cfg.search_altitude_m;
                    self.decide(
                        now,
                        None,
                        State::Takeoff,
                        format!("armed; taking off to {alt} m"),
                    );
                } else {
                    self.send_command(
                        commands::arm(self.target_system, true),
                        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                        now,
                    );
                }
            }
            State::Takeoff => {
                let alt = self.cfg.search_altitude_m;
                if self.altitude() >= alt - (0.05 * alt).max(0.1) {
                    self.search_started_s = Some(now);
                    self.decide(now, None, State::Transit { index: 0 }, "at search altitude");
                }
            }
            State::Transit { index } => {
                if self.budget_spent(now) {
                    return self.start_fallback(now, None);
                }
                let p = self.search_points[index];
                self.send_target(p, self.cfg.search_altitude_m, None, now);
                if self.over(p) {
                    self.decide(
                        now,
                        None,
                        State::Assess {
                            index,
                            since_s: now,
                        },
                        format!("over search point {} ({:.2}, {:.2})", index + 1, p.x, p.y),
                    );
                }
            }
            State::Assess { index, since_s } => {
                if self.budget_spent(now) {
                    return self.start_fallback(now, None);
                }
                self.send_target(
                    self.search_points[index],
                    self.cfg.search_altitude_m,
                    None,
                    now,
                );
                if now - since_s > self.cfg.dwell_s {
                    let next = (index + 1) % self.search_points.len().max(1);
                    self.decide(
                        now,
                        None,
                        State::Transit { index: next },
                        "no consistent landing point here; next search point",
                    );
                }
            }
            State::Reposition { target } => {
                self.send_target(target, self.cfg.search_altitude_m, None, now);
                if self.over(target) {
                    self.decide(
                        now,
                        None,
                        State::Confirm { target },
                        "over the landing point",
                    );
                }
            }
            State::Confirm { target } => {
                if self.budget_spent(now) {
                    return self.start_fallback(now, None);
                }
                self.send_target(target, self.cfg.search_altitude_m, None, now);
            }
            State::Descend { target } => {
                let v = self.cfg.descent_speed_mps;
                let next_alt = (self.altitude() - v).max(0.0);
                self.send_target(target, next_alt, Some([0.0, 0.0, -v]), now);
            }
            State::ReturnHome => {
                let home = self.home.map_or(DVec2::ZERO, |h| DVec2::new(h.x, h.y));
                self.send_target(home, self.cfg.search_altitude_m, None, now);
                if self.over(home) {
                    self.send_command(
                        commands::set_mode(self.target_system, mode::LAND),
                        MavCmd::MAV_CMD_DO_SET_MODE,
                        now,
                    );
                    self.decide(
                        now,
                        None,
                        State::Fallback(Fallback::LandHome),
                        "over home; LAND",
                    );
                }
            }
            State::Land | State::Fallback(Fallback::Rtl | Fallback::LandHome) => {
                if !t.armed && t.on_ground {
                    self.decide(now, None, State::Done, "landed and disarmed");
                }
            }
            State::Fallback(Fallback::Hover) | State::Done | State::Failed => {}
        }
    }

    /// Whether the companion is in a state that judges depth frames (assess, confirm,
    /// descend). In the others it ignores them, so the runner need not render them.
    pub fn wants_frames(&self) -> bool {
        matches!(
            self.state,
            State::Assess { .. } | State::Confirm { .. } | State::Descend { .. }
        )
    }

    /// Counts a delivered frame the companion did not look at (see [`Companion::wants_frames`]).
    pub fn on_frame_ignored(&mut self) {
        self.frames_seen += 1;
    }

    /// Judges one delivered depth frame taken with vehicle attitude `frame.vehicle_attitude`.
    pub fn on_frame(&mut self, frame: &sim::kinect::DepthFrame, now: f64) {
        self.frames_seen += 1;
        if !self.wants_frames() {
            return;
        }
        let intrinsics = detector::Intrinsics {
            fx: frame.intrinsics.fx,
            fy: frame.intrinsics.fy,
            cx: frame.intrinsics.cx,
            cy: frame.intrinsics.cy,
        };
        let Ok(view) = detector::DepthFrame::new(
            &frame.depth_mm,
            frame.width as usize,
            frame.height as usize,
            intrinsics,
        ) else {
            return;
        };
        // The frame's attitude is the body → world ZYX Euler angles at the shutter; the
        // detector wants aviation roll (right side down) and pitch (nose up).
        let [roll, pitch_flu, _] = frame.vehicle_attitude_rpy_deg;
        let attitude = Attitude::from_degrees(roll, -pitch_flu);
        let required = self.landing_disc_radius_m();
        // `detect_with_attitude` is the attitude-aided method; the others search on their own.
        let result = if self.detector.config().method == Method::LzAttitude {
            self.detector.detect_with_attitude(&view, attitude)
        } else {
            self.detector.detect(&view)
        };
        let trustworthy = result
            .fit_rms_mm
            .is_some_and(|r| r <= self.cfg.max_fit_rms_mm);
        let pose = CameraPose::from_vehicle(
            &self.mount,
            self.telemetry.position_m,
            self.telemetry.attitude,
        );
        let assessment = result
            .landing_point
            .filter(|lp| trustworthy && lp.clearance_m >= required)
            .map(|lp| Assessment {
                point: pose.position_m + pose.orientation * DVec3::from_array(lp.camera_m),
                height_m: lp.camera_m[2],
                clearance_m: lp.clearance_m,
            });
        let safe_view = result.verdict == Verdict::Safe && trustworthy;
        let index = frame.frame_index;
        let mask = result.mask.clone();
        match self.state {
            State::Assess {
                index: point_index, ..
            } => {
                if let Some(a) = self.extend_streak(assessment) {
                    self.candidate = Some(a);
                    self.recentred = false;
                    self.search_index = point_index;
                    let target = DVec2::new(a.point.x, a.point.y);
                    self.keep(frame, &mask, "accept");
                    self.decide(
                        now,
                        Some(index),
                        State::Reposition { target },
                        format!(
                            "landing point ({:.2}, {:.2}) consistent over {} frames ({})",
                            target.x,
                            target.y,
                            self.cfg.consistent_frames,
                            if safe_view {
                                "view safe"
                            } else {
                                "clear disc in an unsafe view"
                            }
                        ),
                    );
                }
            }
            State::Confirm { target } => {
                // Seen from straight above, the view is no longer cut by the image border
                // where the point was found: if a clearly roomier point shows up consistently,
                // move over it once before committing.
                if !self.recentred {
                    if let Some(better) = self.extend_streak(assessment) {
                        let before = self.candidate.map_or(0.0, |c| c.clearance_m);
                        let shift =
                            DVec2::new(better.point.x - target.x, better.point.y - target.y)
                                .length();
                        if better.clearance_m >= before + RECENTRE_GAIN_M
                            && shift >= RECENTRE_MIN_SHIFT_M
                        {
                            self.recentred = true;
                            self.candidate = Some(better);
                            let to = DVec2::new(better.point.x, better.point.y);
                            self.keep(frame, &mask, "recentre");
                            self.decide(
                                now,
                                Some(index),
                                State::Reposition { target: to },
                                format!(
                                    "roomier landing point ({:.2}, {:.2}) seen from above: \
                                     clearance {:.2} m instead of {:.2} m",
                                    to.x, to.y, better.clearance_m, before
                                ),
                            );
                            return;
                        }
                    }
                }
                // Confirmed when the landing disc around the landing point, now seen from
                // straight above, stays clear of obstacles for N frames.
                let good = trustworthy && self.disc_clear(&mask, frame, target, &pose, required);
                if good {
                    self.good_frames += 1;
                } else {
                    self.bad_frames += 1;
                }
                if self.good_frames >= self.cfg.consistent_frames {
                    let surface_z = self.candidate.map_or(0.0, |c| c.point.z);
                    let height_m = self.telemetry.position_m.z - surface_z;
                    self.last_good = Some(Assessment {
                        point: DVec3::new(target.x, target.y, surface_z),
                        height_m,
                        clearance_m: self.candidate.map_or(0.0, |c| c.clearance_m),
                    });
                    self.keep(frame, &mask, "descend");
                    self.decide(
                        now,
                        Some(index),
                        State::Descend { target },
                        format!(
                            "footprint clear from above over {} frames; descending at {} m/s",
                            self.cfg.consistent_frames, self.cfg.descent_speed_mps
                        ),
                    );
                } else if self.bad_frames >= 3 * self.cfg.abort_frames {
                    self.keep(frame, &mask, "reject");
                    let next = (self.search_index + 1) % self.search_points.len().max(1);
                    self.decide(
                        now,
                        Some(index),
                        State::Transit { index: next },
                        "landing point not clear from above; next search point",
                    );
                }
            }
            State::Descend { target } => {
                let near_ground = self.altitude_above_surface() <= self.cfg.blind_height_m
                    || assessment.is_some_and(|a| a.height_m <= self.cfg.blind_height_m);
                if near_ground {
                    self.keep(frame, &mask, "land");
                    self.send_command(
                        commands::set_mode(self.target_system, mode::LAND),
                        MavCmd::MAV_CMD_DO_SET_MODE,
                        now,
                    );
                    self.decide(
                        now,
                        Some(index),
                        State::Land,
                        "below the camera's minimum range: holding the last assessment, LAND",
                    );
                    return;
                }
                let disc_clear = self.disc_clear(&mask, frame, target, &pose, required);
                if disc_clear && trustworthy {
                    self.bad_frames = 0;
                } else {
                    self.bad_frames += 1;
                    if self.bad_frames >= self.cfg.abort_frames {
                        self.keep(frame, &mask, "abort");
                        self.decide(
                            now,
                            Some(index),
                            State::Reposition { target },
                            if trustworthy {
                                "obstacle under the descent: climbing back"
                            } else {
                                "confidence dropped during the descent: climbing back"
                            },
                        );
                    }
                }
            }
            _ => {}
        }
    }

    /// Height above the committed landing surface, from the estimate.
    fn altitude_above_surface(&self) -> f64 {
        match self.last_good {
            Some(g) => self.telemetry.position_m.z - g.point.z,
            None => f64::INFINITY,
        }
    }

    /// Adds an assessment to the streak of consistent ones; returns the mean when the streak
    /// is long enough.
    fn extend_streak(&mut self, a: Option<Assessment>) -> Option<Assessment> {
        let Some(a) = a else {
            self.streak.clear();
            return None;
        };
        if let Some(last) = self.streak.last() {
            if last.point.distance(a.point) > self.cfg.consistency_m {
                self.streak.clear();
            }
        }
        self.streak.push(a);
        if self.streak.len() as u32 >= self.cfg.consistent_frames {
            let n = self.streak.len() as f64;
            let point = self.streak.iter().map(|s| s.point).sum::<DVec3>() / n;
            let height_m = self.streak.iter().map(|s| s.height_m).sum::<f64>() / n;
            let clearance_m = self.streak.iter().map(|s| s.clearance_m).sum::<f64>() / n;
            Some(Assessment {
                point,
                height_m,
                clearance_m,
            })
        } else {
            None
        }
    }

    /// Whether the landing disc (radius `radius_m`) around the world point `target` is free of
    /// obstacle pixels
    /// in this frame's mask (holes and the image outside it do not count against it).
    fn disc_clear(
        &self,
        mask: &[u8],
        frame: &sim::kinect::DepthFrame,
        target: DVec2,
        pose: &CameraPose,
        radius_m: f64,
    ) -> bool {
        let surface_z = self.last_good.or(self.candidate).map_or(0.0, |g| g.point.z);
        let world = DVec3::new(target.x, target.y, surface_z);
        let cam = pose.orientation.inverse() * (world - pose.position_m);
        if cam.z <= 0.05 {
            return true;
        }
        let i = &frame.intrinsics;
        let (u0, v0) = (i.fx * cam.x / cam.z + i.cx, i.fy * cam.y / cam.z + i.cy);
        let r_px = radius_m * i.fx / cam.z;
        let (w, h) = (frame.width as i64, frame.height as i64);
        let (mut inside, mut obstacle) = (0u32, 0u32);
        let step = (r_px / 20.0).max(1.0) as usize;
        let lo_v = ((v0 - r_px).floor() as i64).max(0);
        let hi_v = ((v0 + r_px).ceil() as i64).min(h - 1);
        let lo_u = ((u0 - r_px).floor() as i64).max(0);
        let hi_u = ((u0 + r_px).ceil() as i64).min(w - 1);
        for v in (lo_v..=hi_v).step_by(step) {
            for u in (lo_u..=hi_u).step_by(step) {
                let (du, dv) = (u as f64 - u0, v as f64 - v0);
                if du * du + dv * dv > r_px * r_px {
                    continue;
                }
                inside += 1;
                if mask[(v * w + u) as usize] == detector::mask::OBSTACLE {
                    obstacle += 1;
                }
            }
        }
        // A few percent of stray pixels is noise the size filter would also ignore.
        inside == 0 || f64::from(obstacle) <= 0.03 * f64::from(inside)
    }

    fn keep(&mut self, frame: &sim::kinect::DepthFrame, mask: &[u8], label: &str) {
        if self.key_frames.len() >= MAX_KEY_FRAMES {
            return;
        }
        self.key_frames.push(KeyFrame {
            frame_index: frame.frame_index,
            label: label.to_string(),
            width: frame.width,
            height: frame.height,
            depth_mm: frame.depth_mm.clone(),
            mask: mask.to_vec(),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn search_points_start_at_the_centre_and_stay_inside() {
        let c = DVec2::new(1.0, -2.0);
        let pts = search_points(c, 2.0, 1.0);
        assert_eq!(pts[0], c);
        assert_eq!(
            pts.len(),
            13,
            "the 13 grid points within radius 2 of step 1"
        );
        assert!(pts.iter().all(|p| p.distance(c) <= 2.0 + 1e-9));
        // Nearest first.
        assert!(pts
            .windows(2)
            .all(|w| w[0].distance(c) <= w[1].distance(c) + 1e-12));
    }

    #[test]
    fn a_radius_below_one_step_searches_only_the_centre() {
        assert_eq!(search_points(DVec2::ZERO, 0.5, 1.0).len(), 1);
    }
}
