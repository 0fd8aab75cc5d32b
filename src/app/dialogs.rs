//! File dialogs on a thread of their own: while one is open the window keeps drawing, traces keep
//! arriving and the lamp can still be moved. One dialog at a time; its answer is picked up by the
//! next frame (the dialog thread wakes the UI).

use eframe::egui;
use raw_window_handle::{
    DisplayHandle, HandleError, HasDisplayHandle, HasWindowHandle, RawDisplayHandle,
    RawWindowHandle, WindowHandle,
};
use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver, TryRecvError};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the chosen path is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DialogPurpose {
    OpenSurface,
    OpenCurve,
    OpenScene,
    SaveScene,
    ExportIndicatrixCsv,
    ExportBrdfCsv,
    ExportPlotPng,
    SaveScreenshot,
    OpenStudyManifest,
    ExportGradeStudyCsv,
    ExportGradeStudyPng,
    ExportRepresentativeCsv,
    ExportRepresentativePng,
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

/// How a dialog ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DialogAnswer {
    /// The user chose this path.
    Chosen(PathBuf),
    /// The user closed the dialog.
    Cancelled,
    /// No dialog could be shown (why, in words): the app asks for the path in its own window.
    Unavailable(String),
}

impl From<Option<PathBuf>> for DialogAnswer {
    fn from(answer: Option<PathBuf>) -> Self {
        answer.map_or(DialogAnswer::Cancelled, DialogAnswer::Chosen)
    }
}

/// What shows a dialog over the app's window (when known) and waits for the user's answer. The
/// app uses the system's dialog ([`system_dialog`]); tests script one.
pub type DialogBackend =
    Arc<dyn Fn(&DialogRequest, Option<&ParentWindow>) -> DialogAnswer + Send + Sync>;

/// A dialog that closes without a path sooner than this never opened: nobody cancels that fast.
pub const NO_DIALOG_WITHIN: Duration = Duration::from_millis(300);

/// The app's window, as the system knows it: a dialog given it opens over the window and stays
/// in front of it (the XDG portal centres it there).
#[derive(Debug, Clone, Copy)]
pub struct ParentWindow {
    window: RawWindowHandle,
    display: RawDisplayHandle,
}

// SAFETY: the handles name the app's main window and display, which live as long as the app; the
// dialog thread only reads them when the dialog opens, right after the user asked for it (rfd's
// own dialogs carry the same handles to their threads).
unsafe impl Send for ParentWindow {}
unsafe impl Sync for ParentWindow {}

impl ParentWindow {
    /// The window of `frame`, when the platform gives one (not in tests without a window).
    pub fn of(frame: &eframe::Frame) -> Option<Self> {
        Some(ParentWindow {
            window: frame.window_handle().ok()?.as_raw(),
            display: frame.display_handle().ok()?.as_raw(),
        })
    }
}

impl HasWindowHandle for ParentWindow {
    fn window_handle(&self) -> Result<WindowHandle<'_>, HandleError> {
        // SAFETY: the window outlives the dialog (see the Send impl above).
        Ok(unsafe { WindowHandle::borrow_raw(self.window) })
    }
}

impl HasDisplayHandle for ParentWindow {
    fn display_handle(&self) -> Result<DisplayHandle<'_>, HandleError> {
        // SAFETY: as above, for the display connection.
        Ok(unsafe { DisplayHandle::borrow_raw(self.display) })
    }
}

/// The system's file dialog (the XDG desktop portal on Linux), through rfd, over `parent`. Without
/// a portal (a plain X session, a container, a minimal window manager) rfd returns at once with
/// nothing: that, or no session bus at all, is [`DialogAnswer::Unavailable`].
pub fn system_dialog(request: &DialogRequest, parent: Option<&ParentWindow>) -> DialogAnswer {
    if let Some(reason) = no_session_bus() {
        return DialogAnswer::Unavailable(reason);
    }
    let started = Instant::now();
    let mut dialog = rfd::AsyncFileDialog::new().set_title(&request.title);
    if let Some(parent) = parent {
        dialog = dialog.set_parent(parent);
    }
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
    match chosen {
        Some(handle) => DialogAnswer::Chosen(handle.path().to_path_buf()),
        None if started.elapsed() < NO_DIALOG_WITHIN => DialogAnswer::Unavailable(
            "the desktop's file dialog did not open (is xdg-desktop-portal running?)".into(),
        ),
        None => DialogAnswer::Cancelled,
    }
}

