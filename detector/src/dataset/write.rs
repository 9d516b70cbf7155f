//! Writing a labelled frame (what `landsim dataset` uses).

use super::{
    DatasetError, LabelKind, LabelledFrame, DEPTH_FILE, EXACT_MASK_FILE, META_FILE, WEAK_MASK_FILE,
};
use crate::io;
use std::fs;
use std::path::Path;

/// Writes `frame` into folder `dir` (created if needed): `depth.png` in the frame's depth
/// units, `meta.json`, and the mask as `floor.png` (exact) or `floor_weak.png` (weak). Each
/// file is written to a temporary name and renamed.
pub fn write_frame(dir: &Path, frame: &LabelledFrame) -> Result<(), DatasetError> {
    frame.validate(&dir.display().to_string())?;
    fs::create_dir_all(dir).map_err(|source| DatasetError::File {
        path: dir.display().to_string(),
        source,
    })?;
    let depth_path = dir.join(DEPTH_FILE);
    let k = frame.meta.depth_units.units_per_m() / 1000.0;
    let raw: Vec<u16> = frame
        .depth
        .iter()
        .map(|&d| (f64::from(d) * k).round().min(65535.0) as u16)
        .collect();
    io::write_depth_png(&depth_path, frame.width, frame.height, &raw).map_err(|source| {
        DatasetError::Image {
            path: depth_path.display().to_string(),
            source,
        }
    })?;
    if let Some(m) = &frame.floor {
        let name = match frame.label_kind {
            LabelKind::Exact => EXACT_MASK_FILE,
            LabelKind::Weak => WEAK_MASK_FILE,
        };
        let p = dir.join(name);
        io::write_mask_png(&p, frame.width, frame.height, m).map_err(|source| {
            DatasetError::Image {
                path: p.display().to_string(),
                source,
            }
        })?;
    }
    let meta_path = dir.join(META_FILE);
    let err = |source| DatasetError::File {
        path: meta_path.display().to_string(),
        source,
    };
    let text =
        serde_json::to_string_pretty(&frame.meta).map_err(|e| err(std::io::Error::other(e)))?;
    landsim_files::write_atomic(&meta_path, (text + "\n").as_bytes())?;
    Ok(())
}
