//! Notifications: readable messages for errors and finished background work, shown as toasts.

use eframe::egui;
use egui::{Color32, RichText};

/// How serious a notification is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Info,
    Warning,
    Error,
}

/// One message.
#[derive(Debug, Clone, PartialEq)]
pub struct Notification {
    pub level: Level,
    pub text: String,
    /// egui time when it was posted, seconds.
    pub posted_at: f64,
}

/// Seconds an info message stays (warnings and errors stay until dismissed).
const INFO_SECONDS: f64 = 6.0;

/// How the message that a surface loaded begins.
const LOADED: &str = "loaded ";

/// The list of notifications on screen.
#[derive(Debug, Default)]
pub struct Notifications {
    items: Vec<Notification>,
    /// Every message ever posted (for tests and the log window).
    history: Vec<Notification>,
}

impl Notifications {
    pub fn post(&mut self, level: Level, text: impl Into<String>, now: f64) {
        let notification = Notification {
            level,
            text: text.into(),
            posted_at: now,
        };
        self.history.push(notification.clone());
        self.items.push(notification);
        if self.items.len() > 8 {
            self.items.remove(0);
        }
    }

    pub fn info(&mut self, text: impl Into<String>, now: f64) {
        self.post(Level::Info, text, now);
    }

    /// Says that the surface `label` finished loading: surfaces loaded together (a scene, several
    /// files) share one toast, "loaded A, B, C", instead of a stack of them. The history keeps one
    /// message per surface.
    pub fn loaded(&mut self, label: &str, now: f64) {
        let text = format!("{LOADED}{label}");
        let shown = self.items.iter_mut().rev().find(|n| {
            n.level == Level::Info && n.text.starts_with(LOADED) && now - n.posted_at < INFO_SECONDS
        });
        match shown {
            Some(toast) => {
                toast.text.push_str(", ");
                toast.text.push_str(label);
                toast.posted_at = now;
                self.history.push(Notification {
                    level: Level::Info,
                    text,
                    posted_at: now,
                });
            }
            None => self.info(text, now),
        }
    }

    pub fn error(&mut self, text: impl Into<String>, now: f64) {
        self.post(Level::Error, text, now);
    }

    pub fn warning(&mut self, text: impl Into<String>, now: f64) {
        self.post(Level::Warning, text, now);
    }

    /// Messages on screen now.
    pub fn visible(&self) -> &[Notification] {
        &self.items
    }

    /// Every message posted since start.
    pub fn history(&self) -> &[Notification] {
        &self.history
    }

    /// Draws the toasts in the bottom-right corner of `over` (the app's 3D view, so they never
    /// cover the side panels' controls and validity report or the readouts; the whole window when
    /// None), clear of the view's colour bar and hint line; expires info messages.
    pub fn show(&mut self, ctx: &egui::Context, over: Option<egui::Rect>) {
        let now = ctx.input(|i| i.time);
        self.items
            .retain(|n| n.level != Level::Info || now - n.posted_at < INFO_SECONDS);
        if self.items.is_empty() {
            return;
        }
        if self.items.iter().any(|n| n.level == Level::Info) {
            ctx.request_repaint_after(std::time::Duration::from_millis(500));
        }
        let mut dismiss = None;
        let over = over.unwrap_or_else(|| ctx.content_rect());
        egui::Area::new(egui::Id::unique("gonio-notifications"))
            .pivot(egui::Align2::RIGHT_BOTTOM)
            .fixed_pos(over.right_bottom() - egui::vec2(120.0, 40.0))
            .order(egui::Order::Foreground)
            .show(ctx, |ui| {
                ui.set_max_width((over.width() - 140.0).clamp(160.0, 420.0));
                for (index, item) in self.items.iter().enumerate() {
                    let (colour, tag) = match item.level {
                        Level::Info => (Color32::from_rgb(40, 90, 160), "Info"),
                        Level::Warning => (Color32::from_rgb(170, 120, 0), "Warning"),
                        Level::Error => (Color32::from_rgb(180, 40, 40), "Error"),
                    };
                    egui::Frame::popup(ui.style())
                        .stroke(egui::Stroke::new(1.5, colour))
                        .show(ui, |ui| {
                            ui.horizontal(|ui| {
                                ui.label(RichText::new(tag).color(colour).strong());
                                ui.label(&item.text);
                                if item.level != Level::Info && ui.small_button("x").clicked() {
                                    dismiss = Some(index);
                                }
                            });
                        });
                }
            });
        if let Some(index) = dismiss {
            self.items.remove(index);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surfaces_loaded_together_share_one_toast() {
        let mut notifications = Notifications::default();
        notifications.loaded("JET+", 0.0);
        notifications.warning("C: a warning", 0.5);
        notifications.loaded("C", 1.0);
        notifications.loaded("Q-", 2.0);
        let texts: Vec<&str> = notifications
            .visible()
            .iter()
            .map(|n| n.text.as_str())
            .collect();
        assert_eq!(texts, ["loaded JET+, C, Q-", "C: a warning"]);
        let history: Vec<&str> = notifications
            .history()
            .iter()
            .map(|n| n.text.as_str())
            .collect();
        assert_eq!(
            history,
            ["loaded JET+", "C: a warning", "loaded C", "loaded Q-"]
        );
        // Loaded long after the toast went: a toast of its own.
        notifications.loaded("JET-", 2.0 + INFO_SECONDS);
        assert_eq!(notifications.visible().last().unwrap().text, "loaded JET-");
    }
}
