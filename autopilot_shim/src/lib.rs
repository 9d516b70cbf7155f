//! # autopilot_shim — an ArduCopter stand-in
//!
//! Sees sensor samples, emits motor commands, and speaks MAVLink, the boundary a HIL rig has.
//! It never depends on the plant: [`hal::SensorInput`] in, [`hal::MotorOutputs`] out.
//!
//! Internally everything is SI, world ENU (z up), body FLU. MAVLink's NED/FRD appears only in
//! [`mavlink::frames`].
//!
//! ```
//! use autopilot_shim::{Autopilot, params::Params, hal::SensorInput};
//! let mut ap = Autopilot::new(Params::defaults()).unwrap();
//! let input = SensorInput::at_rest(0, 12.4);
//! let motors = ap.update(&input);
//! assert!(motors.iter().all(|m| *m == 0.0)); // disarmed: motors stopped
//! ```

#![warn(missing_docs)]

pub mod arming;
mod autopilot;
pub mod control;
pub mod endpoint;
pub mod estimator;
pub mod failsafe;
pub mod hal;
pub mod land_detector;
pub mod mavlink;
pub mod mission;
pub mod modes;
pub mod params;
pub mod transport;

pub use autopilot::{Autopilot, AutopilotError, LandedState, ModeChangeError, Status};
pub use modes::{Mode, PilotInput};
