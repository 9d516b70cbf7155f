//! The `.tlog` telemetry log: every MAVLink packet, each preceded by its time as a big-endian
//! u64 of microseconds since the Unix epoch — the format MAVProxy writes and pymavlink's
//! `mavlogdump.py` reads.
//!
//! A run has no wall clock, so packet times are simulated time added to a fixed epoch
//! ([`SIM_EPOCH_US`]): the log is as deterministic as the run.
//!
//! The log is written to `.NAME.tmp` and renamed to `NAME` by [`TlogWriter::finish`], so an
//! interrupted run never leaves a log that looks complete; a writer dropped unfinished (the
//! run failed) removes its temporary file.

use landsim_files::AtomicFile;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Simulated time zero in tlog timestamps: 2026-01-01T00:00:00Z, in microseconds.
pub const SIM_EPOCH_US: u64 = 1_767_225_600_000_000;

/// Writes a `.tlog` file.
#[derive(Debug)]
pub struct TlogWriter {
    out: AtomicFile,
    packets: u64,
}

impl TlogWriter {
    /// Starts a log that will be published at `path` when finished.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let out = AtomicFile::create(path).map_err(|e| e.cause)?;
        Ok(TlogWriter { out, packets: 0 })
    }

    /// Appends one packet stamped `time_us` (microseconds since the Unix epoch).
    pub fn write_packet(&mut self, time_us: u64, packet: &[u8]) -> std::io::Result<()> {
        self.out.write_all(&time_us.to_be_bytes())?;
        self.out.write_all(packet)?;
        self.packets += 1;
        Ok(())
    }

    /// The path the log will have once finished.
    pub fn path(&self) -> &Path {
        self.out.target()
    }

    /// Packets written so far.
    pub fn packets(&self) -> u64 {
        self.packets
    }

    /// Flushes the log and moves it to its final name.
    pub fn finish(self) -> std::io::Result<PathBuf> {
        self.out.commit().map_err(|e| e.cause)
    }
}

/// Converts simulated seconds to a tlog timestamp.
pub fn sim_time_to_tlog_us(sim_time_s: f64) -> u64 {
    SIM_EPOCH_US + (sim_time_s.max(0.0) * 1e6).round() as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_are_timestamp_then_packet() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.tlog");
        let mut w = TlogWriter::create(&path).unwrap();
        w.write_packet(sim_time_to_tlog_us(1.5), &[0xFD, 1, 2])
            .unwrap();
        assert!(
            !path.exists(),
            "the log must not appear before it is finished"
        );
        w.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(bytes.len(), 8 + 3);
        let t = u64::from_be_bytes(bytes[..8].try_into().unwrap());
        assert_eq!(t, SIM_EPOCH_US + 1_500_000);
        assert_eq!(&bytes[8..], &[0xFD, 1, 2]);
    }
}
