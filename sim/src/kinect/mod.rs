//! The downward Kinect v1 depth camera.
//!
//! Pipeline per shutter instant ([`Kinect::capture`]):
//! 1. the camera pose from the vehicle pose and the [`camera::Mount`];
//! 2. an ideal render — optical-axis depth, object id and incidence angle per pixel (plus a
//!    second depth view from the projector centre when the `projector_view` shadow method is
//!    chosen) — by the wgpu rasteriser ([`gpu`], obstacles only, merged with the analytic
//!    ground rows of [`ground`]) or the analytic CPU ray caster ([`cpu`]);
//! 3. the error model ([`error_model`]) on the CPU after readback, shared by both renderers;
//! 4. the frame-level fault process ([`faults`]) deciding drop / stale / delivery time;
//! 5. [`Kinect::poll`] hands out the frame whose delivery time has come.
//!
//! Projector shadows: the projector is offset purely along the camera's x axis with the same
//! orientation, so the projector ray to any surface point runs along that point's image row.
//! The default method ([`error_model::ShadowMethod::Epipolar`]) finds blocked rays with one
//! running-maximum sweep per row of the camera depth image — no second render, identical for
//! both renderers; the alternative renders a second view from the projector centre and
//! compares depths along the row (exact for occluders outside the camera's view too, at twice
//! the render cost).
//!
//! ```
//! use glam::{DQuat, DVec3};
//! use sim::kinect::{Kinect, KinectConfig, RendererChoice};
//! let scene = sim::scene::Scene::default();
//! let mut cfg = KinectConfig::ideal();
//! cfg.width = 64;
//! cfg.height = 48;
//! // fx = fy = 580 px × 64 / 640 = 58 px: the Kinect's field of view at 64 × 48.
//! let mut k = Kinect::new(&scene, &cfg, RendererChoice::Cpu, 1).unwrap();
//! k.capture(DVec3::new(0.0, 0.0, 2.05), DQuat::IDENTITY, 0.0);
//! let f = k.poll(0.0).unwrap();
//! // 5 cm camera offset below the body: 2 m to the ground at the image centre.
//! assert_eq!(f.depth_mm[24 * 64 + 32], 2000);
//! ```

pub mod camera;
pub mod config;
pub mod cpu;
pub mod error_model;
pub mod faults;
pub mod frame;
pub mod gpu;
pub mod ground;
pub mod mesh;
pub mod output;
pub mod ray;
pub mod raycast;
pub mod render;

use std::collections::VecDeque;
use std::path::PathBuf;
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, Ordering};

use glam::{DQuat, DVec3};

pub use camera::{CameraPose, Intrinsics, Mount};
pub use config::KinectConfig;
pub use error_model::ErrorModel;
pub use faults::FrameFaults;
pub use frame::DepthFrame;
pub use output::write_frame_bundle;

use crate::scene::{Scene, SceneError};
use cpu::CpuRenderer;
use error_model::{ErrorApplier, ErrorContext};
use faults::{Fate, FaultProcess};
use gpu::GpuRenderer;
use render::RenderOutput;

/// Errors of the Kinect emulator.
#[derive(Debug, thiserror::Error)]
pub enum KinectError {
    /// A configuration field makes no sense.
    #[error("{field}: {message}")]
    Config {
        /// Dotted path of the field, e.g. `errors.range.max_m`.
        field: String,
        /// What was expected.
        message: String,
    },
    /// The scene is invalid.
    #[error("scene: {0}")]
    Scene(#[from] SceneError),
    /// No usable GPU adapter (only an error for `--renderer gpu`).
    #[error("no usable GPU adapter: {0}")]
    NoAdapter(String),
    /// The GPU failed while rendering.
    #[error("GPU renderer: {0}")]
    Gpu(String),
    /// Writing an output file failed.
    #[error("{}: {message}", path.display())]
    Output {
        /// The file or directory.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// An unknown renderer name.
    #[error("unknown renderer {0:?}: expected gpu, cpu or auto")]
    UnknownRenderer(String),
}

/// Which renderer to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RendererChoice {
    /// The wgpu rasteriser; an error when no adapter is usable.
    Gpu,
    /// The CPU ray caster.
    Cpu,
    /// The GPU when an adapter is usable, else the CPU (saying so once).
    Auto,
}

impl FromStr for RendererChoice {
    type Err = KinectError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "gpu" => Ok(RendererChoice::Gpu),
            "cpu" => Ok(RendererChoice::Cpu),
            "auto" => Ok(RendererChoice::Auto),
            other => Err(KinectError::UnknownRenderer(other.to_string())),
        }
    }
}

enum Backend {
    Cpu(CpuRenderer),
    Gpu(Box<GpuRenderer>),
}

/// One frame's buffers (depth + labels).
struct Slot {
    frame: DepthFrame,
    labels: Vec<u16>,
}

