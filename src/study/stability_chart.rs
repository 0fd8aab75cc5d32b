//! The charts and the CSV of the stability sweeps (study::stability): one PNG per sweep,
//! `stability-<name>.png`, with each method's gloss against the swept parameter above and its
//! relative error against the point's reference below, the places where a verdict changes marked
//! as vertical lines; and `stability.csv`, one row per point. Drawn with study::chart's bundled
//! font; every chart is rendered before any is written, and each file is written atomically.

use super::chart::{font, render_png, ChartError};
use super::stability::{StabilityPoint, StabilityReport, Sweep};
use crate::optics::ValidityLevel;
use plotters::prelude::*;
use serde::Serialize;
use std::path::Path;

/// Sweeps whose parameter spans decades, drawn on a log axis.
fn log_x(name: &str) -> bool {
    matches!(
        name,
        "rms_slope" | "sigma_over_lambda" | "spot_over_map" | "map_size"
    )
}

/// The methods, their colours and how each reads its value and its error.
type Read = fn(&StabilityPoint) -> Option<f64>;
const METHODS: [(&str, RGBColor, Read, Read); 5] = [
    (
        "tracer",
        RGBColor(0, 114, 178),
        |p| p.methods.tracer,
        |p| p.errors.tracer,
    ),
    (
        "facet model",
        RGBColor(170, 40, 40),
        |p| p.methods.facet_model,
        |p| p.errors.facet_model,
    ),
    (
        "Eq. 3 (Beckmann-Davies)",
        RGBColor(0, 158, 115),
        |p| p.methods.beckmann_davies,
        |p| p.errors.beckmann_davies,
    ),
    (
        "Fresnel (flat)",
        RGBColor(0, 0, 0),
        |p| p.methods.fresnel,
        |p| p.errors.fresnel,
    ),
    (
        "coherent + trace",
        RGBColor(230, 159, 0),
        |p| p.methods.coherent_plus_trace,
        |p| p.errors.coherent_plus_trace,
    ),
];

/// The series of a sweep, in the order they first appear.
fn series_of(sweep: &Sweep) -> Vec<&str> {
    let mut names: Vec<&str> = Vec::new();
    for p in &sweep.points {
        if !names.contains(&p.series.as_str()) {
            names.push(&p.series);
        }
    }
    names
}

/// Where each verdict changes along the first series: (x between the two points, label).
fn transitions(sweep: &Sweep, logarithmic: bool) -> Vec<(f64, String, RGBColor)> {
    let Some(first) = sweep.points.first().map(|p| p.series.clone()) else {
        return Vec::new();
    };
    let points: Vec<&StabilityPoint> = sweep
        .points
        .iter()
        .filter(|p| p.series == first && p.verdicts.is_some())
        .collect();
    type Level = fn(&StabilityPoint) -> Option<ValidityLevel>;
    let kinds: [(&str, RGBColor, Level); 3] = [
        ("geometric optics", RGBColor(0, 114, 178), |p| {
            p.verdicts.as_ref().map(|v| v.geometric_tracer.level)
        }),
        ("Eq. 3", RGBColor(0, 158, 115), |p| {
            p.verdicts.as_ref().map(|v| v.beckmann_davies.level)
        }),
        ("facet model", RGBColor(170, 40, 40), |p| {
            p.verdicts.as_ref().map(|v| v.facet_model.level)
        }),
    ];
    let mut marks = Vec::new();
    for (name, colour, level) in kinds {
        for pair in points.windows(2) {
            let (a, b) = (level(pair[0]), level(pair[1]));
            if let (Some(a), Some(b)) = (a, b) {
                if a != b {
                    let x = if logarithmic && pair[0].x > 0.0 {
                        (pair[0].x * pair[1].x).sqrt()
                    } else {
                        0.5 * (pair[0].x + pair[1].x)
                    };
                    marks.push((x, format!("{name}: {b}"), colour));
                }
            }
        }
    }
    marks
}

/// Lower and upper ends of a log axis holding `values` (positive ones), with a margin.
/// `decades`: the lower end is at least the largest value times it (what is smaller sits on the
/// axis).
fn log_range(values: impl Iterator<Item = f64>, floor: f64, decades: f64) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .map(|v| v.max(floor))
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    (lo <= hi).then(|| (lo.max(hi * decades) / 2.0, hi * 2.0))
}

/// A short name of a sweep's reference, for the error panel's caption.
fn reference_words(name: &str) -> &'static str {
    match name {
        "sigma_over_lambda" => "the Kirchhoff split",
        "spot_over_map" => "the periodic trace at the same spot",
        "masked_fraction" => "the map without holes",
        "map_size" => "the largest map",
        _ => "the tracer",
    }
}

