//! The window: menu bar, controls on the left, surfaces on the right, the 3D view above the
//! indicatrix plot in the centre; file dialogs and drag-and-drop.

use super::controls::controls_ui;
use super::gonio_app::GonioApp;
use super::plots::plots_ui;
use super::state::SurfaceSource;
use super::surface_panel::{surface_details_ui, surface_list_ui};
use crate::study::MAGNIFICATIONS;
use crate::surface::synthesis::PaperGrade;
use eframe::egui;
use std::path::PathBuf;

const HEIGHT_MAP_EXTENSIONS: [&str; 12] = [
    "al3d", "x3p", "sur", "sdf", "gwy", "txt", "asc", "csv", "xyz", "png", "tif", "tiff",
];

fn pick_file(title: &str, filters: &[(&str, &[&str])]) -> Option<PathBuf> {
    let mut dialog = rfd::FileDialog::new().set_title(title);
    for (name, extensions) in filters {
        dialog = dialog.add_filter(*name, extensions);
    }
    dialog.pick_file()
}

fn save_file(title: &str, name: &str, extension: &str) -> Option<PathBuf> {
    rfd::FileDialog::new()
        .set_title(title)
        .set_file_name(name)
        .add_filter(extension, &[extension])
        .save_file()
}

impl GonioApp {
    fn menu_ui(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open height map…").clicked() {
                    if let Some(path) = pick_file(
                        "Open a height map",
                        &[("height maps", &HEIGHT_MAP_EXTENSIONS)],
                    ) {
                        self.open_surface(path);
                    }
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
                if ui.button("Open measured curve (CSV)…").clicked() {
                    if let Some(path) = pick_file(
                        "Open a measured indicatrix",
                        &[("CSV angle_deg,value", &["csv", "txt"])],
                    ) {
                        self.open_curve(path);
                    }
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
                if ui.button("Open scene…").clicked() {
                    if let Some(path) = pick_file("Open a scene", &[("scene", &["json"])]) {
                        self.open_scene(&path);
                    }
                }
                if ui.button("Save scene…").clicked() {
                    if let Some(path) = save_file("Save the scene", "scene.json", "json") {
                        let _ = self.save_scene(&path);
                    }
                }
                if ui.button("Export indicatrix CSV…").clicked() {
                    if let Some(path) = save_file("Export the indicatrix", "indicatrix.csv", "csv")
                    {
                        let _ = self.export_indicatrix(&path);
                    }
                }
                if ui.button("Export plot as PNG…").clicked() {
                    self.ask_export_plot_png();
                }
                if ui.button("Save screenshot…").clicked() {
                    if let Some(path) = save_file("Save a screenshot", "gonio.png", "png") {
                        self.save_screenshot(path);
                    }
                }
            });
            ui.separator();
            let loading = self
                .surfaces
                .iter()
                .find(|s| matches!(s.status, super::gonio_app::SlotStatus::Loading));
            if let Some(slot) = loading {
                ui.label("loading");
                super::surface_panel::load_progress_ui(ui, slot.load_progress.as_ref());
            } else if self.files.as_ref().is_some_and(|f| f.pending() > 0) {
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

    fn ask_export_plot_png(&mut self) {
        if let Some(path) = save_file("Export the indicatrix plot", "indicatrix.png", "png") {
            let _ = self.export_plot_png(path);
        }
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
                egui::ScrollArea::vertical().show(ui, |ui| controls_ui(ui, &mut self.scene));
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
                        .and_then(|id| self.surfaces.iter().find(|s| s.id == id))
                    {
                        surface_details_ui(ui, slot, &self.scene);
                    }
                });
            });
        egui::CentralPanel::default().show(ui, |ui| {
            let height = (ui.available_height() * 0.42).max(200.0);
            self.view3d_ui(ui, height);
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
            self.plot_rect = output.plot_rect;
            if let Some(index) = output.set_reference {
                self.set_reference(index);
            }
            if output.export_png {
                self.ask_export_plot_png();
            }
        });
        self.notifications.show(&ctx);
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

impl eframe::App for GonioApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frame_ui(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.persist(storage);
    }
}
