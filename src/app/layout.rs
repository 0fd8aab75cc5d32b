//! The window: menu bar, controls on the left, surfaces on the right, the 3D view above the
//! indicatrix plot in the centre; file dialogs and drag-and-drop.

use super::controls::controls_ui;
use super::dialogs::{open_request, save_request, DialogPurpose};
use super::gonio_app::GonioApp;
use super::plots::plots_ui;
use super::state::SurfaceSource;
use super::surface_panel::{surface_details_ui, surface_list_ui};
use crate::study::MAGNIFICATIONS;
use crate::surface::synthesis::PaperGrade;
use eframe::egui;
use std::path::PathBuf;

/// A "save as" entry of the File menu.
struct SaveDialog {
    label: &'static str,
    purpose: DialogPurpose,
    title: &'static str,
    file_name: &'static str,
}

/// Also asked from the plot toolbar.
const EXPORT_PLOT_PNG: SaveDialog = SaveDialog {
    label: "Export plot as PNG…",
    purpose: DialogPurpose::ExportPlotPng,
    title: "Export the indicatrix plot",
    file_name: "indicatrix.png",
};

/// The File menu's save entries, in menu order.
const SAVE_DIALOGS: [SaveDialog; 5] = [
    SaveDialog {
        label: "Save scene…",
        purpose: DialogPurpose::SaveScene,
        title: "Save the scene",
        file_name: "scene.json",
    },
    SaveDialog {
        label: "Export indicatrix CSV…",
        purpose: DialogPurpose::ExportIndicatrixCsv,
        title: "Export the indicatrix",
        file_name: "indicatrix.csv",
    },
    SaveDialog {
        label: "Export BRDF CSV…",
        purpose: DialogPurpose::ExportBrdfCsv,
        title: "Export the BRDF of the exit hemisphere",
        file_name: "brdf.csv",
    },
    EXPORT_PLOT_PNG,
    SaveDialog {
        label: "Save screenshot…",
        purpose: DialogPurpose::SaveScreenshot,
        title: "Save a screenshot",
        file_name: "gonio.png",
    },
];

