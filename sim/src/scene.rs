//! The scene description: ground, static obstacles, drop-offs and sunlit patches.
//!
//! This is the single source of truth for geometry. The physics world (rapier colliders),
//! the GPU depth renderer (triangle meshes) and the CPU reference renderer (analytic ray
//! casts) are all built from one [`Scene`]. Scenario files embed it under `[world]`, so every
//! field here is what a user writes in TOML: metres, and degrees only in `_deg` fields.
//!
//! Frames: world ENU, z up, ground level at z = 0 (unless the ground is sloped).
//!
//! ```
//! let scene: sim::scene::Scene = toml::from_str(r#"
//!     [[obstacles]]
//!     kind = "box"
//!     center_m = [1.0, 0.0, 0.375]
//!     size_m = [1.2, 0.6, 0.75]
//!     material = "specular"
//! "#).unwrap();
//! assert_eq!(scene.obstacles.len(), 1);
//! scene.validate().unwrap();
//! ```

use crate::limits;
use serde::{Deserialize, Serialize};

/// How a surface behaves for the structured-light depth sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Material {
    /// Matte surface: the sensor's nominal behaviour.
    #[default]
    Diffuse,
    /// Polished or reflective (marble, glass, glossy floor): correlated dropouts, worse up close.
    Specular,
    /// Black, IR-absorbing surface: correlated dropouts at every range.
    IrAbsorbing,
}

/// The ground: an infinite plane through the origin, optionally tilted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ground {
    /// Surface material of the ground.
    #[serde(default)]
    pub material: Material,
    /// Coulomb friction coefficient between the landing gear and the ground.
    #[serde(default = "default_friction")]
    pub friction: f64,
    /// Slope of the ground plane in degrees (0 = level). Must be within [0, 45).
    #[serde(default)]
    pub slope_deg: f64,
    /// Compass direction, in degrees counter-clockwise from world +x, in which the ground
    /// rises. Only meaningful when `slope_deg` is not zero.
    #[serde(default)]
    pub slope_direction_deg: f64,
}

fn default_friction() -> f64 {
    0.8
}

impl Default for Ground {
    fn default() -> Self {
        Ground {
            material: Material::Diffuse,
            friction: default_friction(),
            slope_deg: 0.0,
            slope_direction_deg: 0.0,
        }
    }
}

impl Ground {
    /// Unit normal of the ground plane in world coordinates (points up).
    pub fn normal(&self) -> [f64; 3] {
        let s = self.slope_deg.to_radians();
        let d = self.slope_direction_deg.to_radians();
        // The plane z = tan(s) * (x cos d + y sin d) has normal (-tan s cos d, -tan s sin d, 1).
        [-s.sin() * d.cos(), -s.sin() * d.sin(), s.cos()]
    }

    /// Height of the ground plane at world (x, y).
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        let s = self.slope_deg.to_radians();
        let d = self.slope_direction_deg.to_radians();
        s.tan() * (x * d.cos() + y * d.sin())
    }
}

/// The geometric primitive of an obstacle, tagged by `kind` in TOML.
///
/// Every shape has a `center_m` (the centre of its bounding volume) and an optional
/// orientation `rpy_deg` = [roll, pitch, yaw] in degrees, applied as R = Rz(yaw)·Ry(pitch)·Rx(roll)
/// to the shape's local frame. In the local frame:
/// - `box`: axis-aligned, `size_m` = full extents [x, y, z].
/// - `cylinder`: axis along local z, `length_m` long, centred on the origin.
/// - `cone`: axis along local z, base disc at z = −height/2, apex at z = +height/2.
/// - `ramp`: a wedge on a `size_m` = [x, y, z] footprint; the bottom face is at z = −z/2, the
///   top face rises linearly from z = −z/2 at x = −x/2 to z = +z/2 at x = +x/2.
/// - `mesh`: triangles with vertices given relative to `center_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    /// A rectangular box (desk, crate, step).
    Box {
        /// Centre of the box, world metres.
        center_m: [f64; 3],
        /// Full extents along the local x, y, z axes.
        size_m: [f64; 3],
        /// Orientation [roll, pitch, yaw] in degrees.
        #[serde(default)]
        rpy_deg: [f64; 3],
    },
    /// A solid cylinder (post, pipe, bin).
    Cylinder {
        /// Centre of the cylinder, world metres.
        center_m: [f64; 3],
        /// Radius in metres.
        radius_m: f64,
        /// Length along the local z axis.
        length_m: f64,
        /// Orientation [roll, pitch, yaw] in degrees; [0, 90, 0] lays it along world x.
        #[serde(default)]
        rpy_deg: [f64; 3],
    },
    /// A solid cone (traffic cone, small tree).
    Cone {
        /// Centre of the cone's axis (half-way between base and apex), world metres.
        center_m: [f64; 3],
        /// Base radius in metres.
        radius_m: f64,
        /// Base-to-apex height in metres.
        height_m: f64,
        /// Orientation [roll, pitch, yaw] in degrees.
        #[serde(default)]
        rpy_deg: [f64; 3],
    },
    /// A wedge-shaped ramp.
    Ramp {
        /// Centre of the ramp's bounding box, world metres.
        center_m: [f64; 3],
        /// Full extents [x, y, z]; the top rises along local +x.
        size_m: [f64; 3],
        /// Orientation [roll, pitch, yaw] in degrees.
        #[serde(default)]
        rpy_deg: [f64; 3],
    },
    /// An arbitrary closed triangle mesh.
    Mesh {
        /// Origin of the mesh's vertex coordinates, world metres.
        center_m: [f64; 3],
        /// Vertices relative to `center_m`, metres.
        vertices_m: Vec<[f64; 3]>,
        /// Triangles as vertex indices, counter-clockwise seen from outside.
        triangles: Vec<[u32; 3]>,
        /// Orientation [roll, pitch, yaw] in degrees.
        #[serde(default)]
        rpy_deg: [f64; 3],
    },
}

