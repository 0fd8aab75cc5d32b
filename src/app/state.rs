//! The scene: what the user set up (surfaces, lamp, receptor, material, tracing options).
//!
//! Everything here is plain data, serialisable, persisted between runs with eframe's storage and
//! saved/opened as a scene JSON file. Angles are kept in degrees and lengths in micrometres because
//! that is how the controls show them; [`Scene::trace_config`] converts to the engine's SI units.

use crate::optics::{ComplexIndex, Material, Polarisation};
use crate::study::model_choice::{ModelChoice, ModelRequest, MIN_PRECISION};
use crate::study::MAGNIFICATIONS;
use crate::surface::synthesis::PaperGrade;
use crate::surface::Levelling;
use crate::trace::{DiskReceptor, EdgeMode, Lamp, LampSampling, Receptor, TraceConfig, CHUNK_RAYS};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Where a surface comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum SurfaceSource {
    /// A synthetic paper grade (a model, not a measurement), `magnification` indexes
    /// [`MAGNIFICATIONS`].
    Synthetic {
        grade: PaperGrade,
        magnification: usize,
        nx: usize,
        ny: usize,
        seed: u64,
    },
    /// A height map file in any format gonio reads (its default channel).
    File(PathBuf),
    /// One channel of a multi-channel file (AFM images), by its index in
    /// `formats::list_channels`.
    FileChannel { path: PathBuf, channel: usize },
}

impl SurfaceSource {
    /// The bundled example the app starts on: synthetic JET+ at x50 over the paper's whole field
    /// (1280 x 1024 points at 160 nm, 205 x 164 µm), so the paper's 25 µm lamp at 75 deg lands on the
    /// map (a smaller field loses a share of the rays through the side).
    pub fn default_example() -> Self {
        Self::paper_field(PaperGrade::JetPlus, 3)
    }

    /// A synthetic grade at objective `magnification` (index into `MAGNIFICATIONS`) over the paper's
    /// image size, 1280 x 1024 points.
    pub fn paper_field(grade: PaperGrade, magnification: usize) -> Self {
        SurfaceSource::Synthetic {
            grade,
            magnification,
            nx: crate::study::PAPER_NX,
            ny: crate::study::PAPER_NY,
            seed: 1,
        }
    }

    /// The grade a map is taken to be of until the user names one: a synthetic map's grade, or a
    /// file's name without its extension and a trailing map number (`jet_plus_03.x3p` and
    /// `jet_plus-4.sur` are both of `jet_plus`).
    pub fn default_grade(&self) -> String {
        match self {
            SurfaceSource::Synthetic { grade, .. } => grade.name().to_owned(),
            SurfaceSource::File(path) | SurfaceSource::FileChannel { path, .. } => {
                let stem = path
                    .file_stem()
                    .map(|stem| stem.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let base = stem
                    .trim_end_matches(|c: char| c.is_ascii_digit())
                    .trim_end_matches(['_', '-', ' ', '.', '#']);
                if base.is_empty() {
                    stem
                } else {
                    base.to_owned()
                }
            }
        }
    }

    /// Short name for lists and legends.
    pub fn label(&self) -> String {
        match self {
            SurfaceSource::Synthetic {
                grade,
                magnification,
                seed,
                ..
            } => {
                let objective = MAGNIFICATIONS
                    .get(*magnification)
                    .map(|m| m.label)
                    .unwrap_or("x?");
                // Further maps of a grade (seed 2, 3...) are named by their seed.
                if *seed == 1 {
                    format!("{} {objective} (synthetic)", grade.name())
                } else {
                    format!("{} {objective} (synthetic, seed {seed})", grade.name())
                }
            }
            SurfaceSource::File(path) => path
                .file_name()
                .map(|name| name.to_string_lossy().into_owned())
                .unwrap_or_else(|| path.display().to_string()),
            SurfaceSource::FileChannel { path, channel } => format!(
                "{} [channel {channel}]",
                SurfaceSource::File(path.clone()).label()
            ),
        }
    }

    /// The file read, for file sources.
    pub fn path(&self) -> Option<&std::path::Path> {
        match self {
            SurfaceSource::Synthetic { .. } => None,
            SurfaceSource::File(path) | SurfaceSource::FileChannel { path, .. } => Some(path),
        }
    }
}

/// One surface of the scene with its display colour.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurfaceEntry {
    pub source: SurfaceSource,
    /// sRGB colour shared by every plot of this surface.
    pub colour: [u8; 3],
    pub visible: bool,
    /// The reference grade of the "to a reference" normalisation (the paper's Table 2 divides
    /// every grade by JET+). At most one surface is the reference.
    #[serde(default)]
    pub reference: bool,
    /// The grade (the kind of paper) this map is of, when the user named it: the gloss dispersion
    /// (the paper's Table 3) is taken over repeat maps of one grade. None: see
    /// [`SurfaceSource::default_grade`].
    #[serde(default)]
    pub grade: Option<String>,
}

