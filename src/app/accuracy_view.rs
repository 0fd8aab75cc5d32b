//! The "Speed vs accuracy" window: `gonio accuracy` for the selected surface and the scene's
//! geometry, run in the background, charted as error against time (log-log) with the scene's own
//! setting marked; clicking a point (or its row's Apply) sets the scene to it. A study whose
//! surface or geometry changes while it runs is cancelled.

use super::background::KeyedJob;
use super::representative_view::RepresentativeKey;
use crate::study::model_choice::ModelChoice;
use crate::study::speed_accuracy::{
    planned_traces, speed_accuracy, AccuracyOptions, AccuracyPoint, AccuracyReport,
};
use crate::surface::HeightMap;
use eframe::egui;
use egui_plot::{Legend, MarkerShape, Plot, PlotPoints, Points};
use std::sync::Arc;

/// A change of the scene a point stands for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SettingChange {
    /// The tracer with this many rays (and the scene's bounce limit).
    Rays(usize),
    /// The tracer with this bounce limit and this many rays.
    BounceLimit { limit: u32, rays: usize },
    /// An analytic model answering beside the trace.
    Model(ModelChoice),
    /// The Auto model at this precision, beside the trace.
    Auto { precision: f64 },
}

impl SettingChange {
    /// The scene change of `point`, when it is one the scene has (a decimated map, the receptor's
    /// step, the lamp's sampling and the thread count are not scene settings).
    pub fn of(point: &AccuracyPoint) -> Option<SettingChange> {
        let rays = point.rays as usize;
        match point.method.as_str() {
            "trace" => Some(SettingChange::Rays(rays)),
            "single_scatter" | "bounce_limited" => point
                .setting
                .strip_prefix("limit ")
                .and_then(|limit| limit.parse().ok())
                .map(|limit| SettingChange::BounceLimit { limit, rays }),
            "facet_model" => Some(SettingChange::Model(ModelChoice::Facet)),
            "fresnel" => Some(SettingChange::Model(ModelChoice::Fresnel)),
            "auto" => point
                .setting
                .strip_prefix("precision ")
                .and_then(|rest| rest.split(" %").next())
                .and_then(|percent| percent.parse::<f64>().ok())
                .map(|percent| SettingChange::Auto {
                    precision: percent / 100.0,
                }),
            _ => None,
        }
    }
}

/// The options the window runs: lighter than the command line's (a 1 M-ray reference, three
/// seeds, one repetition), with the scene's own ray count among the tracer's points.
pub fn app_options(scene_rays: usize) -> AccuracyOptions {
    let mut ray_counts = vec![1_000, 3_000, 10_000, 30_000, 100_000, 300_000, scene_rays];
    ray_counts.sort_unstable();
    ray_counts.dedup();
    AccuracyOptions {
        reference_rays: 1_000_000,
        ray_counts,
        setting_rays: 50_000,
        seeds: 3,
        repeat: 1,
        decimations: vec![2, 4],
        bounce_limits: vec![1, 2, 3],
        receptor_steps_deg: vec![2.0],
        auto_precisions: vec![0.1, 0.03],
    }
}

#[derive(Default)]
pub struct AccuracyView {
    pub open: bool,
    study: KeyedJob<RepresentativeKey, AccuracyReport>,
}

impl AccuracyView {
    /// Starts the study of `map` in the set-up of `key`; a running one is cancelled.
    pub fn start(&mut self, ctx: &egui::Context, key: RepresentativeKey, map: Arc<HeightMap>) {
        let config = key.config.clone();
        let options = app_options(config.rays);
        let total = planned_traces(&options);
        self.study.start(ctx, key, move |progress| {
            speed_accuracy(&map, &config, &options, &mut |done| {
                progress.report(done, total)
            })
            .map_err(|e| e.to_string())
        });
    }

    pub fn is_running(&self) -> bool {
        self.study.is_running()
    }

    /// The last report and the inputs it was made for.
    pub fn report(&self) -> Option<(RepresentativeKey, Arc<AccuracyReport>)> {
        self.study.answer.clone()
    }

    /// Draws the window for the selected surface (`current`: its key and map, None when nothing
    /// loaded is selected); returns the scene change a click asked for.
    pub fn ui(
        &mut self,
        ctx: &egui::Context,
        current: Option<(RepresentativeKey, Arc<HeightMap>, String)>,
    ) -> Option<SettingChange> {
        self.study.poll(current.as_ref().map(|c| &c.0));
        let mut change = None;
        let mut open = self.open;
        egui::Window::new("Speed vs accuracy")
            .open(&mut open)
            .default_size([760.0, 860.0])
            .vscroll(true)
            .show(ctx, |ui| change = self.contents(ui, current));
        self.open = open;
        change
    }

