//! The Kinect v1 per-pixel error model, applied on the CPU after either renderer's readback
//! so that the GPU and CPU paths share it exactly.
//!
//! Parts (each with its parameters and an `enabled` switch; [`ErrorModel::off`] gives clean
//! depth):
//! - [`RangeModel`]: 0 below the minimum range and beyond the 5000 mm cap;
//! - [`QuantisationModel`]: disparity d = f·b/z rounded to 1/8 px;
//! - [`AxialNoiseModel`]: σ_z(z, θ) of Nguyen, Izadi & Lovell (2012);
//! - [`LateralJitterModel`]: edge positions jitter by σ_L(θ) px (ragged edges);
//! - [`ShadowModel`]: pixels the projector cannot see read 0;
//! - [`GrazingModel`]: surfaces seen beyond a grazing angle read 0;
//! - [`MaterialModel`]: correlated dropout blobs on specular and IR-absorbing surfaces;
//! - [`SunlightModel`]: correlated holes in sunlit patches, growing with irradiance and range.
//!
//! Formulas and sources: `../shared/notes/kinect-v1.md`.

mod apply;
mod blobs;
mod by_range;
mod edges;
pub mod fastmath;
mod lattice;
mod noise;

pub use apply::{ErrorApplier, ErrorContext, FrameScratch};
pub use blobs::BlobField;
pub use noise::{axial_sigma_m, lateral_sigma_px};

use serde::{Deserialize, Serialize};

use super::KinectError;

/// Valid depth range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RangeModel {
    /// Apply the range limits.
    pub enabled: bool,
    /// Readings nearer than this are 0, metres (Kinect v1 ≈ 0.5–0.8).
    pub min_m: f64,
    /// Readings beyond this are 0, metres (the 5000 mm cap).
    pub max_m: f64,
}

impl Default for RangeModel {
    fn default() -> Self {
        RangeModel {
            enabled: true,
            min_m: 0.5,
            max_m: 5.0,
        }
    }
}

/// Disparity quantisation: z = f·b/d with d rounded to 1/`subpixel` px.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuantisationModel {
    /// Quantise the disparity.
    pub enabled: bool,
    /// Sub-pixel steps per disparity pixel (Kinect v1: 8).
    pub subpixel: f64,
}

impl Default for QuantisationModel {
    fn default() -> Self {
        QuantisationModel {
            enabled: true,
            subpixel: 8.0,
        }
    }
}

/// Axial noise σ_z(z, θ) = a + b·(z − z0)² (+ the grazing term above 60°), metres.
///
/// The Nguyen et al. σ_z was measured on the real sensor's output, so it already contains the
/// quantisation spread; when quantisation is on, the Gaussian added before rounding has
/// σ² = σ_z² − Δz²/12 (Δz the local lattice step, floored at σ_z/2), so that the *output* spread
/// matches σ_z.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AxialNoiseModel {
    /// Add axial noise.
    pub enabled: bool,
    /// Constant term a, metres (0.0012).
    pub a_m: f64,
    /// Quadratic coefficient b, 1/m (0.0019).
    pub b_per_m: f64,
    /// Offset z0 of the quadratic, metres (0.4).
    pub z0_m: f64,
    /// Coefficient of the angle term added above 60°, m^1.5 (0.0001).
    pub angle_coeff: f64,
}

impl Default for AxialNoiseModel {
    fn default() -> Self {
        AxialNoiseModel {
            enabled: true,
            a_m: 0.0012,
            b_per_m: 0.0019,
            z0_m: 0.4,
            angle_coeff: 0.0001,
        }
    }
}

/// Lateral jitter σ_L = base + 0.035·θ/(π/2 − θ) px (Nguyen et al.). It moves depth edges:
/// a pixel whose jittered sample lands across a depth discontinuity takes that sample's
/// surface. On a continuous surface it changes nothing (its effect there is in σ_z already).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LateralJitterModel {
    /// Jitter edges.
    pub enabled: bool,
    /// Base σ_L, pixels (0.8).
    pub base_px: f64,
    /// Relative depth jump that counts as a discontinuity (0.03 = 3 %).
    pub discontinuity: f64,
}

impl Default for LateralJitterModel {
    fn default() -> Self {
        LateralJitterModel {
            enabled: true,
            base_px: 0.8,
            discontinuity: 0.03,
        }
    }
}

/// Which side of the IR camera the projector sits on, along the image x axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ProjectorSide {
    /// Projector at +baseline along optical x (the Kinect v1: shadows left of objects).
    #[default]
    Right,
    /// Projector at −baseline along optical x.
    Left,
}

