//! The indicatrix plot (egui_plot) with the gloss readouts, energy accounting and trace progress.

use super::gonio_app::{CurveSlot, SurfaceSlot};
use super::normalise::PeakInputs;
use super::state::{Normalisation, Scene, ViewSettings};
use crate::optics::gloss_units_at;
use crate::study::model_choice::ModelChoice;
use crate::trace::warnings::trace_warnings;
use crate::trace::TraceResult;
use eframe::egui;
use egui::{Color32, Ui};
use egui_plot::{Legend, Line, LineStyle, Plot, PlotPoints, Points, VLine};

/// Floor of the log scale (fractions of the incident energy).
const LOG_FLOOR: f64 = 1e-7;

fn colour(rgb: [u8; 3]) -> Color32 {
    Color32::from_rgb(rgb[0], rgb[1], rgb[2])
}

fn transform(points: impl Iterator<Item = [f64; 2]>, scale: f64, log: bool) -> Vec<[f64; 2]> {
    points
        .map(|[x, y]| {
            let v = y * scale;
            [x, if log { v.max(LOG_FLOOR).log10() } else { v }]
        })
        .collect()
}

/// The data of the plot, exposed for tests: per visible surface, the (angle, I) points drawn.
pub fn plotted_indicatrices(
    surfaces: &[SurfaceSlot],
    shown: impl Fn(&SurfaceSlot) -> bool,
) -> Vec<Vec<[f64; 2]>> {
    surfaces
        .iter()
        .filter(|s| shown(s))
        .filter_map(|s| s.result.as_ref().map(|r| r.indicatrix_points()))
        .collect()
}

/// What the plot panel asks the app to do.
#[derive(Debug, Default, Clone)]
pub struct PlotsOutput {
    /// Screen rectangle of the indicatrix plot (points), for the PNG export.
    pub plot_rect: Option<egui::Rect>,
    /// The user picked this surface (index in the scene) as the reference.
    pub set_reference: Option<usize>,
    /// The user asked to export the plot as PNG.
    pub export_png: bool,
    /// The y-axis label drawn and its length on screen (points): the longest wording that fits
    /// along the plot's height, so it never runs into the toolbar above.
    pub y_label: (String, f32),
}

/// Room the plot's x axis (tick labels and its label) takes below the frame, points.
const PLOT_X_AXIS_HEIGHT: f32 = 44.0;

/// Heading of the table of where the lamp's energy went.
pub const ENERGY_HEADING: &str = "energy accounting";
/// Label of the polar toggle (the tests find it by this name).
pub const POLAR_LABEL: &str = "Polar";
/// Label of the "to a reference surface" normalisation (the tests click it).
pub const REFERENCE_LABEL: &str = "To reference";
/// Label of the PNG export button.
pub const EXPORT_PNG_LABEL: &str = "Export plot as PNG…";

/// A point of a polar goniophotometric diagram: radius `r` drawn at the signed angle `t_deg` from
/// the normal (+y), the specular side (t > 0) to the right.
pub fn polar_point(t_deg: f64, r: f64) -> [f64; 2] {
    let t = t_deg.to_radians();
    [r * t.sin(), r * t.cos()]
}

/// Radius of the polar diagram for a value: the value itself (linear) or its decades above the log
/// floor (log), never negative.
pub fn polar_radius(value: f64, log: bool) -> f64 {
    if log {
        (value.max(LOG_FLOOR).log10() - LOG_FLOOR.log10()).max(0.0)
    } else {
        value.max(0.0)
    }
}

/// Maps (t, I) pairs to what is drawn: cartesian (t, I or log10 I) or polar.
fn shape(
    points: impl Iterator<Item = [f64; 2]>,
    scale: f64,
    log: bool,
    polar: bool,
) -> Vec<[f64; 2]> {
    if polar {
        points
            .map(|[t, v]| polar_point(t, polar_radius(v * scale, log)))
            .collect()
    } else {
        transform(points, scale, log)
    }
}

