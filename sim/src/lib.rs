//! # sim — the plant
//!
//! Everything the simulated world is made of: the scene ([`scene`]), the rapier3d physics of
//! the reference X-quad airframe, its motors, battery and wind, the flight sensors, and the
//! Kinect v1 depth camera. `sim` knows nothing of the autopilot or the detector: it takes motor
//! commands and produces truth state, sensor samples and depth frames.

#![warn(missing_docs)]

pub mod bvh;
pub mod kinect;
pub mod limits;
pub mod plant;
pub mod rng;
pub mod scene;
pub mod sensors;
