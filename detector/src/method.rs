//! The method registry: every detection method by name, what it does, which view it is made
//! for and what it needs beyond the depth frame. `landsim detect`, `eval`, `sweep` and the
//! landing companion all take their methods from here, so a name means one algorithm
//! everywhere.
//!
//! | name | view | needs | what it does |
//! |---|---|---|---|
//! | `a1` | forward | calibration frame | thesis A1: fixed pitch, a reference curve calibrated once |
//! | `a2` | forward | — | thesis A2: a curve fitted per frame to the depth envelope |
//! | `a3` | forward | — | thesis A3: row-histogram roll search over ±30°, then A2 |
//! | `lz` | down | — | thesis ch. 4: roll search over ±90°, flip, then A2 |
//! | `lz-attitude` | down | attitude | `lz` with roll and pitch from the autopilot |
//! | `vdisp` | forward | — | baseline: V-disparity + Hough line |
//! | `ransac` | any | — | baseline: RANSAC plane with a depth-adaptive band |
//! | `forward-level` | forward | — | forward-view model ([`crate::forward`]), no roll search |
//! | `forward` | forward | — | forward-view model with its roll search over ±10° |
//!
//! Names used before the registry are refused with the name that replaced them
//! ([`RETIRED`]): `a2-forward` → `forward-level`, `a3-forward` → `forward`, `a2-thesis` →
//! `a2`, `a3-thesis` → `a3`.

use std::fmt;
use std::str::FromStr;

/// Which algorithm classifies the frame. [`Method::info`] says what it is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Fixed pitch: a reference curve calibrated once on a ground-only frame (thesis 3.1.1).
    A1,
    /// Pitch compensated: a curve fitted per frame to the depth envelope (thesis 3.1.2).
    A2,
    /// Pitch and roll compensated: row-histogram roll search over ±30°, then A2 (thesis's A3).
    A3,
    /// Landing zone (thesis ch. 4): roll search over ±90°, flip when the envelope rises, A2.
    Lz,
    /// Landing zone with roll and pitch from the autopilot: no search.
    LzAttitude,
    /// Baseline: V-disparity with a Hough line constrained to the thesis's angle range.
    #[serde(rename = "vdisp")]
    VDisparity,
    /// Baseline: RANSAC plane on back-projected points with a depth-adaptive band.
    Ransac,
    /// The forward-view ground model ([`crate::forward`]) without its roll search.
    ForwardLevel,
    /// The forward-view ground model ([`crate::forward`]) with its roll search.
    Forward,
}

/// Which way the camera looks in the frames a method is made for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum View {
    /// Down at the ground, as under a landing vehicle (thesis chapter 4).
    Down,
    /// Ahead or obliquely down, the floor's depth rising toward the top of the image (thesis
    /// chapter 3, a robot- or vehicle-carried camera looking ahead).
    Forward,
    /// Either: the method models a plane in any pose.
    Any,
}

impl View {
    /// `down`, `forward` or `any`.
    pub fn name(self) -> &'static str {
        match self {
            View::Down => "down",
            View::Forward => "forward",
            View::Any => "any",
        }
    }
}

/// One entry of the registry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MethodInfo {
    /// The method.
    pub method: Method,
    /// The name every command and file uses.
    pub name: &'static str,
    /// One line: what it does.
    pub description: &'static str,
    /// The view it is made for.
    pub view: View,
    /// Its ground model admits a camera looking straight down (V-disparity's line constraint
    /// and the forward-view model's slope range exclude it).
    pub models_down_view: bool,
    /// It needs the vehicle's roll and pitch at capture ([`crate::Detector::detect_with_attitude`]).
    pub needs_attitude: bool,
    /// It needs a reference curve from a ground-only frame ([`crate::DetectorConfig::calibration`]).
    pub needs_calibration: bool,
    /// It uses a camera height prior when one is given ([`crate::Detector::set_camera_height_m`]).
    pub uses_height_prior: bool,
    /// It looks for a landing point ([`crate::DetectionResult::landing_point`]).
    pub finds_landing_point: bool,
}

const fn entry(
    method: Method,
    name: &'static str,
    view: View,
    description: &'static str,
) -> MethodInfo {
    let forward_model = matches!(method, Method::Forward | Method::ForwardLevel);
    MethodInfo {
        method,
        name,
        description,
        view,
        models_down_view: !forward_model && !matches!(method, Method::VDisparity),
        needs_attitude: matches!(method, Method::LzAttitude),
        needs_calibration: matches!(method, Method::A1),
        uses_height_prior: !forward_model,
        finds_landing_point: !forward_model,
    }
}

