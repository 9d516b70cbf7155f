//! # autopilot_shim — an ArduCopter stand-in
//!
//! Sees sensor samples, emits motor commands, and speaks MAVLink, the boundary a HIL rig has.

#![warn(missing_docs)]
