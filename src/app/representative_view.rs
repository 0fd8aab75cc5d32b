//! The "Representative surface" window: for the selected surface and the scene's geometry, the
//! gloss and its dispersion against the window size at the native and coarser steps, computed in
//! the background, with the representative window and step marked. A study whose surface or
//! geometry changes while it runs is cancelled (its answer would describe another scene).

use super::background::KeyedJob;
use super::file_jobs::{StudyExport, StudyResult};
use crate::study::representative::{
    representative_study, RepresentativeOptions, RepresentativeReport,
};
use crate::surface::HeightMap;
use crate::trace::TraceConfig;
use eframe::egui;
use egui_plot::{Legend, Line, Plot, PlotPoints, Points, VLine};
use std::sync::Arc;

/// What the study was run on: a change of any of it cancels or outdates the study.
#[derive(Debug, Clone, PartialEq)]
pub struct RepresentativeKey {
    pub surface_id: u64,
    pub config: TraceConfig,
}

#[derive(Default)]
pub struct RepresentativeView {
    pub open: bool,
    study: KeyedJob<RepresentativeKey, RepresentativeReport>,
    /// Relative tolerance of the study.
    pub tolerance: f64,
    /// The window side drawn on the 3D view's map (with the lamp spot the study fits to it).
    pub shown_window_m: Option<f64>,
}

/// The label before the window sizes that show a window in the 3D view.
pub const SHOW_WINDOW_LABEL: &str = "Show in the 3D view:";

impl RepresentativeView {
    /// Starts the study of `map` traced with `config` (its rays per window); a running one is
    /// cancelled.
    pub fn start(&mut self, ctx: &egui::Context, key: RepresentativeKey, map: Arc<HeightMap>) {
        let tolerance = if self.tolerance > 0.0 {
            self.tolerance
        } else {
            0.05
        };
        let options = RepresentativeOptions {
            config: key.config.clone(),
            tolerance,
            ..RepresentativeOptions::default()
        };
        self.study.start(ctx, key, move |progress| {
            representative_study(std::slice::from_ref(&*map), &options, &|done, total| {
                progress.report(done, total)
            })
            .map_err(|e| e.to_string())
        });
    }

    pub fn is_running(&self) -> bool {
        self.study.is_running()
    }

    /// The last report and the inputs it was made for.
    pub fn report(&self) -> Option<(RepresentativeKey, Arc<RepresentativeReport>)> {
        self.study.answer.clone()
    }

    pub fn result(&self) -> Option<StudyResult> {
        self.study
            .answer
            .as_ref()
            .map(|(_, r)| StudyResult::Representative(r.clone()))
    }

    /// Draws the window for the selected surface (`current`: its key and map, None when nothing
    /// loaded is selected); returns an export to run.
    pub fn ui(
        &mut self,
        ctx: &egui::Context,
        current: Option<(RepresentativeKey, Arc<HeightMap>, String)>,
    ) -> Option<StudyExport> {
        self.study.poll(current.as_ref().map(|c| &c.0));
        if self.tolerance <= 0.0 {
            self.tolerance = 0.05;
        }
        let mut export = None;
        let mut open = self.open;
        egui::Window::new("Representative surface")
            .open(&mut open)
            .default_size([720.0, 560.0])
            .vscroll(true)
            .show(ctx, |ui| export = self.contents(ui, current));
        self.open = open;
        export
    }

