//! The 3D view: the height map as a lit, false-coloured mesh with the lamp disk, its beam and
//! elliptical spot, the specular direction with the receptor's acceptance cone, and the disk
//! receptor, drawn with wgpu inside egui through a paint callback.
//!
//! The scene is rendered offscreen (its own colour texture and depth buffer) in `prepare`, then
//! copied into egui's render pass in `paint`. Orbit: drag; pan: right-drag or shift-drag; zoom:
//! scroll; the lamp: ctrl-drag (horizontal: azimuth, vertical: polar angle).
//!
//! Lengths in the view are the mesh's "view units" (the map's larger half-width is 1); lamp and
//! receptor distances are shortened to at most [`MAX_DISPLAY_DISTANCE`] so they stay on screen.

use super::mesh::MeshData;
use super::state::Scene;
use eframe::egui;
use eframe::egui_wgpu::{
    self, wgpu, CallbackResources, CallbackTrait, RenderState, ScreenDescriptor,
};
use glam::{DVec3, Mat4, Vec3};
use std::sync::Arc;
use wgpu::util::DeviceExt;

/// Longest lamp or receptor distance drawn, view units.
pub const MAX_DISPLAY_DISTANCE: f64 = 3.0;
const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const UNIFORM_BYTES: u64 = 96;
const LINE_STRIDE: u64 = 28;

/// Orbit camera around the map centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Azimuth of the eye around +z, radians.
    pub yaw: f32,
    /// Elevation of the eye above the map plane, radians.
    pub pitch: f32,
    pub distance: f32,
    pub pan: [f32; 2],
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            yaw: -2.2,
            pitch: 0.55,
            distance: 5.5,
            pan: [0.0, 0.0],
        }
    }
}

impl Camera {
    fn eye_and_target(&self) -> (Vec3, Vec3) {
        let target = Vec3::new(self.pan[0], self.pan[1], 0.0);
        let direction = Vec3::new(
            self.pitch.cos() * self.yaw.cos(),
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
        );
        (target + direction * self.distance, target)
    }

    /// Projection times view for an aspect ratio (width / height).
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        let (eye, target) = self.eye_and_target();
        let projection = Mat4::perspective_rh(0.7, aspect.max(0.01), 0.05, 100.0);
        projection * Mat4::look_at_rh(eye, target, Vec3::Z)
    }
}

/// The colour map of the mesh (five viridis stops, as in the shader), for the colour bar.
pub fn colour_map(t: f32) -> egui::Color32 {
    const STOPS: [[f32; 3]; 5] = [
        [0.267, 0.005, 0.329],
        [0.229, 0.322, 0.546],
        [0.128, 0.567, 0.551],
        [0.369, 0.789, 0.383],
        [0.993, 0.906, 0.144],
    ];
    let x = t.clamp(0.0, 1.0) * 4.0;
    let index = (x.floor() as usize).min(3);
    let f = x - index as f32;
    let (a, b) = (STOPS[index], STOPS[index + 1]);
    let channel = |k: usize| ((a[k] + (b[k] - a[k]) * f) * 255.0).round() as u8;
    egui::Color32::from_rgb(channel(0), channel(1), channel(2))
}

/// A coloured line segment end, view units.
#[derive(Debug, Clone, Copy)]
struct LineVertex {
    position: [f32; 3],
    colour: [f32; 4],
}

fn push_segment(lines: &mut Vec<LineVertex>, a: DVec3, b: DVec3, colour: [f32; 4]) {
    for p in [a, b] {
        lines.push(LineVertex {
            position: [p.x as f32, p.y as f32, p.z as f32],
            colour,
        });
    }
}

fn push_loop(lines: &mut Vec<LineVertex>, points: &[DVec3], colour: [f32; 4]) {
    for k in 0..points.len() {
        push_segment(lines, points[k], points[(k + 1) % points.len()], colour);
    }
}

fn circle(centre: DVec3, a: DVec3, b: DVec3, radius_a: f64, radius_b: f64, n: usize) -> Vec<DVec3> {
    (0..n)
        .map(|k| {
            let angle = k as f64 / n as f64 * std::f64::consts::TAU;
            centre + a * (radius_a * angle.cos()) + b * (radius_b * angle.sin())
        })
        .collect()
}

