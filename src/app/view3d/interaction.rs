//! The 3D view in the window: drawing it for the selected surface (the paint callback, the lamp
//! handle, the colour bar, the hints and the toolbar) and its pointer handling (orbit, pan, zoom
//! and dragging the lamp).

use super::camera::{
    from_ndc, lamp_angles_at, lamp_theta_in_plane_at, to_ndc, wrap_azimuth, Camera,
};
use super::gpu::{uniform_bytes, ViewCallback};
use super::overlay::{
    colour_map, dome_outline_lines, drawn_disk_radius, hemisphere_triangles, overlay_lines,
    overlay_points, overlay_set_up, path_lines, window_lines, OverlayCache, OverlayKey,
    OverlayVertices, MAX_DISPLAY_DISTANCE,
};
use crate::app::gonio_app::{GonioApp, SlotStatus};
use crate::app::mesh::MeshData;
use eframe::egui;
use eframe::egui_wgpu;
use glam::{DVec3, Vec3};
use std::sync::atomic::Ordering;
use std::sync::Arc;

/// Smallest screen radius of the lamp handle, points.
pub const LAMP_HANDLE_MIN_RADIUS: f32 = 14.0;

/// Label of the ray-path checkbox (the tests find it by this name).
pub const RAY_PATHS_LABEL: &str = "Ray paths";
/// The 3D toolbar's button that brings the map, lamp and receptor into view.
pub const FRAME_ALL_LABEL: &str = "Frame all";
/// Label of the exit-hemisphere checkbox.
pub const HEMISPHERE_LABEL: &str = "Exit hemisphere";

impl GonioApp {
    /// Where the lamp handle was drawn last frame: centre and radius in points.
    pub fn lamp_handle(&self) -> Option<(egui::Pos2, f32)> {
        self.frame_cache.lamp_handle
    }

    /// The 3D view's camera.
    pub fn camera(&self) -> Camera {
        self.camera
    }

