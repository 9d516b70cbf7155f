//! Errors of the labelled-frame format; every one names the file or folder it is about.

use thiserror::Error;

/// Why a labelled frame could not be read, written or accepted.
#[derive(Debug, Error)]
pub enum DatasetError {
    /// A required file is missing.
    #[error("{path}: missing (a labelled frame needs depth.png and meta.json)")]
    Missing {
        /// The missing file.
        path: String,
    },
    /// An input file could not be read: missing, not a regular file, over its size limit.
    #[error(transparent)]
    Input(#[from] landsim_files::ReadError),
    /// An output could not be written (names the path and the reason).
    #[error(transparent)]
    Output(#[from] landsim_files::WriteError),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    File {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A PNG is not what the format requires.
    #[error("{path}: {source}")]
    Image {
        /// The file.
        path: String,
        /// The cause.
        source: crate::io::IoError,
    },
    /// `meta.json` does not parse (unknown field, wrong type, bad JSON).
    #[error("{path}:{line}:{column}: {message}")]
    Meta {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What serde found.
        message: String,
    },
    /// `meta.json` parses but a value is out of range.
    #[error("{path}: field `{field}`: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// The field.
        field: String,
        /// What was expected.
        message: String,
    },
    /// Sizes do not agree.
    #[error("{path}: {detail}")]
    Shape {
        /// The file or frame.
        path: String,
        /// What disagrees.
        detail: String,
    },
    /// A mask byte other than 0, 128 and 255.
    #[error("{path}: mask value {value} at pixel ({u}, {v}); expected 255 (floor), 0 (not floor) or 128 (unlabelled)")]
    MaskValue {
        /// The mask file.
        path: String,
        /// The byte.
        value: u8,
        /// Column.
        u: usize,
        /// Row.
        v: usize,
    },
    /// Both `floor.png` and `floor_weak.png`.
    #[error("{path}: both floor.png and floor_weak.png present; keep one")]
    TwoMasks {
        /// The frame folder.
        path: String,
    },
    /// Neither a mask nor an `expect` note: nothing to judge the frame by.
    #[error(
        "{path}: no floor mask and no `expect` note in meta.json; nothing to judge this frame by"
    )]
    NoLabel {
        /// The frame folder.
        path: String,
    },
    /// A dataset folder holds no frame.
    #[error("{path}: no labelled frames (folders with depth.png and meta.json)")]
    Empty {
        /// The dataset folder.
        path: String,
    },
}
