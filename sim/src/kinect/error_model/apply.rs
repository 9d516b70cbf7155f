//! The per-frame pass: ideal render → Kinect millimetres, parallel over rows.
//!
//! Every random draw is a counter-based hash of (seed, stream, frame index, pixel index), so
//! the output does not depend on how rayon splits the rows.

use glam::DVec3;
use rayon::prelude::*;

use super::blobs::{BlobField, CellCache};
use super::by_range::ByRange;
use super::edges::{EdgeBlocks, BLOCK, REACH_PX};
use super::fastmath::{
    acos_approx, max_abs_table_normal, normal_table, round_fast, round_to_i64, table_normal_in,
};
use super::lattice::Lattice;
use super::noise::{axial_sigma_m, lateral_sigma_px};
use super::{ErrorModel, ProjectorSide, ShadowMethod};
use crate::kinect::camera::{CameraPose, Intrinsics};
use crate::kinect::render::RenderOutput;
use crate::rng::{hash3_prefix, hash4_last, stream};
use crate::scene::{Material, Scene};

/// Salt of the material-dropout blob field.
const SALT_MATERIAL: u64 = 1;
/// Salt of the sunlight-hole blob field.
const SALT_SUN: u64 = 2;

/// The error model prepared for one scene and seed (blob fields, material table).
#[derive(Debug, Clone)]
pub struct ErrorApplier {
    model: ErrorModel,
    seed: u64,
    materials: Vec<Material>,
    ground_material: Material,
    sun: Vec<SunRect>,
    material_field: BlobField,
    sun_field: BlobField,
    cos_grazing: f64,
    /// σ_L (px) by |cos θ| in steps of 1/[`LATERAL_TABLE_STEPS`].
    lateral_by_cos: Vec<f64>,
    /// Up to this σ_L no jitter draw reaches beyond [`REACH_PX`].
    jitter_skip_sigma_px: f64,
    /// No obstacle and not the ground has a material that drops out.
    all_diffuse: bool,
    /// Send every pixel down the general path (tests compare the two paths).
    general_only: bool,
    /// Material-field threshold of a specular surface by range.
    specular_threshold: ByRange,
    /// Material-field threshold of an IR-absorbing surface.
    ir_absorbing_threshold: f64,
    /// (z / reference range)^(2·steepness) of the sunlight model, by range.
    sun_range_term: ByRange,
}

/// Flag bit: the projector cannot light the pixel.
const IN_SHADOW: u8 = 0b01;

/// Per-frame buffers of [`ErrorApplier::apply`], kept between frames.
#[derive(Debug, Default, Clone)]
pub struct FrameScratch {
    /// One byte a pixel: [`IN_SHADOW`].
    flags: Vec<u8>,
    edges: EdgeBlocks,
    /// Per 8×8 block: whether its pixels take [`ErrorApplier::plain_pixel`].
    plain: Vec<bool>,
}

/// Steps of the σ_L-by-cos θ table (the render stores cos θ to 1/65535 anyway).
const LATERAL_TABLE_STEPS: usize = 1024;

/// What one frame's pixels share: the camera rotation and the tables.
struct FrameTables<'a> {
    /// `hash4(seed, KINECT_PIXELS, frame, ·)` up to the pixel index.
    hash_prefix: u64,
    lattice: Option<&'a Lattice>,
    lateral: &'a [f64],
    /// Per-pixel flags ([`IN_SHADOW`]).
    flags: &'a [u8],
    /// The standard-normal table.
    normal: &'static [f32; 4096],
    /// World ray of pixel (u, v), scaled to unit optical depth: `ray_0 + u·ray_u + v·ray_v`.
    ray_0: DVec3,
    ray_u: DVec3,
    ray_v: DVec3,
    /// Where jitter may change a pixel.
    edges: &'a EdgeBlocks,
    /// Image size, pixels.
    width: usize,
    height: usize,
}

/// σ_L in pixels from the by-cos table, for a surface seen at |cos θ| = `cos`.
#[inline]
fn lateral_sigma(table: &[f64], cos: f32) -> f64 {
    let i = (cos.clamp(0.0, 1.0) * LATERAL_TABLE_STEPS as f32 + 0.5) as usize;
    table[i.min(LATERAL_TABLE_STEPS)]
}

