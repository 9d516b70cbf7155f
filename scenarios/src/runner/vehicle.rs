//! The simulated vehicle on its own: plant, flight sensors and autopilot in lockstep, with no
//! client attached. The scenario runner, `landsim serve` and the benchmarks all drive this
//! one loop, so they fly the same physics and the same firmware.

use super::trajectory::TrajectorySample;
use super::{attitude_deg, RunError};
use crate::format::{plant_config, Scenario};
use autopilot_shim::hal::{PositionFix as ApFix, SensorInput};
use autopilot_shim::{Autopilot, PilotInput};
use sim::plant::Plant;
use sim::sensors::{SensorSample, SensorSuite};

/// Physics steps per second.
pub const PHYSICS_HZ: u32 = 1200;
/// Autopilot loop rate.
pub const CONTROL_HZ: u32 = 400;
/// Physics steps per control loop.
pub const STEPS_PER_CONTROL: u64 = (PHYSICS_HZ / CONTROL_HZ) as u64;

/// The world the autopilot flies in: the plant and its flight sensors, built from a scenario.
/// Whatever autopilot is plugged in — [`VehicleSim`]'s `autopilot_shim`, or real firmware
/// through [`crate::backend`] — steps this one pair: sample the sensors, hand them to the
/// autopilot, step the plant with the motor commands it returns.
pub struct World {
    plant: Plant,
    sensors: SensorSuite,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("tick", &self.plant.tick())
            .finish_non_exhaustive()
    }
}

impl World {
    /// The plant and sensors of `scenario`, every noise stream derived from `seed`.
    pub fn new(scenario: &Scenario, seed: u64) -> Result<World, RunError> {
        let scenario = scenario
            .resolved(seed)
            .map_err(|e| RunError::World(Box::new(e)))?;
        let file = &scenario.file;
        let plant = Plant::new(&file.world.scene(), &plant_config(file), seed)
            .map_err(|e| RunError::Plant(e.to_string()))?;
        let sensors = SensorSuite::new(&file.sensors.flight_config(), seed)
            .map_err(|e| RunError::Sensors(e.to_string()))?;
        Ok(World::from_parts(plant, sensors))
    }

    /// A world of a plant and sensors built by the caller (a test's own plant configuration).
    pub fn from_parts(plant: Plant, sensors: SensorSuite) -> World {
        World { plant, sensors }
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Samples every flight sensor from the plant's present state (the scenario's noise).
    pub fn sample_sensors(&mut self) -> SensorSample {
        self.sensors.sample(&self.plant)
    }

    /// One physics step with the motor commands `actuators` (0..1, motors 1..4).
    pub fn step(&mut self, actuators: [f64; 4]) {
        self.plant.step(actuators);
    }

    /// The trajectory sample of this instant: truth from the plant, with the autopilot's
    /// `mode`, arming and `target` as the caller knows them.
    pub fn trajectory_sample(&self, mode: u32, armed: bool, target: [f64; 3]) -> TrajectorySample {
        let truth = self.plant.truth();
        TrajectorySample {
            time_s: self.plant.time_s(),
            position_m: truth.position_m.to_array(),
            velocity_mps: truth.velocity_mps.to_array(),
            attitude_deg: attitude_deg(truth.attitude),
            mode,
            armed,
            battery_v: self.plant.battery().voltage_v,
            target_m: target,
        }
    }
}

/// Plant + sensors + autopilot.
pub struct VehicleSim {
    world: World,
    autopilot: Autopilot,
    actuators: [f64; 4],
    /// Every position fix withheld from the autopilot (see [`VehicleSim::set_position_lost`]).
    position_lost: bool,
}

impl std::fmt::Debug for VehicleSim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VehicleSim")
            .field("tick", &self.world.plant.tick())
            .field("actuators", &self.actuators)
            .finish_non_exhaustive()
    }
}

