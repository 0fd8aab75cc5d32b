//! The app's state machine: surfaces and curves being loaded, traces being run, and the small public
//! API the egui_kittest tests drive it through; its `eframe::App` entry points. Drawing lives in
//! `layout.rs`, the panels and `view3d`.

use super::dialogs::{
    system_dialog, DialogAnswer, DialogBackend, DialogPurpose, DialogRequest, Dialogs, ParentWindow,
};
use super::file_jobs::{FileJob, FileJobs, FileOutcome};
use super::loader::{LoadMessage, LoadProgress, LoadRequest, LoadedSurface, Loader};
use super::notifications::Notifications;
use super::path_prompt::{PathPrompt, PromptOutcome};
use super::screenshot::ScreenshotTask;
use super::state::{CurveEntry, Scene, SurfaceEntry, SurfaceSource, ViewSettings};
use super::view3d::{Camera, OverlayCache, View3d};
use super::worker::{TraceJob, TraceRequest, TraceWorker, WorkerMessage};
use crate::formats::MeasuredCurve;
use crate::study::model_choice::{ModelAnswer, ModelRequest};
use crate::surface::Levelling;
use crate::trace::{RayPath, TraceConfig, TraceResult};
use eframe::egui;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicU64;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What a trace request was made of: the config and the (slot, map) pairs. The ray paths and the
/// exit hemisphere are not part of it: switching them on or off keeps the trace (the hemisphere is
/// always tallied, `Receptor::default()`; the paths are sampled on their own).
type RequestKey = (
    Result<TraceConfig, String>,
    Vec<(u64, usize)>,
    Option<ModelRequest>,
);

/// Storage keys.
const SCENE_KEY: &str = "gonio-scene";
const VIEW_KEY: &str = "gonio-view";

/// Where a surface is in its life.
#[derive(Debug, Clone)]
pub enum SlotStatus {
    Loading,
    Ready(Arc<LoadedSurface>),
    Failed(String),
}

/// A surface of the scene with its loaded data and its latest trace.
#[derive(Debug, Clone)]
pub struct SurfaceSlot {
    pub id: u64,
    pub entry: SurfaceEntry,
    pub status: SlotStatus,
    /// Levelling the loaded map was made with.
    pub levelling: Levelling,
    /// Set when the source changed (another channel picked): the map is loaded again.
    pub reload: bool,
    /// Latest (possibly partial) trace result of the current generation, or the last one shown.
    pub result: Option<TraceResult>,
    /// Generation `result` belongs to.
    pub result_generation: u64,
    /// Facet-model I(t) at the result's viewing angles.
    pub model: Option<Vec<f64>>,
    /// The gloss from the scene's model (Auto, facet, Fresnel) for the current generation.
    pub answer: Option<Result<Box<ModelAnswer>, String>>,
    pub trace_error: Option<String>,
    /// Where the load has got to, while loading.
    pub load_progress: Option<LoadProgress>,
    /// The latest sample of ray paths for the 3D view.
    pub paths: Option<Arc<Vec<RayPath>>>,
    /// (trace generation, number asked for) that `paths`, or their failure, belong to.
    pub paths_for: Option<(u64, usize)>,
    /// (trace generation, number) of the newest ray paths asked of the worker.
    paths_requested: Option<(u64, usize)>,
}

impl SurfaceSlot {
    /// The loaded surface, when ready.
    pub fn loaded(&self) -> Option<&Arc<LoadedSurface>> {
        match &self.status {
            SlotStatus::Ready(surface) => Some(surface),
            _ => None,
        }
    }
    /// Name for lists and legends.
    pub fn label(&self) -> String {
        self.entry.source.label()
    }
}

/// A measured curve of the scene.
#[derive(Debug, Clone)]
pub struct CurveSlot {
    pub id: u64,
    pub entry: CurveEntry,
    /// The curve shown: the file's curve in `entry.column`, or its first.
    pub curve: Option<MeasuredCurve>,
    /// Every curve of the file (one per value column, or per incidence), once read.
    pub choices: Vec<MeasuredCurve>,
    pub error: Option<String>,
}

impl CurveSlot {
    /// Shows the file's curve named `name` (its value column's header); false when there is none.
    pub fn choose(&mut self, name: &str) -> bool {
        match self.choices.iter().find(|c| c.name == name) {
            Some(curve) => {
                self.curve = Some(curve.clone());
                self.entry.column = Some(name.to_string());
                true
            }
            None => false,
        }
    }

    pub fn label(&self) -> String {
        self.entry
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| self.entry.path.display().to_string())
    }
}

/// How the app is started.
#[derive(Debug, Clone, Default)]
pub struct AppOptions {
    /// The scene to start with (None: the persisted scene, else the default example).
    pub scene: Option<Scene>,
    /// Save a screenshot here once the trace is complete, then close.
    pub screenshot: Option<PathBuf>,
    /// Display options to start with (None: the persisted ones).
    pub view: Option<ViewSettings>,
}

