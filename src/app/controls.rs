//! The side panel of goniometer controls. Every control explains its physics in its tooltip.

use super::state::{Scene, ANGLE_PRESETS};
use crate::optics::Polarisation;
use crate::study::model_choice::ModelChoice;
use crate::study::MAGNIFICATIONS;
use crate::surface::Levelling;
use crate::trace::EdgeMode;
use eframe::egui;
use egui::Ui;

/// The most rays the app traces per surface (a change must still retrace in seconds).
pub const MAX_APP_RAYS: usize = 2_000_000;

/// Label of the lamp polar-angle slider (the tests find it by this name).
pub const LAMP_POLAR_LABEL: &str = "Lamp polar angle θ";

/// Adds `slider` with its tooltip over the whole widget, its label text included: the label is not
/// selectable text there, so hovering it hovers the slider's row.
pub fn slider_with_tooltip(ui: &mut Ui, slider: egui::Slider<'_>, tooltip: &str) -> egui::Response {
    ui.scope(|ui| {
        ui.style_mut().interaction.selectable_labels = false;
        ui.add(slider)
    })
    .inner
    .on_hover_text(tooltip)
}

fn slider(
    ui: &mut Ui,
    value: &mut f64,
    range: std::ops::RangeInclusive<f64>,
    label: &str,
    suffix: &str,
    tooltip: &str,
) {
    slider_with_tooltip(
        ui,
        egui::Slider::new(value, range).text(label).suffix(suffix),
        tooltip,
    );
}

fn logarithmic(
    ui: &mut Ui,
    value: &mut f64,
    range: std::ops::RangeInclusive<f64>,
    label: &str,
    suffix: &str,
    tooltip: &str,
) {
    slider_with_tooltip(
        ui,
        egui::Slider::new(value, range)
            .logarithmic(true)
            .text(label)
            .suffix(suffix),
        tooltip,
    );
}