    fn contents(
        &mut self,
        ui: &mut egui::Ui,
        current: Option<(RepresentativeKey, Arc<HeightMap>, String)>,
    ) -> Option<StudyExport> {
        ui.label(
            "The selected surface tiled into windows of decreasing size, each traced with a lamp \
             that fits it, at the native step and 2 and 4 times coarser: the smallest window and \
             the coarsest step that still give the whole map's gloss.",
        );
        let mut export = None;
        ui.horizontal(|ui| {
            ui.label("Tolerance");
            ui.add(
                egui::DragValue::new(&mut self.tolerance)
                    .range(0.005..=0.5)
                    .speed(0.005)
                    .fixed_decimals(3),
            );
            match &current {
                Some((key, map, name)) => {
                    if ui
                        .button("Run")
                        .on_hover_text(format!(
                            "{name}: {} rays per window at {:.1}°",
                            key.config.rays,
                            key.config.lamp.theta.to_degrees()
                        ))
                        .clicked()
                    {
                        self.start(ui.ctx(), key.clone(), map.clone());
                    }
                }
                None => {
                    ui.label("select a loaded surface to study");
                }
            }
        });
        self.study.status_ui(ui, "window sizes and steps");
        let Some((key, report)) = self.report() else {
            return export;
        };
        if current.as_ref().map(|c| &c.0) != Some(&key) {
            ui.colored_label(
                ui.visuals().warn_fg_color,
                "for another surface or geometry: run again for the current one",
            );
        }
        ui.label(report.answer());
        for line in &report.summary {
            ui.label(format!("• {line}"));
        }
        ui.horizontal(|ui| {
            if ui.button("Export rows (CSV)…").clicked() {
                export = Some(StudyExport::TablesCsv);
            }
            if ui.button("Export chart (PNG)…").clicked() {
                export = Some(StudyExport::ChartPng);
            }
        });
        convergence_plot(ui, &report);
        self.window_picker_ui(ui, &report);
        export
    }

    /// A button per window size: a click draws that window and the lamp spot fitted to it on the
    /// 3D view's map (a second click takes it away).
    fn window_picker_ui(&mut self, ui: &mut egui::Ui, report: &RepresentativeReport) {
        let mut sizes: Vec<f64> = report.windows.iter().map(|r| r.window_size_m).collect();
        sizes.sort_by(|a, b| b.total_cmp(a));
        sizes.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
        ui.horizontal_wrapped(|ui| {
            ui.label(SHOW_WINDOW_LABEL).on_hover_text(
                "Draws the window (magenta square at the map's centre) and the spot of the lamp \
                 the study fits to it on the map in the 3D view.",
            );
            for size in sizes {
                let shown = self
                    .shown_window_m
                    .is_some_and(|w| (w - size).abs() <= 1e-9 * size);
                let representative = report
                    .representative_window_m
                    .is_some_and(|w| (w - size).abs() <= 1e-9 * size);
                let text = format!(
                    "{}{}",
                    crate::surface::format_length(size),
                    if representative {
                        " (representative)"
                    } else {
                        ""
                    }
                );
                if ui.selectable_label(shown, text).clicked() {
                    self.shown_window_m = (!shown).then_some(size);
                }
            }
        });
    }
}

/// Dispersion against window size (log10 of the side in µm), one line per step, the tolerance and
/// the representative window marked.
fn convergence_plot(ui: &mut egui::Ui, report: &RepresentativeReport) {
    let mut steps: Vec<usize> = report.windows.iter().map(|r| r.decimation).collect();
    steps.sort_unstable();
    steps.dedup();
    let log_um = |metres: f64| (metres * 1e6).log10();
    Plot::new("representative-convergence")
        .height(300.0)
        .legend(Legend::default())
        .x_axis_label("window side (µm, log)")
        .y_axis_label("gloss dispersion (std / mean)")
        .x_axis_formatter(|mark, _| format!("{:.1}", 10f64.powf(mark.value)))
        .show(ui, |plot| {
            for step in steps {
                let mut rows: Vec<_> = report
                    .windows
                    .iter()
                    .filter(|r| r.decimation == step && r.count >= 2)
                    .collect();
                rows.sort_by(|a, b| a.window_size_m.total_cmp(&b.window_size_m));
                let points: Vec<[f64; 2]> = rows
                    .iter()
                    .map(|r| [log_um(r.window_size_m), r.gloss_dispersion])
                    .collect();
                let name = format!("step x{step}");
                plot.line(Line::new(name.clone(), PlotPoints::new(points.clone())));
                plot.points(Points::new(name, PlotPoints::new(points)).radius(3.0));
            }
            let sizes: Vec<f64> = report
                .windows
                .iter()
                .map(|r| log_um(r.window_size_m))
                .collect();
            let (lo, hi) = sizes
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            if lo.is_finite() {
                plot.line(Line::new(
                    "tolerance",
                    PlotPoints::new(vec![[lo, report.tolerance], [hi, report.tolerance]]),
                ));
            }
            if let Some(w) = report.representative_window_m {
                plot.vline(VLine::new("representative window", log_um(w)));
            }
        });
}
