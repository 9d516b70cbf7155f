//! Lockstep loop of the real plant and the autopilot for the flight tests: `Plant::step` at
//! 1200 Hz, every third step `SensorSuite::sample` → `SensorInput` → `Autopilot::update`.

#![allow(dead_code)]

use autopilot_shim::hal::{PositionFix, SensorInput};
use autopilot_shim::params::Params;
use autopilot_shim::{Autopilot, Mode, PilotInput};
use sim::plant::{Plant, PlantConfig};
use sim::scene::Scene;
use sim::sensors::{SensorSample, SensorSuite, SensorsConfig};

/// Physics steps per autopilot loop (1200 Hz / 400 Hz).
pub const SUBSTEPS: usize = 3;

/// Copy a sensor sample field by field, as a HIL rig would.
pub fn to_input(s: &SensorSample) -> SensorInput {
    let us = |t: f64| (t * 1e6).round().max(0.0) as u64;
    SensorInput {
        time_us: us(s.time_s),
        gyro_rps: s.imu.gyro_rps.to_array(),
        accel_mps2: s.imu.accel_mps2.to_array(),
        baro_altitude_m: s.baro.map(|b| b.altitude_m),
        position_fix: s.position_fix.map(|f| PositionFix {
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

/// Plant + sensors + autopilot.
pub struct Flight {
    /// The plant.
    pub plant: Plant,
    /// Its sensors (noise on unless the config says otherwise).
    pub sensors: SensorSuite,
    /// The autopilot.
    pub ap: Autopilot,
    /// Drop every position fix (emulates losing it).
    pub drop_fixes: bool,
    actuators: [f64; 4],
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
        let scene = Scene::default();
        Flight {
            plant: Plant::new(&scene, &plant, 7).expect("plant"),
            sensors: SensorSuite::new(&sensors, 7).expect("sensors"),
            ap: Autopilot::new(params).expect("autopilot"),
            drop_fixes: false,
            actuators: [0.0; 4],
            texts: Vec::new(),
        }
    }

    /// Plant time, s.
    pub fn t(&self) -> f64 {
        self.plant.time_s()
    }

    /// One 400 Hz loop.
    pub fn tick(&mut self) {
        for _ in 0..SUBSTEPS {
            self.plant.step(self.actuators);
        }
        let sample = self.sensors.sample(&self.plant);
        let mut input = to_input(&sample);
        if self.drop_fixes {
            input.position_fix = None;
        }
        self.actuators = self.ap.update(&input);
        for m in self.ap.take_outgoing() {
            if let Some(t) = autopilot_shim::mavlink::statustext_of(&m) {
                self.texts.push(t);
            }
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

    /// STATUSTEXTs so far.
    pub fn texts(&self) -> &[String] {
        &self.texts
    }

    /// Settle 2 s, GUIDED, arm, take off to `alt` m above home; returns when reached + 2 s.
    pub fn guided_takeoff(&mut self, alt: f64) {
        self.run_for(2.0);
        self.ap.set_mode(Mode::Guided).expect("GUIDED");
        self.ap.arm(false).expect("arm");
        self.ap.takeoff(alt).expect("takeoff");
        let z0 = self.plant.truth().position_m.z;
        let mut reached = None;
        self.run(40.0, |f| {
            let z = f.plant.truth().position_m.z - z0;
            if reached.is_none() && z > alt - 0.2 {
                reached = Some(f.t());
            }
            reached.is_none_or(|t| f.t() < t + 2.0)
        });
        assert!(reached.is_some(), "reached {alt} m");
    }

    /// Neutral sticks.
    pub fn centre_sticks(&mut self) {
        self.ap.set_pilot_input(PilotInput::CENTRED);
    }
}
