//! The "Where methods fail" window: `gonio stability --quick` in the background, on synthetic maps
//! or on the selected surface, with the scene's wavelength, aperture and index; one sweep at a time
//! is charted (every method's gloss against the swept parameter) with its summary, the verdict
//! changes and the points that could not be computed. A run whose inputs change is cancelled.

use super::background::KeyedJob;
use crate::study::stability::{
    planned_points, stability, StabilityInput, StabilityOptions, StabilityReport, Sweep,
};
use crate::surface::HeightMap;
use eframe::egui;
use egui_plot::{Legend, Line, Plot, PlotPoints, Points};
use std::sync::Arc;

/// What a run was made for: a change of any of it cancels or outdates the run.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityKey {
    /// The surface swept (None: synthetic maps).
    pub surface_id: Option<u64>,
    pub wavelength_nm: f64,
    pub aperture_deg: f64,
    pub n: f64,
}

#[derive(Default)]
pub struct StabilityView {
    pub open: bool,
    /// Run on the selected surface instead of synthetic maps.
    pub on_selected: bool,
    /// The sweep shown.
    pub sweep: usize,
    study: KeyedJob<StabilityKey, StabilityReport>,
}

impl StabilityView {
    /// Starts the quick sweeps for `key` (on `map` when given); a running one is cancelled.
    pub fn start(
        &mut self,
        ctx: &egui::Context,
        key: StabilityKey,
        map: Option<(Arc<HeightMap>, String)>,
    ) {
        let options = StabilityOptions {
            wavelength_m: key.wavelength_nm * 1e-9,
            aperture_deg: key.aperture_deg,
            n: key.n,
            ..StabilityOptions::quick()
        };
        self.study.start(ctx, key, move |progress| {
            let input = map.as_ref().map(|(map, name)| StabilityInput {
                map,
                name: name.clone(),
            });
            let total = planned_points(&options, input.as_ref().map(|i| i.map));
            stability(input.as_ref(), &options, &mut |done| {
                progress.report(done, total)
            })
            .map_err(|e| e.to_string())
        });
    }

    pub fn is_running(&self) -> bool {
        self.study.is_running()
    }

    /// The last report and the inputs it was made for.
    pub fn report(&self) -> Option<(StabilityKey, Arc<StabilityReport>)> {
        self.study.answer.clone()
    }

    /// Draws the window. `scene` is the key of the scene's wavelength, aperture and index (its
    /// `surface_id` unset); `selected` the selected loaded surface (id, map, name).
    pub fn ui(
        &mut self,
        ctx: &egui::Context,
        scene: StabilityKey,
        selected: Option<(u64, Arc<HeightMap>, String)>,
    ) {
        let current = StabilityKey {
            surface_id: if self.on_selected {
                selected.as_ref().map(|(id, _, _)| *id)
            } else {
                None
            },
            ..scene
        };
        self.study.poll(Some(&current));
        let mut open = self.open;
        egui::Window::new("Where methods fail")
            .open(&mut open)
            .default_size([760.0, 700.0])
            .vscroll(true)
            .show(ctx, |ui| self.contents(ui, current, selected));
        self.open = open;
    }

