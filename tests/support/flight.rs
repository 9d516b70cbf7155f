//! The flight tests' vehicle: the scenarios' own plant–sensors–autopilot loop
//! ([`VehicleSim`]: `Plant::step` at 1200 Hz, every third step the sensors sampled into one
//! `Autopilot::update`), built from a test's plant, sensor and parameter configurations on
//! flat ground, with the autopilot's STATUSTEXTs collected.

#![allow(dead_code)]

use autopilot_shim::params::Params;
use autopilot_shim::{Autopilot, Mode, PilotInput};
use scenarios::runner::vehicle::{World, STEPS_PER_CONTROL};
use scenarios::runner::VehicleSim;
use sim::plant::{Plant, PlantConfig};
use sim::scene::Scene;
use sim::sensors::{SensorSuite, SensorsConfig};

/// The vehicle and what its autopilot said.
pub struct Flight {
    vehicle: VehicleSim,
    texts: Vec<String>,
}

impl Flight {
    /// Default plant on flat ground, realistic sensor noise, seed 7.
    pub fn new() -> Flight {
        Flight::with(
            PlantConfig::default(),
            SensorsConfig::default(),
            Params::defaults(),
        )
    }

    /// Custom plant, sensors and parameters.
    pub fn with(plant: PlantConfig, sensors: SensorsConfig, params: Params) -> Flight {
        let world = World::from_parts(
            Plant::new(&Scene::default(), &plant, 7).expect("plant"),
            SensorSuite::new(&sensors, 7).expect("sensors"),
        );
        let autopilot = Autopilot::new(params).expect("autopilot");
        Flight {
            vehicle: VehicleSim::from_parts(world, autopilot),
            texts: Vec::new(),
        }
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        self.vehicle.plant()
    }

    /// The autopilot, commanded directly.
    pub fn ap(&mut self) -> &mut Autopilot {
        self.vehicle.autopilot_mut()
    }

    /// Withholds every position fix from the autopilot while `lost`.
    pub fn set_position_lost(&mut self, lost: bool) {
        self.vehicle.set_position_lost(lost);
    }

    /// Plant time, s.
    pub fn t(&self) -> f64 {
        self.vehicle.time_s()
    }

    /// One 400 Hz loop: the control tick and the physics steps up to the next one.
    pub fn tick(&mut self) {
        for _ in 0..STEPS_PER_CONTROL {
            let texts = &mut self.texts;
            let step: Result<(), std::convert::Infallible> = self.vehicle.step(|ap, _| {
                collect_texts(ap, texts);
                Ok(())
            });
            let Ok(()) = step;
        }
    }

    /// Run up to `secs`, stopping early when `each` returns false.
    pub fn run(&mut self, secs: f64, mut each: impl FnMut(&mut Flight) -> bool) {
        let n = (secs * 400.0).round() as usize;
        for _ in 0..n {
            self.tick();
            if !each(self) {
                break;
            }
        }
    }

    /// Run `secs`.
    pub fn run_for(&mut self, secs: f64) {
        self.run(secs, |_| true);
    }

    /// STATUSTEXTs so far (also those of the last loop, not yet collected by a tick).
    pub fn texts(&mut self) -> &[String] {
        collect_texts(self.vehicle.autopilot_mut(), &mut self.texts);
        &self.texts
    }

    /// Settle 2 s, GUIDED, arm, take off to `alt` m above home; returns when reached + 2 s.
    pub fn guided_takeoff(&mut self, alt: f64) {
        self.run_for(2.0);
        self.ap().set_mode(Mode::Guided).expect("GUIDED");
        self.ap().arm(false).expect("arm");
        self.ap().takeoff(alt).expect("takeoff");
        let z0 = self.plant().truth().position_m.z;
        let mut reached = None;
        self.run(40.0, |f| {
            let z = f.plant().truth().position_m.z - z0;
            if reached.is_none() && z > alt - 0.2 {
                reached = Some(f.t());
            }
            reached.is_none_or(|t| f.t() < t + 2.0)
        });
        assert!(reached.is_some(), "reached {alt} m");
    }

    /// Neutral sticks.
    pub fn centre_sticks(&mut self) {
        self.ap().set_pilot_input(PilotInput::CENTRED);
    }
}

/// Moves the STATUSTEXTs among the autopilot's outgoing messages into `texts`.
fn collect_texts(ap: &mut Autopilot, texts: &mut Vec<String>) {
    for m in ap.take_outgoing() {
        if let Some(t) = autopilot_shim::mavlink::statustext_of(&m) {
            texts.push(t);
        }
    }
}
