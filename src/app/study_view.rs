//! The "Grade study" window: a study of several grades (a manifest, a folder laid out as
//! GRADE/OBJECTIVE/files, or the synthetic demonstration) run in the background, shown as the
//! paper's Tables 2 and 3 with R² and the ranking per objective, and the chart of simulated
//! against measured maxima; exports go through the file thread.

use super::background::{progress_row, BackgroundJob};
use super::file_jobs::{StudyExport, StudyResult};
use crate::formats::ReadOptions;
use crate::study::demo::{demo_plan, DEMO_MAPS, DEMO_ROWS};
use crate::study::gloss::GlossStudyOptions;
use crate::study::grade_study::{run_study, StudyPlan, StudyReport};
use crate::study::manifest::{plan_from_folder, plan_from_manifest};
use eframe::egui;
use egui_plot::{Legend, Line, Plot, PlotPoints, Points};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What the window asks the app to do (file dialogs and exports belong to the app).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StudyRequest {
    /// Show the dialog that picks a manifest.
    ChooseManifest,
    /// Write the study's tables or chart (the app asks where).
    Export(StudyExport),
}

/// The window's state: not persisted (a study is run again, not restored).
#[derive(Default)]
pub struct StudyView {
    pub open: bool,
    /// A manifest or folder typed or chosen.
    pub path_text: String,
    job: Option<BackgroundJob<StudyReport>>,
    /// What the running or last study was.
    pub title: String,
    pub report: Option<Arc<StudyReport>>,
    pub error: Option<String>,
}

impl StudyView {
    /// Starts the study of a manifest (.json) or folder; a study already running is cancelled.
    pub fn start_path(&mut self, ctx: &egui::Context, path: &Path) {
        let plan = if path.is_dir() {
            plan_from_folder(path, None, GlossStudyOptions::default())
        } else {
            plan_from_manifest(path)
        };
        self.path_text = path.display().to_string();
        match plan {
            Ok(plan) => self.start(ctx, plan, path.display().to_string()),
            Err(error) => {
                self.cancel();
                self.error = Some(error.to_string());
            }
        }
    }

    /// Starts the synthetic demonstration.
    pub fn start_demo(&mut self, ctx: &egui::Context) {
        let plan = demo_plan(DEMO_MAPS, DEMO_ROWS, GlossStudyOptions::default());
        self.start(
            ctx,
            plan,
            "synthetic grades against the published goniometer values".into(),
        );
    }

    fn start(&mut self, ctx: &egui::Context, plan: StudyPlan, title: String) {
        self.cancel();
        self.error = None;
        self.title = title;
        self.job = Some(BackgroundJob::spawn(ctx, move |progress| {
            run_study(&plan, &ReadOptions::default(), &|p| {
                progress.report(p.maps_done, p.maps_total)
            })
            .map_err(|e| e.to_string())
        }));
    }

    /// Stops the running study, if any.
    pub fn cancel(&mut self) {
        if let Some(job) = self.job.take() {
            job.cancel();
        }
    }

    pub fn is_running(&self) -> bool {
        self.job.is_some()
    }

    /// Takes the answer of a finished study.
    pub fn poll(&mut self) {
        let Some(answer) = self.job.as_ref().and_then(BackgroundJob::poll) else {
            return;
        };
        self.job = None;
        match answer {
            Ok(report) => {
                self.report = Some(Arc::new(report));
                self.error = None;
            }
            Err(error) => self.error = Some(error),
        }
    }

    /// The result to export.
    pub fn result(&self) -> Option<StudyResult> {
        self.report.clone().map(StudyResult::Grades)
    }

    /// Draws the window; returns what the app must do.
    pub fn ui(&mut self, ctx: &egui::Context) -> Option<StudyRequest> {
        self.poll();
        let mut request = None;
        let mut open = self.open;
        egui::Window::new("Grade study")
            .open(&mut open)
            .default_size([760.0, 640.0])
            .vscroll(true)
            .show(ctx, |ui| request = self.contents(ui));
        self.open = open;
        request
    }

