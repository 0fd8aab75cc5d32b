//! The surfaces list (colour, show/hide/solo, remove, load progress) and the selected surface's
//! roughness parameters, ACF and PSD plots and validity report.

use super::gonio_app::{CurveSlot, SlotStatus, SurfaceSlot};
use super::loader::LoadProgress;
use super::spectra::{AcfCurve, SurfaceSpectra};
use super::state::{Scene, SurfaceEntry, SurfaceSource};
use crate::optics::{validity_report, ValidityLevel};
use crate::roughness::CORRELATION_THRESHOLD;
use crate::surface::format_length;
use eframe::egui;
use egui::{Color32, RichText, Ui};
use egui_plot::{HLine, Legend, Line, LineStyle, Plot, PlotPoints, VLine};

/// Heading of the ACF plot (the tests find it by this name).
pub const ACF_HEADING: &str = "Autocorrelation (ACF)";
/// Heading of the PSD plot.
pub const PSD_HEADING: &str = "Power spectral density (PSD)";

/// A load's progress bar: the file, the stage and the fraction of the stages done.
pub fn load_progress_ui(ui: &mut Ui, progress: Option<&LoadProgress>) {
    match progress {
        Some(progress) => {
            ui.add(
                egui::ProgressBar::new(progress.fraction())
                    .text(progress.text())
                    .desired_width(ui.available_width().clamp(120.0, 320.0))
                    .animate(true),
            )
            .on_hover_text("Loading runs on a background thread: read, level (mean plane), roughness with ACF and PSD, the tracer's heightfield, then the 3D mesh.");
        }
        None => {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label("queued…");
            });
        }
    }
}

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
                SlotStatus::Loading => format!("{} (loading)", slot.label()),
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
        if matches!(slot.status, SlotStatus::Loading) {
            load_progress_ui(ui, slot.load_progress.as_ref());
        }
    }
    let labels: Vec<String> = surfaces.iter().map(|s| s.label()).collect();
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
            if slot.choices.len() > 1 {
                let shown = slot.curve.as_ref().map(|c| c.name.clone()).unwrap_or_default();
                let mut picked = None;
                egui::ComboBox::from_id_salt(("measured-column", slot.id))
                    .selected_text(shown.clone())
                    .width(90.0)
                    .show_ui(ui, |ui| {
                        for name in slot.choices.iter().map(|c| c.name.clone()) {
                            if ui.selectable_label(name == shown, &name).clicked() {
                                picked = Some(name);
                            }
                        }
                    })
                    .response
                    .on_hover_text(CURVE_COLUMN_TOOLTIP);
                if let Some(name) = picked {
                    slot.choose(&name);
                }
            }
            let chosen = slot
                .entry
                .surface
                .and_then(|s| labels.get(s))
                .cloned()
                .unwrap_or_else(|| "—".into());
            egui::ComboBox::from_id_salt(("measured-on", slot.id))
                .selected_text(chosen)
                .width(110.0)
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut slot.entry.surface, None, "—");
                    for (index, label) in labels.iter().enumerate() {
                        ui.selectable_value(&mut slot.entry.surface, Some(index), label);
                    }
                })
                .response
                .on_hover_text("Measured on: the surface (grade) this curve was measured on. The \"to reference\" normalisation divides every measured curve by the peak of the reference surface's measured curve, as the paper's Table 2 does with the goniometer's maxima.");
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

/// Tooltip of a measured curve's column choice (shown for files with several curves).
pub const CURVE_COLUMN_TOOLTIP: &str =
    "Which curve of the file: one per value column, named by the header.";

/// Label of the grade field (tests find it by it).
pub const GRADE_LABEL: &str = "grade";

/// The selected surface's grade: the name its repeat maps share, which the gloss dispersion
/// groups by.
pub fn grade_ui(ui: &mut Ui, entry: &mut SurfaceEntry) {
    let tooltip = "The grade (kind of paper) this map is of. The gloss dispersion (the reference \
                   study's Table 3) is taken over repeat maps of one grade and objective. Empty: \
                   the synthetic grade, or the file name without its map number.";
    ui.horizontal(|ui| {
        ui.label(GRADE_LABEL).on_hover_text(tooltip);
        let mut name = entry.grade.clone().unwrap_or_default();
        let hint = entry.source.default_grade();
        if ui
            .add(
                egui::TextEdit::singleline(&mut name)
                    .hint_text(hint)
                    .desired_width(140.0),
            )
            .on_hover_text(tooltip)
            .changed()
        {
            entry.grade = Some(name).filter(|n| !n.trim().is_empty());
        }
    });
}

