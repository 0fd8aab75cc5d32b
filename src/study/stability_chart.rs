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
    ("tracer", RGBColor(0, 114, 178), |p| p.methods.tracer, |p| {
        p.errors.tracer
    }),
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
fn log_range(values: impl Iterator<Item = f64>, floor: f64) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .map(|v| v.max(floor))
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    (lo <= hi).then(|| (lo / 2.0, hi * 2.0))
}

/// The PNG of one sweep.
pub fn stability_chart_png(sweep: &Sweep) -> Result<Vec<u8>, ChartError> {
    let logarithmic = log_x(&sweep.name);
    let xs: Vec<f64> = sweep.points.iter().map(|p| p.x).collect();
    let (mut x_lo, mut x_hi) = xs
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    if x_lo > x_hi {
        return Err(ChartError::Empty(format!("the sweep {} has no point", sweep.name)));
    }
    if logarithmic {
        x_lo /= 1.3;
        x_hi *= 1.3;
    } else {
        let pad = 0.03 * (x_hi - x_lo).max(1e-9);
        x_lo -= pad;
        x_hi += pad;
    }
    let floor = 1e-7;
    let values = log_range(
        sweep
            .points
            .iter()
            .flat_map(|p| METHODS.iter().filter_map(move |m| (m.2)(p))),
        floor,
    )
    .ok_or_else(|| ChartError::Empty(format!("no positive value in the sweep {}", sweep.name)))?;
    let errors = log_range(
        sweep.points.iter().flat_map(|p| {
            METHODS
                .iter()
                .filter_map(move |m| (m.3)(p))
                .chain(p.errors.tracer_relative_standard_error)
        }),
        1e-6,
    )
    .unwrap_or((1e-4, 1.0));
    let series = series_of(sweep);
    let marks = transitions(sweep, logarithmic);
    let font = font();
    let x_formatter = |v: &f64| {
        if v.abs() >= 100.0 {
            format!("{v:.0}")
        } else {
            format!("{v}")
        }
    };
    render_png(|root| {
        let (upper, lower) = root.split_vertically(470);
        // Draws one panel: `read` gives each method's number, `with_standard_error` adds the
        // tracer's own relative error.
        let panel = |area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
                     caption: String,
                     y_desc: &str,
                     (y_lo, y_hi): (f64, f64),
                     lower_panel: bool|
         -> Result<(), String> {
            let mut builder = ChartBuilder::on(area);
            builder
                .caption(caption, (font, 20))
                .margin(14)
                .x_label_area_size(45)
                .y_label_area_size(85);
            // plotters types a log axis apart from a linear one: one drawing routine per kind.
            macro_rules! draw {
                ($chart:expr) => {{
                    let mut chart = $chart;
                    chart
                        .configure_mesh()
                        .x_desc(sweep.parameter.as_str())
                        .y_desc(y_desc)
                        .label_style((font, 14))
                        .axis_desc_style((font, 15))
                        .x_label_formatter(&x_formatter)
                        .y_label_formatter(&|v| format!("{v:.0e}"))
                        .draw()
                        .map_err(|e| e.to_string())?;
                    for &(x, ref label, colour) in &marks {
                        chart
                            .draw_series(LineSeries::new(
                                [(x, y_lo), (x, y_hi)],
                                ShapeStyle::from(&colour.mix(0.5)).stroke_width(1),
                            ))
                            .map_err(|e| e.to_string())?;
                        if !lower_panel {
                            chart
                                .draw_series(std::iter::once(
                                    EmptyElement::at((x, y_hi))
                                        + Text::new(label.clone(), (4, 4), (font, 13).into_font()),
                                ))
                                .map_err(|e| e.to_string())?;
                        }
                    }
                    for (s, name) in series.iter().enumerate() {
                        let points: Vec<&StabilityPoint> =
                            sweep.points.iter().filter(|p| p.series == *name).collect();
                        let mut lines: Vec<(String, RGBColor, Vec<(f64, f64)>)> = METHODS
                            .iter()
                            .map(|(method, colour, value, error)| {
                                let read = if lower_panel { error } else { value };
                                let line = points
                                    .iter()
                                    .filter_map(|p| read(p).map(|v| (p.x, v)))
                                    .filter(|&(_, v)| v.is_finite() && v > 0.0)
                                    .map(|(x, v)| (x, v.max(floor).clamp(y_lo, y_hi)))
                                    .collect();
                                (method.to_string(), *colour, line)
                            })
                            .collect();
                        if lower_panel {
                            let line = points
                                .iter()
                                .filter_map(|p| {
                                    p.errors.tracer_relative_standard_error.map(|v| (p.x, v))
                                })
                                .filter(|&(_, v)| v.is_finite() && v > 0.0)
                                .map(|(x, v)| (x, v.clamp(y_lo, y_hi)))
                                .collect();
                            lines.push((
                                "tracer's standard error".into(),
                                RGBColor(150, 150, 150),
                                line,
                            ));
                        }
                        for (method, colour, line) in lines {
                            if line.is_empty() {
                                continue;
                            }
                            let label = if series.len() > 1 {
                                format!("{method} ({name})")
                            } else {
                                method
                            };
                            let style = ShapeStyle::from(&colour).stroke_width(2);
                            // Series apart by their markers; the first one is drawn solid.
                            if s == 0 {
                                chart
                                    .draw_series(LineSeries::new(line.clone(), style))
                                    .map_err(|e| e.to_string())?
                                    .label(label)
                                    .legend(move |(x, y)| {
                                        PathElement::new([(x, y), (x + 20, y)], style)
                                    });
                            } else {
                                chart
                                    .draw_series(DashedLineSeries::new(
                                        line.clone(),
                                        6,
                                        4 * s as u32,
                                        style,
                                    ))
                                    .map_err(|e| e.to_string())?
                                    .label(label)
                                    .legend(move |(x, y)| {
                                        PathElement::new([(x, y), (x + 8, y)], style)
                                    });
                            }
                            match s % 4 {
                                0 => chart.draw_series(
                                    line.iter().map(|&p| Circle::new(p, 4, colour.filled())),
                                ),
                                1 => chart.draw_series(
                                    line.iter()
                                        .map(|&p| TriangleMarker::new(p, 6, colour.filled())),
                                ),
                                2 => chart.draw_series(
                                    line.iter().map(|&p| Cross::new(p, 5, colour.stroke_width(2))),
                                ),
                                _ => chart.draw_series(line.iter().map(|&p| {
                                    Rectangle::new(
                                        [(p.0, p.1), (p.0, p.1)],
                                        colour.stroke_width(6),
                                    )
                                })),
                            }
                            .map_err(|e| e.to_string())?;
                        }
                    }
                    if !lower_panel {
                        chart
                            .configure_series_labels()
                            .background_style(WHITE.mix(0.85))
                            .border_style(BLACK)
                            .label_font((font, 13))
                            .position(SeriesLabelPosition::LowerLeft)
                            .draw()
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
            "fraction of the incident energy in theta +- aperture",
            values,
            false,
        )?;
        panel(
            &lower,
            format!("error against the reference: {}", sweep.reference),
            "relative error",
            errors,
            true,
        )
    })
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
