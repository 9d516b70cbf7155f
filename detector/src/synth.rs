//! Test frames built from geometry: a camera over a ground plane (world z = 0, z up) with
//! boxes, cylinders, cones and pits, ray-cast per pixel, optionally with Kinect-like noise
//! (Nguyen et al. axial σ(z) = 1.2 mm + 1.9 mm·(z/m − 0.4)², disparity rounded to 1/8 px
//! with f·b = f_x·0.075 m, 0.5–5 m range, 0.3 % random dropouts) and no-reading holes.
//!
//! Labels: [`crate::mask::OBSTACLE`] where the surface hit lies more than [`LABEL_TOL_M`]
//! above (or, in a pit, below) the ground plane, [`crate::mask::GROUND`] otherwise,
//! [`crate::mask::UNKNOWN`] where there is no reading.

use crate::frame::Intrinsics;
use crate::mask::{GROUND, OBSTACLE, UNKNOWN};

/// Surfaces within this height of the ground plane are labelled ground: 3 cm, the default
/// T₀ — at 2 m the lowest 3 cm of an object's flank lie within the Kinect's noise and
/// disparity steps of the ground (σ ≈ 6 mm, 11.5 mm steps) and no threshold that keeps the
/// ground clean can separate them. A 5 cm object keeps its upper 2 cm labelled obstacle.
pub const LABEL_TOL_M: f64 = 0.03;

/// Camera position and orientation in the world (ENU, z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    /// Position, m.
    pub position: [f64; 3],
    /// Camera axes (x right, y down, z forward) as world vectors.
    pub axes: [[f64; 3]; 3],
}

fn rot_x(a: f64) -> [[f64; 3]; 3] {
    let (s, c) = a.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}

