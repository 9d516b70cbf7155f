//! Analytic ray casting against a [`Scene`]: the geometry oracle of the CPU renderer.
//!
//! Every primitive is intersected exactly in its own local frame (planes, slabs, quadrics,
//! Möller–Trumbore for meshes), so a flat ground seen from a known pose has exactly the
//! analytic depth. Rays are `origin + t·dir` with `dir` scaled so that its optical-z component
//! is 1: the ray parameter `t` *is* the Kinect depth.
//!
//! The ground and pits are cast by [`GroundCaster`]; obstacles are solid and seen from outside
//! (a camera inside an obstacle sees its far wall).
//!
//! Obstacles are found through a bounding-volume hierarchy ([`crate::bvh`]) over their world
//! boxes, so a ray costs about log(obstacles) box tests, and the CPU renderer culls them once
//! per image row and per short run of pixels with the run's [`Frustum`]. Both only skip
//! obstacles a ray cannot hit: every cast gives the same hit, bit for bit, as testing every
//! obstacle in file order ([`RayScene::cast_obstacles_linear`], the reference): the nearest
//! `t`, and of equally near hits the one of the obstacle listed last.

use glam::{DMat3, DVec3};

use super::camera::Intrinsics;
use super::ground::GroundCaster;
use super::ray::{Hit, FAR_M, NEAR_M};
use crate::bvh::{Aabb, Bvh};
use crate::scene::{object_id, Material, Scene, Shape};

#[derive(Debug, Clone)]
enum Kind {
    /// Convex polytope: planes `n·p ≤ d` in the local frame.
    Convex(Vec<(DVec3, f64)>),
    Cylinder {
        radius: f64,
        half_length: f64,
    },
    Cone {
        radius: f64,
        height: f64,
    },
    /// Triangles in world coordinates.
    Mesh(Vec<[DVec3; 3]>),
}

#[derive(Debug, Clone)]
struct Prim {
    center: DVec3,
    /// Local → world.
    rot: DMat3,
    /// World → local.
    inv: DMat3,
    bound: f64,
    id: u16,
    kind: Kind,
}

/// The scene prepared for ray casting (done once).
#[derive(Debug, Clone)]
pub struct RayScene {
    ground: GroundCaster,
    prims: Vec<Prim>,
    /// Over the primitives' world boxes, grown by [`box_pad`]; item `i` is `prims[i]`.
    bvh: Bvh,
}

/// How much a primitive's world box is grown so that a hit computed in floating point (a few
/// ulps off the exact surface) always lies inside it: a billionth of the box's scale.
fn box_pad(center: DVec3, half: DVec3) -> f64 {
    1e-9 * (1.0 + center.abs().max_element() + half.max_element())
}

/// The world box of a primitive whose local-frame box is `[-half, half]` about `center`.
fn rotated_box(center: DVec3, rot: DMat3, half: DVec3) -> Aabb {
    let abs = DMat3::from_cols(rot.x_axis.abs(), rot.y_axis.abs(), rot.z_axis.abs());
    let h = abs * half;
    let b = Aabb {
        lo: center - h,
        hi: center + h,
    };
    b.padded(box_pad(center, h))
}

fn mat_from_rows(r: [[f64; 3]; 3]) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(r[0][0], r[1][0], r[2][0]),
        DVec3::new(r[0][1], r[1][1], r[2][1]),
        DVec3::new(r[0][2], r[1][2], r[2][2]),
    )
}

