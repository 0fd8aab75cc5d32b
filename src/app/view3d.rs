//! The 3D view: the height map as a lit, false-coloured mesh with the lamp disk, its beam and
//! elliptical spot, the specular direction with the receptor's acceptance cone, and the disk
//! receptor, drawn with wgpu inside egui through a paint callback.
//!
//! The scene is rendered offscreen (its own colour texture and depth buffer) in `prepare`, then
//! copied into egui's render pass in `paint`. Orbit: drag; pan: right-drag or shift-drag; zoom:
//! scroll; the lamp: drag the lamp disk itself to sweep θ in the plane of incidence (the pointer is
//! projected onto that plane), alt-drag it to move it over the sphere of lamp positions (θ and φ),
//! or ctrl-drag anywhere (horizontal: azimuth, vertical: polar angle).
//!
//! Optional overlays: a sample of traced ray paths coloured by their number of bounces (a second
//! pipeline with line topology), and the hemisphere of exit directions as a dome of translucent
//! quads coloured by energy (a third pipeline with triangle topology); both reuse the camera
//! uniform.
//!
//! Lengths in the view are the mesh's "view units" (the map's larger half-width is 1); lamp and
//! receptor distances are shortened to at most [`MAX_DISPLAY_DISTANCE`] so they stay on screen.

use super::mesh::MeshData;
use super::state::Scene;
use crate::trace::{HemisphereMap, Lamp, PathEnd, RayPath, Receptor};
use eframe::egui;
use eframe::egui_wgpu::{
    self, wgpu, CallbackResources, CallbackTrait, RenderState, ScreenDescriptor,
};
use glam::{DVec3, Mat4, Vec3, Vec4};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use wgpu::util::DeviceExt;

/// Longest lamp or receptor distance drawn, view units.
pub const MAX_DISPLAY_DISTANCE: f64 = 3.0;
const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const UNIFORM_BYTES: u64 = 96;
const LINE_STRIDE: u64 = 28;
/// Radius of the exit-direction dome, view units (the map's half-width is 1).
pub const DOME_RADIUS: f64 = 1.6;
/// Length of the drawn incoming and escaping ray segments, view units.
const RAY_TAIL: f64 = 1.4;
/// Decades of energy the dome's colour scale spans below its brightest bin.
const DOME_DECADES: f64 = 4.0;
/// Smallest screen radius of the lamp handle, points.
pub const LAMP_HANDLE_MIN_RADIUS: f32 = 14.0;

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

    /// Normalised device coordinates (x right, y up, in [-1, 1] on screen) of a view-space point,
    /// or None behind the eye.
    pub fn project(&self, aspect: f32, point: Vec3) -> Option<[f32; 2]> {
        let clip = self.view_projection(aspect) * point.extend(1.0);
        (clip.w > 1e-6).then(|| [clip.x / clip.w, clip.y / clip.w])
    }

    /// The eye ray through a point of the screen (normalised device coordinates): origin and unit
    /// direction in view space.
    pub fn ray_through(&self, aspect: f32, ndc: [f32; 2]) -> Option<(Vec3, Vec3)> {
        let inverse = self.view_projection(aspect).inverse();
        let unproject = |depth: f32| {
            let p = inverse * Vec4::new(ndc[0], ndc[1], depth, 1.0);
            (p.w.abs() > 1e-12).then(|| p.truncate() / p.w)
        };
        let (near, far) = (unproject(0.0)?, unproject(1.0)?);
        let direction = (far - near).normalize_or_zero();
        (direction != Vec3::ZERO).then_some((near, direction))
    }
}

/// Screen point to normalised device coordinates of `rect`.
pub fn to_ndc(rect: egui::Rect, pos: egui::Pos2) -> [f32; 2] {
    [
        (pos.x - rect.left()) / rect.width().max(1.0) * 2.0 - 1.0,
        1.0 - (pos.y - rect.top()) / rect.height().max(1.0) * 2.0,
    ]
}

/// Normalised device coordinates of `rect` to a screen point.
pub fn from_ndc(rect: egui::Rect, ndc: [f32; 2]) -> egui::Pos2 {
    egui::pos2(
        rect.left() + (ndc[0] + 1.0) * 0.5 * rect.width(),
        rect.top() + (1.0 - ndc[1]) * 0.5 * rect.height(),
    )
}

