//! The world a firmware backend steps: [`crate::runner::World`] (the scenario's plant and
//! flight sensors, the same ones `autopilot_shim` flies) with the trajectory recorder, the
//! end conditions, the warnings and the judge of a run.
//!
//! A backend turns each lockstep packet into motor commands and calls [`FirmwareWorld::advance`];
//! the world records the trajectory at 50 Hz as a run does, and [`FirmwareWorld::finish`]
//! evaluates the scenario's `[expect]` checks on it exactly as `landsim run` does.

use crate::format::schema::Outcome;
use crate::format::{Expect, Scenario};
use crate::report::outcome::{describe_crash, flight_touchdown, Judgement};
use crate::report::{Event, FirmwareStats, RunResult};
use crate::runner::trajectory::{TrajectorySample, STEPS_PER_SAMPLE};
use crate::runner::{checks, RunError, RunOutput, World, PHYSICS_HZ};
use autopilot_shim::mavlink::streams::GeoOrigin;
use glam::DVec3;
use sim::plant::Plant;
use sim::sensors::SensorSample;

/// Seconds disarmed on the ground after a flight before the run counts as landed.
pub const LANDED_DISARMED_S: f64 = 2.0;

/// Warnings of one kind written as events before the rest are only counted.
const EVENTS_PER_KIND: u32 = 5;

/// The kinds of counted warning.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Warning {
    /// A packet that is not what the protocol sends (size, magic, not MAVLink).
    Ignored,
    /// A motor command outside its range or not finite.
    OutOfRange,
    /// A gap in the frame count.
    Gap,
    /// A repeated frame count.
    Repeat,
    /// The frame count went backwards.
    Reset,
}

impl Warning {
    fn index(self) -> usize {
        self as usize
    }
}

/// The world, its recorder and its judge, for one firmware session.
pub struct FirmwareWorld {
    world: World,
    name: String,
    seed: u64,
    expect: Expect,
    origin: GeoOrigin,
    samples: Vec<TrajectorySample>,
    events: Vec<Event>,
    warned: [u32; 5],
    armed: bool,
    disarmed_on_ground_since: Option<f64>,
    time_limit_ticks: u64,
    duration_ticks: Option<u64>,
    last: SensorSample,
    rangefinder_range_m: (f64, f64),
    companion: Option<super::companion::CompanionLink>,
    /// What crossed the interface.
    pub stats: FirmwareStats,
}

impl std::fmt::Debug for FirmwareWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FirmwareWorld")
            .field("scenario", &self.name)
            .field("tick", &self.world.plant().tick())
            .finish_non_exhaustive()
    }
}

impl FirmwareWorld {
    /// The world of `scenario` (noise from `seed`), placed at `origin` on the earth; it
    /// stops after `duration_s` simulated seconds when given, and at the scenario's
    /// `expect.time_limit_s` in any case.
    pub fn new(
        scenario: &Scenario,
        seed: u64,
        origin: GeoOrigin,
        duration_s: Option<f64>,
    ) -> Result<FirmwareWorld, RunError> {
        let mut world = World::new(scenario, seed)?;
        let last = world.sample_sensors();
        let expect = scenario.file.expect.clone();
        let rf = scenario.file.sensors.flight_config().rangefinder;
        let hz = f64::from(PHYSICS_HZ);
        Ok(FirmwareWorld {
            world,
            name: scenario.name.clone(),
            seed,
            time_limit_ticks: (expect.time_limit_s * hz).ceil() as u64,
            duration_ticks: duration_s.map(|d| (d.max(0.0) * hz).ceil() as u64),
            expect,
            origin,
            samples: Vec::new(),
            events: Vec::new(),
            warned: [0; 5],
            armed: false,
            disarmed_on_ground_since: None,
            last,
            rangefinder_range_m: (rf.min_m, rf.max_m),
            companion: None,
            stats: FirmwareStats::default(),
        })
    }

    /// Flies the scenario's companion through `link` (see [`super::companion`]).
    pub fn attach_companion(&mut self, link: super::companion::CompanionLink) {
        self.companion = Some(link);
    }

    /// The plant (truth).
    pub fn plant(&self) -> &Plant {
        self.world.plant()
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.world.plant().time_s()
    }

    /// Where the world origin is on the earth.
    pub fn origin(&self) -> GeoOrigin {
        self.origin
    }

    /// The rangefinder's shortest and longest reading, m.
    pub fn rangefinder_range_m(&self) -> (f64, f64) {
        self.rangefinder_range_m
    }

    /// The sensor sample taken after the last step (the scenario's noise).
    pub fn sensors(&self) -> &SensorSample {
        &self.last
    }

    /// Steps the plant `steps` physics steps holding `motors` (0..1, motors 1..4 in
    /// ArduCopter's quad-X order), recording the trajectory, then samples the sensors.
    /// `armed` is what the firmware reports (recorded in the trajectory, and used to tell a
    /// landing from a pause).
    pub fn advance(&mut self, motors: [f64; 4], armed: bool, steps: u32) -> &SensorSample {
        if armed != self.armed {
            let text = if armed { "armed" } else { "disarmed" };
            self.event(format!("firmware: motors {text}"));
            self.armed = armed;
        }
        for _ in 0..steps {
            if self.world.plant().tick().is_multiple_of(STEPS_PER_SAMPLE) {
                self.record();
            }
            if let Some(c) = self.companion.as_mut() {
                c.before_step(self.world.plant());
            }
            self.world.step(motors);
        }
        self.last = self.world.sample_sensors();
        let now = self.world.plant().time_s();
        if let Some(c) = self.companion.as_mut() {
            c.after_frame(now);
        }
        self.stats.frames_stepped += 1;
        let now = self.time_s();
        let on_ground = self.world.plant().truth().on_ground;
        if !armed && on_ground {
            self.disarmed_on_ground_since.get_or_insert(now);
        } else {
            self.disarmed_on_ground_since = None;
        }
        &self.last
    }