impl RayScene {
    /// Prepares `scene` (assumed valid, see [`Scene::validate`]).
    pub fn new(scene: &Scene) -> Self {
        let (prims, boxes): (Vec<Prim>, Vec<Aabb>) = scene
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let rot = mat_from_rows(o.shape.rotation());
                let center = DVec3::from_array(o.shape.center());
                let local_half = match &o.shape {
                    Shape::Box { size_m, .. } | Shape::Ramp { size_m, .. } => {
                        Some(DVec3::from_array(*size_m) * 0.5)
                    }
                    Shape::Cylinder {
                        radius_m, length_m, ..
                    } => Some(DVec3::new(*radius_m, *radius_m, 0.5 * length_m)),
                    Shape::Cone {
                        radius_m, height_m, ..
                    } => Some(DVec3::new(*radius_m, *radius_m, 0.5 * height_m)),
                    Shape::Mesh { .. } => None,
                };
                let kind = match &o.shape {
                    Shape::Box { size_m, .. } => {
                        let h = DVec3::from_array(*size_m) * 0.5;
                        Kind::Convex(vec![
                            (DVec3::X, h.x),
                            (-DVec3::X, h.x),
                            (DVec3::Y, h.y),
                            (-DVec3::Y, h.y),
                            (DVec3::Z, h.z),
                            (-DVec3::Z, h.z),
                        ])
                    }
                    Shape::Ramp { size_m, .. } => {
                        let h = DVec3::from_array(*size_m) * 0.5;
                        // Top: z ≤ (h.z/h.x)·x  ⇔  (−h.z, 0, h.x)·p ≤ 0.
                        let top = DVec3::new(-h.z, 0.0, h.x).normalize();
                        Kind::Convex(vec![
                            (DVec3::X, h.x),
                            (DVec3::Y, h.y),
                            (-DVec3::Y, h.y),
                            (-DVec3::Z, h.z),
                            (top, 0.0),
                        ])
                    }
                    Shape::Cylinder {
                        radius_m, length_m, ..
                    } => Kind::Cylinder {
                        radius: *radius_m,
                        half_length: 0.5 * length_m,
                    },
                    Shape::Cone {
                        radius_m, height_m, ..
                    } => Kind::Cone {
                        radius: *radius_m,
                        height: *height_m,
                    },
                    Shape::Mesh {
                        vertices_m,
                        triangles,
                        ..
                    } => {
                        let w: Vec<DVec3> = vertices_m
                            .iter()
                            .map(|v| center + rot * DVec3::from_array(*v))
                            .collect();
                        Kind::Mesh(
                            triangles
                                .iter()
                                .filter_map(|t| {
                                    Some([
                                        *w.get(t[0] as usize)?,
                                        *w.get(t[1] as usize)?,
                                        *w.get(t[2] as usize)?,
                                    ])
                                })
                                .collect(),
                        )
                    }
                };
                let prim = Prim {
                    center,
                    rot,
                    inv: rot.transpose(),
                    bound: o.shape.bounding_radius() * (1.0 + 1e-9) + 1e-9,
                    id: object_id::obstacle(i),
                    kind,
                };
                let world_box = prim.world_box(local_half);
                (prim, world_box)
            })
            .unzip();
        RayScene {
            ground: GroundCaster::new(scene),
            bvh: Bvh::new(&boxes),
            prims,
        }
    }

    /// The ground and pits of the scene.
    pub fn ground(&self) -> &GroundCaster {
        &self.ground
    }

    /// The nearest surface along `o + t·d` with `NEAR_M ≤ t ≤ FAR_M`, if any.
    pub fn cast(&self, o: DVec3, d: DVec3) -> Option<Hit> {
        let ground = self.ground.cast(o, d);
        self.cast_obstacles(o, d, ground.map_or(FAR_M, |h| h.t))
            .or(ground)
    }

    /// Whether the scene has any obstacle.
    pub fn has_obstacles(&self) -> bool {
        !self.prims.is_empty()
    }

    /// The nearest obstacle along `o + t·d` with `NEAR_M ≤ t ≤ t_max`, if any (through the
    /// hierarchy; the same answer as [`RayScene::cast_obstacles_linear`]).
    pub fn cast_obstacles(&self, o: DVec3, d: DVec3, t_max: f64) -> Option<Hit> {
        let mut best = Nearest::new(t_max);
        self.bvh.cast(o, d, NEAR_M, t_max, |i, _| {
            best.offer(&self.prims[i as usize], i, o, d);
            best.t
        });
        best.hit(&self.prims)
    }

    /// Appends to `out` the obstacles (indices) whose world boxes meet `frustum`: every
    /// obstacle a ray of the frustum can hit within its depth.
    pub fn obstacles_in(&self, frustum: &Frustum, out: &mut Vec<u32>) {
        self.bvh.for_each(|b| frustum.meets(b), |i| out.push(i));
    }

    /// Keeps in `out` those of `from` whose world boxes meet `frustum`.
    pub fn obstacles_among(&self, from: &[u32], frustum: &Frustum, out: &mut Vec<u32>) {
        out.clear();
        out.extend(
            from.iter()
                .copied()
                .filter(|&i| frustum.meets(self.bvh.item_box(i))),
        );
    }

    /// [`RayScene::cast_obstacles`] among the obstacles `candidates` only (from
    /// [`RayScene::obstacles_in`] for a frustum holding the ray): the same answer when every
    /// obstacle the ray can hit is among them.
    pub fn cast_obstacles_among(
        &self,
        candidates: &[u32],
        o: DVec3,
        d: DVec3,
        t_max: f64,
    ) -> Option<Hit> {
        let mut best = Nearest::new(t_max);
        for &i in candidates {
            let p = &self.prims[i as usize];
            if sphere_may_hit(p.center, p.bound, o, d, best.t) {
                best.offer(p, i, o, d);
            }
        }
        best.hit(&self.prims)
    }

    /// The reference for [`RayScene::cast_obstacles`]: every obstacle tested in file order
    /// (a bounding-sphere reject, then the exact intersection). Cost linear in the obstacles.
    pub fn cast_obstacles_linear(&self, o: DVec3, d: DVec3, mut t_max: f64) -> Option<Hit> {
        let mut best = None;
        for p in &self.prims {
            if !sphere_may_hit(p.center, p.bound, o, d, t_max) {
                continue;
            }
            if let Some((t, n)) = p.intersect(o, d, NEAR_M, t_max) {
                t_max = t;
                best = Some(Hit {
                    t,
                    normal: n,
                    id: p.id,
                });
            }
        }
        best
    }
}

