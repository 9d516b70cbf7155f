//! The landing companion: the onboard computer that lands the vehicle with the detector in
//! the loop, talking to the autopilot only in MAVLink.
//!
//! ```text
//! connect → GUIDED → arm → take off to the search altitude → fly the search points
//!   (every frame in flight over the search area is fused into the terrain map)
//!   → assess  (the map names the same known-ground disc of the landing radius for N frames)
//!   → reposition over its centre (GUIDED position target) → confirm (the disc all known
//!              ground on the map and free of obstacles in the newest frames for N frames;
//!              the map may still move the spot when another is clearly roomier)
//!   → descend while checking map and frames (climb back and confirm again when an obstacle
//!              appears in the disc or confidence drops)
//!   → below the camera's minimum range: hold the last good assessment → LAND → disarmed
//! budget spent → land on the map's clearest disc if there is one, else the scenario's
//!                fallback (RTL, hover, land at home)
//! ```
//!
//! Two parts: [`perception`] (frame → detector → map update; map → candidate disc and checks
//! of the target disc) and [`mission`] (the state machine: telemetry and assessments in,
//! MAVLink commands and decisions out). The companion takes `detector` frames and MAVLink
//! telemetry only, so it can run outside the simulator. Every decision is logged with the
//! index of the frame that caused it, and the depth and detector mask of each decision frame
//! are kept for the artifacts.

pub mod config;
pub mod mission;
pub mod perception;
/// What the companion knows of the vehicle (shared with the mission script).
pub use crate::link::telemetry;

use crate::link::telemetry::VehicleTelemetry;
use config::CompanionConfig;
use detector::map::TerrainMap;
use detector::DepthFrame;
use glam::DVec2;
use mavlink::dialects::ardupilotmega::MavMessage;
use mission::Mission;
pub use mission::{search_points, Decision, State};
use perception::Perception;
pub use perception::{CameraMount, VehiclePose};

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

/// Keep at most this many key frames (a long search would otherwise hoard memory).
const MAX_KEY_FRAMES: usize = 24;
/// In flight between points (transit, reposition) only every this-many-th delivered frame is
/// used: 5 Hz at the Kinect's 30 Hz is still a view every 20 cm at 1 m/s, and the frames a
/// simulator need not render are most of a search's.
const FLIGHT_FRAME_DIVISOR: u64 = 6;
/// Keep this much pose history, seconds (frames arrive tens of milliseconds after their
/// shutter).
const POSE_HISTORY_S: f64 = 1.0;

/// How the vehicle carries the camera and stands on the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleSetup {
    /// The camera's mount.
    pub mount: CameraMount,
    /// Height of the reported position above the vehicle's feet when it stands, m.
    pub ground_below_vehicle_m: f64,
    /// Radius of the disc that must be clear around a landing point, m.
    pub landing_disc_radius_m: f64,
}

/// The companion computer.
pub struct Companion {
    mission: Mission,
    perception: Perception,
    telemetry: VehicleTelemetry,
    key_frames: Vec<KeyFrame>,
    frames_seen: u64,
    /// The index of the last frame the perception classified (its mask is the
    /// perception's).
    classified: Option<u64>,
    /// (time, pose) of recent telemetry, oldest first.
    poses: std::collections::VecDeque<(f64, VehiclePose)>,
    /// The vehicle's track as the companion estimates it, world [x, y] (for the map picture).
    track: Vec<[f64; 2]>,
    decisions_seen: usize,
}

impl std::fmt::Debug for Companion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Companion")
            .field("state", &self.mission.state())
            .field("frames_seen", &self.frames_seen)
            .finish_non_exhaustive()
    }
}

impl Companion {
    /// A companion for the vehicle `target_system` set up as `setup`, searching around
    /// `start_xy` unless the configuration names a centre.
    pub fn new(
        cfg: CompanionConfig,
        setup: VehicleSetup,
        target_system: u8,
        start_xy: [f64; 2],
    ) -> Result<Companion, String> {
        cfg.validate()?;
        let center = DVec2::from_array(cfg.search_center_m.unwrap_or(start_xy));
        let perception = Perception::new(
            &cfg,
            setup.mount,
            center,
            setup.landing_disc_radius_m,
            setup.ground_below_vehicle_m,
        )?;
        Ok(Companion {
            mission: Mission::new(cfg, target_system, center),
            perception,
            telemetry: VehicleTelemetry::default(),
            key_frames: Vec::new(),
            frames_seen: 0,
            classified: None,
            poses: std::collections::VecDeque::new(),
            track: Vec::new(),
            decisions_seen: 0,
        })
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.mission.state()
    }

    /// Every decision so far.
    pub fn decisions(&self) -> &[Decision] {
        self.mission.decisions()
    }

    /// The key frames kept so far.
    pub fn key_frames(&self) -> &[KeyFrame] {
        &self.key_frames
    }

    /// The detector mask (`detector::mask` classes) of frame `frame_index` when it is the
    /// last frame the companion classified, `None` when it was not classified (the companion
    /// ignored it, or it is not the last one): what the companion saw in each frame it read,
    /// for a replay.
    pub fn frame_mask(&self, frame_index: u64) -> Option<&[u8]> {
        (self.classified == Some(frame_index)).then(|| self.perception.mask())
    }

    /// The terrain map.
    pub fn map(&self) -> &TerrainMap {
        self.perception.map()
    }

