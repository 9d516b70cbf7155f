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
pub mod vehicle;

use crate::companion::{CameraMount, Companion, KeyFrame, VehicleSetup};
use crate::format::schema::Outcome;
use crate::format::Scenario;
use crate::link::tlog::{sim_time_to_tlog_us, TlogWriter};
use crate::link::COMPANION_COMPONENT_ID;
use crate::link::{
    Client, LinkError, Sender, GCS_COMPONENT_ID, GCS_SYSTEM_ID, VEHICLE_COMPONENT_ID,
    VEHICLE_SYSTEM_ID,
};
use crate::report::mcap::{McapError, McapRecorder};
use crate::report::outcome::{describe_crash, flight_touchdown, Judgement};
use crate::report::view::FrameView;
use crate::report::{Event, RunResult};
use autopilot_shim::endpoint::VehicleEndpoint;
use autopilot_shim::Autopilot;
use mavlink::dialects::ardupilotmega::MavMessage;
use mission::{MissionScript, MissionState};
use sim::kinect::{Kinect, RendererChoice};
use sim::plant::Plant;
use std::path::PathBuf;
use trajectory::{TrajectorySample, SAMPLE_HZ, STEPS_PER_SAMPLE};

pub use vehicle::{VehicleSim, World, CONTROL_HZ, PHYSICS_HZ};

/// Options of one run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Overrides the scenario's seed.
    pub seed: Option<u64>,
    /// Write the MAVLink stream to this `.tlog`.
    pub tlog: Option<PathBuf>,
    /// Which depth renderer the camera uses.
    pub renderer: RendererChoice,
    /// Write a replay for Foxglove to this `.mcap` ([`crate::report::mcap`]).
    pub mcap: Option<PathBuf>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            seed: None,
            tlog: None,
            renderer: RendererChoice::Auto,
            mcap: None,
        }
    }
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
    /// The depth camera or the companion could not be set up.
    #[error("companion: {0}")]
    Companion(String),
    /// The telemetry log could not be written.
    #[error("telemetry log {path}: {source}")]
    Tlog {
        /// The log file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The replay could not be written.
    #[error("replay {0}")]
    Mcap(#[from] McapError),
    /// The `[[world.random]]` tables could not be drawn for this seed.
    #[error("{0}")]
    World(Box<crate::format::ScenarioError>),
}

/// What a finished run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The result (what `result.json` holds).
    pub result: RunResult,
    /// The sampled trajectory.
    pub samples: Vec<TrajectorySample>,
    /// The companion's decision frames (empty without a companion).
    pub key_frames: Vec<KeyFrame>,
    /// The companion's terrain map for `map.png` (none without a companion).
    pub map: Option<crate::report::map::MapPicture>,
    /// Where the camera looked for each of `key_frames`, by frame index.
    pub key_views: Vec<FrameView>,
}

/// The landing companion with its camera and its end of the link.
struct CompanionClient {
    companion: Companion,
    camera: Kinect,
    sender: Sender,
    /// Render every delivered frame, even those the companion ignores (see
    /// [`Runner::render_every_frame`]).
    render_all: bool,
}

/// The clients of the vehicle inside a run: the mission script, the optional companion and
/// the in-process link between them and the vehicle's MAVLink endpoint.
struct Clients {
    mission: MissionScript,
    companion: Option<CompanionClient>,
    endpoint: VehicleEndpoint,
    gcs: Sender,
    vehicle: Sender,
    tlog: Option<TlogWriter>,
    mcap: Option<McapRecorder>,
    /// The camera of every decision frame, in order.
    key_views: Vec<FrameView>,
    events: Vec<Event>,
}

