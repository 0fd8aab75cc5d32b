//! The GPU side of the 3D view: the pipelines (mesh, overlay lines, exit dome, blit), the
//! offscreen colour and depth targets, and the paint callback that draws a frame's request into
//! them and copies the result into egui's render pass.

use super::overlay::OverlayVertices;
use crate::app::mesh::MeshData;
use eframe::egui;
use eframe::egui_wgpu::{wgpu, CallbackResources, CallbackTrait, RenderState, ScreenDescriptor};
use glam::{Mat4, Vec3};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use wgpu::util::DeviceExt;

const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const UNIFORM_BYTES: u64 = 96;
const LINE_STRIDE: u64 = 28;

/// GPU objects shared by every frame (stored in egui_wgpu's callback resources).
struct Resources {
    mesh_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    triangle_pipeline: wgpu::RenderPipeline,
    blit_pipeline: wgpu::RenderPipeline,
    uniforms: wgpu::Buffer,
    uniform_group: wgpu::BindGroup,
    blit_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    offscreen: Option<Offscreen>,
    mesh: Option<GpuMesh>,
    lines: Option<(wgpu::Buffer, u32)>,
    triangles: Option<(wgpu::Buffer, u32)>,
    /// What the offscreen texture shows now (its overlay version is that of the vertices in
    /// `lines` and `triangles`): while a frame asks for the same, the 3D pass is not drawn again
    /// (the texture is only copied to the window).
    rendered: Option<RenderKey>,
}

/// Everything the offscreen 3D pass draws from.
#[derive(Clone, Copy, PartialEq)]
struct RenderKey {
    mesh_id: u64,
    uniforms: [u8; UNIFORM_BYTES as usize],
    overlay_version: u64,
    size_px: [u32; 2],
}

struct Offscreen {
    size: [u32; 2],
    colour_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    blit_group: wgpu::BindGroup,
}

struct GpuMesh {
    id: u64,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// Marker that the GPU side of the 3D view is ready.
pub struct View3d;

impl View3d {
    /// Creates the pipelines on the app's device.
    pub fn new(render_state: &RenderState) -> Self {
        let device = &render_state.device;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("gonio 3D view"),
            source: wgpu::ShaderSource::Wgsl(include_str!("view3d.wgsl").into()),
        });
        let blit_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("gonio 3D blit"),
            source: wgpu::ShaderSource::Wgsl(include_str!("view3d_blit.wgsl").into()),
        });
        let uniform_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("gonio 3D uniforms"),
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
        let blit_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("gonio 3D blit"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let scene_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("gonio 3D scene"),
            bind_group_layouts: &[Some(&uniform_layout)],
            immediate_size: 0,
        });
        let blit_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("gonio 3D blit"),
            bind_group_layouts: &[Some(&blit_layout)],
            immediate_size: 0,
        });
        let depth = |write: bool| wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(write),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        };
        let mesh_attributes =
            wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32];
        let line_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
        let blend_target = [Some(wgpu::ColorTargetState {
            format: OFFSCREEN_FORMAT,
            blend: Some(wgpu::BlendState::ALPHA_BLENDING),
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let mesh_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("gonio 3D mesh"),
            layout: Some(&scene_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_mesh"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: crate::app::mesh::MeshVertex::STRIDE as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &mesh_attributes,
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(depth(true)),
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_mesh"),
                compilation_options: Default::default(),
                targets: &blend_target,
            }),
            multiview_mask: None,
            cache: None,
        });
        // Ray paths (lines) and the exit dome (translucent triangles) share one vertex format and
        // shader; they differ only in topology.
        let overlay_pipeline = |label: &str, topology: wgpu::PrimitiveTopology| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&scene_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_line"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: LINE_STRIDE,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &line_attributes,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(depth(false)),
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some("fs_line"),
                    compilation_options: Default::default(),
                    targets: &blend_target,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let line_pipeline = overlay_pipeline("gonio 3D lines", wgpu::PrimitiveTopology::LineList);
        let triangle_pipeline =
            overlay_pipeline("gonio 3D dome", wgpu::PrimitiveTopology::TriangleList);
        let blit_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("gonio 3D blit"),
            layout: Some(&blit_pipeline_layout),
            vertex: wgpu::VertexState {
                module: &blit_shader,
                entry_point: Some("vs_blit"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &blit_shader,
                entry_point: Some("fs_blit"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: render_state.target_format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("gonio 3D uniforms"),
            size: UNIFORM_BYTES,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let uniform_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("gonio 3D uniforms"),
            layout: &uniform_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniforms.as_entire_binding(),
            }],
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("gonio 3D blit"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        render_state
            .renderer
            .write()
            .callback_resources
            .insert(Resources {
                mesh_pipeline,
                line_pipeline,
                triangle_pipeline,
                blit_pipeline,
                uniforms,
                uniform_group,
                blit_layout,
                sampler,
                offscreen: None,
                mesh: None,
                lines: None,
                triangles: None,
                rendered: None,
            });
        View3d
    }
}

/// One frame's request to the GPU.
pub(super) struct ViewCallback {
    pub(super) mesh: Arc<MeshData>,
    pub(super) uniforms: [u8; UNIFORM_BYTES as usize],
    pub(super) overlay_version: u64,
    pub(super) lines: Arc<OverlayVertices>,
    pub(super) triangles: Arc<OverlayVertices>,
    pub(super) size_px: [u32; 2],
    /// Counts the 3D passes drawn (see [`GonioApp::view3d_renders`](crate::app::GonioApp::view3d_renders)).
    pub(super) renders: Arc<AtomicU64>,
}