/// The overlay: lamp disk, beam, spot, specular direction and cone, disk receptor, map outline.
fn overlay_lines(scene: &Scene, mesh: &MeshData) -> Vec<LineVertex> {
    let mut lines = Vec::new();
    let unit = mesh.metres_per_unit;
    let Ok(config) = scene.trace_config() else {
        return lines;
    };
    let lamp = config.lamp;
    let towards_lamp = lamp.towards_lamp();
    let (axis_in_plane, axis_across) = lamp.disk_axes();
    let lamp_colour = [1.0, 0.85, 0.2, 1.0];
    let beam_colour = [1.0, 0.85, 0.2, 0.5];
    let radius = lamp.radius / unit;
    let distance = (lamp.distance / unit).min(MAX_DISPLAY_DISTANCE);
    let lamp_centre = towards_lamp * distance;
    let disk = circle(lamp_centre, axis_in_plane, axis_across, radius, radius, 48);
    push_loop(&mut lines, &disk, lamp_colour);
    // Beam: rays from the disk's rim to the mean plane z = 0 along -L.
    for point in disk.iter().step_by(6).chain(std::iter::once(&lamp_centre)) {
        let t = point.z / towards_lamp.z.max(1e-6);
        push_segment(&mut lines, *point, *point - towards_lamp * t, beam_colour);
    }
    // Spot: ellipse of semi-axes r (across) and r / cos theta (in the plane of incidence).
    let (across, along) = lamp.spot_semi_axes();
    let horizontal = DVec3::new(lamp.phi.cos(), lamp.phi.sin(), 0.0);
    let spot = circle(
        DVec3::ZERO,
        horizontal,
        DVec3::new(-lamp.phi.sin(), lamp.phi.cos(), 0.0),
        along / unit,
        across / unit,
        64,
    );
    push_loop(&mut lines, &spot, lamp_colour);
    // Specular direction and the receptor's acceptance cone.
    let specular = lamp.specular();
    let specular_colour = [0.3, 0.9, 1.0, 1.0];
    let cone_colour = [0.3, 0.9, 1.0, 0.45];
    push_segment(&mut lines, DVec3::ZERO, specular * 2.5, specular_colour);
    let aperture = config.receptor.aperture;
    let (spec_a, spec_b) = {
        let a = specular.cross(DVec3::Z).normalize_or(DVec3::X);
        (a, specular.cross(a).normalize_or(DVec3::Y))
    };
    let cone_length = 2.0;
    let rim = circle(
        specular * cone_length * aperture.cos(),
        spec_a,
        spec_b,
        cone_length * aperture.sin(),
        cone_length * aperture.sin(),
        32,
    );
    push_loop(&mut lines, &rim, cone_colour);
    for point in rim.iter().step_by(8) {
        push_segment(&mut lines, DVec3::ZERO, *point, cone_colour);
    }
    if let Some(disk) = config.receptor.disk {
        let receptor_centre = specular * (disk.distance / unit).min(MAX_DISPLAY_DISTANCE);
        let receptor = circle(
            receptor_centre,
            spec_a,
            spec_b,
            disk.radius / unit,
            disk.radius / unit,
            48,
        );
        push_loop(&mut lines, &receptor, [0.4, 1.0, 0.5, 1.0]);
    }
    // Map outline.
    let (hx, hy) = (mesh.half_x as f64, mesh.half_y as f64);
    push_loop(
        &mut lines,
        &[
            DVec3::new(-hx, -hy, 0.0),
            DVec3::new(hx, -hy, 0.0),
            DVec3::new(hx, hy, 0.0),
            DVec3::new(-hx, hy, 0.0),
        ],
        [0.8, 0.8, 0.8, 0.6],
    );
    lines
}

/// GPU objects shared by every frame (stored in egui_wgpu's callback resources).
struct Resources {
    mesh_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    blit_pipeline: wgpu::RenderPipeline,
    uniforms: wgpu::Buffer,
    uniform_group: wgpu::BindGroup,
    blit_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    offscreen: Option<Offscreen>,
    mesh: Option<GpuMesh>,
    lines: Option<(wgpu::Buffer, u32)>,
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
                    array_stride: super::mesh::MeshVertex::STRIDE as u64,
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
        let line_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("gonio 3D lines"),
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
                topology: wgpu::PrimitiveTopology::LineList,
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
        });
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
                blit_pipeline,
                uniforms,
                uniform_group,
                blit_layout,
                sampler,
                offscreen: None,
                mesh: None,
                lines: None,
            });
        View3d
    }
}

