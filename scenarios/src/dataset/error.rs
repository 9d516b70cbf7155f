//! Why a dataset could not be exported; [`ExportError::is_bad_input`] separates the user's
//! mistakes (exit 2) from failures of ours.

use crate::format::ScenarioError;
use std::path::PathBuf;

/// Errors of `landsim dataset`.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A scene or scenario file is wrong (names file, line, column and field).
    #[error(transparent)]
    Scene(#[from] ScenarioError),
    /// An input file could not be read (missing, not a regular file, over its limit).
    #[error(transparent)]
    Input(#[from] landsim_files::ReadError),
    /// A file or folder could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A scenario without `[sensors.depth_camera]`.
    #[error("{}: the scenario has no [sensors.depth_camera]: there is nothing to sample", path.display())]
    NoCamera {
        /// The scenario file.
        path: PathBuf,
    },
    /// A folder without a usable scene.
    #[error("{}: no dataset scene or scenario with a depth camera (*.toml)", path.display())]
    NoSources {
        /// The folder.
        path: PathBuf,
    },
    /// The output folder exists and is not a dataset this command wrote.
    #[error("{}: exists and is not a landsim dataset (no frames.jsonl); not replacing it", path.display())]
    OutputOccupied {
        /// The output folder.
        path: PathBuf,
    },
    /// `--frames 0` or a flight interval that is not a positive time.
    #[error("{0}")]
    Options(String),
    /// A flight gave no frame (it never rose high enough).
    #[error(
        "{scenario}: the flight gave no frame (the camera never rose {min_m} m above the ground)"
    )]
    NoFrames {
        /// The scenario.
        scenario: String,
        /// The height a frame needs.
        min_m: f64,
    },
    /// The depth camera could not be set up.
    #[error("depth camera: {0}")]
    Camera(String),
    /// The flight could not be run.
    #[error("flight: {0}")]
    Flight(String),
    /// A frame could not be built or written.
    #[error(transparent)]
    Frame(#[from] detector::dataset::DatasetError),
    /// A file could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

impl ExportError {
    /// Whether the error is the user's input being wrong (exit code 2).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            ExportError::Scene(_)
                | ExportError::Read { .. }
                | ExportError::Input(_)
                | ExportError::NoCamera { .. }
                | ExportError::NoSources { .. }
                | ExportError::OutputOccupied { .. }
                | ExportError::Options(_)
        )
    }
}
