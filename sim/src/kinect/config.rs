//! [`KinectConfig`]: camera, mount, error model and frame faults, as a scenario writes them.

use serde::{Deserialize, Serialize};

use super::camera::{Intrinsics, Mount};
use super::error_model::ErrorModel;
use super::faults::FrameFaults;
use super::KinectError;

/// Full configuration of the emulated Kinect v1. `Default` is the real sensor with every
/// error source on; [`KinectConfig::ideal`] is the same camera giving clean depth.
///
/// ```
/// let c: sim::kinect::KinectConfig = toml::from_str("width = 320\nheight = 240\nfx = 290.0\nfy = 290.0").unwrap();
/// c.validate().unwrap();
/// assert_eq!(c.intrinsics().cx, 159.5);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KinectConfig {
    /// Image width, pixels (default 640).
    pub width: u32,
    /// Image height, pixels (default 480).
    pub height: u32,
    /// Focal length x, pixels (default 580).
    pub fx: f64,
    /// Focal length y, pixels (default 580).
    pub fy: f64,
    /// Principal point x, pixels; `None` = image centre, (width − 1)/2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cx: Option<f64>,
    /// Principal point y, pixels; `None` = image centre, (height − 1)/2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cy: Option<f64>,
    /// Frame rate, Hz (default 30).
    pub rate_hz: f64,
    /// Projector–camera baseline, metres (default 0.075): sets the disparity lattice and the
    /// projector position for shadows.
    pub baseline_m: f64,
    /// Where the camera sits on the body.
    pub mount: Mount,
    /// Per-pixel error model.
    pub errors: ErrorModel,
    /// Frame-level delivery faults.
    pub faults: FrameFaults,
}

impl Default for KinectConfig {
    fn default() -> Self {
        KinectConfig {
            width: 640,
            height: 480,
            fx: 580.0,
            fy: 580.0,
            cx: None,
            cy: None,
            rate_hz: 30.0,
            baseline_m: 0.075,
            mount: Mount::default(),
            errors: ErrorModel::default(),
            faults: FrameFaults::default(),
        }
    }
}

fn err(field: &str, message: impl Into<String>) -> KinectError {
    KinectError::Config {
        field: field.to_string(),
        message: message.into(),
    }
}

fn positive(field: &str, v: f64) -> Result<(), KinectError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(err(field, "expected a value > 0"))
    }
}

impl KinectConfig {
    /// The same camera and mount with every error source and fault switched off.
    pub fn ideal() -> Self {
        KinectConfig::default().into_ideal()
    }

    /// This configuration with every error source and fault switched off.
    pub fn into_ideal(mut self) -> Self {
        self.errors = ErrorModel::off();
        self.faults = FrameFaults::off();
        self
    }

    /// Resolved intrinsics (principal point defaulted to the image centre).
    pub fn intrinsics(&self) -> Intrinsics {
        Intrinsics {
            fx: self.fx,
            fy: self.fy,
            cx: self.cx.unwrap_or(0.5 * (self.width as f64 - 1.0)),
            cy: self.cy.unwrap_or(0.5 * (self.height as f64 - 1.0)),
        }
    }

    /// Checks the meaning of every field; the error names the first offending field.
    pub fn validate(&self) -> Result<(), KinectError> {
        if self.width == 0 || self.width > 4096 {
            return Err(err("width", "expected 1..=4096 pixels"));
        }
        if self.height == 0 || self.height > 4096 {
            return Err(err("height", "expected 1..=4096 pixels"));
        }
        for (field, v) in [("fx", self.fx), ("fy", self.fy)] {
            crate::limits::FOCAL_PX
                .check(v)
                .map_err(|message| err(field, message))?;
        }
        let k = self.intrinsics();
        if !k.cx.is_finite() || k.cx < 0.0 || k.cx > self.width as f64 - 1.0 {
            return Err(err(
                "cx",
                format!("expected a value within the image, 0..={}", self.width - 1),
            ));
        }
        if !k.cy.is_finite() || k.cy < 0.0 || k.cy > self.height as f64 - 1.0 {
            return Err(err(
                "cy",
                format!("expected a value within the image, 0..={}", self.height - 1),
            ));
        }
        positive("rate_hz", self.rate_hz)?;
        if self.rate_hz > 1000.0 {
            return Err(err("rate_hz", "expected at most 1000 Hz"));
        }
        positive("baseline_m", self.baseline_m)?;
        if self.baseline_m > 1.0 {
            return Err(err(
                "baseline_m",
                "expected at most 1 m (the Kinect's is 0.075 m)",
            ));
        }
        let p = self.mount.position_m;
        if p.iter().any(|v| !v.is_finite()) {
            return Err(err("mount.position_m", "expected finite numbers"));
        }
        let dist = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        if dist > 0.5 {
            return Err(err(
                "mount.position_m",
                format!("camera {dist:.2} m from the body origin; expected within 0.5 m of it"),
            ));
        }
        if self
            .mount
            .rpy_deg
            .iter()
            .any(|v| !v.is_finite() || v.abs() > 360.0)
        {
            return Err(err("mount.rpy_deg", "expected finite angles within ±360°"));
        }
        self.errors.validate()?;
        self.faults.validate()?;
        Ok(())
    }
}