/// Draws the controls; edits `scene` in place (the app notices the change and retraces). Returns
/// what a preset button changed, or that a typed ray count was cut, for the app to say.
pub fn controls_ui(ui: &mut Ui, scene: &mut Scene) -> Option<String> {
    let mut preset_said = None;
    ui.heading("Goniometer");
    ui.horizontal_wrapped(|ui| {
        for preset in &ANGLE_PRESETS {
            if ui
                .button(preset.label)
                .on_hover_text(preset.tooltip)
                .clicked()
            {
                preset_said = Some(scene.apply_angle_preset(preset));
            }
        }
    });
    ui.horizontal_wrapped(|ui| {
        ui.label("Objective:").on_hover_text(
            "The reference study's lamp and receptor radii per objective (Vernhes et al. 2008, Section 4B): the lamp spot must \
             stay inside the measured field, so smaller fields need smaller lamps. All at 1000 µm.",
        );
        for (index, objective) in MAGNIFICATIONS.iter().enumerate() {
            let tip = format!(
                "{}: lamp and receptor radius {:.0} µm at 1000 µm (field step {:.2} µm)",
                objective.label,
                objective.lamp_radius_m * 1e6,
                objective.spacing_m * 1e6
            );
            if ui
                .small_button(objective.label)
                .on_hover_text(tip)
                .clicked()
            {
                preset_said = Some(scene.apply_magnification_preset(index));
            }
        }
    });
    ui.separator();
    ui.label(egui::RichText::new("Lamp").strong());
    slider(
        ui,
        &mut scene.lamp_theta_deg,
        0.0..=89.9,
        LAMP_POLAR_LABEL,
        "°",
        "Angle of incidence from the surface normal. Gloss is measured at the specular angle: \
         the receptor sits at θ on the other side (mirror law). Paper gloss uses 75° (TAPPI T480); \
         the Rayleigh criterion (Eq. 3, g = (4π σ cos θ / λ)²) says grazing light sees a smoother \
         surface, which is why matte papers are compared at 75° or 85°.",
    );
    scene.lamp_phi_deg = super::view3d::wrap_azimuth(scene.lamp_phi_deg);
    slider(
        ui,
        &mut scene.lamp_phi_deg,
        -180.0..=180.0,
        "Lamp azimuth φ",
        "°",
        "Direction of the plane of incidence across the sheet, from +x (the map's columns). \
         Paper is anisotropic (fibres align with the machine direction), so gloss can change \
         with φ at the same θ.",
    );
    logarithmic(
        ui,
        &mut scene.lamp_radius_um,
        1.0..=500.0,
        "Lamp radius",
        " µm",
        "Radius of the virtual lamp disk (Eqs. 7-10: equally spaced points on a disk facing the \
         map). Its spot on the map is an ellipse of semi-axes r and r / cos θ; it must fit in the \
         map or rays miss it (counted as lost through the side).",
    );
    logarithmic(
        ui,
        &mut scene.lamp_distance_um,
        50.0..=10_000.0,
        "Lamp distance",
        " µm",
        "Distance of the lamp disk from the map centre along the lamp direction. The lamp is \
         collimated, so the distance only moves where rays start.",
    );
    slider(
        ui,
        &mut scene.lamp_spread_deg,
        0.0..=10.0,
        "Source spread",
        "°",
        "Half-angle of the cone each lamp point emits into (0: perfectly collimated, as in the \
         reference study). A real goniometer's source aperture blurs the specular peak by about this much.",
    );
    ui.separator();
    ui.label(egui::RichText::new("Receptor").strong());
    slider(
        ui,
        &mut scene.aperture_deg,
        0.05..=20.0,
        "Receptor aperture",
        "°",
        "Half-angle of the angular receptor's acceptance cone around each viewing direction V(t). \
         The indicatrix I(t) is the fraction of the incident light leaving inside that cone, and \
         gloss is I(θ): the reference study's 'fraction of the light scattered into Θ ± Δθ'. A wider cone \
         collects more of a rough surface's blurred lobe.",
    );
    ui.checkbox(&mut scene.disk_receptor, "Disk receptor (reference study)")
        .on_hover_text(
            "Also measure with the reference study's virtual receptor: a disk of radius r_R at distance d_R \
             facing the map along V(t). Unlike the angular cone it depends on where each ray \
             leaves the map (near-field geometry).",
        );
    ui.add_enabled_ui(scene.disk_receptor, |ui| {
        logarithmic(
            ui,
            &mut scene.receptor_radius_um,
            1.0..=500.0,
            "Receptor radius",
            " µm",
            "Radius of the disk receptor. The reference study uses the lamp's radius (250/120/60/25/12 µm \
             for x5..x100).",
        );
        logarithmic(
            ui,
            &mut scene.receptor_distance_um,
            50.0..=10_000.0,
            "Receptor distance",
            " µm",
            "Distance of the disk receptor from the map centre. Its angular size is about \
             radius / distance: 25 µm at 1000 µm subtends 1.4°.",
        );
        if scene.receptor_distance_um <= scene.receptor_radius_um {
            scene.receptor_distance_um = scene.receptor_radius_um * 1.01;
        }
    });
    ui.separator();
    ui.label(egui::RichText::new("Material").strong());
    slider(
        ui,
        &mut scene.index_n,
        1.0..=3.0,
        "Refractive index n",
        "",
        "Real part of the surface's refractive index. Fresnel's equations (Eq. 1) give the \
         reflected fraction at each facet: for n = 1.5 about 4 % at normal incidence and 13 % at \
         75° (unpolarised). Coatings and fibres are about 1.5-1.6.",
    );
    slider(
        ui,
        &mut scene.index_k,
        0.0..=5.0,
        "Extinction k",
        "",
        "Imaginary part of the index (absorption). 0 for a dielectric like paper; metals have \
         k of several units and reflect far more.",
    );
    choice(
        ui,
        "Polarisation",
        &mut scene.polarisation,
        &[
            (Polarisation::Unpolarised, "Unpolarised"),
            (Polarisation::S, "S"),
            (Polarisation::P, "P"),
        ],
        "Fresnel reflectance depends on polarisation (Eq. 1 averages s and p for natural \
         light). p light vanishes at Brewster's angle (56° for n = 1.5); s light reflects more \
         at grazing angles.",
    );
    ui.separator();
    ui.label(egui::RichText::new("Tracing").strong());
    let mut rays = scene.rays as f64;
    slider_with_tooltip(
        ui,
        egui::Slider::new(&mut rays, 1000.0..=MAX_APP_RAYS as f64)
            .logarithmic(true)
            .clamping(egui::SliderClamping::Never)
            .text("Rays"),
        "Number of lamp rays (the reference study, Vernhes et al. 2008: 50 000). Monte Carlo noise \
         on gloss falls as 1/√N. The app traces at most 2 000 000 rays per surface (a larger \
         typed value is cut to it, and the app says so, so that a change still retraces in \
         seconds); `gonio trace` takes more.",
    );
    if rays > MAX_APP_RAYS as f64 {
        preset_said = Some(format!(
            "Rays: {} asked, the app traces at most {} per surface (use gonio trace --rays for more)",
            rays.round(),
            MAX_APP_RAYS
        ));
        rays = MAX_APP_RAYS as f64;
    }
    scene.rays = rays.round().clamp(1.0, MAX_APP_RAYS as f64) as usize;
    let mut bounces = scene.max_bounces as f64;
    logarithmic(
        ui,
        &mut bounces,
        1.0..=1000.0,
        "Bounce limit",
        "",
        "The most reflections a ray makes: light escapes after up to this many, and what would \
         reflect once more counts as trapped. 1 gives the single-scattering picture of the facet \
         models; rough papers need several bounces (multiple scattering raises the diffuse \
         background).",
    );
    scene.max_bounces = bounces.round().max(1.0) as u32;
    choice(
        ui,
        "Model",
        &mut scene.model,
        &[
            (ModelChoice::Trace, "Trace only"),
            (ModelChoice::Auto, "Auto"),
            (ModelChoice::Facet, "Facet model"),
            (ModelChoice::Fresnel, "Fresnel"),
        ],
        "Which model answers for the gloss, shown under the readouts beside the trace. Auto picks \
         the cheapest that meets the precision for this map and geometry and says why: Fresnel \
         where the map is optically flat, the facet model where its assumptions hold, else the \
         tracer in batches, with the coherent part of Eq. 3 added where the wave needs it (σ/λ \
         small, as on the bundled JET+ example).",
    );
    if scene.model == ModelChoice::Auto {
        let mut precision = scene.precision * 100.0;
        logarithmic(
            ui,
            &mut precision,
            0.1..=50.0,
            "Precision",
            " %",
            "The relative precision of the gloss Auto must reach (three standard errors of a \
             trace: 99.7 % confidence). Looser precisions trace fewer rays.",
        );
        scene.precision = (precision / 100.0).clamp(0.001, 0.5);
    }
    choice(
        ui,
        "Edges",
        &mut scene.edges,
        &[
            (EdgeMode::Clip, "Clip (reference study)"),
            (EdgeMode::Periodic, "Periodic"),
        ],
        "Clip: the map is all there is; light leaving its sides downwards is lost (the \
         reference study's set-up). Periodic: the map tiles the plane, so a large spot still lands on \
         surface.",
    );
    choice(
        ui,
        "Levelling",
        &mut scene.levelling,
        &[(Levelling::Plane, "Mean plane"), (Levelling::None, "None")],
        "Removes the least-squares mean plane before analysis (the reference study: heights 'calculated \
         according to the mean plan'). A tilt left in the map tilts the specular lobe by \
         twice the tilt angle.",
    );
    slider(
        ui,
        &mut scene.wavelength_nm,
        300.0..=1000.0,
        "Wavelength λ",
        " nm",
        "Wavelength for the analytic models and the validity report (the reference study's goniometer: \
         550 nm). The ray tracer itself is geometric optics: valid when σ and the correlation \
         length are large compared with λ (Tang & Buckius), Beckmann-Davies' Eq. 3 when \
         g = (4π σ cos θ / λ)² is small.",
    );
    preset_said
}

/// A drop-down choice among a few named values, with a tooltip.
fn choice<T: PartialEq + Copy>(
    ui: &mut egui::Ui,
    label: &str,
    value: &mut T,
    options: &[(T, &str)],
    tooltip: &str,
) {
    let selected = options
        .iter()
        .find(|(v, _)| v == value)
        .map(|(_, name)| *name)
        .unwrap_or("?");
    // The label is part of the drop-down's widget, so its tooltip covers the label text too.
    egui::ComboBox::from_label(label)
        .selected_text(selected)
        .show_ui(ui, |ui| {
            for (v, name) in options {
                ui.selectable_value(value, *v, *name);
            }
        })
        .response
        .on_hover_text(tooltip);
}
