//! Shared helpers of the integration tests.
#![allow(dead_code)]

use detector::eval::Confusion;
use detector::scenes::NamedScene;
use detector::synth::SynthFrame;
use detector::{DepthFrame, DetectionResult, Detector, DetectorConfig, Method};

pub const W: usize = 640;
pub const H: usize = 480;

/// Renders `scene` with Kinect noise from `seed`.
pub fn render(scene: &NamedScene, seed: u64) -> SynthFrame {
    scene.scene.render_kinect(W, H, seed)
}

/// Runs `method` on a rendered frame (with the scene's attitude for lz-attitude).
pub fn detect(det: &mut Detector, scene: &NamedScene, frame: &SynthFrame) -> DetectionResult {
    let view = DepthFrame::new(&frame.depth, frame.width, frame.height, frame.intrinsics).unwrap();
    if det.config().method == Method::LzAttitude {
        det.detect_with_attitude(&view, scene.attitude).clone()
    } else {
        det.detect(&view).clone()
    }
}

/// A detector for `method` with default parameters.
pub fn detector(method: Method) -> Detector {
    Detector::new(DetectorConfig::with_method(method)).unwrap()
}

/// Confusion of a result against the frame's labels.
pub fn confusion(r: &DetectionResult, f: &SynthFrame) -> Confusion {
    Confusion::from_masks(&r.mask, &f.labels)
}
