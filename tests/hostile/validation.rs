//! Hostile validation probes.