/// Every method, in the order of the comparison tables.
pub const REGISTRY: [MethodInfo; 9] = [
    entry(
        Method::A1,
        "a1",
        View::Forward,
        "thesis A1, fixed pitch: a reference curve calibrated once on a ground-only frame",
    ),
    entry(
        Method::A2,
        "a2",
        View::Forward,
        "thesis A2, pitch compensated: a curve fitted per frame to the depth envelope after the exclusion rules",
    ),
    entry(
        Method::A3,
        "a3",
        View::Forward,
        "thesis A3, pitch and roll compensated: row-histogram roll search over ±30°, then A2",
    ),
    entry(
        Method::Lz,
        "lz",
        View::Down,
        "thesis chapter 4, landing zone: roll search over ±90°, flip when the envelope rises, then A2",
    ),
    entry(
        Method::LzAttitude,
        "lz-attitude",
        View::Down,
        "lz with the rotation and flip taken from the autopilot's roll and pitch (no search)",
    ),
    entry(
        Method::VDisparity,
        "vdisp",
        View::Forward,
        "baseline: V-disparity with a Hough line in [−60°, −30°]",
    ),
    entry(
        Method::Ransac,
        "ransac",
        View::Any,
        "baseline: RANSAC plane on back-projected points with a depth-adaptive band",
    ),
    entry(
        Method::ForwardLevel,
        "forward-level",
        View::Forward,
        "forward-view model: a line in inverse depth fitted to the floor's rows, camera taken as not rolled",
    ),
    entry(
        Method::Forward,
        "forward",
        View::Forward,
        "forward-view model with its roll search over ±10° (the best on the real frames)",
    ),
];

/// Names used before the registry, with the name that replaced them.
pub const RETIRED: [(&str, &str); 4] = [
    ("a2-forward", "forward-level"),
    ("a3-forward", "forward"),
    ("a2-thesis", "a2"),
    ("a3-thesis", "a3"),
];

/// A name that is no method.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MethodError {
    /// Not a method name.
    #[error("unknown method `{0}` (known: {known})", known = Method::names().join(", "))]
    Unknown(String),
    /// A name used before the registry.
    #[error("method `{old}` is now called `{new}`", old = .0, new = .1)]
    Retired(String, &'static str),
}

impl Method {
    /// All methods, in the order of [`REGISTRY`].
    pub const ALL: [Method; 9] = {
        let mut all = [Method::A1; 9];
        let mut i = 0;
        while i < REGISTRY.len() {
            all[i] = REGISTRY[i].method;
            i += 1;
        }
        all
    };

    /// The registry's entry.
    pub fn info(self) -> &'static MethodInfo {
        // The registry lists the methods in declaration order (tested).
        &REGISTRY[self as usize]
    }

    /// The name (`a1`, `a2`, `a3`, `lz`, `lz-attitude`, `vdisp`, `ransac`, `forward-level`,
    /// `forward`).
    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// Every name, in registry order.
    pub fn names() -> Vec<&'static str> {
        REGISTRY.iter().map(|e| e.name).collect()
    }

    /// Whether the method runs on the forward-view model of [`crate::forward`].
    pub fn is_forward_model(self) -> bool {
        matches!(self, Method::Forward | Method::ForwardLevel)
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = MethodError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if let Some(e) = REGISTRY.iter().find(|e| e.name == s) {
            return Ok(e.method);
        }
        match RETIRED.iter().find(|(old, _)| *old == s) {
            Some((old, new)) => Err(MethodError::Retired(old.to_string(), new)),
            None => Err(MethodError::Unknown(s.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_has_one_entry_and_its_name_round_trips() {
        for (i, e) in REGISTRY.iter().enumerate() {
            assert_eq!(e.method as usize, i);
        }
        for m in Method::ALL {
            assert_eq!(REGISTRY.iter().filter(|e| e.method == m).count(), 1);
            assert_eq!(m.info().method, m);
            assert_eq!(m.name().parse::<Method>(), Ok(m));
            // The serialised name is the registry's name.
            assert_eq!(
                serde_json::to_value(m).unwrap(),
                serde_json::Value::String(m.name().to_string())
            );
        }
        let mut names = Method::names();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), REGISTRY.len());
    }

    #[test]
    fn a3_is_the_thesis_a3_and_retired_names_say_the_new_one() {
        assert_eq!("a3".parse::<Method>(), Ok(Method::A3));
        for (old, new) in RETIRED {
            let e = old.parse::<Method>().unwrap_err();
            assert_eq!(e, MethodError::Retired(old.to_string(), new));
            assert!(e.to_string().contains(&format!("`{new}`")), "{e}");
            assert!(new.parse::<Method>().is_ok());
            assert!(!Method::names().contains(&old));
        }
        let e = "a9".parse::<Method>().unwrap_err();
        assert!(e.to_string().contains("forward-level"), "{e}");
    }

    #[test]
    fn needs_follow_the_algorithms() {
        assert!(Method::LzAttitude.info().needs_attitude);
        assert!(Method::A1.info().needs_calibration);
        let needy: Vec<_> = Method::ALL
            .into_iter()
            .filter(|m| m.info().needs_attitude || m.info().needs_calibration)
            .collect();
        assert_eq!(needy, [Method::A1, Method::LzAttitude]);
        assert_eq!(Method::Lz.info().view, View::Down);
        assert_eq!(Method::Forward.info().view, View::Forward);
        assert!(!Method::Forward.info().uses_height_prior);
        let down: Vec<_> = Method::ALL
            .into_iter()
            .filter(|m| m.info().models_down_view)
            .collect();
        assert_eq!(
            down,
            [
                Method::A1,
                Method::A2,
                Method::A3,
                Method::Lz,
                Method::LzAttitude,
                Method::Ransac
            ]
        );
    }

    proptest::proptest! {
        #[test]
        fn any_name_parses_to_its_entry_or_a_named_error(s in "[a-z0-9-]{0,16}") {
            match s.parse::<Method>() {
                Ok(m) => proptest::prop_assert_eq!(m.name(), s.as_str()),
                Err(e) => {
                    let named = e.to_string().contains(&format!("`{s}`"));
                    proptest::prop_assert!(named);
                }
            }
        }
    }
}
