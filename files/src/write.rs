//! Atomic writes and output checks.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Why an output could not be written. Its `Display` names the path, what was being done and
/// the operating system's reason: `out/run/result.json: cannot write: No space left on device`.
#[derive(Debug, thiserror::Error)]
#[error("{}: cannot {action}: {cause}", path.display())]
pub struct WriteError {
    /// The output (the final name, not the temporary one).
    pub path: PathBuf,
    /// What was being done ("create the output folder", "write", "rename into place", …).
    pub action: &'static str,
    /// The operating system's reason (not exposed as `Error::source`, since the message
    /// already includes it: a chain printer would say it twice).
    pub cause: std::io::Error,
}

impl WriteError {
    /// An error writing `path` while doing `action`.
    pub fn new(path: &Path, action: &'static str, cause: std::io::Error) -> Self {
        WriteError {
            path: path.to_path_buf(),
            action,
            cause,
        }
    }
}

/// The temporary name used while `path` is being written: `.NAME.tmp` in the same folder
/// (a rename within one folder is atomic on POSIX file systems).
///
/// ```
/// use std::path::Path;
/// assert_eq!(
///     landsim_files::temp_path_for(Path::new("out/result.json")),
///     Path::new("out/.result.json.tmp")
/// );
/// ```
pub fn temp_path_for(path: &Path) -> PathBuf {
    path.with_file_name(format!(".{}.tmp", file_name(path)))
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_string())
}

/// A temporary file or folder that is removed when the guard is dropped, unless
/// [`TempPath::persist`] renamed it into place first. Removal on drop covers every error
/// path, `?` and panics included.
///
/// ```
/// use landsim_files::TempPath;
/// let dir = tempfile::tempdir().unwrap();
/// let target = dir.path().join("plot.png");
/// let temp = TempPath::new(landsim_files::temp_path_for(&target));
/// std::fs::write(temp.path(), b"written by a library that wants a path").unwrap();
/// temp.persist(&target).unwrap();
/// assert!(target.exists());
/// ```
#[derive(Debug)]
pub struct TempPath {
    path: PathBuf,
    armed: bool,
}

impl TempPath {
    /// Guards `path` (which the caller creates, as a file or a folder).
    pub fn new(path: PathBuf) -> Self {
        TempPath { path, armed: true }
    }

    /// The temporary path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Renames the temporary file or folder to `target` (replacing a file there). On
    /// failure the temporary one is removed and the error names `target`.
    pub fn persist(mut self, target: &Path) -> Result<(), WriteError> {
        std::fs::rename(&self.path, target)
            .map_err(|e| WriteError::new(target, "rename into place", e))?;
        self.armed = false;
        Ok(())
    }
}

impl Drop for TempPath {
    fn drop(&mut self) {
        if !self.armed {
            return;
        }
        match std::fs::symlink_metadata(&self.path) {
            Ok(m) if m.is_dir() => {
                let _ = std::fs::remove_dir_all(&self.path);
            }
            Ok(_) => {
                let _ = std::fs::remove_file(&self.path);
            }
            Err(_) => {}
        }
    }
}

/// A file being written under its temporary name; [`AtomicFile::commit`] flushes it, syncs
/// it to disk and renames it into place. Dropped without a commit (an error, a panic), the
/// temporary file is removed and an earlier file at the target is left untouched.
///
/// ```
/// use std::io::Write;
/// use landsim_files::AtomicFile;
/// let dir = tempfile::tempdir().unwrap();
/// let target = dir.path().join("trajectory.csv");
/// let mut f = AtomicFile::create(&target).unwrap();
/// writeln!(f, "t,x").unwrap();
/// assert!(!target.exists());
/// f.commit().unwrap();
/// assert_eq!(std::fs::read_to_string(&target).unwrap(), "t,x\n");
/// ```
#[derive(Debug)]
pub struct AtomicFile {
    out: BufWriter<File>,
    temp: TempPath,
    target: PathBuf,
}

impl AtomicFile {
    /// Starts writing `target` (its folder must exist).
    pub fn create(target: &Path) -> Result<Self, WriteError> {
        let temp_path = temp_path_for(target);
        let file = File::create(&temp_path).map_err(|e| WriteError::new(target, "create", e))?;
        Ok(AtomicFile {
            out: BufWriter::new(file),
            temp: TempPath::new(temp_path),
            target: target.to_path_buf(),
        })
    }

