//! Hostile inputs probes.