impl SurfaceEntry {
    /// A visible, non-reference entry.
    pub fn new(source: SurfaceSource, colour: [u8; 3]) -> Self {
        SurfaceEntry {
            source,
            colour,
            visible: true,
            reference: false,
            grade: None,
        }
    }

    /// The grade this map is of: the user's name for it, else [`SurfaceSource::default_grade`].
    pub fn grade(&self) -> String {
        self.grade
            .as_deref()
            .map(str::trim)
            .filter(|name| !name.is_empty())
            .map(str::to_owned)
            .unwrap_or_else(|| self.source.default_grade())
    }
}

/// A measured indicatrix loaded from CSV.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurveEntry {
    pub path: PathBuf,
    pub colour: [u8; 3],
    pub visible: bool,
    /// Index (in the scene's surfaces) of the surface this curve was measured on, if any: the
    /// "to a reference" normalisation divides measured curves by the peak of the reference
    /// surface's measured curve.
    #[serde(default)]
    pub surface: Option<usize>,
    /// The value column shown, by its name, for a file with several curves (None: the first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<String>,
}

/// How the indicatrices are scaled before they are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Normalisation {
    /// Simulated curves as fractions of the incident energy; measured curves scaled to the peak of
    /// the simulated curve of their surface.
    #[default]
    Raw,
    /// Every curve divided by its own maximum (compare shapes).
    OwnMax,
    /// Every simulated curve divided by the reference surface's simulated peak, every measured
    /// curve by the peak of the reference's measured curve (the paper's Table 2, normalised to JET+).
    Reference,
}

/// Colours given to surfaces and curves in turn (colour-blind friendly, Okabe-Ito).
pub const PALETTE: [[u8; 3]; 8] = [
    [0, 114, 178],
    [213, 94, 0],
    [0, 158, 115],
    [204, 121, 167],
    [230, 159, 0],
    [86, 180, 233],
    [240, 228, 66],
    [120, 120, 120],
];

/// The virtual goniometer's set-up. Angles in degrees, lengths in micrometres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Scene {
    /// Lamp polar angle theta from the normal (paper: 75 deg, TAPPI T480).
    pub lamp_theta_deg: f64,
    /// Lamp azimuth phi from +x towards +y.
    pub lamp_phi_deg: f64,
    pub lamp_radius_um: f64,
    pub lamp_distance_um: f64,
    /// Half-angle of each lamp point's cone of directions (0: collimated, as in the paper).
    pub lamp_spread_deg: f64,
    /// Half-angle of the angular receptor's acceptance cone.
    pub aperture_deg: f64,
    /// Whether the paper's disk receptor is measured too.
    pub disk_receptor: bool,
    pub receptor_radius_um: f64,
    pub receptor_distance_um: f64,
    /// Real part of the refractive index (paper coatings: about 1.5).
    pub index_n: f64,
    /// Extinction coefficient (0 for a dielectric).
    pub index_k: f64,
    pub polarisation: Polarisation,
    pub rays: usize,
    pub max_bounces: u32,
    pub edges: EdgeMode,
    pub levelling: Levelling,
    /// Wavelength for the analytic models and the validity report (paper: 550 nm).
    pub wavelength_nm: f64,
    /// The model that answers for the gloss beside the trace (the trace alone by default).
    pub model: ModelChoice,
    /// Relative precision of the gloss the Auto model must reach.
    pub precision: f64,
    pub surfaces: Vec<SurfaceEntry>,
    pub curves: Vec<CurveEntry>,
}

impl Default for Scene {
    /// The paper's set-up at x50 on the bundled synthetic JET+ example.
    fn default() -> Self {
        Scene {
            lamp_theta_deg: 75.0,
            lamp_phi_deg: 0.0,
            lamp_radius_um: 25.0,
            lamp_distance_um: 1000.0,
            lamp_spread_deg: 0.0,
            aperture_deg: 2.0,
            disk_receptor: true,
            receptor_radius_um: 25.0,
            receptor_distance_um: 1000.0,
            index_n: 1.5,
            index_k: 0.0,
            polarisation: Polarisation::Unpolarised,
            rays: 50_000,
            max_bounces: 100,
            edges: EdgeMode::Clip,
            levelling: Levelling::Plane,
            wavelength_nm: 550.0,
            model: ModelChoice::Trace,
            precision: 0.01,
            surfaces: vec![SurfaceEntry::new(
                SurfaceSource::default_example(),
                PALETTE[0],
            )],
            curves: Vec::new(),
        }
    }
}