impl FrameTables<'_> {
    /// σ_L in pixels for a surface seen at |cos θ| = `cos`.
    #[inline]
    fn lateral_sigma_px(&self, cos: f32) -> f64 {
        lateral_sigma(self.lateral, cos)
    }
}

/// A sun patch with its rotation precomputed.
#[derive(Debug, Clone, Copy)]
struct SunRect {
    cx: f64,
    cy: f64,
    c: f64,
    s: f64,
    hx: f64,
    hy: f64,
    e: f64,
    /// (e / E½)^k: the irradiance factor of snr^−k when this patch alone lights a point.
    term: f64,
}

impl SunRect {
    /// Half-extents of the patch's axis-aligned bounding box.
    fn half_extent_xy(&self) -> (f64, f64) {
        (
            self.c.abs() * self.hx + self.s.abs() * self.hy,
            self.s.abs() * self.hx + self.c.abs() * self.hy,
        )
    }

    #[inline]
    fn contains(&self, x: f64, y: f64) -> bool {
        let (dx, dy) = (x - self.cx, y - self.cy);
        let lx = self.c * dx + self.s * dy;
        let ly = -self.s * dx + self.c * dy;
        lx.abs() <= self.hx && ly.abs() <= self.hy
    }
}

/// The irradiance factor (e / E½)^k of snr^−k at world (x, y), or `None` in the shade.
#[inline]
fn irradiance_term(patches: &[SunRect], s: &super::SunlightModel, x: f64, y: f64) -> Option<f64> {
    let mut lit = patches.iter().filter(|p| p.contains(x, y));
    let first = lit.next()?;
    match lit.next() {
        // One patch (the usual case): its factor was computed once.
        None => Some(first.term),
        Some(second) => {
            let e = first.e + second.e + lit.map(|p| p.e).sum::<f64>();
            Some((e / s.half_loss_irradiance_w_m2).powf(s.steepness))
        }
    }
}

/// The blob fields' last lattice cells, per row (see [`CellCache`]).
#[derive(Debug, Default)]
struct BlobCells {
    material: CellCache,
    sun: CellCache,
}

/// Per-frame inputs besides the render.
#[derive(Debug, Clone, Copy)]
pub struct ErrorContext {
    /// Camera intrinsics.
    pub intrinsics: Intrinsics,
    /// Camera pose of the frame.
    pub pose: CameraPose,
    /// Projector–camera baseline, metres.
    pub baseline_m: f64,
    /// Frame counter (for the per-pixel hash).
    pub frame_index: u64,
}

impl ErrorApplier {
    /// Prepares `model` for `scene` with `seed`.
    pub fn new(model: &ErrorModel, scene: &Scene, seed: u64) -> Self {
        let material_field = BlobField::new(seed, SALT_MATERIAL, model.materials.blob_size_m);
        let (mm, sun) = (&model.materials, &model.sunlight);
        ErrorApplier {
            specular_threshold: ByRange::new(|z| material_field.threshold(specular_dropout(mm, z))),
            ir_absorbing_threshold: material_field.threshold(mm.ir_absorbing_dropout),
            sun_range_term: ByRange::new(|z| sun_range_term(sun, z)),
            model: model.clone(),
            seed,
            materials: scene.obstacles.iter().map(|o| o.material).collect(),
            ground_material: scene.ground.material,
            sun: scene
                .sun_patches
                .iter()
                .filter(|p| p.irradiance_w_m2 > 0.0)
                .map(|p| {
                    let (sn, cs) = p.yaw_deg.to_radians().sin_cos();
                    SunRect {
                        cx: p.center_m[0],
                        cy: p.center_m[1],
                        c: cs,
                        s: sn,
                        hx: 0.5 * p.size_m[0],
                        hy: 0.5 * p.size_m[1],
                        e: p.irradiance_w_m2,
                        term: (p.irradiance_w_m2 / sun.half_loss_irradiance_w_m2)
                            .powf(sun.steepness),
                    }
                })
                .collect(),
            material_field,
            general_only: false,
            all_diffuse: scene.ground.material == Material::Diffuse
                && scene
                    .obstacles
                    .iter()
                    .all(|o| o.material == Material::Diffuse),
            sun_field: BlobField::new(seed, SALT_SUN, model.sunlight.blob_size_m),
            cos_grazing: model.grazing.max_angle_deg.to_radians().cos(),
            lateral_by_cos: (0..=LATERAL_TABLE_STEPS)
                .map(|i| {
                    let cos = i as f64 / LATERAL_TABLE_STEPS as f64;
                    lateral_sigma_px(&model.lateral_jitter, cos.acos())
                })
                .collect(),
            // |round(σ·N)| ≤ R whenever σ·max|N| < R + ½.
            jitter_skip_sigma_px: (REACH_PX as f64 + 0.5) / max_abs_table_normal() * (1.0 - 1e-9),
        }
    }