/// The nearest hit so far: the smallest `t`, ties to the obstacle listed last (what the
/// file-order scan keeps, as it takes a hit at `t ≤` the nearest so far).
struct Nearest {
    /// The nearest `t` so far (the caller's `t_max` until a hit).
    t: f64,
    /// Obstacle index and world normal of that hit.
    hit: Option<(u32, DVec3)>,
}

impl Nearest {
    fn new(t_max: f64) -> Self {
        Nearest {
            t: t_max,
            hit: None,
        }
    }

    /// Tests obstacle `i` (`p`) and keeps its hit if it is nearer, or as near and later.
    #[inline]
    fn offer(&mut self, p: &Prim, i: u32, o: DVec3, d: DVec3) {
        if let Some((t, n)) = p.intersect(o, d, NEAR_M, self.t) {
            let better = match self.hit {
                None => true,
                Some((j, _)) => t < self.t || i > j,
            };
            if better {
                self.t = t;
                self.hit = Some((i, n));
            }
        }
    }

    fn hit(&self, prims: &[Prim]) -> Option<Hit> {
        self.hit.map(|(i, normal)| Hit {
            t: self.t,
            normal,
            id: prims[i as usize].id,
        })
    }
}

/// The rays through a rectangle of pixels, from `NEAR` to a depth, as a convex region of
/// world space: four planes through the optical centre, and the far plane. A box is tested
/// against each plane with a slack of a billionth of its scale, so rounding in the pixel rays
/// never drops an obstacle a ray can hit.
#[derive(Debug, Clone, Copy)]
pub struct Frustum {
    origin: DVec3,
    /// Unit normals `n` and offsets: inside is `n·(p − origin) ≤ offset`.
    planes: [(DVec3, f64); 5],
}