fn toolbar_ui(ui: &mut Ui, view: &mut ViewSettings, peaks: &PeakInputs, output: &mut PlotsOutput) {
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(&mut view.log_scale, "Log scale")
            .on_hover_text("log10 of I(t): shows the diffuse background and multiple scattering far from the specular peak.");
        ui.checkbox(&mut view.show_single_scatter, "Single scatter")
            .on_hover_text("Dashed: the part of I(t) carried by rays that left after one reflection. The gap to the solid curve is multiple scattering, which facet models neglect.");
        ui.checkbox(&mut view.show_facet_model, "Facet model")
            .on_hover_text("Dotted: the single-bounce facet model (Beckmann slopes with α = Sdq, Smith shadowing, Fresnel Eq. 1) integrated over the same receptor cone.");
        ui.separator();
        ui.selectable_value(&mut view.polar, false, "Cartesian")
            .on_hover_text("I(t) against the viewing angle t: the peak's height and width read directly.");
        ui.selectable_value(&mut view.polar, true, POLAR_LABEL)
            .on_hover_text("The goniophotometric polar diagram: I(t) drawn as the radius at angle t from the surface normal (vertical), above the surface (horizontal line). The specular lobe points along the mirror direction θ; a rough surface fattens it towards a Lambertian circle. With log scale the radius counts decades above 1e-7.");
        ui.separator();
        ui.label("Normalise:");
        ui.selectable_value(&mut view.normalisation, Normalisation::Raw, "Raw")
            .on_hover_text("Simulated curves as fractions of the incident energy (what the virtual receptor collects); measured curves, whose unit is the instrument's, scaled to the peak of their surface's simulated curve.");
        ui.selectable_value(&mut view.normalisation, Normalisation::OwnMax, "Own max")
            .on_hover_text("Every curve divided by its own maximum: compares the shapes (lobe widths), not the gloss levels.");
        ui.selectable_value(&mut view.normalisation, Normalisation::Reference, REFERENCE_LABEL)
            .on_hover_text("As the paper's Table 2 (normalised to JET+): every simulated curve divided by the reference surface's simulated peak, every measured curve by the peak of the reference's measured curve. The reference reads 1.00; the others read their gloss relative to it, which removes the instrument's unit and the lamp's absolute power.");
        if view.normalisation == Normalisation::Reference {
            let reference = peaks.reference();
            let selected = reference
                .and_then(|r| peaks.surfaces.get(r))
                .map(|s| s.label.clone())
                .unwrap_or_else(|| "(none)".into());
            egui::ComboBox::from_id_salt("reference-surface")
                .selected_text(selected)
                .show_ui(ui, |ui| {
                    for (index, surface) in peaks.surfaces.iter().enumerate() {
                        if ui
                            .selectable_label(reference == Some(index), &surface.label)
                            .clicked()
                        {
                            output.set_reference = Some(index);
                        }
                    }
                })
                .response
                .on_hover_text("The reference grade every peak is divided by (the paper: JET+, the glossiest).");
        }
        ui.separator();
        if ui
            .button(EXPORT_PNG_LABEL)
            .on_hover_text("Save the indicatrix plot as it is drawn (a crop of the window) to a PNG file.")
            .clicked()
        {
            output.export_png = true;
        }
    });
}

