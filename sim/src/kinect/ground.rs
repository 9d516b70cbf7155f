//! The ground plane and its pits, cast analytically: the part of every view both renderers
//! share.
//!
//! The ground is the plane through the world origin with the scene's normal; only its upper
//! side is seen (the camera is above it). A pit is the inside of a box below a level ground:
//! a ray that meets the ground inside a pit's footprint continues to the pit's floor or one of
//! its walls. Overlapping pits are treated one at a time (the first pit in file order whose
//! footprint contains the ground point).
//!
//! Both renderers take the ground from [`GroundCaster::cast_row`], so they agree on it to the
//! bit: the CPU ray caster then tests the obstacles nearer than the ground, the GPU
//! rasterises only the obstacles and keeps, per pixel, the nearer of its fragment and the
//! ground. A whole-image plane costs a software rasteriser more than the row formula here,
//! which is one division, one square root and a few products per pixel.

use glam::{DMat3, DVec3};

use super::camera::{CameraPose, Intrinsics};
use super::ray::{Hit, FAR_M, NEAR_M};
use super::render::RowOut;
use crate::scene::{object_id, Scene};

/// A pit as an open-topped box.
#[derive(Debug, Clone)]
struct PitBox {
    center: DVec3,
    /// Local → world.
    rot: DMat3,
    /// World → local.
    inv: DMat3,
    half: DVec3,
    /// The footprint's corners on the ground plane, world metres.
    corners: [DVec3; 4],
}

/// The ground plane and pits of a scene, prepared for casting (done once).
#[derive(Debug, Clone)]
pub struct GroundCaster {
    normal: DVec3,
    pits: Vec<PitBox>,
}

