//! The CPU reference renderer: one analytic ray cast per pixel ([`RayScene`]), parallel over
//! rows with rayon. It is the oracle for the GPU path and the fallback without Vulkan.

use glam::DVec3;
use rayon::prelude::*;

use super::camera::{CameraPose, Intrinsics};
use super::raycast::RayScene;
use super::render::RenderOutput;
use crate::scene::{object_id, Scene};

/// Ray-casting renderer.
#[derive(Debug, Clone)]
pub struct CpuRenderer {
    scene: RayScene,
}

impl CpuRenderer {
    /// Prepares `scene` for ray casting.
    pub fn new(scene: &Scene) -> Self {
        CpuRenderer {
            scene: RayScene::new(scene),
        }
    }

    /// Renders the camera view (and, when `projector_offset_m` is `Some`, the projector view
    /// shifted by that much along optical x) into `out` (already sized).
    pub fn render(
        &self,
        pose: &CameraPose,
        k: &Intrinsics,
        projector_offset_m: Option<f64>,
        out: &mut RenderOutput,
    ) {
        let w = out.width as usize;
        if w == 0 {
            return;
        }
        let rot = pose.rotation();
        let o = pose.position_m;
        out.z_m
            .par_chunks_mut(w)
            .zip(out.id.par_chunks_mut(w))
            .zip(out.cos_incidence.par_chunks_mut(w))
            .enumerate()
            .for_each(|(v, ((zr, ir), cr))| {
                for u in 0..w {
                    let d = rot * k.ray(u as f64, v as f64);
                    match self.scene.cast(o, d) {
                        Some(h) => {
                            zr[u] = h.t as f32;
                            ir[u] = h.id;
                            cr[u] = (h.normal.dot(d).abs() / d.length()) as f32;
                        }
                        None => {
                            zr[u] = 0.0;
                            ir[u] = object_id::NONE;
                            cr[u] = 0.0;
                        }
                    }
                }
            });
        if let Some(off) = projector_offset_m {
            let p = pose.shifted_along_x(off);
            let po: DVec3 = p.position_m;
            out.projector_z_m
                .par_chunks_mut(w)
                .enumerate()
                .for_each(|(v, zr)| {
                    for (u, z) in zr.iter_mut().enumerate() {
                        let d = rot * k.ray(u as f64, v as f64);
                        *z = self.scene.cast(po, d).map_or(0.0, |h| h.t as f32);
                    }
                });
        }
    }
}