/// The desktop app.
pub struct GonioApp {
    /// What is traced; persisted.
    pub(crate) scene: Scene,
    /// How it is shown; persisted.
    pub(crate) view: ViewSettings,
    pub(crate) surfaces: Vec<SurfaceSlot>,
    pub(crate) curves: Vec<CurveSlot>,
    pub(crate) notifications: Notifications,
    /// Generation of the newest trace request.
    pub(crate) generation: u64,
    /// What the newest request traced (to notice changes): config, surfaces, ray paths asked.
    last_request: Option<RequestKey>,
    pub(crate) solo: Option<u64>,
    /// Surface shown in the 3D view and the surface panel.
    pub(crate) selected: Option<u64>,
    pub(crate) camera: Camera,
    pub(crate) screenshot: Option<ScreenshotTask>,
    next_id: u64,
    /// egui time for notifications posted outside a frame.
    pub(crate) now: f64,
    pub(crate) runtime: Runtime,
    pub(crate) frame_cache: FrameCache,
    pub(crate) counters: Counters,
    /// The study windows (not persisted: a study is run again).
    pub(crate) study_view: super::study_view::StudyView,
    pub(crate) representative_view: super::representative_view::RepresentativeView,
    pub(crate) accuracy_view: super::accuracy_view::AccuracyView,
    pub(crate) stability_view: super::stability_view::StabilityView,
    pub(crate) command_view: super::command_view::CommandView,
}

/// What the app runs with: its background threads, its window, its GPU, and whether it saves its
/// settings. Made at start and never persisted.
pub(crate) struct Runtime {
    pub(crate) worker: Option<TraceWorker>,
    pub(crate) loader: Option<Loader>,
    /// Reads scene files and writes every export.
    pub(crate) files: Option<FileJobs>,
    /// The open file dialog (on its own thread).
    pub(crate) dialogs: Dialogs,
    /// The app's own path field, when the system's dialog could not be shown.
    pub(crate) path_prompt: Option<PathPrompt>,
    /// The egui context (for screenshot requests made outside a frame).
    pub(crate) ctx: egui::Context,
    /// The app's window, for file dialogs to open over (None without a native window).
    pub(crate) parent_window: Option<ParentWindow>,
    /// The 3D view's pipelines (None without a wgpu render state).
    pub(crate) view3d: Option<View3d>,
    /// Whether the scene and view are saved for the next start: not in a screenshot run, which
    /// must leave the user's next session as it was.
    pub(crate) persists: bool,
}

/// What the last frames drew and the pointer was doing, kept for the next frame (and the tests):
/// where things are on screen, the drag in progress, and the 3D overlay's vertices.
#[derive(Default)]
pub(crate) struct FrameCache {
    /// Where the indicatrix plot was drawn last frame (points).
    pub(crate) plot_rect: Option<egui::Rect>,
    /// The plot's y-axis label last frame and its length on screen (points).
    pub(crate) plot_y_label: (String, f32),
    /// The lamp handle's centre and radius on screen last frame (points), for hit-testing.
    pub(crate) lamp_handle: Option<(egui::Pos2, f32)>,
    /// Whether the current drag moves the lamp (it started on the lamp handle).
    pub(crate) dragging_lamp: bool,
    /// The 3D view's overlay vertices and what they show (rebuilt only when that changes).
    pub(crate) overlay_cache: Option<OverlayCache>,
}

/// How often the 3D view did its work, for the tests that check it is not redone on every frame.
#[derive(Default)]
pub(crate) struct Counters {
    /// Builds of the overlay's vertices.
    pub(crate) overlay_builds: u64,
    /// 3D passes drawn (shared with the render callbacks, which count them).
    pub(crate) view3d_renders: Arc<AtomicU64>,
}

/// eframe's entry points: each frame notes the window (for file dialogs to open over) and is
/// drawn by `frame_ui` (layout.rs); the scene and view are saved when eframe asks (see
/// [`GonioApp::persist`]).
impl eframe::App for GonioApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.runtime.parent_window = ParentWindow::of(frame);
        self.frame_ui(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.persist(storage);
    }
}

impl GonioApp {
    /// Builds the app inside eframe: restores the persisted scene unless `options` gives one, starts
    /// the loader and the tracer, and prepares the 3D view when a wgpu render state is present.
    pub fn new(cc: &eframe::CreationContext<'_>, options: AppOptions) -> Self {
        let restored_scene: Option<Scene> =
            if options.scene.is_none() && options.screenshot.is_none() {
                cc.storage.and_then(|s| eframe::get_value(s, SCENE_KEY))
            } else {
                None
            };
        let view: ViewSettings = options
            .view
            .clone()
            .or_else(|| cc.storage.and_then(|s| eframe::get_value(s, VIEW_KEY)))
            .unwrap_or_default();
        let scene = options.scene.or(restored_scene).unwrap_or_default();
        let view3d = cc.wgpu_render_state.as_ref().map(View3d::new);
        let persists = options.screenshot.is_none();
        let mut app = Self::with_context(&cc.egui_ctx, scene, view, options.screenshot);
        app.runtime.view3d = view3d;
        app.runtime.persists = persists;
        app
    }

    /// The app for tests on `scene` (usually [`GonioApp::test_scene`]): no persisted settings,
    /// the default display options without the facet model's curve and the timings.
    pub fn new_for_test(cc: &eframe::CreationContext<'_>, scene: Scene) -> Self {
        let mut app = Self::new(
            cc,
            AppOptions {
                scene: Some(scene),
                screenshot: None,
                view: Some(ViewSettings::default()),
            },
        );
        app.view.show_facet_model = false;
        app.view.show_timings = false;
        app
    }