impl GroundCaster {
    /// Prepares the ground and pits of `scene` (assumed valid, see [`Scene::validate`]).
    pub fn new(scene: &Scene) -> Self {
        let normal = DVec3::from_array(scene.ground.normal());
        let pits = scene
            .pits
            .iter()
            .map(|p| {
                let rot = DMat3::from_rotation_z(p.yaw_deg.to_radians());
                let center = DVec3::new(p.center_m[0], p.center_m[1], -0.5 * p.depth_m);
                let half = DVec3::new(0.5 * p.size_m[0], 0.5 * p.size_m[1], 0.5 * p.depth_m);
                let corners =
                    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(sx, sy)| {
                        let c = center + rot * DVec3::new(sx * half.x, sy * half.y, 0.0);
                        // On the plane n·p = 0.
                        DVec3::new(c.x, c.y, -(normal.x * c.x + normal.y * c.y) / normal.z)
                    });
                PitBox {
                    center,
                    rot,
                    inv: rot.transpose(),
                    half,
                    corners,
                }
            })
            .collect();
        GroundCaster { normal, pits }
    }

    /// The ground or pit surface along `o + t·d` with `NEAR_M ≤ t ≤ FAR_M`, if any.
    pub fn cast(&self, o: DVec3, d: DVec3) -> Option<Hit> {
        let n = self.normal;
        let nd = n.dot(d);
        let no = n.dot(o);
        if nd < 0.0 && no > 0.0 {
            let t = -no / nd;
            if let Some(pit) = self.pit_at(o + d * t) {
                return pit.exit(o, d).filter(in_range);
            }
            return in_range_t(t).then_some(Hit {
                t,
                normal: n,
                id: object_id::GROUND,
            });
        }
        // Camera below ground level: only a pit can be seen (from inside it).
        self.pits
            .iter()
            .find(|pit| {
                let l = pit.inv * (o - pit.center);
                l.abs().cmple(pit.half).all()
            })
            .and_then(|pit| pit.exit(o, d).filter(in_range))
    }

    /// The first pit whose footprint contains the ground point `p`.
    #[inline]
    fn pit_at(&self, p: DVec3) -> Option<&PitBox> {
        self.pits.iter().find(|pit| {
            let l = pit.inv * (p - pit.center);
            l.x.abs() <= pit.half.x && l.y.abs() <= pit.half.y
        })
    }

    /// Writes the ground (or pit) seen by row `v` of a camera at `pose` with intrinsics `k`
    /// into `out`: pixel `u` looks along `pose.rotation() · k.ray(u, v)`.
    pub fn cast_row(&self, pose: &CameraPose, k: &Intrinsics, v: usize, mut out: RowOut<'_>) {
        let rot = pose.rotation();
        let o = pose.position_m;
        let no = self.normal.dot(o);
        if no <= 0.0 {
            // Below the ground plane (inside a pit, or nowhere): the rare general case.
            return self.cast_row_general(o, rot, k, v, out);
        }
        // In the optical frame n·d is affine in u and |d|² quadratic: the loop below has no
        // branches and no matrix products, so it vectorises. It runs in f32 (four lanes): the
        // depth is stored as f32 anyway (the result is within 10⁻⁵ of the f64 cast even at
        // grazing rows, micrometres at the Kinect's ranges), and |cos θ| needs far less.
        let n_cam = rot.transpose() * self.normal;
        let y = (v as f64 - k.cy) / k.fy;
        let w = out.z_m.len();
        let (z_m, id, cos_incidence) = (
            &mut out.z_m[..w],
            &mut out.id[..w],
            &mut out.cos_incidence[..w],
        );
        let (cx, inv_fx) = (k.cx as f32, (1.0 / k.fx) as f32);
        let nd_0 = n_cam.y * y + n_cam.z;
        let (nd_x, nd_0f) = (n_cam.x as f32, nd_0 as f32);
        let (neg_no, len2_0) = (-no as f32, (y * y + 1.0) as f32);
        let (near, far) = (NEAR_M as f32, FAR_M as f32);
        for u in 0..w {
            let x = (u as f32 - cx) * inv_fx;
            let nd = nd_x * x + nd_0f;
            let t = neg_no / nd;
            let hit = (nd < 0.0) & (t >= near) & (t <= far);
            let cos = -nd / (x * x + len2_0).sqrt();
            z_m[u] = if hit { t } else { 0.0 };
            id[u] = if hit {
                object_id::GROUND
            } else {
                object_id::NONE
            };
            cos_incidence[u] = if hit { cos } else { 0.0 };
        }
        let inv_fx = 1.0 / k.fx;
        let Some((u0, u1)) = self.pit_columns(pose, k, v, w) else {
            return;
        };
        for u in u0..=u1 {
            let x = (u as f64 - k.cx) * inv_fx;
            let nd = n_cam.x * x + nd_0;
            if nd >= 0.0 {
                continue;
            }
            let d = rot * DVec3::new(x, y, 1.0);
            let Some(pit) = self.pit_at(o + d * (-no / nd)) else {
                continue;
            };
            out.set(u, pit.exit(o, d).filter(in_range), d);
        }
    }

    /// The columns `u0..=u1` of row `v` (of a `width`-pixel image) where the ground may lie
    /// inside a pit's footprint; `None` when it nowhere can. Each footprint is a convex
    /// quadrilateral on the ground plane, so its image is the convex quadrilateral of its
    /// projected corners (when all four are in front of the camera) and a row crosses it in
    /// one interval; 2 px of margin cover rounding. With a corner behind the camera the whole
    /// row is searched.
    fn pit_columns(
        &self,
        pose: &CameraPose,
        k: &Intrinsics,
        v: usize,
        width: usize,
    ) -> Option<(usize, usize)> {
        const MARGIN_PX: f64 = 2.0;
        if self.pits.is_empty() || width == 0 {
            return None;
        }
        let inv = pose.rotation().transpose();
        let row = v as f64;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for pit in &self.pits {
            let mut image = [(0.0, 0.0); 4];
            for (q, corner) in image.iter_mut().zip(&pit.corners) {
                let c = inv * (*corner - pose.position_m);
                if c.z <= 1e-9 {
                    return Some((0, width - 1));
                }
                *q = (k.fx * c.x / c.z + k.cx, k.fy * c.y / c.z + k.cy);
            }
            for e in 0..4 {
                let (a, b) = (image[e], image[(e + 1) % 4]);
                let (y0, y1) = (a.1.min(b.1) - MARGIN_PX, a.1.max(b.1) + MARGIN_PX);
                if row < y0 || row > y1 {
                    continue;
                }
                // Where the edge meets the row (clamped to the edge for rows in the margin).
                let x = if (b.1 - a.1).abs() < 1e-9 {
                    a.0.min(b.0)..=a.0.max(b.0)
                } else {
                    let t = ((row - a.1) / (b.1 - a.1)).clamp(0.0, 1.0);
                    let x = a.0 + t * (b.0 - a.0);
                    x..=x
                };
                lo = lo.min(*x.start());
                hi = hi.max(*x.end());
            }
        }
        if lo > hi {
            return None;
        }
        let last = (width - 1) as f64;
        let (lo, hi) = ((lo - MARGIN_PX).max(0.0), (hi + MARGIN_PX).min(last));
        (lo <= hi).then(|| (lo.floor() as usize, hi.ceil() as usize))
    }

    /// [`GroundCaster::cast_row`] one ray at a time.
    fn cast_row_general(
        &self,
        o: DVec3,
        rot: DMat3,
        k: &Intrinsics,
        v: usize,
        mut out: RowOut<'_>,
    ) {
        let inv_fx = 1.0 / k.fx;
        let y = (v as f64 - k.cy) / k.fy;
        for u in 0..out.z_m.len() {
            let d = rot * DVec3::new((u as f64 - k.cx) * inv_fx, y, 1.0);
            out.set(u, self.cast(o, d), d);
        }
    }
}