/// A preset geometry (a standard's incidence angle or one of the paper's objectives).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometryPreset {
    pub label: &'static str,
    pub theta_deg: f64,
    /// Receptor half-angle (half the in-plane receptor aperture of the standard).
    pub aperture_deg: f64,
    pub tooltip: &'static str,
}

/// Incidence presets of the gloss standards.
pub const ANGLE_PRESETS: [GeometryPreset; 4] = [
    GeometryPreset {
        label: "TAPPI 75°",
        theta_deg: 75.0,
        aperture_deg: 2.0,
        tooltip:
            "TAPPI T480 / ISO 8254-1: paper gloss at 75° from the normal, the paper's set-up. \
                  100 GU = black glass of n = 1.540.",
    },
    GeometryPreset {
        label: "ISO 20°",
        theta_deg: 20.0,
        aperture_deg: 0.9,
        tooltip:
            "ISO 2813 / ASTM D523 at 20°: for high-gloss surfaces. Receptor 1.8° in the plane of \
                  incidence (half-angle 0.9°). 100 GU = black glass of n = 1.567.",
    },
    GeometryPreset {
        label: "ISO 60°",
        theta_deg: 60.0,
        aperture_deg: 2.2,
        tooltip:
            "ISO 2813 / ASTM D523 at 60°: the general-purpose angle. Receptor 4.4° in the plane \
                  of incidence (half-angle 2.2°).",
    },
    GeometryPreset {
        label: "ISO 85°",
        theta_deg: 85.0,
        aperture_deg: 2.0,
        tooltip:
            "ISO 2813 / ASTM D523 at 85° (grazing): separates matte surfaces. Receptor 4.0° in \
                  the plane of incidence (half-angle 2.0°).",
    },
];

impl Scene {
    /// Applies a standard's incidence and receptor aperture.
    pub fn apply_angle_preset(&mut self, preset: &GeometryPreset) {
        self.lamp_theta_deg = preset.theta_deg;
        self.aperture_deg = preset.aperture_deg;
    }

    /// Applies the paper's lamp and receptor radii for objective `index` of [`MAGNIFICATIONS`]
    /// (250/120/60/25/12 um at 1000 um, Section 4B).
    pub fn apply_magnification_preset(&mut self, index: usize) {
        if let Some(magnification) = MAGNIFICATIONS.get(index) {
            self.lamp_radius_um = magnification.lamp_radius_m * 1e6;
            self.receptor_radius_um = magnification.lamp_radius_m * 1e6;
            self.lamp_distance_um = 1000.0;
            self.receptor_distance_um = 1000.0;
        }
    }

    /// The material of the surface, or an error message for an impossible index.
    pub fn material(&self) -> Result<Material, String> {
        Material::from_index(ComplexIndex::new(self.index_n, self.index_k))
            .map_err(|e| e.to_string())
    }

    /// The engine's lamp for this scene (SI units).
    pub fn lamp(&self) -> Lamp {
        Lamp {
            theta: self.lamp_theta_deg.to_radians(),
            phi: self.lamp_phi_deg.to_radians(),
            radius: self.lamp_radius_um * 1e-6,
            distance: self.lamp_distance_um * 1e-6,
            spread: self.lamp_spread_deg.to_radians(),
            sampling: LampSampling::Fibonacci,
        }
    }

    /// The engine's trace request for this scene. Progress is reported by time: a small first
    /// batch (so the plot appears at once), then batches sized from the measured speed to take
    /// about [`BATCH_SECONDS`] each, whatever the machine (few enough that building and sending
    /// each partial result costs little, often enough that the plot refines live).
    pub fn trace_config(&self) -> Result<TraceConfig, String> {
        let material = self.material()?;
        let rays = self.rays.max(1);
        let batch_rays = FIRST_BATCH_CHUNKS * CHUNK_RAYS;
        let config = TraceConfig {
            lamp: self.lamp(),
            receptor: Receptor {
                aperture: self.aperture_deg.to_radians(),
                disk: self.disk_receptor.then_some(DiskReceptor {
                    radius: self.receptor_radius_um * 1e-6,
                    distance: self.receptor_distance_um * 1e-6,
                    position: None,
                }),
                ..Receptor::default()
            },
            rays,
            material,
            polarisation: self.polarisation,
            edges: self.edges,
            max_bounces: self.max_bounces.max(1),
            batch_rays,
            batch_seconds: BATCH_SECONDS,
            ..TraceConfig::default()
        };
        config.validate().map_err(|e| e.to_string())?;
        Ok(config)
    }