/// The lamp angles (theta, phi in degrees) that put the lamp's centre under the pointer: the eye
/// ray through `ndc` meets the sphere of lamp positions (radius `radius` around the map centre);
/// of its two crossings the one nearer the lamp's current position `current` is taken, so the lamp
/// follows the pointer continuously; a ray that misses the sphere takes its closest point. Positions
/// below the map plane clamp to grazing incidence (89.9 degrees).
pub fn lamp_angles_at(
    camera: &Camera,
    aspect: f32,
    ndc: [f32; 2],
    radius: f32,
    current: Vec3,
) -> Option<(f64, f64)> {
    let (origin, direction) = camera.ray_through(aspect, ndc)?;
    let b = origin.dot(direction);
    let c = origin.length_squared() - radius * radius;
    let discriminant = b * b - c;
    let point = if discriminant >= 0.0 {
        let root = discriminant.sqrt();
        [-b - root, -b + root]
            .into_iter()
            .filter(|t| *t > 0.0)
            .map(|t| origin + direction * t)
            .min_by(|p, q| {
                p.distance_squared(current)
                    .total_cmp(&q.distance_squared(current))
            })?
    } else {
        (origin - direction * b).normalize_or_zero() * radius
    };
    let length = point.length();
    if length.is_nan() || length <= 0.0 {
        return None;
    }
    let theta = (point.z.max(0.0) as f64 / length as f64)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
        .clamp(0.0, 89.9);
    let phi = wrap_azimuth((point.y as f64).atan2(point.x as f64).to_degrees());
    Some((theta, phi))
}

/// The lamp polar angle (degrees) that puts the lamp under the pointer while it stays in its plane
/// of incidence (azimuth `phi_deg`): the eye ray through `ndc` meets that vertical plane, and the
/// point's angle from the normal on the lamp's side is θ (clamped to 0..89.9; the far side of the
/// normal gives 0). A ray along the plane gives None. Dragging by it sweeps θ alone, as a
/// goniometer's arm does.
pub fn lamp_theta_in_plane_at(
    camera: &Camera,
    aspect: f32,
    ndc: [f32; 2],
    phi_deg: f64,
) -> Option<f64> {
    let (origin, direction) = camera.ray_through(aspect, ndc)?;
    let (sin_phi, cos_phi) = phi_deg.to_radians().sin_cos();
    // The plane of incidence holds z and h = (cos phi, sin phi, 0); its normal is across it.
    let across = Vec3::new(-sin_phi as f32, cos_phi as f32, 0.0);
    let along = Vec3::new(cos_phi as f32, sin_phi as f32, 0.0);
    let denominator = direction.dot(across);
    if denominator.abs() < 1e-6 {
        return None;
    }
    let t = -origin.dot(across) / denominator;
    if t <= 0.0 {
        return None;
    }
    let point = origin + direction * t;
    let (u, w) = (point.dot(along) as f64, point.z as f64);
    if !(u.is_finite() && w.is_finite()) {
        return None;
    }
    Some(u.atan2(w).to_degrees().clamp(0.0, 89.9))
}