    /// Whether the renderer must produce the projector view.
    pub fn needs_projector(&self) -> bool {
        self.model.shadows.enabled && self.model.shadows.method == ShadowMethod::ProjectorView
    }

    /// Marks, per pixel, whether the projector cannot light it (epipolar method, see
    /// [`ShadowMethod::Epipolar`]); `mask` is resized to the image. All zero when shadows are
    /// off or use the projector view.
    pub fn shadow_mask(&self, render: &RenderOutput, ctx: &ErrorContext, mask: &mut Vec<u8>) {
        let w = render.width as usize;
        mask.resize(render.z_m.len(), 0);
        let sh = &self.model.shadows;
        if w == 0 || !sh.enabled || sh.method != ShadowMethod::Epipolar {
            mask.fill(0);
            return;
        }
        let inv_fb = 1.0 / (ctx.intrinsics.fx * ctx.baseline_m);
        let right = sh.projector_side == ProjectorSide::Right;
        mask.par_chunks_mut(w)
            .zip(render.z_m.par_chunks(w))
            .for_each(|(mrow, zrow)| {
                let mut best = f64::NEG_INFINITY;
                let mut visit = |u: usize| {
                    let z = zrow[u] as f64;
                    // Projector on the right: s = 1/z − u/(f·b), running max from the right.
                    let col = if right { -(u as f64) } else { u as f64 } * inv_fb;
                    if z > 0.0 {
                        let inv = 1.0 / z;
                        let s = inv + col;
                        // Depth tolerance dz as an inverse-depth tolerance (first order).
                        let tol = (sh.tolerance_m + sh.tolerance_rel * z) * inv * inv;
                        mrow[u] = if best > s + tol { IN_SHADOW } else { 0 };
                        best = best.max(s);
                    } else {
                        mrow[u] = 0;
                    }
                };
                if right {
                    (0..w).rev().for_each(&mut visit);
                } else {
                    (0..w).for_each(&mut visit);
                }
            });
    }

    /// Projector offset along optical x, metres.
    pub fn projector_offset_m(&self, baseline_m: f64) -> f64 {
        match self.model.shadows.projector_side {
            ProjectorSide::Right => baseline_m,
            ProjectorSide::Left => -baseline_m,
        }
    }

    fn material(&self, id: u16) -> Material {
        match crate::scene::object_id::obstacle_index(id) {
            Some(i) => self
                .materials
                .get(i)
                .copied()
                .unwrap_or(self.ground_material),
            None => self.ground_material,
        }
    }