    /// The path the file will have once committed.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flushes, syncs and renames the file into place; on any error the temporary file is
    /// removed.
    pub fn commit(self) -> Result<PathBuf, WriteError> {
        let AtomicFile { out, temp, target } = self;
        let file = out
            .into_inner()
            .map_err(|e| WriteError::new(&target, "write", e.into_error()))?;
        file.sync_all()
            .map_err(|e| WriteError::new(&target, "write", e))?;
        drop(file);
        temp.persist(&target)?;
        Ok(target)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.out.write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.out.write_all(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// Writes `bytes` to `path` atomically (see [`AtomicFile`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Writes `path` atomically with a writer callback; if the callback fails, nothing appears
/// at `path` and the temporary file is removed.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut AtomicFile) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    let mut file = AtomicFile::create(path)?;
    fill(&mut file).map_err(|e| WriteError::new(path, "write", e))?;
    file.commit().map(|_| ())
}

/// Makes sure `dir` can hold outputs before any work is done: creates it (and its parents)
/// and creates and removes a probe file in it. The error names the folder and the reason
/// (`out/x: cannot create the output folder: Not a directory (os error 20)`).
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let out = dir.path().join("a/b");
/// landsim_files::prepare_output_dir(&out).unwrap();
/// assert!(out.is_dir());
/// assert_eq!(std::fs::read_dir(&out).unwrap().count(), 0);
/// let file = dir.path().join("file");
/// std::fs::write(&file, b"").unwrap();
/// assert!(landsim_files::prepare_output_dir(&file.join("sub")).is_err());
/// ```
pub fn prepare_output_dir(dir: &Path) -> Result<(), WriteError> {
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    if dir.exists() && !dir.is_dir() {
        return Err(WriteError::new(
            dir,
            "use it as the output folder",
            std::io::Error::other("it exists and is not a folder"),
        ));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| WriteError::new(dir, "create the output folder", e))?;
    let probe = dir.join(format!(".landsim-write-probe-{}", std::process::id()));
    let guard = TempPath::new(probe.clone());
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .map_err(|e| WriteError::new(dir, "write into the output folder", e))?;
    drop(guard);
    Ok(())
}

/// Makes sure the output file `path` can be written: it is not a folder, and its folder is
/// created and writable ([`prepare_output_dir`]).
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// assert!(landsim_files::prepare_output_file(&dir.path().join("r/junit.xml")).is_ok());
/// assert!(landsim_files::prepare_output_file(dir.path()).is_err());
/// ```
pub fn prepare_output_file(path: &Path) -> Result<(), WriteError> {
    if path.is_dir() || path.file_name().is_none() {
        return Err(WriteError::new(
            path,
            "write the output file",
            std::io::Error::other("it is a folder; expected a file name"),
        ));
    }
    prepare_output_dir(path.parent().unwrap_or(Path::new(".")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn dropped_without_commit_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        {
            let mut f = AtomicFile::create(&p).unwrap();
            f.write_all(b"half").unwrap();
        }
        assert!(names(dir.path()).is_empty());
    }

    #[test]
    fn failed_rename_removes_the_temp_file() {
        let dir = tempfile::tempdir().unwrap();
        // The target is a non-empty folder: the rename fails.
        let p = dir.path().join("taken");
        std::fs::create_dir(&p).unwrap();
        std::fs::write(p.join("inside"), b"").unwrap();
        let e = write_atomic(&p, b"data").unwrap_err();
        assert_eq!(e.action, "rename into place");
        assert!(e.to_string().starts_with(&p.display().to_string()), "{e}");
        assert_eq!(names(dir.path()), vec!["taken".to_string()]);
    }

    #[test]
    fn a_panic_in_the_writer_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.png");
        let r = std::panic::catch_unwind(|| {
            let _ = write_atomic_with(&p, |_| panic!("encoder bug"));
        });
        assert!(r.is_err());
        assert!(names(dir.path()).is_empty());
    }

    #[test]
    fn temp_folders_are_removed_too() {
        let dir = tempfile::tempdir().unwrap();
        let partial = dir.path().join(".data.partial");
        {
            let _g = TempPath::new(partial.clone());
            std::fs::create_dir_all(partial.join("frame_0000")).unwrap();
            std::fs::write(partial.join("frame_0000/depth.png"), b"x").unwrap();
        }
        assert!(names(dir.path()).is_empty());
    }

    #[test]
    fn output_checks_name_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("plain");
        std::fs::write(&file, b"").unwrap();
        let e = prepare_output_dir(&file.join("sub")).unwrap_err();
        assert!(e.to_string().contains("plain/sub"), "{e}");
        let e = prepare_output_dir(&file).unwrap_err();
        assert!(e.to_string().contains("is not a folder"), "{e}");
        let e = prepare_output_file(&file.join("sub/x.png")).unwrap_err();
        assert!(e.to_string().contains("plain/sub"), "{e}");
        assert_eq!(names(dir.path()), vec!["plain".to_string()]);
    }

    proptest! {
        /// Whatever is written and wherever the writer fails, an error leaves the earlier
        /// file as it was and no temporary file; success leaves exactly the new content.
        #[test]
        fn no_temp_file_after_an_error(
            chunks in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..64), 0..8),
            fail_at in proptest::option::of(0usize..8),
        ) {
            let dir = tempfile::tempdir().unwrap();
            let p = dir.path().join("out.bin");
            std::fs::write(&p, b"before").unwrap();
            let r = write_atomic_with(&p, |w| {
                for (i, c) in chunks.iter().enumerate() {
                    if fail_at == Some(i) {
                        return Err(std::io::Error::other("disk full"));
                    }
                    w.write_all(c)?;
                }
                Ok(())
            });
            prop_assert_eq!(names(dir.path()), vec!["out.bin".to_string()]);
            let now = std::fs::read(&p).unwrap();
            match fail_at.filter(|&i| i < chunks.len()) {
                Some(_) => {
                    prop_assert!(r.is_err());
                    prop_assert_eq!(now, b"before".to_vec());
                }
                None => {
                    prop_assert!(r.is_ok());
                    prop_assert_eq!(now, chunks.concat());
                }
            }
        }
    }
}
