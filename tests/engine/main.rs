//! The engine's integration tests, one module per concern, compiled into one test binary (each test
//! binary links the whole crate with its GUI dependencies: one binary instead of twelve keeps a
//! clean debug build's disk use small). Run one module with `cargo test --test engine formats_sur::`.

mod common;

mod analysis_robustness;
mod cli;
mod cli_brdf;
mod cli_formats;
mod cli_measured;
mod cli_runs;
mod cli_studies;
mod formats_al3d;
mod formats_instruments;
mod formats_measured;
mod formats_robustness;
mod formats_sdf;
mod formats_sur;
mod formats_text_and_gwy;
mod formats_x3p;
mod grade_study;
mod model_choice;
mod optics_reference;
mod properties;
mod roughness_reference;
mod speed_accuracy;
mod stability;
mod study;
mod synthesis;
mod trace_brdf;
mod trace_disk_receptor;
mod trace_lobes;
mod trace_physics;
mod trace_polarisation;
