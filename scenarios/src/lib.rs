//! # scenarios — scenario format, lockstep runner, companion and reports
//!
//! A scenario file ([`format`]) describes a world, a vehicle, a mission and the checks that
//! decide pass or fail. The [`runner`] flies it in lockstep — physics at 1200 Hz, the autopilot
//! at 400 Hz — talking to the autopilot only in MAVLink messages, and [`report`] writes what
//! happened: `result.json`, `trajectory.csv` and a plot.

#![warn(missing_docs)]

pub mod backend;
pub mod camera_link;
pub mod companion;
pub mod companion_process;
pub mod dataset;
pub mod format;
pub mod link;
pub mod procedural;
pub mod report;
pub mod runner;
pub mod serve;
pub mod suite;
pub mod sweep;