/// Draws the plot, the peak table and the readouts.
pub fn plots_ui(
    ui: &mut Ui,
    scene: &Scene,
    view: &mut ViewSettings,
    surfaces: &[SurfaceSlot],
    curves: &[CurveSlot],
    shown: &dyn Fn(&SurfaceSlot) -> bool,
) -> PlotsOutput {
    let mut output = PlotsOutput::default();
    let peaks = PeakInputs::from_slots(surfaces, curves, shown);
    toolbar_ui(ui, view, &peaks, &mut output);
    let log = view.log_scale;
    let polar = view.polar;
    let mode = view.normalisation;
    let visible: Vec<&SurfaceSlot> = surfaces.iter().filter(|s| shown(s)).collect();
    let theta = scene.lamp_theta_deg;
    let available = ui.available_height();
    let table_height = if mode == Normalisation::Reference {
        24.0 + 20.0 * visible.len().min(6) as f32
    } else {
        0.0
    };
    // Room for the readouts: the gloss and energy rows, and the chosen model's answer.
    let readouts_height = if scene.model == crate::study::model_choice::ModelChoice::Trace {
        150.0
    } else {
        230.0
    };
    let plot_height = (available - readouts_height - table_height).max(160.0);
    let quantity = match mode {
        Normalisation::Raw => "I(t)",
        Normalisation::OwnMax => "I(t) / its max",
        Normalisation::Reference => "I(t) / reference peak",
    };
    let y_label = match (polar, log, mode) {
        (false, false, Normalisation::Raw) => "I(t), fraction of the incident energy".to_string(),
        (false, false, _) => quantity.to_string(),
        (false, true, _) => format!("log10 {quantity}"),
        (true, true, _) => format!("{quantity}: decades above 1e-7, along the normal"),
        (true, false, _) => format!("{quantity} along the normal"),
    };
    // Shorter wordings for a short plot: the first that fits along the axis, else the shortest.
    let shorter = if log {
        [format!("log10 {quantity}"), "log10 I".to_string()]
    } else {
        [quantity.to_string(), "I(t)".to_string()]
    };
    let axis_length = plot_height - PLOT_X_AXIS_HEIGHT;
    let font = egui::TextStyle::Body.resolve(ui.style());
    let measured: Vec<(String, f32)> = std::iter::once(y_label)
        .chain(shorter)
        .map(|text| {
            let length = ui
                .painter()
                .layout_no_wrap(text.clone(), font.clone(), Color32::WHITE)
                .size()
                .x;
            (text, length)
        })
        .collect();
    let fitting = measured
        .iter()
        .find(|(_, length)| *length <= axis_length)
        .or(measured.last())
        .cloned()
        .unwrap_or_default();
    output.y_label = fitting.clone();
    let y_label = fitting.0;
    let x_label = if polar {
        "I(t) across: specular side to the right"
    } else {
        "viewing angle t (deg), specular side > 0"
    };
    let mut plot = Plot::new(if polar {
        "indicatrix-polar"
    } else {
        "indicatrix"
    })
    .height(plot_height)
    .legend(Legend::default().position(egui_plot::Corner::LeftTop))
    .x_axis_label(x_label)
    .y_axis_label(y_label);
    if polar {
        plot = plot.data_aspect(1.0).include_y(0.0);
    } else {
        plot = plot
            .include_x(-90.0)
            .include_x(90.0)
            .x_grid_spacer(egui_plot::uniform_grid_spacer(|_| [5.0, 15.0, 45.0]));
    }
    let mut largest_radius: f64 = 0.0;
    let response = plot.show(ui, |plot| {
        for (index, slot) in surfaces.iter().enumerate() {
            if !shown(slot) {
                continue;
            }
            let Some(result) = &slot.result else { continue };
            let scale = peaks.surface_scale(mode, index);
            let c = colour(slot.entry.colour);
            let name = slot.label();
            let main = shape(result.indicatrix_points().into_iter(), scale, log, polar);
            largest_radius = main
                .iter()
                .map(|p| p[0].hypot(p[1]))
                .fold(largest_radius, f64::max);
            plot.line(
                Line::new(name.clone(), PlotPoints::new(main))
                    .color(c)
                    .width(2.0),
            );
            if view.show_single_scatter {
                plot.line(
                    // One legend entry per surface: its curves share the name (a click on the
                    // entry hides them together) and differ by line style (the key below).
                    Line::new(
                        name.clone(),
                        PlotPoints::new(shape(
                            result.single_scatter_points().into_iter(),
                            scale,
                            log,
                            polar,
                        )),
                    )
                    .color(c)
                    .style(LineStyle::dashed_dense()),
                );
            }
            if view.show_facet_model {
                if let Some(model) = &slot.model {
                    let points = result
                        .view_angles_deg
                        .iter()
                        .zip(model)
                        .map(|(&t, &v)| [t, v]);
                    plot.line(
                        Line::new(
                            name.clone(),
                            PlotPoints::new(shape(points, scale, log, polar)),
                        )
                        .color(c)
                        .style(LineStyle::dotted_dense()),
                    );
                }
            }
        }
        for (index, curve_slot) in curves.iter().enumerate() {
            if !curve_slot.entry.visible {
                continue;
            }
            let Some(curve) = &curve_slot.curve else {
                continue;
            };
            let Some(scale) = peaks.curve_scale(mode, index) else {
                continue;
            };
            let points = shape(curve.points.iter().copied(), scale, log, polar);
            let c = colour(curve_slot.entry.colour);
            let name = format!("{} (measured)", curve_slot.label());
            plot.line(
                Line::new(name.clone(), PlotPoints::new(points.clone()))
                    .color(c)
                    .width(1.5),
            );
            plot.points(
                Points::new(name, PlotPoints::new(points))
                    .color(c)
                    .radius(2.5),
            );
        }
        if polar {
            let r = if largest_radius > 0.0 {
                largest_radius * 1.05
            } else {
                1.0
            };
            plot.line(
                Line::new("", PlotPoints::new(vec![[-r, 0.0], [r, 0.0]]))
                    .color(Color32::from_gray(150))
                    .width(2.0),
            );
            plot.line(
                Line::new("", PlotPoints::new(vec![[0.0, 0.0], [0.0, r]]))
                    .color(Color32::from_gray(110))
                    .style(LineStyle::dotted_loose()),
            );
            plot.line(
                Line::new(
                    "specular θ",
                    PlotPoints::new(vec![[0.0, 0.0], polar_point(theta, r)]),
                )
                .color(Color32::GRAY)
                .style(LineStyle::dashed_loose()),
            );
            plot.line(
                Line::new(
                    "lamp",
                    PlotPoints::new(vec![[0.0, 0.0], polar_point(-theta, r)]),
                )
                .color(Color32::from_rgb(230, 190, 40))
                .style(LineStyle::dashed_loose()),
            );
            // Rings of constant I at quarters of the largest radius.
            for k in 1..=4 {
                let ring = r * k as f64 / 4.0;
                let points: Vec<[f64; 2]> = (0..=90)
                    .map(|a| polar_point(-90.0 + 2.0 * a as f64, ring))
                    .collect();
                plot.line(
                    Line::new("", PlotPoints::new(points))
                        .color(Color32::from_gray(70))
                        .width(0.5),
                );
            }
        } else {
            plot.vline(
                VLine::new("specular θ", theta)
                    .color(Color32::GRAY)
                    .style(LineStyle::dashed_loose()),
            );
        }
    });
    output.plot_rect = Some(response.response.rect);
    if view.show_single_scatter || view.show_facet_model {
        ui.label(egui::RichText::new(CURVE_STYLE_KEY).small().weak());
    }
    // Below the plot, what does not fit a short window scrolls (the model's rows, many surfaces).
    egui::ScrollArea::vertical()
        .id_salt("readouts")
        .max_height(ui.available_height())
        .show(ui, |ui| {
            if mode == Normalisation::Reference {
                peak_table_ui(ui, &peaks, surfaces);
            }
            readouts_ui(ui, scene, &visible, view.show_timings);
        });
    output
}