    /// The vehicle's track as estimated from telemetry, world [x, y] m, one point per frame.
    pub fn track(&self) -> &[[f64; 2]] {
        &self.track
    }

    /// The map's summary, the landing disc radius and the map's clearest disc in the search
    /// area now.
    pub fn map_report(&mut self) -> (crate::report::MapReport, Option<detector::map::Disc>) {
        let disc = self.perception.best_disc();
        (
            crate::report::MapReport {
                summary: self.perception.map().summary(),
                landing_disc_radius_m: self.perception.disc_radius_m(),
                best_disc: disc,
            },
            disc,
        )
    }

    /// Whether the companion has taken its fallback (no landing point within the budget).
    pub fn used_fallback(&self) -> bool {
        self.mission.used_fallback()
    }

    /// The landing disc radius, m.
    pub fn landing_disc_radius_m(&self) -> f64 {
        self.perception.disc_radius_m()
    }

    /// The landing point the companion committed to, if any (world metres).
    pub fn chosen_landing_point(&self) -> Option<[f64; 3]> {
        self.mission.committed().map(|p| p.to_array())
    }

    /// Takes the messages to send to the vehicle.
    pub fn take_outbox(&mut self) -> Vec<MavMessage> {
        self.mission.take_outbox()
    }

    /// Feeds one message received from the vehicle.
    pub fn on_message(&mut self, msg: &MavMessage, now: f64) {
        self.telemetry.update(msg);
        if matches!(
            msg,
            MavMessage::LOCAL_POSITION_NED(_) | MavMessage::ATTITUDE(_)
        ) && self.telemetry.position_seen
            && self.telemetry.attitude_seen
        {
            self.poses.push_back((
                now,
                VehiclePose {
                    position_m: self.telemetry.position_m,
                    attitude: self.telemetry.attitude,
                },
            ));
            while self
                .poses
                .front()
                .is_some_and(|(t, _)| now - t > POSE_HISTORY_S)
            {
                self.poses.pop_front();
            }
        }
        let had_home = self.mission.home().is_some();
        self.mission.on_message(msg, &self.telemetry, now);
        if let (false, Some(home)) = (had_home, self.mission.home()) {
            self.perception.set_home(home);
        }
    }

    /// Advances the mission at simulated time `now` (call every control tick).
    pub fn update(&mut self, now: f64) {
        self.mission.update(&self.telemetry, now);
    }

    /// Whether the companion will use the next delivered frame: in assess, confirm and descend
    /// every frame, in flight between points one in [`FLIGHT_FRAME_DIVISOR`] (fused into the
    /// map), otherwise none. A simulator need not render the others.
    pub fn wants_frames(&self) -> bool {
        let state = self.mission.state();
        match state {
            State::Transit { .. } | State::Reposition { .. } => {
                self.frames_seen.is_multiple_of(FLIGHT_FRAME_DIVISOR)
            }
            _ => state.wants_frames(),
        }
    }

    /// Counts a delivered frame the companion did not look at (see [`Companion::wants_frames`]).
    pub fn on_frame_ignored(&mut self) {
        self.frames_seen += 1;
    }

    /// The estimated pose at `time_s`: the latest telemetry at or before it (the oldest kept
    /// when the frame is older still).
    fn pose_at(&self, time_s: f64) -> VehiclePose {
        self.poses
            .iter()
            .rev()
            .find(|(t, _)| *t <= time_s)
            .or(self.poses.front())
            .map_or(
                VehiclePose {
                    position_m: self.telemetry.position_m,
                    attitude: self.telemetry.attitude,
                },
                |(_, p)| *p,
            )
    }

    /// Judges one delivered depth frame, index `frame_index`, whose shutter opened at
    /// `capture_time_s`.
    pub fn on_frame(
        &mut self,
        frame: &DepthFrame<'_>,
        frame_index: u64,
        capture_time_s: f64,
        now: f64,
    ) {
        let wanted = self.wants_frames();
        self.frames_seen += 1;
        if !wanted {
            return;
        }
        let pose = self.pose_at(capture_time_s);
        let assessment =
            self.perception
                .assess(frame, frame_index, &pose, self.mission.state().target());
        self.classified = Some(frame_index);
        self.track.push([pose.position_m.x, pose.position_m.y]);
        self.mission.on_assessment(&assessment, now);
        let labels: Vec<&'static str> = self.mission.decisions()[self.decisions_seen..]
            .iter()
            .filter_map(|d| d.label)
            .collect();
        self.decisions_seen = self.mission.decisions().len();
        for label in labels {
            self.keep(frame, frame_index, label);
        }
    }

    fn keep(&mut self, frame: &DepthFrame<'_>, frame_index: u64, label: &str) {
        if self.key_frames.len() >= MAX_KEY_FRAMES {
            return;
        }
        self.key_frames.push(KeyFrame {
            frame_index,
            label: label.to_string(),
            width: frame.width() as u32,
            height: frame.height() as u32,
            depth_mm: frame.data().to_vec(),
            mask: self.perception.mask().to_vec(),
        });
    }
}

impl crate::link::Client for Companion {
    fn on_message(&mut self, msg: &MavMessage, now_s: f64) {
        Companion::on_message(self, msg, now_s);
    }

    fn update(&mut self, now_s: f64) {
        Companion::update(self, now_s);
    }

    fn take_outbox(&mut self) -> Vec<MavMessage> {
        Companion::take_outbox(self)
    }
}
