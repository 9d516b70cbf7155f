//! Forward-view model against frames whose ground is known analytically.

use super::*;
use crate::frame::Intrinsics;
use crate::mask::{GROUND, OBSTACLE};
use crate::verdict::Verdict;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};

const W: usize = 320;
const H: usize = 240;
const SEED: u64 = 7;

/// A camera `h` m above a floor, pitched down by `pitch` and rolled by `roll` (degrees),
/// seeing the floor and, optionally, boxes: a box is (x0, x1, z0, z1, top) in floor
/// coordinates (x to the camera's right, z ahead, metres; top = height above the floor).
struct View {
    n: [f64; 3],
    h: f64,
    k: Intrinsics,
    boxes: Vec<[f64; 5]>,
}

impl View {
    fn new(h: f64, pitch: f64, roll: f64) -> Self {
        let (p, r) = (pitch.to_radians(), roll.to_radians());
        // Down in camera optical coordinates: (0, cos p, sin p) rolled about the optical axis.
        let n = [r.sin() * p.cos(), r.cos() * p.cos(), p.sin()];
        Self {
            n,
            h,
            k: Intrinsics::kinect_scaled(W, H),
            boxes: Vec::new(),
        }
    }

    /// The row angle the model should find: w is constant along rows of this angle.
    fn theta_deg(&self) -> f64 {
        (-self.n[0]).atan2(self.n[1]).to_degrees()
    }

    /// Floor-frame axes in camera coordinates: right (perpendicular to n and the optical
    /// axis's floor projection) and ahead.
    fn axes(&self) -> ([f64; 3], [f64; 3]) {
        let n = self.n;
        let z = [0.0, 0.0, 1.0];
        let d = n[2];
        let mut ahead = [z[0] - d * n[0], z[1] - d * n[1], z[2] - d * n[2]];
        let l = (ahead[0] * ahead[0] + ahead[1] * ahead[1] + ahead[2] * ahead[2]).sqrt();
        ahead.iter_mut().for_each(|a| *a /= l);
        // right = ahead × n ... chosen so that +x of the camera is roughly +right.
        let right = [
            n[1] * ahead[2] - n[2] * ahead[1],
            n[2] * ahead[0] - n[0] * ahead[2],
            n[0] * ahead[1] - n[1] * ahead[0],
        ];
        let s = if right[0] < 0.0 { -1.0 } else { 1.0 };
        (right.map(|c| c * s), ahead)
    }

    /// Depth (mm, 0 = none) of every pixel, with Kinect-like noise (σ = 1.5 mm·z²) from
    /// `seed`, capped at 8 m.
    fn render(&self, seed: u64) -> Vec<u16> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let (right, ahead) = self.axes();
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        (0..W * H)
            .map(|i| {
                let d = [
                    ((i % W) as f64 - self.k.cx) / self.k.fx,
                    ((i / W) as f64 - self.k.cy) / self.k.fy,
                    1.0,
                ];
                let nd = dot(self.n, d);
                let mut z = if nd > 0.0 { self.h / nd } else { f64::INFINITY };
                for b in &self.boxes {
                    // Top face at height b[4]: n·P = h − top.
                    if nd > 0.0 {
                        let t = (self.h - b[4]) / nd;
                        let p = d.map(|c| c * t);
                        let (x, a) = (dot(p, right), dot(p, ahead));
                        if x > b[0] && x < b[1] && a > b[2] && a < b[3] {
                            z = z.min(t);
                        }
                    }
                    // Front face at ahead = z0, between the floor and the top.
                    let da = dot(d, ahead);
                    if da > 0.0 {
                        let t = b[2] / da;
                        let p = d.map(|c| c * t);
                        let up = self.h - dot(p, self.n);
                        if dot(p, right) > b[0] && dot(p, right) < b[1] && up > 0.0 && up < b[4] {
                            z = z.min(t);
                        }
                    }
                }
                let zm = z;
                if !zm.is_finite() || zm > 8.0 {
                    return 0;
                }
                let noise: f64 = rng.random::<f64>() - 0.5;
                ((zm * 1000.0) + noise * 3.0 * 1.5 * zm * zm).round() as u16
            })
            .collect()
    }
}

fn run(view: &View, data: &[u16], roll: bool) -> (DetectionResult, Option<InversePlane>) {
    let f = DepthFrame::new(data, W, H, view.k).unwrap();
    let mut det = ForwardDetector::new(ForwardConfig::default());
    let r = det.detect(&f, &DetectorConfig::default(), roll);
    (r, det.plane)
}