impl GonioApp {
    fn menu_ui(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                // One file dialog at a time: the others wait until it closes.
                let free = !self.is_dialog_open();
                if ui
                    .add_enabled(free, egui::Button::new("Open height map…"))
                    .clicked()
                {
                    self.ask(open_request(
                        DialogPurpose::OpenSurface,
                        "Open a height map",
                        "height maps",
                        &crate::formats::height_map_extensions(),
                    ));
                }
                ui.menu_button("Add synthetic grade", |ui| {
                    for grade in PaperGrade::ALL {
                        ui.menu_button(
                            format!("{} — {}", grade.name(), grade.description()),
                            |ui| {
                                for (index, objective) in MAGNIFICATIONS.iter().enumerate() {
                                    if ui.button(objective.label).clicked() {
                                        self.add_synthetic(SurfaceSource::paper_field(
                                            grade, index,
                                        ));
                                    }
                                }
                            },
                        );
                    }
                });
                if ui
                    .add_enabled(free, egui::Button::new("Open measured curve (CSV)…"))
                    .clicked()
                {
                    self.ask(open_request(
                        DialogPurpose::OpenCurve,
                        "Open a measured indicatrix",
                        "CSV angle_deg,value",
                        &["csv", "txt"],
                    ));
                }
                ui.menu_button("Recent", |ui| {
                    let recent = self.view.recent_files.clone();
                    if recent.is_empty() {
                        ui.label("(none)");
                    }
                    for path in recent {
                        if ui.button(path.display().to_string()).clicked() {
                            self.open_any(&path);
                        }
                    }
                });
                ui.separator();
                if ui
                    .add_enabled(free, egui::Button::new("Open scene…"))
                    .clicked()
                {
                    self.ask(open_request(
                        DialogPurpose::OpenScene,
                        "Open a scene",
                        "scene",
                        &["json"],
                    ));
                }
                for save in &SAVE_DIALOGS {
                    if ui
                        .add_enabled(free, egui::Button::new(save.label))
                        .clicked()
                    {
                        self.ask_save(save);
                    }
                }
                ui.separator();
                if ui
                    .button(format!("{}…", super::command_view::COMMAND_WINDOW_TITLE))
                    .on_hover_text("The gonio trace commands that trace this scene, to copy")
                    .clicked()
                {
                    self.command_view.open = true;
                }
            });
            self.studies_menu_ui(ui);
            ui.separator();
            let loading = self
                .surfaces
                .iter()
                .find(|s| matches!(s.status, super::gonio_app::SlotStatus::Loading));
            if let Some(slot) = loading {
                ui.label("loading");
                super::surface_panel::load_progress_ui(ui, slot.load_progress.as_ref());
            } else if self.runtime.dialogs.is_open() {
                ui.label("a file dialog is open");
            } else if self.runtime.files.as_ref().is_some_and(|f| f.pending() > 0) {
                ui.spinner();
                ui.label("reading or writing a file…");
            } else if self.is_busy() {
                ui.spinner();
                ui.label("tracing…");
            } else {
                ui.label("ready");
            }
        });
    }

    /// Asks where to save a file named like `save.file_name` (its extension is the filter).
    fn ask_save(&mut self, save: &SaveDialog) {
        let extension = save.file_name.rsplit('.').next().unwrap_or_default();
        self.ask(save_request(
            save.purpose,
            save.title,
            save.file_name,
            extension,
        ));
    }

    fn ask_export_plot_png(&mut self) {
        self.ask_save(&EXPORT_PLOT_PNG);
    }

    fn handle_dropped_files(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        for path in dropped {
            self.open_any(&path);
        }
    }

    /// One frame of the whole window.
    pub(crate) fn frame_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.now = ctx.input(|i| i.time);
        self.handle_dropped_files(&ctx);
        self.pump();

        egui::Panel::top("menu").show(ui, |ui| self.menu_ui(ui));
        egui::Panel::left("controls")
            .resizable(true)
            .default_size(310.0)
            .show(ui, |ui| {
                let said = egui::ScrollArea::vertical()
                    .show(ui, |ui| controls_ui(ui, &mut self.scene))
                    .inner;
                if let Some(said) = said {
                    self.notifications.info(said, self.now);
                }
            });
        egui::Panel::right("surfaces")
            .resizable(true)
            .default_size(340.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    let actions = surface_list_ui(
                        ui,
                        &mut self.surfaces,
                        &mut self.curves,
                        &mut self.solo,
                        &mut self.selected,
                    );
                    if let Some(id) = actions.remove_surface {
                        self.remove_surface(id);
                    }
                    if let Some(id) = actions.remove_curve {
                        self.remove_curve(id);
                    }
                    if let Some(slot) = self
                        .selected
                        .and_then(|id| self.surfaces.iter_mut().find(|s| s.id == id))
                    {
                        surface_details_ui(ui, slot, &self.scene);
                    }
                });
            });
        let central = egui::CentralPanel::default().show(ui, |ui| {
            let height = (ui.available_height() * 0.42).max(200.0);
            // The toasts go over the 3D view's lower right: never over a number or a control.
            let toasts_over = self.view3d_ui(ui, height);
            ui.separator();
            let solo = self.solo;
            let shown = |s: &super::gonio_app::SurfaceSlot| match solo {
                Some(id) => s.id == id,
                None => s.entry.visible,
            };
            let output = plots_ui(
                ui,
                &self.scene,
                &mut self.view,
                &self.surfaces,
                &self.curves,
                &shown,
            );
            self.frame_cache.plot_rect = output.plot_rect;
            self.frame_cache.plot_y_label = output.y_label;
            if let Some(index) = output.set_reference {
                self.set_reference(index);
            }
            if output.export_png {
                self.ask_export_plot_png();
            }
            toasts_over
        });
        self.study_windows_ui(&ctx);
        self.path_prompt_ui(&ctx);
        self.notifications.show(&ctx, Some(central.inner));
        self.pump();
        if self.is_busy() {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
        let busy = self.is_busy();
        let mut finished = None;
        if let Some(task) = &mut self.screenshot {
            task.update(&ctx, busy);
            finished = task.take_finished();
        }
        if let Some(outcome) = finished {
            match outcome {
                Ok(path) => self
                    .notifications
                    .info(format!("saved {}", path.display()), self.now),
                Err(e) => self.notifications.error(e, self.now),
            }
            self.screenshot = None;
        }
    }
}