/// A run in progress.
pub struct Runner {
    name: String,
    seed: u64,
    expect: crate::format::Expect,
    sim: VehicleSim,
    clients: Clients,
    samples: Vec<TrajectorySample>,
    time_limit_ticks: u64,
    /// Set when the run has ended, with the reason.
    ended: Option<(Outcome, String)>,
    /// What the world's tables placed (`None` without tables).
    placed: Option<crate::procedural::random::Placed>,
    /// The ground-truth oracle, for `[expect] outcome = "oracle"`.
    oracle: Option<crate::procedural::OracleSetup>,
}

impl std::fmt::Debug for Runner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Runner")
            .field("scenario", &self.name)
            .field("seed", &self.seed)
            .field("tick", &self.sim.plant().tick())
            .finish_non_exhaustive()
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

impl Clients {
    fn event(&mut self, time_s: f64, text: String) {
        self.events.push(Event { time_s, text });
    }

    /// One control tick of the clients: advance the mission script on what the vehicle
    /// reported, carry its messages to the autopilot and everything the autopilot says back;
    /// the same for the companion after it has seen its frame.
    fn control_tick(&mut self, autopilot: &mut Autopilot, now: f64) -> Result<(), RunError> {
        self.mission.update(now);
        let stamp = sim_time_to_tlog_us(now);
        let time_us = (now * 1e6).round() as u64;
        for msg in self.mission.take_outbox() {
            let (header, decoded) = self.gcs.transfer(&msg, stamp, self.tlog.as_mut())?;
            for reply in self.endpoint.handle(autopilot, &header, &decoded) {
                self.deliver(&reply, stamp, now)?;
            }
        }
        if let Some(c) = self.companion.as_mut() {
            // Frames the companion would ignore are taken off the queue unrendered.
            if !c.render_all && !c.companion.wants_frames() {
                if c.camera.skip_due(now) {
                    c.companion.on_frame_ignored();
                }
            } else if let Some(frame) = c.camera.poll(now) {
                hand_over_frame(
                    &mut c.companion,
                    frame,
                    now,
                    &mut self.key_views,
                    self.mcap.as_mut(),
                )?;
            }
            Client::update(&mut c.companion, now);
        }
        let companion_out = self
            .companion
            .as_mut()
            .map(|c| Client::take_outbox(&mut c.companion))
            .unwrap_or_default();
        for msg in companion_out {
            let Some(c) = self.companion.as_mut() else {
                break;
            };
            let (header, decoded) = c.sender.transfer(&msg, stamp, self.tlog.as_mut())?;
            for reply in self.endpoint.handle(autopilot, &header, &decoded) {
                self.deliver(&reply, stamp, now)?;
            }
        }
        for msg in self.endpoint.tick(autopilot, time_us) {
            self.deliver(&msg, stamp, now)?;
        }
        for (t, text) in self.mission.take_log() {
            self.event(t, text);
        }
        Ok(())
    }

    fn deliver(&mut self, msg: &MavMessage, stamp: u64, now: f64) -> Result<(), RunError> {
        let (_, decoded) = self.vehicle.transfer(msg, stamp, self.tlog.as_mut())?;
        if let MavMessage::STATUSTEXT(st) = &decoded {
            let text = String::from_utf8_lossy(st.text.as_ref())
                .trim_end_matches('\0')
                .to_string();
            self.event(now, format!("autopilot: {text}"));
        }
        self.mission.on_message(&decoded, now);
        if let Some(c) = self.companion.as_mut() {
            Client::on_message(&mut c.companion, &decoded, now);
        }
        Ok(())
    }
}

