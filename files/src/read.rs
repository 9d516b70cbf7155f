//! Bounded reads of regular files.

use crate::human_size;
use std::fmt;
use std::fs::{File, Metadata};
use std::io::Read;
use std::path::{Path, PathBuf};

/// The most bytes accepted for one kind of input file, and the kind's name for messages.
///
/// ```
/// use landsim_files::{Limit, MIB};
/// const PARM_FILE: Limit = Limit::new(MIB, "a parm file");
/// assert_eq!(PARM_FILE.to_string(), "the 1 MiB limit for a parm file");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limit {
    /// The largest accepted size, bytes.
    pub bytes: u64,
    /// What the file is, with its article, as it reads in a sentence ("a parm file").
    pub what: &'static str,
}

impl Limit {
    /// A limit of `bytes` for files described as `what`.
    pub const fn new(bytes: u64, what: &'static str) -> Self {
        Limit { bytes, what }
    }
}

impl fmt::Display for Limit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "the {} limit for {}", human_size(self.bytes), self.what)
    }
}

/// What a path that is not a regular file turned out to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A named pipe.
    Fifo,
    /// A folder.
    Directory,
    /// A character device (`/dev/zero`, a terminal).
    CharDevice,
    /// A block device (a disk).
    BlockDevice,
    /// A Unix domain socket.
    Socket,
    /// Anything else that is not a regular file.
    Other,
}

impl FileKind {
    fn of(meta: &Metadata) -> Option<FileKind> {
        let t = meta.file_type();
        if t.is_file() {
            return None;
        }
        if t.is_dir() {
            return Some(FileKind::Directory);
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            if t.is_fifo() {
                return Some(FileKind::Fifo);
            }
            if t.is_char_device() {
                return Some(FileKind::CharDevice);
            }
            if t.is_block_device() {
                return Some(FileKind::BlockDevice);
            }
            if t.is_socket() {
                return Some(FileKind::Socket);
            }
        }
        Some(FileKind::Other)
    }
}

impl fmt::Display for FileKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FileKind::Fifo => "FIFO",
            FileKind::Directory => "a folder",
            FileKind::CharDevice => "a character device",
            FileKind::BlockDevice => "a block device",
            FileKind::Socket => "a socket",
            FileKind::Other => "not a file",
        })
    }
}

/// Why an input file was not read. Its `Display` starts with the path; [`ReadError::reason`]
/// is the same message without it, for errors that name the path themselves.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be opened (missing, no permission, …).
    #[error("{}: {}", path.display(), self.reason())]
    Open {
        /// The path.
        path: PathBuf,
        /// What the file was expected to be.
        what: &'static str,
        /// The operating system's reason (part of the message, not `Error::source`).
        cause: std::io::Error,
    },
    /// The path names a FIFO, a device, a folder or a socket.
    #[error("{}: {}", path.display(), self.reason())]
    NotRegular {
        /// The path.
        path: PathBuf,
        /// What the file was expected to be.
        what: &'static str,
        /// What it is.
        kind: FileKind,
    },
    /// The file is larger than its limit (`size: None` when it grew past the limit while
    /// being read).
    #[error("{}: {}", path.display(), self.reason())]
    TooLarge {
        /// The path.
        path: PathBuf,
        /// The size found, bytes.
        size: Option<u64>,
        /// The limit it broke.
        limit: Limit,
    },
    /// Reading failed part way.
    #[error("{}: {}", path.display(), self.reason())]
    Read {
        /// The path.
        path: PathBuf,
        /// What the file was expected to be.
        what: &'static str,
        /// The operating system's reason (part of the message, not `Error::source`).
        cause: std::io::Error,
    },
    /// A text file is not UTF-8.
    #[error("{}: {}", path.display(), self.reason())]
    NotText {
        /// The path.
        path: PathBuf,
        /// What the file was expected to be.
        what: &'static str,
        /// Offset of the first byte that is not UTF-8.
        offset: usize,
    },
}

impl ReadError {
    /// The path that could not be read.
    pub fn path(&self) -> &Path {
        match self {
            ReadError::Open { path, .. }
            | ReadError::NotRegular { path, .. }
            | ReadError::TooLarge { path, .. }
            | ReadError::Read { path, .. }
            | ReadError::NotText { path, .. } => path,
        }
    }

