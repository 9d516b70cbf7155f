//! Reading labelled frames and listing the frames of a dataset folder.

use super::{
    DatasetError, LabelKind, LabelledFrame, Meta, DEPTH_FILE, EXACT_MASK_FILE, META_FILE,
    WEAK_MASK_FILE,
};
use crate::io;
use std::fs;
use std::path::{Path, PathBuf};

fn shown(p: &Path) -> String {
    p.display().to_string()
}

/// The frame folders of `dir` (sub-folders holding a `depth.png` or a `meta.json`), sorted
/// by name. A folder with only one of the two is listed, so that [`read_frame`] can say
/// which file is missing.
pub fn list_frames(dir: &Path) -> Result<Vec<PathBuf>, DatasetError> {
    let entries = fs::read_dir(dir).map_err(|source| DatasetError::File {
        path: shown(dir),
        source,
    })?;
    let mut out = Vec::new();
    for e in entries {
        let e = e.map_err(|source| DatasetError::File {
            path: shown(dir),
            source,
        })?;
        let p = e.path();
        if p.is_dir() && (p.join(DEPTH_FILE).exists() || p.join(META_FILE).exists()) {
            out.push(p);
        }
    }
    if out.is_empty() {
        return Err(DatasetError::Empty { path: shown(dir) });
    }
    out.sort();
    Ok(out)
}

/// The largest `meta.json` read: 1 MiB (a frame's metadata is under 1 KiB).
pub const META_LIMIT: landsim_files::Limit =
    landsim_files::Limit::new(landsim_files::MIB, "a frame's meta.json");

/// Reads and validates the labelled frame in folder `dir`: `meta.json` within
/// [`META_LIMIT`], the PNGs within the limits of [`crate::io`].
pub fn read_frame(dir: &Path) -> Result<LabelledFrame, DatasetError> {
    let meta_path = dir.join(META_FILE);
    let depth_path = dir.join(DEPTH_FILE);
    for p in [&meta_path, &depth_path] {
        if !p.exists() {
            return Err(DatasetError::Missing { path: shown(p) });
        }
    }
    let text = landsim_files::read_text_limited(&meta_path, META_LIMIT)?;
    let meta = Meta::parse(&text, &shown(&meta_path))?;
    let img =
        io::read_depth_png(&depth_path, meta.depth_units.units_per_m()).map_err(|source| {
            DatasetError::Image {
                path: shown(&depth_path),
                source,
            }
        })?;
    let weak = dir.join(WEAK_MASK_FILE);
    let exact = dir.join(EXACT_MASK_FILE);
    let (mask_path, kind) = match (weak.exists(), exact.exists()) {
        (true, true) => return Err(DatasetError::TwoMasks { path: shown(dir) }),
        (true, false) => (Some(weak), LabelKind::Weak),
        (false, true) => (Some(exact), LabelKind::Exact),
        (false, false) => (None, LabelKind::Weak),
    };
    let floor = match &mask_path {
        Some(p) => {
            let (w, h, m) = io::read_mask_png(p).map_err(|source| DatasetError::Image {
                path: shown(p),
                source,
            })?;
            if (w, h) != (img.width, img.height) {
                return Err(DatasetError::Shape {
                    path: shown(p),
                    detail: format!(
                        "mask is {w}x{h} but {} is {}x{}",
                        shown(&depth_path),
                        img.width,
                        img.height
                    ),
                });
            }
            Some(m)
        }
        None => None,
    };
    let frame = LabelledFrame {
        name: dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        meta,
        width: img.width,
        height: img.height,
        depth: img.data,
        floor,
        label_kind: kind,
    };
    let origin = mask_path.as_deref().unwrap_or(dir);
    frame.validate(&shown(origin))?;
    Ok(frame)
}
