//! The headless wgpu depth renderer.
//!
//! Once: the scene's obstacles are tessellated ([`super::mesh`]) into one vertex buffer. Per
//! frame: one depth pass rasterises the obstacles of the camera view into an `Rg32Uint`
//! target (depth bits; id and |cos θ| packed) and, for the `projector_view` shadow method, a
//! second pass those of the projector view into an `R32Float` target; both are copied into
//! reused mappable buffers. While the rasteriser works, the ground and pits of each view are
//! cast row by row on the CPU ([`super::ground`], the same code as the CPU renderer's); after
//! readback each pixel keeps the nearer of its obstacle fragment and the ground. The result
//! lands in the caller's reused [`RenderOutput`]. Nothing is allocated per frame except
//! wgpu's own command bookkeeping.
//!
//! Why the ground is not rasterised: it covers nearly every pixel, and on a software adapter
//! (lavapipe) shading it cost more than the obstacles, the readback and the unpack together,
//! while the row formula is a few operations a pixel and runs beside the rasteriser. On a
//! real GPU the pass is cheap either way; one code path keeps the renderers identical on the
//! ground.
//!
//! Adapters: any non-GL backend (Vulkan, Metal, DX12). The GL/llvmpipe backend rejects
//! float render targets, so it is not asked; on Linux without a GPU, Mesa's lavapipe
//! (`mesa-vulkan-drivers` + `libvulkan1`) is a Vulkan adapter and works.

use glam::DMat3;
use rayon::prelude::*;

use super::camera::{CameraPose, Intrinsics};
use super::ground::GroundCaster;
use super::mesh::{GpuVertex, SceneMesh};
use super::ray::{FAR_M, NEAR_M};
use super::render::{RenderOutput, RowOut};
use super::KinectError;
use crate::scene::{object_id, Scene};

#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ViewUniform {
    world_to_cam: [[f32; 4]; 4],
    k: [f32; 4],
    size: [f32; 4],
}

struct Target {
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    bytes_per_pixel: u32,
    padded_row: u32,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

/// The wgpu renderer.
pub struct GpuRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    camera_pipeline: wgpu::RenderPipeline,
    projector_pipeline: wgpu::RenderPipeline,
    /// The obstacles' triangles; `None` when there are no obstacles (nothing to rasterise).
    vertices: Option<wgpu::Buffer>,
    vertex_count: u32,
    camera: Target,
    projector: Target,
    width: u32,
    height: u32,
    intrinsics: Intrinsics,
    ground: GroundCaster,
    name: String,
}

fn gpu_err(e: impl std::fmt::Display) -> KinectError {
    KinectError::Gpu(e.to_string())
}

/// Size, format and label of one render target.
struct TargetSpec<'a> {
    width: u32,
    height: u32,
    format: wgpu::TextureFormat,
    bytes_per_pixel: u32,
    label: &'a str,
}

fn make_target(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    spec: TargetSpec<'_>,
) -> Target {
    let TargetSpec {
        width,
        height,
        format,
        bytes_per_pixel,
        label,
    } = spec;
    let size = wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: 1,
    };
    let color = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let depth = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Depth32Float,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let padded_row = (width * bytes_per_pixel).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
        * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: padded_row as u64 * height as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let uniform = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: std::mem::size_of::<ViewUniform>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform.as_entire_binding(),
        }],
    });
    Target {
        color_view: color.create_view(&wgpu::TextureViewDescriptor::default()),
        depth_view: depth.create_view(&wgpu::TextureViewDescriptor::default()),
        color,
        readback,
        bytes_per_pixel,
        padded_row,
        uniform,
        bind_group,
    }
}