    fn contents(
        &mut self,
        ui: &mut egui::Ui,
        current: StabilityKey,
        selected: Option<(u64, Arc<HeightMap>, String)>,
    ) {
        ui.label(
            "Six sweeps push one parameter past the limits of each method (incidence, rms slope, \
             Sq/λ, spot over map, masked points, map size) and give every method's gloss, its \
             error and the validity verdicts at each point (the quick run of `gonio stability`).",
        );
        ui.horizontal(|ui| {
            ui.checkbox(&mut self.on_selected, "on the selected surface")
                .on_hover_text(
                    "Off: synthetic Gaussian maps. On: the sweeps that can run on a map use the \
                     selected surface; the slope and Sq/λ sweeps scale it.",
                );
            let ready = !self.on_selected || selected.is_some();
            if ui
                .add_enabled(ready, egui::Button::new("Run"))
                .on_hover_text(format!(
                    "λ = {:.0} nm, aperture {:.1}°, n = {:.2}",
                    current.wavelength_nm, current.aperture_deg, current.n
                ))
                .clicked()
            {
                let map = selected
                    .filter(|_| self.on_selected)
                    .map(|(_, map, name)| (map, name));
                self.start(ui.ctx(), current.clone(), map);
            }
            if !ready {
                ui.label("select a loaded surface");
            }
        });
        self.study.status_ui(ui, "points");
        let Some((key, report)) = self.report() else {
            return;
        };
        if key != current {
            ui.colored_label(
                ui.visuals().warn_fg_color,
                "for another surface or geometry: run again for the current one",
            );
        }
        if report.sweeps.is_empty() {
            return;
        }
        self.sweep = self.sweep.min(report.sweeps.len() - 1);
        egui::ComboBox::from_label("Sweep")
            .selected_text(report.sweeps[self.sweep].name.clone())
            .show_ui(ui, |ui| {
                for (index, sweep) in report.sweeps.iter().enumerate() {
                    ui.selectable_value(&mut self.sweep, index, sweep.name.clone());
                }
            });
        let sweep = &report.sweeps[self.sweep];
        ui.label(format!("{}; {}", sweep.parameter, sweep.surface));
        ui.label(&sweep.summary);
        sweep_plot(ui, sweep);
        for change in verdict_changes(sweep) {
            ui.label(format!("• {change}"));
        }
        for point in &sweep.points {
            if let Some(error) = &point.error {
                ui.colored_label(
                    ui.visuals().warn_fg_color,
                    format!("x = {}: {error}", point.x),
                );
            }
        }
    }
}

/// Where along the sweep each verdict changes, in words.
pub fn verdict_changes(sweep: &Sweep) -> Vec<String> {
    let mut changes = Vec::new();
    let mut previous: Option<(&str, [String; 3])> = None;
    for point in &sweep.points {
        let Some(verdicts) = &point.verdicts else {
            continue;
        };
        let levels = [
            format!("{:?}", verdicts.geometric_tracer.level).to_lowercase(),
            format!("{:?}", verdicts.beckmann_davies.level).to_lowercase(),
            format!("{:?}", verdicts.facet_model.level).to_lowercase(),
        ];
        if let Some((series, before)) = &previous {
            if *series == point.series {
                for (k, name) in ["geometric tracer", "Eq. 3", "facet model"]
                    .iter()
                    .enumerate()
                {
                    if before[k] != levels[k] {
                        changes.push(format!(
                            "{name}: {} to {} at x = {}",
                            before[k], levels[k], point.x
                        ));
                    }
                }
            }
        }
        previous = Some((point.series.as_str(), levels));
    }
    changes
}

/// Every method's gloss against the sweep's x (log10 of x where every x is positive).
fn sweep_plot(ui: &mut egui::Ui, sweep: &Sweep) {
    let logarithmic = sweep.points.iter().all(|p| p.x > 0.0);
    let x_of = |x: f64| if logarithmic { x.log10() } else { x };
    let mut series: Vec<&str> = sweep.points.iter().map(|p| p.series.as_str()).collect();
    series.dedup();
    type Pick = fn(&crate::study::stability::MethodValues) -> Option<f64>;
    let methods: [(&str, Pick); 5] = [
        ("tracer", |m| m.tracer),
        ("facet model", |m| m.facet_model),
        ("Eq. 3", |m| m.beckmann_davies),
        ("Fresnel", |m| m.fresnel),
        ("coherent + trace", |m| m.coherent_plus_trace),
    ];
    let mut plot = Plot::new(format!("stability-{}", sweep.name))
        .height(300.0)
        .legend(Legend::default())
        .x_axis_label(if logarithmic {
            format!("{} (log)", sweep.parameter)
        } else {
            sweep.parameter.clone()
        })
        .y_axis_label("gloss I(θ), log10");
    if logarithmic {
        plot = plot.x_axis_formatter(|mark, _| format!("{:.3}", 10f64.powf(mark.value)));
    }
    plot.show(ui, |plot| {
        for name in &series {
            for (method, pick) in methods {
                let values: Vec<[f64; 2]> = sweep
                    .points
                    .iter()
                    .filter(|p| p.series == *name)
                    .filter_map(|p| {
                        let value = pick(&p.methods)?;
                        (value > 0.0).then(|| [x_of(p.x), value.log10()])
                    })
                    .collect();
                if values.is_empty() {
                    continue;
                }
                let label = if series.len() > 1 {
                    format!("{method} ({name})")
                } else {
                    method.to_string()
                };
                plot.line(Line::new(label.clone(), PlotPoints::new(values.clone())));
                plot.points(Points::new(label, PlotPoints::new(values)).radius(2.5));
            }
        }
    });
}