/// The paper's Table 2 for the shown surfaces.
fn peak_table_ui(ui: &mut Ui, peaks: &PeakInputs, surfaces: &[SurfaceSlot]) {
    let format = |value: Option<f64>| {
        value
            .map(|v| format!("{v:.2}"))
            .unwrap_or_else(|| "–".into())
    };
    egui::Grid::new("peak-table")
        .striped(true)
        .num_columns(3)
        .show(ui, |ui| {
            ui.strong("peak relative to reference")
                .on_hover_text("The paper's Table 2: the maximum of each indicatrix divided by the reference grade's (JET+ in the paper). Simulated and measured columns should rank the grades alike; the paper finds R² ≈ 0.99 at x50 and x100.");
            ui.strong("simulated");
            ui.strong("measured")
                .on_hover_text("Peak of the measured curve associated with the surface (“measured on” in the surfaces panel) over the reference's.");
            ui.end_row();
            for row in peaks.table() {
                let c = surfaces
                    .get(row.surface)
                    .map(|s| colour(s.entry.colour))
                    .unwrap_or(Color32::GRAY);
                let reference = peaks.reference() == Some(row.surface);
                let label = if reference {
                    format!("{} (reference)", row.label)
                } else {
                    row.label.clone()
                };
                ui.colored_label(c, label);
                ui.label(format(row.simulated));
                ui.label(format(row.measured));
                ui.end_row();
            }
        });
    if let Some(note) = peaks.reference_note() {
        ui.label(egui::RichText::new(note).small().weak());
    }
}

