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
/// let c: sim::kinect::KinectConfig = toml::from_str("width = 320\nheight = 240").unwrap();
/// c.validate().unwrap();
/// // Without fx/fy the Kinect's 580 px focal length follows the width: 290 px at 320 × 240.
/// assert_eq!(c.intrinsics().fx, 290.0);
/// assert_eq!(c.intrinsics().cx, 159.5);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KinectConfig {
    /// Image width, pixels (default 640).
    pub width: u32,
    /// Image height, pixels (default 480).
    pub height: u32,
    /// Focal length x, pixels; `None` = the Kinect's 580 px at 640 px scaled with `width`
    /// (290 at 320 × 240, see [`KinectConfig::intrinsics`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fx: Option<f64>,
    /// Focal length y, pixels; `None` = `fx` when given (square pixels) or the default scaled
    /// with `width`. Giving only one of fx/fy is an error when the image is not 4:3.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fy: Option<f64>,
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
            width: DEFAULT_WIDTH_PX,
            height: DEFAULT_HEIGHT_PX,
            fx: None,
            fy: None,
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

/// Image width of the Kinect v1 depth stream, pixels.
pub const DEFAULT_WIDTH_PX: u32 = 640;
/// Image height of the Kinect v1 depth stream, pixels.
pub const DEFAULT_HEIGHT_PX: u32 = 480;
/// Focal length of the Kinect v1 depth camera at [`DEFAULT_WIDTH_PX`], pixels (the usual
/// calibration figure, ≈ 58.5° horizontal field of view).
pub const DEFAULT_FOCAL_PX: f64 = 580.0;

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

    /// The focal lengths (fx, fy) in pixels: as given; a missing one equals the other
    /// (square pixels, allowed only at the default 4:3 aspect, see [`KinectConfig::validate`]);
    /// neither given = [`DEFAULT_FOCAL_PX`] × `width` / [`DEFAULT_WIDTH_PX`], the Kinect's
    /// field of view kept at any resolution.
    pub fn focal_px(&self) -> (f64, f64) {
        let scaled = DEFAULT_FOCAL_PX * f64::from(self.width) / f64::from(DEFAULT_WIDTH_PX);
        match (self.fx, self.fy) {
            (Some(fx), Some(fy)) => (fx, fy),
            (Some(f), None) | (None, Some(f)) => (f, f),
            (None, None) => (scaled, scaled),
        }
    }

    /// Resolved intrinsics (focal lengths from [`KinectConfig::focal_px`], principal point
    /// defaulted to the image centre).
    pub fn intrinsics(&self) -> Intrinsics {
        let (fx, fy) = self.focal_px();
        Intrinsics {
            fx,
            fy,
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
            if let Some(v) = v {
                crate::limits::FOCAL_PX
                    .check(v)
                    .map_err(|message| err(field, message))?;
            }
        }
        let default_aspect = u64::from(self.width) * u64::from(DEFAULT_HEIGHT_PX)
            == u64::from(self.height) * u64::from(DEFAULT_WIDTH_PX);
        if !default_aspect {
            let (given, missing) = match (self.fx, self.fy) {
                (Some(_), None) => ("fx", "fy"),
                (None, Some(_)) => ("fy", "fx"),
                _ => ("", ""),
            };
            if !given.is_empty() {
                return Err(err(
                    given,
                    format!(
                        "given without {missing}: a {}×{} image is not {DEFAULT_WIDTH_PX}:{DEFAULT_HEIGHT_PX}, \
                         so {missing} cannot be taken equal to {given}; give both fx and fy, or neither \
                         (then both are {DEFAULT_FOCAL_PX} px scaled with the width)",
                        self.width, self.height
                    ),
                ));
            }
        }
        let (fx, fy) = self.focal_px();
        for (field, v) in [("fx", fx), ("fy", fy)] {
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn sized(width: u32, height: u32, fx: Option<f64>, fy: Option<f64>) -> KinectConfig {
        KinectConfig {
            width,
            height,
            fx,
            fy,
            ..KinectConfig::default()
        }
    }

    #[test]
    fn the_default_focal_length_follows_the_width() {
        assert_eq!(KinectConfig::default().focal_px(), (580.0, 580.0));
        assert_eq!(sized(320, 240, None, None).focal_px(), (290.0, 290.0));
        assert_eq!(sized(1280, 960, None, None).focal_px(), (1160.0, 1160.0));
        // Another aspect keeps the horizontal field of view and square pixels.
        assert_eq!(sized(640, 360, None, None).focal_px(), (580.0, 580.0));
        let c = sized(320, 240, None, None);
        c.validate().unwrap();
        assert_eq!(c.intrinsics().fx, 290.0);
        assert_eq!(c.intrinsics().cy, 119.5);
    }

    #[test]
    fn given_focal_lengths_win_and_one_stands_for_both_at_4_to_3() {
        assert_eq!(
            sized(320, 240, Some(300.0), Some(310.0)).focal_px(),
            (300.0, 310.0)
        );
        let c = sized(320, 240, Some(300.0), None);
        c.validate().unwrap();
        assert_eq!(c.focal_px(), (300.0, 300.0));
        assert_eq!(
            sized(320, 240, None, Some(280.0)).focal_px(),
            (280.0, 280.0)
        );
    }

    #[test]
    fn one_focal_length_at_another_aspect_is_an_error_naming_it() {
        let e = sized(640, 360, Some(500.0), None).validate().unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("fx: given without fy"), "{text}");
        assert!(text.contains("640×360"), "{text}");
        let e = sized(320, 200, None, Some(300.0)).validate().unwrap_err();
        assert!(e.to_string().starts_with("fy: given without fx"), "{e}");
        // Both, or neither, are fine at any aspect.
        sized(640, 360, Some(500.0), Some(500.0))
            .validate()
            .unwrap();
        sized(640, 360, None, None).validate().unwrap();
    }

    #[test]
    fn a_scaled_focal_length_out_of_range_is_refused() {
        // 1 px wide: 0.906 px focal length is still in range; a non-finite given one is not.
        sized(1, 1, None, None).validate().unwrap();
        let e = sized(320, 240, Some(f64::NAN), None)
            .validate()
            .unwrap_err();
        assert!(e.to_string().starts_with("fx: expected a value in"), "{e}");
    }

    proptest! {
        #[test]
        fn resolution_without_focal_lengths_keeps_the_field_of_view(
            width in 1u32..=4096, height in 1u32..=4096,
        ) {
            let c = sized(width, height, None, None);
            prop_assert!(c.validate().is_ok());
            let (fx, fy) = c.focal_px();
            prop_assert_eq!(fx, fy);
            // Half the horizontal field of view, atan((w/2)/fx), is the Kinect's at any width.
            let half = (0.5 * f64::from(width) / fx).atan();
            let kinect = (0.5 * 640.0 / 580.0f64).atan();
            prop_assert!((half - kinect).abs() < 1e-12);
        }

        #[test]
        fn a_single_focal_length_is_accepted_exactly_at_4_to_3(
            width in 1u32..=4096, height in 1u32..=4096, f in -10.0f64..2e5, which in 0u8..2,
        ) {
            let (fx, fy) = if which == 0 { (Some(f), None) } else { (None, Some(f)) };
            let c = sized(width, height, fx, fy);
            let four_three = u64::from(width) * 3 == u64::from(height) * 4;
            let in_range = crate::limits::FOCAL_PX.contains(f);
            match c.validate() {
                Ok(()) => {
                    prop_assert!(four_three && in_range);
                    prop_assert_eq!(c.focal_px(), (f, f));
                }
                Err(e) => {
                    prop_assert!(!four_three || !in_range, "{e}");
                    let field = if which == 0 { "fx" } else { "fy" };
                    prop_assert!(e.to_string().starts_with(field), "{e}");
                }
            }
        }
    }
}