    /// A small scene for tests (128 x 128 points, 8192 rays).
    pub fn test_scene() -> Scene {
        let mut scene = Scene {
            rays: 8192,
            ..Scene::default()
        };
        scene.surfaces[0].source = SurfaceSource::Synthetic {
            grade: crate::surface::synthesis::PaperGrade::JetPlus,
            magnification: 3,
            nx: 128,
            ny: 128,
            seed: 1,
        };
        scene
    }

    fn with_context(
        ctx: &egui::Context,
        scene: Scene,
        view: ViewSettings,
        screenshot: Option<PathBuf>,
    ) -> Self {
        let mut notifications = Notifications::default();
        let repaint_ctx = ctx.clone();
        let worker = TraceWorker::spawn(move |after| repaint_ctx.request_repaint_after(after))
            .map_err(|e| notifications.error(format!("cannot start the tracer thread: {e}"), 0.0))
            .ok();
        let repaint_ctx = ctx.clone();
        let loader = Loader::spawn(move || repaint_ctx.request_repaint())
            .map_err(|e| notifications.error(format!("cannot start the loader thread: {e}"), 0.0))
            .ok();
        let repaint_ctx = ctx.clone();
        let files = FileJobs::spawn(move || repaint_ctx.request_repaint())
            .map_err(|e| notifications.error(format!("cannot start the file thread: {e}"), 0.0))
            .ok();
        let entries = scene.surfaces.clone();
        let curve_entries = scene.curves.clone();
        let mut app = GonioApp {
            scene,
            view,
            surfaces: Vec::new(),
            curves: Vec::new(),
            notifications,
            generation: 0,
            last_request: None,
            solo: None,
            selected: None,
            camera: Camera::default(),
            screenshot: screenshot.map(ScreenshotTask::new),
            next_id: 1,
            now: 0.0,
            runtime: Runtime {
                worker,
                loader,
                files,
                dialogs: Dialogs::new(Arc::new(system_dialog)),
                path_prompt: None,
                ctx: ctx.clone(),
                parent_window: None,
                view3d: None,
                persists: true,
            },
            frame_cache: FrameCache::default(),
            counters: Counters::default(),
            study_view: Default::default(),
            representative_view: Default::default(),
            accuracy_view: Default::default(),
            stability_view: Default::default(),
            command_view: Default::default(),
        };
        app.scene.surfaces.clear();
        app.scene.curves.clear();
        for entry in entries {
            app.add_surface_entry(entry);
        }
        for entry in curve_entries {
            app.add_curve_entry(entry);
        }
        app
    }

    fn fresh_id(&mut self) -> u64 {
        let id = self.next_id;
        self.next_id += 1;
        id
    }

    fn add_surface_entry(&mut self, entry: SurfaceEntry) -> u64 {
        let id = self.fresh_id();
        let levelling = self.scene.levelling;
        if let Some(loader) = &self.runtime.loader {
            loader.request(LoadRequest::Surface {
                slot: id,
                source: entry.source.clone(),
                levelling,
                edges: self.scene.edges,
            });
        }
        self.scene.surfaces.push(entry.clone());
        self.surfaces.push(SurfaceSlot {
            id,
            entry,
            status: SlotStatus::Loading,
            levelling,
            reload: false,
            result: None,
            result_generation: 0,
            model: None,
            answer: None,
            trace_error: None,
            load_progress: None,
            paths: None,
            paths_for: None,
            paths_requested: None,
        });
        if self.selected.is_none() {
            self.selected = Some(id);
        }
        id
    }

    fn add_curve_entry(&mut self, entry: CurveEntry) -> u64 {
        let id = self.fresh_id();
        if let Some(loader) = &self.runtime.loader {
            loader.request(LoadRequest::Curve {
                slot: id,
                path: entry.path.clone(),
            });
        }
        self.scene.curves.push(entry.clone());
        self.curves.push(CurveSlot {
            id,
            entry,
            curve: None,
            choices: Vec::new(),
            error: None,
        });
        id
    }

    fn remember_recent(&mut self, path: &Path) {
        self.view.recent_files.retain(|p| p != path);
        self.view.recent_files.insert(0, path.to_path_buf());
        self.view.recent_files.truncate(10);
    }

    /// Adds a height-map file to the scene (loaded in the background). Returns its slot id.
    pub fn open_surface(&mut self, path: impl AsRef<Path>) -> u64 {
        let path = path.as_ref().to_path_buf();
        self.remember_recent(&path);
        let colour = self.scene.next_colour();
        let id = self.add_surface_entry(SurfaceEntry::new(SurfaceSource::File(path), colour));
        self.selected = Some(id);
        id
    }

    /// Adds a synthetic surface. Another map of a grade and objective already listed gets the next
    /// free seed, so that adding a grade again gives a new sample of it (for the gloss dispersion
    /// over maps) rather than the same map twice.
    pub fn add_synthetic(&mut self, mut source: SurfaceSource) -> u64 {
        while self.surfaces.iter().any(|s| s.entry.source == source) {
            match &mut source {
                SurfaceSource::Synthetic { seed, .. } => *seed = seed.wrapping_add(1),
                SurfaceSource::File(_) | SurfaceSource::FileChannel { .. } => break,
            }
        }
        let colour = self.scene.next_colour();
        let id = self.add_surface_entry(SurfaceEntry::new(source, colour));
        self.selected = Some(id);
        id
    }

    /// Adds a measured-curve CSV (angle_deg,value) to the plot. Returns its slot id.
    pub fn open_curve(&mut self, path: impl AsRef<Path>) -> u64 {
        let path = path.as_ref().to_path_buf();
        self.remember_recent(&path);
        let colour = self.scene.next_colour();
        self.add_curve_entry(CurveEntry {
            path,
            colour,
            visible: true,
            surface: None,
            column: None,
        })
    }

