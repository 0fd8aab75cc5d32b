//! The outputs of a grade study: the paper's Tables 2 and 3 as CSV, and its charts as PNG (drawn
//! with [`super::chart`]'s bundled font): simulated against measured normalised maxima with the
//! line y = x, the normalised maxima per objective, and the dispersion per grade and objective.

use super::chart::{draw_legend, font, render_png, ChartError};
use super::grade_study::StudyReport;
use plotters::prelude::*;

/// Colours of the series, in order (Okabe-Ito, readable by colour-blind readers).
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(120, 120, 120),
];

fn colour(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// Tables 2 and 3 in the paper's layout, one CSV: a `table` column ("table_2": maximum of the
/// indicatrix normalised to the reference grade; "table_3": dispersion of the gloss; with measured
/// curves also "curve_r2": R² of y = x of the mean traced indicatrix against the measured curve,
/// both normalised to their peak), the grade, the goniometer's value (Table 2 only; empty where
/// not measured) and one column per objective.
pub fn study_tables_csv(report: &StudyReport) -> Result<Vec<u8>, csv::Error> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["table".to_string(), "grade".into(), "goniometer".into()];
    header.extend(report.magnifications.iter().map(|m| m.label.clone()));
    writer.write_record(&header)?;
    let number = |v: Option<f64>| match v {
        Some(v) if v.is_finite() => format!("{v:.6}"),
        _ => String::new(),
    };
    for (table, pick) in [
        (
            "table_2",
            (|c: &super::grade_study::GradeCell| c.max_indicatrix_normalised) as fn(&_) -> f64,
        ),
        ("table_3", |c| c.dispersion),
        ("curve_r2", |c| {
            c.measured_curve_agreement
                .and_then(|a| a.r2)
                .unwrap_or(f64::NAN)
        }),
    ] {
        if table == "curve_r2" && !has_measured_curves(report) {
            continue;
        }
        for (grade, measured) in &report.measured {
            let mut row = vec![table.to_string(), grade.clone()];
            row.push(if table == "table_2" {
                number(*measured)
            } else {
                String::new()
            });
            for magnification in &report.magnifications {
                row.push(number(magnification.grade(grade).map(pick)));
            }
            writer.write_record(&row)?;
        }
    }
    writer.into_inner().map_err(|e| e.into_error().into())
}

/// Whether any grade was compared with a measured curve.
fn has_measured_curves(report: &StudyReport) -> bool {
    report
        .magnifications
        .iter()
        .flat_map(|m| &m.grades)
        .any(|(_, c)| c.measured_curve_agreement.is_some())
}

/// The charts of a study as (file name, PNG bytes), rendered before anything is written:
/// `study-simulated-vs-measured.png` (only when something was measured),
/// `study-curves.png` (only with measured curves), `study-maxima.png` and `study-dispersion.png`.
pub fn study_charts(report: &StudyReport) -> Result<Vec<(&'static str, Vec<u8>)>, ChartError> {
    let mut charts = Vec::new();
    if report.measured.iter().any(|(_, m)| m.is_some()) {
        charts.push((
            "study-simulated-vs-measured.png",
            simulated_against_measured(report)?,
        ));
    }
    if has_measured_curves(report) {
        charts.push(("study-curves.png", curves(report)?));
    }
    charts.push((
        "study-maxima.png",
        per_objective(
            report,
            "normalised maximum of the indicatrix (Table 2; dashed: measured)",
            |c| c.max_indicatrix_normalised,
            true,
        )?,
    ));
    charts.push((
        "study-dispersion.png",
        per_objective(
            report,
            "dispersion of the gloss, std / mean (Table 3)",
            |c| c.dispersion,
            false,
        )?,
    ));
    Ok(charts)
}

fn synthetic_note(report: &StudyReport) -> &'static str {
    if report.synthetic {
        " - synthetic grades"
    } else {
        ""
    }
}

