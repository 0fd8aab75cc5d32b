//! PNG charts of the studies, drawn by the program (plotters' bitmap backend) with the font bundled
//! in assets/fonts, so that a chart looks the same on every machine and needs no system font.
//! Files are written atomically: a chart is there whole or not at all.

use super::speed_accuracy::AccuracyReport;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::Once;

/// Why a chart could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ChartError {
    /// Nothing to draw (no finite point on a log axis).
    #[error("nothing to chart: {0}")]
    Empty(String),
    /// The drawing failed.
    #[error("the chart could not be drawn: {0}")]
    Drawing(String),
    /// The PNG could not be encoded or written.
    #[error("the chart could not be written to {path}: {message}")]
    Write { path: String, message: String },
}

/// Pixels of every chart.
pub const CHART_SIZE: (u32, u32) = (1200, 800);

const FONT: &str = "gonio-sans";

/// The bundled font, registered with plotters once.
pub(crate) fn font() -> &'static str {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        // The bytes are a valid TrueType font (a test draws with it).
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            include_bytes!("../../assets/fonts/DejaVuSans.ttf"),
        );
    });
    FONT
}

/// Draws into an RGB buffer of [`CHART_SIZE`] with `draw`, then writes it as PNG to `path`.
fn render(
    path: &Path,
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
) -> Result<(), ChartError> {
    let png = render_png(draw)?;
    crate::formats::write_atomically(path, &png).map_err(|e| ChartError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Draws into an RGB buffer of [`CHART_SIZE`] with `draw` and encodes it as PNG: a study renders
/// all its charts before it writes any.
pub(crate) fn render_png(
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
) -> Result<Vec<u8>, ChartError> {
    let (width, height) = CHART_SIZE;
    let mut pixels = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, CHART_SIZE).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| ChartError::Drawing(e.to_string()))?;
        draw(&root).map_err(ChartError::Drawing)?;
        root.present()
            .map_err(|e| ChartError::Drawing(e.to_string()))?;
    }
    let encode_error = |message: String| ChartError::Write {
        path: "(memory)".into(),
        message,
    };
    let image = image::RgbImage::from_raw(width, height, pixels)
        .ok_or_else(|| encode_error("the pixel buffer has the wrong size".into()))?;
    let mut png = Vec::new();
    image
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| encode_error(e.to_string()))?;
    Ok(png)
}

/// The colour of each method, the same in every chart.
fn method_colour(method: &str) -> RGBColor {
    match method {
        "trace" => RGBColor(0, 114, 178),
        "single_scatter" => RGBColor(213, 94, 0),
        "bounce_limited" => RGBColor(230, 159, 0),
        "decimated" => RGBColor(0, 158, 115),
        "receptor_step" => RGBColor(86, 180, 233),
        "lamp_sampling" => RGBColor(204, 121, 167),
        "threads" => RGBColor(120, 120, 120),
        "facet_model" => RGBColor(170, 40, 40),
        "fresnel" => RGBColor(0, 0, 0),
        "auto" => RGBColor(0, 90, 50),
        _ => RGBColor(60, 60, 60),
    }
}

/// The legend of `chart`'s labelled series, the same on every chart: a white box with a black
/// border, the bundled font at `size` pixels, at `position`.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    size: u32,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((font(), size))
        .position(position)
        .draw()
        .map_err(|e| e.to_string())
}

/// Radius of a point's marker, pixels.
const MARKER_RADIUS: i32 = 6;

/// Where each label goes, as the offset of its top-left corner from its point (pixels): the first
/// of the places beside the point (right above, right below, left above, left below, then the same
/// farther up and down) whose box lies inside `area` and overlaps neither a label placed before it
/// nor any marker. A label with no free place takes the first place inside the area.
fn place_labels(
    anchors: &[(i32, i32)],
    sizes: &[(u32, u32)],
    markers: &[(i32, i32)],
    area: (std::ops::Range<i32>, std::ops::Range<i32>),
) -> Vec<(i32, i32)> {
    let gap = MARKER_RADIUS + 3;
    let mut placed: Vec<[i32; 4]> = Vec::new();
    let overlaps =
        |a: &[i32; 4], b: &[i32; 4]| a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3];
    anchors
        .iter()
        .zip(sizes)
        .map(|(&(x, y), &(w, h))| {
            let (w, h) = (w as i32, h as i32);
            let candidates = (0..4).flat_map(|step| {
                let lift = step * (h + 2);
                [
                    (gap, -h - gap + 4 - lift),
                    (gap, gap - 4 + lift),
                    (-w - gap, -h - gap + 4 - lift),
                    (-w - gap, gap - 4 + lift),
                ]
            });
            let inside = |&(dx, dy): &(i32, i32)| {
                x + dx >= area.0.start
                    && x + dx + w <= area.0.end
                    && y + dy >= area.1.start
                    && y + dy + h <= area.1.end
            };
            let rect = |(dx, dy): (i32, i32)| [x + dx, y + dy, x + dx + w, y + dy + h];
            let free = |offset: &(i32, i32)| {
                let r = rect(*offset);
                placed.iter().all(|p| !overlaps(&r, p))
                    && markers.iter().all(|&(mx, my)| {
                        !overlaps(
                            &r,
                            &[
                                mx - MARKER_RADIUS,
                                my - MARKER_RADIUS,
                                mx + MARKER_RADIUS,
                                my + MARKER_RADIUS,
                            ],
                        )
                    })
            };
            let offset = candidates
                .clone()
                .filter(inside)
                .find(free)
                .or_else(|| candidates.clone().find(inside))
                .unwrap_or((gap, -h - gap + 4));
            placed.push(rect(offset));
            offset
        })
        .collect()
}