impl Runner {
    /// Builds the world, the vehicle and the clients of `scenario`.
    pub fn new(scenario: &Scenario, options: &RunOptions) -> Result<Runner, RunError> {
        let seed = options.seed.unwrap_or(scenario.file.seed);
        let scenario = &scenario
            .resolved(seed)
            .map_err(|e| RunError::World(Box::new(e)))?;
        let file = &scenario.file;
        let mut sim = VehicleSim::new(scenario, seed)?;
        // The scripted flight and the companion fly as a pilot who keeps the sticks centred
        // (a LOITER hover holds its altitude); `serve` keeps the SITL receiver's throttle low.
        sim.centre_sticks();
        let tlog = match &options.tlog {
            Some(path) => Some(TlogWriter::create(path).map_err(|source| RunError::Tlog {
                path: path.clone(),
                source,
            })?),
            None => None,
        };
        let mcap = match &options.mcap {
            Some(path) => Some(McapRecorder::create(path, &file.world.scene())?),
            None => None,
        };
        let time_limit_ticks = (file.expect.time_limit_s * f64::from(PHYSICS_HZ)).ceil() as u64;
        let companion = match (&file.companion, &file.sensors.depth_camera) {
            (Some(cfg), Some(camera_cfg)) => {
                let camera = Kinect::new(&file.world.scene(), camera_cfg, options.renderer, seed)
                    .map_err(|e| RunError::Companion(format!("depth camera: {e}")))?;
                let start = file.vehicle.start_position_m;
                let setup = companion_setup(cfg, camera_cfg, &file.vehicle.airframe);
                let companion =
                    Companion::new(cfg.clone(), setup, VEHICLE_SYSTEM_ID, [start[0], start[1]])
                        .map_err(RunError::Companion)?;
                Some(CompanionClient {
                    companion,
                    camera,
                    sender: Sender::new(crate::link::COMPANION_SYSTEM_ID, COMPANION_COMPONENT_ID),
                    render_all: false,
                })
            }
            _ => None,
        };
        let origin = scenario.origin();
        if !scenario.mission_items.is_empty() {
            sim.load_mission(scenario.mission_items.clone())?;
        }
        Ok(Runner {
            name: scenario.name.clone(),
            seed,
            expect: file.expect.clone(),
            sim,
            clients: Clients {
                mission: MissionScript::new(scenario.mission_steps(), VEHICLE_SYSTEM_ID),
                companion,
                endpoint: VehicleEndpoint::new(origin),
                gcs: Sender::new(GCS_SYSTEM_ID, GCS_COMPONENT_ID),
                vehicle: Sender::new(VEHICLE_SYSTEM_ID, VEHICLE_COMPONENT_ID),
                tlog,
                mcap,
                key_views: Vec::new(),
                events: Vec::new(),
            },
            samples: Vec::with_capacity(
                (file.expect.time_limit_s * f64::from(SAMPLE_HZ)).min(1e6) as usize + 1,
            ),
            time_limit_ticks,
            ended: None,
            placed: scenario.placed.clone(),
            oracle: (file.expect.outcome == Some(Outcome::Oracle))
                .then(|| crate::procedural::OracleSetup::of(file))
                .flatten(),
        })
    }

    /// The plant (truth, scene, touchdowns).
    pub fn plant(&self) -> &Plant {
        self.sim.plant()
    }

    /// The autopilot.
    pub fn autopilot(&self) -> &Autopilot {
        self.sim.autopilot()
    }

    /// Simulated time, seconds.
    pub fn time_s(&self) -> f64 {
        self.sim.time_s()
    }

    /// By default the camera renders only the frames the companion reads (it ignores them
    /// outside assess/confirm/descend); with `true` every delivered frame is rendered, as a
    /// companion that looks at all of them would need. The flight is the same either way.
    pub fn render_every_frame(&mut self, all: bool) {
        if let Some(c) = self.clients.companion.as_mut() {
            c.render_all = all;
        }
    }

    /// The radius of the disc the companion requires clear around its landing point, metres
    /// (`None` without a companion): derived from the scenario's airframe by
    /// [`crate::companion::config::CompanionConfig::landing_disc_radius_m`].
    pub fn landing_disc_radius_m(&self) -> Option<f64> {
        self.clients
            .companion
            .as_ref()
            .map(|c| c.companion.landing_disc_radius_m())
    }

    /// How the run ended, once it has.
    pub fn ended(&self) -> Option<&(Outcome, String)> {
        self.ended.as_ref()
    }

