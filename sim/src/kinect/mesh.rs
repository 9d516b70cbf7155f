//! Tessellation of the scene into triangles with object ids, for the GPU rasteriser (done
//! once per scene).
//!
//! Obstacles become triangle lists in world coordinates. The ground and pits are not here:
//! they are cast analytically per row ([`super::ground`]) and merged with the rasterised
//! obstacles after readback. Curved surfaces use enough segments that the chord's sagitta
//! stays below [`MAX_SAGITTA_M`], with per-vertex radial normals.

use glam::{DMat3, DVec3};

use crate::scene::{object_id, Scene, Shape};

/// Largest deviation of a tessellated curved surface from the true one, metres.
pub const MAX_SAGITTA_M: f64 = 0.0005;

/// One GPU vertex (28 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuVertex {
    /// World position, metres.
    pub position: [f32; 3],
    /// Object id.
    pub id: u32,
    /// World normal (unit).
    pub normal: [f32; 3],
}

/// A triangle list: every three vertices form one triangle.
#[derive(Debug, Clone, Default)]
pub struct SceneMesh {
    /// Vertices, three per triangle.
    pub vertices: Vec<GpuVertex>,
}

/// Number of segments around a circle of radius `r` so the sagitta is ≤ [`MAX_SAGITTA_M`].
pub fn segments_for_radius(r: f64) -> usize {
    let c = (1.0 - MAX_SAGITTA_M / r.max(MAX_SAGITTA_M)).clamp(-1.0, 1.0);
    let step = c.acos().max(1e-6);
    ((std::f64::consts::PI / step).ceil() as usize).clamp(16, 512)
}

struct Builder<'a> {
    out: &'a mut Vec<GpuVertex>,
    center: DVec3,
    rot: DMat3,
    id: u32,
}

impl Builder<'_> {
    fn vertex(&mut self, p: DVec3, n: DVec3) {
        let w = self.center + self.rot * p;
        let nw = (self.rot * n).normalize_or_zero();
        self.out.push(GpuVertex {
            position: w.as_vec3().to_array(),
            id: self.id,
            normal: nw.as_vec3().to_array(),
        });
    }

    fn tri_flat(&mut self, a: DVec3, b: DVec3, c: DVec3) {
        let n = (b - a).cross(c - a).normalize_or_zero();
        self.vertex(a, n);
        self.vertex(b, n);
        self.vertex(c, n);
    }

    fn quad_flat(&mut self, a: DVec3, b: DVec3, c: DVec3, d: DVec3) {
        self.tri_flat(a, b, c);
        self.tri_flat(a, c, d);
    }

    fn cuboid(&mut self, h: DVec3) {
        let p = |x: f64, y: f64, z: f64| DVec3::new(x * h.x, y * h.y, z * h.z);
        self.quad_flat(
            p(1., -1., -1.),
            p(1., 1., -1.),
            p(1., 1., 1.),
            p(1., -1., 1.),
        );
        self.quad_flat(
            p(-1., -1., -1.),
            p(-1., -1., 1.),
            p(-1., 1., 1.),
            p(-1., 1., -1.),
        );
        self.quad_flat(
            p(-1., 1., -1.),
            p(-1., 1., 1.),
            p(1., 1., 1.),
            p(1., 1., -1.),
        );
        self.quad_flat(
            p(-1., -1., -1.),
            p(1., -1., -1.),
            p(1., -1., 1.),
            p(-1., -1., 1.),
        );
        self.quad_flat(
            p(-1., -1., 1.),
            p(1., -1., 1.),
            p(1., 1., 1.),
            p(-1., 1., 1.),
        );
        self.quad_flat(
            p(-1., -1., -1.),
            p(-1., 1., -1.),
            p(1., 1., -1.),
            p(1., -1., -1.),
        );
    }
}

fn mat_from_rows(r: [[f64; 3]; 3]) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(r[0][0], r[1][0], r[2][0]),
        DVec3::new(r[0][1], r[1][1], r[2][1]),
        DVec3::new(r[0][2], r[1][2], r[2][2]),
    )
}