    /// Opens a file by its extension: `.csv` is a measured curve, `.json` a scene, anything else a
    /// height map.
    pub fn open_any(&mut self, path: impl AsRef<Path>) {
        let path = path.as_ref();
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("csv") => {
                self.open_curve(path);
            }
            Some("json") => self.open_scene(path),
            _ => {
                self.open_surface(path);
            }
        }
    }

    /// Removes a surface (measured curves associated with it lose the association).
    pub fn remove_surface(&mut self, id: u64) {
        if let Some(index) = self.surfaces.iter().position(|s| s.id == id) {
            self.surfaces.remove(index);
            if index < self.scene.surfaces.len() {
                self.scene.surfaces.remove(index);
            }
            for curve in &mut self.curves {
                curve.entry.surface = match curve.entry.surface {
                    Some(s) if s == index => None,
                    Some(s) if s > index => Some(s - 1),
                    other => other,
                };
            }
        }
        if self.solo == Some(id) {
            self.solo = None;
        }
        if self.selected == Some(id) {
            self.selected = self.surfaces.first().map(|s| s.id);
        }
    }

    /// Makes surface `index` (in the scene's list) the reference of the "to a reference"
    /// normalisation.
    pub fn set_reference(&mut self, index: usize) {
        for (k, slot) in self.surfaces.iter_mut().enumerate() {
            slot.entry.reference = k == index;
        }
    }

    /// Shows the curve named `name` of measured-curve file `curve_id` (one of its value columns);
    /// false when the file has no such curve (or is not read yet).
    pub fn choose_curve_column(&mut self, curve_id: u64, name: &str) -> bool {
        let chosen = self
            .curves
            .iter_mut()
            .find(|c| c.id == curve_id)
            .is_some_and(|c| c.choose(name));
        if chosen {
            self.sync_scene_lists();
        }
        chosen
    }

    /// Says which surface (index in the scene's list) measured curve `curve_id` was measured on.
    pub fn associate_curve(&mut self, curve_id: u64, surface: Option<usize>) {
        if let Some(curve) = self.curves.iter_mut().find(|c| c.id == curve_id) {
            curve.entry.surface = surface.filter(|s| *s < self.surfaces.len());
        }
    }

    /// Where the indicatrix plot was drawn last frame (points).
    pub fn plot_rect(&self) -> Option<egui::Rect> {
        self.frame_cache.plot_rect
    }

    /// The plot's y-axis label last frame and its length on screen (points).
    pub fn plot_y_label(&self) -> (&str, f32) {
        let (text, length) = &self.frame_cache.plot_y_label;
        (text, *length)
    }

    /// The display options.
    pub fn view(&self) -> &ViewSettings {
        &self.view
    }
    /// The display options, to change.
    pub fn view_mut(&mut self) -> &mut ViewSettings {
        &mut self.view
    }

    /// Saves the indicatrix plot, as drawn, to a PNG file: asks the integration for a screenshot of
    /// the window; the screenshot callback only hands the image to the file thread, which crops,
    /// encodes and writes it (atomically) and answers with a notification.
    pub fn export_plot_png(&mut self, path: impl AsRef<Path>) -> Result<(), String> {
        let path = path.as_ref().to_path_buf();
        let outcome = match (self.frame_cache.plot_rect, &self.runtime.files) {
            (None, _) => Err("the plot has not been drawn yet".to_string()),
            (_, None) => Err("the file thread is not running".to_string()),
            (Some(rect), Some(files)) => {
                let pixels_per_point = self.runtime.ctx.pixels_per_point();
                let sender = files.sender();
                let repaint = self.runtime.ctx.clone();
                self.runtime.ctx.request_screenshot(move |image| {
                    // The file thread has gone only when the app is closing.
                    let _ = sender.submit(FileJob::ExportPlotPng {
                        path,
                        image,
                        rect,
                        pixels_per_point,
                    });
                    repaint.request_repaint();
                });
                Ok(())
            }
        };
        if let Err(error) = &outcome {
            self.notifications
                .error(format!("cannot export the plot: {error}"), self.now);
        }
        outcome
    }

    /// Saves a screenshot of the whole window to `path` once loading and tracing are done (the
    /// window stays open; a notification says when it is written). The PNG is encoded and written
    /// off the UI thread.
    pub fn save_screenshot(&mut self, path: impl AsRef<Path>) {
        self.screenshot = Some(ScreenshotTask::new_keep_open(path.as_ref().to_path_buf()));
    }

    /// Queues a job on the file thread; an error (no thread) becomes a notification.
    pub(crate) fn submit_file_job(&mut self, job: FileJob) -> Result<(), String> {
        let outcome = match &self.runtime.files {
            Some(files) => files.submit(job),
            None => Err("the file thread is not running".to_string()),
        };
        if let Err(error) = &outcome {
            self.notifications.error(error.clone(), self.now);
        }
        outcome
    }

    /// Turns the file thread's answers into scenes and notifications.
    fn handle_file_outcome(&mut self, outcome: FileOutcome) {
        match outcome {
            FileOutcome::SceneRead { path, result } => match result {
                Ok(parsed) => {
                    let (scene, view) = *parsed;
                    self.set_scene(scene);
                    if let Some(view) = view {
                        let recent = std::mem::take(&mut self.view.recent_files);
                        self.view = ViewSettings {
                            recent_files: recent,
                            ..view
                        };
                    }
                    self.notifications
                        .info(format!("opened scene {}", path.display()), self.now);
                }
                Err(e) => self.notifications.error(
                    format!("cannot open scene {}: {e}", path.display()),
                    self.now,
                ),
            },
            FileOutcome::Written { path, kind, result } => match result {
                Ok(()) => self.notifications.info(kind.success_text(&path), self.now),
                Err(e) => self.notifications.error(kind.failure_text(&e), self.now),
            },
        }
    }

    /// Removes a measured curve.
    pub fn remove_curve(&mut self, id: u64) {
        if let Some(index) = self.curves.iter().position(|c| c.id == id) {
            self.curves.remove(index);
            if index < self.scene.curves.len() {
                self.scene.curves.remove(index);
            }
        }
    }

    /// Replaces the whole scene (surfaces are reloaded).
    pub fn set_scene(&mut self, scene: Scene) {
        let entries = scene.surfaces.clone();
        let curves = scene.curves.clone();
        self.scene = Scene {
            surfaces: Vec::new(),
            curves: Vec::new(),
            ..scene
        };
        self.surfaces.clear();
        self.curves.clear();
        self.selected = None;
        self.solo = None;
        for entry in entries {
            self.add_surface_entry(entry);
        }
        for entry in curves {
            self.add_curve_entry(entry);
        }
    }

    /// Opens a scene JSON file: read and parsed on the file thread, applied when it arrives
    /// (errors become notifications).
    pub fn open_scene(&mut self, path: &Path) {
        let _ = self.submit_file_job(FileJob::ReadScene {
            path: path.to_path_buf(),
        });
    }

    /// Saves the scene as JSON (atomically, on the file thread; a notification says when it is
    /// written). Errors only when the job could not be queued.
    pub fn save_scene(&mut self, path: &Path) -> Result<(), String> {
        self.sync_scene_lists();
        self.submit_file_job(FileJob::SaveScene {
            path: path.to_path_buf(),
            scene: Box::new(self.scene.clone()),
            view: Box::new(self.view.clone()),
        })
    }

    /// Writes the indicatrices of the visible surfaces as CSV (atomically, on the file thread; a
    /// notification says when it is written). Errors when there is nothing to export yet.
    pub fn export_indicatrix(&mut self, path: &Path) -> Result<(), String> {
        let curves: Vec<(String, TraceResult)> = self
            .surfaces
            .iter()
            .filter(|s| self.is_shown(s))
            .filter_map(|s| s.result.as_ref().map(|r| (s.label(), r.clone())))
            .collect();
        if curves.is_empty() {
            let error = "no indicatrix to export yet".to_string();
            self.notifications.error(error.clone(), self.now);
            return Err(error);
        }
        self.submit_file_job(FileJob::ExportIndicatrix {
            path: path.to_path_buf(),
            curves,
        })
    }

    /// Writes the BRDF of the selected surface's exit hemisphere as CSV (the columns of `gonio
    /// brdf`, with no standard error: one trace), atomically on the file thread. Errors when that
    /// surface has no finished trace yet.
    pub fn export_brdf(&mut self, path: &Path) -> Result<(), String> {
        let slot = self
            .selected
            .and_then(|id| self.surfaces.iter().find(|s| s.id == id))
            .or_else(|| self.surfaces.iter().find(|s| self.is_shown(s)));
        let result = slot
            .and_then(|s| s.result.as_ref())
            .filter(|r| r.hemisphere.is_some())
            .cloned();
        let Some(result) = result else {
            let error = "no exit hemisphere to export yet".to_string();
            self.notifications.error(error.clone(), self.now);
            return Err(error);
        };
        self.submit_file_job(FileJob::ExportBrdf {
            path: path.to_path_buf(),
            result: Box::new(result),
            phi_deg: self.scene.lamp_phi_deg,
        })
    }

    /// Whether a surface is drawn (its visibility and the solo choice).
    pub fn is_shown(&self, slot: &SurfaceSlot) -> bool {
        match self.solo {
            Some(id) => slot.id == id,
            None => slot.entry.visible,
        }
    }

    // ---- background work ----

    /// Handles loader and worker answers and sends a new trace request when the scene changed.
    pub(crate) fn pump(&mut self) {
        self.sync_scene_lists();
        match self.runtime.dialogs.poll() {
            Some((request, DialogAnswer::Chosen(path))) => {
                self.handle_dialog_answer(request.purpose, path)
            }
            Some((request, DialogAnswer::Unavailable(reason))) => {
                self.notifications.warning(
                    format!("no file dialog: {reason}; type the path instead"),
                    self.now,
                );
                self.runtime.path_prompt = Some(PathPrompt::new(request, reason));
            }
            Some((_, DialogAnswer::Cancelled)) | None => {}
        }
        let file_outcomes = self
            .runtime
            .files
            .as_ref()
            .map(|f| f.poll())
            .unwrap_or_default();
        for outcome in file_outcomes {
            self.handle_file_outcome(outcome);
        }
        let load_messages = self
            .runtime
            .loader
            .as_ref()
            .map(|l| l.poll())
            .unwrap_or_default();
        for message in load_messages {
            self.handle_load(message);
        }
        self.reload_for_levelling();
        let worker_messages = self
            .runtime
            .worker
            .as_ref()
            .map(|w| w.poll())
            .unwrap_or_default();
        for message in worker_messages {
            self.handle_worker(message);
        }
        self.dispatch_if_changed();
        self.request_paths_if_needed();
    }

    /// Shows a file dialog on its own thread; the answer is handled by a later frame.
    pub(crate) fn ask(&mut self, request: DialogRequest) {
        if let Err(e) =
            self.runtime
                .dialogs
                .show(&self.runtime.ctx, request, self.runtime.parent_window)
        {
            self.notifications.error(e, self.now);
        }
    }

    /// Replaces the system's file dialog (tests script the user's answers).
    pub fn set_dialog_backend(&mut self, backend: DialogBackend) {
        self.runtime.dialogs = Dialogs::new(backend);
    }

    /// Whether a file dialog (or the path field standing in for one) is open.
    pub fn is_dialog_open(&self) -> bool {
        self.runtime.dialogs.is_open() || self.runtime.path_prompt.is_some()
    }

    /// The path field standing in for the system's dialog, while it is open.
    pub fn path_prompt(&self) -> Option<&PathPrompt> {
        self.runtime.path_prompt.as_ref()
    }

    /// Draws the path field when it is open and acts on its answer.
    pub(crate) fn path_prompt_ui(&mut self, ctx: &egui::Context) {
        let Some(prompt) = &mut self.runtime.path_prompt else {
            return;
        };
        match prompt.ui(ctx) {
            Some(PromptOutcome::Chosen(path)) => {
                let purpose = prompt.request.purpose;
                self.runtime.path_prompt = None;
                self.handle_dialog_answer(purpose, path);
            }
            Some(PromptOutcome::Cancelled) => self.runtime.path_prompt = None,
            None => {}
        }
    }

    fn handle_dialog_answer(&mut self, purpose: DialogPurpose, path: PathBuf) {
        // Each of these reports its own errors as notifications.
        match purpose {
            DialogPurpose::OpenSurface => {
                self.open_surface(path);
            }
            DialogPurpose::OpenCurve => {
                self.open_curve(path);
            }
            DialogPurpose::OpenScene => self.open_scene(&path),
            DialogPurpose::SaveScene => {
                let _ = self.save_scene(&path);
            }
            DialogPurpose::ExportIndicatrixCsv => {
                let _ = self.export_indicatrix(&path);
            }
            DialogPurpose::ExportBrdfCsv => {
                let _ = self.export_brdf(&path);
            }
            DialogPurpose::ExportPlotPng => {
                let _ = self.export_plot_png(path);
            }
            DialogPurpose::SaveScreenshot => self.save_screenshot(path),
            DialogPurpose::OpenStudyManifest
            | DialogPurpose::ExportGradeStudyCsv
            | DialogPurpose::ExportGradeStudyPng
            | DialogPurpose::ExportRepresentativeCsv
            | DialogPurpose::ExportRepresentativePng => self.handle_study_dialog(purpose, path),
        }
    }

    /// The scene's lists mirror the slots (the panels edit the slots' entries).
    fn sync_scene_lists(&mut self) {
        self.scene.surfaces = self.surfaces.iter().map(|s| s.entry.clone()).collect();
        self.scene.curves = self.curves.iter().map(|c| c.entry.clone()).collect();
    }

    fn reload_for_levelling(&mut self) {
        let levelling = self.scene.levelling;
        let edges = self.scene.edges;
        let Some(loader) = &self.runtime.loader else {
            return;
        };
        for slot in &mut self.surfaces {
            if (slot.levelling != levelling || slot.reload)
                && !matches!(slot.status, SlotStatus::Loading)
            {
                slot.levelling = levelling;
                slot.reload = false;
                slot.status = SlotStatus::Loading;
                slot.load_progress = None;
                loader.request(LoadRequest::Surface {
                    slot: slot.id,
                    source: slot.entry.source.clone(),
                    levelling,
                    edges,
                });
            }
        }
    }

    fn handle_load(&mut self, message: LoadMessage) {
        match message {
            LoadMessage::Progress { slot, progress } => {
                if let Some(target) = self.surfaces.iter_mut().find(|s| s.id == slot) {
                    if matches!(target.status, SlotStatus::Loading) {
                        target.load_progress = Some(progress);
                    }
                }
            }
            LoadMessage::Surface { slot, result } => {
                let now = self.now;
                let Some(target) = self.surfaces.iter_mut().find(|s| s.id == slot) else {
                    return;
                };
                target.load_progress = None;
                match result {
                    Ok(surface) => {
                        for warning in &surface.warnings {
                            self.notifications
                                .warning(format!("{}: {warning}", target.label()), now);
                        }
                        if let Err(e) = &surface.roughness {
                            self.notifications.warning(
                                format!("{}: no roughness parameters: {e}", target.label()),
                                now,
                            );
                        }
                        self.notifications.loaded(&target.label(), now);
                        target.status = SlotStatus::Ready(surface);
                    }
                    Err(error) => {
                        self.notifications
                            .error(format!("cannot load {}: {error}", target.label()), now);
                        target.status = SlotStatus::Failed(error);
                    }
                }
            }
            LoadMessage::Curve { slot, result } => {
                let now = self.now;
                let Some(target) = self.curves.iter_mut().find(|c| c.id == slot) else {
                    return;
                };
                match result {
                    Ok(curves) => {
                        let chosen = target
                            .entry
                            .column
                            .as_ref()
                            .and_then(|name| curves.iter().find(|c| &c.name == name))
                            .or(curves.first())
                            .cloned();
                        let Some(curve) = chosen else {
                            return;
                        };
                        let more = match curves.len() {
                            1 => String::new(),
                            n => format!(", column {} of {n}", curve.name),
                        };
                        self.notifications.info(
                            format!(
                                "loaded measured curve {} ({} points{more})",
                                target.label(),
                                curve.points.len()
                            ),
                            now,
                        );
                        target.curve = Some(curve);
                        target.choices = curves;
                    }
                    Err(error) => {
                        self.notifications
                            .error(format!("cannot read measured curve: {error}"), now);
                        target.error = Some(error);
                    }
                }
            }
        }
    }

    fn handle_worker(&mut self, message: WorkerMessage) {
        if message.generation() != self.generation {
            return;
        }
        match message {
            WorkerMessage::Progress { slot, result, .. } => {
                if let Some(target) = self.surfaces.iter_mut().find(|s| s.id == slot) {
                    if target.result_generation != self.generation {
                        target.model = None;
                        target.answer = None;
                    }
                    target.result = Some(*result);
                    target.result_generation = self.generation;
                    target.trace_error = None;
                }
            }
            WorkerMessage::Paths {
                slot,
                paths,
                requested,
                generation,
            } => {
                if let Some(target) = self.surfaces.iter_mut().find(|s| s.id == slot) {
                    target.paths = Some(paths);
                    target.paths_for = Some((generation, requested));
                }
            }
            WorkerMessage::PathsFailed {
                slot,
                requested,
                generation,
                error,
            } => {
                let now = self.now;
                if let Some(target) = self.surfaces.iter_mut().find(|s| s.id == slot) {
                    self.notifications
                        .error(format!("{}: {error}", target.label()), now);
                    target.paths = None;
                    target.paths_for = Some((generation, requested));
                }
            }
            WorkerMessage::Model { slot, values, .. } => {
                if let Some(target) = self.surfaces.iter_mut().find(|s| s.id == slot) {
                    target.model = Some(values);
                }
            }
            WorkerMessage::Answer { slot, answer, .. } => {
                if let Some(target) = self.surfaces.iter_mut().find(|s| s.id == slot) {
                    target.answer = Some(answer);
                }
            }
            WorkerMessage::Failed { slot, error, .. } => {
                let now = self.now;
                if let Some(target) = self.surfaces.iter_mut().find(|s| s.id == slot) {
                    self.notifications
                        .error(format!("trace of {} failed: {error}", target.label()), now);
                    target.trace_error = Some(error);
                }
            }
            WorkerMessage::Finished { .. } => {}
        }
    }

    /// Number of ray paths the 3D view asks for (0 when they are off).
    fn wanted_paths(&self) -> usize {
        if self.view.show_ray_paths {
            self.view.ray_path_count.clamp(1, crate::trace::MAX_PATHS)
        } else {
            0
        }
    }

    fn dispatch_if_changed(&mut self) {
        let config = self.scene.trace_config();
        let paths = self.wanted_paths();
        let ready: Vec<(u64, Arc<LoadedSurface>)> = self
            .surfaces
            .iter()
            .filter(|s| self.is_shown(s))
            .filter_map(|s| s.loaded().map(|l| (s.id, l.clone())))
            .collect();
        let model = self.scene.model_request();
        let key = (
            config.clone(),
            ready
                .iter()
                .map(|(id, l)| (*id, Arc::as_ptr(&l.map) as usize))
                .collect::<Vec<_>>(),
            model,
        );
        if self.last_request.as_ref() == Some(&key) {
            return;
        }
        let previous_config_error = matches!(&self.last_request, Some((Err(_), _, _)));
        self.last_request = Some(key);
        let config = match config {
            Ok(config) => config,
            Err(error) => {
                if !previous_config_error {
                    self.notifications
                        .error(format!("cannot trace: {error}"), self.now);
                }
                return;
            }
        };
        let Some(worker) = &self.runtime.worker else {
            return;
        };
        self.generation += 1;
        let generation = self.generation;
        for slot in &mut self.surfaces {
            if ready.iter().any(|(id, _)| *id == slot.id) {
                if paths > 0 {
                    // Traced with the new request, before its full trace.
                    slot.paths_requested = Some((generation, paths));
                } else {
                    // Stale from now on, and not drawn: dropped so that switching the paths on
                    // never shows another scene's rays.
                    slot.paths = None;
                    slot.paths_for = None;
                }
            }
        }
        let jobs = ready
            .into_iter()
            .map(|(slot, loaded)| TraceJob {
                slot,
                map: loaded.map.clone(),
                field: loaded.field.clone(),
                paths,
                config: config.clone(),
                model_slope: loaded
                    .roughness
                    .as_ref()
                    .ok()
                    .map(|r| r.parameters.sdq)
                    .filter(|_| self.view.show_facet_model),
                model,
            })
            .collect();
        worker.submit(TraceRequest { generation, jobs });
    }

    /// The ray paths of the current trace, when the 3D view shows them and they are missing (just
    /// switched on, or their number changed): asked of the worker's paths thread alone, so the
    /// trace and its result are kept.
    fn request_paths_if_needed(&mut self) {
        let paths = self.wanted_paths();
        if paths == 0 {
            return;
        }
        let Some((Ok(config), _, _)) = &self.last_request else {
            return;
        };
        let Some(worker) = &self.runtime.worker else {
            return;
        };
        let generation = self.generation;
        let wanted = Some((generation, paths));
        let solo = self.solo;
        let mut jobs = Vec::new();
        for slot in &mut self.surfaces {
            let shown = match solo {
                Some(id) => slot.id == id,
                None => slot.entry.visible,
            };
            let Some(loaded) = slot.loaded().cloned().filter(|_| shown) else {
                continue;
            };
            if slot.paths_for == wanted || slot.paths_requested == wanted {
                continue;
            }
            slot.paths_requested = wanted;
            jobs.push(TraceJob {
                slot: slot.id,
                map: loaded.map.clone(),
                field: loaded.field.clone(),
                config: config.clone(),
                model_slope: None,
                paths,
                model: None,
            });
        }
        if !jobs.is_empty() {
            worker.submit_paths(TraceRequest { generation, jobs });
        }
    }

    /// True while a surface or curve is loading, a scene file is being read or an export written,
    /// a trace of the current scene is running, or the ray paths the 3D view shows are on their way.
    pub fn is_busy(&self) -> bool {
        let loading = self
            .surfaces
            .iter()
            .any(|s| matches!(s.status, SlotStatus::Loading))
            || self
                .curves
                .iter()
                .any(|c| c.curve.is_none() && c.error.is_none())
            || self
                .runtime
                .loader
                .as_ref()
                .is_some_and(|l| l.pending() > 0)
            || self.runtime.files.as_ref().is_some_and(|f| f.pending() > 0);
        let tracing = self.surfaces.iter().any(|s| {
            self.is_shown(s)
                && s.loaded().is_some()
                && s.trace_error.is_none()
                && !(s.result_generation == self.generation
                    && s.result.as_ref().is_some_and(|r| r.complete))
        });
        let paths = self.wanted_paths();
        let traced =
            matches!(&self.last_request, Some((Ok(_), _, _))) && self.runtime.worker.is_some();
        let sampling_paths = paths > 0
            && traced
            && self.surfaces.iter().any(|s| {
                self.is_shown(s)
                    && s.loaded().is_some()
                    && s.trace_error.is_none()
                    && s.paths_for != Some((self.generation, paths))
            });
        // The chosen model answers after the trace.
        let answering = traced
            && self.scene.model_request().is_some()
            && self.surfaces.iter().any(|s| {
                self.is_shown(s)
                    && s.loaded().is_some()
                    && s.trace_error.is_none()
                    && s.answer.is_none()
            });
        loading || tracing || sampling_paths || answering
    }

    /// Holds surface loads at their stages (see [`Loader::step_stages`]): each stage waits, once
    /// its progress is reported, until the returned sender gives a step. For tests that watch
    /// the progress bar; None when the app has no loader.
    pub fn step_loads(&self) -> Option<std::sync::mpsc::Sender<()>> {
        self.runtime
            .loader
            .as_ref()
            .map(|loader| loader.step_stages())
    }

    /// Blocks (processing background answers) until nothing is loading or tracing, or `timeout`.
    /// Returns whether the app became idle. Tests call this between harness steps.
    pub fn wait_until_idle(&mut self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        loop {
            self.pump();
            if !self.is_busy() {
                return true;
            }
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    // ---- read-only views for tests and panels ----

    /// The surface the 3D view shows: the one shown alone ("solo"), else the selected one, else
    /// the first.
    pub fn surface_in_3d_view(&self) -> Option<u64> {
        self.solo
            .filter(|id| self.surfaces.iter().any(|s| s.id == *id))
            .or(self.selected)
            .filter(|id| self.surfaces.iter().any(|s| s.id == *id))
            .or_else(|| self.surfaces.first().map(|s| s.id))
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    pub fn scene_mut(&mut self) -> &mut Scene {
        &mut self.scene
    }
    pub fn surfaces(&self) -> &[SurfaceSlot] {
        &self.surfaces
    }
    pub fn curves(&self) -> &[CurveSlot] {
        &self.curves
    }
    /// Every notification posted since start.
    pub fn notifications(&self) -> &[super::notifications::Notification] {
        self.notifications.history()
    }
    /// The grade-study window (its path field, its result).
    pub fn study_view_mut(&mut self) -> &mut super::study_view::StudyView {
        &mut self.study_view
    }
    /// The where-methods-fail window.
    pub fn stability_view_mut(&mut self) -> &mut super::stability_view::StabilityView {
        &mut self.stability_view
    }
    /// The speed-accuracy window.
    pub fn accuracy_view_mut(&mut self) -> &mut super::accuracy_view::AccuracyView {
        &mut self.accuracy_view
    }
    /// The representative-surface window.
    pub fn representative_view_mut(
        &mut self,
    ) -> &mut super::representative_view::RepresentativeView {
        &mut self.representative_view
    }
    /// Generation of the newest trace request.
    pub fn generation(&self) -> u64 {
        self.generation
    }
    /// Whether the 3D view has a GPU to draw with.
    pub fn has_3d_view(&self) -> bool {
        self.runtime.view3d.is_some()
    }

    /// Saves the scene and view settings to eframe storage for the next start (nothing in a
    /// screenshot run).
    pub fn persist(&self, storage: &mut dyn eframe::Storage) {
        if self.runtime.persists {
            eframe::set_value(storage, SCENE_KEY, &self.scene);
            eframe::set_value(storage, VIEW_KEY, &self.view);
        }
    }
}