fn rot_y(a: f64) -> [[f64; 3]; 3] {
    let (s, c) = a.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

fn mat_vec(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl CameraPose {
    /// The down-facing camera under a vehicle at `height_m`, vehicle yaw 0 (nose along world
    /// +x), roll and pitch in the ArduPilot convention (roll right wing down, pitch nose up).
    /// Camera optical z = body down, x = body right, y = body backward.
    pub fn down_facing(height_m: f64, roll_rad: f64, pitch_rad: f64) -> Self {
        // Body FLU → world: pitch nose-up is a negative rotation about FLU +y.
        let rp = rot_y(-pitch_rad);
        let rr = rot_x(roll_rad);
        let body = |v: [f64; 3]| mat_vec(&rp, mat_vec(&rr, v));
        Self {
            position: [0.0, 0.0, height_m],
            axes: [
                body([0.0, -1.0, 0.0]),
                body([-1.0, 0.0, 0.0]),
                body([0.0, 0.0, -1.0]),
            ],
        }
    }

    /// A forward-looking camera at `height_m` facing world +x, pitched down by
    /// `pitch_down_rad` and rolled by `roll_rad` about its optical axis (positive turns
    /// image x toward image y).
    pub fn forward_facing(height_m: f64, pitch_down_rad: f64, roll_rad: f64) -> Self {
        let (sa, ca) = pitch_down_rad.sin_cos();
        let z = [ca, 0.0, -sa];
        let x = [0.0, -1.0, 0.0];
        let y = [-sa, 0.0, -ca];
        let (sr, cr) = roll_rad.sin_cos();
        let xr = [
            cr * x[0] + sr * y[0],
            cr * x[1] + sr * y[1],
            cr * x[2] + sr * y[2],
        ];
        let yr = [
            -sr * x[0] + cr * y[0],
            -sr * x[1] + cr * y[1],
            -sr * x[2] + cr * y[2],
        ];
        Self {
            position: [0.0, 0.0, height_m],
            axes: [xr, yr, z],
        }
    }

    /// World down expressed in camera coordinates.
    pub fn down_in_camera(&self) -> [f64; 3] {
        let d = [0.0, 0.0, -1.0];
        [
            dot(self.axes[0], d),
            dot(self.axes[1], d),
            dot(self.axes[2], d),
        ]
    }

    fn ray(&self, xc: f64, yc: f64) -> [f64; 3] {
        let a = &self.axes;
        [
            a[0][0] * xc + a[1][0] * yc + a[2][0],
            a[0][1] * xc + a[1][1] * yc + a[2][1],
            a[0][2] * xc + a[1][2] * yc + a[2][2],
        ]
    }
}

/// A solid in the scene (world coordinates, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Axis-aligned box.
    Box {
        /// Lower corner.
        min: [f64; 3],
        /// Upper corner.
        max: [f64; 3],
    },
    /// Vertical cylinder.
    Cylinder {
        /// Axis position (x, y).
        center: [f64; 2],
        /// Radius.
        radius: f64,
        /// Bottom height.
        z0: f64,
        /// Top height.
        z1: f64,
    },
    /// Upright cone standing on the ground.
    Cone {
        /// Axis position (x, y).
        center: [f64; 2],
        /// Base radius.
        radius: f64,
        /// Height.
        height: f64,
    },
    /// Rectangular pit in the ground.
    Pit {
        /// Lower corner (x, y).
        min: [f64; 2],
        /// Upper corner (x, y).
        max: [f64; 2],
        /// Depth below the ground.
        depth: f64,
    },
}

impl Shape {
    /// A box standing on the ground, centred at (`x`, `y`), `sx`×`sy` wide, `h` tall.
    pub fn block(x: f64, y: f64, sx: f64, sy: f64, h: f64) -> Self {
        Shape::Box {
            min: [x - sx / 2.0, y - sy / 2.0, 0.0],
            max: [x + sx / 2.0, y + sy / 2.0, h],
        }
    }

    /// Nearest positive ray parameter of a hit, with the hit's height.
    fn hit(&self, p: [f64; 3], d: [f64; 3]) -> Option<f64> {
        match *self {
            Shape::Box { min, max } => {
                slab(p, d, min, max).and_then(|(tn, tf)| (tn > 1e-9 && tn <= tf).then_some(tn))
            }
            Shape::Cylinder {
                center,
                radius,
                z0,
                z1,
            } => {
                let (qx, qy) = (p[0] - center[0], p[1] - center[1]);
                let mut best: Option<f64> = None;
                let a = d[0] * d[0] + d[1] * d[1];
                if a > 1e-15 {
                    let b = 2.0 * (qx * d[0] + qy * d[1]);
                    let c = qx * qx + qy * qy - radius * radius;
                    let disc = b * b - 4.0 * a * c;
                    if disc >= 0.0 {
                        let t = (-b - disc.sqrt()) / (2.0 * a);
                        let z = p[2] + t * d[2];
                        if t > 1e-9 && z >= z0 && z <= z1 {
                            best = Some(t);
                        }
                    }
                }
                for zc in [z0, z1] {
                    if d[2].abs() > 1e-15 {
                        let t = (zc - p[2]) / d[2];
                        let (x, y) = (qx + t * d[0], qy + t * d[1]);
                        if t > 1e-9
                            && x * x + y * y <= radius * radius
                            && best.is_none_or(|b| t < b)
                        {
                            best = Some(t);
                        }
                    }
                }
                best
            }
            Shape::Cone {
                center,
                radius,
                height,
            } => {
                let q = [p[0] - center[0], p[1] - center[1], p[2] - height];
                let k2 = (radius / height).powi(2);
                let a = d[0] * d[0] + d[1] * d[1] - k2 * d[2] * d[2];
                let b = 2.0 * (q[0] * d[0] + q[1] * d[1] - k2 * q[2] * d[2]);
                let c = q[0] * q[0] + q[1] * q[1] - k2 * q[2] * q[2];
                let mut roots = [f64::NAN; 2];
                if a.abs() > 1e-15 {
                    let disc = b * b - 4.0 * a * c;
                    if disc >= 0.0 {
                        let s = disc.sqrt();
                        roots = [(-b - s) / (2.0 * a), (-b + s) / (2.0 * a)];
                    }
                } else if b.abs() > 1e-15 {
                    roots[0] = -c / b;
                }
                roots
                    .into_iter()
                    .filter(|t| t.is_finite() && *t > 1e-9)
                    .filter(|t| {
                        let z = q[2] + t * d[2];
                        (-height..=0.0).contains(&z)
                    })
                    .reduce(f64::min)
            }
            Shape::Pit { .. } => None,
        }
    }
}

fn slab(p: [f64; 3], d: [f64; 3], min: [f64; 3], max: [f64; 3]) -> Option<(f64, f64)> {
    let (mut tn, mut tf) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..3 {
        if d[i].abs() < 1e-15 {
            if p[i] < min[i] || p[i] > max[i] {
                return None;
            }
        } else {
            let (a, b) = ((min[i] - p[i]) / d[i], (max[i] - p[i]) / d[i]);
            tn = tn.max(a.min(b));
            tf = tf.min(a.max(b));
        }
    }
    Some((tn, tf))
}

/// A rendered frame with its labels.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthFrame {
    /// Depth, mm, 0 = no reading.
    pub depth: Vec<u16>,
    /// Labels (mask bytes).
    pub labels: Vec<u8>,
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// Intrinsics used.
    pub intrinsics: Intrinsics,
}

