//! The app's tests (egui_kittest), one module per concern, compiled into one test binary. Run one
//! module with `cargo test --test app features::`.

mod common;

mod dialogs;
mod features;
mod formats;
mod interaction;
mod layout;
mod models;
mod snapshot;
mod studies;
