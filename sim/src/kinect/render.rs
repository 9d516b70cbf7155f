//! The renderers' common output: ideal per-pixel geometry, before any sensor error.

use glam::DVec3;
use rayon::prelude::*;

use super::ray::Hit;
use crate::scene::object_id;

/// Owned, reused per-frame buffers written by either renderer (row-major, `width × height`).
#[derive(Debug, Clone, Default)]
pub struct RenderOutput {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Optical-axis depth of the first surface, metres; 0 = no surface.
    pub z_m: Vec<f32>,
    /// Object id of that surface ([`crate::scene::object_id`]); `NONE` where `z_m` is 0.
    pub id: Vec<u16>,
    /// |cos| of the angle between the surface normal and the pixel ray.
    pub cos_incidence: Vec<f32>,
    /// Depth seen from the projector centre (same orientation and intrinsics, shifted along
    /// optical x), metres; 0 = no surface. Empty when projector shadows are off.
    pub projector_z_m: Vec<f32>,
}

impl RenderOutput {
    /// Resizes the buffers for a `width × height` image (allocates only when the size grows).
    pub fn resize(&mut self, width: u32, height: u32, with_projector: bool) {
        let n = width as usize * height as usize;
        self.width = width;
        self.height = height;
        self.z_m.resize(n, 0.0);
        self.id.resize(n, crate::scene::object_id::NONE);
        self.cos_incidence.resize(n, 0.0);
        self.projector_z_m
            .resize(if with_projector { n } else { 0 }, 0.0);
    }
}

/// One image row of a view: depth, object id and |cos θ| per pixel.
pub struct RowOut<'a> {
    /// Optical-axis depth, metres; 0 = no surface.
    pub z_m: &'a mut [f32],
    /// Object id ([`crate::scene::object_id`]); `NONE` where `z_m` is 0.
    pub id: &'a mut [u16],
    /// |cos| of the angle between the surface normal and the pixel ray.
    pub cos_incidence: &'a mut [f32],
}

impl RowOut<'_> {
    /// The same row, borrowed again (to hand to a caster and keep using afterwards).
    pub fn reborrow(&mut self) -> RowOut<'_> {
        RowOut {
            z_m: self.z_m,
            id: self.id,
            cos_incidence: self.cos_incidence,
        }
    }

    /// Writes pixel `u` from a cast along `d`: the hit's depth, id and |cos θ|, or no surface.
    #[inline]
    pub fn set(&mut self, u: usize, hit: Option<Hit>, d: DVec3) {
        match hit {
            Some(h) => {
                self.z_m[u] = h.t as f32;
                self.id[u] = h.id;
                self.cos_incidence[u] = (h.normal.dot(d).abs() / d.length()) as f32;
            }
            None => {
                self.z_m[u] = 0.0;
                self.id[u] = object_id::NONE;
                self.cos_incidence[u] = 0.0;
            }
        }
    }
}

impl RenderOutput {
    /// Calls `f(v, row)` for every row `v` of the camera view, rows in parallel.
    pub fn par_rows(&mut self, f: impl Fn(usize, RowOut<'_>) + Sync + Send) {
        let w = self.width as usize;
        if w == 0 {
            return;
        }
        self.z_m
            .par_chunks_mut(w)
            .zip(self.id.par_chunks_mut(w))
            .zip(self.cos_incidence.par_chunks_mut(w))
            .enumerate()
            .for_each(|(v, ((z_m, id), cos_incidence))| {
                f(
                    v,
                    RowOut {
                        z_m,
                        id,
                        cos_incidence,
                    },
                )
            });
    }

    /// Calls `f(v, row)` for every row `v` of the projector view, rows in parallel. Only the
    /// depth is kept: the row's id and incidence are per-thread scratch.
    pub fn par_projector_rows(&mut self, f: impl Fn(usize, RowOut<'_>) + Sync + Send) {
        let w = self.width as usize;
        if w == 0 {
            return;
        }
        self.projector_z_m
            .par_chunks_mut(w)
            .enumerate()
            .for_each_init(
                || (vec![0u16; w], vec![0.0f32; w]),
                |(id, cos_incidence), (v, z_m)| {
                    f(
                        v,
                        RowOut {
                            z_m,
                            id,
                            cos_incidence,
                        },
                    )
                },
            );
    }
}