/// Copies the plant's sensor sample into the autopilot's input (the HIL boundary).
pub fn to_autopilot_input(s: &SensorSample) -> SensorInput {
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

impl VehicleSim {
    /// Builds the vehicle of `scenario` with every noise stream derived from `seed`.
    pub fn new(scenario: &Scenario, seed: u64) -> Result<VehicleSim, RunError> {
        let file = &scenario.file;
        let world = World::new(scenario, seed)?;
        let mut autopilot = Autopilot::new(scenario.params.clone())
            .map_err(|e| RunError::Autopilot(e.to_string()))?;
        // The airframe has no compass: align the autopilot's heading with the start pose.
        autopilot.set_heading(file.vehicle.start_yaw_deg.to_radians());
        Ok(VehicleSim::from_parts(world, autopilot))
    }

    /// A vehicle of parts built by the caller: the flight tests' own plant, sensor and
    /// parameter configurations, flown by the same loop as every scenario.
    pub fn from_parts(world: World, autopilot: Autopilot) -> VehicleSim {
        VehicleSim {
            world,
            autopilot,
            actuators: [0.0; 4],
            position_lost: false,
        }
    }

    /// Withholds every position fix from the autopilot while `lost` (the receiver lost its
    /// solution), as a fault to fly through; the plant and its sensors run on unchanged.
    pub fn set_position_lost(&mut self, lost: bool) {
        self.position_lost = lost;
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.world.plant
    }

    /// Holds the pilot's sticks centred, throttle at mid ([`PilotInput::CENTRED`]) instead of
    /// the SITL receiver's throttle low the autopilot starts with.
    pub fn centre_sticks(&mut self) {
        self.autopilot.set_pilot_input(PilotInput::CENTRED);
    }

    /// Stores a mission in the autopilot before the flight (a `mission_file`), as a
    /// ground station's upload would.
    pub fn load_mission(
        &mut self,
        items: Vec<autopilot_shim::mission::MissionItem>,
    ) -> Result<(), RunError> {
        self.autopilot
            .replace_mission(items)
            .map_err(RunError::Autopilot)
    }

    /// The autopilot.
    pub fn autopilot(&self) -> &Autopilot {
        &self.autopilot
    }

    /// The autopilot, to command it directly between steps as a test or a benchmark does
    /// (clients speak to it through [`VehicleSim::step`]).
    pub fn autopilot_mut(&mut self) -> &mut Autopilot {
        &mut self.autopilot
    }

    /// Simulated time, seconds.
    pub fn time_s(&self) -> f64 {
        self.world.plant.time_s()
    }

    /// The trajectory sample of this instant: truth from the plant; mode, arming and target
    /// straight from the autopilot, not from the 1 Hz heartbeat, so that timings such as
    /// touchdown-to-disarm are exact.
    pub fn sample(&self) -> TrajectorySample {
        let status = self.autopilot.status();
        self.world.trajectory_sample(
            status.mode.custom_mode(),
            status.armed,
            status
                .target_position
                .map_or([f64::NAN; 3], |t| t.to_array()),
        )
    }

    /// Whether the next [`VehicleSim::step`] runs the control loop.
    pub fn is_control_tick(&self) -> bool {
        self.world.plant.tick().is_multiple_of(STEPS_PER_CONTROL)
    }

    /// Advances one physics step. On control ticks it first calls `clients` with the
    /// autopilot (to deliver and collect MAVLink messages), then samples the sensors and runs
    /// one autopilot loop.
    pub fn step<E>(
        &mut self,
        clients: impl FnOnce(&mut Autopilot, f64) -> Result<(), E>,
    ) -> Result<(), E> {
        if self.is_control_tick() {
            clients(&mut self.autopilot, self.world.plant.time_s())?;
            let sample = self.world.sample_sensors();
            let mut input = to_autopilot_input(&sample);
            if self.position_lost {
                input.position_fix = None;
            }
            self.actuators = self.autopilot.update(&input);
        }
        self.world.step(self.actuators);
        Ok(())
    }
}