/// Share of the true floor's in-range pixels called ground, and of non-floor pixels
/// called ground (`data` rendered with `seed`: the floor alone, rendered with the same
/// noise, tells which pixels see the floor).
fn rates(view: &View, data: &[u16], seed: u64, mask: &[u8]) -> (f64, f64) {
    let mut floor_only = View::new(1.0, 10.0, 0.0);
    floor_only.n = view.n;
    floor_only.h = view.h;
    let plain = floor_only.render(seed);
    let (mut fl, mut fl_ok, mut other, mut other_bad) = (0, 0, 0, 0);
    for i in 0..data.len() {
        if data[i] == 0 || data[i] > 5000 {
            continue;
        }
        let is_floor = (i32::from(data[i]) - i32::from(plain[i])).abs() <= 1;
        if is_floor {
            fl += 1;
            fl_ok += usize::from(mask[i] == GROUND);
        } else {
            other += 1;
            other_bad += usize::from(mask[i] == GROUND);
        }
    }
    (
        fl_ok as f64 / fl.max(1) as f64,
        other_bad as f64 / other.max(1) as f64,
    )
}

#[test]
fn a3_finds_roll_and_height_of_a_rolled_floor() {
    for (h, pitch, roll) in [(1.4, 25.0, 6.0), (1.0, 35.0, -9.0), (2.0, 15.0, 0.0)] {
        let v = View::new(h, pitch, roll);
        let data = v.render(SEED);
        let (r, plane) = run(&v, &data, true);
        assert!(
            (r.roll_deg - v.theta_deg()).abs() < 0.3,
            "{h} {pitch} {roll}: roll {} vs {}",
            r.roll_deg,
            v.theta_deg()
        );
        let cam = plane.and_then(|p| p.camera_plane(v.k.fx, v.k.fy)).unwrap();
        assert!((cam[3] - h).abs() < 0.02 * h, "height {} vs {h}", cam[3]);
        let (hit, _) = rates(&v, &data, SEED, &r.mask);
        assert!(hit > 0.97, "{h} {pitch} {roll}: floor recall {hit}");
        assert_eq!(r.verdict, Verdict::Safe, "{:?}", r.reason);
    }
}

#[test]
fn a2_keeps_rows_level_and_fits_an_unrolled_floor() {
    let v = View::new(1.3, 30.0, 0.0);
    let data = v.render(SEED);
    let (r, plane) = run(&v, &data, false);
    assert_eq!(r.roll_deg, 0.0);
    let cam = plane.and_then(|p| p.camera_plane(v.k.fx, v.k.fy)).unwrap();
    assert!((cam[3] - 1.3).abs() < 0.026, "height {}", cam[3]);
    assert!(rates(&v, &data, SEED, &r.mask).0 > 0.97);
}

#[test]
fn a_box_on_the_floor_is_an_obstacle_and_the_floor_around_it_ground() {
    let mut v = View::new(1.4, 30.0, -4.0);
    v.boxes.push([-0.3, 0.3, 2.0, 2.6, 0.4]);
    let data = v.render(SEED);
    let (r, _) = run(&v, &data, true);
    let (hit, false_ground) = rates(&v, &data, SEED, &r.mask);
    assert!(hit > 0.95, "floor recall {hit}");
    // The lowest δ = T·h/z ≈ 2 cm of the 40 cm front face lie inside the band by
    // construction (5 % of the face, less of the box's pixels); nothing above.
    assert!(false_ground < 0.05, "box called ground: {false_ground}");
    assert_eq!(r.verdict, Verdict::Unsafe);
    assert!(r.mask.contains(&OBSTACLE));
}

#[test]
fn a_desk_top_filling_the_middle_does_not_become_the_floor() {
    // A 0.75 m high table top under most of the view, the floor visible left and right of
    // it and in front: the table's plane has the floor's readings beyond it.
    let mut v = View::new(1.5, 40.0, 2.0);
    v.boxes.push([-0.6, 0.6, 0.9, 3.0, 0.75]);
    let data = v.render(SEED);
    let (r, plane) = run(&v, &data, true);
    let cam = plane.and_then(|p| p.camera_plane(v.k.fx, v.k.fy)).unwrap();
    assert!(
        (cam[3] - 1.5).abs() < 0.05,
        "ground at {} m, not the floor",
        cam[3]
    );
    assert_ne!(r.verdict, Verdict::Safe);
}

#[test]
fn a_wall_facing_the_camera_is_not_ground() {
    // Every pixel on a wall 2 m ahead, slightly tilted so its depth grows downward — the
    // opposite of a floor's slope.
    let k = Intrinsics::kinect_scaled(W, H);
    let data: Vec<u16> = (0..W * H)
        .map(|i| (2000.0 + 0.5 * (i / W) as f64) as u16)
        .collect();
    let f = DepthFrame::new(&data, W, H, k).unwrap();
    let mut det = ForwardDetector::new(ForwardConfig::default());
    let r = det.detect(&f, &DetectorConfig::default(), true);
    assert!(det.line.is_none(), "{:?}", det.line);
    assert_eq!(r.verdict, Verdict::Unknown);
    assert!(!r.mask.contains(&GROUND));
}

#[test]
fn slope_range_brackets_the_floors_it_admits() {
    let det = ForwardDetector::new(ForwardConfig::default());
    let fy = 525.0;
    let s = det.slope_range(fy);
    // b = cos θ/(h·f_y): 1.5 m at 20° is in, 0.1 m (too low) and 5 m at 70° (too high,
    // too steep) are out.
    let b = |h: f64, deg: f64| deg.to_radians().cos() / (h * 1000.0 * fy);
    assert!(s.contains(b(1.5, 20.0)));
    assert!(!s.contains(b(0.1, 0.0)));
    assert!(!s.contains(b(5.0, 70.0)));
}