/// What a shutter recorded: all a later render needs to produce the frame bit-identically
/// (the render depends only on the pose, the error model only on the pose and the index).
#[derive(Debug, Clone, Copy)]
struct Shot {
    vehicle_position_m: DVec3,
    vehicle_attitude: DQuat,
    time_s: f64,
    index: u64,
}

/// A frame on its way to the reader.
#[derive(Debug, Clone, Copy)]
struct Pending {
    shot: Shot,
    delivered_s: f64,
    stale: bool,
}

static FALLBACK_SAID: AtomicBool = AtomicBool::new(false);

/// The emulated sensor: renderer, error model, fault process and delivery queue.
pub struct Kinect {
    config: KinectConfig,
    intrinsics: Intrinsics,
    scene: Scene,
    backend: Backend,
    renderer_name: String,
    render: RenderOutput,
    error_scratch: error_model::FrameScratch,
    errors: ErrorApplier,
    faults: FaultProcess,
    frame_counter: u64,
    /// The last delivered (not dropped) shot: what a stale frame repeats.
    last_shot: Option<Shot>,
    /// Frames captured and not yet due, oldest first; rendered only when read.
    pending: VecDeque<Pending>,
    /// The rendered frame: the last one polled (or made by `capture_now`).
    last: Slot,
    /// Index of the shot `last` holds, if any.
    rendered: Option<u64>,
    /// Whether `last` holds a polled frame (what [`Kinect::labels`] reports).
    polled: bool,
}

impl Kinect {
    /// Builds the sensor for `scene`. `Gpu` with no usable adapter is an error; `Auto` then
    /// falls back to the CPU renderer and prints one line saying so (once per process).
    pub fn new(
        scene: &Scene,
        config: &KinectConfig,
        renderer: RendererChoice,
        seed: u64,
    ) -> Result<Kinect, KinectError> {
        config.validate()?;
        scene.validate()?;
        let intrinsics = config.intrinsics();
        let (backend, renderer_name) = match renderer {
            RendererChoice::Cpu => (
                Backend::Cpu(CpuRenderer::new(scene)),
                "cpu (ray cast)".to_string(),
            ),
            RendererChoice::Gpu => {
                let g = GpuRenderer::new(scene, config.width, config.height, intrinsics)?;
                let name = g.name();
                (Backend::Gpu(Box::new(g)), name)
            }
            RendererChoice::Auto => {
                match GpuRenderer::new(scene, config.width, config.height, intrinsics) {
                    Ok(g) => {
                        let name = g.name();
                        (Backend::Gpu(Box::new(g)), name)
                    }
                    Err(e) => {
                        if !FALLBACK_SAID.swap(true, Ordering::Relaxed) {
                            tracing::warn!("kinect: {e}; using the CPU ray-cast renderer");
                        }
                        (
                            Backend::Cpu(CpuRenderer::new(scene)),
                            "cpu (ray cast; no usable GPU adapter)".to_string(),
                        )
                    }
                }
            }
        };
        let errors = ErrorApplier::new(&config.errors, scene, seed);
        let mut render = RenderOutput::default();
        render.resize(config.width, config.height, errors.needs_projector());
        Ok(Kinect {
            config: config.clone(),
            intrinsics,
            scene: scene.clone(),
            backend,
            renderer_name,
            render,
            error_scratch: error_model::FrameScratch::default(),
            errors,
            faults: FaultProcess::new(&config.faults, seed),
            frame_counter: 0,
            last_shot: None,
            pending: VecDeque::new(),
            last: new_slot(config, intrinsics),
            rendered: None,
            polled: false,
        })
    }

    /// Which renderer is in use, e.g. `"gpu (llvmpipe (LLVM 15.0.6, 256 bits), Vulkan)"`.
    pub fn renderer_name(&self) -> String {
        self.renderer_name.clone()
    }

    /// Frame period, seconds (1 / rate_hz).
    pub fn period_s(&self) -> f64 {
        1.0 / self.config.rate_hz
    }

    /// The configuration in use.
    pub fn config(&self) -> &KinectConfig {
        &self.config
    }

    /// The ideal render of the last rendered frame (metric depth, ids, incidence).
    pub fn last_render(&self) -> &RenderOutput {
        &self.render
    }