impl Frustum {
    /// The frustum of pixels `u0..=u1` × `v0..=v1` (pixel centres) of the camera at `origin`
    /// with rotation `rot` (optical → world) and intrinsics `k`, up to optical depth
    /// `depth_max`.
    pub fn of_pixels(
        origin: DVec3,
        rot: DMat3,
        k: &Intrinsics,
        (u0, u1): (f64, f64),
        (v0, v1): (f64, f64),
        depth_max: f64,
    ) -> Frustum {
        // The same expressions as `Intrinsics::ray`: rounding is monotone in u and v, so the
        // rays of the pixels inside lie between these.
        let a = k.ray(u0, v0);
        let b = k.ray(u1, v1);
        let world = |n: DVec3| (rot * n.normalize()).normalize();
        Frustum {
            origin,
            planes: [
                (world(DVec3::new(1.0, 0.0, -b.x)), 0.0),
                (world(DVec3::new(-1.0, 0.0, a.x)), 0.0),
                (world(DVec3::new(0.0, 1.0, -b.y)), 0.0),
                (world(DVec3::new(0.0, -1.0, a.y)), 0.0),
                (world(DVec3::Z), depth_max * (1.0 + 1e-9)),
            ],
        }
    }

    /// Whether box `b` may meet the frustum (false only when it lies wholly outside a plane).
    #[inline]
    pub fn meets(&self, b: &Aabb) -> bool {
        let c = b.center() - self.origin;
        let h = 0.5 * (b.hi - b.lo);
        let slack = 1e-9 * (1.0 + c.abs().max_element() + h.max_element());
        self.planes
            .iter()
            .all(|&(n, off)| n.dot(c) - n.abs().dot(h) <= off + slack)
    }
}

/// Quick reject: can the ray segment `[0, t_max]` pass within `r` of `c`?
#[inline]
fn sphere_may_hit(c: DVec3, r: f64, o: DVec3, d: DVec3, t_max: f64) -> bool {
    let oc = c - o;
    let dd = d.length_squared();
    let t = (oc.dot(d) / dd).clamp(0.0, t_max);
    (o + d * t - c).length_squared() <= r * r
}

impl Prim {
    /// The primitive's world box, grown by [`box_pad`]; `local_half` is its box in its own
    /// frame (none for a mesh, whose triangles are already in the world frame).
    fn world_box(&self, local_half: Option<DVec3>) -> Aabb {
        if let Some(half) = local_half {
            return rotated_box(self.center, self.rot, half);
        }
        let Kind::Mesh(tris) = &self.kind else {
            return Aabb {
                lo: self.center,
                hi: self.center,
            };
        };
        let b = tris
            .iter()
            .flatten()
            .map(|&v| Aabb { lo: v, hi: v })
            .reduce(|a, b| a.union(&b))
            // No triangles: never hit; any box will do.
            .unwrap_or(Aabb {
                lo: self.center,
                hi: self.center,
            });
        b.padded(box_pad(b.center(), 0.5 * (b.hi - b.lo)))
    }

