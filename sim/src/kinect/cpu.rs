//! The CPU reference renderer: the ground row by row ([`super::ground`]), then one analytic
//! ray cast per pixel against the obstacles nearer than it ([`RayScene`]), parallel over rows
//! with rayon. It is the oracle for the GPU path and the fallback without Vulkan.

use super::camera::{CameraPose, Intrinsics};
use super::raycast::{RayScene, FAR_M};
use super::render::{RenderOutput, RowOut};
use crate::scene::Scene;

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
        out.par_rows(|v, row| self.render_row(pose, k, v, row));
        if let Some(off) = projector_offset_m {
            let p = pose.shifted_along_x(off);
            out.par_projector_rows(|v, row| self.render_row(&p, k, v, row));
        }
    }

    /// Row `v` of the view from `pose`: the ground, then any obstacle nearer than it.
    fn render_row(&self, pose: &CameraPose, k: &Intrinsics, v: usize, mut out: RowOut<'_>) {
        self.scene.ground().cast_row(pose, k, v, out.reborrow());
        let rot = pose.rotation();
        let o = pose.position_m;
        for u in 0..out.z_m.len() {
            let d = rot * k.ray(u as f64, v as f64);
            let ground = out.z_m[u];
            let t_max = if ground > 0.0 { ground as f64 } else { FAR_M };
            if let Some(h) = self.scene.cast_obstacles(o, d, t_max) {
                out.set(u, Some(h), d);
            }
        }
    }
}