/// Simulated against measured normalised maxima, log-log, one colour per objective, the line
/// y = x, each point named by its grade.
fn simulated_against_measured(report: &StudyReport) -> Result<Vec<u8>, ChartError> {
    let mut points = Vec::new();
    for (k, magnification) in report.magnifications.iter().enumerate() {
        for (grade, cell) in &magnification.grades {
            if let Some(measured) = cell.measured_max_indicatrix_normalised {
                let simulated = cell.max_indicatrix_normalised;
                if simulated.is_finite() && simulated > 0.0 {
                    points.push((k, grade.clone(), measured, simulated));
                }
            }
        }
    }
    if points.is_empty() {
        return Err(ChartError::Empty(
            "no grade with a measured and a simulated maximum".into(),
        ));
    }
    let low = points
        .iter()
        .map(|p| p.2.min(p.3))
        .fold(f64::INFINITY, f64::min)
        / 2.0;
    let high = points.iter().map(|p| p.2.max(p.3)).fold(0.0, f64::max) * 2.0;
    let font = font();
    render_png(|root| {
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!(
                    "Simulated against measured maximum of the indicatrix, normalised to {}{}",
                    report.reference_grade,
                    synthetic_note(report)
                ),
                (font, 20),
            )
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(80)
            .build_cartesian_2d((low..high).log_scale(), (low..high).log_scale())
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(match &report.measured_source {
                Some(source) => format!("measured ({source})"),
                None => "measured".to_string(),
            })
            .y_desc("simulated (ray tracing)")
            .label_style((font, 15))
            .axis_desc_style((font, 16))
            .x_label_formatter(&|v| format!("{v:.2}"))
            .y_label_formatter(&|v| format!("{v:.2}"))
            .draw()
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(LineSeries::new(
                [(low, low), (high, high)],
                ShapeStyle::from(&BLACK).stroke_width(1),
            ))
            .map_err(|e| e.to_string())?
            .label("y = x")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
        for (k, magnification) in report.magnifications.iter().enumerate() {
            let colour = colour(k);
            let mine: Vec<_> = points.iter().filter(|p| p.0 == k).collect();
            if mine.is_empty() {
                continue;
            }
            let r2 = magnification
                .r2
                .map(|r| format!(", R² {r:.3}"))
                .unwrap_or_default();
            let ranking = match magnification.ranking_matches {
                Some(true) => ", ranking matches",
                Some(false) => ", ranking differs",
                None => "",
            };
            chart
                .draw_series(
                    mine.iter()
                        .map(|p| Circle::new((p.2, p.3), 6, colour.filled())),
                )
                .map_err(|e| e.to_string())?
                .label(format!("{}{r2}{ranking}", magnification.label))
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, colour.filled()));
            chart
                .draw_series(mine.iter().map(|p| {
                    EmptyElement::at((p.2, p.3))
                        + Text::new(p.1.clone(), (8, -12), (font, 12).into_font())
                }))
                .map_err(|e| e.to_string())?;
        }
        draw_legend(&mut chart, 15, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    })
}

/// `values` scaled so that their highest is 1 (unchanged when it is not positive).
fn peak_normalised(values: &[[f64; 2]]) -> Vec<(f64, f64)> {
    let peak = values
        .iter()
        .map(|p| p[1])
        .fold(f64::NEG_INFINITY, f64::max);
    let scale = if peak > 0.0 { 1.0 / peak } else { 1.0 };
    values
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .map(|p| (p[0], p[1] * scale))
        .collect()
}