/// The selected surface's grade, roughness and validity.
pub fn surface_details_ui(ui: &mut Ui, slot: &mut SurfaceSlot, scene: &Scene) {
    ui.separator();
    ui.label(RichText::new(slot.label()).strong());
    grade_ui(ui, &mut slot.entry);
    let surface = match &slot.status {
        SlotStatus::Loading => {
            load_progress_ui(ui, slot.load_progress.as_ref());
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
    let current = match &slot.entry.source {
        SurfaceSource::FileChannel { channel, .. } => Some(*channel),
        _ => surface
            .channels
            .iter()
            .find(|c| surface.channel.as_deref() == Some(c.name.as_str()))
            .map(|c| c.index),
    };
    if let Some(choice) = channel_picker_ui(ui, slot.id, &surface.channels, current) {
        if let Some(path) = slot.entry.source.path().map(|p| p.to_path_buf()) {
            slot.entry.source = SurfaceSource::FileChannel {
                path,
                channel: choice,
            };
            slot.reload = true;
        }
        return;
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
    match &surface.spectra {
        Ok(spectra) => spectra_ui(ui, spectra),
        Err(error) => {
            ui.colored_label(Color32::RED, format!("no ACF/PSD: {error}"));
        }
    }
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

const X_COLOUR: Color32 = Color32::from_rgb(86, 180, 233);
const Y_COLOUR: Color32 = Color32::from_rgb(230, 159, 0);

fn acf_lines(
    plot: &mut egui_plot::PlotUi<'_>,
    direction: &str,
    acf: &Result<AcfCurve, String>,
    colour: Color32,
) {
    let Ok(acf) = acf else { return };
    plot.line(
        Line::new(
            format!("ACF {direction}"),
            PlotPoints::new(acf.points.clone()),
        )
        .color(colour)
        .width(1.5),
    );
    if let Some(length) = acf.correlation_length_um {
        plot.vline(
            VLine::new("", length)
                .color(colour.gamma_multiply(0.8))
                .style(LineStyle::dashed_dense()),
        );
    }
}

/// Grid steps on a log10 axis: every decade, or every other one when many are shown.
fn decade_steps(input: egui_plot::GridInput) -> [f64; 3] {
    if input.bounds.1 - input.bounds.0 > 5.0 {
        [1.0, 2.0, 10.0]
    } else {
        [0.5, 1.0, 10.0]
    }
}

/// Integer powers of ten on a log10 axis ("1e-2"), nothing between.
fn decade_label(mark: egui_plot::GridMark) -> String {
    if (mark.value - mark.value.round()).abs() < 1e-6 {
        format!("1e{}", mark.value.round() as i64)
    } else {
        String::new()
    }
}

/// The ACF (with the 1/e line and L_c marked) and the log-log PSD of the selected surface.
fn spectra_ui(ui: &mut Ui, spectra: &SurfaceSpectra) {
    egui::CollapsingHeader::new(ACF_HEADING)
        .default_open(true)
        .show(ui, |ui| {
            ui.label(RichText::new("Profile ACF along x and y (Eq. 6); L_c where it falls to 1/e (dashed).").small())
                .on_hover_text("How far apart two points must be before their heights are unrelated. With Sq it sets the slopes (≈ √2 Sq / L_c for a Gaussian ACF) that spread the specular lobe; τ/λ > 1 is one condition for geometric optics (Tang).");
            Plot::new("acf")
                .height(150.0)
                .legend(Legend::default())
                .x_axis_label("lag (µm)")
                .include_y(0.0)
                .include_y(1.0)
                .allow_scroll(false)
                .show(ui, |plot| {
                    plot.hline(
                        HLine::new("1/e", CORRELATION_THRESHOLD)
                            .color(Color32::GRAY)
                            .style(LineStyle::dotted_loose()),
                    );
                    acf_lines(plot, "x", &spectra.acf_x, X_COLOUR);
                    acf_lines(plot, "y", &spectra.acf_y, Y_COLOUR);
                });
            for (name, acf) in [("x", &spectra.acf_x), ("y", &spectra.acf_y)] {
                if let Err(error) = acf {
                    ui.label(RichText::new(format!("no ACF along {name}: {error}")).small());
                }
            }
        });
    egui::CollapsingHeader::new(PSD_HEADING)
        .default_open(true)
        .show(ui, |ui| {
            ui.label(RichText::new("Radially averaged PSD, log-log.").small())
                .on_hover_text("How the height variance Sq² is shared among spatial frequencies (its integral over the frequency plane is Sq²). Gloss is governed by the wavelengths between about the light's wavelength and the lamp spot; a fractal (power-law) surface shows a straight line whose slope gives the Hurst exponent.");
            Plot::new("psd")
                .height(150.0)
                .x_axis_label("frequency (1/µm)")
                .y_axis_label("PSD (µm⁴)")
                .x_grid_spacer(egui_plot::uniform_grid_spacer(decade_steps))
                .y_grid_spacer(egui_plot::uniform_grid_spacer(decade_steps))
                .x_axis_formatter(|mark, _| decade_label(mark))
                .y_axis_formatter(|mark, _| decade_label(mark))
                .y_axis_min_width(42.0)
                .allow_scroll(false)
                .show(ui, |plot| {
                    plot.line(
                        Line::new("PSD", PlotPoints::new(spectra.psd_log.clone()))
                            .color(X_COLOUR)
                            .width(1.5),
                    );
                });
        });
}

/// The channel picker of a multi-channel file: a combo box of its channels (those without heights
/// greyed out). Returns the index picked, if the user picked another channel.
fn channel_picker_ui(
    ui: &mut Ui,
    id: u64,
    channels: &[crate::formats::ChannelInfo],
    current: Option<usize>,
) -> Option<usize> {
    if channels.len() < 2 {
        return None;
    }
    let mut picked = None;
    ui.horizontal(|ui| {
        ui.label("Channel").on_hover_text(
            "The file holds several channels; only those holding heights can be traced.",
        );
        egui::ComboBox::from_id_salt(("channel", id))
            .selected_text(
                current
                    .and_then(|k| channels.iter().find(|c| c.index == k))
                    .map_or("default".to_string(), |c| {
                        format!("{}: {}", c.index, c.name)
                    }),
            )
            .show_ui(ui, |ui| {
                for channel in channels {
                    let label = match &channel.unit {
                        Some(unit) if !unit.is_empty() => {
                            format!("{}: {} ({unit})", channel.index, channel.name)
                        }
                        _ => format!("{}: {}", channel.index, channel.name),
                    };
                    let selected = current == Some(channel.index);
                    let response = ui.add_enabled(
                        channel.topography,
                        egui::Button::selectable(selected, label),
                    );
                    if response.clicked() && !selected {
                        picked = Some(channel.index);
                    }
                }
            });
    });
    picked
}