    fn record(&mut self) -> Result<(), RunError> {
        let sample = self.sim.sample();
        if let Some(rec) = self.clients.mcap.as_mut() {
            let truth = self.sim.plant().truth();
            rec.pose(
                sample.time_s,
                glam::DVec3::from_array(sample.position_m),
                truth.attitude,
            )?;
        }
        self.samples.push(sample);
        Ok(())
    }

    /// Advances one physics step (and the control loop and recorder when due). Does nothing
    /// once the run has ended.
    pub fn step(&mut self) -> Result<(), RunError> {
        if self.ended.is_some() {
            return Ok(());
        }
        if self.sim.plant().tick().is_multiple_of(STEPS_PER_SAMPLE) {
            self.record()?;
        }
        if let Some(c) = self.clients.companion.as_mut() {
            let tick = self.sim.plant().tick();
            if tick.is_multiple_of(camera_period_ticks(&c.camera)) {
                let truth = self.sim.plant().truth();
                c.camera
                    .capture(truth.position_m, truth.attitude, self.sim.time_s());
            }
        }
        let clients = &mut self.clients;
        self.sim
            .step(|autopilot, now| clients.control_tick(autopilot, now))?;
        self.ended = self.end_condition();
        Ok(())
    }

    fn end_condition(&self) -> Option<(Outcome, String)> {
        let plant = self.sim.plant();
        if let Some(crash) = plant.crash() {
            return Some((Outcome::Crashed, describe_crash(crash, plant.scene())));
        }
        if let Some(c) = &self.clients.companion {
            use crate::companion::State;
            match c.companion.state() {
                State::Done => {
                    let landed = self.flight_touchdown().is_some();
                    return Some(if landed {
                        (
                            Outcome::Landed,
                            "the companion landed the vehicle".to_string(),
                        )
                    } else {
                        (Outcome::Completed, "the companion finished".to_string())
                    });
                }
                State::Failed => {
                    let why = c
                        .companion
                        .decisions()
                        .last()
                        .map_or("companion failed".to_string(), |d| d.reason.clone());
                    return Some((Outcome::Aborted, why));
                }
                _ => {}
            }
        } else {
            match self.clients.mission.state() {
                MissionState::Failed { reason } => {
                    return Some((Outcome::Aborted, reason.clone()));
                }
                MissionState::Done => {
                    let landed = !self.sim.autopilot().armed() && self.flight_touchdown().is_some();
                    return Some(if landed {
                        (Outcome::Landed, "landed and disarmed".to_string())
                    } else {
                        (Outcome::Completed, "mission complete".to_string())
                    });
                }
                MissionState::Running { .. } => {}
            }
        }
        if plant.tick() >= self.time_limit_ticks {
            return Some((Outcome::Timeout, "time limit reached".to_string()));
        }
        None
    }

    fn flight_touchdown(&self) -> Option<&sim::plant::Touchdown> {
        flight_touchdown(self.sim.plant(), &self.samples)
    }

    /// Runs until the end condition, then evaluates the checks.
    pub fn run_to_end(mut self) -> Result<RunOutput, RunError> {
        let wall = std::time::Instant::now();
        while self.ended.is_none() {
            self.step()?;
        }
        // One last sample at the final state.
        self.record()?;
        let wall_time_s = wall.elapsed().as_secs_f64();
        self.finish(wall_time_s)
    }