impl GpuRenderer {
    /// Finds a usable adapter and uploads `scene`. Errors with [`KinectError::NoAdapter`] when
    /// there is none.
    pub fn new(
        scene: &Scene,
        width: u32,
        height: u32,
        intrinsics: Intrinsics,
    ) -> Result<Self, KinectError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends.remove(wgpu::Backends::GL);
        if desc.backends.is_empty() {
            return Err(KinectError::NoAdapter(
                "only the GL backend is allowed, which cannot render float targets".into(),
            ));
        }
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        }))
        .map_err(|e| KinectError::NoAdapter(e.to_string()))?;
        for f in [wgpu::TextureFormat::Rg32Uint, wgpu::TextureFormat::R32Float] {
            let feats = adapter.get_texture_format_features(f);
            if !feats
                .allowed_usages
                .contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
            {
                return Err(KinectError::NoAdapter(format!(
                    "adapter cannot render to {f:?}"
                )));
            }
        }
        let info = adapter.get_info();
        let limits = wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits());
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("kinect"),
            required_features: wgpu::Features::empty(),
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| KinectError::NoAdapter(e.to_string()))?;
        if width > device.limits().max_texture_dimension_2d
            || height > device.limits().max_texture_dimension_2d
        {
            return Err(KinectError::NoAdapter(format!(
                "adapter cannot render {width}×{height}"
            )));
        }

        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("kinect depth"),
            source: wgpu::ShaderSource::Wgsl(include_str!("depth.wgsl").into()),
        });
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("kinect view"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("kinect"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Uint32, 2 => Float32x3];
        let vlayout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<GpuVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &attrs,
        };
        let make_pipeline = |entry: &str, format: wgpu::TextureFormat| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(entry),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(vlayout.clone())],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: wgpu::TextureFormat::Depth32Float,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let camera_pipeline = make_pipeline("fs_camera", wgpu::TextureFormat::Rg32Uint);
        let projector_pipeline = make_pipeline("fs_projector", wgpu::TextureFormat::R32Float);

        let mesh = SceneMesh::build(scene);
        let vertices = (!mesh.vertices.is_empty()).then(|| {
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("kinect vertices"),
                size: std::mem::size_of_val(mesh.vertices.as_slice()) as u64,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            queue.write_buffer(&buffer, 0, bytemuck::cast_slice(&mesh.vertices));
            buffer
        });
        let camera = make_target(
            &device,
            &bgl,
            TargetSpec {
                width,
                height,
                format: wgpu::TextureFormat::Rg32Uint,
                bytes_per_pixel: 8,
                label: "kinect camera",
            },
        );
        let projector = make_target(
            &device,
            &bgl,
            TargetSpec {
                width,
                height,
                format: wgpu::TextureFormat::R32Float,
                bytes_per_pixel: 4,
                label: "kinect projector",
            },
        );
        Ok(GpuRenderer {
            device,
            queue,
            camera_pipeline,
            projector_pipeline,
            vertex_count: mesh.vertices.len() as u32,
            vertices,
            camera,
            projector,
            width,
            height,
            intrinsics,
            ground: GroundCaster::new(scene),
            name: format!("gpu ({}, {:?})", info.name, info.backend),
        })
    }

    /// Adapter description, e.g. `"gpu (llvmpipe (LLVM 15.0.6, 256 bits), Vulkan)"`.
    pub fn name(&self) -> String {
        self.name.clone()
    }

    fn view_uniform(&self, pose: &CameraPose) -> ViewUniform {
        let r: DMat3 = pose.rotation().transpose();
        let t = -(r * pose.position_m);
        // Column-major for WGSL.
        let m = glam::DMat4::from_cols(
            r.x_axis.extend(0.0),
            r.y_axis.extend(0.0),
            r.z_axis.extend(0.0),
            t.extend(1.0),
        )
        .as_mat4()
        .to_cols_array_2d();
        let k = &self.intrinsics;
        ViewUniform {
            world_to_cam: m,
            k: [k.fx as f32, k.fy as f32, k.cx as f32, k.cy as f32],
            size: [
                self.width as f32,
                self.height as f32,
                NEAR_M as f32,
                FAR_M as f32,
            ],
        }
    }

    fn pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        target: &Target,
        pipeline: &wgpu::RenderPipeline,
        clear: wgpu::Color,
    ) {
        let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("kinect depth pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target.color_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(clear),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &target.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if let Some(vertices) = &self.vertices {
            rp.set_pipeline(pipeline);
            rp.set_bind_group(0, &target.bind_group, &[]);
            rp.set_vertex_buffer(0, vertices.slice(..));
            rp.draw(0..self.vertex_count, 0..1);
        }
    }

    fn copy_out(&self, encoder: &mut wgpu::CommandEncoder, target: &Target) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &target.color,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &target.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(target.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Renders the camera view (and the projector view shifted by `projector_offset_m` along
    /// optical x, when given) into `out` (already sized for this renderer).
    pub fn render(
        &mut self,
        pose: &CameraPose,
        projector_offset_m: Option<f64>,
        out: &mut RenderOutput,
    ) -> Result<(), KinectError> {
        if out.width != self.width || out.height != self.height {
            return Err(gpu_err(format!(
                "output buffers are {}×{}, renderer is {}×{}",
                out.width, out.height, self.width, self.height
            )));
        }
        let proj_pose = projector_offset_m.map(|o| pose.shifted_along_x(o));
        if self.vertices.is_none() {
            // Nothing but ground: no fragment could change a pixel.
            self.cast_ground(pose, proj_pose.as_ref(), out);
            return Ok(());
        }
        self.queue.write_buffer(
            &self.camera.uniform,
            0,
            bytemuck::bytes_of(&self.view_uniform(pose)),
        );
        if let Some(p) = &proj_pose {
            self.queue.write_buffer(
                &self.projector.uniform,
                0,
                bytemuck::bytes_of(&self.view_uniform(p)),
            );
        }
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("kinect"),
            });
        let none_id = object_id::NONE as f64;
        self.pass(
            &mut encoder,
            &self.camera,
            &self.camera_pipeline,
            wgpu::Color {
                r: 0.0,
                g: none_id,
                b: 0.0,
                a: 0.0,
            },
        );
        self.copy_out(&mut encoder, &self.camera);
        if proj_pose.is_some() {
            self.pass(
                &mut encoder,
                &self.projector,
                &self.projector_pipeline,
                wgpu::Color::TRANSPARENT,
            );
            self.copy_out(&mut encoder, &self.projector);
        }
        self.queue.submit(Some(encoder.finish()));
        let cam_slice = self.camera.readback.slice(..);
        cam_slice.map_async(wgpu::MapMode::Read, |_| {});
        if proj_pose.is_some() {
            self.projector
                .readback
                .slice(..)
                .map_async(wgpu::MapMode::Read, |_| {});
        }
        // The ground does not depend on the obstacles: cast it while the rasteriser works.
        self.cast_ground(pose, proj_pose.as_ref(), out);
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(gpu_err)?;
        let w = self.width as usize;
        {
            let data = cam_slice.get_mapped_range().map_err(gpu_err)?;
            let row_bytes = self.camera.padded_row as usize;
            let bpp = self.camera.bytes_per_pixel as usize;
            let bytes: &[u8] = &data;
            out.par_rows(|v, row_out| {
                let row: &[u32] =
                    bytemuck::cast_slice(&bytes[v * row_bytes..v * row_bytes + w * bpp]);
                // Selects rather than branches, over slices of one length: the loop
                // vectorises.
                let RowOut {
                    z_m,
                    id,
                    cos_incidence,
                } = row_out;
                let (row, zr, ir, cr) = (
                    &row[..2 * w],
                    &mut z_m[..w],
                    &mut id[..w],
                    &mut cos_incidence[..w],
                );
                for u in 0..w {
                    let z = f32::from_bits(row[2 * u]);
                    let packed = row[2 * u + 1];
                    let take = nearer(z, zr[u]);
                    zr[u] = if take { z } else { zr[u] };
                    ir[u] = if take {
                        (packed & 0xffff) as u16
                    } else {
                        ir[u]
                    };
                    cr[u] = if take {
                        (packed >> 16) as f32 * (1.0 / 65535.0)
                    } else {
                        cr[u]
                    };
                }
            });
        }
        self.camera.readback.unmap();
        if proj_pose.is_some() {
            {
                let data = self
                    .projector
                    .readback
                    .slice(..)
                    .get_mapped_range()
                    .map_err(gpu_err)?;
                let row_bytes = self.projector.padded_row as usize;
                let bytes: &[u8] = &data;
                out.projector_z_m
                    .par_chunks_mut(w)
                    .enumerate()
                    .for_each(|(v, zr)| {
                        let row: &[f32] =
                            bytemuck::cast_slice(&bytes[v * row_bytes..v * row_bytes + w * 4]);
                        for (z, &zf) in zr.iter_mut().zip(row) {
                            if nearer(zf, *z) {
                                *z = zf;
                            }
                        }
                    });
            }
            self.projector.readback.unmap();
        }
        Ok(())
    }

    /// The ground and pits of the camera view (and of the projector view, when given) into
    /// `out`, row by row.
    fn cast_ground(
        &self,
        pose: &CameraPose,
        projector: Option<&CameraPose>,
        out: &mut RenderOutput,
    ) {
        let k = &self.intrinsics;
        out.par_rows(|v, row| self.ground.cast_row(pose, k, v, row));
        if let Some(p) = projector {
            out.par_projector_rows(|v, row| self.ground.cast_row(p, k, v, row));
        }
    }
}

/// Whether an obstacle fragment at depth `fragment` (0 or non-finite: none) hides the ground
/// reading `ground` (0: none).
#[inline]
fn nearer(fragment: f32, ground: f32) -> bool {
    // `&`, not `&&`: no short-circuit branches in the merge loop.
    (fragment > 0.0) & fragment.is_finite() & ((ground == 0.0) | (fragment < ground))
}
