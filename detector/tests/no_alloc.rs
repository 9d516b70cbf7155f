//! The detector allocates nothing per frame once its buffers have grown to the frame size.

use detector::scenes;
use detector::{a1, DepthFrame, Detector, DetectorConfig, Method};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn steady_state_detection_does_not_allocate() {
    let ground = scenes::down_ground()
        .remove(0)
        .scene
        .render_kinect(640, 480, 1);
    let gview = DepthFrame::new(&ground.depth, 640, 480, ground.intrinsics).unwrap();
    let cal = a1::calibrate(&gview, 5000).unwrap().curve;
    let frames: Vec<_> = scenes::down_obstacles()
        .iter()
        .take(4)
        .map(|s| (s.scene.render_kinect(640, 480, 2), s.attitude))
        .collect();
    for method in Method::ALL {
        let mut cfg = DetectorConfig::with_method(method);
        cfg.calibration = Some(cal);
        let mut det = Detector::new(cfg).unwrap();
        // Warm up on every frame (buffers grow to their largest need), then count.
        for (f, a) in &frames {
            let v = DepthFrame::new(&f.depth, 640, 480, f.intrinsics).unwrap();
            det.detect(&v);
            det.detect_with_attitude(&v, *a);
        }
        let before = ALLOCS.load(Ordering::Relaxed);
        for (f, a) in &frames {
            let v = DepthFrame::new(&f.depth, 640, 480, f.intrinsics).unwrap();
            det.detect(&v);
            det.detect_with_attitude(&v, *a);
        }
        let n = ALLOCS.load(Ordering::Relaxed) - before;
        assert_eq!(n, 0, "{method}: {n} allocations in steady state");
    }
}