    fn record(&mut self) {
        let sample = self.world.trajectory_sample(0, self.armed, [f64::NAN; 3]);
        self.samples.push(sample);
    }

    /// Adds an event at the present time.
    pub fn event(&mut self, text: String) {
        let time_s = self.time_s();
        self.events.push(Event { time_s, text });
    }

    /// Counts a warning of `kind` and writes it as an event (the first few of each kind;
    /// after that they are only counted), also on stderr.
    pub fn warn(&mut self, kind: Warning, text: String) {
        match kind {
            Warning::Ignored => self.stats.ignored_packets += 1,
            Warning::OutOfRange => self.stats.out_of_range_commands += 1,
            Warning::Gap | Warning::Repeat | Warning::Reset => {}
        }
        let n = &mut self.warned[kind.index()];
        *n += 1;
        if *n <= EVENTS_PER_KIND {
            let more = if *n == EVENTS_PER_KIND {
                " (further ones are only counted)"
            } else {
                ""
            };
            eprintln!("warning: t={:.3} s: {text}{more}", self.time_s());
            self.event(format!("{text}{more}"));
        }
    }

    /// The reason to end the run, if there is one: a crash, the scenario's time limit, the
    /// session's duration, or a landing (touchdown after flight, then disarmed on the
    /// ground for [`LANDED_DISARMED_S`]).
    pub fn end_condition(&self) -> Option<(Outcome, String)> {
        let plant = self.world.plant();
        if let Some(crash) = plant.crash() {
            return Some((Outcome::Crashed, describe_crash(crash, plant.scene())));
        }
        if let Some(c) = &self.companion {
            let touched = flight_touchdown(plant, &self.samples).is_some();
            if let Some(end) = c.end_condition(touched) {
                return Some(end);
            }
        }
        if let Some(since) = self.disarmed_on_ground_since {
            if self.time_s() - since >= LANDED_DISARMED_S
                && flight_touchdown(plant, &self.samples).is_some()
            {
                return Some((Outcome::Landed, "landed and disarmed".to_string()));
            }
        }
        if self.duration_ticks.is_some_and(|l| plant.tick() >= l) {
            return Some((Outcome::Completed, "duration reached".to_string()));
        }
        if plant.tick() >= self.time_limit_ticks {
            return Some((Outcome::Timeout, "time limit reached".to_string()));
        }
        None
    }

    /// Judges the run (the scenario's `[expect]` checks on the recorded flight) and hands
    /// back what a run of the shim does (result, trajectory, the companion's decision frames
    /// and map), for the same artifacts ([`crate::suite::write_artifacts`]); `autopilot`
    /// names the firmware interface.
    pub fn finish(
        mut self,
        outcome: Outcome,
        detail: String,
        wall_time_s: f64,
        autopilot: &str,
    ) -> RunOutput {
        self.record();
        let judged = Judgement::of(self.world.plant(), &self.samples);
        let sim_time_s = self.time_s();
        let used_fallback = self.companion.as_ref().map(|c| c.companion.used_fallback());
        let landing_disc_radius_m = self
            .companion
            .as_ref()
            .map(|c| c.companion.landing_disc_radius_m());
        let (map, map_picture) = match self.companion.as_mut() {
            Some(c) => {
                let (report, picture) =
                    crate::runner::companion_map(&mut c.companion, judged.touchdown.as_ref());
                (Some(report), Some(picture))
            }
            None => (None, None),
        };
        let mut landing_point_m = None;
        let (mut key_frames, mut key_views) = (Vec::new(), Vec::new());
        if let Some(c) = self.companion.take() {
            let end = c.finish();
            self.events.extend(end.events);
            landing_point_m = end.landing_point_m;
            key_frames = end.key_frames;
            key_views = end.key_views;
        }
        self.events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        let texts: Vec<String> = self.events.iter().map(|e| e.text.clone()).collect();
        let checks = checks::evaluate(
            &self.expect,
            &checks::Observed {
                outcome,
                sim_time_s,
                crashed: judged.crash.is_some(),
                touchdown: judged.touchdown.as_ref(),
                disarm_delay_s: judged.disarm_delay_s,
                samples: &self.samples,
                hover_windows: &[],
                events: &texts,
                used_fallback,
                oracle: None,
            },
        );
        let events = std::mem::take(&mut self.events);
        let result = RunResult {
            passed: checks.iter().all(|c| c.passed),
            checks,
            landing_point_m,
            autopilot: autopilot.to_string(),
            firmware: Some(self.stats),
            landing_disc_radius_m,
            map,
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
        RunOutput {
            result,
            samples: self.samples,
            key_frames,
            map: map_picture,
            key_views,
        }
    }

    /// The magnetic field in body FRD at the present attitude, gauss (the dipole model at
    /// the world origin, see [`super::magnetic`]).
    pub fn magnetic_field_frd_gauss(&self) -> DVec3 {
        let o = self.origin;
        let field = super::magnetic::field_ned_gauss(o.lat_deg, o.lon_deg, o.alt_m);
        let q = super::frames::attitude_ned_frd(self.world.plant().truth().attitude);
        q.inverse() * field
    }
}
