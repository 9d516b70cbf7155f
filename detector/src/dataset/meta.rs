//! `meta.json`: intrinsics and notes of one labelled frame.

use super::DatasetError;
use crate::frame::Intrinsics;
use crate::verdict::Verdict;

/// Unit of the values in `depth.png`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum DepthUnits {
    /// Millimetres (the Kinect/OpenNI convention).
    #[default]
    #[serde(rename = "mm")]
    Mm,
    /// 1/5000 m (TUM RGB-D's native PNGs).
    #[serde(rename = "tum5000")]
    Tum5000,
}

impl DepthUnits {
    /// PNG units per metre.
    pub fn units_per_m(self) -> f64 {
        match self {
            DepthUnits::Mm => 1000.0,
            DepthUnits::Tum5000 => 5000.0,
        }
    }
}

/// What a frame without a floor mask is judged by.
///
/// A user writes either a plain note — `"expect": "the desk top is not the floor: …"` — which
/// means the default rule *the verdict must not be `safe`*, or an object naming the verdicts
/// that fail: `"expect": {"not": ["safe"], "note": "…"}`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum Expect {
    /// A note; the rule is "not safe".
    Note(String),
    /// Verdicts that fail the frame, with an optional note.
    Rule {
        /// Verdicts that must not come out.
        not: Vec<Verdict>,
        /// Free text.
        #[serde(default)]
        note: Option<String>,
    },
}

impl Expect {
    /// The verdicts that fail the frame.
    pub fn forbidden(&self) -> Vec<Verdict> {
        match self {
            Expect::Note(_) => vec![Verdict::Safe],
            Expect::Rule { not, .. } => not.clone(),
        }
    }

    /// The note, if any.
    pub fn note(&self) -> Option<&str> {
        match self {
            Expect::Note(n) => Some(n),
            Expect::Rule { note, .. } => note.as_deref(),
        }
    }
}

/// The contents of `meta.json`. Only `intrinsics` is required; unknown fields are errors.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    /// Sensor name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<String>,
    /// Where the frame comes from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// Licence of the frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub licence: Option<String>,
    /// What the frame shows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<String>,
    /// Unit of `depth.png` (default `mm`).
    #[serde(default)]
    pub depth_units: DepthUnits,
    /// Pinhole intrinsics of the depth image, pixels.
    pub intrinsics: Intrinsics,
    /// Approximate camera height above the floor, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approx_camera_height_m: Option<f64>,
    /// Approximate pitch below the horizon, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approx_pitch_down_deg: Option<f64>,
    /// Approximate roll, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approx_roll_deg: Option<f64>,
    /// Floor pixels / all pixels in the weak mask.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floor_fraction_weak: Option<f64>,
    /// Valid readings / all pixels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub valid_fraction: Option<f64>,
    /// How the floor mask was made; `null` when the frame has none.
    #[serde(default)]
    pub floor_mask: Option<String>,
    /// What a frame without a mask is judged by.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expect: Option<Expect>,
    /// Where and how the frame was captured, for frames the simulator wrote.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capture: Option<Capture>,
}

/// The capture record of a simulated frame (`landsim dataset`): the exact pose, the attitude
/// and what makes the frame reproducible.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Capture {
    /// Name of the scene or scenario the frame comes from.
    pub scene: String,
    /// Seed of the depth camera's noise streams.
    pub seed: u64,
    /// Simulated time of the shutter, seconds.
    pub time_s: f64,
    /// Camera optical centre in the world (ENU), metres.
    pub camera_position_m: [f64; 3],
    /// Rotation optical → world as a unit quaternion [w, x, y, z].
    pub camera_orientation_wxyz: [f64; 4],
    /// Camera roll about its optical axis, degrees, positive when the image's right side
    /// goes down (0 for a camera looking straight down, where it is undefined).
    pub camera_roll_deg: f64,
    /// Camera pitch below the horizon, degrees (90 = looking straight down).
    pub camera_pitch_down_deg: f64,
    /// Vehicle attitude [roll, pitch, yaw] at the shutter, degrees, for a camera carried by
    /// the simulated quadcopter: roll right side down and pitch nose up positive (what
    /// `lz-attitude` takes), yaw counter-clockwise from world east.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_attitude_rpy_deg: Option<[f64; 3]>,
}

impl Meta {
    /// Metadata with only the intrinsics set (units mm).
    pub fn new(intrinsics: Intrinsics) -> Self {
        Self {
            sensor: None,
            source: None,
            licence: None,
            scene: None,
            depth_units: DepthUnits::Mm,
            intrinsics,
            approx_camera_height_m: None,
            approx_pitch_down_deg: None,
            approx_roll_deg: None,
            floor_fraction_weak: None,
            valid_fraction: None,
            floor_mask: None,
            expect: None,
            capture: None,
        }
    }

    /// Parses `text`, read from `path` (named in errors).
    pub fn parse(text: &str, path: &str) -> Result<Self, DatasetError> {
        let meta: Meta = serde_json::from_str(text).map_err(|e| DatasetError::Meta {
            path: path.to_string(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        meta.validate(path)?;
        Ok(meta)
    }

    /// Checks the values: intrinsics finite with positive focal lengths, pose notes finite.
    pub fn validate(&self, path: &str) -> Result<(), DatasetError> {
        let invalid = |field: &str, message: &str| DatasetError::Invalid {
            path: path.to_string(),
            field: field.to_string(),
            message: message.to_string(),
        };
        if !self.intrinsics.is_valid() {
            return Err(invalid(
                "intrinsics",
                "fx, fy must be finite and positive, cx, cy finite",
            ));
        }
        let notes = [
            ("approx_camera_height_m", self.approx_camera_height_m),
            ("approx_pitch_down_deg", self.approx_pitch_down_deg),
            ("approx_roll_deg", self.approx_roll_deg),
            ("floor_fraction_weak", self.floor_fraction_weak),
            ("valid_fraction", self.valid_fraction),
        ];
        for (field, v) in notes {
            if v.is_some_and(|x| !x.is_finite()) {
                return Err(invalid(field, "must be a finite number"));
            }
        }
        if let Some(c) = &self.capture {
            let finite = c.time_s.is_finite()
                && c.camera_roll_deg.is_finite()
                && c.camera_pitch_down_deg.is_finite()
                && c.camera_position_m.iter().all(|x| x.is_finite())
                && c.camera_orientation_wxyz.iter().all(|x| x.is_finite())
                && c.vehicle_attitude_rpy_deg
                    .is_none_or(|a| a.iter().all(|x| x.is_finite()));
            if !finite {
                return Err(invalid("capture", "every number must be finite"));
            }
        }
        if let Some(Expect::Rule { not, .. }) = &self.expect {
            if not.is_empty() {
                return Err(invalid(
                    "expect.not",
                    "list at least one verdict (safe, unsafe, unknown)",
                ));
            }
        }
        Ok(())
    }
}
