//! `landsim dataset`: labelled depth frames exported from the simulator in the one
//! labelled-frame format of [`detector::dataset`].
//!
//! ```text
//! OUT/
//!   frames.jsonl     one JSON line per frame: folder, intrinsics, pose, attitude, scene, seed
//!   frame_0000/      depth.png (u16 mm), floor.png (255 floor, 0 not floor, 128 unlabelled),
//!   frame_0001/      meta.json (intrinsics, pose notes and the `capture` record)
//!   ...
//! ```
//!
//! Two kinds of input ([`source`]): a dataset scene ([`scene`], `scenarios/datasets/*.toml`)
//! — the thesis's chapter-3 sets, a forward-looking camera carried by a ground robot along a
//! path — and a landing scenario (`scenarios/scenes/*.toml`), flown with its companion while
//! the down-facing camera is sampled. Labels come from the renderer's object ids
//! ([`labels`]): ground → floor, obstacles and drop-offs → not floor, nothing hit →
//! unlabelled. The same input and seed give byte-identical output. The folder is assembled
//! under a temporary name beside `OUT` and renamed into place at the end, so an interrupted
//! export never leaves a folder that looks whole.

pub mod capture;
pub mod error;
pub mod labels;
pub mod path;
pub mod scene;
pub mod source;

pub use capture::FrameRecord;
pub use error::ExportError;
pub use scene::{load_scene, parse_scene, CameraPath, DatasetScene, DatasetSceneFile};
pub use source::{open, open_file, CaptureOptions, Source};

use landsim_files::write_atomic;
use std::path::{Path, PathBuf};

/// Name of the per-frame index at the top of a dataset.
pub const INDEX_FILE: &str = "frames.jsonl";

/// What an export wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSummary {
    /// The dataset folder.
    pub out: PathBuf,
    /// Frames written per source, in order: (name, frames).
    pub per_source: Vec<(String, usize)>,
    /// All frames written.
    pub frames: usize,
}

fn write_err(path: &Path) -> impl FnOnce(std::io::Error) -> ExportError + '_ {
    move |source| ExportError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// The temporary folder an export into `out` is assembled in.
pub fn partial_dir(out: &Path) -> PathBuf {
    let name = out.file_name().map_or_else(
        || "dataset".to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    out.with_file_name(format!(".{name}.partial"))
}

/// Exports `frames` frames of every source (or each source's default when `None`) into
/// `out`; `progress` is called after every frame. An existing `out` is replaced only when
/// it is a dataset (it holds `frames.jsonl`) or empty.
pub fn export(
    sources: &[Source],
    frames: Option<usize>,
    options: &CaptureOptions,
    out: &Path,
    progress: &mut dyn FnMut(),
) -> Result<ExportSummary, ExportError> {
    if frames == Some(0) {
        return Err(ExportError::Options("--frames: expected at least 1".into()));
    }
    if !(options.flight_interval_s.is_finite() && options.flight_interval_s > 0.0) {
        return Err(ExportError::Options(format!(
            "--every {}: expected a time > 0 seconds",
            options.flight_interval_s
        )));
    }
    if out.exists() && !replaceable(out) {
        return Err(ExportError::OutputOccupied {
            path: out.to_path_buf(),
        });
    }
    let wanted: Vec<usize> = sources
        .iter()
        .map(|s| frames.unwrap_or_else(|| s.default_frames()))
        .collect();
    let total: usize = wanted.iter().sum();
    let digits = total.saturating_sub(1).to_string().len().max(4);
    let partial = partial_dir(out);
    if partial.exists() {
        std::fs::remove_dir_all(&partial).map_err(write_err(&partial))?;
    }
    // Checked writable before any frame is made; removed on every error path.
    landsim_files::prepare_output_dir(&partial).map_err(|e| ExportError::Write {
        path: e.path,
        source: e.cause,
    })?;
    let partial = landsim_files::TempPath::new(partial);
    let mut index = String::new();
    let mut per_source = Vec::new();
    let mut k = 0usize;
    for (source, &n) in sources.iter().zip(&wanted) {
        let mut sink = |frame: &sim::kinect::DepthFrame,
                        ids: &[u16],
                        ctx: &capture::FrameContext<'_>|
         -> Result<(), ExportError> {
            let name = format!("frame_{k:0digits$}");
            let (lf, record) = capture::labelled_frame(&name, frame, ids, ctx)?;
            detector::dataset::write_frame(&partial.path().join(&name), &lf)?;
            let line = serde_json::to_string(&record).map_err(|e| ExportError::Write {
                path: partial.path().join(INDEX_FILE),
                source: std::io::Error::other(e),
            })?;
            index.push_str(&line);
            index.push('\n');
            k += 1;
            progress();
            Ok(())
        };
        let got = source::produce(source, n, options, &mut sink)?;
        if got == 0 {
            return Err(ExportError::NoFrames {
                scenario: source.name().to_string(),
                min_m: source::MIN_FLIGHT_HEIGHT_M,
            });
        }
        per_source.push((source.name().to_string(), got));
    }
    let index_path = partial.path().join(INDEX_FILE);
    write_atomic(&index_path, index.as_bytes()).map_err(|e| ExportError::Write {
        path: e.path,
        source: e.cause,
    })?;
    if out.exists() {
        std::fs::remove_dir_all(out).map_err(write_err(out))?;
    }
    partial.persist(out).map_err(|e| ExportError::Write {
        path: e.path,
        source: e.cause,
    })?;
    Ok(ExportSummary {
        out: out.to_path_buf(),
        frames: k,
        per_source,
    })
}

/// Whether an existing `out` may be replaced: an empty folder or a dataset.
fn replaceable(out: &Path) -> bool {
    if !out.is_dir() {
        return false;
    }
    if out.join(INDEX_FILE).is_file() {
        return true;
    }
    std::fs::read_dir(out).is_ok_and(|mut d| d.next().is_none())
}