    /// Writes the Kinect reading of `render` into `out_mm` (0 = no reading), using `scratch`
    /// (reused between frames) for the per-pixel flags: projector shadow and nearness to a
    /// discontinuity.
    pub fn apply(
        &self,
        render: &RenderOutput,
        ctx: &ErrorContext,
        scratch: &mut FrameScratch,
        out_mm: &mut [u16],
    ) {
        let w = render.width as usize;
        if w == 0 {
            return;
        }
        if self.is_clean() {
            // The ideal preset: depth to millimetres, nothing else to decide per pixel.
            out_mm
                .par_chunks_mut(w)
                .zip(render.z_m.par_chunks(w))
                .for_each(|(row, zr)| {
                    for (px, &z) in row.iter_mut().zip(zr) {
                        *px = if z > 0.0 { self.to_mm(z as f64) } else { 0 };
                    }
                });
            return;
        }
        self.shadow_mask(render, ctx, &mut scratch.flags);
        if self.model.lateral_jitter.enabled {
            let skip = self.jitter_skip_sigma_px;
            scratch.edges.mark(
                &render.z_m,
                &render.id,
                &render.cos_incidence,
                w,
                self.model.lateral_jitter.discontinuity,
                |cos| lateral_sigma(&self.lateral_by_cos, cos) > skip,
            );
        }
        let rot = ctx.pose.rotation();
        let lattice = self
            .model
            .quantisation
            .enabled
            .then(|| Lattice::new(&self.model, ctx.intrinsics.fx, ctx.baseline_m));
        let k = &ctx.intrinsics;
        let ray_u = rot.x_axis / k.fx;
        let ray_v = rot.y_axis / k.fy;
        let frame = FrameTables {
            ray_0: rot.z_axis - ray_u * k.cx - ray_v * k.cy,
            ray_u,
            ray_v,
            hash_prefix: hash3_prefix(self.seed, stream::KINECT_PIXELS, ctx.frame_index),
            lattice: lattice.as_ref(),
            lateral: &self.lateral_by_cos,
            flags: &scratch.flags,
            normal: normal_table(),
            edges: &scratch.edges,
            width: w,
            height: render.z_m.len() / w,
        };
        let plain = &mut scratch.plain;
        let (bw, bh) = (w.div_ceil(BLOCK), frame.height.div_ceil(BLOCK));
        plain.clear();
        plain.resize(bw * bh, false);
        if self.plain_blocks_possible() {
            plain.par_chunks_mut(bw).enumerate().for_each(|(by, row)| {
                for (bx, p) in row.iter_mut().enumerate() {
                    *p = self.block_is_plain(&frame, ctx, bx, by);
                }
            });
        }
        let plain = &scratch.plain;
        out_mm.par_chunks_mut(w).enumerate().for_each(|(v, row)| {
            let mut cells = BlobCells::default();
            for (b, chunk) in row.chunks_mut(BLOCK).enumerate() {
                let u0 = b * BLOCK;
                if plain[(v / BLOCK) * bw + b] {
                    for (du, px) in chunk.iter_mut().enumerate() {
                        *px = self.plain_pixel(render, &frame, v * w + u0 + du);
                    }
                } else {
                    for (du, px) in chunk.iter_mut().enumerate() {
                        *px = self.pixel(render, ctx, &frame, &mut cells, u0 + du, v);
                    }
                }
            }
        });
    }

    /// Whether any block can take [`ErrorApplier::plain_pixel`]: not when the projector-view
    /// shadow test runs (it needs every pixel's geometry).
    fn plain_blocks_possible(&self) -> bool {
        !(self.general_only || self.needs_projector())
    }

    /// Whether block (bx, by) can take [`ErrorApplier::plain_pixel`] (given
    /// [`ErrorApplier::plain_blocks_possible`]): no jitter draw can change its pixels, no
    /// material dropout can take them, and no sun patch can reach them.
    fn block_is_plain(
        &self,
        frame: &FrameTables,
        ctx: &ErrorContext,
        bx: usize,
        by: usize,
    ) -> bool {
        let m = &self.model;
        let edges = frame.edges;
        // Without jitter there is no block analysis: only the simplest scenes qualify.
        if !m.lateral_jitter.enabled {
            return (!m.materials.enabled || self.all_diffuse) && !self.sunlit_scene();
        }
        let Some(id) = edges.smooth_id(bx, by) else {
            return false;
        };
        let materials_matter = m.materials.enabled && !self.all_diffuse;
        if materials_matter && self.material(id) != Material::Diffuse {
            return false;
        }
        !self.sunlit_scene() || !self.block_may_be_sunlit(frame, ctx, bx, by)
    }

    /// Whether sunlight holes are on and the scene has a sun patch.
    fn sunlit_scene(&self) -> bool {
        self.model.sunlight.enabled && !self.sun.is_empty()
    }

