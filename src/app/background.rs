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

/// A study window's job and answer, each with the inputs (`K`) it was made for: a job whose
/// inputs change while it runs is cancelled (its answer would describe another scene), and an
/// answer for other inputs is kept but marked stale by the window.
pub struct KeyedJob<K, T> {
    job: Option<(K, BackgroundJob<T>)>,
    /// The last answer and its inputs.
    pub answer: Option<(K, Arc<T>)>,
    /// Why the last job gave no answer.
    pub error: Option<String>,
}

impl<K, T> Default for KeyedJob<K, T> {
    fn default() -> Self {
        KeyedJob {
            job: None,
            answer: None,
            error: None,
        }
    }
}

impl<K: PartialEq, T: Send + 'static> KeyedJob<K, T> {
    /// Starts `work` for `key`; a running job is cancelled.
    pub fn start(
        &mut self,
        ctx: &egui::Context,
        key: K,
        work: impl FnOnce(&Progress) -> Result<T, String> + Send + 'static,
    ) {
        self.cancel();
        self.error = None;
        self.job = Some((key, BackgroundJob::spawn(ctx, work)));
    }

    pub fn cancel(&mut self) {
        if let Some((_, job)) = self.job.take() {
            job.cancel();
        }
    }

    pub fn is_running(&self) -> bool {
        self.job.is_some()
    }

    /// (done, total) of the running job.
    pub fn progress(&self) -> Option<(usize, usize)> {
        self.job.as_ref().map(|(_, job)| job.progress())
    }

    /// Cancels a running job whose inputs are no longer `current`; takes a finished answer.
    pub fn poll(&mut self, current: Option<&K>) {
        if let Some((key, _)) = &self.job {
            if Some(key) != current {
                self.cancel();
                self.error = Some("cancelled: the surface or the geometry changed".into());
                return;
            }
        }
        let Some(answer) = self.job.as_ref().and_then(|(_, job)| job.poll()) else {
            return;
        };
        if let Some((key, _)) = self.job.take() {
            match answer {
                Ok(report) => self.answer = Some((key, Arc::new(report))),
                Err(error) => self.error = Some(error),
            }
        }
    }

    /// The running job's progress row (true when its Cancel was clicked, which cancels it) and
    /// the last error.
    pub fn status_ui(&mut self, ui: &mut egui::Ui, what: &str) {
        if let Some(progress) = self.progress() {
            if progress_row(ui, progress, what) {
                self.cancel();
            }
        }
        if let Some(error) = &self.error {
            ui.colored_label(ui.visuals().error_fg_color, error);
        }
    }
}