/// One drawn line: its legend, colour, series (marker and dash) and points in each panel.
struct Line {
    label: String,
    colour: RGBColor,
    series: usize,
    values: Vec<(f64, f64)>,
    errors: Vec<(f64, f64)>,
}

/// The lines of a sweep: the tracer and the facet model for every series; Eq. 3, Fresnel and
/// the split for the first one (the same in every series), the split only where it differs from
/// the tracer; the tracer's own relative standard error in the error panel.
fn lines_of(sweep: &Sweep) -> Vec<Line> {
    let series = series_of(sweep);
    let positive = |v: Option<f64>| v.filter(|v| v.is_finite() && *v > 0.0);
    let mut lines = Vec::new();
    for (s, name) in series.iter().enumerate() {
        let points: Vec<&StabilityPoint> =
            sweep.points.iter().filter(|p| p.series == *name).collect();
        for (method, colour, value, error) in METHODS.iter() {
            let everywhere = matches!(*method, "tracer" | "facet model");
            if !everywhere && s > 0 {
                continue;
            }
            if *method == "coherent + trace"
                && points.iter().all(
                    |p| match (p.methods.coherent_plus_trace, p.methods.tracer) {
                        (Some(a), Some(b)) => (a - b).abs() <= 1e-6 * (a.abs() + b.abs()) + 1e-12,
                        _ => true,
                    },
                )
            {
                continue;
            }
            let values: Vec<(f64, f64)> = points
                .iter()
                .filter_map(|p| positive(value(p)).map(|v| (p.x, v)))
                .collect();
            let errors: Vec<(f64, f64)> = points
                .iter()
                .filter_map(|p| positive(error(p)).map(|v| (p.x, v)))
                .collect();
            if values.is_empty() && errors.is_empty() {
                continue;
            }
            let label = if series.len() > 1 && everywhere {
                format!("{method} ({name})")
            } else {
                method.to_string()
            };
            lines.push(Line {
                label,
                colour: *colour,
                series: s,
                values,
                errors,
            });
        }
        if s == 0 {
            let errors: Vec<(f64, f64)> = points
                .iter()
                .filter_map(|p| positive(p.errors.tracer_relative_standard_error).map(|v| (p.x, v)))
                .collect();
            if !errors.is_empty() {
                lines.push(Line {
                    label: "tracer's own standard error".into(),
                    colour: RGBColor(150, 150, 150),
                    series: 0,
                    values: Vec::new(),
                    errors,
                });
            }
        }
    }
    lines
}

/// An axis label without float noise (0.30000000000000004 as 0.3).
fn tick(v: &f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else {
        let text = format!("{v:.3}");
        let text = text.trim_end_matches('0').trim_end_matches('.');
        if text.is_empty() || text == "-" {
            "0".into()
        } else {
            text.to_string()
        }
    }
}