    /// Whether any pixel of smooth block (bx, by) may lie in a sun patch. Its surface points
    /// are o + z·ray(u, v) with (u, v) in the block and z within the window's depth range, so
    /// they lie in the convex hull of the eight points at the corner rays and the two
    /// extreme depths: the block is sun-free when that hull's bounding box misses every
    /// patch's.
    fn block_may_be_sunlit(
        &self,
        frame: &FrameTables,
        ctx: &ErrorContext,
        bx: usize,
        by: usize,
    ) -> bool {
        let (w, h) = (frame.width, frame.height);
        let (u0, v0) = ((bx * BLOCK) as f64, (by * BLOCK) as f64);
        let u1 = (((bx + 1) * BLOCK).min(w) - 1) as f64;
        let v1 = (((by + 1) * BLOCK).min(h) - 1) as f64;
        let (lo, hi) = frame.edges.depth_range(bx, by);
        let o = ctx.pose.position_m;
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for (u, v) in [(u0, v0), (u1, v0), (u0, v1), (u1, v1)] {
            let ray = frame.ray_0 + frame.ray_u * u + frame.ray_v * v;
            for z in [lo as f64, hi as f64] {
                let p = o + ray * z;
                (x0, x1, y0, y1) = (x0.min(p.x), x1.max(p.x), y0.min(p.y), y1.max(p.y));
            }
        }
        // A millimetre of margin covers the rounding of the per-pixel world point.
        const MARGIN_M: f64 = 1e-3;
        self.sun.iter().any(|s| {
            let (ex, ey) = s.half_extent_xy();
            x0 - MARGIN_M <= s.cx + ex
                && x1 + MARGIN_M >= s.cx - ex
                && y0 - MARGIN_M <= s.cy + ey
                && y1 + MARGIN_M >= s.cy - ey
        })
    }

    /// [`ErrorApplier::pixel`] for a pixel of a plain block: its own sample, no material or
    /// sunlight dropout, no projector-view test — only range, grazing, the epipolar shadow
    /// flag, noise and quantisation. Same result as the general path, bit for bit.
    #[inline]
    fn plain_pixel(&self, r: &RenderOutput, frame: &FrameTables, idx: usize) -> u16 {
        let z = r.z_m[idx] as f64;
        if z <= 0.0 {
            return 0;
        }
        let cos = (r.cos_incidence[idx] as f64).clamp(0.0, 1.0);
        if self.model.grazing.enabled && cos < self.cos_grazing {
            return 0;
        }
        if frame.flags[idx] & IN_SHADOW != 0 {
            return 0;
        }
        self.reading(frame, z, cos, hash4_last(frame.hash_prefix, idx as u64))
    }