    /// The model request beside the trace: None for the trace alone.
    pub fn model_request(&self) -> Option<ModelRequest> {
        (self.model != ModelChoice::Trace).then(|| ModelRequest {
            choice: self.model,
            precision: self.precision.clamp(MIN_PRECISION, 1.0),
            wavelength_m: self.wavelength_nm.clamp(100.0, 100_000.0) * 1e-9,
            ..ModelRequest::default()
        })
    }

    /// The next unused palette colour.
    pub fn next_colour(&self) -> [u8; 3] {
        let used = self.surfaces.len() + self.curves.len();
        PALETTE[used % PALETTE.len()]
    }
}

/// Chunks of [`CHUNK_RAYS`] rays asked for in the first progress batch: the tracer rounds a batch
/// up to a whole group of lamp rays ([`crate::trace::GROUP_RAYS`]), so the first plot comes after
/// the first group, an estimate over the whole lamp spot.
pub const FIRST_BATCH_CHUNKS: usize = 2;
/// Target duration of each later progress batch, seconds.
pub const BATCH_SECONDS: f64 = 0.05;

/// Display options (persisted with the scene but not part of a scene file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ViewSettings {
    pub log_scale: bool,
    pub show_single_scatter: bool,
    pub show_facet_model: bool,
    /// How curves are scaled: raw, each to its own maximum, or to a reference surface.
    pub normalisation: Normalisation,
    /// The indicatrix as a polar diagram (r = I(t) at angle t from the normal) instead of I(t)
    /// against t.
    pub polar: bool,
    /// Draw a sample of traced ray paths in the 3D view.
    pub show_ray_paths: bool,
    /// How many ray paths to draw.
    pub ray_path_count: usize,
    /// Draw the hemisphere of exit directions (a dome of binned energy) in the 3D view.
    pub show_hemisphere: bool,
    /// Height exaggeration of the 3D view relative to the automatic scale.
    pub z_exaggeration: f32,
    pub recent_files: Vec<PathBuf>,
    /// Show the rays/s readout (off in snapshot tests, where it would make images differ).
    pub show_timings: bool,
}

impl Default for ViewSettings {
    fn default() -> Self {
        ViewSettings {
            log_scale: false,
            show_single_scatter: true,
            show_facet_model: true,
            normalisation: Normalisation::Raw,
            polar: false,
            show_ray_paths: false,
            ray_path_count: 200,
            show_hemisphere: false,
            z_exaggeration: 1.0,
            recent_files: Vec::new(),
            show_timings: true,
        }
    }
}

/// Key of the optional display options in a scene file.
pub const SCENE_VIEW_KEY: &str = "view";

/// Reads a scene file: the [`Scene`] fields, plus optional display options under `"view"` (how the
/// plots and the 3D view were set up: polar, normalisation, ray paths, ...).
pub fn parse_scene_file(text: &str) -> Result<(Scene, Option<ViewSettings>), String> {
    let scene: Scene = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let view = match value.get(SCENE_VIEW_KEY) {
        Some(view) => Some(
            serde_json::from_value::<ViewSettings>(view.clone())
                .map_err(|e| format!("\"{SCENE_VIEW_KEY}\": {e}"))?,
        ),
        None => None,
    };
    Ok((scene, view))
}