    fn render_into_last(
        &mut self,
        vehicle_position_m: DVec3,
        vehicle_attitude: DQuat,
        time_s: f64,
        frame_index: u64,
    ) {
        let pose =
            CameraPose::from_vehicle(&self.config.mount, vehicle_position_m, vehicle_attitude);
        let proj = self
            .errors
            .needs_projector()
            .then(|| self.errors.projector_offset_m(self.config.baseline_m));
        let gpu_failed = match &mut self.backend {
            Backend::Cpu(c) => {
                c.render(&pose, &self.intrinsics, proj, &mut self.render);
                None
            }
            Backend::Gpu(g) => g.render(&pose, proj, &mut self.render).err(),
        };
        if let Some(e) = gpu_failed {
            tracing::warn!("kinect: {e}; switching to the CPU ray-cast renderer");
            let c = CpuRenderer::new(&self.scene);
            c.render(&pose, &self.intrinsics, proj, &mut self.render);
            self.backend = Backend::Cpu(c);
            self.renderer_name = "cpu (ray cast; GPU failed)".to_string();
        }
        let slot = &mut self.last;
        let ctx = ErrorContext {
            intrinsics: self.intrinsics,
            pose,
            baseline_m: self.config.baseline_m,
            frame_index,
        };
        self.errors.apply(
            &self.render,
            &ctx,
            &mut self.error_scratch,
            &mut slot.frame.depth_mm,
        );
        slot.labels.copy_from_slice(&self.render.id);
        let f = &mut slot.frame;
        f.frame_index = frame_index;
        f.capture_time_s = time_s;
        f.delivered_time_s = time_s;
        f.camera_position_m = pose.position_m;
        f.camera_orientation = pose.orientation;
        f.vehicle_attitude_rpy_deg = camera::attitude_rpy_deg(vehicle_attitude);
        f.stale = false;
        self.rendered = Some(frame_index);
    }

    /// Shutter at `time_s` (the runner calls this at every `k · period`): enqueues the frame
    /// per the fault model. Pixels are made when the frame is read ([`Kinect::poll`]), from
    /// the pose recorded here, so a frame nobody reads ([`Kinect::skip_due`]) costs nothing
    /// and one that is read is bit-identical to rendering it at the shutter. Dropped frames
    /// never arrive; a stale capture re-delivers the previous delivered frame.
    pub fn capture(&mut self, vehicle_position_m: DVec3, vehicle_attitude: DQuat, time_s: f64) {
        let index = self.frame_counter;
        self.frame_counter += 1;
        match self.faults.next(time_s, self.last_shot.is_some()) {
            Fate::Dropped => {}
            Fate::Stale { delivered_s } => {
                if let Some(shot) = self.last_shot {
                    self.pending.push_back(Pending {
                        shot,
                        delivered_s,
                        stale: true,
                    });
                }
            }
            Fate::Delivered { delivered_s } => {
                let shot = Shot {
                    vehicle_position_m,
                    vehicle_attitude,
                    time_s,
                    index,
                };
                self.last_shot = Some(shot);
                self.pending.push_back(Pending {
                    shot,
                    delivered_s,
                    stale: false,
                });
            }
        }
    }

    /// Takes every frame due by `time_s` off the queue; the newest of them (older ones that
    /// came due in the same interval are superseded, as a driver handing out the latest frame
    /// does).
    fn take_due(&mut self, time_s: f64) -> Option<Pending> {
        let mut newest = None;
        while self
            .pending
            .front()
            .is_some_and(|p| p.delivered_s <= time_s + 1e-9)
        {
            newest = self.pending.pop_front();
        }
        newest
    }

    /// The newest frame whose delivery time is ≤ `time_s`, if any arrived since the last poll
    /// (rendered now, from its shutter pose).
    pub fn poll(&mut self, time_s: f64) -> Option<&DepthFrame> {
        let p = self.take_due(time_s)?;
        if self.rendered != Some(p.shot.index) {
            let s = p.shot;
            self.render_into_last(s.vehicle_position_m, s.vehicle_attitude, s.time_s, s.index);
        }
        let f = &mut self.last.frame;
        f.delivered_time_s = p.delivered_s;
        f.stale = p.stale;
        self.polled = true;
        Some(&self.last.frame)
    }

    /// Discards the frames due by `time_s` without rendering them, for a reader that would
    /// ignore them; whether any was due.
    pub fn skip_due(&mut self, time_s: f64) -> bool {
        self.take_due(time_s).is_some()
    }

    /// Ground-truth object ids ([`crate::scene::object_id`]) of the last polled frame; empty
    /// before the first.
    pub fn labels(&self) -> &[u16] {
        if self.polled {
            &self.last.labels
        } else {
            &[]
        }
    }

    /// Renders and applies the error model right now, bypassing the fault model (for
    /// `landsim render` and tools): the frame and its ground-truth ids.
    pub fn capture_now(
        &mut self,
        vehicle_position_m: DVec3,
        vehicle_attitude: DQuat,
        time_s: f64,
    ) -> (&DepthFrame, &[u16]) {
        let k = self.frame_counter;
        self.frame_counter += 1;
        self.render_into_last(vehicle_position_m, vehicle_attitude, time_s, k);
        self.polled = false;
        (&self.last.frame, &self.last.labels[..])
    }
}

fn new_slot(config: &KinectConfig, intrinsics: Intrinsics) -> Slot {
    let n = config.width as usize * config.height as usize;
    Slot {
        frame: DepthFrame::blank(config.width, config.height, intrinsics),
        labels: vec![crate::scene::object_id::NONE; n],
    }
}