/// The paper's Fig. 3: per objective, each grade's mean traced indicatrix (solid) and its measured
/// curve (dashed), both normalised to their peak, against the viewing angle; R² in the legend.
fn curves(report: &StudyReport) -> Result<Vec<u8>, ChartError> {
    let measured_curves = &report.measured_curves;
    let shown: Vec<_> = report
        .magnifications
        .iter()
        .filter(|m| {
            m.grades
                .iter()
                .any(|(_, c)| c.measured_curve_agreement.is_some())
        })
        .collect();
    // The angles the measured curves cover, with a margin.
    let (lo, hi) = measured_curves
        .iter()
        .flat_map(|(_, c)| c.iter().map(|p| p[0]))
        .filter(|t| t.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
            (a.min(t), b.max(t))
        });
    if shown.is_empty() || lo >= hi {
        return Err(ChartError::Empty("no measured curve compared".into()));
    }
    let margin = 0.05 * (hi - lo);
    let x_range = (lo - margin)..(hi + margin);
    let font = font();
    render_png(|root| {
        let title = format!(
            "Traced (solid) and measured (dashed) indicatrices, each normalised to its peak{}",
            synthetic_note(report)
        );
        let root = root
            .margin(10, 0, 0, 0)
            .titled(&title, (font, 20))
            .map_err(|e| e.to_string())?;
        let columns = shown.len().min(3);
        let rows = shown.len().div_ceil(columns);
        let panels = root.split_evenly((rows, columns));
        for (magnification, panel) in shown.iter().zip(panels.iter()) {
            let mut chart = ChartBuilder::on(panel)
                .caption(&magnification.label, (font, 16))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(x_range.clone(), 0.0..1.1)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("viewing angle t, deg")
                .label_style((font, 12))
                .axis_desc_style((font, 13))
                .draw()
                .map_err(|e| e.to_string())?;
            for (k, grade) in report.grades.iter().enumerate() {
                let Some(cell) = magnification.grade(grade) else {
                    continue;
                };
                let Some(agreement) = cell.measured_curve_agreement else {
                    continue;
                };
                let colour = colour(k);
                let traced: Vec<(f64, f64)> = peak_normalised(&cell.indicatrix_mean)
                    .into_iter()
                    .filter(|p| x_range.contains(&p.0))
                    .collect();
                let r2 = agreement
                    .r2
                    .map(|r| format!(" R² {r:.2}"))
                    .unwrap_or_default();
                chart
                    .draw_series(LineSeries::new(
                        traced,
                        ShapeStyle::from(&colour).stroke_width(2),
                    ))
                    .map_err(|e| e.to_string())?
                    .label(format!("{grade}{r2}"))
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 16, y)], colour.stroke_width(2))
                    });
                if let Some((_, measured)) = measured_curves.iter().find(|(g, _)| g == grade) {
                    let mut measured = peak_normalised(measured);
                    measured.sort_by(|a, b| a.0.total_cmp(&b.0));
                    chart
                        .draw_series(DashedLineSeries::new(
                            measured,
                            6,
                            4,
                            ShapeStyle::from(&colour).stroke_width(1),
                        ))
                        .map_err(|e| e.to_string())?;
                }
            }
            draw_legend(&mut chart, 12, SeriesLabelPosition::UpperLeft)?;
        }
        Ok(())
    })
}

