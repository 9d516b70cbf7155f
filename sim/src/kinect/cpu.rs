//! The CPU reference renderer: the ground row by row ([`super::ground`]), then one analytic
//! ray cast per pixel against the obstacles nearer than it ([`RayScene`]), parallel over rows
//! with rayon. It is the oracle for the GPU path and the fallback without Vulkan.
//!
//! Obstacles are culled before the per-pixel loop: once per row by the row's [`Frustum`]
//! (through the scene's bounding-volume hierarchy), then per run of [`RUN_PX`] pixels from the
//! row's list, each frustum reaching only as deep as the ground under its pixels. A pixel then
//! tests only the few obstacles its run can see, so the cost follows what is in view rather
//! than the size of the scene, and the frame is bit for bit the one testing every obstacle for
//! every pixel gives ([`CpuRenderer::render_reference`]).

use super::camera::{CameraPose, Intrinsics};
use super::ray::FAR_M;
use super::raycast::{Frustum, RayScene};
use super::render::{RenderOutput, RowOut};
use crate::scene::Scene;

/// Pixels per run of a row that share one obstacle list.
pub const RUN_PX: usize = 32;

/// Ray-casting renderer.
#[derive(Debug, Clone)]
pub struct CpuRenderer {
    scene: RayScene,
}

/// How a row's obstacles are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Search {
    /// Row and run frusta through the hierarchy.
    Culled,
    /// Every obstacle for every pixel, in file order.
    Linear,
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
        self.render_with(Search::Culled, pose, k, projector_offset_m, out);
    }

    /// [`CpuRenderer::render`] testing every obstacle for every pixel
    /// ([`RayScene::cast_obstacles_linear`]): the reference the culled render must equal bit
    /// for bit. Its cost grows linearly with the obstacles; for tests.
    pub fn render_reference(
        &self,
        pose: &CameraPose,
        k: &Intrinsics,
        projector_offset_m: Option<f64>,
        out: &mut RenderOutput,
    ) {
        self.render_with(Search::Linear, pose, k, projector_offset_m, out);
    }

    fn render_with(
        &self,
        search: Search,
        pose: &CameraPose,
        k: &Intrinsics,
        projector_offset_m: Option<f64>,
        out: &mut RenderOutput,
    ) {
        out.par_rows(|v, row| self.render_row(search, pose, k, v, row));
        if let Some(off) = projector_offset_m {
            let p = pose.shifted_along_x(off);
            out.par_projector_rows(|v, row| self.render_row(search, &p, k, v, row));
        }
    }

    /// Row `v` of the view from `pose`: the ground, then any obstacle nearer than it.
    fn render_row(
        &self,
        search: Search,
        pose: &CameraPose,
        k: &Intrinsics,
        v: usize,
        mut out: RowOut<'_>,
    ) {
        self.scene.ground().cast_row(pose, k, v, out.reborrow());
        if !self.scene.has_obstacles() {
            return;
        }
        let rot = pose.rotation();
        let o = pose.position_m;
        let w = out.z_m.len();
        // The obstacles of a pixel lie nearer than its ground (or the far plane).
        let limit = |z: f32| if z > 0.0 { z as f64 } else { FAR_M };
        let cast = |u: usize, candidates: Option<&[u32]>, out: &mut RowOut<'_>| {
            let d = rot * k.ray(u as f64, v as f64);
            let t_max = limit(out.z_m[u]);
            let hit = match candidates {
                Some(c) => self.scene.cast_obstacles_among(c, o, d, t_max),
                None => self.scene.cast_obstacles_linear(o, d, t_max),
            };
            if let Some(h) = hit {
                out.set(u, Some(h), d);
            }
        };
        if search == Search::Linear {
            for u in 0..w {
                cast(u, None, &mut out);
            }
            return;
        }
        let vf = v as f64;
        let deepest = |z: &[f32]| z.iter().map(|&z| limit(z)).fold(0.0, f64::max);
        let row = Frustum::of_pixels(o, rot, k, (0.0, (w - 1) as f64), (vf, vf), deepest(out.z_m));
        let mut in_row = Vec::new();
        self.scene.obstacles_in(&row, &mut in_row);
        if in_row.is_empty() {
            return;
        }
        let mut in_run = Vec::with_capacity(in_row.len());
        for start in (0..w).step_by(RUN_PX) {
            let end = (start + RUN_PX).min(w);
            let run = Frustum::of_pixels(
                o,
                rot,
                k,
                (start as f64, (end - 1) as f64),
                (vf, vf),
                deepest(&out.z_m[start..end]),
            );
            self.scene.obstacles_among(&in_row, &run, &mut in_run);
            if in_run.is_empty() {
                continue;
            }
            for u in start..end {
                cast(u, Some(&in_run), &mut out);
            }
        }
    }
}