    fn finish(mut self, wall_time_s: f64) -> Result<RunOutput, RunError> {
        let (outcome, detail) = self
            .ended
            .clone()
            .unwrap_or((Outcome::Timeout, "stopped".to_string()));
        let judged = Judgement::of(self.sim.plant(), &self.samples);
        let sim_time_s = self.sim.time_s();
        let key_frames = match self.clients.companion.as_ref() {
            Some(c) => {
                for d in c.companion.decisions() {
                    let frame = d
                        .frame_index
                        .map_or(String::new(), |i| format!(" [frame {i}]"));
                    self.clients.events.push(Event {
                        time_s: d.time_s,
                        text: format!("companion → {}: {}{frame}", d.state, d.reason),
                    });
                }
                c.companion.key_frames().to_vec()
            }
            None => Vec::new(),
        };
        self.clients
            .events
            .sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        let event_texts: Vec<String> = self.clients.events.iter().map(|e| e.text.clone()).collect();
        let used_fallback = self
            .clients
            .companion
            .as_ref()
            .map(|c| c.companion.used_fallback());
        let oracle = self.oracle.as_ref().map(|o| {
            o.judge(&crate::procedural::Happened {
                crashed: judged.crash.is_some(),
                used_fallback: used_fallback == Some(true),
                touchdown: judged.touchdown.as_ref().map(|t| {
                    let clear = match (self.expect.min_obstacle_clearance_m, t.clearance_m) {
                        (Some(limit), Some(c)) => c >= limit,
                        _ => true,
                    };
                    ([t.position_m[0], t.position_m[1]], t.on_terrain && clear)
                }),
            })
        });
        let checks = checks::evaluate(
            &self.expect,
            &checks::Observed {
                outcome,
                sim_time_s,
                crashed: judged.crash.is_some(),
                touchdown: judged.touchdown.as_ref(),
                disarm_delay_s: judged.disarm_delay_s,
                samples: &self.samples,
                hover_windows: self.clients.mission.hover_windows(),
                events: &event_texts,
                used_fallback,
                oracle: oracle.as_ref(),
            },
        );
        if let Some(log) = self.clients.tlog.take() {
            let path = log.path().to_path_buf();
            log.finish()
                .map_err(|source| RunError::Tlog { path, source })?;
        }
        let passed = checks.iter().all(|c| c.passed);
        let landing_point_m = self
            .clients
            .companion
            .as_ref()
            .and_then(|c| c.companion.chosen_landing_point());
        let (map_report, map) = match self.clients.companion.as_mut() {
            Some(c) => {
                let (report, picture) = companion_map(&mut c.companion, judged.touchdown.as_ref());
                (Some(report), Some(picture))
            }
            None => (None, None),
        };
        let events = std::mem::take(&mut self.clients.events);
        let result = RunResult {
            map: map_report,
            passed,
            checks,
            landing_point_m,
            landing_disc_radius_m: self
                .clients
                .companion
                .as_ref()
                .map(|c| c.companion.landing_disc_radius_m()),
            mavlink_packets: self.clients.gcs.packets_sent() + self.clients.vehicle.packets_sent(),
            world: self.placed.take(),
            oracle,
            ..judged.result(
                self.name.clone(),
                self.seed,
                (outcome, detail),
                sim_time_s,
                wall_time_s,
                &self.samples,
                events,
            )
        };
        if let Some(rec) = self.clients.mcap.take() {
            rec.finish(&result, &self.samples)?;
        }
        Ok(RunOutput {
            result,
            samples: self.samples,
            key_frames,
            map,
            key_views: std::mem::take(&mut self.clients.key_views),
        })
    }
}

/// Loads nothing, runs `scenario` to the end with `options`.
pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<RunOutput, RunError> {
    Runner::new(scenario, options)?.run_to_end()
}

/// What the companion is told about the vehicle it flies: the camera mount, the height of
/// its centre above its feet and the landing disc derived from its airframe
/// ([`crate::companion::config::CompanionConfig::landing_disc_radius_m`]) — all from the
/// scenario's configuration, so a companion outside the simulator derives the same.
pub fn companion_setup(
    cfg: &crate::companion::config::CompanionConfig,
    camera_cfg: &sim::kinect::KinectConfig,
    airframe: &sim::plant::AirframeParams,
) -> VehicleSetup {
    VehicleSetup {
        mount: CameraMount {
            position_m: glam::DVec3::from_array(camera_cfg.mount.position_m),
            body_from_optical: camera_cfg.mount.body_from_optical(),
        },
        ground_below_vehicle_m: sim::plant::airframe::Layout::new(airframe)
            .com_height_above_feet_m(),
        landing_disc_radius_m: cfg.landing_disc_radius_m(airframe),
    }
}