    #[inline]
    fn pixel(
        &self,
        r: &RenderOutput,
        ctx: &ErrorContext,
        frame: &FrameTables,
        cells: &mut BlobCells,
        u: usize,
        v: usize,
    ) -> u16 {
        let m = &self.model;
        let w = r.width as usize;
        let h = r.height as usize;
        let idx = v * w + u;
        let z0 = r.z_m[idx] as f64;
        let hash = hash4_last(frame.hash_prefix, idx as u64);
        let (mut su, mut sv) = (u, v);
        // Lateral jitter: only across a discontinuity does the sample change.
        // Away from discontinuities, and with draws that cannot leave the checked window, the
        // jitter cannot change the pixel (see `edges`): skip the draws.
        if m.lateral_jitter.enabled && frame.edges.near_edge(u, v) {
            let sigma = frame.lateral_sigma_px(r.cos_incidence[idx]);
            // Bits below the 12 the axial draw uses: independent draws from the same hash.
            let du = round_to_i64(sigma * table_normal_in(frame.normal, hash << 12));
            let dv = round_to_i64(sigma * table_normal_in(frame.normal, hash << 24));
            let nu = (u as i64 + du).clamp(0, w as i64 - 1) as usize;
            let nv = (v as i64 + dv).clamp(0, h as i64 - 1) as usize;
            let j = nv * w + nu;
            let zj = r.z_m[j] as f64;
            let jump = r.id[j] != r.id[idx]
                || (zj - z0).abs() > m.lateral_jitter.discontinuity * z0.max(zj);
            if jump {
                su = nu;
                sv = nv;
            }
        }
        let sidx = sv * w + su;
        let z = r.z_m[sidx] as f64;
        if z <= 0.0 {
            return 0;
        }
        let cos = (r.cos_incidence[sidx] as f64).clamp(0.0, 1.0);
        if m.grazing.enabled && cos < self.cos_grazing {
            return 0;
        }
        if frame.flags[sidx] & IN_SHADOW != 0 {
            return 0;
        }
        let k = &ctx.intrinsics;
        if m.shadows.enabled && !r.projector_z_m.is_empty() {
            let off = self.projector_offset_m(ctx.baseline_m);
            let up = su as f64 - k.fx * off / z;
            if up >= 0.0 && up <= (w - 1) as f64 {
                let u0 = up.floor() as usize;
                let u1 = (u0 + 1).min(w - 1);
                let row = sv * w;
                let p0 = r.projector_z_m[row + u0] as f64;
                let p1 = r.projector_z_m[row + u1] as f64;
                let tol = m.shadows.tolerance_m + m.shadows.tolerance_rel * z;
                // A projector pixel with no surface (0) cannot occlude.
                let occ = |p: f64| p > 0.0 && z > p + tol;
                if occ(p0) && occ(p1) {
                    return 0;
                }
            }
        }
        let mat = self.material(r.id[sidx]);
        let need_mat = m.materials.enabled && mat != Material::Diffuse;
        let need_sun = self.sunlit_scene();
        if need_mat || need_sun {
            let ray = frame.ray_0 + frame.ray_u * su as f64 + frame.ray_v * sv as f64;
            let p = ctx.pose.position_m + ray * z;
            if need_mat {
                let threshold = match mat {
                    Material::Specular => self.specular_threshold.at(z, |z| {
                        self.material_field
                            .threshold(specular_dropout(&m.materials, z))
                    }),
                    Material::IrAbsorbing => self.ir_absorbing_threshold,
                    Material::Diffuse => f64::NEG_INFINITY,
                };
                if self
                    .material_field
                    .below_threshold(p, threshold, &mut cells.material)
                {
                    return 0;
                }
            }
            if need_sun {
                let s = &m.sunlight;
                if let Some(lit) = irradiance_term(&self.sun, s, p.x, p.y) {
                    // snr^−k = (e / E½)^k · (z / r_ref)^2k; the range factor is tabulated.
                    let range = self.sun_range_term.at(z, |z| sun_range_term(s, z));
                    let p_valid = 1.0 / (1.0 + lit * range);
                    let threshold = self.sun_field.threshold(p_valid);
                    if !self.sun_field.below_threshold(p, threshold, &mut cells.sun) {
                        return 0;
                    }
                }
            }
        }
        self.reading(frame, z, cos, hash)
    }

    /// The reading of a surface at depth `z` > 0 seen at |cos θ| = `cos` that no dropout took:
    /// axial noise (drawn from `hash`), quantisation and the range limit.
    #[inline]
    fn reading(&self, frame: &FrameTables, z: f64, cos: f64, hash: u64) -> u16 {
        let m = &self.model;
        if let Some(lattice) = frame.lattice {
            // Fast path: noise and rounding in disparity-lattice units (see `lattice`).
            let d = lattice.steps(z);
            let mut dq = d;
            if m.axial_noise.enabled {
                let theta = if cos < 0.5 { acos_approx(cos) } else { 0.0 };
                dq += lattice.sigma(d, theta) * table_normal_in(frame.normal, hash);
            }
            return lattice.mm(round_to_i64(dq));
        }
        // Quantisation off: noise in depth, no lattice.
        let mut zq = z;
        if m.axial_noise.enabled {
            // The angle term only exists above 60° (cos θ < 0.5): skip the arccos below.
            let theta = if cos < 0.5 { acos_approx(cos) } else { 0.0 };
            zq += axial_sigma_m(&m.axial_noise, z, theta) * table_normal_in(frame.normal, hash);
        }
        if zq <= 0.0 {
            return 0;
        }
        self.to_mm(zq)
    }

    /// A depth in metres as the sensor's millimetre reading (0 outside the range).
    #[inline]
    fn to_mm(&self, z_m: f64) -> u16 {
        let m = &self.model;
        let mm = round_fast(z_m * 1000.0);
        if m.range.enabled && (mm < m.range.min_m * 1000.0 || mm > m.range.max_m * 1000.0) {
            return 0;
        }
        if !(1.0..65535.0).contains(&mm) {
            return 0;
        }
        mm as u16
    }