    fn contents(&mut self, ui: &mut egui::Ui) -> Option<StudyRequest> {
        let mut request = None;
        ui.label(
            "Several grades at several objectives: each map traced with the objective's lamp, \
             maxima normalised to the reference grade (Table 2), gloss dispersion over maps \
             (Table 3), and R² and the ranking against the goniometer's values.",
        );
        ui.horizontal(|ui| {
            if ui
                .button("Run the demo")
                .on_hover_text(
                    "The five synthetic grades at x5 … x100, three maps each, against the \
                     paper's published goniometer column (Vernhes et al. 2008, Table 2)",
                )
                .clicked()
            {
                self.start_demo(ui.ctx());
            }
            if ui.button("Open manifest…").clicked() {
                request = Some(StudyRequest::ChooseManifest);
            }
        });
        ui.horizontal(|ui| {
            ui.label("Manifest or folder:");
            let field = ui.add(
                egui::TextEdit::singleline(&mut self.path_text)
                    .hint_text("study.json, or DIR with DIR/GRADE/OBJECTIVE/files")
                    .desired_width(360.0),
            );
            let enter = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            if (ui.button("Run").clicked() || enter) && !self.path_text.trim().is_empty() {
                let path = PathBuf::from(self.path_text.trim());
                self.start_path(ui.ctx(), &path);
            }
        });
        if let Some(job) = &self.job {
            if progress_row(ui, job.progress(), "maps traced") {
                self.cancel();
            }
        }
        if let Some(error) = &self.error {
            ui.colored_label(ui.visuals().error_fg_color, error);
        }
        let Some(report) = self.report.clone() else {
            return request;
        };
        ui.separator();
        ui.horizontal(|ui| {
            ui.strong(if report.synthetic {
                "Synthetic grades"
            } else {
                "Grades"
            });
            ui.label(format!(
                "reference {}, {} maps at {:.0}°, {} rays each",
                report.reference_grade, report.maps_traced, report.theta_deg, report.rays_per_map
            ));
        });
        if let Some(source) = &report.measured_source {
            ui.label(format!("measured: {source}"));
        }
        if !report.skipped.is_empty() {
            ui.colored_label(
                ui.visuals().warn_fg_color,
                format!(
                    "{} map(s) could not be read and were skipped",
                    report.skipped.len()
                ),
            );
        }
        ui.horizontal(|ui| {
            if ui.button("Export tables (CSV)…").clicked() {
                request = Some(StudyRequest::Export(StudyExport::TablesCsv));
            }
            if ui.button("Export chart (PNG)…").clicked() {
                request = Some(StudyRequest::Export(StudyExport::ChartPng));
            }
        });
        tables_ui(ui, &report);
        curves_ui(ui, &report);
        agreement_plot(ui, &report);
        request
    }
}

fn number(value: Option<f64>, digits: usize) -> String {
    match value {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        _ => "–".into(),
    }
}

/// A table's header: "grade", the `extra` columns, then one column per objective.
fn header_row(ui: &mut egui::Ui, report: &StudyReport, extra: &[&str]) {
    ui.strong("grade");
    for column in extra {
        ui.strong(*column);
    }
    for m in &report.magnifications {
        ui.strong(&m.label);
    }
    ui.end_row();
}

/// Tables 2 and 3 as the paper lays them out (a row per grade, a column per objective), and the
/// agreement per objective.
fn tables_ui(ui: &mut egui::Ui, report: &StudyReport) {
    ui.heading("Table 2: maximum of the indicatrix, normalised");
    egui::Grid::new("study-table-2")
        .striped(true)
        .show(ui, |ui| {
            header_row(ui, report, &["goniometer"]);
            for (grade, measured) in &report.measured {
                ui.label(grade);
                ui.label(number(*measured, 2));
                for m in &report.magnifications {
                    ui.label(number(
                        m.grade(grade).map(|c| c.max_indicatrix_normalised),
                        3,
                    ));
                }
                ui.end_row();
            }
            ui.label("R²");
            ui.label("");
            for m in &report.magnifications {
                ui.label(number(m.r2, 3));
            }
            ui.end_row();
            ui.label("ranking");
            ui.label("");
            for m in &report.magnifications {
                ui.label(match m.ranking_matches {
                    Some(true) => "matches",
                    Some(false) => "differs",
                    None => "–",
                });
            }
            ui.end_row();
        });
    ui.heading("Table 3: dispersion of the gloss (std / mean)");
    egui::Grid::new("study-table-3")
        .striped(true)
        .show(ui, |ui| {
            header_row(ui, report, &[]);
            for grade in &report.grades {
                ui.label(grade);
                for m in &report.magnifications {
                    let cell = m.grade(grade);
                    ui.label(number(cell.map(|c| c.dispersion), 3))
                        .on_hover_text(match cell {
                            Some(c) => format!(
                                "{} maps; gloss {:.5} (95 % interval {}); Monte-Carlo share {}",
                                c.count,
                                c.gloss_mean,
                                c.gloss_mean_ci95
                                    .map(|[a, b]| format!("{a:.5} – {b:.5}"))
                                    .unwrap_or_else(|| "–".into()),
                                number(Some(c.monte_carlo_share), 2)
                            ),
                            None => "not measured at this objective".into(),
                        });
                }
                ui.end_row();
            }
        });
}