    /// What went wrong and what was expected, without the path.
    pub fn reason(&self) -> String {
        match self {
            ReadError::Open { what, cause, .. } => format!("cannot open {what}: {cause}"),
            ReadError::NotRegular { what, kind, .. } => {
                format!("not a regular file ({kind}); expected {what}")
            }
            ReadError::TooLarge {
                size: Some(size),
                limit,
                ..
            } => format!("is {}, more than {limit}", human_size(*size)),
            ReadError::TooLarge {
                size: None, limit, ..
            } => {
                format!("grew past {limit} while being read")
            }
            ReadError::Read { what, cause, .. } => format!("cannot read {what}: {cause}"),
            ReadError::NotText { what, offset, .. } => {
                format!("expected {what} in UTF-8 text, found a byte that is not UTF-8 at offset {offset}")
            }
        }
    }

    /// Whether the file was missing (so a caller may treat it as optional).
    pub fn is_not_found(&self) -> bool {
        matches!(self, ReadError::Open { cause, .. } if cause.kind() == std::io::ErrorKind::NotFound)
    }
}

/// Opens `path` for reading without blocking on a FIFO or a device: with `O_NONBLOCK` (and
/// `O_NOCTTY`) on Unix, which does not change how a regular file reads.
fn open_nonblocking(path: &Path) -> std::io::Result<File> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY);
    }
    options.open(path)
}

/// Opens `path` if it is a regular file, and returns it with its metadata (from the opened
/// handle, so the check and the read see the same file).
fn open_regular(path: &Path, what: &'static str) -> Result<(File, Metadata), ReadError> {
    let not_regular = |kind| ReadError::NotRegular {
        path: path.to_path_buf(),
        what,
        kind,
    };
    // Where the platform cannot open without blocking, look before opening.
    #[cfg(not(unix))]
    if let Some(kind) = std::fs::metadata(path).ok().as_ref().and_then(FileKind::of) {
        return Err(not_regular(kind));
    }
    let file = match open_nonblocking(path) {
        Ok(f) => f,
        Err(cause) => {
            // A socket cannot be opened at all; say what it is rather than the OS's words.
            if let Some(kind) = std::fs::metadata(path).ok().as_ref().and_then(FileKind::of) {
                return Err(not_regular(kind));
            }
            return Err(ReadError::Open {
                path: path.to_path_buf(),
                what,
                cause,
            });
        }
    };
    let meta = file.metadata().map_err(|cause| ReadError::Open {
        path: path.to_path_buf(),
        what,
        cause,
    })?;
    if let Some(kind) = FileKind::of(&meta) {
        return Err(not_regular(kind));
    }
    Ok((file, meta))
}

/// Reads the regular file at `path`, at most `limit.bytes` bytes.
///
/// Refused, with an error that names the path: anything but a regular file (a FIFO or a
/// device is refused without waiting on it), a file larger than the limit (checked before
/// reading, and again while reading in case it grows), a read error.
///
/// ```
/// use landsim_files::{read_limited, Limit, ReadError};
/// let dir = tempfile::tempdir().unwrap();
/// let p = dir.path().join("key");
/// std::fs::write(&p, [7u8; 40]).unwrap();
/// assert_eq!(read_limited(&p, Limit::new(40, "a key")).unwrap().len(), 40);
/// let e = read_limited(&p, Limit::new(32, "a key")).unwrap_err();
/// assert!(matches!(e, ReadError::TooLarge { size: Some(40), .. }));
/// assert!(e.to_string().ends_with("is 40 bytes, more than the 32 bytes limit for a key"));
/// ```
pub fn read_limited(path: &Path, limit: Limit) -> Result<Vec<u8>, ReadError> {
    let (file, meta) = open_regular(path, limit.what)?;
    let size = meta.len();
    if size > limit.bytes {
        return Err(ReadError::TooLarge {
            path: path.to_path_buf(),
            size: Some(size),
            limit,
        });
    }
    let capacity = usize::try_from(size.min(limit.bytes)).unwrap_or(0);
    let mut bytes = Vec::with_capacity(capacity);
    file.take(limit.bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|cause| ReadError::Read {
            path: path.to_path_buf(),
            what: limit.what,
            cause,
        })?;
    if bytes.len() as u64 > limit.bytes {
        return Err(ReadError::TooLarge {
            path: path.to_path_buf(),
            size: None,
            limit,
        });
    }
    Ok(bytes)
}

