//! What the 3D view draws over the mesh, as coloured vertices in view units: the lamp, its beam
//! and spot, the specular direction and the receptor's cone, the disk receptor and the map's
//! outline (lines), the traced ray paths (lines), and the exit hemisphere (triangles); with the
//! cache that rebuilds them only when what they show changes.

use crate::app::mesh::MeshData;
use crate::app::state::Scene;
use crate::trace::{HemisphereMap, Lamp, PathEnd, RayPath, Receptor};
use eframe::egui;
use glam::DVec3;
use std::sync::Arc;

/// Longest lamp or receptor distance drawn, view units.
pub const MAX_DISPLAY_DISTANCE: f64 = 3.0;
/// Smallest and largest radius the lamp and receptor disks are drawn with, view units (the map's
/// half-width is 1). A disk is drawn to scale between them and at the nearer bound outside, so it
/// stays a usable handle on a wide field (a 25 µm lamp over a 1 mm map would be a few pixels) and
/// does not cover a small one; the beam still lands on the spot, which is always drawn to scale.
pub const DRAWN_DISK_RADIUS: std::ops::RangeInclusive<f64> = 0.12..=0.5;

/// The radius a lamp or receptor disk of `radius` view units is drawn with.
pub fn drawn_disk_radius(radius: f64) -> f64 {
    radius.clamp(*DRAWN_DISK_RADIUS.start(), *DRAWN_DISK_RADIUS.end())
}

/// Radius of the exit-direction dome, view units (the map's half-width is 1).
pub const DOME_RADIUS: f64 = 1.6;
/// Length of the drawn incoming and escaping ray segments, view units.
const RAY_TAIL: f64 = 1.4;
/// Decades of energy the dome's colour scale spans below its brightest bin.
const DOME_DECADES: f64 = 4.0;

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
pub(super) struct LineVertex {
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
pub(super) type OverlaySetUp = Option<(Lamp, Receptor)>;

pub(super) fn overlay_set_up(scene: &Scene) -> OverlaySetUp {
    scene
        .trace_config()
        .ok()
        .map(|config| (config.lamp, config.receptor))
}

/// The points of the overlay's lines (what "Frame all" keeps in view).
pub(super) fn overlay_points(lines: &[LineVertex]) -> Vec<glam::Vec3> {
    lines
        .iter()
        .map(|vertex| glam::Vec3::from_array(vertex.position))
        .collect()
}

/// The overlay: lamp disk, beam, spot, specular direction and cone, disk receptor, map outline.
pub(super) fn overlay_lines(set_up: &OverlaySetUp, mesh: &MeshData) -> Vec<LineVertex> {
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
    let true_radius = lamp.radius / unit;
    let radius = drawn_disk_radius(true_radius);
    let distance = (lamp.distance / unit).min(MAX_DISPLAY_DISTANCE);
    let lamp_centre = towards_lamp * distance;
    let disk = circle(lamp_centre, axis_in_plane, axis_across, radius, radius, 48);
    push_loop(&mut lines, &disk, lamp_colour);
    // Beam: from the drawn rim to where the true rim's rays meet the mean plane z = 0 along -L
    // (the rim of the spot).
    let to_scale = true_radius / radius;
    for point in disk.iter().step_by(6).chain(std::iter::once(&lamp_centre)) {
        let true_point = lamp_centre + (*point - lamp_centre) * to_scale;
        let t = true_point.z / towards_lamp.z.max(1e-6);
        push_segment(
            &mut lines,
            *point,
            true_point - towards_lamp * t,
            beam_colour,
        );
    }
    push_loop(&mut lines, &spot(&lamp, unit), lamp_colour);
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
        let drawn = drawn_disk_radius(disk.radius / unit);
        let receptor = circle(receptor_centre, spec_a, spec_b, drawn, drawn, 48);
        push_loop(&mut lines, &receptor, [0.4, 1.0, 0.5, 1.0]);
    }
    // Map outline.
    push_loop(
        &mut lines,
        &rectangle(mesh.half_x as f64, mesh.half_y as f64),
        [0.8, 0.8, 0.8, 0.6],
    );
    lines
}

/// A window of the representative-surface study on the map: a square of side `window_m` at the
/// map's centre (clipped to the map) and the spot of the lamp the study fits to it
/// ([`Lamp::radius_fitting`] at the scene's incidence), in magenta.
pub(super) fn window_lines(window_m: f64, lamp: &Lamp, mesh: &MeshData) -> Vec<LineVertex> {
    let mut lines = Vec::new();
    let unit = mesh.metres_per_unit;
    let colour = [0.95, 0.35, 0.95, 1.0];
    let half = 0.5 * window_m / unit;
    let (hx, hy) = (half.min(mesh.half_x as f64), half.min(mesh.half_y as f64));
    push_loop(&mut lines, &rectangle(hx, hy), colour);
    let fitted = Lamp {
        radius: Lamp::radius_fitting(window_m, window_m, lamp.theta),
        ..*lamp
    };
    push_loop(&mut lines, &spot(&fitted, unit), colour);
    lines
}