#[inline]
fn in_range_t(t: f64) -> bool {
    (NEAR_M..=FAR_M).contains(&t)
}

fn in_range(h: &Hit) -> bool {
    in_range_t(h.t)
}

impl PitBox {
    /// Where a ray inside the pit box leaves it (floor or a wall), with the inward normal.
    fn exit(&self, o: DVec3, d: DVec3) -> Option<Hit> {
        let lo = self.inv * (o - self.center);
        let ld = self.inv * d;
        let mut t_exit = f64::INFINITY;
        let mut n_exit = DVec3::Z;
        for axis in 0..3 {
            let dv = ld[axis];
            if dv.abs() < 1e-300 {
                continue;
            }
            let bound = if dv > 0.0 {
                self.half[axis]
            } else {
                -self.half[axis]
            };
            let t = (bound - lo[axis]) / dv;
            if t < t_exit {
                t_exit = t;
                let mut n = DVec3::ZERO;
                n[axis] = -dv.signum();
                n_exit = n;
            }
        }
        // Leaving through the open top means the ray never entered (it cannot happen for a
        // ray that crossed the ground plane inside the footprint going down).
        if !t_exit.is_finite() || n_exit.z < -0.5 {
            return None;
        }
        Some(Hit {
            t: t_exit,
            normal: self.rot * n_exit,
            id: object_id::DROP_OFF,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinect::camera::Mount;
    use crate::scene::{Ground, Pit};
    use glam::DQuat;

    fn intrinsics() -> Intrinsics {
        Intrinsics {
            fx: 58.0,
            fy: 58.0,
            cx: 31.5,
            cy: 23.5,
        }
    }

    /// The row formula against one general cast per pixel; returns how many pixels see a pit.
    fn assert_rows_match_rays(scene: &Scene, pose: &CameraPose) -> usize {
        let g = GroundCaster::new(scene);
        let k = intrinsics();
        let (w, h) = (64, 48);
        let (mut z, mut id, mut cos) = (vec![0.0f32; w], vec![0u16; w], vec![0.0f32; w]);
        let (mut zg, mut idg, mut cosg) = (vec![0.0f32; w], vec![0u16; w], vec![0.0f32; w]);
        let mut in_pit = 0;
        for v in 0..h {
            g.cast_row(
                pose,
                &k,
                v,
                RowOut {
                    z_m: &mut z,
                    id: &mut id,
                    cos_incidence: &mut cos,
                },
            );
            g.cast_row_general(
                pose.position_m,
                pose.rotation(),
                &k,
                v,
                RowOut {
                    z_m: &mut zg,
                    id: &mut idg,
                    cos_incidence: &mut cosg,
                },
            );
            for u in 0..w {
                assert_eq!(id[u], idg[u], "id at ({u}, {v})");
                assert!(
                    (z[u] - zg[u]).abs() <= 1e-6 * zg[u].max(1.0),
                    "z at ({u}, {v})"
                );
                assert!((cos[u] - cosg[u]).abs() <= 1e-6, "cos at ({u}, {v})");
            }
            in_pit += idg.iter().filter(|&&i| i == object_id::DROP_OFF).count();
        }
        in_pit
    }

    #[test]
    fn row_formula_equals_per_ray_cast() {
        let pit = Pit {
            name: None,
            center_m: [0.3, -0.2],
            size_m: [0.8, 0.5],
            depth_m: 0.4,
            yaw_deg: 25.0,
        };
        let level = Scene {
            pits: vec![pit],
            ..Scene::default()
        };
        let sloped = Scene {
            ground: Ground {
                slope_deg: 8.0,
                slope_direction_deg: 30.0,
                ..Ground::default()
            },
            ..Scene::default()
        };
        let mount = Mount::default();
        // Pit in full view, cut by the image border, and seen past the horizon (a footprint
        // corner behind the camera).
        for (x, y, z, roll, pitch) in [
            (0.0, 0.1, 1.5, 0.0, 0.2),
            (0.2, 0.1, 2.5, 0.3, 0.2),
            (0.1, 0.1, 0.8, -0.3, 0.2),
            (0.3, -0.2, 0.5, 0.0, 1.0),
        ] {
            let pose = CameraPose::from_vehicle(
                &mount,
                DVec3::new(x, y, z),
                DQuat::from_rotation_x(roll) * DQuat::from_rotation_y(pitch),
            );
            let seen = assert_rows_match_rays(&level, &pose);
            assert!(seen > 0, "the pit is in view from {x}, {y}, {z}");
            assert_rows_match_rays(&sloped, &pose);
        }
    }

    #[test]
    fn pit_floor_and_wall() {
        let scene = Scene {
            pits: vec![Pit {
                name: None,
                center_m: [0.0, 0.0],
                size_m: [2.0, 2.0],
                depth_m: 0.5,
                yaw_deg: 0.0,
            }],
            ..Scene::default()
        };
        let g = GroundCaster::new(&scene);
        let h = g
            .cast(DVec3::new(0.0, 0.0, 2.0), DVec3::new(0.0, 0.0, -1.0))
            .unwrap();
        assert!((h.t - 2.5).abs() < 1e-12);
        assert_eq!(h.id, object_id::DROP_OFF);
        // A slanted ray entering near x = 0.9 hits the x = +1 wall.
        let h = g
            .cast(DVec3::new(0.0, 0.0, 1.0), DVec3::new(1.0, 0.0, -1.0))
            .unwrap();
        assert!((h.t - 1.0).abs() < 1e-12, "{}", h.t);
        assert!((h.normal - DVec3::new(-1.0, 0.0, 0.0)).length() < 1e-12);
        // From inside the pit, below the ground plane, the floor is still seen.
        let h = g
            .cast(DVec3::new(0.0, 0.0, -0.2), DVec3::new(0.0, 0.0, -1.0))
            .unwrap();
        assert!((h.t - 0.3).abs() < 1e-12, "{}", h.t);
    }
}