/// Why the XDG portal cannot be reached, when there is no D-Bus session bus to reach it by.
fn no_session_bus() -> Option<String> {
    if !cfg!(target_os = "linux") || std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some() {
        return None;
    }
    let default_bus = std::env::var_os("XDG_RUNTIME_DIR")
        .map(|dir| std::path::Path::new(&dir).join("bus"))
        .is_some_and(|bus| bus.exists());
    (!default_bus).then(|| {
        "there is no D-Bus session bus, so the desktop's file dialog (xdg-desktop-portal) \
         cannot be reached"
            .into()
    })
}

/// The open dialog, if any.
pub struct Dialogs {
    backend: DialogBackend,
    open: Option<(DialogRequest, Receiver<DialogAnswer>)>,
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

    /// Shows a dialog on its own thread, over `parent` when given; `ctx` is woken when the user
    /// answers. Fails when a dialog is already open or the thread cannot start.
    pub fn show(
        &mut self,
        ctx: &egui::Context,
        request: DialogRequest,
        parent: Option<ParentWindow>,
    ) -> Result<(), String> {
        if self.open.is_some() {
            return Err("a file dialog is already open".into());
        }
        let (sender, receiver) = channel();
        let backend = Arc::clone(&self.backend);
        let ctx = ctx.clone();
        let asked = request.clone();
        std::thread::Builder::new()
            .name("file dialog".into())
            .spawn(move || {
                let answer = backend(&request, parent.as_ref());
                // The app may have closed meanwhile: nobody to tell.
                let _ = sender.send(answer);
                ctx.request_repaint();
            })
            .map_err(|e| format!("cannot open the file dialog: {e}"))?;
        self.open = Some((asked, receiver));
        Ok(())
    }

    /// The request and how its dialog ended, once it has (None while it is open).
    pub fn poll(&mut self) -> Option<(DialogRequest, DialogAnswer)> {
        let (_, receiver) = self.open.as_ref()?;
        let answer = match receiver.try_recv() {
            Ok(answer) => answer,
            Err(TryRecvError::Empty) => return None,
            // The dialog thread ended without an answer (it panicked): treat as cancelled.
            Err(TryRecvError::Disconnected) => DialogAnswer::Cancelled,
        };
        self.open.take().map(|(request, _)| (request, answer))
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

    fn wait_for(dialogs: &mut Dialogs) -> Option<(DialogPurpose, DialogAnswer)> {
        let deadline = Instant::now() + Duration::from_secs(10);
        while dialogs.is_open() && Instant::now() < deadline {
            if let Some((request, answer)) = dialogs.poll() {
                return Some((request.purpose, answer));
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
        let backend: DialogBackend = Arc::new(move |request: &DialogRequest, parent| {
            let parent: Option<&ParentWindow> = parent;
            // The X11 window id (a raw handle may not cross threads).
            let window = parent.and_then(|p| match p.window {
                RawWindowHandle::Xlib(handle) => Some(handle.window),
                _ => None,
            });
            seen_by_backend
                .lock()
                .unwrap()
                .push((request.clone(), window));
            DialogAnswer::from(gate.lock().unwrap().recv().unwrap_or(None))
        });
        let mut dialogs = Dialogs::new(backend);
        let ctx = egui::Context::default();
        let request = save_request(DialogPurpose::SaveScene, "Save", "scene.json", "json");
        // An X11 window (the handle is only passed along here, never used).
        let window = 0x2a0_0007;
        let parent = ParentWindow {
            window: RawWindowHandle::Xlib(raw_window_handle::XlibWindowHandle::new(window)),
            display: RawDisplayHandle::Xlib(raw_window_handle::XlibDisplayHandle::new(None, 0)),
        };
        dialogs.show(&ctx, request.clone(), Some(parent)).unwrap();
        assert!(dialogs.is_open());
        assert!(dialogs.poll().is_none(), "answered before the user did");
        assert!(dialogs
            .show(
                &ctx,
                open_request(DialogPurpose::OpenScene, "Open", "scene", &["json"]),
                None
            )
            .is_err());
        release.send(Some(PathBuf::from("/tmp/a.json"))).unwrap();
        assert_eq!(
            wait_for(&mut dialogs),
            Some((
                DialogPurpose::SaveScene,
                DialogAnswer::Chosen(PathBuf::from("/tmp/a.json"))
            ))
        );
        assert!(!dialogs.is_open());
        // The backend got the request and the window to open over.
        assert_eq!(seen.lock().unwrap().as_slice(), &[(request, Some(window))]);

        // A cancelled dialog closes without an answer, and another may open.
        dialogs
            .show(
                &ctx,
                open_request(DialogPurpose::OpenScene, "Open", "scene", &["json"]),
                None,
            )
            .unwrap();
        release.send(None).unwrap();
        assert_eq!(
            wait_for(&mut dialogs),
            Some((DialogPurpose::OpenScene, DialogAnswer::Cancelled))
        );
        assert!(!dialogs.is_open());
    }
}