/// A scene: camera, solids and image-space holes.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The camera.
    pub pose: CameraPose,
    /// The solids.
    pub shapes: Vec<Shape>,
    /// Circles (u, v, radius) in the image with no reading (e.g. a specular patch).
    pub holes: Vec<[f64; 3]>,
}

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

impl Scene {
    /// An empty scene (ground only).
    pub fn new(pose: CameraPose) -> Self {
        Self {
            pose,
            shapes: Vec::new(),
            holes: Vec::new(),
        }
    }

    /// Adds a solid.
    pub fn with(mut self, shape: Shape) -> Self {
        self.shapes.push(shape);
        self
    }

    /// Adds a no-reading circle in the image.
    pub fn with_hole(mut self, u: f64, v: f64, radius: f64) -> Self {
        self.holes.push([u, v, radius]);
        self
    }

    /// Exact optical depth (m) and label of pixel (`u`, `v`), or `None` when the ray sees
    /// nothing.
    pub fn cast(&self, k: &Intrinsics, u: f64, v: f64) -> Option<(f64, u8)> {
        let p = self.pose.position;
        let d = self.pose.ray((u - k.cx) / k.fx, (v - k.cy) / k.fy);
        let mut best: Option<(f64, u8)> = None;
        let mut take = |t: f64, label: u8| {
            if best.is_none_or(|b| t < b.0) {
                best = Some((t, label));
            }
        };
        if d[2] < -1e-12 {
            let t = -p[2] / d[2];
            let (x, y) = (p[0] + t * d[0], p[1] + t * d[1]);
            let pit = self.shapes.iter().find_map(|s| match *s {
                Shape::Pit { min, max, depth }
                    if x >= min[0] && x <= max[0] && y >= min[1] && y <= max[1] =>
                {
                    Some((min, max, depth))
                }
                _ => None,
            });
            match pit {
                None => take(t, GROUND),
                Some((min, max, depth)) => {
                    let lo = [min[0], min[1], -depth];
                    let hi = [max[0], max[1], 0.0];
                    let mut te = f64::INFINITY;
                    for i in 0..3 {
                        if d[i] > 1e-15 {
                            te = te.min((hi[i] - p[i]) / d[i]);
                        } else if d[i] < -1e-15 {
                            te = te.min((lo[i] - p[i]) / d[i]);
                        }
                    }
                    let z = p[2] + te * d[2];
                    take(te, if z < -LABEL_TOL_M { OBSTACLE } else { GROUND });
                }
            }
        }
        for s in &self.shapes {
            if let Some(t) = s.hit(p, d) {
                let z = p[2] + t * d[2];
                take(t, if z > LABEL_TOL_M { OBSTACLE } else { GROUND });
            }
        }
        best
    }

    fn render(&self, w: usize, h: usize, noise: Option<u64>) -> SynthFrame {
        let k = Intrinsics::kinect_scaled(w, h);
        let mut depth = vec![0u16; w * h];
        let mut labels = vec![UNKNOWN; w * h];
        let mut rng = Rng(noise.unwrap_or(0) ^ 0x6b69_6e65_6374);
        let fb = k.fx * 0.075;
        for v in 0..h {
            for u in 0..w {
                let i = v * w + u;
                let (uf, vf) = (u as f64, v as f64);
                if self
                    .holes
                    .iter()
                    .any(|c| (uf - c[0]).powi(2) + (vf - c[1]).powi(2) <= c[2] * c[2])
                {
                    continue;
                }
                let Some((z, label)) = self.cast(&k, uf, vf) else {
                    continue;
                };
                let z = match noise {
                    None => z,
                    Some(_) => {
                        let sigma = 0.0012 + 0.0019 * (z - 0.4).powi(2);
                        let zn = z + sigma * rng.normal();
                        let drop = rng.uniform() < 0.003;
                        if drop || zn <= 0.0 {
                            continue;
                        }
                        let disp = (fb / zn * 8.0).round() / 8.0;
                        let zq = fb / disp;
                        if !(0.5..=5.0).contains(&zq) {
                            continue;
                        }
                        zq
                    }
                };
                let mm = (z * 1000.0).round();
                if (1.0..=65535.0).contains(&mm) {
                    depth[i] = mm as u16;
                    labels[i] = label;
                }
            }
        }
        SynthFrame {
            depth,
            labels,
            width: w,
            height: h,
            intrinsics: k,
        }
    }