    fn intersect(&self, o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<(f64, DVec3)> {
        if let Kind::Mesh(tris) = &self.kind {
            return mesh_hit(tris, o, d, t_min, t_max);
        }
        let lo = self.inv * (o - self.center);
        let ld = self.inv * d;
        let (t, n) = match &self.kind {
            Kind::Convex(planes) => convex_hit(planes, lo, ld, t_min)?,
            Kind::Cylinder {
                radius,
                half_length,
            } => cylinder_hit(*radius, *half_length, lo, ld, t_min)?,
            Kind::Cone { radius, height } => cone_hit(*radius, *height, lo, ld, t_min)?,
            Kind::Mesh(_) => return None,
        };
        if t > t_max {
            return None;
        }
        Some((t, (self.rot * n).normalize()))
    }
}

/// Entry (or, from inside, exit) of a ray through a convex polytope.
fn convex_hit(planes: &[(DVec3, f64)], o: DVec3, d: DVec3, t_min: f64) -> Option<(f64, DVec3)> {
    let mut t_in = f64::NEG_INFINITY;
    let mut n_in = DVec3::Z;
    let mut t_out = f64::INFINITY;
    let mut n_out = DVec3::Z;
    for &(n, off) in planes {
        let nd = n.dot(d);
        let dist = off - n.dot(o);
        if nd.abs() < 1e-300 {
            if dist < 0.0 {
                return None;
            }
            continue;
        }
        let t = dist / nd;
        if nd < 0.0 {
            if t > t_in {
                t_in = t;
                n_in = n;
            }
        } else if t < t_out {
            t_out = t;
            n_out = n;
        }
    }
    if t_in > t_out {
        return None;
    }
    if t_in >= t_min {
        Some((t_in, n_in))
    } else if t_out >= t_min {
        Some((t_out, n_out))
    } else {
        None
    }
}

fn smallest_root_above(
    a: f64,
    b: f64,
    c: f64,
    t_min: f64,
    accept: impl Fn(f64) -> bool,
) -> Option<f64> {
    if a.abs() < 1e-14 {
        if b.abs() < 1e-300 {
            return None;
        }
        let t = -c / b;
        return (t >= t_min && accept(t)).then_some(t);
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    // Numerically stable pair of roots.
    let q = -0.5 * (b + b.signum() * s);
    let (mut r0, mut r1) = (q / a, if q != 0.0 { c / q } else { q / a });
    if r0 > r1 {
        std::mem::swap(&mut r0, &mut r1);
    }
    [r0, r1].into_iter().find(|&t| t >= t_min && accept(t))
}

fn cylinder_hit(r: f64, h: f64, o: DVec3, d: DVec3, t_min: f64) -> Option<(f64, DVec3)> {
    let mut best: Option<(f64, DVec3)> = None;
    let a = d.x * d.x + d.y * d.y;
    let b = 2.0 * (o.x * d.x + o.y * d.y);
    let c = o.x * o.x + o.y * o.y - r * r;
    if let Some(t) = smallest_root_above(a, b, c, t_min, |t| (o.z + t * d.z).abs() <= h) {
        let p = o + d * t;
        best = Some((t, DVec3::new(p.x, p.y, 0.0) / r));
    }
    if d.z.abs() > 1e-300 {
        for (zc, nz) in [(h, 1.0), (-h, -1.0)] {
            let t = (zc - o.z) / d.z;
            if t >= t_min && best.is_none_or(|b| t < b.0) {
                let p = o + d * t;
                if p.x * p.x + p.y * p.y <= r * r {
                    best = Some((t, DVec3::new(0.0, 0.0, nz)));
                }
            }
        }
    }
    best
}

fn cone_hit(r: f64, height: f64, o: DVec3, d: DVec3, t_min: f64) -> Option<(f64, DVec3)> {
    let k = r / height;
    let k2 = k * k;
    let half = 0.5 * height;
    // w = distance below the apex along the axis.
    let wo = half - o.z;
    let dw = -d.z;
    let a = d.x * d.x + d.y * d.y - k2 * dw * dw;
    let b = 2.0 * (o.x * d.x + o.y * d.y - k2 * wo * dw);
    let c = o.x * o.x + o.y * o.y - k2 * wo * wo;
    let mut best: Option<(f64, DVec3)> = None;
    if let Some(t) = smallest_root_above(a, b, c, t_min, |t| {
        let w = wo + t * dw;
        (0.0..=height).contains(&w)
    }) {
        let p = o + d * t;
        let n = DVec3::new(p.x, p.y, k2 * (half - p.z));
        if n.length_squared() > 0.0 {
            best = Some((t, n.normalize()));
        } else {
            best = Some((t, DVec3::Z));
        }
    }
    if d.z.abs() > 1e-300 {
        let t = (-half - o.z) / d.z;
        if t >= t_min && best.is_none_or(|b| t < b.0) {
            let p = o + d * t;
            if p.x * p.x + p.y * p.y <= r * r {
                best = Some((t, -DVec3::Z));
            }
        }
    }
    best
}

fn mesh_hit(
    tris: &[[DVec3; 3]],
    o: DVec3,
    d: DVec3,
    t_min: f64,
    t_max: f64,
) -> Option<(f64, DVec3)> {
    let mut best: Option<(f64, DVec3)> = None;
    let mut limit = t_max;
    for tri in tris {
        let e1 = tri[1] - tri[0];
        let e2 = tri[2] - tri[0];
        let p = d.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-300 {
            continue;
        }
        let inv = 1.0 / det;
        let s = o - tri[0];
        let u = s.dot(p) * inv;
        if !(0.0..=1.0).contains(&u) {
            continue;
        }
        let q = s.cross(e1);
        let v = d.dot(q) * inv;
        if v < 0.0 || u + v > 1.0 {
            continue;
        }
        let t = e2.dot(q) * inv;
        if t >= t_min && t <= limit {
            limit = t;
            best = Some((t, e1.cross(e2).normalize_or_zero()));
        }
    }
    best
}

/// Material of an object id in `scene` (pits and the ground share the ground's material).
pub fn material_of(scene: &Scene, id: u16) -> Material {
    match object_id::obstacle_index(id) {
        Some(i) => scene
            .obstacles
            .get(i)
            .map_or(scene.ground.material, |o| o.material),
        None => scene.ground.material,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Obstacle;

    fn down() -> DVec3 {
        DVec3::new(0.0, 0.0, -1.0)
    }

    #[test]
    fn ground_straight_down() {
        let s = RayScene::new(&Scene::default());
        let h = s.cast(DVec3::new(0.3, 0.2, 2.0), down()).unwrap();
        assert!((h.t - 2.0).abs() < 1e-12);
        assert_eq!(h.id, object_id::GROUND);
    }

    #[test]
    fn cylinder_cone_ramp_tops() {
        let mk = |shape| Obstacle {
            name: None,
            material: Material::Diffuse,
            shape,
        };
        let scene = Scene {
            obstacles: vec![
                mk(Shape::Cylinder {
                    center_m: [0.0, 0.0, 0.5],
                    radius_m: 0.2,
                    length_m: 1.0,
                    rpy_deg: [0.0; 3],
                }),
                mk(Shape::Cone {
                    center_m: [2.0, 0.0, 0.5],
                    radius_m: 0.5,
                    height_m: 1.0,
                    rpy_deg: [0.0; 3],
                }),
                mk(Shape::Ramp {
                    center_m: [4.0, 0.0, 0.5],
                    size_m: [2.0, 1.0, 1.0],
                    rpy_deg: [0.0; 3],
                }),
            ],
            ..Scene::default()
        };
        let s = RayScene::new(&scene);
        let h = s.cast(DVec3::new(0.1, 0.0, 3.0), down()).unwrap();
        assert!((h.t - 2.0).abs() < 1e-12);
        assert_eq!(h.id, 1);
        // Cone at radius 0.25 from the axis: height 1 − 0.25/0.5 = 0.5.
        let h = s.cast(DVec3::new(2.25, 0.0, 3.0), down()).unwrap();
        assert!((h.t - 2.5).abs() < 1e-12, "{}", h.t);
        assert_eq!(h.id, 2);
        // Ramp at local x = 0.5: top at z = 0.5 + 0.25 = 0.75.
        let h = s.cast(DVec3::new(4.5, 0.0, 3.0), down()).unwrap();
        assert!((h.t - 2.25).abs() < 1e-12, "{}", h.t);
        assert_eq!(h.id, 3);
    }
}