/// With measured curves: per grade and objective, the R² of the mean traced indicatrix against the
/// grade's measured curve (both normalised to their peak); the other figures on hover.
fn curves_ui(ui: &mut egui::Ui, report: &StudyReport) {
    if report.measured_curves.is_empty() {
        return;
    }
    ui.heading("Measured curves: R² of the traced indicatrix (y = x, peak-normalised)");
    egui::Grid::new("study-curve-r2")
        .striped(true)
        .show(ui, |ui| {
            header_row(ui, report, &[]);
            for (grade, _) in &report.measured_curves {
                ui.label(grade);
                for m in &report.magnifications {
                    let cell = m.grade(grade);
                    let agreement = cell.and_then(|c| c.measured_curve_agreement);
                    let hover = match (agreement, cell) {
                        (Some(a), _) => format!(
                            "{} measured points compared; rms difference {:.3}; width ratio {}; \
                             peak offset {:+.2}°",
                            a.points_used,
                            a.rms_difference,
                            number(a.width_ratio, 2),
                            a.peak_offset_deg
                        ),
                        (None, Some(c)) => c
                            .measured_curve_not_compared
                            .clone()
                            .unwrap_or_else(|| "not compared".into()),
                        (None, None) => "not traced at this objective".into(),
                    };
                    ui.label(number(agreement.and_then(|a| a.r2), 3))
                        .on_hover_text(hover);
                }
                ui.end_row();
            }
        });
}

/// Simulated against measured normalised maxima on log axes (decades labelled), one series per
/// objective, and the line y = x.
fn agreement_plot(ui: &mut egui::Ui, report: &StudyReport) {
    let series: Vec<(String, Vec<[f64; 2]>)> = report
        .magnifications
        .iter()
        .map(|m| {
            let points = m
                .grades
                .iter()
                .filter_map(|(_, c)| {
                    let measured = c.measured_max_indicatrix_normalised?;
                    let simulated = c.max_indicatrix_normalised;
                    (simulated > 0.0 && simulated.is_finite())
                        .then(|| [measured.log10(), simulated.log10()])
                })
                .collect();
            (m.label.clone(), points)
        })
        .filter(|(_, points): &(String, Vec<[f64; 2]>)| !points.is_empty())
        .collect();
    if series.is_empty() {
        ui.label("Nothing measured: no chart of simulated against measured values.");
        return;
    }
    ui.heading("Simulated against measured (log axes)");
    let decade = |mark: egui_plot::GridMark, _: &std::ops::RangeInclusive<f64>| {
        format!("{:.3}", 10f64.powf(mark.value))
    };
    Plot::new("study-agreement")
        .height(320.0)
        .data_aspect(1.0)
        .legend(Legend::default().position(egui_plot::Corner::LeftTop))
        .x_axis_label("measured (normalised)")
        .y_axis_label("simulated (normalised)")
        .x_axis_formatter(decade)
        .y_axis_formatter(decade)
        .show(ui, |plot| {
            plot.line(Line::new(
                "y = x",
                PlotPoints::new(vec![[-2.5, -2.5], [0.3, 0.3]]),
            ));
            for (label, points) in series {
                plot.points(Points::new(label, PlotPoints::new(points)).radius(4.0));
            }
        });
}