    /// Renders exact depth (rounded to mm), Kinect-like intrinsics scaled to `w`×`h`.
    pub fn render_exact(&self, w: usize, h: usize) -> SynthFrame {
        self.render(w, h, None)
    }

    /// Renders with Kinect-like noise, disparity steps and dropouts from `seed`.
    pub fn render_kinect(&self, w: usize, h: usize, seed: u64) -> SynthFrame {
        self.render(w, h, Some(seed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_camera_sees_its_height_everywhere() {
        let s = Scene::new(CameraPose::down_facing(2.0, 0.0, 0.0));
        let f = s.render_exact(64, 48);
        assert!(f.depth.iter().all(|&d| d == 2000));
        assert!(f.labels.iter().all(|&l| l == GROUND));
    }

    #[test]
    fn pitched_camera_matches_the_plane_equation() {
        // Depth of a plane at distance h with unit normal n (camera coords): z = h/(n·ray).
        let pose = CameraPose::down_facing(2.0, 0.1, -0.2);
        let n = pose.down_in_camera();
        let s = Scene::new(pose);
        let k = Intrinsics::kinect_640x480();
        for (u, v) in [(0.0, 0.0), (639.0, 100.0), (320.0, 479.0)] {
            let (z, _) = s.cast(&k, u, v).unwrap();
            let want = 2.0 / (n[0] * (u - k.cx) / k.fx + n[1] * (v - k.cy) / k.fy + n[2]);
            assert!((z - want).abs() < 1e-9);
        }
        // And the attitude formula of the detector agrees with the pose.
        let a = crate::Attitude {
            roll_rad: 0.1,
            pitch_rad: -0.2,
        }
        .down_in_camera();
        for i in 0..3 {
            assert!((a[i] - n[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn box_top_depth_and_label() {
        let s = Scene::new(CameraPose::down_facing(2.0, 0.0, 0.0))
            .with(Shape::block(0.0, 0.0, 0.2, 0.2, 0.5));
        let k = Intrinsics::kinect_640x480();
        let (z, l) = s.cast(&k, k.cx, k.cy).unwrap();
        assert!((z - 1.5).abs() < 1e-9);
        assert_eq!(l, OBSTACLE);
    }

    #[test]
    fn cone_apex_and_pit_bottom() {
        let k = Intrinsics::kinect_640x480();
        let s = Scene::new(CameraPose::down_facing(2.0, 0.0, 0.0)).with(Shape::Cone {
            center: [0.0, 0.0],
            radius: 0.1,
            height: 0.3,
        });
        let (z, _) = s.cast(&k, k.cx, k.cy).unwrap();
        assert!((z - 1.7).abs() < 1e-6);
        let s = Scene::new(CameraPose::down_facing(2.0, 0.0, 0.0)).with(Shape::Pit {
            min: [-0.5, -0.5],
            max: [0.5, 0.5],
            depth: 0.4,
        });
        let (z, l) = s.cast(&k, k.cx, k.cy).unwrap();
        assert!((z - 2.4).abs() < 1e-9);
        assert_eq!(l, OBSTACLE);
    }

    #[test]
    fn noise_is_seeded_and_quantised() {
        let s = Scene::new(CameraPose::down_facing(2.0, 0.0, 0.0));
        let a = s.render_kinect(64, 48, 7);
        assert_eq!(a, s.render_kinect(64, 48, 7));
        // Every reading is a 1/8-px disparity level: f·b/z·8 is (near) an integer.
        let fb = a.intrinsics.fx * 0.075;
        for &d in a.depth.iter().filter(|&&d| d != 0) {
            let q = fb / (f64::from(d) / 1000.0) * 8.0;
            assert!((q - q.round()).abs() < 0.05, "{d}");
        }
    }
}