#[test]
fn line_and_plane_forms_agree() {
    let k = Intrinsics::kinect_scaled(W, H);
    let p = InversePlane {
        alpha: -2e-7,
        beta: 1.3e-6,
        gamma: 4e-4,
    };
    let (line, map) = InverseLine::from_plane(&p, W, H, k.cx, k.cy);
    for (u, v) in [(0.0, 0.0), (100.0, 50.0), (319.0, 239.0)] {
        let via_line = line.a + line.b * map.rho(u, v);
        let direct = p.at(u - k.cx, v - k.cy);
        assert!((via_line - direct).abs() < 1e-12, "{via_line} {direct}");
    }
    let back = line.to_plane(&map, k.cx, k.cy);
    assert!((back.alpha - p.alpha).abs() < 1e-15 && (back.gamma - p.gamma).abs() < 1e-12);
}

/// Share of pixels whose class differs between two masks.
fn mask_difference(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).filter(|(x, y)| x != y).count() as f64 / a.len().max(1) as f64
}

/// The masks of the fast search ([`Speed::FAST`], the default) and of the plain one
/// ([`Speed::REFERENCE`]) on `frame`, with the roll search.
fn fast_and_reference(frame: &DepthFrame<'_>, cfg: &DetectorConfig) -> (Vec<u8>, Vec<u8>) {
    let mut fast = ForwardDetector::new(ForwardConfig::default());
    assert_eq!(fast.speed, Speed::FAST);
    let mut reference = ForwardDetector {
        speed: Speed::REFERENCE,
        ..ForwardDetector::new(ForwardConfig::default())
    };
    (
        fast.detect(frame, cfg, true).mask,
        reference.detect(frame, cfg, true).mask,
    )
}

#[test]
fn the_fast_search_gives_the_reference_masks_on_built_frames() {
    let mut boxed = View::new(1.4, 30.0, -4.0);
    boxed.boxes.push([-0.3, 0.3, 2.0, 2.6, 0.4]);
    let mut desk = View::new(1.5, 40.0, 2.0);
    desk.boxes.push([-0.6, 0.6, 0.9, 3.0, 0.75]);
    let views = [
        View::new(1.4, 25.0, 6.0),
        View::new(1.0, 35.0, -9.0),
        View::new(2.0, 15.0, 0.0),
        boxed,
        desk,
    ];
    for (i, v) in views.iter().enumerate() {
        let data = v.render(SEED + i as u64);
        let f = DepthFrame::new(&data, W, H, v.k).unwrap();
        let (fast, reference) = fast_and_reference(&f, &DetectorConfig::default());
        let d = mask_difference(&fast, &reference);
        assert!(
            d <= 0.005,
            "view {i}: masks differ in {:.3} % of pixels",
            d * 100.0
        );
    }
}

/// On the real Kinect-class frames of `../shared/realdata` (relative to the repository
/// root; where absent the test says so loudly and checks nothing), with the evaluation's
/// base threshold.
#[test]
fn the_fast_search_gives_the_reference_masks_on_the_real_frames() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/realdata");
    if !dir.is_dir() {
        eprintln!(
            "!!!!!! {} is absent: SKIPPING the fast-against-reference check on real frames !!!!!!",
            dir.display()
        );
        return;
    }
    let mut cfg = DetectorConfig::default();
    cfg.threshold.base_mm = 30.0;
    let frames = crate::dataset::list_frames(&dir).unwrap();
    assert!(!frames.is_empty());
    for path in frames {
        let frame = crate::dataset::read_frame(&path).unwrap();
        let view = DepthFrame::new(
            &frame.depth,
            frame.width,
            frame.height,
            frame.meta.intrinsics,
        )
        .unwrap();
        let (fast, reference) = fast_and_reference(&view, &cfg);
        let d = mask_difference(&fast, &reference);
        eprintln!("{}: {:.3} % of pixels differ", frame.name, d * 100.0);
        assert!(
            d <= 0.005,
            "{}: masks differ in {:.3} % of pixels",
            frame.name,
            d * 100.0
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// No frame, however odd, panics the forward model or returns a mask of the wrong size.
    #[test]
    fn arbitrary_frames_do_not_panic(
        w in 1usize..24,
        h in 1usize..24,
        seed in any::<u64>(),
        roll in any::<bool>(),
        sparse in any::<bool>(),
    ) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let data: Vec<u16> = (0..w * h)
            .map(|_| if sparse && rng.random::<bool>() { 0 } else { rng.random::<u16>() })
            .collect();
        let f = DepthFrame::new(&data, w, h, Intrinsics::kinect_scaled(w, h)).unwrap();
        let mut det = ForwardDetector::new(ForwardConfig::default());
        let r = det.detect(&f, &DetectorConfig::default(), roll);
        prop_assert_eq!(r.mask.len(), w * h);
    }
}
