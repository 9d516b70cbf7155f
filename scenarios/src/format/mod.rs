//! The scenario format: schema ([`schema`]), loading with located errors ([`load`]) and the
//! mapping from a scenario to the plant's configuration.

pub mod load;
pub mod location;
pub mod schema;

pub use load::{load, load_world, parse, parse_world, Scenario, ScenarioError};
pub use schema::{Expect, FlightModeName, MissionStep, Outcome, ScenarioFile};

/// The plant configuration a scenario describes.
pub fn plant_config(file: &ScenarioFile) -> sim::plant::PlantConfig {
    sim::plant::PlantConfig {
        airframe: file.vehicle.airframe.clone(),
        battery: file.vehicle.battery.clone(),
        wind: file.world.wind.clone(),
        start_position_m: file.vehicle.start_position_m,
        start_yaw_deg: file.vehicle.start_yaw_deg,
    }
}
