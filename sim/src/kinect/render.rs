//! The renderers' common output: ideal per-pixel geometry, before any sensor error.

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
