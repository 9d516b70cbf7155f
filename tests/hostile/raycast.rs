//! Hostile raycast probes.
