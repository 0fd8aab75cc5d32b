//! The desktop app: a virtual goniometer you drive by hand.
//!
//! One file per concern: [`state`] (the scene, persisted), [`loader`] and [`worker`] (background
//! threads: the UI thread never loads files or traces), [`controls`], [`plots`], [`surface_panel`],
//! [`view3d`] (wgpu mesh in an egui paint callback), [`screenshot`] (`--screenshot`), [`export`]
//! (atomic writes), [`file_jobs`] (the file thread: scene files read, exports written), [`dialogs`]
//! (file dialogs on their own thread), [`dispersion`] (the gloss's spread over maps of one objective),
//! [`notifications`], the study windows ([`study_view`]: grades against the goniometer;
//! [`representative_view`]: the representative surface), each running in the background.

pub mod accuracy_view;
mod background;
pub mod command_view;
pub mod controls;
pub mod dialogs;
pub mod dispersion;
pub mod export;
pub mod file_jobs;
mod gonio_app;
mod layout;
pub mod loader;
pub mod mesh;
pub mod normalise;
pub mod notifications;
pub mod path_prompt;
pub mod plots;
pub mod representative_view;
pub mod screenshot;
pub mod spectra;
pub mod stability_view;
pub mod state;
pub mod study_view;
mod study_windows;
pub mod surface_panel;
pub mod view3d;
pub mod worker;

pub use gonio_app::{AppOptions, CurveSlot, GonioApp, SlotStatus, SurfaceSlot};
pub use state::{Scene, SurfaceEntry, SurfaceSource, ViewSettings};

use eframe::egui;
use std::path::PathBuf;

/// What the command line asks of the window.
#[derive(Debug, Clone, Default)]
pub struct LaunchOptions {
    /// A height map to open instead of the bundled example, or a scene file (.json).
    pub surface: Option<PathBuf>,
    /// Lamp polar angle, degrees.
    pub theta: Option<f64>,
    /// Number of rays.
    pub rays: Option<usize>,
    /// Save the window here once the trace is complete, then close.
    pub screenshot: Option<PathBuf>,
}

/// Opens the app window (`gonio`, `gonio app`, `cargo run`).
pub fn run(args: LaunchOptions) -> anyhow::Result<()> {
    let mut scene = None;
    let mut view = None;
    // `--surface FILE.json` opens a scene file (with its display options, if it has them).
    let scene_file = args.surface.as_ref().filter(|p| {
        p.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    });
    if let Some(path) = scene_file {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("cannot read the scene {}: {e}", path.display()))?;
        let (file_scene, file_view) = state::parse_scene_file(&text)
            .map_err(|e| anyhow::anyhow!("cannot read the scene {}: {e}", path.display()))?;
        scene = Some(file_scene);
        view = file_view;
    }
    if args.surface.is_some()
        || args.theta.is_some()
        || args.rays.is_some()
        || args.screenshot.is_some()
    {
        let mut custom = scene.take().unwrap_or_default();
        if let (Some(path), None) = (&args.surface, scene_file) {
            let source = SurfaceSource::File(path.clone());
            match custom.surfaces.first_mut() {
                Some(first) => first.source = source,
                None => custom
                    .surfaces
                    .push(SurfaceEntry::new(source, state::PALETTE[0])),
            }
        }
        if let Some(theta) = args.theta {
            anyhow::ensure!(
                theta.is_finite() && (0.0..=89.9).contains(&theta),
                "--theta {theta} must be between 0 and 89.9 degrees"
            );
            custom.lamp_theta_deg = theta;
        }
        if let Some(rays) = args.rays {
            anyhow::ensure!(rays >= 1, "--rays must be at least 1");
            custom.rays = rays;
        }
        scene = Some(custom);
    }
    if args.screenshot.is_some() && view.is_none() {
        // Screenshots show the default display, not whatever the last session left.
        view = Some(ViewSettings::default());
    }
    let screenshot = args.screenshot.clone();
    let outcome: screenshot::ScreenshotOutcome = Default::default();
    let outcome_for_app = outcome.clone();
    let native_options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("gonio — virtual goniometer")
            .with_inner_size([1600.0, 1000.0]),
        renderer: eframe::Renderer::Wgpu,
        persist_window: screenshot.is_none(),
        ..Default::default()
    };
    eframe::run_native(
        "gonio",
        native_options,
        Box::new(move |cc| {
            let mut app = GonioApp::new(
                cc,
                AppOptions {
                    scene,
                    screenshot,
                    view,
                },
            );
            if let Some(task) = &mut app.screenshot {
                task.outcome = outcome_for_app;
            }
            Ok(Box::new(app) as Box<dyn eframe::App>)
        }),
    )
    .map_err(|e| anyhow::anyhow!("the window could not be opened: {e}"))?;
    if args.screenshot.is_some() {
        let saved = outcome
            .lock()
            .map_err(|_| anyhow::anyhow!("screenshot state poisoned"))?
            .take();
        match saved {
            Some(Ok(path)) => println!("saved {}", path.display()),
            Some(Err(e)) => anyhow::bail!(e),
            None => anyhow::bail!("the window closed before the screenshot was taken"),
        }
    }
    Ok(())
}
