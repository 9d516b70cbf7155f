//! Files in and out, the same way in every landsim crate.
//!
//! - [`read_limited`] / [`read_text_limited`]: read a file the user named only if it is a
//!   regular file (a FIFO, a device such as `/dev/zero`, a folder or a socket is refused
//!   without blocking) and no larger than a [`Limit`] chosen for that kind of file. The size
//!   is checked before reading and enforced while reading, so a file that grows meanwhile is
//!   still cut off.
//! - [`write_atomic`], [`write_atomic_with`], [`AtomicFile`] and [`TempPath`]: outputs appear
//!   whole or not at all. They are written under a temporary name in the target's folder and
//!   renamed last; on any error, or if the writer is dropped before it commits, the temporary
//!   file is removed.
//! - [`png`]: the PNG writer (16-bit depth, 8-bit masks, RGB pictures), through
//!   [`write_atomic`].
//! - [`prepare_output_dir`] / [`prepare_output_file`]: check that an output location can be
//!   written (create the folder, create and remove a probe file) before any work is done.
//!
//! ```
//! use landsim_files::{read_text_limited, write_atomic, Limit, KIB};
//!
//! const NOTES: Limit = Limit::new(64 * KIB, "a notes file");
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("notes.txt");
//! write_atomic(&path, b"hello").unwrap();
//! assert_eq!(read_text_limited(&path, NOTES).unwrap(), "hello");
//! ```

pub mod png;
mod read;
mod write;

pub use read::{read_limited, read_text_limited, FileKind, Limit, ReadError};
pub use write::{
    prepare_output_dir, prepare_output_file, temp_path_for, write_atomic, write_atomic_with,
    AtomicFile, TempPath, WriteError,
};

/// One kibibyte (1024 bytes).
pub const KIB: u64 = 1024;
/// One mebibyte (1024 KiB).
pub const MIB: u64 = 1024 * KIB;
/// One gibibyte (1024 MiB).
pub const GIB: u64 = 1024 * MIB;

/// A byte count for people: `512 bytes`, `1 KiB`, `1.5 MiB`, `4.0 GiB`.
///
/// ```
/// assert_eq!(landsim_files::human_size(1024 * 1024), "1 MiB");
/// assert_eq!(landsim_files::human_size(4_294_967_296), "4 GiB");
/// assert_eq!(landsim_files::human_size(1536), "1.5 KiB");
/// assert_eq!(landsim_files::human_size(7), "7 bytes");
/// ```
pub fn human_size(bytes: u64) -> String {
    let units = [(GIB, "GiB"), (MIB, "MiB"), (KIB, "KiB")];
    for (unit, name) in units {
        if bytes >= unit {
            let whole = bytes / unit;
            return if bytes.is_multiple_of(unit) {
                format!("{whole} {name}")
            } else {
                format!("{:.1} {name}", bytes as f64 / unit as f64)
            };
        }
    }
    if bytes == 1 {
        "1 byte".to_string()
    } else {
        format!("{bytes} bytes")
    }
}
