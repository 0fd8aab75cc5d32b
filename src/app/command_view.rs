//! The "Command line" window: the `gonio trace` commands that trace the scene's surfaces as the
//! app does (every setting as a flag), to copy into a terminal or a script.

use crate::study::scene::Scene;
use eframe::egui;

/// Title of the window (and its menu entry without the ellipsis).
pub const COMMAND_WINDOW_TITLE: &str = "Command line";

#[derive(Debug, Default)]
pub struct CommandView {
    pub open: bool,
}

impl CommandView {
    /// The window, when open: the commands of `scene`, one line per surface, and a Copy button.
    pub fn ui(&mut self, ctx: &egui::Context, scene: &Scene) {
        let mut open = self.open;
        let text = scene.command_lines().join("\n");
        egui::Window::new(COMMAND_WINDOW_TITLE)
            .open(&mut open)
            .default_width(640.0)
            .show(ctx, |ui| {
                ui.label(
                    "Each line traces one surface with the scene's settings (add --json for \
                     the JSON, which records every input; gonio trace FILE --config RUN.json \
                     replays it).",
                );
                if text.is_empty() {
                    ui.label("The scene has no surfaces.");
                    return;
                }
                if ui.button("Copy").clicked() {
                    ui.ctx().copy_text(text.clone());
                }
                egui::ScrollArea::vertical()
                    .max_height(240.0)
                    .show(ui, |ui| {
                        ui.add(
                            egui::TextEdit::multiline(&mut text.as_str())
                                .code_editor()
                                .desired_width(f32::INFINITY),
                        );
                    });
            });
        self.open = open;
    }
}
