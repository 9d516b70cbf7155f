//! The labelled-frame format: one folder per frame, the layout of `../shared/realdata/` and
//! of what `landsim dataset` writes.
//!
//! ```text
//! FRAME/
//!   depth.png        16-bit grayscale, millimetres, 0 = no reading          (required)
//!   meta.json        intrinsics, sensor, source, licence, pose notes        (required)
//!   floor_weak.png   8-bit grayscale: 255 floor, 0 not floor, 128 unlabelled (weak label)
//!   floor.png        the same, for exact labels (e.g. rendered by the simulator)
//!   rgb.png          optional colour image (not read by the evaluation)
//! ```
//!
//! At most one of `floor.png` / `floor_weak.png` may be present. A frame without a floor
//! mask is a *negative*: its `expect` note in `meta.json` says what a detector must not
//! conclude (see [`Expect`]). Every error names the file it is about; unknown `meta.json`
//! fields are rejected with their line and column, as for scenario files.
//!
//! ```
//! use detector::dataset::{Meta, LabelledFrame, write_frame, read_frame};
//! use detector::Intrinsics;
//! let dir = tempfile::tempdir().unwrap();
//! let frame = LabelledFrame::new(
//!     Meta::new(Intrinsics::kinect_scaled(4, 2)),
//!     4, 2, vec![1000; 8], Some(vec![255, 255, 0, 0, 255, 255, 0, 0]),
//! ).unwrap();
//! write_frame(&dir.path().join("f"), &frame).unwrap();
//! let back = read_frame(&dir.path().join("f")).unwrap();
//! assert_eq!(back.depth, frame.depth);
//! assert_eq!(back.floor, frame.floor);
//! ```

mod error;
mod meta;
mod read;
mod write;

pub use error::DatasetError;
pub use meta::{Capture, DepthUnits, Expect, Meta};
pub use read::{list_frames, read_frame};
pub use write::write_frame;

use crate::mask::{GROUND, OBSTACLE, UNKNOWN};

/// File name of the depth image.
pub const DEPTH_FILE: &str = "depth.png";
/// File name of the metadata.
pub const META_FILE: &str = "meta.json";
/// File name of a weak (hand-seeded plane-fit) floor mask.
pub const WEAK_MASK_FILE: &str = "floor_weak.png";
/// File name of an exact floor mask.
pub const EXACT_MASK_FILE: &str = "floor.png";
/// Mask byte of a floor pixel.
pub const MASK_FLOOR: u8 = 255;
/// Mask byte of a labelled non-floor pixel.
pub const MASK_NOT_FLOOR: u8 = 0;
/// Mask byte of an unlabelled pixel (not scored).
pub const MASK_UNLABELLED: u8 = 128;

/// Which kind of floor label a frame carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LabelKind {
    /// `floor_weak.png`: a plane fit seeded by hand, not ground truth.
    Weak,
    /// `floor.png`: exact (e.g. rendered).
    Exact,
}

/// One labelled frame in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledFrame {
    /// Folder name (empty for a frame built in memory).
    pub name: String,
    /// The metadata.
    pub meta: Meta,
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Depth, mm, row-major, 0 = no reading.
    pub depth: Vec<u16>,
    /// Floor mask bytes ([`MASK_FLOOR`], [`MASK_NOT_FLOOR`], [`MASK_UNLABELLED`]), if any.
    pub floor: Option<Vec<u8>>,
    /// Whether the mask is weak or exact (meaningful only with `floor`).
    pub label_kind: LabelKind,
}

impl LabelledFrame {
    /// A frame built in memory (e.g. by the simulator); validated like a read one. Its mask,
    /// when given, is taken as exact.
    pub fn new(
        meta: Meta,
        width: usize,
        height: usize,
        depth: Vec<u16>,
        floor: Option<Vec<u8>>,
    ) -> Result<Self, DatasetError> {
        let f = Self {
            name: String::new(),
            meta,
            width,
            height,
            depth,
            floor,
            label_kind: LabelKind::Exact,
        };
        f.validate("<memory>")?;
        Ok(f)
    }

    /// Checks sizes, mask values, intrinsics and that a frame without a mask has an
    /// expectation. `origin` names the frame in errors.
    pub fn validate(&self, origin: &str) -> Result<(), DatasetError> {
        let n = self.width.saturating_mul(self.height);
        if self.width == 0 || self.height == 0 || self.depth.len() != n {
            return Err(DatasetError::Shape {
                path: origin.to_string(),
                detail: format!(
                    "depth holds {} values for {}x{}",
                    self.depth.len(),
                    self.width,
                    self.height
                ),
            });
        }
        self.meta.validate(origin)?;
        match &self.floor {
            Some(m) => {
                if m.len() != n {
                    return Err(DatasetError::Shape {
                        path: origin.to_string(),
                        detail: format!(
                            "mask holds {} values, depth is {}x{}",
                            m.len(),
                            self.width,
                            self.height
                        ),
                    });
                }
                if let Some((i, &b)) = m
                    .iter()
                    .enumerate()
                    .find(|(_, &b)| b != MASK_FLOOR && b != MASK_NOT_FLOOR && b != MASK_UNLABELLED)
                {
                    return Err(DatasetError::MaskValue {
                        path: origin.to_string(),
                        value: b,
                        u: i % self.width,
                        v: i / self.width,
                    });
                }
            }
            None => {
                if self.meta.expect.is_none() {
                    return Err(DatasetError::NoLabel {
                        path: origin.to_string(),
                    });
                }
            }
        }
        Ok(())
    }

    /// The floor mask as detector classes for scoring: floor → [`GROUND`], not floor →
    /// [`OBSTACLE`], unlabelled pixels and pixels without a depth reading → [`UNKNOWN`]
    /// (not scored). `None` without a mask.
    pub fn label_classes(&self) -> Option<Vec<u8>> {
        let m = self.floor.as_ref()?;
        Some(
            m.iter()
                .zip(&self.depth)
                .map(|(&l, &d)| match (d, l) {
                    (0, _) => UNKNOWN,
                    (_, MASK_FLOOR) => GROUND,
                    (_, MASK_NOT_FLOOR) => OBSTACLE,
                    _ => UNKNOWN,
                })
                .collect(),
        )
    }

    /// Number of labelled floor pixels with a reading.
    pub fn floor_pixels(&self) -> usize {
        match &self.floor {
            Some(m) => m
                .iter()
                .zip(&self.depth)
                .filter(|(&l, &d)| l == MASK_FLOOR && d != 0)
                .count(),
            None => 0,
        }
    }

    /// The vehicle's attitude at the shutter from the capture record (roll right side down,
    /// pitch nose up, as `lz-attitude` takes it), if the frame carries one.
    pub fn vehicle_attitude(&self) -> Option<crate::Attitude> {
        let a = self.meta.capture.as_ref()?.vehicle_attitude_rpy_deg?;
        Some(crate::Attitude::from_degrees(a[0], a[1]))
    }
}
