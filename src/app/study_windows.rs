//! The app's study windows ([`super::study_view`], [`super::representative_view`],
//! [`super::accuracy_view`], [`super::stability_view`]) wired to the menu, the file dialogs, the file thread and the scene.

use super::accuracy_view::SettingChange;
use super::dialogs::{open_request, save_request, DialogPurpose};
use super::file_jobs::{FileJob, StudyExport};
use super::gonio_app::GonioApp;
use super::representative_view::RepresentativeKey;
use super::stability_view::StabilityKey;
use super::study_view::StudyRequest;
use eframe::egui;
use std::path::PathBuf;

impl GonioApp {
    /// The Studies menu: opens the four windows.
    pub(crate) fn studies_menu_ui(&mut self, ui: &mut egui::Ui) {
        ui.menu_button("Studies", |ui| {
            if ui
                .button("Grade study…")
                .on_hover_text("Tables 2 and 3 of several grades, against the goniometer")
                .clicked()
            {
                self.study_view.open = true;
            }
            if ui
                .button("Representative surface…")
                .on_hover_text(
                    "The window size and step at which the selected surface's gloss converges",
                )
                .clicked()
            {
                self.representative_view.open = true;
            }
            if ui
                .button("Speed vs accuracy…")
                .on_hover_text(
                    "Every method's gloss error against its cost for the selected surface, and \
                     the scene's setting among them",
                )
                .clicked()
            {
                self.accuracy_view.open = true;
            }
            if ui
                .button("Where methods fail…")
                .on_hover_text(
                    "Six sweeps past each method's limits, on synthetic maps or the selected \
                     surface",
                )
                .clicked()
            {
                self.stability_view.open = true;
            }
        });
    }

    /// Sets the scene to a point of the speed-accuracy chart.
    fn apply_setting(&mut self, change: SettingChange) {
        match change {
            SettingChange::Rays(rays) => {
                self.scene.rays = rays;
                self.scene.model = crate::study::model_choice::ModelChoice::Trace;
            }
            SettingChange::BounceLimit { limit, rays } => {
                self.scene.max_bounces = limit;
                self.scene.rays = rays;
            }
            SettingChange::Model(model) => self.scene.model = model,
            SettingChange::Auto { precision } => {
                self.scene.model = crate::study::model_choice::ModelChoice::Auto;
                self.scene.precision = precision;
            }
        }
    }

    /// The key and map of the selected loaded surface under the scene's geometry.
    fn representative_input(
        &self,
    ) -> Option<(
        RepresentativeKey,
        std::sync::Arc<crate::surface::HeightMap>,
        String,
    )> {
        let slot = self
            .selected
            .and_then(|id| self.surfaces.iter().find(|s| s.id == id))?;
        let loaded = slot.loaded()?;
        let config = self.scene.trace_config().ok()?;
        Some((
            RepresentativeKey {
                surface_id: slot.id,
                config,
            },
            loaded.map.clone(),
            slot.label(),
        ))
    }

    /// Draws the open study windows and runs what they ask.
    pub(crate) fn study_windows_ui(&mut self, ctx: &egui::Context) {
        if self.study_view.open || self.study_view.is_running() {
            match self.study_view.ui(ctx) {
                Some(StudyRequest::ChooseManifest) => self.ask(open_request(
                    DialogPurpose::OpenStudyManifest,
                    "Open a study manifest",
                    "study manifest",
                    &["json"],
                )),
                Some(StudyRequest::Export(what)) => self.ask_study_export(true, what),
                None => {}
            }
        }
        if self.representative_view.open || self.representative_view.is_running() {
            let current = self.representative_input();
            if let Some(what) = self.representative_view.ui(ctx, current) {
                self.ask_study_export(false, what);
            }
        }
        if self.accuracy_view.open || self.accuracy_view.is_running() {
            let current = self.representative_input();
            if let Some(change) = self.accuracy_view.ui(ctx, current) {
                self.apply_setting(change);
            }
        }
        if self.stability_view.open || self.stability_view.is_running() {
            let scene = StabilityKey {
                surface_id: None,
                wavelength_nm: self.scene.wavelength_nm,
                aperture_deg: self.scene.aperture_deg,
                n: self.scene.index_n,
            };
            let selected = self
                .selected
                .and_then(|id| self.surfaces.iter().find(|s| s.id == id))
                .and_then(|slot| Some((slot.id, slot.loaded()?.map.clone(), slot.label())));
            self.stability_view.ui(ctx, scene, selected);
        }
        if self.command_view.open {
            self.command_view.ui(ctx, &self.scene);
        }
        if self.study_view.is_running()
            || self.representative_view.is_running()
            || self.accuracy_view.is_running()
            || self.stability_view.is_running()
        {
            ctx.request_repaint_after(std::time::Duration::from_millis(200));
        }
    }

    fn ask_study_export(&mut self, grades: bool, what: StudyExport) {
        let (purpose, file_name, extension) = match (grades, what) {
            (true, StudyExport::TablesCsv) => {
                (DialogPurpose::ExportGradeStudyCsv, "study.csv", "csv")
            }
            (true, StudyExport::ChartPng) => {
                (DialogPurpose::ExportGradeStudyPng, "study.png", "png")
            }
            (false, StudyExport::TablesCsv) => (
                DialogPurpose::ExportRepresentativeCsv,
                "representative.csv",
                "csv",
            ),
            (false, StudyExport::ChartPng) => (
                DialogPurpose::ExportRepresentativePng,
                "representative.png",
                "png",
            ),
        };
        self.ask(save_request(
            purpose,
            "Export the study",
            file_name,
            extension,
        ));
    }

    /// A dialog of a study window answered with `path`.
    pub(crate) fn handle_study_dialog(&mut self, purpose: DialogPurpose, path: PathBuf) {
        let (result, what) = match purpose {
            DialogPurpose::OpenStudyManifest => {
                let ctx = self.runtime.ctx.clone();
                self.study_view.start_path(&ctx, &path);
                return;
            }
            DialogPurpose::ExportGradeStudyCsv => {
                (self.study_view.result(), StudyExport::TablesCsv)
            }
            DialogPurpose::ExportGradeStudyPng => (self.study_view.result(), StudyExport::ChartPng),
            DialogPurpose::ExportRepresentativeCsv => {
                (self.representative_view.result(), StudyExport::TablesCsv)
            }
            DialogPurpose::ExportRepresentativePng => {
                (self.representative_view.result(), StudyExport::ChartPng)
            }
            _ => return,
        };
        match result {
            Some(result) => {
                let _ = self.submit_file_job(FileJob::ExportStudy { path, result, what });
            }
            None => self
                .notifications
                .error("no study result to export yet", self.now),
        }
    }
}
