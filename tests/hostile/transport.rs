//! Hostile transport probes.