impl Resources {
    fn ensure_offscreen(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        if self.offscreen.as_ref().is_some_and(|o| o.size == size) {
            return;
        }
        let extent = wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        };
        let texture = |format, usage, label| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let colour = texture(
            OFFSCREEN_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            "gonio 3D colour",
        );
        let depth = texture(
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
            "gonio 3D depth",
        );
        let colour_view = colour.create_view(&wgpu::TextureViewDescriptor::default());
        let depth_view = depth.create_view(&wgpu::TextureViewDescriptor::default());
        let blit_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("gonio 3D blit"),
            layout: &self.blit_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&colour_view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ],
        });
        self.offscreen = Some(Offscreen {
            size,
            colour_view,
            depth_view,
            blit_group,
        });
    }

    fn ensure_mesh(&mut self, device: &wgpu::Device, mesh: &MeshData) {
        if self.mesh.as_ref().is_some_and(|m| m.id == mesh.id) {
            return;
        }
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("gonio 3D vertices"),
            contents: &mesh.vertex_bytes(),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("gonio 3D indices"),
            contents: &mesh.index_bytes(),
            usage: wgpu::BufferUsages::INDEX,
        });
        self.mesh = Some(GpuMesh {
            id: mesh.id,
            vertices,
            indices,
            index_count: mesh.indices.len() as u32,
        });
    }
}

impl CallbackTrait for ViewCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen_descriptor: &ScreenDescriptor,
        egui_encoder: &mut wgpu::CommandEncoder,
        callback_resources: &mut CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(resources) = callback_resources.get_mut::<Resources>() else {
            return Vec::new();
        };
        if self.size_px[0] == 0 || self.size_px[1] == 0 {
            return Vec::new();
        }
        resources.ensure_offscreen(device, self.size_px);
        resources.ensure_mesh(device, &self.mesh);
        let key = RenderKey {
            mesh_id: self.mesh.id,
            uniforms: self.uniforms,
            overlay_version: self.overlay_version,
            size_px: self.size_px,
        };
        if resources.rendered == Some(key) {
            // The texture already shows this frame (egui repaints for the panels too).
            return Vec::new();
        }
        // The overlay vertices (ray paths, exit dome), or None when there is nothing to draw.
        let overlay = |label: &str, contents: &[u8], count: u32| {
            (count > 0).then(|| {
                let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents,
                    usage: wgpu::BufferUsages::VERTEX,
                });
                (buffer, count)
            })
        };
        if resources.rendered.map(|drawn| drawn.overlay_version) != Some(self.overlay_version) {
            resources.lines = overlay("gonio 3D lines", &self.lines.bytes, self.lines.count);
            resources.triangles =
                overlay("gonio 3D dome", &self.triangles.bytes, self.triangles.count);
        }
        let (Some(offscreen), Some(mesh)) = (&resources.offscreen, &resources.mesh) else {
            return Vec::new();
        };
        queue.write_buffer(&resources.uniforms, 0, &self.uniforms);
        resources.rendered = Some(key);
        self.renders.fetch_add(1, Ordering::Relaxed);
        let mut pass = egui_encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("gonio 3D"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &offscreen.colour_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: 0.08,
                        g: 0.09,
                        b: 0.11,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &offscreen.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &resources.uniform_group, &[]);
        pass.set_pipeline(&resources.mesh_pipeline);
        pass.set_vertex_buffer(0, mesh.vertices.slice(..));
        pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..mesh.index_count, 0, 0..1);
        // The translucent dome first, the lines over it.
        if let Some((buffer, count)) = &resources.triangles {
            pass.set_pipeline(&resources.triangle_pipeline);
            pass.set_vertex_buffer(0, buffer.slice(..));
            pass.draw(0..*count, 0..1);
        }
        if let Some((buffer, count)) = &resources.lines {
            pass.set_pipeline(&resources.line_pipeline);
            pass.set_vertex_buffer(0, buffer.slice(..));
            pass.draw(0..*count, 0..1);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::epaint::PaintCallbackInfo,
        render_pass: &mut wgpu::RenderPass<'static>,
        callback_resources: &CallbackResources,
    ) {
        let Some(resources) = callback_resources.get::<Resources>() else {
            return;
        };
        let Some(offscreen) = &resources.offscreen else {
            return;
        };
        render_pass.set_pipeline(&resources.blit_pipeline);
        render_pass.set_bind_group(0, &offscreen.blit_group, &[]);
        render_pass.draw(0..3, 0..1);
    }
}

pub(super) fn uniform_bytes(
    view_projection: Mat4,
    light: Vec3,
    exaggeration: f32,
) -> [u8; UNIFORM_BYTES as usize] {
    let mut bytes = [0u8; UNIFORM_BYTES as usize];
    let values = view_projection.to_cols_array().into_iter().chain([
        light.x,
        light.y,
        light.z,
        0.0,
        exaggeration,
        0.0,
        0.0,
        0.0,
    ]);
    for (index, value) in values.enumerate() {
        bytes[index * 4..index * 4 + 4].copy_from_slice(&value.to_le_bytes());
    }
    bytes
}
