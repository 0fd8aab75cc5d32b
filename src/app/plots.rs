//! The indicatrix plot (egui_plot) with the gloss readouts, energy accounting and trace progress.

use super::gonio_app::{CurveSlot, SurfaceSlot};
use super::state::{Scene, ViewSettings};
use crate::optics::gloss_units_at;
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

fn max_of(values: &[f64]) -> f64 {
    values.iter().copied().fold(0.0, f64::max)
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

/// Draws the plot and the readouts.
pub fn plots_ui(
    ui: &mut Ui,
    scene: &Scene,
    view: &mut ViewSettings,
    surfaces: &[SurfaceSlot],
    curves: &[CurveSlot],
    shown: &dyn Fn(&SurfaceSlot) -> bool,
) {
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(&mut view.log_scale, "Log scale")
            .on_hover_text("log10 of I(t): shows the diffuse background and multiple scattering far from the specular peak.");
        ui.checkbox(&mut view.show_single_scatter, "Single scatter")
            .on_hover_text("Dashed: the part of I(t) carried by rays that left after one reflection. The gap to the solid curve is multiple scattering, which facet models neglect.");
        ui.checkbox(&mut view.show_facet_model, "Facet model")
            .on_hover_text("Dotted: the single-bounce facet model (Beckmann slopes with α = Sdq, Smith shadowing, Fresnel Eq. 1) integrated over the same receptor cone.");
        ui.checkbox(&mut view.normalise_to_max, "Normalise to max")
            .on_hover_text("Divide every curve by its own maximum (compare shapes, as the paper does with measured indicatrices). Otherwise measured curves are scaled to the peak of the first simulated one.");
    });
    let log = view.log_scale;
    let visible: Vec<&SurfaceSlot> = surfaces.iter().filter(|s| shown(s)).collect();
    let reference_peak = visible
        .iter()
        .find_map(|s| s.result.as_ref().map(|r| max_of(&r.indicatrix)))
        .filter(|m| *m > 0.0)
        .unwrap_or(1.0);
    let theta = scene.lamp_theta_deg;
    let available = ui.available_height();
    let plot_height = (available - 150.0).max(160.0);
    let y_label = if log {
        "log10 I(t)"
    } else {
        "I(t), fraction of the incident energy"
    };
    Plot::new("indicatrix")
        .height(plot_height)
        .legend(Legend::default())
        .x_axis_label("viewing angle t (deg), specular side > 0")
        .y_axis_label(y_label)
        .include_x(-90.0)
        .include_x(90.0)
        .show(ui, |plot| {
            plot.vline(
                VLine::new("specular θ", theta)
                    .color(Color32::GRAY)
                    .style(LineStyle::dashed_loose()),
            );
            for slot in &visible {
                let Some(result) = &slot.result else { continue };
                let scale = if view.normalise_to_max {
                    1.0 / max_of(&result.indicatrix).max(f64::MIN_POSITIVE)
                } else {
                    1.0
                };
                let c = colour(slot.entry.colour);
                let name = slot.label();
                plot.line(
                    Line::new(
                        name.clone(),
                        PlotPoints::new(transform(
                            result.indicatrix_points().into_iter(),
                            scale,
                            log,
                        )),
                    )
                    .color(c)
                    .width(2.0),
                );
                if view.show_single_scatter {
                    plot.line(
                        Line::new(
                            format!("{name} single"),
                            PlotPoints::new(transform(
                                result.single_scatter_points().into_iter(),
                                scale,
                                log,
                            )),
                        )
                        .color(c.gamma_multiply(0.7))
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
                                format!("{name} facet model"),
                                PlotPoints::new(transform(points, scale, log)),
                            )
                            .color(c.gamma_multiply(0.8))
                            .style(LineStyle::dotted_dense()),
                        );
                    }
                }
            }
            for curve_slot in curves.iter().filter(|c| c.entry.visible) {
                let Some(curve) = &curve_slot.curve else {
                    continue;
                };
                let peak = curve.max_value();
                if !(peak > 0.0) {
                    continue;
                }
                let target = if view.normalise_to_max {
                    1.0
                } else {
                    reference_peak
                };
                let points = transform(curve.points.iter().copied(), target / peak, log);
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
        });
    readouts_ui(ui, scene, &visible, view.show_timings);
}

fn progress_ui(ui: &mut Ui, result: &TraceResult, show_timings: bool) {
    let fraction = result.rays as f32 / result.requested_rays.max(1) as f32;
    let speed = if show_timings {
        format!(", {:.0} k rays/s", result.rays_per_second / 1e3)
    } else {
        String::new()
    };
    let text = if result.complete {
        format!("{} rays{speed}", result.rays)
    } else {
        format!(
            "tracing {} / {} rays{speed}",
            result.rays, result.requested_rays
        )
    };
    ui.add(
        egui::ProgressBar::new(fraction)
            .text(text)
            .desired_width(260.0),
    );
}

fn readouts_ui(ui: &mut Ui, scene: &Scene, visible: &[&SurfaceSlot], show_timings: bool) {
    egui::ScrollArea::vertical()
        .id_salt("readouts")
        .show(ui, |ui| {
            egui::Grid::new("readouts-grid")
                .striped(true)
                .num_columns(5)
                .show(ui, |ui| {
                    ui.strong("surface");
                    ui.strong("progress");
                    ui.strong("gloss I(θ)")
                        .on_hover_text("Fraction of the incident energy in the receptor cone around the specular direction, and in gloss units: 100 x signal / R_Fresnel(θ) of the standard's black glass (Eq. 1).");
                    ui.strong("disk receptor");
                    ui.strong("energy accounting")
                        .on_hover_text("Where the lamp's energy went: reflected upwards (R), lost through the map's sides, trapped at the bounce limit, fallen through masked points, and absorbed (transmitted into the paper: 1 - R at each hit). They add up to 1.");
                    ui.end_row();
                    for slot in visible {
                        ui.colored_label(colour(slot.entry.colour), slot.label());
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
                                ui.label(format!("{:.4}  ({gu:.1} GU)", result.gloss))
                                    .on_hover_text(format!("GU relative to {standard}"));
                                match result.receptor {
                                    Some(signal) => {
                                        let (gu, _) = gloss_units_at(signal, scene.lamp_theta_deg);
                                        ui.label(format!("{signal:.4}  ({gu:.1} GU)"))
                                    }
                                    None => ui.label("off"),
                                };
                                ui.label(format!(
                                    "R {:.4} · side {:.4} · trapped {:.4} · holes {:.4} · absorbed {:.4} · Σ {:.4} · {:.2} bounces",
                                    result.reflectance,
                                    result.lost_side,
                                    result.trapped,
                                    result.through_holes,
                                    result.absorbed,
                                    result.energy_total(),
                                    result.mean_bounces
                                ))
                                .on_hover_text(bounce_text(result));
                            }
                        }
                        ui.end_row();
                    }
                });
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
    fn log_transform_floors_zeros() {
        let points = transform([[0.0, 0.0], [1.0, 0.01]].into_iter(), 1.0, true);
        assert_eq!(points[0][1], LOG_FLOOR.log10());
        assert!((points[1][1] + 2.0).abs() < 1e-12);
    }
}