/// [`read_limited`] for a UTF-8 text file.
pub fn read_text_limited(path: &Path, limit: Limit) -> Result<String, ReadError> {
    let bytes = read_limited(path, limit)?;
    String::from_utf8(bytes).map_err(|e| ReadError::NotText {
        path: path.to_path_buf(),
        what: limit.what,
        offset: e.utf8_error().valid_up_to(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const SMALL: Limit = Limit::new(16, "a test file");

    #[test]
    fn a_folder_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_limited(dir.path(), SMALL).unwrap_err();
        assert!(
            matches!(
                e,
                ReadError::NotRegular {
                    kind: FileKind::Directory,
                    ..
                }
            ),
            "{e}"
        );
        assert!(
            e.to_string().contains("not a regular file (a folder)"),
            "{e}"
        );
    }

    #[test]
    fn a_missing_file_names_path_and_kind() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("nope.toml");
        let e = read_limited(&p, SMALL).unwrap_err();
        assert!(e.is_not_found());
        let text = e.to_string();
        assert!(text.starts_with(&p.display().to_string()), "{text}");
        assert!(text.contains("cannot open a test file"), "{text}");
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_refused_without_reading() {
        let e = read_limited(Path::new("/dev/zero"), SMALL).unwrap_err();
        assert!(
            matches!(
                e,
                ReadError::NotRegular {
                    kind: FileKind::CharDevice,
                    ..
                }
            ),
            "{e}"
        );
        assert_eq!(
            e.to_string(),
            "/dev/zero: not a regular file (a character device); expected a test file"
        );
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_is_refused_without_blocking() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&p).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("mkfifo unavailable; skipped");
            return;
        }
        // Nobody writes to the pipe: a blocking open would never return.
        let e = read_limited(&p, SMALL).unwrap_err();
        assert!(
            matches!(
                e,
                ReadError::NotRegular {
                    kind: FileKind::Fifo,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("not a regular file (FIFO)"), "{e}");
    }

    #[test]
    fn text_must_be_utf8() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t");
        std::fs::write(&p, b"ab\xffcd").unwrap();
        let e = read_text_limited(&p, SMALL).unwrap_err();
        assert!(matches!(e, ReadError::NotText { offset: 2, .. }), "{e}");
    }

    #[test]
    fn the_message_says_size_and_limit() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big.parm");
        let f = std::fs::File::create(&p).unwrap();
        f.set_len(3 * crate::MIB / 2).unwrap();
        let e = read_limited(&p, Limit::new(crate::MIB, "a parm file")).unwrap_err();
        assert_eq!(
            e.reason(),
            "is 1.5 MiB, more than the 1 MiB limit for a parm file"
        );
    }

    proptest! {
        /// Any size against any limit: read whole iff size <= limit, else TooLarge.
        #[test]
        fn accepted_iff_within_the_limit(size in 0usize..600, limit in 0u64..600) {
            let dir = tempfile::tempdir().unwrap();
            let p = dir.path().join("f");
            let content: Vec<u8> = (0..size).map(|i| (i % 251) as u8).collect();
            std::fs::write(&p, &content).unwrap();
            match read_limited(&p, Limit::new(limit, "a test file")) {
                Ok(bytes) => {
                    prop_assert!(size as u64 <= limit);
                    prop_assert_eq!(bytes, content);
                }
                Err(ReadError::TooLarge { size: Some(s), limit: l, .. }) => {
                    prop_assert!(size as u64 > limit);
                    prop_assert_eq!(s, size as u64);
                    prop_assert_eq!(l.bytes, limit);
                }
                Err(e) => prop_assert!(false, "unexpected error {}", e),
            }
        }
    }
}