/// The lamp's spot on the mean plane: the ellipse of semi-axes r (across) and r / cos theta (in
/// the plane of incidence), view units.
fn spot(lamp: &Lamp, unit: f64) -> Vec<DVec3> {
    let (across, along) = lamp.spot_semi_axes();
    circle(
        DVec3::ZERO,
        DVec3::new(lamp.phi.cos(), lamp.phi.sin(), 0.0),
        DVec3::new(-lamp.phi.sin(), lamp.phi.cos(), 0.0),
        along / unit,
        across / unit,
        64,
    )
}

/// The corners of a rectangle of half-sides `hx`, `hy` on the mean plane, centred on the map.
fn rectangle(hx: f64, hy: f64) -> [DVec3; 4] {
    [
        DVec3::new(-hx, -hy, 0.0),
        DVec3::new(hx, -hy, 0.0),
        DVec3::new(hx, hy, 0.0),
        DVec3::new(-hx, hy, 0.0),
    ]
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
pub(super) fn path_lines(paths: &[RayPath], mesh: &MeshData, exaggeration: f64) -> Vec<LineVertex> {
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

/// The dome's outline, drawn whenever the exit hemisphere is shown: its rim on the mean plane, the
/// parallels at 30 and 60 degrees from the normal and four meridians, so the dome reads as a dome
/// even when a smooth surface lights a single bin (its specular spot).
pub(super) fn dome_outline_lines() -> Vec<LineVertex> {
    let mut lines = Vec::new();
    let colour = [0.75, 0.75, 0.8, 0.35];
    for polar_deg in [90.0f64, 60.0, 30.0] {
        let (sin, cos) = polar_deg.to_radians().sin_cos();
        let ring = circle(
            DVec3::new(0.0, 0.0, cos * DOME_RADIUS),
            DVec3::X,
            DVec3::Y,
            sin * DOME_RADIUS,
            sin * DOME_RADIUS,
            72,
        );
        push_loop(&mut lines, &ring, colour);
    }
    for quarter in 0..4 {
        let azimuth = quarter as f64 * std::f64::consts::FRAC_PI_2;
        let (sin_az, cos_az) = azimuth.sin_cos();
        let arc: Vec<DVec3> = (0..=24)
            .map(|k| {
                let polar = k as f64 / 24.0 * std::f64::consts::FRAC_PI_2;
                DVec3::new(polar.sin() * cos_az, polar.sin() * sin_az, polar.cos()) * DOME_RADIUS
            })
            .collect();
        for pair in arc.windows(2) {
            push_segment(&mut lines, pair[0], pair[1], colour);
        }
    }
    lines
}

/// The hemisphere map as translucent quads on a dome of radius [`DOME_RADIUS`]: one per
/// equal-solid-angle bin that received light, coloured by log energy over [`DOME_DECADES`] decades
/// below the brightest bin.
pub(super) fn hemisphere_triangles(map: &HemisphereMap) -> Vec<LineVertex> {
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

/// Vertices of one overlay primitive list, as uploaded.
pub(crate) struct OverlayVertices {
    pub(super) bytes: Vec<u8>,
    pub(super) count: u32,
}

impl OverlayVertices {
    pub(super) fn new(vertices: &[LineVertex]) -> Arc<Self> {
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
pub(super) struct OverlayKey {
    pub(super) set_up: OverlaySetUp,
    pub(super) mesh: Arc<MeshData>,
    pub(super) exaggeration: f64,
    pub(super) paths: Option<Arc<Vec<RayPath>>>,
    /// (surface id, trace generation, rays so far) of the dome's trace.
    pub(super) hemisphere: Option<(u64, u64, u64)>,
    /// The side of the representative-surface window shown on the map, metres.
    pub(super) window_m: Option<f64>,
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
            && self.window_m == other.window_m
    }
}

/// The overlay's vertices, rebuilt only when what they show changes (not on every frame).
pub(crate) struct OverlayCache {
    pub(super) key: OverlayKey,
    /// Number of builds so far; the renderer uploads new vertex buffers only when it changes.
    pub(super) version: u64,
    pub(super) lines: Arc<OverlayVertices>,
    pub(super) triangles: Arc<OverlayVertices>,
}

fn line_bytes(lines: &[LineVertex]) -> Vec<u8> {
    lines
        .iter()
        .flat_map(|v| v.position.into_iter().chain(v.colour))
        .flat_map(|f| f.to_le_bytes())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_paths_start_at_the_surface_and_escape_along_their_direction() {
        let mesh = crate::app::mesh::build_mesh(1, 4, 4, 1e-5, 1e-5, &[0.0; 16]).unwrap();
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
    fn dome_outline_lies_on_the_dome_and_reaches_its_rim_and_top() {
        let lines = dome_outline_lines();
        assert_eq!(lines.len() % 2, 0, "segments come in pairs");
        let points = overlay_points(&lines);
        for p in &points {
            assert!((p.length() - DOME_RADIUS as f32).abs() < 1e-5, "{p:?}");
            assert!(p.z >= -1e-6, "{p:?} below the mean plane");
        }
        let top = points.iter().map(|p| p.z).fold(f32::MIN, f32::max);
        let rim = points.iter().filter(|p| p.z.abs() < 1e-6).count();
        assert!(
            (top - DOME_RADIUS as f32).abs() < 1e-5,
            "the meridians meet at the top"
        );
        assert!(rim >= 72, "the rim is drawn on the mean plane");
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
        let mesh = crate::app::mesh::build_mesh(1, 4, 4, 1e-5, 1e-5, &[0.0; 16]).unwrap();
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
