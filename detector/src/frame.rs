//! A borrowed view of one depth image and the pinhole intrinsics that go with it.

use thiserror::Error;

/// Pinhole intrinsics in pixels.
///
/// ```
/// let k = detector::Intrinsics::kinect_640x480();
/// assert_eq!(k.fx, 580.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Intrinsics {
    /// Focal length along image x, pixels.
    pub fx: f64,
    /// Focal length along image y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
}

impl Intrinsics {
    /// The Kinect v1 depth camera at 640×480: f = 580 px, principal point (319.5, 239.5).
    pub fn kinect_640x480() -> Self {
        Self {
            fx: 580.0,
            fy: 580.0,
            cx: 319.5,
            cy: 239.5,
        }
    }

    /// Kinect-like intrinsics scaled to an image of `width`×`height` (f = 580 px per 640 px of
    /// width, principal point at the centre).
    pub fn kinect_scaled(width: usize, height: usize) -> Self {
        let f = 580.0 * width.max(1) as f64 / 640.0;
        Self {
            fx: f,
            fy: f,
            cx: (width.max(1) as f64 - 1.0) / 2.0,
            cy: (height.max(1) as f64 - 1.0) / 2.0,
        }
    }

    /// True when both focal lengths are finite and positive and the principal point is finite.
    pub fn is_valid(&self) -> bool {
        self.fx.is_finite()
            && self.fy.is_finite()
            && self.fx > 0.0
            && self.fy > 0.0
            && self.cx.is_finite()
            && self.cy.is_finite()
    }

    /// Back-projects pixel (`u`, `v`) at optical depth `z` to camera-frame coordinates
    /// (x right, y down, z forward), in the unit of `z`.
    pub fn back_project(&self, u: f64, v: f64, z: f64) -> [f64; 3] {
        [(u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z]
    }
}

/// What is wrong with a frame handed to [`DepthFrame::new`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FrameError {
    /// Width or height is zero.
    #[error("empty depth image ({width}x{height})")]
    Empty {
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
    },
    /// The pixel buffer length is not width × height.
    #[error("depth buffer holds {len} values but {width}x{height} needs {expected}")]
    SizeMismatch {
        /// Buffer length.
        len: usize,
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
        /// width × height.
        expected: usize,
    },
    /// Focal lengths not positive, values not finite, or the principal point more than one
    /// image size outside the image.
    #[error("invalid intrinsics: {0:?}")]
    BadIntrinsics(Intrinsics),
}

/// A borrowed row-major depth image: u16 millimetres, 0 = no reading.
///
/// ```
/// use detector::{DepthFrame, Intrinsics};
/// let data = vec![2000u16; 4 * 3];
/// let f = DepthFrame::new(&data, 4, 3, Intrinsics::kinect_scaled(4, 3)).unwrap();
/// assert_eq!(f.get(3, 2), 2000);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct DepthFrame<'a> {
    data: &'a [u16],
    width: usize,
    height: usize,
    intrinsics: Intrinsics,
}

impl<'a> DepthFrame<'a> {
    /// Wraps `data` (row-major, `width`×`height`) after checking its shape and intrinsics.
    pub fn new(
        data: &'a [u16],
        width: usize,
        height: usize,
        intrinsics: Intrinsics,
    ) -> Result<Self, FrameError> {
        if width == 0 || height == 0 {
            return Err(FrameError::Empty { width, height });
        }
        let expected = width.saturating_mul(height);
        if data.len() != expected {
            return Err(FrameError::SizeMismatch {
                len: data.len(),
                width,
                height,
                expected,
            });
        }
        let (w, h) = (width as f64, height as f64);
        let centre_ok = intrinsics.cx >= -w
            && intrinsics.cx <= 2.0 * w
            && intrinsics.cy >= -h
            && intrinsics.cy <= 2.0 * h;
        if !intrinsics.is_valid() || !centre_ok {
            return Err(FrameError::BadIntrinsics(intrinsics));
        }
        Ok(Self {
            data,
            width,
            height,
            intrinsics,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The intrinsics.
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    /// All pixels, row-major.
    pub fn data(&self) -> &'a [u16] {
        self.data
    }

    /// Row `r` (panics when `r >= height`, like slice indexing).
    pub fn row(&self, r: usize) -> &'a [u16] {
        &self.data[r * self.width..(r + 1) * self.width]
    }

    /// The depth at column `u`, row `v` (panics when out of range, like slice indexing).
    pub fn get(&self, u: usize, v: usize) -> u16 {
        self.data[v * self.width + u]
    }
}