/// How projector shadows are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ShadowMethod {
    /// From the camera depth image alone, one sweep per row (default). The projector is
    /// offset purely along optical x, so the projector ray to the surface point seen at
    /// column u runs along the same image row, at inverse depth 1/z' = 1/z + (u' − u)/(f·b)
    /// in column u' (projector on the right). It is blocked iff some column u' on the
    /// projector's side shows a surface at least that near, i.e. iff
    /// max over u' of (1/z(u') − u'/(f·b)) exceeds 1/z(u) − u/(f·b) (plus the tolerance): a
    /// running maximum, O(width) per row, no second render. Limits: occluders outside the
    /// image (beyond its projector-side border) cast no shadow, and space hidden from the
    /// camera behind an edge counts as solid (exact for solids standing on the ground).
    #[default]
    Epipolar,
    /// Render (or ray-cast) a second depth view from the projector centre and compare each
    /// surface point's depth with the projector's first surface along the row. Exact for
    /// every occluder inside the projector's view; costs a second render.
    ProjectorView,
}

/// Projector shadows: a camera pixel whose surface point the projector cannot light (an
/// occluder nearer by more than `tolerance_m` + `tolerance_rel`·z) reads 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShadowModel {
    /// Cast projector shadows.
    pub enabled: bool,
    /// How shadows are found.
    pub method: ShadowMethod,
    /// Side of the projector.
    pub projector_side: ProjectorSide,
    /// Absolute occlusion tolerance, metres.
    pub tolerance_m: f64,
    /// Relative occlusion tolerance.
    pub tolerance_rel: f64,
}

impl Default for ShadowModel {
    fn default() -> Self {
        ShadowModel {
            enabled: true,
            method: ShadowMethod::Epipolar,
            projector_side: ProjectorSide::Right,
            tolerance_m: 0.01,
            tolerance_rel: 0.01,
        }
    }
}

/// Grazing-angle dropout: surfaces whose normal is more than `max_angle_deg` from the ray
/// return nothing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GrazingModel {
    /// Drop grazing surfaces.
    pub enabled: bool,
    /// Largest incidence angle that still returns depth, degrees (78).
    pub max_angle_deg: f64,
}

impl Default for GrazingModel {
    fn default() -> Self {
        GrazingModel {
            enabled: true,
            max_angle_deg: 78.0,
        }
    }
}

/// Material dropouts as spatially correlated blobs, fixed to the world (stable as the camera
/// moves). Specular: p = min(1, p₁·(1 m / z)^k) — worse up close, as on the thesis's marble
/// floor; IR-absorbing: constant p.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialModel {
    /// Apply material dropouts.
    pub enabled: bool,
    /// Blob size (value-noise lattice spacing), metres.
    pub blob_size_m: f64,
    /// Specular dropout fraction at 1 m.
    pub specular_dropout_at_1m: f64,
    /// Exponent k of the specular range dependence.
    pub specular_range_exponent: f64,
    /// IR-absorbing dropout fraction (any range).
    pub ir_absorbing_dropout: f64,
}

impl Default for MaterialModel {
    fn default() -> Self {
        MaterialModel {
            enabled: true,
            blob_size_m: 0.15,
            specular_dropout_at_1m: 0.3,
            specular_range_exponent: 2.0,
            ir_absorbing_dropout: 0.6,
        }
    }
}

/// Sunlight: dot SNR ∝ 1/(z²·E). With snr = (E½ / E)·(z_ref / z)², the valid probability is
/// the logistic 1/(1 + snr^−k); holes are correlated blobs of size `blob_size_m`. At
/// E = 1000 W/m² (direct sun) and the defaults, fewer than 1 % of pixels survive at 1 m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SunlightModel {
    /// Apply sunlight holes.
    pub enabled: bool,
    /// Irradiance at which half the pixels at `reference_range_m` are lost, W/m².
    pub half_loss_irradiance_w_m2: f64,
    /// Reference range of `half_loss_irradiance_w_m2`, metres.
    pub reference_range_m: f64,
    /// Steepness k of the logistic in ln(snr).
    pub steepness: f64,
    /// Hole blob size, metres.
    pub blob_size_m: f64,
}

impl Default for SunlightModel {
    fn default() -> Self {
        SunlightModel {
            enabled: true,
            half_loss_irradiance_w_m2: 150.0,
            reference_range_m: 1.0,
            steepness: 3.0,
            blob_size_m: 0.08,
        }
    }
}