/// A ray count in three significant digits ("950", "444 k", "2.00 M"), short enough for the
/// readouts' progress column.
pub fn ray_count(rays: u64) -> String {
    let r = rays as f64;
    let scaled = |value: f64, unit: &str| {
        if value >= 100.0 {
            format!("{value:.0} {unit}")
        } else if value >= 10.0 {
            format!("{value:.1} {unit}")
        } else {
            format!("{value:.2} {unit}")
        }
    };
    if rays < 1_000 {
        rays.to_string()
    } else if r < 999_500.0 {
        scaled(r / 1e3, "k")
    } else {
        scaled(r / 1e6, "M")
    }
}

/// The readouts' progress: a small bar and, beside it (never cut by the bar), the rays so far.
fn progress_ui(ui: &mut Ui, result: &TraceResult, show_timings: bool) {
    let fraction = result.rays as f32 / result.requested_rays.max(1) as f32;
    let speed = if show_timings {
        format!(", {} rays/s", ray_count(result.rays_per_second as u64))
    } else {
        String::new()
    };
    let text = if result.complete {
        format!("{} rays{speed}", ray_count(result.rays))
    } else {
        format!(
            "{} / {} rays{speed}",
            ray_count(result.rays),
            ray_count(result.requested_rays)
        )
    };
    ui.horizontal(|ui| {
        ui.add(egui::ProgressBar::new(fraction).desired_width(48.0))
            .on_hover_text(format!(
                "{} of {} rays traced",
                result.rays, result.requested_rays
            ));
        ui.label(text);
    });
}

fn readouts_ui(ui: &mut Ui, scene: &Scene, visible: &[&SurfaceSlot], show_timings: bool) {
    egui::ScrollArea::both()
        .id_salt("readouts")
        .show(ui, |ui| {
            egui::Grid::new("readouts-grid")
                .striped(true)
                .num_columns(5)
                .show(ui, |ui| {
                    ui.strong("surface");
                    ui.strong("progress");
                    ui.strong("gloss I(θ)")
                        .on_hover_text("The angular gloss, what a gloss meter reads: the fraction of the incident energy leaving inside the receptor's cone (half-angle = the receptor aperture) around the specular direction, wherever on the map it leaves; and in gloss units: 100 x signal / R_Fresnel(θ) of the standard's black glass (Eq. 1).");
                    ui.strong("disk receptor").on_hover_text(
                        "The reference study's virtual receptor: the fraction of the incident \
                         energy hitting a disk of the receptor radius at the receptor distance in \
                         the specular direction. Unlike the angular gloss it depends on where the \
                         light leaves the map (near-field geometry), so it is smaller when the \
                         spot is larger than the disk.",
                    );
                    ui.strong("R · side").on_hover_text(
                        "Reflectance (energy reflected upwards) and the share lost through the \
                         map's sides; the whole accounting is in the table below.",
                    );
                    ui.end_row();
                    for slot in visible {
                        ui.colored_label(colour(slot.entry.colour), slot.label());
                        if let super::gonio_app::SlotStatus::Failed(error) = &slot.status {
                            ui.colored_label(Color32::RED, format!("not loaded: {error}"));
                            ui.end_row();
                            continue;
                        }
                        match (&slot.result, &slot.trace_error) {
                            (_, Some(error)) => {
                                ui.colored_label(Color32::RED, error);
                                ui.end_row();
                                continue;
                            }
                            (None, None) => {
                                ui.spinner();
                                ui.end_row();
                                continue;
                            }
                            (Some(result), None) => {
                                progress_ui(ui, result, show_timings);
                                let (gu, standard) = gloss_units_at(result.gloss, scene.lamp_theta_deg);
                                ui.label(format!(
                                    "{:.4} ± {:.4}  ({gu:.1} GU)",
                                    result.gloss, result.gloss_standard_error
                                ))
                                .on_hover_text(format!(
                                    "± the Monte-Carlo standard error of the gloss (more rays \
                                     shrink it as 1/√N); GU relative to {standard}"
                                ));
                                match result.receptor {
                                    Some(signal) => {
                                        let (gu, _) = gloss_units_at(signal, scene.lamp_theta_deg);
                                        ui.label(format!("{signal:.4}  ({gu:.1} GU)"))
                                    }
                                    None => ui.label("off"),
                                };
                                ui.label(format!(
                                    "{:.4} · {:.4}",
                                    result.reflectance, result.lost_side
                                ))
                                .on_hover_text(bounce_text(result));
                            }
                        }
                        ui.end_row();
                    }
                });
            warnings_ui(ui, scene, visible);
            super::dispersion::dispersion_ui(ui, visible);
            model_ui(ui, scene, visible);
            energy_ui(ui, visible);
        });
}