/// `speed-accuracy.png`: the relative gloss error of every point against its time per answer,
/// log-log, one marker colour per method; the Pareto front as a line; the N^-1/2 guide through
/// the tracer's points; the reference's own standard error as a floor.
pub fn speed_accuracy_chart(report: &AccuracyReport, path: &Path) -> Result<(), ChartError> {
    // A zero error or time cannot sit on a log axis: draw it at the floor.
    let floor = 1e-6;
    let points: Vec<(&str, &str, f64, f64, bool)> = report
        .points
        .iter()
        .filter(|p| p.time_s.is_finite() && p.gloss_error.is_finite())
        .map(|p| {
            (
                p.method.as_str(),
                p.setting.as_str(),
                p.time_s.max(floor),
                p.gloss_error.max(floor),
                p.pareto,
            )
        })
        .collect();
    if points.is_empty() {
        return Err(ChartError::Empty(
            "no point with a finite time and error".into(),
        ));
    }
    let (mut t_min, mut t_max, mut e_min, mut e_max) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(_, _, t, e, _) in &points {
        t_min = t_min.min(t);
        t_max = t_max.max(t);
        e_min = e_min.min(e);
        e_max = e_max.max(e);
    }
    let reference_error = report.reference.relative_standard_error.max(floor);
    e_min = e_min.min(reference_error);
    let (t_lo, t_hi) = (t_min / 2.0, t_max * 2.0);
    let (e_lo, e_hi) = (e_min / 2.0, e_max * 2.0);
    let font = font();
    render(path, |root| {
        let caption = format!(
            "Gloss error against time per answer ({} threads, {})",
            report.machine.threads, report.machine.cpu
        );
        let mut chart = ChartBuilder::on(root)
            .caption(caption, (font, 22))
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(90)
            .build_cartesian_2d((t_lo..t_hi).log_scale(), (e_lo..e_hi).log_scale())
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("time per answer, s (median)")
            .y_desc("relative gloss error against the reference")
            .label_style((font, 16))
            .axis_desc_style((font, 18))
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(|e| e.to_string())?;
        // The reference's own noise: errors below this line are not resolved.
        chart
            .draw_series(LineSeries::new(
                [(t_lo, reference_error), (t_hi, reference_error)],
                ShapeStyle::from(&RGBColor(150, 150, 150)).stroke_width(1),
            ))
            .map_err(|e| e.to_string())?
            .label(format!(
                "reference's standard error ({} rays)",
                report.reference.rays
            ))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], RGBColor(150, 150, 150)));
        // The N^-1/2 guide through the tracer's fastest point: time grows as N, error as N^-1/2.
        let traced: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.0 == "trace")
            .map(|p| (p.2, p.3))
            .collect();
        if let Some(&(t0, e0)) = traced.iter().min_by(|a, b| a.0.total_cmp(&b.0)) {
            let guide: Vec<(f64, f64)> = (0..=40)
                .map(|k| t_lo * (t_hi / t_lo).powf(k as f64 / 40.0))
                .map(|t| (t, e0 * (t / t0).powf(-0.5)))
                .filter(|&(_, e)| e >= e_lo && e <= e_hi)
                .collect();
            chart
                .draw_series(LineSeries::new(
                    guide,
                    ShapeStyle::from(&RGBColor(0, 114, 178).mix(0.4)).stroke_width(1),
                ))
                .map_err(|e| e.to_string())?
                .label("N^-1/2 (Monte-Carlo error)")
                .legend(|(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], RGBColor(0, 114, 178).mix(0.4))
                });
        }
        // The Pareto front, from fastest to most accurate.
        let mut front: Vec<(f64, f64)> =
            points.iter().filter(|p| p.4).map(|p| (p.2, p.3)).collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(
                front,
                ShapeStyle::from(&BLACK).stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label("Pareto front")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        // One series per method, in the order the methods first appear.
        let mut methods: Vec<&str> = Vec::new();
        for p in &points {
            if !methods.contains(&p.0) {
                methods.push(p.0);
            }
        }
        for method in methods {
            let colour = method_colour(method);
            chart
                .draw_series(
                    points
                        .iter()
                        .filter(|p| p.0 == method)
                        .map(|p| Circle::new((p.2, p.3), 6, colour.filled())),
                )
                .map_err(|e| e.to_string())?
                .label(method)
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, colour.filled()));
        }
        // Settings beside the points that stand apart; the others cluster and say nothing their
        // colour does not. Each label takes the first place beside its point that stays inside
        // the plot and clear of the other labels and markers.
        let labelled: Vec<&(&str, &str, f64, f64, bool)> = points
            .iter()
            .filter(|p| {
                matches!(
                    p.0,
                    "decimated" | "lamp_sampling" | "facet_model" | "fresnel" | "auto"
                )
            })
            .collect();
        let label_font: TextStyle = (font, 13).into();
        let area = chart.plotting_area();
        let boxes: Vec<(u32, u32)> = labelled
            .iter()
            .map(|p| area.estimate_text_size(p.1, &label_font).unwrap_or((0, 0)))
            .collect();
        let anchors: Vec<(i32, i32)> = labelled
            .iter()
            .map(|p| chart.backend_coord(&(p.2, p.3)))
            .collect();
        let markers: Vec<(i32, i32)> = points
            .iter()
            .map(|p| chart.backend_coord(&(p.2, p.3)))
            .collect();
        let offsets = place_labels(&anchors, &boxes, &markers, area.get_pixel_range());
        chart
            .draw_series(labelled.iter().zip(offsets).map(|(p, offset)| {
                EmptyElement::at((p.2, p.3))
                    + Text::new(p.1.to_string(), offset, label_font.clone())
            }))
            .map_err(|e| e.to_string())?;
        // Nothing is both fast and accurate: the lower left stays free for the legend.
        draw_legend(&mut chart, 15, SeriesLabelPosition::LowerLeft)?;
        Ok(())
    })
}

