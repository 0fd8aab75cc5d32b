//! The app's own path field, for when the desktop's file dialog cannot be shown (no XDG desktop
//! portal: a plain X session, a container, a minimal window manager): the window says why, takes a
//! typed path, checks it (an existing file to open; an existing folder to save into) and hands it
//! on as the dialog would have.

use super::dialogs::{DialogKind, DialogRequest};
use eframe::egui;
use std::path::PathBuf;

/// Label of the path field.
pub const PATH_FIELD_LABEL: &str = "Path";

/// An open path prompt.
#[derive(Debug, Clone)]
pub struct PathPrompt {
    pub request: DialogRequest,
    /// Why the system's dialog could not be shown.
    pub reason: String,
    pub text: String,
    /// What is wrong with the typed path, after a try.
    pub problem: Option<String>,
}

/// What the user did with the prompt.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PromptOutcome {
    Chosen(PathBuf),
    Cancelled,
}

impl PathPrompt {
    /// A prompt for `request`, its field filled with the working folder (and the file name to
    /// save as).
    pub fn new(request: DialogRequest, reason: String) -> Self {
        let folder = std::env::current_dir().unwrap_or_default();
        let text = match &request.kind {
            DialogKind::Save { file_name, .. } => folder.join(file_name),
            DialogKind::Open { .. } => folder.join(""),
        }
        .display()
        .to_string();
        PathPrompt {
            request,
            reason,
            text,
            problem: None,
        }
    }

    /// The typed path checked against the request: an existing file to open; a file in an
    /// existing folder to save (the extension added when missing).
    pub fn checked(&self) -> Result<PathBuf, String> {
        let text = self.text.trim();
        if text.is_empty() {
            return Err("type a path".into());
        }
        let path = PathBuf::from(text);
        match &self.request.kind {
            DialogKind::Open { .. } => {
                if path.is_file() {
                    Ok(path)
                } else {
                    Err(format!("{} is not a file", path.display()))
                }
            }
            DialogKind::Save { extension, .. } => {
                if path.is_dir() {
                    return Err(format!("{} is a folder: add a file name", path.display()));
                }
                let folder = match path.parent() {
                    Some(parent) if !parent.as_os_str().is_empty() => parent.to_path_buf(),
                    _ => PathBuf::from("."),
                };
                if !folder.is_dir() {
                    return Err(format!("the folder {} does not exist", folder.display()));
                }
                Ok(if path.extension().is_none() {
                    path.with_extension(extension)
                } else {
                    path
                })
            }
        }
    }

    /// Draws the prompt; the outcome once the user accepts a valid path or cancels.
    pub fn ui(&mut self, ctx: &egui::Context) -> Option<PromptOutcome> {
        let mut outcome = None;
        let action = match self.request.kind {
            DialogKind::Open { .. } => "Open",
            DialogKind::Save { .. } => "Save",
        };
        egui::Window::new(self.request.title.clone())
            .collapsible(false)
            .default_width(560.0)
            .show(ctx, |ui| {
                ui.label(format!(
                    "No file dialog: {}. Type the path instead.",
                    self.reason
                ));
                let field = ui
                    .horizontal(|ui| {
                        let label = ui.label(PATH_FIELD_LABEL);
                        ui.add(
                            egui::TextEdit::singleline(&mut self.text)
                                .desired_width(460.0)
                                .hint_text("/path/to/file"),
                        )
                        .labelled_by(label.id)
                    })
                    .inner;
                let entered =
                    field.lost_focus() && ui.input(|input| input.key_pressed(egui::Key::Enter));
                if let Some(problem) = &self.problem {
                    ui.colored_label(ui.visuals().error_fg_color, problem);
                }
                ui.horizontal(|ui| {
                    if ui.button(action).clicked() || entered {
                        match self.checked() {
                            Ok(path) => outcome = Some(PromptOutcome::Chosen(path)),
                            Err(problem) => self.problem = Some(problem),
                        }
                    }
                    if ui.button("Cancel").clicked() {
                        outcome = Some(PromptOutcome::Cancelled);
                    }
                });
            });
        outcome
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::dialogs::{open_request, save_request, DialogPurpose};

    #[test]
    fn typed_paths_are_checked_against_the_request() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("map.x3p");
        std::fs::write(&file, b"x").unwrap();
        let mut open = PathPrompt::new(
            open_request(DialogPurpose::OpenSurface, "Open", "maps", &["x3p"]),
            "no portal".into(),
        );
        open.text = file.display().to_string();
        assert_eq!(open.checked(), Ok(file.clone()));
        open.text = dir.path().join("missing.x3p").display().to_string();
        assert!(open.checked().unwrap_err().contains("not a file"));
        let mut save = PathPrompt::new(
            save_request(DialogPurpose::SaveScene, "Save", "scene.json", "json"),
            "no portal".into(),
        );
        assert!(save.text.ends_with("scene.json"), "{}", save.text);
        save.text = dir.path().join("mine").display().to_string();
        assert_eq!(save.checked(), Ok(dir.path().join("mine.json")));
        save.text = dir
            .path()
            .join("no/such/folder/a.json")
            .display()
            .to_string();
        assert!(save.checked().unwrap_err().contains("does not exist"));
        save.text = dir.path().display().to_string();
        assert!(save.checked().unwrap_err().contains("folder"));
        save.text = "  ".into();
        assert!(save.checked().is_err());
    }
}