/// One frame's request to the GPU.
struct ViewCallback {
    mesh: Arc<MeshData>,
    uniforms: [u8; UNIFORM_BYTES as usize],
    lines: Vec<u8>,
    line_count: u32,
    size_px: [u32; 2],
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
        queue.write_buffer(&resources.uniforms, 0, &self.uniforms);
        resources.lines = (self.line_count > 0).then(|| {
            (
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("gonio 3D lines"),
                    contents: &self.lines,
                    usage: wgpu::BufferUsages::VERTEX,
                }),
                self.line_count,
            )
        });
        let (Some(offscreen), Some(mesh)) = (&resources.offscreen, &resources.mesh) else {
            return Vec::new();
        };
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

fn uniform_bytes(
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

fn line_bytes(lines: &[LineVertex]) -> Vec<u8> {
    lines
        .iter()
        .flat_map(|v| v.position.into_iter().chain(v.colour))
        .flat_map(|f| f.to_le_bytes())
        .collect()
}

impl super::gonio_app::GonioApp {
    /// The 3D view of the selected surface, `height` points tall.
    pub(crate) fn view3d_ui(&mut self, ui: &mut egui::Ui, height: f32) {
        let size = egui::vec2(ui.available_width(), height);
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        let painter = ui.painter_at(rect);
        let mesh = self
            .selected
            .and_then(|id| self.surfaces.iter().find(|s| s.id == id))
            .or_else(|| self.surfaces.first())
            .and_then(|s| s.loaded())
            .and_then(|l| l.mesh.clone());
        let Some(mesh) = mesh else {
            painter.rect_filled(rect, 4.0, egui::Color32::from_gray(25));
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "no surface loaded",
                egui::FontId::proportional(14.0),
                egui::Color32::GRAY,
            );
            return;
        };
        // Interaction.
        let modifiers = ui.input(|i| i.modifiers);
        let delta = response.drag_delta();
        if response.dragged_by(egui::PointerButton::Primary) && modifiers.command {
            self.scene.lamp_phi_deg =
                (self.scene.lamp_phi_deg + delta.x as f64 * 0.5).rem_euclid(360.0);
            self.scene.lamp_theta_deg =
                (self.scene.lamp_theta_deg - delta.y as f64 * 0.25).clamp(0.0, 89.9);
        } else if response.dragged_by(egui::PointerButton::Secondary)
            || (response.dragged_by(egui::PointerButton::Primary) && modifiers.shift)
        {
            let scale = self.camera.distance / rect.height().max(1.0);
            let (sy, cy) = self.camera.yaw.sin_cos();
            // Screen right is (-sin yaw, cos yaw) seen from the eye; screen up pushes away.
            self.camera.pan[0] += (delta.x * sy + delta.y * cy) * scale;
            self.camera.pan[1] += (-delta.x * cy + delta.y * sy) * scale;
        } else if response.dragged_by(egui::PointerButton::Primary) {
            self.camera.yaw -= delta.x * 0.01;
            self.camera.pitch = (self.camera.pitch + delta.y * 0.01).clamp(-0.2, 1.55);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.distance =
                    (self.camera.distance * (-scroll * 0.002).exp()).clamp(0.5, 40.0);
            }
        }
        if response.double_clicked() {
            self.camera = super::view3d::Camera::default();
        }
        let exaggeration = mesh.auto_exaggeration * self.view.z_exaggeration;
        if self.view3d.is_some() {
            let pixels_per_point = ui.ctx().pixels_per_point();
            let size_px = [
                (rect.width() * pixels_per_point).round().max(1.0) as u32,
                (rect.height() * pixels_per_point).round().max(1.0) as u32,
            ];
            let light = Vec3::new(
                self.scene.lamp_theta_deg.to_radians().sin() as f32
                    * self.scene.lamp_phi_deg.to_radians().cos() as f32,
                self.scene.lamp_theta_deg.to_radians().sin() as f32
                    * self.scene.lamp_phi_deg.to_radians().sin() as f32,
                self.scene.lamp_theta_deg.to_radians().cos().max(0.3) as f32,
            );
            let lines = overlay_lines(&self.scene, &mesh);
            let callback = ViewCallback {
                uniforms: uniform_bytes(
                    self.camera
                        .view_projection(rect.width() / rect.height().max(1.0)),
                    light,
                    exaggeration,
                ),
                line_count: lines.len() as u32,
                lines: line_bytes(&lines),
                mesh: mesh.clone(),
                size_px,
            };
            painter.add(egui_wgpu::Callback::new_paint_callback(rect, callback));
        } else {
            painter.rect_filled(rect, 4.0, egui::Color32::from_gray(25));
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "3D view needs the wgpu renderer",
                egui::FontId::proportional(14.0),
                egui::Color32::GRAY,
            );
        }
        // Colour bar and hints on top.
        let bar = egui::Rect::from_min_size(
            rect.right_top() + egui::vec2(-40.0, 12.0),
            egui::vec2(14.0, (rect.height() - 60.0).max(20.0)),
        );
        let steps = 32;
        for k in 0..steps {
            let t0 = k as f32 / steps as f32;
            let y0 = bar.bottom() - t0 * bar.height();
            let y1 = bar.bottom() - (k + 1) as f32 / steps as f32 * bar.height();
            painter.rect_filled(
                egui::Rect::from_x_y_ranges(bar.x_range(), y1..=y0),
                0.0,
                colour_map(t0 + 0.5 / steps as f32),
            );
        }
        let text_colour = egui::Color32::from_gray(220);
        let font = egui::FontId::proportional(11.0);
        painter.text(
            bar.left_top() - egui::vec2(4.0, 0.0),
            egui::Align2::RIGHT_TOP,
            crate::surface::format_length(mesh.height_max_m),
            font.clone(),
            text_colour,
        );
        painter.text(
            bar.left_bottom() - egui::vec2(4.0, 0.0),
            egui::Align2::RIGHT_BOTTOM,
            crate::surface::format_length(mesh.height_min_m),
            font.clone(),
            text_colour,
        );
        painter.text(
            rect.left_bottom() + egui::vec2(8.0, -6.0),
            egui::Align2::LEFT_BOTTOM,
            format!(
                "drag: orbit · right/shift-drag: pan · scroll: zoom · ctrl-drag: move the lamp · {} x {} mesh points · z x{:.0}",
                mesh.points_x, mesh.points_y, exaggeration
            ),
            font,
            text_colour,
        );
        let mut z = self.view.z_exaggeration;
        let slider_rect = egui::Rect::from_min_size(
            rect.left_top() + egui::vec2(8.0, 8.0),
            egui::vec2(240.0, 20.0),
        );
        let mut overlay = ui.new_child(egui::UiBuilder::new().max_rect(slider_rect));
        overlay.add(
            egui::Slider::new(&mut z, 0.1..=10.0)
                .logarithmic(true)
                .text("z exaggeration"),
        )
        .on_hover_text("Heights drawn this many times the automatic scale (the full height range as a quarter of the map width). Paper is flat: its roughness is tiny compared with the field.");
        self.view.z_exaggeration = z;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_looks_at_the_target() {
        let camera = Camera::default();
        let clip = camera.view_projection(1.5) * glam::Vec4::new(0.0, 0.0, 0.0, 1.0);
        let ndc = clip / clip.w;
        assert!(ndc.x.abs() < 1e-5 && ndc.y.abs() < 1e-5 && (0.0..1.0).contains(&ndc.z));
    }

    #[test]
    fn overlay_has_lamp_spot_and_receptor() {
        let mesh = super::super::mesh::build_mesh(1, 4, 4, 1e-5, 1e-5, &[0.0; 16]).unwrap();
        let lines = overlay_lines(&Scene::default(), &mesh);
        assert!(lines.len() > 200 && lines.len() % 2 == 0);
        // The specular segment ends along S = (-sin 75, 0, cos 75).
        let s = (-(75f64.to_radians().sin()), 75f64.to_radians().cos());
        assert!(lines
            .iter()
            .any(|v| (v.position[0] as f64 - 2.5 * s.0).abs() < 1e-5
                && (v.position[2] as f64 - 2.5 * s.1).abs() < 1e-5));
    }
}