    /// The lamp centre in view units (its distance shortened as drawn).
    fn lamp_centre_view(&self, mesh: &MeshData) -> Option<(DVec3, f64)> {
        let config = self.scene.trace_config().ok()?;
        let distance = (config.lamp.distance / mesh.metres_per_unit).min(MAX_DISPLAY_DISTANCE);
        let radius = drawn_disk_radius(config.lamp.radius / mesh.metres_per_unit);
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
        self.frame_cache.lamp_handle = self.lamp_centre_view(mesh).and_then(|(centre, radius)| {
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
            match (pos, self.frame_cache.lamp_handle) {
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
            self.frame_cache.dragging_lamp = on_handle(origin);
        }
        if !response.dragged() && !response.drag_started() {
            self.frame_cache.dragging_lamp = false;
        }
        let hover = response.hover_pos();
        if self.frame_cache.dragging_lamp {
            ui.ctx().set_cursor_icon(egui::CursorIcon::Grabbing);
        } else if response.hovered() && on_handle(hover) {
            ui.ctx().set_cursor_icon(egui::CursorIcon::Grab);
        }
        let delta = response.drag_delta();
        if self.frame_cache.dragging_lamp && response.dragged_by(egui::PointerButton::Primary) {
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
            .surface_in_3d_view()
            .and_then(|id| self.surfaces.iter().find(|s| s.id == id));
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
            window_m: self.window_in_3d_view(),
        }
    }

    /// The representative-surface window drawn on the 3D view's map: the one picked in the
    /// study's window, while that window is open and its study is of the surface shown.
    pub fn window_in_3d_view(&self) -> Option<f64> {
        let view = &self.representative_view;
        let (key, _) = view.report()?;
        (view.open && Some(key.surface_id) == self.surface_in_3d_view())
            .then_some(view.shown_window_m)
            .flatten()
    }

    /// The overlay's vertices for `key`: the cached ones while it is unchanged, else built anew
    /// (lamp, beam, receptor and outline lines, the ray paths, the exit dome).
    fn overlay_vertices(&mut self, key: OverlayKey) -> &OverlayCache {
        if self
            .frame_cache
            .overlay_cache
            .as_ref()
            .is_some_and(|c| c.key != key)
        {
            self.frame_cache.overlay_cache = None;
        }
        let (surfaces, builds) = (&self.surfaces, &mut self.counters.overlay_builds);
        self.frame_cache.overlay_cache.get_or_insert_with(|| {
            let mut lines = overlay_lines(&key.set_up, &key.mesh);
            if let (Some(window), Some((lamp, _))) = (key.window_m, &key.set_up) {
                lines.extend(window_lines(window, lamp, &key.mesh));
            }
            if let Some(paths) = &key.paths {
                lines.extend(path_lines(paths, &key.mesh, key.exaggeration));
            }
            if key.hemisphere.is_some() {
                lines.extend(dome_outline_lines());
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

    /// How many line and triangle vertices the 3D view's overlay holds now (none before it is drawn).
    pub fn overlay_vertex_counts(&self) -> (u32, u32) {
        self.frame_cache
            .overlay_cache
            .as_ref()
            .map_or((0, 0), |cache| (cache.lines.count, cache.triangles.count))
    }

    /// How many times the 3D view's overlay vertices were built (they are cached between changes).
    pub fn overlay_builds(&self) -> u64 {
        self.counters.overlay_builds
    }

    /// How many times the 3D view's offscreen pass was drawn: only when the mesh, camera, light,
    /// exaggeration, overlay or size changed, not on every frame egui paints.
    pub fn view3d_renders(&self) -> u64 {
        self.counters.view3d_renders.load(Ordering::Relaxed)
    }

    /// The 3D view of the selected surface, `height` points tall.
    /// Returns where it was drawn.
    pub(crate) fn view3d_ui(&mut self, ui: &mut egui::Ui, height: f32) -> egui::Rect {
        let size = egui::vec2(ui.available_width(), height);
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        let painter = ui.painter_at(rect);
        let selected = self
            .surface_in_3d_view()
            .and_then(|id| self.surfaces.iter().find(|s| s.id == id));
        let mesh = selected
            .and_then(|s| s.loaded())
            .and_then(|l| l.mesh.clone());
        let Some(mesh) = mesh else {
            painter.rect_filled(rect, 4.0, egui::Color32::from_gray(25));
            let loading = selected.filter(|s| matches!(s.status, SlotStatus::Loading));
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
            self.frame_cache.lamp_handle = None;
            return rect;
        };
        self.view3d_interaction(ui, rect, &response, &mesh);
        let exaggeration = mesh.auto_exaggeration * self.view.z_exaggeration;
        if self.runtime.view3d.is_some() {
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
                renders: Arc::clone(&self.counters.view3d_renders),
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
        if let Some((centre, radius)) = self.frame_cache.lamp_handle {
            if rect.contains(centre) {
                let hot = self.frame_cache.dragging_lamp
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
            "drag the lamp: θ · alt-drag it: θ, φ · drag: orbit · right-drag: pan · scroll: zoom · {} x {} points · heights x{:.0} ({:.2} × auto {:.0}) · disks not to scale",
            mesh.points_x,
            mesh.points_y,
            exaggeration,
            self.view.z_exaggeration,
            mesh.auto_exaggeration
        );
        // Wrapped to the view's width (two lines in a narrow window), never cut at its edge.
        let hint = painter.layout(
            hint,
            font.clone(),
            text_colour,
            (rect.width() - 16.0).max(50.0),
        );
        let hint_top = rect.bottom() - 6.0 - hint.size().y;
        painter.galley(egui::pos2(rect.left() + 8.0, hint_top), hint, text_colour);
        if self.view.show_ray_paths {
            // Colour key of the ray paths, one line above the hints.
            let mut at = egui::pos2(rect.left() + 8.0, hint_top - 2.0);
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
            crate::app::controls::slider_with_tooltip(
                ui,
                egui::Slider::new(&mut z, 0.1..=10.0)
                    .logarithmic(true)
                    .text("z exaggeration"),
                "Heights drawn this many times the automatic scale (the full height range as a quarter of the map width). Paper is flat: its roughness is tiny compared with the field.",
            );
            if ui
                .button(FRAME_ALL_LABEL)
                .on_hover_text("Turn nothing, but move the eye so that the map, the lamp and the receptor are all in view (the disks are drawn at a readable size, the spot on the map to scale).")
                .clicked()
            {
                let aspect = rect.width() / rect.height().max(1.0);
                let lines = overlay_lines(&overlay_set_up(&self.scene), &mesh);
                self.camera = self.camera.framing(aspect, &overlay_points(&lines), 0.85);
            }
            ui.checkbox(&mut self.view.show_ray_paths, RAY_PATHS_LABEL)
                .on_hover_text("Draw a sample of the traced rays (the same rays, Fresnel weights and random streams as the trace): a stub of the incoming beam, each reflection on the (exaggerated) surface, and the exit direction. Coloured by the number of bounces: orange single scattering (what facet models describe), magenta 2, red 3 or more (multiple scattering in the valleys), grey rays lost through the side, a hole or the bounce limit.");
            ui.checkbox(&mut self.view.show_hemisphere, HEMISPHERE_LABEL)
                .on_hover_text("The hemisphere of exit directions: a dome over the map whose equal-solid-angle cells are coloured by the energy leaving through them (log scale, 4 decades). A smooth surface gives one bright spot at the specular direction; roughness spreads it into a lobe, mostly in the plane of incidence, and multiple scattering adds a faint background.");
        });
        self.view.z_exaggeration = z;
        rect
    }
}
