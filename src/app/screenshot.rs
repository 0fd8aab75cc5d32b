//! `gonio app --screenshot OUT.png`: wait until every visible surface is traced, let a few frames
//! settle, ask the integration for a screenshot, save it as PNG (encoded and written atomically on
//! a background thread) and close the window.

pub use super::export::{png_bytes, save_png};
use eframe::egui;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Frames drawn after the trace completes before the capture (plots and layout settle).
const SETTLE_FRAMES: u32 = 5;
/// Give up waiting for the trace after this long and capture what is there.
const MAX_WAIT: Duration = Duration::from_secs(300);

/// Outcome shared with `run` so the process exit status reflects a failed save.
pub type ScreenshotOutcome = Arc<Mutex<Option<Result<PathBuf, String>>>>;

/// The screenshot state machine.
pub struct ScreenshotTask {
    pub path: PathBuf,
    settled_frames: u32,
    requested: bool,
    closing: bool,
    /// Close the window once saved (command-line mode) or keep going (the File menu).
    close_after: bool,
    started: Instant,
    pub outcome: ScreenshotOutcome,
}

impl ScreenshotTask {
    /// Command-line mode: capture once traced, then close the window.
    pub fn new(path: PathBuf) -> Self {
        ScreenshotTask {
            close_after: true,
            ..Self::new_keep_open(path)
        }
    }

    /// Interactive mode: capture once traced and keep the window open.
    pub fn new_keep_open(path: PathBuf) -> Self {
        ScreenshotTask {
            path,
            settled_frames: 0,
            requested: false,
            closing: false,
            close_after: false,
            started: Instant::now(),
            outcome: Arc::new(Mutex::new(None)),
        }
    }

    /// In interactive mode, the outcome once the capture is saved.
    pub fn take_finished(&mut self) -> Option<Result<PathBuf, String>> {
        if self.close_after {
            return None;
        }
        self.outcome.lock().ok().and_then(|mut o| o.take())
    }

    /// Called once per frame; `busy` is whether loading or tracing is still going on.
    pub fn update(&mut self, ctx: &egui::Context, busy: bool) {
        if self.closing {
            return;
        }
        let finished = self.outcome.lock().map(|o| o.is_some()).unwrap_or(true);
        if finished {
            if !self.close_after {
                return;
            }
            self.closing = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        if self.requested {
            ctx.request_repaint_after(Duration::from_millis(50));
            return;
        }
        if busy && self.started.elapsed() < MAX_WAIT {
            self.settled_frames = 0;
            ctx.request_repaint_after(Duration::from_millis(100));
            return;
        }
        self.settled_frames += 1;
        if self.settled_frames < SETTLE_FRAMES {
            ctx.request_repaint();
            return;
        }
        self.requested = true;
        let path = self.path.clone();
        let outcome = self.outcome.clone();
        let repaint = ctx.clone();
        ctx.request_screenshot(move |image| {
            // The callback runs on the UI thread: it only hands the image to a thread that
            // encodes and writes it.
            let finish = {
                let outcome = outcome.clone();
                let repaint = repaint.clone();
                move |saved: Result<PathBuf, String>| {
                    if let Ok(mut slot) = outcome.lock() {
                        *slot = Some(saved);
                    }
                    repaint.request_repaint();
                }
            };
            let finish_in_thread = finish.clone();
            let spawned = std::thread::Builder::new()
                .name("gonio-screenshot".into())
                .spawn(move || finish_in_thread(save_png(&image, &path)));
            if let Err(e) = spawned {
                finish(Err(format!("cannot start the screenshot writer: {e}")));
            }
        });
        ctx.request_repaint();
    }
}