/// `speed-accuracy.csv`: one row per point, the JSON's fields.
pub fn speed_accuracy_csv(report: &AccuracyReport) -> Result<Vec<u8>, csv::Error> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    for point in &report.points {
        writer.serialize(point)?;
    }
    writer.into_inner().map_err(|e| e.into_error().into())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(anchor: (i32, i32), size: (u32, u32), offset: (i32, i32)) -> [i32; 4] {
        let (x, y) = (anchor.0 + offset.0, anchor.1 + offset.1);
        [x, y, x + size.0 as i32, y + size.1 as i32]
    }

    #[test]
    fn labels_stay_inside_the_plot_and_apart() {
        let area = (0..400, 0..300);
        // Two points almost on top of each other, one at the right edge, one at the top right.
        let anchors = [(100, 150), (103, 151), (395, 200), (390, 3)];
        let sizes = [(80, 14), (80, 14), (120, 14), (60, 14)];
        let offsets = place_labels(&anchors, &sizes, &anchors, area.clone());
        let boxes: Vec<[i32; 4]> = (0..4)
            .map(|i| rect(anchors[i], sizes[i], offsets[i]))
            .collect();
        for (i, b) in boxes.iter().enumerate() {
            assert!(
                b[0] >= 0 && b[2] <= 400 && b[1] >= 0 && b[3] <= 300,
                "label {i} at {b:?} leaves the plot"
            );
            for (j, c) in boxes.iter().enumerate().skip(i + 1) {
                let apart = b[2] <= c[0] || c[2] <= b[0] || b[3] <= c[1] || c[3] <= b[1];
                assert!(apart, "labels {i} {b:?} and {j} {c:?} overlap");
            }
            for (k, m) in anchors.iter().enumerate() {
                let r = MARKER_RADIUS;
                let clear =
                    b[2] <= m.0 - r || m.0 + r <= b[0] || b[3] <= m.1 - r || m.1 + r <= b[1];
                assert!(clear, "label {i} {b:?} covers marker {k}");
            }
        }
        // Where there is room, a label sits to the right of its point and above it.
        assert_eq!(offsets[0], (MARKER_RADIUS + 3, -14 - MARKER_RADIUS - 3 + 4));
        // At the right edge it goes to the left.
        assert!(offsets[2].0 < 0);
    }

    #[test]
    fn a_label_larger_than_the_room_beside_its_point_takes_the_default_place() {
        let offsets = place_labels(&[(25, 20)], &[(40, 30)], &[(25, 20)], (0..50, 0..40));
        let gap = MARKER_RADIUS + 3;
        assert_eq!(offsets, vec![(gap, -30 - gap + 4)]);
    }
}
