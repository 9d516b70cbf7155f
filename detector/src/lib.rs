//! # detector — ground-plane and landing-zone detection on depth frames
//!
//! A pure library: it knows nothing of the simulator or MAVLink and runs on simulated and
//! real recorded frames alike.

#![warn(missing_docs)]