/// The PNG of one sweep.
pub fn stability_chart_png(sweep: &Sweep) -> Result<Vec<u8>, ChartError> {
    let logarithmic = log_x(&sweep.name);
    let (mut x_lo, mut x_hi) = sweep
        .points
        .iter()
        .map(|p| p.x)
        .fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)));
    if x_lo > x_hi {
        return Err(ChartError::Empty(format!(
            "the sweep {} has no point",
            sweep.name
        )));
    }
    if logarithmic {
        x_lo /= 1.3;
        x_hi *= 1.3;
    } else {
        let pad = 0.03 * (x_hi - x_lo).max(1e-9);
        x_lo -= pad;
        x_hi += pad;
    }
    let lines = lines_of(sweep);
    // Gloss: five decades below the largest are enough. Errors: down to 1e-6, below which
    // they are rounding.
    let values = log_range(
        lines.iter().flat_map(|l| l.values.iter().map(|p| p.1)),
        1e-12,
        1e-5,
    )
    .ok_or_else(|| ChartError::Empty(format!("no positive value in the sweep {}", sweep.name)))?;
    let errors = log_range(
        lines.iter().flat_map(|l| l.errors.iter().map(|p| p.1)),
        1e-6,
        0.0,
    )
    .unwrap_or((1e-4, 1.0));
    let marks = transitions(sweep, logarithmic);
    let font = font();
    render_png(|root| {
        let (plots, legend) = root.split_horizontally(900);
        let (upper, lower) = plots.split_vertically(400);
        let panel = |area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
                     caption: String,
                     y_desc: &str,
                     (y_lo, y_hi): (f64, f64),
                     lower_panel: bool|
         -> Result<(), String> {
            let mut builder = ChartBuilder::on(area);
            builder
                .caption(caption, (font, 19))
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(80);
            // plotters types a log axis apart from a linear one: the same drawing for each.
            macro_rules! draw {
                ($chart:expr) => {{
                    let mut chart = $chart;
                    chart
                        .configure_mesh()
                        .x_desc(sweep.parameter.as_str())
                        .y_desc(y_desc)
                        .label_style((font, 14))
                        .axis_desc_style((font, 15))
                        .x_label_formatter(&tick)
                        .y_label_formatter(&|v| format!("{v:.0e}"))
                        .draw()
                        .map_err(|e| e.to_string())?;
                    for (k, &(x, ref label, colour)) in marks.iter().enumerate() {
                        chart
                            .draw_series(LineSeries::new(
                                [(x, y_lo), (x, y_hi)],
                                ShapeStyle::from(&colour.mix(0.6)).stroke_width(1),
                            ))
                            .map_err(|e| e.to_string())?;
                        if !lower_panel {
                            chart
                                .draw_series(std::iter::once(
                                    EmptyElement::at((x, y_hi))
                                        + Text::new(
                                            label.clone(),
                                            (4, 4 + 15 * k as i32),
                                            (font, 13).into_font().color(&colour),
                                        ),
                                ))
                                .map_err(|e| e.to_string())?;
                        }
                    }
                    // The tracer, first in the legend, is drawn last: on top.
                    for line in lines.iter().rev() {
                        let points: Vec<(f64, f64)> = if lower_panel {
                            &line.errors
                        } else {
                            &line.values
                        }
                        .iter()
                        .map(|&(x, v)| (x, v.clamp(y_lo, y_hi)))
                        .collect();
                        let style = ShapeStyle::from(&line.colour).stroke_width(2);
                        if line.series == 0 {
                            chart
                                .draw_series(LineSeries::new(points.clone(), style))
                                .map_err(|e| e.to_string())?;
                        } else {
                            chart
                                .draw_series(DashedLineSeries::new(
                                    points.clone(),
                                    8,
                                    3 + 3 * line.series as u32,
                                    style,
                                ))
                                .map_err(|e| e.to_string())?;
                        }
                        let colour = line.colour;
                        match line.series % 4 {
                            0 => chart.draw_series(
                                points.iter().map(|&p| Circle::new(p, 4, colour.filled())),
                            ),
                            1 => chart.draw_series(
                                points
                                    .iter()
                                    .map(|&p| TriangleMarker::new(p, 6, colour.filled())),
                            ),
                            2 => chart.draw_series(
                                points
                                    .iter()
                                    .map(|&p| Cross::new(p, 5, colour.stroke_width(2))),
                            ),
                            _ => chart.draw_series(
                                points
                                    .iter()
                                    .map(|&p| Rectangle::new([p, p], colour.stroke_width(7))),
                            ),
                        }
                        .map_err(|e| e.to_string())?;
                    }
                    Ok(())
                }};
            }
            let y = (y_lo..y_hi).log_scale();
            if logarithmic {
                draw!(builder
                    .build_cartesian_2d((x_lo..x_hi).log_scale(), y)
                    .map_err(|e| e.to_string())?)
            } else {
                draw!(builder
                    .build_cartesian_2d(x_lo..x_hi, y)
                    .map_err(|e| e.to_string())?)
            }
        };
        panel(
            &upper,
            format!("{}: gloss I(theta) of each method", sweep.name),
            "share of the incident energy in the cone",
            values,
            false,
        )?;
        panel(
            &lower,
            format!("relative error against {}", reference_words(&sweep.name)),
            "relative error",
            errors,
            true,
        )?;
        // The legend beside the panels: a line, the series' marker and the label.
        let mut y = 40;
        for line in &lines {
            let style = ShapeStyle::from(&line.colour).stroke_width(2);
            legend
                .draw(&PathElement::new([(10, y), (40, y)], style))
                .map_err(|e| e.to_string())?;
            legend
                .draw(&marker_at((25, y), line.series, line.colour))
                .map_err(|e| e.to_string())?;
            legend
                .draw(&Text::new(
                    line.label.clone(),
                    (48, y - 7),
                    (font, 13).into_font(),
                ))
                .map_err(|e| e.to_string())?;
            y += 22;
        }
        y += 10;
        for (label, colour) in [
            ("vertical lines: where a verdict", RGBColor(80, 80, 80)),
            ("changes (optics::validity)", RGBColor(80, 80, 80)),
        ] {
            legend
                .draw(&Text::new(
                    label,
                    (10, y - 7),
                    (font, 13).into_font().color(&colour),
                ))
                .map_err(|e| e.to_string())?;
            y += 18;
        }
        Ok(())
    })
}