/// The traces' warnings under the readouts table (which they never push away): each text once,
/// after the surfaces it is about, so several surfaces with the same problem read one line.
fn warnings_ui(ui: &mut Ui, scene: &Scene, visible: &[&SurfaceSlot]) {
    for (text, slots) in grouped_warnings(scene, visible) {
        ui.horizontal_wrapped(|ui| {
            for (k, slot) in slots.iter().enumerate() {
                let separator = if k + 1 < slots.len() { "," } else { ":" };
                ui.colored_label(
                    colour(slot.entry.colour),
                    format!("{}{separator}", slot.label()),
                );
            }
            ui.colored_label(Color32::from_rgb(230, 160, 60), text);
        });
    }
}

/// Each warning text of the `visible` surfaces' traces once, in the order first met, with the
/// surfaces whose trace gave it.
fn grouped_warnings<'a>(
    scene: &Scene,
    visible: &[&'a SurfaceSlot],
) -> Vec<(String, Vec<&'a SurfaceSlot>)> {
    let mut groups: Vec<(String, Vec<&'a SurfaceSlot>)> = Vec::new();
    for &slot in visible {
        let (Some(result), Some(surface)) = (&slot.result, slot.loaded()) else {
            continue;
        };
        for text in trace_warnings(result, &scene.lamp(), &surface.map) {
            match groups.iter_mut().find(|(known, _)| *known == text) {
                Some((_, slots)) => slots.push(slot),
                None => groups.push((text, vec![slot])),
            }
        }
    }
    groups
}

/// The gloss from the scene's model (Auto, facet, Fresnel) per surface: which model answered, its
/// gloss, the rays it traced, the precision it reached, and why that model.
fn model_ui(ui: &mut Ui, scene: &Scene, visible: &[&SurfaceSlot]) {
    if scene.model == ModelChoice::Trace {
        return;
    }
    ui.add_space(4.0);
    ui.strong(MODEL_HEADING).on_hover_text(
        "The gloss from the model chosen under Tracing, beside the trace above. Auto picks the \
         cheapest model that meets the precision for this map and geometry; hover a row for why.",
    );
    egui::Grid::new("model-grid")
        .striped(true)
        .num_columns(5)
        .show(ui, |ui| {
            for header in ["surface", "model", "gloss", "rays", "precision"] {
                ui.strong(header);
            }
            ui.end_row();
            for slot in visible {
                ui.colored_label(colour(slot.entry.colour), slot.label());
                match &slot.answer {
                    None => {
                        ui.spinner();
                    }
                    Some(Err(error)) => {
                        ui.colored_label(Color32::RED, error);
                    }
                    Some(Ok(answer)) => {
                        let (gu, _) = gloss_units_at(answer.gloss, scene.lamp_theta_deg);
                        ui.label(answer.model_used.name())
                            .on_hover_text(&answer.model_reason);
                        ui.label(format!("{:.4}  ({gu:.1} GU)", answer.gloss))
                            .on_hover_text(&answer.model_reason);
                        ui.label(answer.rays.to_string());
                        ui.label(match answer.precision_reached {
                            Some(reached) => format!("{:.2} %", reached * 100.0),
                            None => "not bounded".into(),
                        });
                    }
                }
                ui.end_row();
            }
        });
    for slot in visible {
        if let Some(Ok(answer)) = &slot.answer {
            ui.label(
                egui::RichText::new(format!("{}: {}", slot.label(), answer.model_reason))
                    .weak()
                    .small(),
            );
        }
    }
}

/// Heading of the model readout.
pub const MODEL_HEADING: &str = "Gloss from the chosen model";

/// The key of the line styles: each surface has one legend entry for its curves.
pub const CURVE_STYLE_KEY: &str =
    "solid: traced indicatrix · dashed: its single-scatter part · dotted: facet model";

/// Where the lamp's energy went, one row per traced surface, one column per destination.
fn energy_ui(ui: &mut Ui, visible: &[&SurfaceSlot]) {
    let traced: Vec<(&SurfaceSlot, &TraceResult)> = visible
        .iter()
        .filter(|slot| slot.trace_error.is_none())
        .filter_map(|slot| slot.result.as_ref().map(|result| (*slot, result)))
        .collect();
    if traced.is_empty() {
        return;
    }
    ui.add_space(4.0);
    ui.strong(ENERGY_HEADING).on_hover_text(
        "Where the lamp's energy went: reflected upwards (R), absorbed (transmitted into the \
         paper: 1 - R at each hit), lost through the map's sides, trapped at the bounce limit, \
         fallen through masked points. They add up to 1 (Σ).",
    );
    egui::Grid::new("energy-grid")
        .striped(true)
        .num_columns(8)
        .show(ui, |ui| {
            for header in [
                "surface", "R", "absorbed", "side", "trapped", "holes", "Σ", "bounces",
            ] {
                ui.strong(header);
            }
            ui.end_row();
            for (slot, result) in traced {
                ui.colored_label(colour(slot.entry.colour), slot.label());
                for value in [
                    result.reflectance,
                    result.absorbed,
                    result.lost_side,
                    result.trapped,
                    result.through_holes,
                    result.energy_total(),
                ] {
                    ui.label(format!("{value:.4}"));
                }
                ui.label(format!("{:.2}", result.mean_bounces))
                    .on_hover_text(bounce_text(result));
                ui.end_row();
            }
        });
}

fn bounce_text(result: &TraceResult) -> String {
    let mut text = String::from("Escaped energy by number of bounces:\n");
    for (index, fraction) in result.bounce_fractions.iter().enumerate().take(8) {
        text.push_str(&format!("  {} bounce(s): {fraction:.5}\n", index + 1));
    }
    text.push_str(&format!(
        "Mean in-plane exit angle {:.2}°, lobe width {:.2}° in plane, {:.2}° across",
        result.lobe.in_plane_mean_deg,
        result.lobe.in_plane_std_deg,
        result.lobe.out_of_plane_std_deg
    ));
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_counts_read_in_three_digits() {
        assert_eq!(ray_count(0), "0");
        assert_eq!(ray_count(950), "950");
        assert_eq!(ray_count(1_000), "1.00 k");
        assert_eq!(ray_count(50_000), "50.0 k");
        assert_eq!(ray_count(444_444), "444 k");
        assert_eq!(ray_count(999_999), "1.00 M");
        assert_eq!(ray_count(2_000_000), "2.00 M");
        assert_eq!(ray_count(12_345_678), "12.3 M");
    }

    #[test]
    fn log_transform_floors_zeros() {
        let points = transform([[0.0, 0.0], [1.0, 0.01]].into_iter(), 1.0, true);
        assert_eq!(points[0][1], LOG_FLOOR.log10());
        assert!((points[1][1] + 2.0).abs() < 1e-12);
    }

    #[test]
    fn polar_diagram_puts_the_specular_side_right_and_the_normal_up() {
        let normal = polar_point(0.0, 2.0);
        assert!(normal[0].abs() < 1e-12 && (normal[1] - 2.0).abs() < 1e-12);
        let specular = polar_point(75.0, 1.0);
        assert!((specular[0] - 75f64.to_radians().sin()).abs() < 1e-12);
        assert!((specular[1] - 75f64.to_radians().cos()).abs() < 1e-12);
        assert!(
            polar_point(-30.0, 1.0)[0] < 0.0,
            "the lamp side is on the left"
        );
        // Log radius: decades above the floor, never negative.
        assert!((polar_radius(1e-3, true) - 4.0).abs() < 1e-9);
        assert_eq!(polar_radius(0.0, true), 0.0);
        assert_eq!(polar_radius(-1.0, false), 0.0);
    }
}