impl SceneMesh {
    /// Tessellates every obstacle of `scene`.
    pub fn build(scene: &Scene) -> Self {
        let mut out = Vec::new();
        for (i, o) in scene.obstacles.iter().enumerate() {
            let mut b = Builder {
                out: &mut out,
                center: DVec3::from_array(o.shape.center()),
                rot: mat_from_rows(o.shape.rotation()),
                id: object_id::obstacle(i) as u32,
            };
            match &o.shape {
                Shape::Box { size_m, .. } => b.cuboid(DVec3::from_array(*size_m) * 0.5),
                Shape::Ramp { size_m, .. } => {
                    let h = DVec3::from_array(*size_m) * 0.5;
                    let p = |x: f64, y: f64, z: f64| DVec3::new(x * h.x, y * h.y, z * h.z);
                    // Bottom, top slope, back wall, two side triangles.
                    b.quad_flat(
                        p(-1., -1., -1.),
                        p(-1., 1., -1.),
                        p(1., 1., -1.),
                        p(1., -1., -1.),
                    );
                    b.quad_flat(
                        p(-1., -1., -1.),
                        p(1., -1., 1.),
                        p(1., 1., 1.),
                        p(-1., 1., -1.),
                    );
                    b.quad_flat(
                        p(1., -1., -1.),
                        p(1., 1., -1.),
                        p(1., 1., 1.),
                        p(1., -1., 1.),
                    );
                    b.tri_flat(p(-1., -1., -1.), p(1., -1., -1.), p(1., -1., 1.));
                    b.tri_flat(p(-1., 1., -1.), p(1., 1., 1.), p(1., 1., -1.));
                }
                Shape::Cylinder {
                    radius_m, length_m, ..
                } => {
                    let (r, hl) = (*radius_m, 0.5 * length_m);
                    let n = segments_for_radius(r);
                    for k in 0..n {
                        let a0 = std::f64::consts::TAU * k as f64 / n as f64;
                        let a1 = std::f64::consts::TAU * (k + 1) as f64 / n as f64;
                        let (d0, d1) = (
                            DVec3::new(a0.cos(), a0.sin(), 0.0),
                            DVec3::new(a1.cos(), a1.sin(), 0.0),
                        );
                        let (b0, b1) = (d0 * r - DVec3::Z * hl, d1 * r - DVec3::Z * hl);
                        let (t0, t1) = (d0 * r + DVec3::Z * hl, d1 * r + DVec3::Z * hl);
                        b.vertex(b0, d0);
                        b.vertex(b1, d1);
                        b.vertex(t1, d1);
                        b.vertex(b0, d0);
                        b.vertex(t1, d1);
                        b.vertex(t0, d0);
                        b.tri_flat(DVec3::Z * hl, t0, t1);
                        b.tri_flat(-DVec3::Z * hl, b1, b0);
                    }
                }
                Shape::Cone {
                    radius_m, height_m, ..
                } => {
                    let (r, hh) = (*radius_m, 0.5 * height_m);
                    let n = segments_for_radius(r);
                    let k2 = (r / height_m).powi(2);
                    let apex = DVec3::Z * hh;
                    for k in 0..n {
                        let a0 = std::f64::consts::TAU * k as f64 / n as f64;
                        let a1 = std::f64::consts::TAU * (k + 1) as f64 / n as f64;
                        let am = 0.5 * (a0 + a1);
                        let d0 = DVec3::new(a0.cos(), a0.sin(), 0.0);
                        let d1 = DVec3::new(a1.cos(), a1.sin(), 0.0);
                        let dm = DVec3::new(am.cos(), am.sin(), 0.0);
                        // Normal of x²+y² = k²(h/2 − z)²: (x, y, k²·(h/2 − z)) ∝ (d, r/h).
                        let nrm = |d: DVec3| (d * r + DVec3::Z * (k2 * height_m)).normalize();
                        b.vertex(d0 * r - DVec3::Z * hh, nrm(d0));
                        b.vertex(d1 * r - DVec3::Z * hh, nrm(d1));
                        b.vertex(apex, nrm(dm));
                        b.tri_flat(
                            -DVec3::Z * hh,
                            d1 * r - DVec3::Z * hh,
                            d0 * r - DVec3::Z * hh,
                        );
                    }
                }
                Shape::Mesh {
                    vertices_m,
                    triangles,
                    ..
                } => {
                    for t in triangles {
                        let get =
                            |k: u32| vertices_m.get(k as usize).map(|v| DVec3::from_array(*v));
                        if let (Some(a), Some(c1), Some(c2)) = (get(t[0]), get(t[1]), get(t[2])) {
                            b.tri_flat(a, c1, c2);
                        }
                    }
                }
            }
        }
        SceneMesh { vertices: out }
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.vertices.len() / 3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sagitta_bound_holds() {
        for r in [0.05, 0.3, 1.0, 3.0] {
            let n = segments_for_radius(r) as f64;
            let sag = r * (1.0 - (std::f64::consts::PI / n).cos());
            assert!(sag <= MAX_SAGITTA_M + 1e-12, "r {r} sag {sag}");
        }
    }
}
