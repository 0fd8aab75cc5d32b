//! The scene: what the user set up in the app (surfaces, lamp, receptor, material, tracing
//! options), as plain serialisable data. The app persists it and saves it as a scene file; `gonio
//! trace --scene` traces a saved one. Angles are kept in degrees and lengths in micrometres
//! because that is how the controls show them; [`Scene::trace_config`] converts to the engine's SI
//! units.

use super::run_config::RunConfig;
use crate::formats::{load, ChannelChoice, ReadOptions};
use crate::optics::{ComplexIndex, Material, Polarisation};
use crate::study::model_choice::{ModelChoice, ModelRequest};
use crate::study::MAGNIFICATIONS;
use crate::surface::synthesis::{paper, PaperGrade};
use crate::surface::{HeightMap, Levelling};
use crate::trace::{EdgeMode, Lamp, LampSampling, Receptor, TraceConfig, CHUNK_RAYS};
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

    /// The height map as read or synthesised (before levelling); the error names the file.
    pub fn load_map(&self) -> Result<HeightMap, String> {
        match self {
            SurfaceSource::Synthetic {
                grade,
                magnification,
                nx,
                ny,
                seed,
            } => {
                let objective = MAGNIFICATIONS
                    .get(*magnification)
                    .ok_or_else(|| format!("no objective number {magnification}"))?;
                paper(*grade, objective, *nx, *ny, *seed).map_err(|e| e.to_string())
            }
            SurfaceSource::File(path) => {
                load(path, &ReadOptions::default()).map_err(|e| format!("{}: {e}", path.display()))
            }
            SurfaceSource::FileChannel { path, channel } => load(
                path,
                &ReadOptions {
                    channel: ChannelChoice::Index(*channel),
                    ..ReadOptions::default()
                },
            )
            .map_err(|e| format!("{}: {e}", path.display())),
        }
    }

    /// The source with a relative file path taken from `folder` (the scene file's) when it names
    /// no file from the working directory.
    pub fn resolved_against(&self, folder: &std::path::Path) -> SurfaceSource {
        let resolve = |path: &PathBuf| {
            if path.is_relative() && !path.exists() && folder.join(path).exists() {
                folder.join(path)
            } else {
                path.clone()
            }
        };
        match self {
            SurfaceSource::Synthetic { .. } => self.clone(),
            SurfaceSource::File(path) => SurfaceSource::File(resolve(path)),
            SurfaceSource::FileChannel { path, channel } => SurfaceSource::FileChannel {
                path: resolve(path),
                channel: *channel,
            },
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
    /// Applies a standard's incidence and receptor aperture; says what changed ("ISO 20°: lamp
    /// θ 20° (was 75°), receptor aperture 0.9° (was 2°)"), or that nothing did.
    pub fn apply_angle_preset(&mut self, preset: &GeometryPreset) -> String {
        let before = self.clone();
        self.lamp_theta_deg = preset.theta_deg;
        self.aperture_deg = preset.aperture_deg;
        preset_changes(preset.label, &before, self)
    }

    /// Applies the paper's lamp and receptor radii for objective `index` of [`MAGNIFICATIONS`]
    /// (250/120/60/25/12 um at 1000 um, Section 4B); says what changed.
    pub fn apply_magnification_preset(&mut self, index: usize) -> String {
        let before = self.clone();
        if let Some(magnification) = MAGNIFICATIONS.get(index) {
            self.lamp_radius_um = magnification.lamp_radius_m * 1e6;
            self.receptor_radius_um = magnification.lamp_radius_m * 1e6;
            self.lamp_distance_um = 1000.0;
            self.receptor_distance_um = 1000.0;
            preset_changes(magnification.label, &before, self)
        } else {
            format!("no objective number {index}")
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
        // The same run `gonio trace --scene` makes (the scene always names its lamp radius, so
        // no map size is needed), plus the 3D view's dome of exit directions and progress by time.
        let mut config = RunConfig::from_scene(self)
            .trace_config(0.0, 0.0)
            .map_err(|e| e.to_string())?;
        config.receptor.hemisphere = Receptor::default().hemisphere;
        config.batch_rays = FIRST_BATCH_CHUNKS * CHUNK_RAYS;
        config.batch_seconds = BATCH_SECONDS;
        Ok(config)
    }

    /// The model request beside the trace: None for the trace alone.
    pub fn model_request(&self) -> Option<ModelRequest> {
        (self.model != ModelChoice::Trace)
            .then(|| RunConfig::from_scene(self).model_request().ok())
            .flatten()
    }

    /// Shell commands that trace each surface of the scene as the app does: `gonio trace FILE`
    /// with every setting as a flag; a synthetic grade is first written by `gonio synth paper`
    /// (a model, not a measurement) and traced from that file.
    pub fn command_lines(&self) -> Vec<String> {
        use super::run_config::{shell_quote, RunConfig};
        let arguments: Vec<String> = RunConfig::from_scene(self)
            .command_line_arguments()
            .iter()
            .map(|word| shell_quote(word))
            .collect();
        let arguments = arguments.join(" ");
        self.surfaces
            .iter()
            .map(|entry| match &entry.source {
                SurfaceSource::Synthetic {
                    grade,
                    magnification,
                    nx,
                    ny,
                    seed,
                } => {
                    let objective = MAGNIFICATIONS
                        .get(*magnification)
                        .map(|m| m.label)
                        .unwrap_or("x50");
                    let file = format!("{}-{objective}-seed{seed}.x3p", grade.name());
                    format!(
                        "gonio synth paper --grade {} --magnification {objective} --nx {nx} --ny {ny} --seed {seed} -o {file} && gonio trace {file} {arguments}",
                        shell_quote(grade.name()),
                        file = shell_quote(&file),
                    )
                }
                SurfaceSource::File(path) => {
                    format!("gonio trace {} {arguments}", shell_quote(&path.display().to_string()))
                }
                SurfaceSource::FileChannel { path, channel } => format!(
                    "gonio trace {} --channel {channel} {arguments}",
                    shell_quote(&path.display().to_string())
                ),
            })
            .collect()
    }

    /// The next unused palette colour.
    pub fn next_colour(&self) -> [u8; 3] {
        let used = self.surfaces.len() + self.curves.len();
        PALETTE[used % PALETTE.len()]
    }
}

/// "LABEL: what NEW (was OLD), ..." for the settings a preset changed, or "LABEL: already set".
fn preset_changes(label: &str, before: &Scene, after: &Scene) -> String {
    let number = |value: f64| format!("{}", (value * 1000.0).round() / 1000.0);
    let settings: [(&str, f64, f64, &str); 6] = [
        ("lamp θ", before.lamp_theta_deg, after.lamp_theta_deg, "°"),
        (
            "receptor aperture",
            before.aperture_deg,
            after.aperture_deg,
            "°",
        ),
        (
            "lamp radius",
            before.lamp_radius_um,
            after.lamp_radius_um,
            " µm",
        ),
        (
            "lamp distance",
            before.lamp_distance_um,
            after.lamp_distance_um,
            " µm",
        ),
        (
            "receptor radius",
            before.receptor_radius_um,
            after.receptor_radius_um,
            " µm",
        ),
        (
            "receptor distance",
            before.receptor_distance_um,
            after.receptor_distance_um,
            " µm",
        ),
    ];
    let changes: Vec<String> = settings
        .iter()
        .filter(|(_, old, new, _)| old != new)
        .map(|(name, old, new, unit)| {
            format!("{name} {}{unit} (was {}{unit})", number(*new), number(*old))
        })
        .collect();
    if changes.is_empty() {
        format!("{label}: already set")
    } else {
        format!("{label}: {}", changes.join(", "))
    }
}

/// Chunks of [`CHUNK_RAYS`] rays asked for in the first progress batch: the tracer rounds a batch
/// up to a whole group of lamp rays ([`crate::trace::GROUP_RAYS`]), so the first plot comes after
/// the first group, an estimate over the whole lamp spot.
pub const FIRST_BATCH_CHUNKS: usize = 2;
/// Target duration of each later progress batch, seconds.
pub const BATCH_SECONDS: f64 = 0.05;

#[cfg(test)]
mod tests {
    use super::*;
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
    fn magnification_preset_sets_the_papers_radii() {
        let mut scene = Scene::default();
        let said = scene.apply_magnification_preset(0);
        assert!((scene.lamp_radius_um - 250.0).abs() < 1e-9);
        assert_eq!(
            said,
            "x5: lamp radius 250 µm (was 25 µm), receptor radius 250 µm (was 25 µm)"
        );
        scene.apply_magnification_preset(4);
        assert!((scene.receptor_radius_um - 12.0).abs() < 1e-9);
        assert_eq!(scene.apply_magnification_preset(4), "x100: already set");
        let said = scene.apply_angle_preset(&ANGLE_PRESETS[1]);
        assert_eq!(
            said,
            "ISO 20°: lamp θ 20° (was 75°), receptor aperture 0.9° (was 2°)"
        );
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
