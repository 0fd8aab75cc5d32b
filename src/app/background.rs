//! A long computation on its own thread (a study), with its progress, a cancel flag and its result:
//! the window keeps drawing while it runs, and repaints when it reports.

use eframe::egui;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};

/// What the work sees: where to report progress, and whether it should stop.
pub struct Progress {
    done: Arc<AtomicUsize>,
    total: Arc<AtomicUsize>,
    cancel: Arc<AtomicBool>,
    ctx: egui::Context,
}

impl Progress {
    /// Records `done` of `total` and asks for a repaint; false once the job is cancelled.
    pub fn report(&self, done: usize, total: usize) -> bool {
        self.done.store(done, Ordering::Relaxed);
        self.total.store(total, Ordering::Relaxed);
        self.ctx.request_repaint();
        !self.cancel.load(Ordering::Relaxed)
    }
}

/// A running job whose answer is a `T` or an error message.
pub struct BackgroundJob<T> {
    done: Arc<AtomicUsize>,
    total: Arc<AtomicUsize>,
    cancel: Arc<AtomicBool>,
    answer: mpsc::Receiver<Result<T, String>>,
}

impl<T: Send + 'static> BackgroundJob<T> {
    /// Starts `work` on a new thread.
    pub fn spawn(
        ctx: &egui::Context,
        work: impl FnOnce(&Progress) -> Result<T, String> + Send + 'static,
    ) -> Self {
        let (sender, answer) = mpsc::channel();
        let done = Arc::new(AtomicUsize::new(0));
        let total = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let progress = Progress {
            done: done.clone(),
            total: total.clone(),
            cancel: cancel.clone(),
            ctx: ctx.clone(),
        };
        std::thread::spawn(move || {
            let result = work(&progress);
            // The window may have dropped the job (cancelled and replaced): nobody to tell.
            let _ = sender.send(result);
            progress.ctx.request_repaint();
        });
        BackgroundJob {
            done,
            total,
            cancel,
            answer,
        }
    }

    /// (done, total) as last reported.
    pub fn progress(&self) -> (usize, usize) {
        (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }

    /// Asks the work to stop at its next report.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// The answer, once the work has ended (an error if its thread died).
    pub fn poll(&self) -> Option<Result<T, String>> {
        match self.answer.try_recv() {
            Ok(result) => Some(result),
            Err(mpsc::TryRecvError::Empty) => None,
            Err(mpsc::TryRecvError::Disconnected) => {
                Some(Err("the computation stopped unexpectedly".into()))
            }
        }
    }
}

/// A job's progress bar ("`done` of `total` `what`") and its Cancel button; true when Cancel was
/// clicked.
pub fn progress_row(ui: &mut egui::Ui, (done, total): (usize, usize), what: &str) -> bool {
    ui.horizontal(|ui| {
        let fraction = if total > 0 {
            done as f32 / total as f32
        } else {
            0.0
        };
        ui.add(
            egui::ProgressBar::new(fraction)
                .text(format!("{done} of {total} {what}"))
                .desired_width(300.0),
        );
        ui.button("Cancel").clicked()
    })
    .inner
}

impl<T> Drop for BackgroundJob<T> {
    /// A job nobody waits for any more stops at its next report.
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}