impl Shape {
    /// Centre of the shape in world metres.
    pub fn center(&self) -> [f64; 3] {
        match self {
            Shape::Box { center_m, .. }
            | Shape::Cylinder { center_m, .. }
            | Shape::Cone { center_m, .. }
            | Shape::Ramp { center_m, .. }
            | Shape::Mesh { center_m, .. } => *center_m,
        }
    }

    /// Orientation [roll, pitch, yaw] in degrees.
    pub fn rpy_deg(&self) -> [f64; 3] {
        match self {
            Shape::Box { rpy_deg, .. }
            | Shape::Cylinder { rpy_deg, .. }
            | Shape::Cone { rpy_deg, .. }
            | Shape::Ramp { rpy_deg, .. }
            | Shape::Mesh { rpy_deg, .. } => *rpy_deg,
        }
    }

    /// Rotation matrix (row-major, local → world) of the shape: Rz(yaw)·Ry(pitch)·Rx(roll).
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        rotation_from_rpy_deg(self.rpy_deg())
    }

    /// Radius of a sphere about [`Shape::center`] that contains the whole shape.
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Shape::Box { size_m, .. } | Shape::Ramp { size_m, .. } => {
                0.5 * (size_m[0].powi(2) + size_m[1].powi(2) + size_m[2].powi(2)).sqrt()
            }
            Shape::Cylinder {
                radius_m, length_m, ..
            } => (radius_m.powi(2) + (0.5 * length_m).powi(2)).sqrt(),
            Shape::Cone {
                radius_m, height_m, ..
            } => (radius_m.powi(2) + (0.5 * height_m).powi(2)).sqrt(),
            Shape::Mesh { vertices_m, .. } => vertices_m
                .iter()
                .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
                .fold(0.0, f64::max),
        }
    }

    /// The TOML `kind` name of this shape.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Shape::Box { .. } => "box",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Cone { .. } => "cone",
            Shape::Ramp { .. } => "ramp",
            Shape::Mesh { .. } => "mesh",
        }
    }
}

/// Row-major rotation matrix R = Rz(yaw)·Ry(pitch)·Rx(roll) from degrees.
pub fn rotation_from_rpy_deg(rpy_deg: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr) = rpy_deg[0].to_radians().sin_cos();
    let (sp, cp) = rpy_deg[1].to_radians().sin_cos();
    let (sy, cy) = rpy_deg[2].to_radians().sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// A static obstacle: a shape, a surface material and an optional name for reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Obstacle {
    /// Human-readable name used in reports ("desk", "cone 2"). Defaults to `kind` + index.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Surface material for the depth sensor.
    #[serde(default)]
    pub material: Material,
    /// The geometry.
    #[serde(flatten)]
    pub shape: Shape,
}

