//! The surfaces list (colour, show/hide/solo, remove) and the selected surface's roughness
//! parameters and validity report.

use super::gonio_app::{CurveSlot, SlotStatus, SurfaceSlot};
use super::state::Scene;
use crate::optics::{validity_report, ValidityLevel};
use crate::surface::format_length;
use eframe::egui;
use egui::{Color32, RichText, Ui};

/// What the user asked for in the list.
#[derive(Debug, Default)]
pub struct ListActions {
    pub remove_surface: Option<u64>,
    pub remove_curve: Option<u64>,
}

/// The list of surfaces and measured curves.
pub fn surface_list_ui(
    ui: &mut Ui,
    surfaces: &mut [SurfaceSlot],
    curves: &mut [CurveSlot],
    solo: &mut Option<u64>,
    selected: &mut Option<u64>,
) -> ListActions {
    let mut actions = ListActions::default();
    ui.heading("Surfaces");
    for slot in surfaces.iter_mut() {
        ui.horizontal(|ui| {
            ui.color_edit_button_srgb(&mut slot.entry.colour)
                .on_hover_text("This surface's colour in every plot");
            ui.checkbox(&mut slot.entry.visible, "")
                .on_hover_text("Show or hide (hidden surfaces are not traced)");
            let is_solo = *solo == Some(slot.id);
            if ui
                .selectable_label(is_solo, "solo")
                .on_hover_text("Show only this surface")
                .clicked()
            {
                *solo = if is_solo { None } else { Some(slot.id) };
            }
            let label = match &slot.status {
                SlotStatus::Loading => format!("{} (loading…)", slot.label()),
                SlotStatus::Failed(_) => format!("{} (failed)", slot.label()),
                SlotStatus::Ready(_) => slot.label(),
            };
            if ui
                .selectable_label(*selected == Some(slot.id), label)
                .on_hover_text("Select: shown in the 3D view and the surface panel")
                .clicked()
            {
                *selected = Some(slot.id);
            }
            if ui.small_button("remove").on_hover_text("Remove").clicked() {
                actions.remove_surface = Some(slot.id);
            }
        });
    }
    if !curves.is_empty() {
        ui.label(RichText::new("Measured curves").strong());
    }
    for slot in curves.iter_mut() {
        ui.horizontal(|ui| {
            ui.color_edit_button_srgb(&mut slot.entry.colour);
            ui.checkbox(&mut slot.entry.visible, "");
            let label = match (&slot.curve, &slot.error) {
                (Some(curve), _) => format!("{} ({} points)", slot.label(), curve.points.len()),
                (None, Some(_)) => format!("{} (unreadable)", slot.label()),
                (None, None) => format!("{} (loading…)", slot.label()),
            };
            ui.label(label);
            if ui.small_button("remove").on_hover_text("Remove").clicked() {
                actions.remove_curve = Some(slot.id);
            }
        });
    }
    actions
}

fn row(ui: &mut Ui, name: &str, value: String, tooltip: &str) {
    ui.label(name).on_hover_text(tooltip);
    ui.label(value);
    ui.end_row();
}

fn level_colour(level: ValidityLevel) -> Color32 {
    match level {
        ValidityLevel::Valid => Color32::from_rgb(0, 140, 70),
        ValidityLevel::Marginal => Color32::from_rgb(200, 130, 0),
        ValidityLevel::Invalid => Color32::from_rgb(200, 40, 40),
    }
}

/// Roughness and validity of the selected surface.
pub fn surface_details_ui(ui: &mut Ui, slot: &SurfaceSlot, scene: &Scene) {
    ui.separator();
    ui.label(RichText::new(slot.label()).strong());
    let surface = match &slot.status {
        SlotStatus::Loading => {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label("loading…");
            });
            return;
        }
        SlotStatus::Failed(error) => {
            ui.colored_label(Color32::RED, error);
            return;
        }
        SlotStatus::Ready(surface) => surface,
    };
    if surface.synthetic {
        ui.colored_label(
            Color32::from_rgb(200, 130, 0),
            "synthetic: a model of the grade, not a measurement",
        );
    }
    ui.label(&surface.description);
    let report = match &surface.roughness {
        Ok(report) => report,
        Err(error) => {
            ui.colored_label(Color32::RED, format!("no roughness parameters: {error}"));
            return;
        }
    };
    let r = &report.parameters;
    let bound = |flag: bool| if flag { " (≥, map too small)" } else { "" };
    egui::CollapsingHeader::new("Roughness (ISO 25178)")
        .default_open(true)
        .show(ui, |ui| {
            egui::Grid::new("roughness").striped(true).show(ui, |ui| {
                row(ui, "Sq", format_length(r.sq_m), "Root-mean-square height (Eq. 4): σ of the Rayleigh criterion (Eq. 3).");
                row(ui, "Sa", format_length(r.sa_m), "Arithmetic mean height.");
                row(ui, "Ssk", format!("{:.3}", r.ssk), "Skewness: negative for a plateau with pits (pores), positive for peaks (fibres).");
                row(ui, "Sku", format!("{:.3}", r.sku), "Kurtosis: 3 for Gaussian heights.");
                row(ui, "Sz", format_length(r.sz_m), "Maximum height Sp + Sv.");
                row(ui, "Sdq", format!("{:.4}", r.sdq), "Root-mean-square slope: the facet models' α. Gloss falls as the facets' slopes spread the specular lobe.");
                row(ui, "Sdr", format!("{:.3} %", r.sdr_percent), "Developed interfacial area ratio.");
                row(ui, "Lc x", format!("{}{}", format_length(r.lc_x_m), bound(report.bounded.lc_x)), "Correlation length along x: 1/e decay of the ACF (Eqs. 5-6).");
                row(ui, "Lc y", format!("{}{}", format_length(r.lc_y_m), bound(report.bounded.lc_y)), "Correlation length along y.");
                row(ui, "Sal", format!("{}{}", format_length(r.sal_m), bound(report.bounded.sal)), "Fastest decay length of the areal ACF to 0.2.");
                row(ui, "Str", format!("{:.3}", r.str_ratio), "Texture aspect ratio: 1 isotropic, small for oriented fibres.");
            });
        });
    let correlation = 0.5 * (r.lc_x_m + r.lc_y_m);
    let validity = validity_report(
        r.sq_m,
        correlation,
        r.sdq,
        scene.wavelength_nm * 1e-9,
        scene.lamp_theta_deg.to_radians(),
    );
    egui::CollapsingHeader::new("Validity of the models")
        .default_open(true)
        .show(ui, |ui| {
            ui.label(format!(
                "σ/λ = {:.2}, τ/λ = {:.2}, Rayleigh g = {:.3} (coherent fraction e^-g = {:.3}, Eq. 3)",
                validity.sigma_over_lambda,
                validity.tau_over_lambda,
                validity.rayleigh_exponent,
                validity.coherent_specular_fraction
            ));
            for (name, verdict) in [
                ("Ray tracer (geometric optics)", &validity.geometric_optics_tracer),
                ("Beckmann-Davies (Eq. 3)", &validity.beckmann_davies),
                ("Facet model (single bounce)", &validity.facet_single_bounce),
            ] {
                ui.horizontal_wrapped(|ui| {
                    ui.colored_label(level_colour(verdict.level), format!("{:?}", verdict.level));
                    ui.label(RichText::new(name).strong());
                });
                ui.label(RichText::new(&verdict.reason).small());
            }
            for problem in &validity.input_problems {
                ui.colored_label(Color32::RED, problem);
            }
        });
}