/// Every part of the per-pixel error model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ErrorModel {
    /// Valid range.
    pub range: RangeModel,
    /// Disparity quantisation.
    pub quantisation: QuantisationModel,
    /// Axial noise.
    pub axial_noise: AxialNoiseModel,
    /// Lateral (edge) jitter.
    pub lateral_jitter: LateralJitterModel,
    /// Projector shadows.
    pub shadows: ShadowModel,
    /// Grazing-angle dropout.
    pub grazing: GrazingModel,
    /// Material dropouts.
    pub materials: MaterialModel,
    /// Sunlight holes.
    pub sunlight: SunlightModel,
}

fn cfg_err(field: &str, message: &str) -> KinectError {
    KinectError::Config {
        field: format!("errors.{field}"),
        message: message.to_string(),
    }
}

fn check(field: &str, ok: bool, message: &str) -> Result<(), KinectError> {
    if ok {
        Ok(())
    } else {
        Err(cfg_err(field, message))
    }
}

fn pos(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

fn nonneg(v: f64) -> bool {
    v.is_finite() && v >= 0.0
}

fn prob(v: f64) -> bool {
    v.is_finite() && (0.0..=1.0).contains(&v)
}

impl ErrorModel {
    /// Every part switched off: clean depth (only the u16 millimetre encoding remains).
    pub fn off() -> Self {
        let mut e = ErrorModel::default();
        e.range.enabled = false;
        e.quantisation.enabled = false;
        e.axial_noise.enabled = false;
        e.lateral_jitter.enabled = false;
        e.shadows.enabled = false;
        e.grazing.enabled = false;
        e.materials.enabled = false;
        e.sunlight.enabled = false;
        e
    }

    /// Checks every parameter; the error names the field.
    pub fn validate(&self) -> Result<(), KinectError> {
        let r = &self.range;
        check("range.min_m", nonneg(r.min_m), "expected a value >= 0")?;
        check(
            "range.max_m",
            pos(r.max_m) && r.max_m <= 65.535,
            "expected a value in (0, 65.535] m (u16 millimetres)",
        )?;
        check("range.max_m", r.max_m > r.min_m, "expected max_m > min_m")?;
        check(
            "quantisation.subpixel",
            pos(self.quantisation.subpixel),
            "expected a value > 0",
        )?;
        let a = &self.axial_noise;
        check("axial_noise.a_m", nonneg(a.a_m), "expected a value >= 0")?;
        check(
            "axial_noise.b_per_m",
            nonneg(a.b_per_m),
            "expected a value >= 0",
        )?;
        check(
            "axial_noise.z0_m",
            a.z0_m.is_finite(),
            "expected a finite value",
        )?;
        check(
            "axial_noise.angle_coeff",
            nonneg(a.angle_coeff),
            "expected a value >= 0",
        )?;
        let l = &self.lateral_jitter;
        check(
            "lateral_jitter.base_px",
            nonneg(l.base_px) && l.base_px <= 10.0,
            "expected 0..=10 px",
        )?;
        check(
            "lateral_jitter.discontinuity",
            pos(l.discontinuity),
            "expected a value > 0",
        )?;
        let s = &self.shadows;
        check(
            "shadows.tolerance_m",
            nonneg(s.tolerance_m),
            "expected a value >= 0",
        )?;
        check(
            "shadows.tolerance_rel",
            nonneg(s.tolerance_rel),
            "expected a value >= 0",
        )?;
        let g = &self.grazing;
        check(
            "grazing.max_angle_deg",
            g.max_angle_deg.is_finite() && g.max_angle_deg > 0.0 && g.max_angle_deg <= 90.0,
            "expected an angle in (0, 90] degrees",
        )?;
        let m = &self.materials;
        check(
            "materials.blob_size_m",
            pos(m.blob_size_m),
            "expected a value > 0",
        )?;
        check(
            "materials.specular_dropout_at_1m",
            prob(m.specular_dropout_at_1m),
            "expected a probability in [0, 1]",
        )?;
        check(
            "materials.specular_range_exponent",
            nonneg(m.specular_range_exponent),
            "expected a value >= 0",
        )?;
        check(
            "materials.ir_absorbing_dropout",
            prob(m.ir_absorbing_dropout),
            "expected a probability in [0, 1]",
        )?;
        let u = &self.sunlight;
        check(
            "sunlight.half_loss_irradiance_w_m2",
            pos(u.half_loss_irradiance_w_m2),
            "expected a value > 0",
        )?;
        check(
            "sunlight.reference_range_m",
            pos(u.reference_range_m),
            "expected a value > 0",
        )?;
        check(
            "sunlight.steepness",
            pos(u.steepness),
            "expected a value > 0",
        )?;
        check(
            "sunlight.blob_size_m",
            pos(u.blob_size_m),
            "expected a value > 0",
        )?;
        Ok(())
    }
}
