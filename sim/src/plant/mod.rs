//! The physical plant: a rapier3d world (f32, z up, gravity −Z, fixed 1200 Hz step) holding
//! the static scene and the thesis's X-quad, with its motors, battery, drag and wind.
//!
//! - [`airframe`]: parameters, table 2.2 mass layout → inertia, motor layout and spin;
//! - [`motors`]: first-order lag + `MOT_THST_EXPO` curve + voltage scaling, yaw torque;
//! - [`battery`]: 3S LiPo, OCV(soc) − I·R sag, capacity drain;
//! - [`drag`]: linear + quadratic body drag on the air-relative velocity;
//! - [`wind`]: steady vector + Gauss–Markov gusts;
//! - [`colliders`]: scene → rapier colliders, vehicle colliders, tags;
//! - [`touchdown`]: touchdown and crash detection from contacts;
//! - [`clearance`]: the exact distance between the vehicle's shape at a pose and every
//!   obstacle and pit (the scenario judge's clearance).
//!
//! # Two integration paths
//! Stepping rapier costs a few microseconds even for one body, which at 1200 Hz would use up
//! most of the closed loop's speed budget. So while the vehicle is clear of every static
//! collider by a margin of 0.1 m + two steps of travel — against the ground plane using the
//! vehicle colliders' exact extent towards it at the present attitude, against everything
//! else using the vehicle's bounding sphere and the collider's AABB — the plant integrates the same
//! equations itself in f64 ([`rigid`]), and hands the state to rapier only near geometry.
//! The same commands flown with [`Plant::set_rapier_everywhere`] on and off stay within 5 mm
//! and 1 mrad over 3 s of lively open-loop flight (f32 rapier against the f64 integrator;
//! measured ≈ 1.1 mm and 0.2 mrad), and a drop through the handover touches down at the
//! same time (±2 steps) and speed (±1 %); see `tests/plant_determinism.rs`. Each path on its
//! own is bit-deterministic.
//!
//! Rapier runs one solver sub-step per 1/1200 s step (finer than its default 4 × 60 Hz),
//! without contact recycling (touchdown detection reads fresh separations), and lets a
//! vehicle resting under small loads (< 10 % of its weight) sleep, which makes a disarmed
//! vehicle on the ground nearly free to step.
//!
//! # Conventions
//! World ENU z-up; body FLU; `attitude` rotates body → world. The body origin is the centre
//! of mass. Forces are computed in f64 each step and applied to rapier as world force and
//! torque (`reset_forces` then `add_force`). Motor numbering, positions, spin and the thrust
//! equation are documented in [`airframe`] and [`motors`].
//!
//! ```
//! use sim::plant::{Plant, PlantConfig};
//! let scene = sim::scene::Scene::default();
//! let config = PlantConfig { start_position_m: [0.0, 0.0, 2.0], ..PlantConfig::default() };
//! let mut plant = Plant::new(&scene, &config, 1).unwrap();
//! for _ in 0..120 { plant.step([0.0; 4]); }
//! assert!(plant.truth().velocity_mps.z < -0.9); // falling
//! ```

pub mod airframe;
pub mod battery;
pub mod clearance;
pub mod colliders;
pub mod drag;
pub mod motors;
pub mod rigid;
pub mod touchdown;
pub(crate) mod validate;
pub mod wind;
mod world;

pub use airframe::AirframeParams;
pub use battery::{BatteryParams, BatteryState};
pub use colliders::VehiclePart;
pub use drag::DragParams;
pub use touchdown::{Crash, CrashReason, Touchdown};
pub use validate::ParamError;
pub use wind::WindParams;
pub use world::{Plant, TruthState};

use serde::{Deserialize, Serialize};

/// Everything that configures the plant. `Default`: the thesis airframe resting on the
/// ground at the origin, full battery, calm air.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantConfig {
    /// The airframe.
    pub airframe: AirframeParams,
    /// The battery.
    pub battery: BatteryParams,
    /// The wind.
    pub wind: WindParams,
    /// Start position: world x, y (m), and z = height of the gear above the terrain
    /// (0 = resting on it).
    pub start_position_m: [f64; 3],
    /// Start heading, degrees counter-clockwise from world +x.
    pub start_yaw_deg: f64,
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            airframe: AirframeParams::default(),
            battery: BatteryParams::default(),
            wind: WindParams::default(),
            start_position_m: [0.0; 3],
            start_yaw_deg: 0.0,
        }
    }
}

impl PlantConfig {
    /// Checks every field; the error names it (e.g. `airframe.mass_kg`).
    ///
    /// ```
    /// let mut c = sim::plant::PlantConfig::default();
    /// c.airframe.mass_kg = -1.0;
    /// assert_eq!(c.validate().unwrap_err().to_string(), "airframe.mass_kg: expected a value > 0");
    /// ```
    pub fn validate(&self) -> Result<(), ParamError> {
        self.airframe.validate("airframe")?;
        self.battery.validate("battery")?;
        self.wind.validate("wind")?;
        let [x, y, z] = self.start_position_m;
        validate::in_range("", "start_position_m", x, -900.0, 900.0)?;
        validate::in_range("", "start_position_m", y, -900.0, 900.0)?;
        validate::in_range("", "start_position_m", z, 0.0, 1000.0)?;
        validate::within(
            "",
            "start_yaw_deg",
            &crate::limits::ANGLE_DEG,
            self.start_yaw_deg,
        )
    }
}

/// Why a plant could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// A parameter is out of range.
    #[error("{0}")]
    InvalidParam(#[from] ParamError),
    /// The scene is invalid.
    #[error("scene: {0}")]
    InvalidScene(#[from] crate::scene::SceneError),
    /// A scene shape cannot be built.
    #[error("scene: {0}")]
    Shape(#[from] colliders::ShapeError),
    /// The start pose overlaps static geometry.
    #[error("start_position_m: the vehicle at its start pose overlaps {name}")]
    StartOverlap {
        /// Name of what it overlaps (the obstacle's name, or "a pit wall").
        name: String,
        /// Object id ([`crate::scene::object_id`]).
        object: u16,
    },
}