/// The companion's terrain map at the end of a run: its summary for `result.json` and its
/// picture for `map.png`, with the landing disc the companion chose (else the map's clearest
/// disc), the companion's track and the touchdown.
pub(crate) fn companion_map(
    companion: &mut Companion,
    touchdown: Option<&crate::report::TouchdownReport>,
) -> (crate::report::MapReport, crate::report::map::MapPicture) {
    let (report, disc) = companion.map_report();
    let radius = report.landing_disc_radius_m;
    let chosen = companion
        .chosen_landing_point()
        .map(|p| ([p[0], p[1]], radius));
    let picture = crate::report::map::MapPicture::from_map(
        companion.map(),
        chosen.or(disc.map(|d| (d.center_m, radius))),
        companion.track(),
        touchdown.map(|t| [t.position_m[0], t.position_m[1]]),
    );
    (report, picture)
}

/// Hands a rendered frame delivered at `now` to the companion ([`feed_frame`]) and keeps
/// what came of it: where the camera looked for each decision the frame caused (in
/// `key_views`, for the decision frames' artifacts) and, with a replay, the frame with the
/// companion's classification of it. The runner and the firmware sessions hand every frame
/// over through here.
pub(crate) fn hand_over_frame(
    companion: &mut Companion,
    frame: &sim::kinect::DepthFrame,
    now: f64,
    key_views: &mut Vec<FrameView>,
    mcap: Option<&mut McapRecorder>,
) -> Result<(), McapError> {
    let kept = companion.key_frames().len();
    feed_frame(companion, frame, now);
    let decided = companion.key_frames().len().saturating_sub(kept);
    key_views.extend(std::iter::repeat_n(FrameView::of(frame), decided));
    match mcap {
        Some(rec) => rec.depth_frame(frame, companion.frame_mask(frame.frame_index), now),
        None => Ok(()),
    }
}

/// Physics ticks between two shutters of `camera` (the shutter opens at every multiple).
pub(crate) fn camera_period_ticks(camera: &Kinect) -> u64 {
    (camera.period_s() * f64::from(PHYSICS_HZ)).round().max(1.0) as u64
}

/// Hands a delivered Kinect frame to the companion as the detector's frame (a frame the
/// detector cannot take is counted as ignored).
pub(crate) fn feed_frame(companion: &mut Companion, frame: &sim::kinect::DepthFrame, now: f64) {
    let k = &frame.intrinsics;
    feed_depth(
        companion,
        &frame.depth_mm,
        [frame.width, frame.height],
        [k.fx, k.fy, k.cx, k.cy],
        (frame.frame_index, frame.capture_time_s),
        now,
    );
}

/// Hands a depth image (`depth_mm`, `size` = [width, height] pixels, intrinsics
/// [fx, fy, cx, cy] pixels) captured as frame `index` at `capture_time_s` to the companion
/// as the detector's frame; an image the detector cannot take is counted as ignored.
pub fn feed_depth(
    companion: &mut Companion,
    depth_mm: &[u16],
    size: [u32; 2],
    intrinsics: [f64; 4],
    (index, capture_time_s): (u64, f64),
    now: f64,
) {
    let [fx, fy, cx, cy] = intrinsics;
    let intrinsics = detector::Intrinsics { fx, fy, cx, cy };
    match detector::DepthFrame::new(depth_mm, size[0] as usize, size[1] as usize, intrinsics) {
        Ok(view) => companion.on_frame(&view, index, capture_time_s, now),
        Err(_) => companion.on_frame_ignored(),
    }
}
