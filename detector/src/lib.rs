//! # detector — ground-plane and landing-zone detection on depth frames
//!
//! A pure library: it knows nothing of the simulator or MAVLink and runs on simulated and
//! real recorded frames alike. It implements chapters 3 and 4 of
//! `../shared/reference/ground-plane-detection-thesis.txt`:
//!
//! - [`Method::A1`] fixed pitch ([`a1`]), [`Method::A2`] pitch compensated ([`a2`],
//!   [`envelope`], [`exclusion`], [`curve`]), [`Method::A3`] pitch and roll compensated
//!   ([`a3`], [`roll`], [`rotate`]);
//! - [`Method::Lz`] the landing-zone variant for a down-facing camera and
//!   [`Method::LzAttitude`], the same with roll and pitch from the autopilot ([`lz`]);
//! - baselines [`Method::VDisparity`] ([`vdisparity`]) and [`Method::Ransac`] ([`ransac`]);
//! - the camera height prior that keeps an elevated surface from being taken for the ground
//!   ([`prior`]);
//! - the verdict with an obstacle size filter ([`verdict`]) and the best landing point
//!   ([`landing_point`]); evaluation against labels ([`eval`]); PNG input/output ([`io`]);
//!   geometry-built test frames ([`synth`]).
//!
//! ```
//! use detector::{Detector, DetectorConfig, DepthFrame, Intrinsics, Verdict};
//! use detector::synth::{Scene, CameraPose};
//! let frame = Scene::new(CameraPose::down_facing(2.0, 0.0, 0.0)).render_kinect(640, 480, 1);
//! let view = DepthFrame::new(&frame.depth, 640, 480, Intrinsics::kinect_640x480()).unwrap();
//! let mut det = Detector::new(DetectorConfig::default()).unwrap();
//! assert_eq!(det.detect(&view).verdict, Verdict::Safe);
//! ```

#![warn(missing_docs)]

pub mod a1;
pub mod a2;
pub mod a3;
pub mod classify;
pub mod config;
pub mod curve;
pub mod dataset;
mod detector;
pub mod envelope;
pub mod eval;
pub mod exclusion;
pub mod forward;
pub mod frame;
pub mod io;
pub mod landing_point;
pub mod lz;
pub mod map;
pub mod mask;
pub mod method;
pub mod prior;
pub mod ransac;
pub mod realeval;
pub mod report;
pub mod result;
pub mod roll;
pub mod rotate;
pub mod scenes;
pub mod synth;
pub mod vdisparity;
pub mod verdict;

pub use config::{Attitude, DetectorConfig, Threshold, THESIS_LANDING_DISC_RADIUS_M};
pub use curve::GroundCurve;
pub use detector::{ConfigError, Detector};
pub use frame::{DepthFrame, FrameError, Intrinsics};
pub use landing_point::LandingPoint;
pub use method::{Method, MethodError, MethodInfo, View};
pub use result::DetectionResult;
pub use verdict::{Reason, Verdict};
