//! Hostile input and load, each probe of the robustness review as a regression test: a flood
//! on one link must not starve the others, nothing is read without a limit, every bad input is
//! exit 2 before any work, and the CPU ray caster's cost does not grow with the scene.
//!
//! Every test is bounded in time and talks only to 127.0.0.1.

#[path = "hostile/bounded.rs"]
mod bounded;

#[path = "hostile/transport.rs"]
mod transport;

#[path = "hostile/inputs.rs"]
mod inputs;

#[path = "hostile/raycast.rs"]
mod raycast;

#[path = "hostile/validation.rs"]
mod validation;