    /// Whether every part that changes a pixel's value is off (the range limit may stay).
    fn is_clean(&self) -> bool {
        let m = &self.model;
        !(m.quantisation.enabled
            || m.axial_noise.enabled
            || m.lateral_jitter.enabled
            || m.shadows.enabled
            || m.grazing.enabled
            || m.materials.enabled
            || m.sunlight.enabled)
    }
}

/// Dropout probability of a specular surface at range `z_m`.
fn specular_dropout(m: &super::MaterialModel, z_m: f64) -> f64 {
    (m.specular_dropout_at_1m * z_m.powf(-m.specular_range_exponent)).min(1.0)
}

/// The range factor (z / r_ref)^(2k) of the sunlight model's snr^−k.
fn sun_range_term(s: &super::SunlightModel, z_m: f64) -> f64 {
    (z_m / s.reference_range_m).powf(2.0 * s.steepness)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinect::camera::Mount;
    use crate::kinect::cpu::CpuRenderer;
    use crate::scene::{Obstacle, Shape};
    use glam::DQuat;

    /// The plain-block path must give the general path's bytes: a scene with diffuse and
    /// specular obstacles (so both material branches run), shadows, jitter and grazing on.
    #[test]
    fn plain_blocks_equal_the_general_path_bit_for_bit() {
        let mut scene = Scene::default();
        for (i, material) in [Material::Diffuse, Material::Specular, Material::IrAbsorbing]
            .into_iter()
            .enumerate()
        {
            scene.obstacles.push(Obstacle {
                name: None,
                material,
                shape: Shape::Box {
                    center_m: [-0.4 + 0.4 * i as f64, 0.1 * i as f64, 0.25],
                    size_m: [0.25, 0.3, 0.5],
                    rpy_deg: [0.0, 0.0, 20.0 * i as f64],
                },
            });
        }
        let k = Intrinsics {
            fx: 290.0,
            fy: 290.0,
            cx: 159.5,
            cy: 119.5,
        };
        let mut render = RenderOutput::default();
        render.resize(320, 240, false);
        let pose = CameraPose::from_vehicle(
            &Mount::default(),
            DVec3::new(0.05, -0.1, 1.6),
            DQuat::from_rotation_x(0.15),
        );
        CpuRenderer::new(&scene).render(&pose, &k, None, &mut render);
        let ctx = ErrorContext {
            intrinsics: k,
            pose,
            baseline_m: 0.075,
            frame_index: 7,
        };
        for (all_diffuse, sunlit) in [(false, false), (true, false), (false, true)] {
            let mut s = scene.clone();
            if all_diffuse {
                s.obstacles
                    .iter_mut()
                    .for_each(|o| o.material = Material::Diffuse);
            }
            if sunlit {
                // Over part of the view and one obstacle: blocks on both sides of its border.
                s.sun_patches.push(crate::scene::SunPatch {
                    center_m: [0.3, 0.2],
                    size_m: [0.6, 0.5],
                    irradiance_w_m2: 400.0,
                    yaw_deg: 30.0,
                });
            }
            let fast = ErrorApplier::new(&ErrorModel::default(), &s, 3);
            let general = ErrorApplier {
                general_only: true,
                ..fast.clone()
            };
            assert!(fast.plain_blocks_possible() && !general.plain_blocks_possible());
            let mut scratch = FrameScratch::default();
            let (mut a, mut b) = (vec![0u16; 320 * 240], vec![0u16; 320 * 240]);
            fast.apply(&render, &ctx, &mut scratch, &mut a);
            let plain = scratch.plain.iter().filter(|&&p| p).count();
            general.apply(&render, &ctx, &mut scratch, &mut b);
            assert!(
                a == b,
                "paths differ (all diffuse {all_diffuse}, sunlit {sunlit})"
            );
            assert!(
                plain > 0 && plain < scratch.plain.len(),
                "{plain} plain blocks"
            );
            // Both material branches and real dropouts were exercised.
            assert!(a.iter().filter(|&&mm| mm == 0).count() > 100);
        }
    }
}