/// One line per grade across the objectives (x5 … x100) of `value`; on a log axis when `log`.
/// With `log`, each measured grade's value is drawn as a dashed level line in its colour.
fn per_objective(
    report: &StudyReport,
    what: &str,
    value: fn(&super::grade_study::GradeCell) -> f64,
    log: bool,
) -> Result<Vec<u8>, ChartError> {
    let labels: Vec<String> = report
        .magnifications
        .iter()
        .map(|m| m.label.clone())
        .collect();
    let series: Vec<(String, Vec<(f64, f64)>)> = report
        .grades
        .iter()
        .map(|grade| {
            let points = report
                .magnifications
                .iter()
                .enumerate()
                .filter_map(|(k, m)| m.grade(grade).map(|c| (k as f64, value(c))))
                .filter(|(_, v)| v.is_finite() && (!log || *v > 0.0))
                .collect();
            (grade.clone(), points)
        })
        .collect();
    let values: Vec<f64> = series
        .iter()
        .flat_map(|(_, p)| p.iter().map(|q| q.1))
        .chain(
            report
                .measured
                .iter()
                .filter_map(|(_, m)| if log { *m } else { None }),
        )
        .collect();
    if values.is_empty() {
        return Err(ChartError::Empty(format!("no finite {what}")));
    }
    let (min, max) = values
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    let x_range = -0.3..(labels.len() as f64 - 0.7).max(0.3);
    let font = font();
    let caption = format!("{what}{}", synthetic_note(report));
    let label_of = |v: &f64| {
        let k = v.round();
        if (v - k).abs() < 1e-6 && k >= 0.0 {
            labels.get(k as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    render_png(|root| {
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(caption, (font, 20))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(80);
        macro_rules! finish {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc("objective")
                    .y_desc(what)
                    .x_labels(labels.len().max(1) * 4 + 1)
                    .x_label_formatter(&label_of)
                    .label_style((font, 15))
                    .axis_desc_style((font, 16))
                    .draw()
                    .map_err(|e| e.to_string())?;
                for (k, (grade, points)) in series.iter().enumerate() {
                    let colour = colour(k);
                    chart
                        .draw_series(LineSeries::new(
                            points.to_vec(),
                            ShapeStyle::from(&colour).stroke_width(2),
                        ))
                        .map_err(|e| e.to_string())?
                        .label(grade.to_string())
                        .legend(move |(x, y)| {
                            PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                        });
                    chart
                        .draw_series(points.iter().map(|&p| Circle::new(p, 5, colour.filled())))
                        .map_err(|e| e.to_string())?;
                    let measured = report
                        .measured
                        .iter()
                        .find(|(g, _)| g == grade)
                        .and_then(|(_, m)| *m);
                    if let (true, Some(measured)) = (log, measured) {
                        chart
                            .draw_series(DashedLineSeries::new(
                                [(x_range.start, measured), (x_range.end, measured)],
                                6,
                                4,
                                ShapeStyle::from(&colour.mix(0.6)).stroke_width(1),
                            ))
                            .map_err(|e| e.to_string())?;
                    }
                }
                draw_legend(&mut chart, 15, SeriesLabelPosition::UpperRight)?;
            }};
        }
        if log {
            finish!(builder
                .build_cartesian_2d(x_range.clone(), ((min / 1.5)..(max * 1.5)).log_scale())
                .map_err(|e| e.to_string())?);
        } else {
            finish!(builder
                .build_cartesian_2d(x_range.clone(), 0.0..(max * 1.15).max(1e-9))
                .map_err(|e| e.to_string())?);
        }
        Ok(())
    })
}

/// `representative.png`: above, the mean gloss with its spread (± one standard deviation over the
/// windows) against the window size; below, the dispersion and its Monte-Carlo part; one colour per
/// step, log window axis; the representative window marked.
pub fn representative_chart(
    report: &super::representative::RepresentativeReport,
) -> Result<Vec<u8>, ChartError> {
    use crate::surface::format_length;
    let rows = &report.windows;
    let sizes: Vec<f64> = rows.iter().map(|r| r.window_size_m).collect();
    if rows.is_empty() {
        return Err(ChartError::Empty("no window was traced".into()));
    }
    let (w_min, w_max) = sizes
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    let (x_lo, x_hi) = (w_min / 1.5, w_max * 1.5);
    let g_max = rows
        .iter()
        .map(|r| r.gloss_mean + r.gloss_std)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        * 1.1;
    // Dispersions on a log axis (they fall as a power of the window): the positive ones, the
    // Monte-Carlo parts and the tolerance.
    let positive: Vec<f64> = rows
        .iter()
        .flat_map(|r| [r.gloss_dispersion, r.monte_carlo_dispersion])
        .chain([report.tolerance])
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    let d_min = positive.iter().copied().fold(f64::INFINITY, f64::min) / 1.5;
    let d_max = positive.iter().copied().fold(0.0, f64::max) * 1.5;
    // Labels at 1, 2 and 5 times a power of ten only: a log axis over two decades has room for no
    // more.
    let length_label = |v: &f64| {
        let mantissa = v / 10f64.powf(v.log10().floor());
        if [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 0.02) {
            format_length(*v)
        } else {
            String::new()
        }
    };
    let mut steps: Vec<usize> = rows.iter().map(|r| r.decimation).collect();
    steps.sort_unstable();
    steps.dedup();
    let font = font();
    render_png(|root| {
        let (upper, lower) = root.split_vertically(420);
        let mut top = ChartBuilder::on(&upper)
            .caption(
                format!(
                    "Gloss against window size ({} map(s), {} rays per window, tolerance {:.0} %)",
                    report.maps,
                    report.rays_per_window,
                    report.tolerance * 100.0
                ),
                (font, 20),
            )
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d((x_lo..x_hi).log_scale(), 0.0..g_max.max(1e-9))
            .map_err(|e| e.to_string())?;
        top.configure_mesh()
            .y_desc("mean gloss ± std")
            .x_label_formatter(&length_label)
            .label_style((font, 14))
            .axis_desc_style((font, 16))
            .draw()
            .map_err(|e| e.to_string())?;
        let mut bottom = ChartBuilder::on(&lower)
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d((x_lo..x_hi).log_scale(), (d_min..d_max).log_scale())
            .map_err(|e| e.to_string())?;
        bottom
            .configure_mesh()
            .x_desc("window side along x")
            .y_desc("dispersion (std / mean); dashed: Monte-Carlo part")
            .x_label_formatter(&length_label)
            .y_label_formatter(&|v| format!("{v:.2}"))
            .label_style((font, 14))
            .axis_desc_style((font, 16))
            .draw()
            .map_err(|e| e.to_string())?;
        bottom
            .draw_series(DashedLineSeries::new(
                [(x_lo, report.tolerance), (x_hi, report.tolerance)],
                6,
                4,
                ShapeStyle::from(&BLACK).stroke_width(1),
            ))
            .map_err(|e| e.to_string())?
            .label("tolerance")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
        for (k, &step) in steps.iter().enumerate() {
            let colour = colour(k);
            let mut mine: Vec<_> = rows.iter().filter(|r| r.decimation == step).collect();
            mine.sort_by(|a, b| a.window_size_m.total_cmp(&b.window_size_m));
            let spacing = mine.first().map(|r| r.spacing_m).unwrap_or(f64::NAN);
            let name = format!("step {} (x{step})", format_length(spacing));
            top.draw_series(LineSeries::new(
                mine.iter().map(|r| (r.window_size_m, r.gloss_mean)),
                ShapeStyle::from(&colour).stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
            top.draw_series(mine.iter().map(|r| {
                ErrorBar::new_vertical(
                    r.window_size_m,
                    (r.gloss_mean - r.gloss_std).max(0.0),
                    r.gloss_mean,
                    r.gloss_mean + r.gloss_std,
                    colour.filled(),
                    8,
                )
            }))
            .map_err(|e| e.to_string())?;
            bottom
                .draw_series(LineSeries::new(
                    mine.iter()
                        .filter(|r| r.gloss_dispersion > 0.0)
                        .map(|r| (r.window_size_m, r.gloss_dispersion)),
                    ShapeStyle::from(&colour).stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            bottom
                .draw_series(DashedLineSeries::new(
                    mine.iter()
                        .filter(|r| r.monte_carlo_dispersion > 0.0)
                        .map(|r| (r.window_size_m, r.monte_carlo_dispersion))
                        .collect::<Vec<_>>(),
                    4,
                    3,
                    ShapeStyle::from(&colour.mix(0.6)).stroke_width(1),
                ))
                .map_err(|e| e.to_string())?;
        }
        if let Some(w) = report.representative_window_m {
            for chart_top in [true, false] {
                let label = format!("representative window {}", format_length(w));
                if chart_top {
                    top.draw_series(std::iter::once(
                        EmptyElement::at((w, g_max * 0.95))
                            + Text::new(label, (6, 0), (font, 14).into_font()),
                    ))
                    .map_err(|e| e.to_string())?;
                    top.draw_series(LineSeries::new(
                        [(w, 0.0), (w, g_max)],
                        ShapeStyle::from(&RGBColor(120, 120, 120)).stroke_width(1),
                    ))
                    .map_err(|e| e.to_string())?;
                } else {
                    bottom
                        .draw_series(LineSeries::new(
                            [(w, d_min), (w, d_max)],
                            ShapeStyle::from(&RGBColor(120, 120, 120)).stroke_width(1),
                        ))
                        .map_err(|e| e.to_string())?;
                }
            }
        }
        draw_legend(&mut bottom, 14, SeriesLabelPosition::UpperRight)?;
        Ok(())
    })
}