/// A rectangular drop-off in level ground: inside its footprint the ground is `depth_m` lower,
/// with vertical walls. A very large pit offset from the origin models a step down or a ledge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pit {
    /// Optional name for reports.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Centre of the footprint on the ground, world [x, y] metres.
    pub center_m: [f64; 2],
    /// Full footprint extents [x, y] in metres (before `yaw_deg`).
    pub size_m: [f64; 2],
    /// How far below ground level the pit floor is, metres (> 0).
    pub depth_m: f64,
    /// Rotation of the footprint about world z, degrees.
    #[serde(default)]
    pub yaw_deg: f64,
}

/// A sunlit rectangle: every surface point whose world (x, y) falls inside it is lit by the
/// sun with `irradiance_w_m2`, which washes out the projector's IR pattern.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SunPatch {
    /// Centre of the patch, world [x, y] metres.
    pub center_m: [f64; 2],
    /// Full extents [x, y] metres (before `yaw_deg`).
    pub size_m: [f64; 2],
    /// Solar irradiance in W/m² (direct summer sun ≈ 1000; overcast ≈ 100).
    pub irradiance_w_m2: f64,
    /// Rotation of the patch about world z, degrees.
    #[serde(default)]
    pub yaw_deg: f64,
}

impl SunPatch {
    /// Whether world point (x, y) lies inside the patch.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        rect_contains(self.center_m, self.size_m, self.yaw_deg, x, y)
    }
}

impl Pit {
    /// Whether world point (x, y) lies inside the pit's footprint.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        rect_contains(self.center_m, self.size_m, self.yaw_deg, x, y)
    }
}

/// Whether (x, y) lies in the rectangle of full extents `size` centred at `center`, rotated
/// by `yaw_deg` about z.
pub fn rect_contains(center: [f64; 2], size: [f64; 2], yaw_deg: f64, x: f64, y: f64) -> bool {
    let (s, c) = yaw_deg.to_radians().sin_cos();
    let dx = x - center[0];
    let dy = y - center[1];
    let lx = c * dx + s * dy;
    let ly = -s * dx + c * dy;
    lx.abs() <= 0.5 * size[0] && ly.abs() <= 0.5 * size[1]
}

/// Object identifiers written by the depth renderers' label buffer and used by touchdown
/// reports. Obstacle `i` (0-based, in file order) has id `i + 1`.
pub mod object_id {
    /// The ground plane (including a sloped ground).
    pub const GROUND: u16 = 0;
    /// Any surface of a pit / drop-off (its floor or walls).
    pub const DROP_OFF: u16 = 0xFFFE;
    /// The ray hit nothing (sky, or beyond the far plane).
    pub const NONE: u16 = 0xFFFF;

    /// The id of obstacle number `index` (0-based).
    pub fn obstacle(index: usize) -> u16 {
        (index + 1) as u16
    }

    /// The 0-based obstacle index of `id`, if it is an obstacle id.
    pub fn obstacle_index(id: u16) -> Option<usize> {
        if id != GROUND && id != DROP_OFF && id != NONE {
            Some(id as usize - 1)
        } else {
            None
        }
    }
}

/// The full static world.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The ground plane.
    #[serde(default)]
    pub ground: Ground,
    /// Static obstacles, in file order (obstacle `i` has object id `i + 1`).
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// Drop-offs cut into level ground.
    #[serde(default)]
    pub pits: Vec<Pit>,
    /// Sunlit patches for the depth sensor.
    #[serde(default)]
    pub sun_patches: Vec<SunPatch>,
}

/// A scene that makes no physical sense; `field` is a dotted path such as `obstacles[2].size_m`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct SceneError {
    /// Dotted path of the offending field, relative to the scene (`[world]` in a scenario).
    pub field: String,
    /// What was expected.
    pub message: String,
}