/// An azimuth in degrees brought to (-180, 180], so that it never jumps from 359.9 to 0 on screen.
pub fn wrap_azimuth(phi_deg: f64) -> f64 {
    let wrapped = (phi_deg + 180.0).rem_euclid(360.0) - 180.0;
    if wrapped == -180.0 {
        180.0
    } else {
        wrapped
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

/// What of the set-up the overlay draws: the lamp and the receptor (None when the scene's trace
/// set-up is invalid: then only the mesh is drawn).
type OverlaySetUp = Option<(Lamp, Receptor)>;

fn overlay_set_up(scene: &Scene) -> OverlaySetUp {
    scene
        .trace_config()
        .ok()
        .map(|config| (config.lamp, config.receptor))
}

/// The overlay: lamp disk, beam, spot, specular direction and cone, disk receptor, map outline.
fn overlay_lines(set_up: &OverlaySetUp, mesh: &MeshData) -> Vec<LineVertex> {
    let mut lines = Vec::new();
    let unit = mesh.metres_per_unit;
    let Some((lamp, receptor)) = set_up else {
        return lines;
    };
    let lamp = *lamp;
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
    let aperture = receptor.aperture;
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
    if let Some(disk) = receptor.disk {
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

/// Colour of a ray path by its number of bounces (1, 2, 3 or more), or grey when it did not
/// escape (lost through the side, through a hole, trapped or ended by roulette).
pub fn path_colour(path: &RayPath) -> [f32; 4] {
    match (path.end, path.bounces()) {
        (PathEnd::Escaped(_), 1) => [1.0, 0.6, 0.15, 0.9],
        (PathEnd::Escaped(_), 2) => [0.95, 0.3, 0.95, 0.9],
        (PathEnd::Escaped(_), _) => [1.0, 0.2, 0.2, 0.95],
        _ => [0.65, 0.65, 0.65, 0.6],
    }
}

/// A physical point (metres, map centre at x = y = 0) in view units with the drawn exaggeration.
fn to_view(point: DVec3, mesh: &MeshData, exaggeration: f64) -> DVec3 {
    let unit = mesh.metres_per_unit;
    DVec3::new(
        point.x / unit,
        point.y / unit,
        (point.z - mesh.mean_height_m) / unit * exaggeration,
    )
}

/// The ray paths as line segments: a short stub of the incoming beam, every hit to the next on the
/// (exaggerated) surface, and the escaping segment extended along its exit direction.
fn path_lines(paths: &[RayPath], mesh: &MeshData, exaggeration: f64) -> Vec<LineVertex> {
    let mut lines = Vec::new();
    for path in paths {
        let (Some(lamp), Some(first)) = (path.points.first(), path.points.get(1)) else {
            continue;
        };
        let colour = path_colour(path);
        let faint = [colour[0], colour[1], colour[2], colour[3] * 0.4];
        let incoming = (*first - *lamp).normalize_or_zero();
        let first_view = to_view(*first, mesh, exaggeration);
        push_segment(
            &mut lines,
            first_view - incoming * RAY_TAIL,
            first_view,
            faint,
        );
        for pair in path.points.windows(2).skip(1) {
            if let [a, b] = pair {
                push_segment(
                    &mut lines,
                    to_view(*a, mesh, exaggeration),
                    to_view(*b, mesh, exaggeration),
                    colour,
                );
            }
        }
        if let (PathEnd::Escaped(direction), Some(last)) = (path.end, path.points.last()) {
            let last_view = to_view(*last, mesh, exaggeration);
            push_segment(
                &mut lines,
                last_view,
                last_view + direction.normalize_or_zero() * RAY_TAIL,
                colour,
            );
        }
    }
    lines
}

/// A warm colour scale (dark red, red, orange, yellow) for the exit-direction dome.
pub fn dome_colour(t: f64) -> [f32; 3] {
    let t = t.clamp(0.0, 1.0) as f32;
    [
        0.45 + 0.55 * (2.0 * t).min(1.0),
        (2.0 * t - 0.6).clamp(0.0, 0.95),
        0.1,
    ]
}

/// The hemisphere map as translucent quads on a dome of radius [`DOME_RADIUS`]: one per
/// equal-solid-angle bin that received light, coloured by log energy over [`DOME_DECADES`] decades
/// below the brightest bin.
fn hemisphere_triangles(map: &HemisphereMap) -> Vec<LineVertex> {
    let mut triangles = Vec::new();
    let (polar, azimuth) = (map.bins.polar_bins, map.bins.azimuth_bins);
    let brightest = map.energy.iter().copied().fold(0.0f64, f64::max);
    if polar == 0 || azimuth == 0 || brightest.is_nan() || brightest <= 0.0 {
        return triangles;
    }
    let corner = |band: f64, sector: f64| {
        let cos_polar = (1.0 - band / polar as f64).clamp(0.0, 1.0);
        let sin_polar = (1.0 - cos_polar * cos_polar).max(0.0).sqrt();
        let az = sector / azimuth as f64 * std::f64::consts::TAU;
        DVec3::new(sin_polar * az.cos(), sin_polar * az.sin(), cos_polar) * DOME_RADIUS
    };
    for (index, &energy) in map.energy.iter().enumerate() {
        if energy.is_nan() || energy <= 0.0 {
            continue;
        }
        let t = 1.0 + (energy / brightest).log10() / DOME_DECADES;
        if t <= 0.0 {
            continue;
        }
        let [r, g, b] = dome_colour(t);
        // Faint where little light leaves, so the map and the rays stay visible through it.
        let colour = [r, g, b, 0.06 + 0.5 * (t * t) as f32];
        let (band, sector) = ((index / azimuth) as f64, (index % azimuth) as f64);
        let quad = [
            corner(band, sector),
            corner(band + 1.0, sector),
            corner(band + 1.0, sector + 1.0),
            corner(band, sector + 1.0),
        ];
        for k in [0, 1, 2, 0, 2, 3] {
            let p = quad[k];
            triangles.push(LineVertex {
                position: [p.x as f32, p.y as f32, p.z as f32],
                colour,
            });
        }
    }
    triangles
}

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
struct ViewCallback {
    mesh: Arc<MeshData>,
    uniforms: [u8; UNIFORM_BYTES as usize],
    overlay_version: u64,
    lines: Arc<OverlayVertices>,
    triangles: Arc<OverlayVertices>,
    size_px: [u32; 2],
    /// Counts the 3D passes drawn (see [`GonioApp::view3d_renders`]).
    renders: Arc<AtomicU64>,
}

/// Vertices of one overlay primitive list, as uploaded.
pub(crate) struct OverlayVertices {
    bytes: Vec<u8>,
    count: u32,
}

impl OverlayVertices {
    fn new(vertices: &[LineVertex]) -> Arc<Self> {
        Arc::new(OverlayVertices {
            bytes: line_bytes(vertices),
            count: vertices.len() as u32,
        })
    }
}

/// What the overlay shows: the lamp and receptor, the map's mesh and its exaggeration, and the
/// selected surface's ray paths and exit dome when they are on. The shared data is compared by
/// identity (the key holds it, so an address is never reused while it is compared).
#[derive(Clone)]
struct OverlayKey {
    set_up: OverlaySetUp,
    mesh: Arc<MeshData>,
    exaggeration: f64,
    paths: Option<Arc<Vec<RayPath>>>,
    /// (surface id, trace generation, rays so far) of the dome's trace.
    hemisphere: Option<(u64, u64, u64)>,
}

impl PartialEq for OverlayKey {
    fn eq(&self, other: &Self) -> bool {
        self.set_up == other.set_up
            && Arc::ptr_eq(&self.mesh, &other.mesh)
            && self.exaggeration.to_bits() == other.exaggeration.to_bits()
            && match (&self.paths, &other.paths) {
                (Some(a), Some(b)) => Arc::ptr_eq(a, b),
                (None, None) => true,
                _ => false,
            }
            && self.hemisphere == other.hemisphere
    }
}

/// The overlay's vertices, rebuilt only when what they show changes (not on every frame).
pub(crate) struct OverlayCache {
    key: OverlayKey,
    /// Number of builds so far; the renderer uploads new vertex buffers only when it changes.
    version: u64,
    lines: Arc<OverlayVertices>,
    triangles: Arc<OverlayVertices>,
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

/// Label of the ray-path checkbox (the tests find it by this name).
pub const RAY_PATHS_LABEL: &str = "Ray paths";
/// Label of the exit-hemisphere checkbox.
pub const HEMISPHERE_LABEL: &str = "Exit hemisphere";

impl super::gonio_app::GonioApp {
    /// Where the lamp handle was drawn last frame: centre and radius in points.
    pub fn lamp_handle(&self) -> Option<(egui::Pos2, f32)> {
        self.lamp_handle
    }

    /// The 3D view's camera.
    pub fn camera(&self) -> Camera {
        self.camera
    }

    /// The lamp centre in view units (its distance shortened as drawn).
    fn lamp_centre_view(&self, mesh: &MeshData) -> Option<(DVec3, f64)> {
        let config = self.scene.trace_config().ok()?;
        let distance = (config.lamp.distance / mesh.metres_per_unit).min(MAX_DISPLAY_DISTANCE);
        let radius = config.lamp.radius / mesh.metres_per_unit;
        Some((config.lamp.towards_lamp() * distance, radius))
    }

    /// Drag handling: the lamp handle, ctrl-drag, pan, orbit, zoom.
    fn view3d_interaction(
        &mut self,
        ui: &egui::Ui,
        rect: egui::Rect,
        response: &egui::Response,
        mesh: &MeshData,
    ) {
        let aspect = rect.width() / rect.height().max(1.0);
        // Where the lamp is on screen (hit-test area of the handle).
        self.lamp_handle = self.lamp_centre_view(mesh).and_then(|(centre, radius)| {
            let centre32 = centre.as_vec3();
            let ndc = self.camera.project(aspect, centre32)?;
            let position = from_ndc(rect, ndc);
            let (_, across) = self
                .scene
                .trace_config()
                .ok()
                .map(|c| c.lamp.disk_axes())
                .unwrap_or((DVec3::X, DVec3::Y));
            let rim = self
                .camera
                .project(aspect, (centre + across * radius).as_vec3())
                .map(|n| from_ndc(rect, n).distance(position))
                .unwrap_or(0.0);
            Some((position, rim.max(LAMP_HANDLE_MIN_RADIUS)))
        });
        let on_handle = |pos: Option<egui::Pos2>| -> bool {
            match (pos, self.lamp_handle) {
                (Some(pos), Some((centre, radius))) => pos.distance(centre) <= radius,
                _ => false,
            }
        };
        let modifiers = ui.input(|i| i.modifiers);
        if response.drag_started_by(egui::PointerButton::Primary)
            && !modifiers.command
            && !modifiers.shift
        {
            let origin = ui.input(|i| i.pointer.press_origin());
            self.dragging_lamp = on_handle(origin);
        }
        if !response.dragged() && !response.drag_started() {
            self.dragging_lamp = false;
        }
        let hover = response.hover_pos();
        if self.dragging_lamp {
            ui.ctx().set_cursor_icon(egui::CursorIcon::Grabbing);
        } else if response.hovered() && on_handle(hover) {
            ui.ctx().set_cursor_icon(egui::CursorIcon::Grab);
        }
        let delta = response.drag_delta();
        if self.dragging_lamp && response.dragged_by(egui::PointerButton::Primary) {
            let before = (self.scene.lamp_theta_deg, self.scene.lamp_phi_deg);
            if let Some(pointer) = response.interact_pointer_pos() {
                let ndc = to_ndc(rect, pointer);
                if modifiers.alt {
                    // Alt: the lamp follows the pointer over its sphere, azimuth included.
                    if let Some((centre, _)) = self.lamp_centre_view(mesh) {
                        let radius = centre.length() as f32;
                        if let Some((theta, phi)) =
                            lamp_angles_at(&self.camera, aspect, ndc, radius, centre.as_vec3())
                        {
                            self.scene.lamp_theta_deg = theta;
                            self.scene.lamp_phi_deg = phi;
                        }
                    }
                } else if let Some(theta) =
                    lamp_theta_in_plane_at(&self.camera, aspect, ndc, self.scene.lamp_phi_deg)
                {
                    self.scene.lamp_theta_deg = theta;
                }
            }
            if before != (self.scene.lamp_theta_deg, self.scene.lamp_phi_deg) {
                // The side panel was drawn before this view in this frame: draw the next one at
                // once, so that the slider, the overlay and the plot show the same angle.
                ui.ctx().request_repaint();
            }
        } else if response.dragged_by(egui::PointerButton::Primary) && modifiers.command {
            self.scene.lamp_phi_deg = wrap_azimuth(self.scene.lamp_phi_deg + delta.x as f64 * 0.5);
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
        if response.double_clicked() && !on_handle(hover) {
            self.camera = Camera::default();
        }
    }

    /// What the overlay of `mesh` shows now (see [`OverlayKey`]).
    fn overlay_key(&self, mesh: &Arc<MeshData>, exaggeration: f64) -> OverlayKey {
        let slot = self
            .selected
            .and_then(|id| self.surfaces.iter().find(|s| s.id == id))
            .or_else(|| self.surfaces.first());
        let paths = slot
            .filter(|_| self.view.show_ray_paths)
            .and_then(|slot| slot.paths.clone());
        let hemisphere = slot.filter(|_| self.view.show_hemisphere).and_then(|slot| {
            let result = slot.result.as_ref()?;
            result.hemisphere.as_ref()?;
            Some((slot.id, slot.result_generation, result.rays))
        });
        OverlayKey {
            set_up: overlay_set_up(&self.scene),
            mesh: mesh.clone(),
            exaggeration,
            paths,
            hemisphere,
        }
    }

    /// The overlay's vertices for `key`: the cached ones while it is unchanged, else built anew
    /// (lamp, beam, receptor and outline lines, the ray paths, the exit dome).
    fn overlay_vertices(&mut self, key: OverlayKey) -> &OverlayCache {
        if self.overlay_cache.as_ref().is_some_and(|c| c.key != key) {
            self.overlay_cache = None;
        }
        let (surfaces, builds) = (&self.surfaces, &mut self.overlay_builds);
        self.overlay_cache.get_or_insert_with(|| {
            let mut lines = overlay_lines(&key.set_up, &key.mesh);
            if let Some(paths) = &key.paths {
                lines.extend(path_lines(paths, &key.mesh, key.exaggeration));
            }
            let triangles = key
                .hemisphere
                .and_then(|(id, _, _)| surfaces.iter().find(|s| s.id == id))
                .and_then(|slot| slot.result.as_ref())
                .and_then(|result| result.hemisphere.as_ref())
                .map(hemisphere_triangles)
                .unwrap_or_default();
            *builds += 1;
            OverlayCache {
                key,
                version: *builds,
                lines: OverlayVertices::new(&lines),
                triangles: OverlayVertices::new(&triangles),
            }
        })
    }

    /// How many times the 3D view's overlay vertices were built (they are cached between changes).
    pub fn overlay_builds(&self) -> u64 {
        self.overlay_builds
    }

    /// How many times the 3D view's offscreen pass was drawn: only when the mesh, camera, light,
    /// exaggeration, overlay or size changed, not on every frame egui paints.
    pub fn view3d_renders(&self) -> u64 {
        self.view3d_renders.load(Ordering::Relaxed)
    }

    /// The 3D view of the selected surface, `height` points tall.
    pub(crate) fn view3d_ui(&mut self, ui: &mut egui::Ui, height: f32) {
        let size = egui::vec2(ui.available_width(), height);
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        let painter = ui.painter_at(rect);
        let selected = self
            .selected
            .and_then(|id| self.surfaces.iter().find(|s| s.id == id))
            .or_else(|| self.surfaces.first());
        let mesh = selected
            .and_then(|s| s.loaded())
            .and_then(|l| l.mesh.clone());
        let Some(mesh) = mesh else {
            painter.rect_filled(rect, 4.0, egui::Color32::from_gray(25));
            let loading =
                selected.filter(|s| matches!(s.status, super::gonio_app::SlotStatus::Loading));
            let text = match loading.and_then(|s| s.load_progress.as_ref()) {
                Some(progress) => format!("loading {}", progress.text()),
                None if loading.is_some() => "loading…".to_string(),
                None => "no surface loaded".to_string(),
            };
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                text,
                egui::FontId::proportional(14.0),
                egui::Color32::GRAY,
            );
            self.lamp_handle = None;
            return;
        };
        self.view3d_interaction(ui, rect, &response, &mesh);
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
            let key = self.overlay_key(&mesh, exaggeration as f64);
            let overlay = self.overlay_vertices(key);
            let (overlay_version, lines, triangles) = (
                overlay.version,
                overlay.lines.clone(),
                overlay.triangles.clone(),
            );
            let callback = ViewCallback {
                uniforms: uniform_bytes(
                    self.camera
                        .view_projection(rect.width() / rect.height().max(1.0)),
                    light,
                    exaggeration,
                ),
                overlay_version,
                lines,
                triangles,
                mesh: mesh.clone(),
                size_px,
                renders: Arc::clone(&self.view3d_renders),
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
        // The lamp handle: a ring around the lamp disk, brighter when it can be grabbed.
        if let Some((centre, radius)) = self.lamp_handle {
            if rect.contains(centre) {
                let hot = self.dragging_lamp
                    || response
                        .hover_pos()
                        .is_some_and(|p| p.distance(centre) <= radius);
                let colour = egui::Color32::from_rgba_unmultiplied(
                    255,
                    217,
                    51,
                    if hot { 230 } else { 110 },
                );
                painter.circle_stroke(
                    centre,
                    radius + 3.0,
                    egui::Stroke::new(if hot { 2.5 } else { 1.0 }, colour),
                );
                if hot {
                    painter.text(
                        centre + egui::vec2(radius + 6.0, -radius),
                        egui::Align2::LEFT_BOTTOM,
                        format!(
                            "lamp θ {:.1}° φ {:.1}°",
                            self.scene.lamp_theta_deg, self.scene.lamp_phi_deg
                        ),
                        egui::FontId::proportional(12.0),
                        colour,
                    );
                }
            }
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
        let hint = format!(
            "drag the lamp disk: θ · alt-drag it: θ and φ · drag: orbit · right/shift-drag: pan · scroll: zoom · ctrl-drag: lamp · {} x {} mesh points · z x{:.0}",
            mesh.points_x, mesh.points_y, exaggeration
        );
        painter.text(
            rect.left_bottom() + egui::vec2(8.0, -6.0),
            egui::Align2::LEFT_BOTTOM,
            hint,
            font.clone(),
            text_colour,
        );
        if self.view.show_ray_paths {
            // Colour key of the ray paths, one line above the hints.
            let mut at = rect.left_bottom() + egui::vec2(8.0, -22.0);
            let key = [
                ("ray paths:", [0.86, 0.86, 0.86, 1.0]),
                ("1 bounce", [1.0, 0.6, 0.15, 1.0]),
                ("2 bounces", [0.95, 0.3, 0.95, 1.0]),
                ("3 or more", [1.0, 0.2, 0.2, 1.0]),
                ("lost (side, hole, trapped)", [0.65, 0.65, 0.65, 1.0]),
            ];
            for (text, [r, g, b, _]) in key {
                let colour = egui::Color32::from_rgb(
                    (r * 255.0) as u8,
                    (g * 255.0) as u8,
                    (b * 255.0) as u8,
                );
                let drawn = painter.text(at, egui::Align2::LEFT_BOTTOM, text, font.clone(), colour);
                at.x = drawn.right() + 10.0;
            }
        }
        let mut z = self.view.z_exaggeration;
        let toolbar_rect = egui::Rect::from_min_size(
            rect.left_top() + egui::vec2(8.0, 8.0),
            egui::vec2((rect.width() - 120.0).max(100.0), 20.0),
        );
        let mut overlay = ui.new_child(egui::UiBuilder::new().max_rect(toolbar_rect));
        overlay.horizontal(|ui| {
            ui.add(
                egui::Slider::new(&mut z, 0.1..=10.0)
                    .logarithmic(true)
                    .text("z exaggeration"),
            )
            .on_hover_text("Heights drawn this many times the automatic scale (the full height range as a quarter of the map width). Paper is flat: its roughness is tiny compared with the field.");
            ui.checkbox(&mut self.view.show_ray_paths, RAY_PATHS_LABEL)
                .on_hover_text("Draw a sample of the traced rays (the same rays, Fresnel weights and random streams as the trace): a stub of the incoming beam, each reflection on the (exaggerated) surface, and the exit direction. Coloured by the number of bounces: orange single scattering (what facet models describe), magenta 2, red 3 or more (multiple scattering in the valleys), grey rays lost through the side, a hole or the bounce limit.");
            ui.checkbox(&mut self.view.show_hemisphere, HEMISPHERE_LABEL)
                .on_hover_text("The hemisphere of exit directions: a dome over the map whose equal-solid-angle cells are coloured by the energy leaving through them (log scale, 4 decades). A smooth surface gives one bright spot at the specular direction; roughness spreads it into a lobe, mostly in the plane of incidence, and multiple scattering adds a faint background.");
        });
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
    fn the_lamp_under_the_pointer_has_the_angles_it_was_drawn_at() {
        let camera = Camera::default();
        let aspect = 2.0;
        for (theta, phi) in [(75.0f64, 0.0f64), (30.0, 200.0), (60.0, 300.0)] {
            let lamp = crate::trace::direction(theta.to_radians(), phi.to_radians()) * 3.0;
            let ndc = camera.project(aspect, lamp.as_vec3()).unwrap();
            let (t, p) = lamp_angles_at(&camera, aspect, ndc, 3.0, lamp.as_vec3()).unwrap();
            assert!((t - theta).abs() < 0.05, "{t} vs {theta}");
            let dp = (p - phi).rem_euclid(360.0);
            assert!(dp.min(360.0 - dp) < 0.05, "{p} vs {phi}");
            assert!((-180.0..=180.0).contains(&p), "{p}");
            // Dragged in its plane of incidence, the lamp keeps its azimuth and finds its θ.
            let in_plane = lamp_theta_in_plane_at(&camera, aspect, ndc, phi).unwrap();
            assert!((in_plane - theta).abs() < 0.05, "{in_plane} vs {theta}");
        }
        // A pointer off the lamp's sphere still gives a θ in the plane of incidence, and moving
        // it up the screen raises the lamp towards the normal.
        let low = camera
            .project(aspect, crate::trace::direction(1.3, 0.0).as_vec3() * 3.0)
            .unwrap();
        let high = camera
            .project(aspect, crate::trace::direction(0.4, 0.0).as_vec3() * 3.0)
            .unwrap();
        let t_low = lamp_theta_in_plane_at(&camera, aspect, low, 0.0).unwrap();
        let t_high = lamp_theta_in_plane_at(&camera, aspect, high, 0.0).unwrap();
        assert!(t_high < t_low, "{t_high} vs {t_low}");
        assert_eq!(wrap_azimuth(350.0), -10.0);
        assert_eq!(wrap_azimuth(-180.0), 180.0);
        assert_eq!(wrap_azimuth(540.0), 180.0);
        // Far off the sphere: clamps to a valid lamp position.
        let (t, _) = lamp_angles_at(
            &camera,
            aspect,
            [0.99, -0.99],
            3.0,
            Vec3::new(3.0, 0.0, 0.5),
        )
        .unwrap();
        assert!((0.0..=89.9).contains(&t));
        let rect = egui::Rect::from_min_size(egui::pos2(10.0, 20.0), egui::vec2(200.0, 100.0));
        let p = from_ndc(rect, [0.5, -0.5]);
        let back = to_ndc(rect, p);
        assert!((back[0] - 0.5).abs() < 1e-6 && (back[1] + 0.5).abs() < 1e-6);
    }

    #[test]
    fn ray_paths_start_at_the_surface_and_escape_along_their_direction() {
        let mesh = super::super::mesh::build_mesh(1, 4, 4, 1e-5, 1e-5, &[0.0; 16]).unwrap();
        let exit = DVec3::new(-0.5, 0.0, 0.5f64.sqrt() * 0.0 + 0.75f64.sqrt()).normalize();
        let path = RayPath {
            points: vec![DVec3::new(1e-5, 0.0, 1e-3), DVec3::new(0.0, 0.0, 0.0)],
            end: PathEnd::Escaped(exit),
        };
        let lines = path_lines(std::slice::from_ref(&path), &mesh, 10.0);
        assert_eq!(lines.len(), 4, "incoming stub and the exit segment");
        assert_eq!(lines[1].position, [0.0, 0.0, 0.0]);
        let end = lines[3].position;
        assert!((end[0] as f64 - exit.x * RAY_TAIL).abs() < 1e-5);
        assert!((end[2] as f64 - exit.z * RAY_TAIL).abs() < 1e-5);
        assert_eq!(lines[2].colour, path_colour(&path));
        let lost = RayPath {
            end: PathEnd::LostSide,
            ..path
        };
        assert_ne!(
            path_colour(&lost),
            lines[2].colour,
            "lost rays are drawn apart"
        );
    }

    #[test]
    fn dome_has_a_quad_per_lit_bin_on_the_sphere() {
        let bins = crate::trace::HemisphereBins {
            polar_bins: 4,
            azimuth_bins: 8,
        };
        let mut energy = vec![0.0; 32];
        energy[3] = 0.1;
        energy[20] = 1e-6; // below the 4 decades shown
        energy[9] = 0.01;
        let triangles = hemisphere_triangles(&HemisphereMap { bins, energy });
        assert_eq!(triangles.len(), 2 * 6);
        for v in &triangles {
            let r = glam::Vec3::from(v.position).length() as f64;
            assert!((r - DOME_RADIUS).abs() < 1e-5);
            assert!(v.position[2] >= 0.0);
        }
        // The brightest bin is the brightest colour.
        assert!(triangles[0].colour[3] > triangles[6].colour[3]);
    }

    #[test]
    fn overlay_has_lamp_spot_and_receptor() {
        let mesh = super::super::mesh::build_mesh(1, 4, 4, 1e-5, 1e-5, &[0.0; 16]).unwrap();
        let lines = overlay_lines(&overlay_set_up(&Scene::default()), &mesh);
        assert!(lines.len() > 200 && lines.len().is_multiple_of(2));
        // The specular segment ends along S = (-sin 75, 0, cos 75).
        let s = (-(75f64.to_radians().sin()), 75f64.to_radians().cos());
        assert!(lines
            .iter()
            .any(|v| (v.position[0] as f64 - 2.5 * s.0).abs() < 1e-5
                && (v.position[2] as f64 - 2.5 * s.1).abs() < 1e-5));
    }
}
