//! What a run leaves behind: `result.json`, `trajectory.csv` and `flight.png`, each written
//! atomically so an interrupted run never leaves a file that looks whole.

pub mod artifacts;
pub mod html;
pub mod map;
pub mod mcap;
pub mod outcome;
pub mod plot;
pub mod result;
pub mod topdown;
pub mod view;

use crate::runner::trajectory::{TrajectorySample, CSV_HEADER};
use std::io::Write;
use std::path::{Path, PathBuf};

pub use result::{
    CheckResult, Event, ExternalCompanion, FirmwareStats, MapReport, RunResult, TouchdownReport,
    SHIM_AUTOPILOT,
};

/// Errors writing a run's outputs; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file could not be written.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The plot failed.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    /// The result could not be serialised.
    #[error("serialising the result: {0}")]
    Json(#[from] serde_json::Error),
}

impl From<landsim_files::WriteError> for ReportError {
    fn from(e: landsim_files::WriteError) -> Self {
        ReportError::Io {
            path: e.path,
            source: e.cause,
        }
    }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The files of one run's output folder.
#[derive(Debug, Clone)]
pub struct RunFiles {
    /// `result.json`.
    pub result: PathBuf,
    /// `trajectory.csv`.
    pub trajectory: PathBuf,
    /// `flight.png`.
    pub plot: PathBuf,
}

/// Writes `result.json`, `trajectory.csv` and `flight.png` into `dir` (created if needed).
pub fn write_run(
    dir: &Path,
    result: &RunResult,
    samples: &[TrajectorySample],
) -> Result<RunFiles, ReportError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let files = RunFiles {
        result: dir.join("result.json"),
        trajectory: dir.join("trajectory.csv"),
        plot: dir.join("flight.png"),
    };
    landsim_files::write_atomic_with(&files.trajectory, |w| {
        writeln!(w, "{CSV_HEADER}")?;
        for s in samples {
            writeln!(w, "{}", s.csv_row())?;
        }
        Ok(())
    })?;
    let title = format!(
        "{} (seed {}): {}",
        result.scenario, result.seed, result.outcome
    );
    plot::write_flight_plot(&files.plot, &title, samples, &plot::marks(result))?;
    // result.json goes last: its presence means the folder is complete.
    landsim_files::write_atomic(&files.result, result.to_json()?.as_bytes())?;
    Ok(files)
}