impl SceneError {
    fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        SceneError {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Every value of `values` must lie in `range`; the error names `field`.
fn check(field: &str, range: &limits::Range, values: &[f64]) -> Result<(), SceneError> {
    range
        .check_all(values)
        .map_err(|message| SceneError::new(field, message))
}

impl Scene {
    /// The obstacle's display name: its `name`, or `kind` + 1-based index.
    pub fn obstacle_name(&self, index: usize) -> String {
        let o = &self.obstacles[index];
        o.name
            .clone()
            .unwrap_or_else(|| format!("{} {}", o.shape.kind_name(), index + 1))
    }

    /// Checks the meaning of every field: each number inside its physical range
    /// ([`crate::limits`]: positions within ±10 km, sizes and pit depths in (0, 1 km], angles
    /// within ±360°), well-formed meshes, no pits on sloped ground. Returns the first problem
    /// found.
    pub fn validate(&self) -> Result<(), SceneError> {
        let g = &self.ground;
        check("ground.friction", &limits::FRICTION, &[g.friction])?;
        if !(0.0..45.0).contains(&g.slope_deg) {
            return Err(SceneError::new(
                "ground.slope_deg",
                "expected a slope in [0, 45) degrees",
            ));
        }
        check(
            "ground.slope_direction_deg",
            &limits::ANGLE_DEG,
            &[g.slope_direction_deg],
        )?;
        if self.obstacles.len() >= (object_id::DROP_OFF - 1) as usize {
            return Err(SceneError::new("obstacles", "too many obstacles"));
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            let p = format!("obstacles[{i}]");
            let field = |name: &str| format!("{p}.{name}");
            check(&field("center_m"), &limits::POSITION_M, &o.shape.center())?;
            check(&field("rpy_deg"), &limits::ANGLE_DEG, &o.shape.rpy_deg())?;
            match &o.shape {
                Shape::Box { size_m, .. } | Shape::Ramp { size_m, .. } => {
                    check(&field("size_m"), &limits::SIZE_M, size_m)?
                }
                Shape::Cylinder {
                    radius_m, length_m, ..
                } => {
                    check(&field("radius_m"), &limits::SIZE_M, &[*radius_m])?;
                    check(&field("length_m"), &limits::SIZE_M, &[*length_m])?;
                }
                Shape::Cone {
                    radius_m, height_m, ..
                } => {
                    check(&field("radius_m"), &limits::SIZE_M, &[*radius_m])?;
                    check(&field("height_m"), &limits::SIZE_M, &[*height_m])?;
                }
                Shape::Mesh {
                    vertices_m,
                    triangles,
                    ..
                } => {
                    if vertices_m.len() < 3 || triangles.is_empty() {
                        return Err(SceneError::new(
                            field("triangles"),
                            "expected at least 3 vertices and 1 triangle",
                        ));
                    }
                    for (j, v) in vertices_m.iter().enumerate() {
                        check(&field(&format!("vertices_m[{j}]")), &limits::OFFSET_M, v)?;
                    }
                    for (j, t) in triangles.iter().enumerate() {
                        if t.iter().any(|&k| k as usize >= vertices_m.len()) {
                            return Err(SceneError::new(
                                field(&format!("triangles[{j}]")),
                                format!(
                                    "expected vertex indices below {} (the number of vertices)",
                                    vertices_m.len()
                                ),
                            ));
                        }
                    }
                }
            }
        }
        if !self.pits.is_empty() && g.slope_deg != 0.0 {
            return Err(SceneError::new(
                "pits",
                "pits are only supported on level ground (ground.slope_deg = 0)",
            ));
        }
        for (i, pit) in self.pits.iter().enumerate() {
            let p = format!("pits[{i}]");
            check(&format!("{p}.center_m"), &limits::POSITION_M, &pit.center_m)?;
            check(&format!("{p}.size_m"), &limits::SIZE_M, &pit.size_m)?;
            check(&format!("{p}.depth_m"), &limits::DEPTH_M, &[pit.depth_m])?;
            check(&format!("{p}.yaw_deg"), &limits::ANGLE_DEG, &[pit.yaw_deg])?;
        }
        for (i, s) in self.sun_patches.iter().enumerate() {
            let p = format!("sun_patches[{i}]");
            check(&format!("{p}.center_m"), &limits::POSITION_M, &s.center_m)?;
            check(&format!("{p}.size_m"), &limits::SIZE_M, &s.size_m)?;
            check(
                &format!("{p}.irradiance_w_m2"),
                &limits::IRRADIANCE_W_M2,
                &[s.irradiance_w_m2],
            )?;
            check(&format!("{p}.yaw_deg"), &limits::ANGLE_DEG, &[s.yaw_deg])?;
        }
        Ok(())
    }

    /// Height of the walkable surface below world (x, y) ignoring obstacles: the ground plane,
    /// or a pit floor.
    pub fn terrain_height_at(&self, x: f64, y: f64) -> f64 {
        for pit in &self.pits {
            if pit.contains(x, y) {
                return -pit.depth_m;
            }
        }
        self.ground.height_at(x, y)
    }

    /// Total sun irradiance (W/m²) at world (x, y): patches add up.
    pub fn irradiance_at(&self, x: f64, y: f64) -> f64 {
        self.sun_patches
            .iter()
            .filter(|s| s.contains(x, y))
            .map(|s| s.irradiance_w_m2)
            .sum()
    }
}

/// `count` small obstacles of every kind (boxes, cylinders, cones, ramps, tetrahedron meshes),
/// seeded, standing on level ground at random positions in the square of half-width
/// `half_width_m` about `center_m` but outside the disc of radius `clear_radius_m` about it,
/// with random sizes (0.15–0.5 m across, at most 0.5 m tall) and yaws. A scene generator for
/// benchmarks and load tests: the same `(count, seed)` always gives the same obstacles.
pub fn scattered_obstacles(
    count: usize,
    seed: u64,
    center_m: [f64; 2],
    clear_radius_m: f64,
    half_width_m: f64,
) -> Vec<Obstacle> {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let half = half_width_m.max(clear_radius_m + 1.0);
    (0..count)
        .map(|i| {
            let (x, y) = loop {
                let x = rng.random_range(-half..half);
                let y = rng.random_range(-half..half);
                if x * x + y * y >= clear_radius_m * clear_radius_m {
                    break (center_m[0] + x, center_m[1] + y);
                }
            };
            let a = rng.random_range(0.15..0.5);
            let b = rng.random_range(0.15..0.5);
            let h = rng.random_range(0.1..0.5);
            let yaw = rng.random_range(-180.0..180.0);
            let rpy_deg = [0.0, 0.0, yaw];
            let shape = match i % 5 {
                0 => Shape::Box {
                    center_m: [x, y, 0.5 * h],
                    size_m: [a, b, h],
                    rpy_deg,
                },
                1 => Shape::Cylinder {
                    center_m: [x, y, 0.5 * h],
                    radius_m: 0.5 * a,
                    length_m: h,
                    rpy_deg,
                },
                2 => Shape::Cone {
                    center_m: [x, y, 0.5 * h],
                    radius_m: 0.5 * a,
                    height_m: h,
                    rpy_deg,
                },
                3 => Shape::Ramp {
                    center_m: [x, y, 0.5 * h],
                    size_m: [a, b, h],
                    rpy_deg,
                },
                _ => Shape::Mesh {
                    center_m: [x, y, 0.0],
                    vertices_m: vec![
                        [0.5 * a, 0.0, 0.0],
                        [-0.25 * a, 0.43 * a, 0.0],
                        [-0.25 * a, -0.43 * a, 0.0],
                        [0.0, 0.0, h],
                    ],
                    triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
                    rpy_deg,
                },
            };
            Obstacle {
                name: None,
                material: if i % 7 == 3 {
                    Material::Specular
                } else {
                    Material::Diffuse
                },
                shape,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_yaw_90_maps_x_to_y() {
        let r = rotation_from_rpy_deg([0.0, 0.0, 90.0]);
        // Column 0 is the image of local x.
        assert!((r[0][0]).abs() < 1e-12 && (r[1][0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn pitch_90_lays_cylinder_axis_along_x() {
        let r = rotation_from_rpy_deg([0.0, 90.0, 0.0]);
        // Column 2 is the image of local z.
        assert!((r[0][2] - 1.0).abs() < 1e-12 && r[2][2].abs() < 1e-12);
    }

    #[test]
    fn sloped_ground_height_and_normal_agree() {
        let g = Ground {
            slope_deg: 10.0,
            slope_direction_deg: 30.0,
            ..Ground::default()
        };
        let n = g.normal();
        // A step along the plane is perpendicular to the normal.
        let (x, y) = (0.7, -0.4);
        let z = g.height_at(x, y);
        let dot = n[0] * x + n[1] * y + n[2] * z;
        assert!(dot.abs() < 1e-12, "{dot}");
    }

    #[test]
    fn validation_names_the_field() {
        let mut s = Scene::default();
        s.obstacles.push(Obstacle {
            name: None,
            material: Material::Diffuse,
            shape: Shape::Box {
                center_m: [0.0, 0.0, 0.5],
                size_m: [1.0, -1.0, 1.0],
                rpy_deg: [0.0; 3],
            },
        });
        let e = s.validate().unwrap_err();
        assert_eq!(e.field, "obstacles[0].size_m");
    }

    #[test]
    fn pit_terrain_height() {
        let s = Scene {
            pits: vec![Pit {
                name: None,
                center_m: [2.0, 0.0],
                size_m: [1.0, 1.0],
                depth_m: 0.5,
                yaw_deg: 0.0,
            }],
            ..Scene::default()
        };
        assert_eq!(s.terrain_height_at(2.2, 0.1), -0.5);
        assert_eq!(s.terrain_height_at(0.0, 0.0), 0.0);
    }
}