/// Writes a scene file with the display options under `"view"` (recent files left out).
pub fn scene_file_json(scene: &Scene, view: &ViewSettings) -> Result<String, String> {
    let mut value = serde_json::to_value(scene).map_err(|e| e.to_string())?;
    let view = ViewSettings {
        recent_files: Vec::new(),
        ..view.clone()
    };
    if let Some(object) = value.as_object_mut() {
        object.insert(
            SCENE_VIEW_KEY.to_string(),
            serde_json::to_value(view).map_err(|e| e.to_string())?,
        );
    }
    serde_json::to_string_pretty(&value).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scene_files_carry_optional_view_settings() {
        let scene = Scene {
            lamp_theta_deg: 60.0,
            ..Scene::default()
        };
        let view = ViewSettings {
            polar: true,
            show_ray_paths: true,
            recent_files: vec!["secret/path.al3d".into()],
            ..ViewSettings::default()
        };
        let json = scene_file_json(&scene, &view).unwrap();
        assert!(!json.contains("secret"));
        let (back, back_view) = parse_scene_file(&json).unwrap();
        assert_eq!(back, scene);
        let back_view = back_view.unwrap();
        assert!(back_view.polar && back_view.show_ray_paths);
        // A plain scene (no "view") still opens.
        let (plain, none) = parse_scene_file(&serde_json::to_string(&scene).unwrap()).unwrap();
        assert_eq!(plain, scene);
        assert!(none.is_none());
        assert!(parse_scene_file("{\"view\": 3}").is_err());
    }

    #[test]
    fn default_scene_is_the_papers_setup() {
        let config = Scene::default().trace_config().unwrap();
        assert!((config.lamp.theta.to_degrees() - 75.0).abs() < 1e-12);
        assert_eq!(config.rays, 50_000);
        assert_eq!(config.batch_rays, FIRST_BATCH_CHUNKS * CHUNK_RAYS);
        assert!(
            config.batch_rays < config.rays / 8,
            "the first batch is small so the plot appears at once"
        );
        assert!(
            config.batch_seconds > 0.0 && config.batch_seconds <= 0.1,
            "later batches are sized by time"
        );
    }

    #[test]
    fn old_view_settings_still_load() {
        // A state saved before the polar, normalisation and 3D-overlay options existed.
        let old = r#"{"log_scale":true,"normalise_to_max":true,"z_exaggeration":2.0}"#;
        let view: ViewSettings = serde_json::from_str(old).unwrap();
        assert!(view.log_scale);
        assert_eq!(view.z_exaggeration, 2.0);
        assert!(!view.polar && !view.show_ray_paths);
        assert_eq!(view.normalisation, Normalisation::Raw);
        let round: ViewSettings = serde_json::from_str(
            &serde_json::to_string(&ViewSettings {
                polar: true,
                ..view
            })
            .unwrap(),
        )
        .unwrap();
        assert!(round.polar);
        // Old scene entries without the reference flag or the curve's surface.
        let entry: SurfaceEntry =
            serde_json::from_str(r#"{"source":{"File":"a.al3d"},"colour":[1,2,3],"visible":true}"#)
                .unwrap();
        assert!(!entry.reference);
        let curve: CurveEntry =
            serde_json::from_str(r#"{"path":"m.csv","colour":[1,2,3],"visible":true}"#).unwrap();
        assert_eq!(curve.surface, None);
    }

    #[test]
    fn magnification_preset_sets_the_papers_radii() {
        let mut scene = Scene::default();
        scene.apply_magnification_preset(0);
        assert!((scene.lamp_radius_um - 250.0).abs() < 1e-9);
        scene.apply_magnification_preset(4);
        assert!((scene.receptor_radius_um - 12.0).abs() < 1e-9);
    }

    #[test]
    fn impossible_index_is_refused() {
        let scene = Scene {
            index_n: -1.0,
            ..Scene::default()
        };
        assert!(scene.trace_config().is_err());
    }

    #[test]
    fn a_map_is_of_its_synthetic_grade_or_of_its_file_name_without_the_map_number() {
        let file = |name: &str| SurfaceEntry::new(SurfaceSource::File(name.into()), PALETTE[0]);
        assert_eq!(file("maps/jet_plus_03.x3p").grade(), "jet_plus");
        assert_eq!(file("jet_plus-4.sur").grade(), "jet_plus");
        assert_eq!(file("coated.al3d").grade(), "coated");
        assert_eq!(file("0042.x3p").grade(), "0042");
        let synthetic = SurfaceEntry::new(
            SurfaceSource::paper_field(PaperGrade::Coated, 3),
            PALETTE[0],
        );
        assert_eq!(synthetic.grade(), PaperGrade::Coated.name());
        let named = SurfaceEntry {
            grade: Some(" Q+ ".into()),
            ..file("a1.x3p")
        };
        assert_eq!(named.grade(), "Q+");
    }

    #[test]
    fn scene_round_trips_through_json() {
        let mut scene = Scene::default();
        scene.surfaces.push(SurfaceEntry {
            visible: false,
            reference: true,
            grade: Some("office".into()),
            ..SurfaceEntry::new(SurfaceSource::File("a/b.al3d".into()), PALETTE[1])
        });
        let json = serde_json::to_string(&scene).unwrap();
        let back: Scene = serde_json::from_str(&json).unwrap();
        assert_eq!(back, scene);
    }
}
