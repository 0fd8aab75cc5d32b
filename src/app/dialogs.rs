//! File dialogs on a thread of their own: while one is open the window keeps drawing, traces keep
//! arriving and the lamp can still be moved. One dialog at a time; its answer is picked up by the
//! next frame (the dialog thread wakes the UI).

use eframe::egui;
use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver, TryRecvError};
use std::sync::Arc;

/// What the chosen path is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DialogPurpose {
    OpenSurface,
    OpenCurve,
    OpenScene,
    SaveScene,
    ExportIndicatrixCsv,
    ExportPlotPng,
    SaveScreenshot,
}

/// Open an existing file (with name filters) or choose where to save one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DialogKind {
    Open {
        /// (filter name, extensions without the dot).
        filters: Vec<(String, Vec<String>)>,
    },
    Save {
        file_name: String,
        extension: String,
    },
}

/// A dialog to show.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DialogRequest {
    pub purpose: DialogPurpose,
    pub title: String,
    pub kind: DialogKind,
}

/// What shows a dialog and waits for the user's answer (None: cancelled). The app uses the
/// system's dialog ([`system_dialog`]); tests script one.
pub type DialogBackend = Arc<dyn Fn(&DialogRequest) -> Option<PathBuf> + Send + Sync>;

/// The system's file dialog (the XDG desktop portal on Linux), through rfd.
pub fn system_dialog(request: &DialogRequest) -> Option<PathBuf> {
    let dialog = rfd::AsyncFileDialog::new().set_title(&request.title);
    let chosen = match &request.kind {
        DialogKind::Open { filters } => {
            let dialog = filters.iter().fold(dialog, |d, (name, extensions)| {
                d.add_filter(name, extensions)
            });
            pollster::block_on(dialog.pick_file())
        }
        DialogKind::Save {
            file_name,
            extension,
        } => pollster::block_on(
            dialog
                .set_file_name(file_name)
                .add_filter(extension, std::slice::from_ref(extension))
                .save_file(),
        ),
    };
    chosen.map(|handle| handle.path().to_path_buf())
}

/// The open dialog, if any.
pub struct Dialogs {
    backend: DialogBackend,
    open: Option<(DialogPurpose, Receiver<Option<PathBuf>>)>,
}

impl Dialogs {
    pub fn new(backend: DialogBackend) -> Self {
        Dialogs {
            backend,
            open: None,
        }
    }

    /// Whether a dialog is open (the menu items that open another are disabled meanwhile).
    pub fn is_open(&self) -> bool {
        self.open.is_some()
    }

    /// Shows a dialog on its own thread; `ctx` is woken when the user answers. Fails when a dialog
    /// is already open or the thread cannot start.
    pub fn show(&mut self, ctx: &egui::Context, request: DialogRequest) -> Result<(), String> {
        if self.open.is_some() {
            return Err("a file dialog is already open".into());
        }
        let (sender, receiver) = channel();
        let backend = Arc::clone(&self.backend);
        let ctx = ctx.clone();
        let purpose = request.purpose;
        std::thread::Builder::new()
            .name("file dialog".into())
            .spawn(move || {
                let answer = backend(&request);
                // The app may have closed meanwhile: nobody to tell.
                let _ = sender.send(answer);
                ctx.request_repaint();
            })
            .map_err(|e| format!("cannot open the file dialog: {e}"))?;
        self.open = Some((purpose, receiver));
        Ok(())
    }

    /// The path the user chose, once the dialog has closed with one (None while it is open, and
    /// when it was cancelled).
    pub fn poll(&mut self) -> Option<(DialogPurpose, PathBuf)> {
        let (purpose, receiver) = self.open.as_ref()?;
        let purpose = *purpose;
        let answer = match receiver.try_recv() {
            Ok(answer) => answer,
            Err(TryRecvError::Empty) => return None,
            // The dialog thread ended without an answer (it panicked): treat as cancelled.
            Err(TryRecvError::Disconnected) => None,
        };
        self.open = None;
        answer.map(|path| (purpose, path))
    }
}

/// An open-file request with one filter.
pub fn open_request(
    purpose: DialogPurpose,
    title: &str,
    filter: &str,
    extensions: &[&str],
) -> DialogRequest {
    DialogRequest {
        purpose,
        title: title.into(),
        kind: DialogKind::Open {
            filters: vec![(
                filter.into(),
                extensions.iter().map(|e| e.to_string()).collect(),
            )],
        },
    }
}

/// A save-file request.
pub fn save_request(
    purpose: DialogPurpose,
    title: &str,
    file_name: &str,
    extension: &str,
) -> DialogRequest {
    DialogRequest {
        purpose,
        title: title.into(),
        kind: DialogKind::Save {
            file_name: file_name.into(),
            extension: extension.into(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;
    use std::time::{Duration, Instant};

    fn wait_for(dialogs: &mut Dialogs) -> Option<(DialogPurpose, PathBuf)> {
        let deadline = Instant::now() + Duration::from_secs(10);
        while dialogs.is_open() && Instant::now() < deadline {
            if let Some(answer) = dialogs.poll() {
                return Some(answer);
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        None
    }

    #[test]
    fn one_dialog_at_a_time_and_its_answer_comes_back_with_its_purpose() {
        let (release, gate) = channel::<Option<PathBuf>>();
        let gate = Mutex::new(gate);
        let seen = Arc::new(Mutex::new(Vec::new()));
        let seen_by_backend = Arc::clone(&seen);
        let backend: DialogBackend = Arc::new(move |request: &DialogRequest| {
            seen_by_backend.lock().unwrap().push(request.clone());
            gate.lock().unwrap().recv().unwrap_or(None)
        });
        let mut dialogs = Dialogs::new(backend);
        let ctx = egui::Context::default();
        let request = save_request(DialogPurpose::SaveScene, "Save", "scene.json", "json");
        dialogs.show(&ctx, request.clone()).unwrap();
        assert!(dialogs.is_open());
        assert!(dialogs.poll().is_none(), "answered before the user did");
        assert!(dialogs
            .show(
                &ctx,
                open_request(DialogPurpose::OpenScene, "Open", "scene", &["json"])
            )
            .is_err());
        release.send(Some(PathBuf::from("/tmp/a.json"))).unwrap();
        assert_eq!(
            wait_for(&mut dialogs),
            Some((DialogPurpose::SaveScene, PathBuf::from("/tmp/a.json")))
        );
        assert!(!dialogs.is_open());
        assert_eq!(seen.lock().unwrap().as_slice(), &[request]);

        // A cancelled dialog closes without an answer, and another may open.
        dialogs
            .show(
                &ctx,
                open_request(DialogPurpose::OpenScene, "Open", "scene", &["json"]),
            )
            .unwrap();
        release.send(None).unwrap();
        let deadline = Instant::now() + Duration::from_secs(10);
        while dialogs.is_open() && Instant::now() < deadline {
            assert!(dialogs.poll().is_none());
            std::thread::sleep(Duration::from_millis(2));
        }
        assert!(!dialogs.is_open());
    }
}