/// The marker of series `series` at a pixel (the legend).
fn marker_at<'a, DB: DrawingBackend + 'a>(
    p: (i32, i32),
    series: usize,
    colour: RGBColor,
) -> DynElement<'a, DB, (i32, i32)> {
    match series % 4 {
        0 => Circle::new(p, 4, colour.filled()).into_dyn(),
        1 => TriangleMarker::new(p, 6, colour.filled()).into_dyn(),
        2 => Cross::new(p, 5, colour.stroke_width(2)).into_dyn(),
        _ => Rectangle::new([(p.0 - 3, p.1 - 3), (p.0 + 3, p.1 + 3)], colour.filled()).into_dyn(),
    }
}

/// Writes `stability-<name>.png` for every sweep into `dir`: all are drawn before any is
/// written, and each is written atomically.
pub fn stability_charts(report: &StabilityReport, dir: &Path) -> Result<(), ChartError> {
    let mut charts = Vec::new();
    for sweep in &report.sweeps {
        charts.push((
            dir.join(format!("stability-{}.png", sweep.name)),
            stability_chart_png(sweep)?,
        ));
    }
    for (path, png) in charts {
        crate::formats::write_atomically(&path, &png).map_err(|e| ChartError::Write {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
    }
    Ok(())
}

/// One row of `stability.csv`.
#[derive(Serialize)]
struct Row<'a> {
    sweep: &'a str,
    series: &'a str,
    x: f64,
    theta_deg: f64,
    tracer: Option<f64>,
    tracer_standard_error: Option<f64>,
    facet_model: Option<f64>,
    beckmann_davies: Option<f64>,
    fresnel: Option<f64>,
    coherent_plus_trace: Option<f64>,
    reference: Option<f64>,
    tracer_error: Option<f64>,
    facet_model_error: Option<f64>,
    beckmann_davies_error: Option<f64>,
    fresnel_error: Option<f64>,
    coherent_plus_trace_error: Option<f64>,
    geometric_tracer: Option<String>,
    beckmann_davies_verdict: Option<String>,
    facet_model_verdict: Option<String>,
    energy_total: Option<f64>,
    lost_side: Option<f64>,
    through_holes: Option<f64>,
    below_plane_fraction: Option<f64>,
    multiple_scattering_share: Option<f64>,
    all_finite: bool,
    error: Option<&'a str>,
}

/// `stability.csv`: one row per point of every sweep.
pub fn stability_csv(report: &StabilityReport) -> Result<Vec<u8>, csv::Error> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    for sweep in &report.sweeps {
        for p in &sweep.points {
            let verdict = |f: fn(&super::stability::PointVerdicts) -> ValidityLevel| {
                p.verdicts.as_ref().map(|v| f(v).to_string())
            };
            let energy = p.energy.as_ref();
            writer.serialize(Row {
                sweep: &sweep.name,
                series: &p.series,
                x: p.x,
                theta_deg: p.theta_deg,
                tracer: p.methods.tracer,
                tracer_standard_error: p.methods.tracer_standard_error,
                facet_model: p.methods.facet_model,
                beckmann_davies: p.methods.beckmann_davies,
                fresnel: p.methods.fresnel,
                coherent_plus_trace: p.methods.coherent_plus_trace,
                reference: p.reference,
                tracer_error: p.errors.tracer,
                facet_model_error: p.errors.facet_model,
                beckmann_davies_error: p.errors.beckmann_davies,
                fresnel_error: p.errors.fresnel,
                coherent_plus_trace_error: p.errors.coherent_plus_trace,
                geometric_tracer: verdict(|v| v.geometric_tracer.level),
                beckmann_davies_verdict: verdict(|v| v.beckmann_davies.level),
                facet_model_verdict: verdict(|v| v.facet_model.level),
                energy_total: energy.map(|e| e.total),
                lost_side: energy.map(|e| e.lost_side),
                through_holes: energy.map(|e| e.through_holes),
                below_plane_fraction: energy.map(|e| e.below_plane_fraction),
                multiple_scattering_share: energy.map(|e| e.multiple_scattering_share),
                all_finite: p.all_finite,
                error: p.error.as_deref(),
            })?;
        }
    }
    writer.into_inner().map_err(|e| e.into_error().into())
}