    fn contents(
        &mut self,
        ui: &mut egui::Ui,
        current: Option<(RepresentativeKey, Arc<HeightMap>, String)>,
    ) -> Option<SettingChange> {
        ui.label(
            "Every way to get this surface's gloss in the scene's geometry, timed and compared \
             with a long full trace (1 M rays): the tracer at several ray counts, bounce limits, \
             decimated maps, the facet model and the flat surface. Click a point, or Apply, to set \
             the scene to it.",
        );
        ui.horizontal(|ui| match &current {
            Some((key, map, name)) => {
                if ui
                    .button("Run")
                    .on_hover_text(format!(
                        "{name} at {:.1}°, the scene's {} rays among the points",
                        key.config.lamp.theta.to_degrees(),
                        key.config.rays
                    ))
                    .clicked()
                {
                    self.start(ui.ctx(), key.clone(), map.clone());
                }
            }
            None => {
                ui.label("select a loaded surface to study");
            }
        });
        self.study.status_ui(ui, "traces");
        let (key, report) = self.report()?;
        let current_key = current.as_ref().map(|c| &c.0);
        if current_key != Some(&key) {
            ui.colored_label(
                ui.visuals().warn_fg_color,
                "for another surface or geometry: run again for the current one",
            );
        }
        ui.label(format!(
            "reference: {} rays, gloss {:.5} (± {:.2} %), {:.2} s on {} ({} threads)",
            report.reference.rays,
            report.reference.gloss,
            report.reference.relative_standard_error * 100.0,
            report.reference.time_s,
            report.machine.cpu,
            report.machine.threads
        ));
        let scene_rays = current_key.map_or(key.config.rays, |k| k.config.rays);
        let is_current =
            |point: &AccuracyPoint| point.method == "trace" && point.rays as usize == scene_rays;
        let mut change = chart(ui, &report, &is_current);
        egui::Grid::new("accuracy-points")
            .striped(true)
            .num_columns(6)
            .show(ui, |ui| {
                for header in ["method", "setting", "time (ms)", "gloss error", "front", ""] {
                    ui.strong(header);
                }
                ui.end_row();
                for point in &report.points {
                    let current = is_current(point);
                    let method = if current {
                        format!("{} (current)", point.method)
                    } else {
                        point.method.clone()
                    };
                    ui.label(method);
                    ui.label(&point.setting);
                    ui.label(format!("{:.3}", point.time_s * 1e3));
                    ui.label(format!("{:.2e}", point.gloss_error));
                    ui.label(if point.pareto { "yes" } else { "" });
                    match SettingChange::of(point) {
                        Some(setting) => {
                            if ui
                                .button(format!("Apply {}", point.setting))
                                .on_hover_text("set the scene to this point's setting")
                                .clicked()
                            {
                                change = Some(setting);
                            }
                        }
                        None => {
                            ui.label("").on_hover_text("not a setting of the scene");
                        }
                    }
                    ui.end_row();
                }
            });
        change
    }
}

/// log10(gloss error) against log10(time, ms), one marker shape per method, the Pareto front
/// joined, the current setting ringed; returns the setting of a clicked point.
fn chart(
    ui: &mut egui::Ui,
    report: &AccuracyReport,
    is_current: &dyn Fn(&AccuracyPoint) -> bool,
) -> Option<SettingChange> {
    let position = |p: &AccuracyPoint| {
        [
            (p.time_s.max(1e-9) * 1e3).log10(),
            p.gloss_error.max(1e-9).log10(),
        ]
    };
    let mut methods: Vec<&str> = report.points.iter().map(|p| p.method.as_str()).collect();
    methods.dedup();
    let shapes = [
        MarkerShape::Circle,
        MarkerShape::Square,
        MarkerShape::Diamond,
        MarkerShape::Up,
        MarkerShape::Down,
        MarkerShape::Cross,
        MarkerShape::Plus,
        MarkerShape::Asterisk,
        MarkerShape::Left,
        MarkerShape::Right,
    ];
    let response = Plot::new("speed-accuracy")
        .height(260.0)
        .legend(Legend::default())
        .x_axis_label("time per answer (ms, log)")
        .y_axis_label("relative gloss error (log)")
        .x_axis_formatter(|mark, _| format!("{:.3}", 10f64.powf(mark.value)))
        .y_axis_formatter(|mark, _| format!("{:.0e}", 10f64.powf(mark.value)))
        .show(ui, |plot| {
            for (k, method) in methods.iter().enumerate() {
                let points: Vec<[f64; 2]> = report
                    .points
                    .iter()
                    .filter(|p| p.method == *method)
                    .map(position)
                    .collect();
                plot.points(
                    Points::new(method.to_string(), PlotPoints::new(points))
                        .shape(shapes[k % shapes.len()])
                        .radius(4.0),
                );
            }
            let mut front: Vec<[f64; 2]> = report
                .points
                .iter()
                .filter(|p| p.pareto)
                .map(position)
                .collect();
            front.sort_by(|a, b| a[0].total_cmp(&b[0]));
            plot.line(egui_plot::Line::new("Pareto front", PlotPoints::new(front)));
            let current: Vec<[f64; 2]> = report
                .points
                .iter()
                .filter(|p| is_current(p))
                .map(position)
                .collect();
            plot.points(
                Points::new("current setting", PlotPoints::new(current))
                    .shape(MarkerShape::Circle)
                    .filled(false)
                    .radius(9.0),
            );
            plot.pointer_coordinate()
        });
    if !response.response.clicked() {
        return None;
    }
    let pointer = response.inner?;
    // The nearest point in screen space, if it is within a few pixels.
    let transform = response.transform;
    let at = transform.position_from_point(&pointer);
    report
        .points
        .iter()
        .filter_map(|p| {
            let [x, y] = position(p);
            let screen = transform.position_from_point(&egui_plot::PlotPoint::new(x, y));
            Some((screen.distance(at), SettingChange::of(p)?))
        })
        .filter(|(distance, _)| *distance <= 8.0)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, change)| change)
}
