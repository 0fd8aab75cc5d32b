//! The scene: what the user set up (surfaces, lamp, receptor, material, tracing options).
//!
//! Everything here is plain data, serialisable, persisted between runs with eframe's storage and
//! saved/opened as a scene JSON file. Angles are kept in degrees and lengths in micrometres because
//! that is how the controls show them; [`Scene::trace_config`] converts to the engine's SI units.

use crate::optics::{ComplexIndex, Material, Polarisation};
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
    /// A height map file in any format gonio reads.
    File(PathBuf),
}

impl SurfaceSource {
    /// The bundled example the app starts on: synthetic JET+ at x50, 512 x 410 points.
    pub fn default_example() -> Self {
        SurfaceSource::Synthetic {
            grade: PaperGrade::JetPlus,
            magnification: 3,
            nx: 512,
            ny: 410,
            seed: 1,
        }
    }

    /// Short name for lists and legends.
    pub fn label(&self) -> String {
        match self {
            SurfaceSource::Synthetic {
                grade,
                magnification,
                ..
            } => {
                let objective = MAGNIFICATIONS
                    .get(*magnification)
                    .map(|m| m.label)
                    .unwrap_or("x?");
                format!("{} {objective} (synthetic)", grade.name())
            }
            SurfaceSource::File(path) => path
                .file_name()
                .map(|name| name.to_string_lossy().into_owned())
                .unwrap_or_else(|| path.display().to_string()),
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
}

/// A measured indicatrix loaded from CSV.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurveEntry {
    pub path: PathBuf,
    pub colour: [u8; 3],
    pub visible: bool,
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
            surfaces: vec![SurfaceEntry {
                source: SurfaceSource::default_example(),
                colour: PALETTE[0],
                visible: true,
            }],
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

    /// The engine's trace request for this scene. Progress is reported about 16 times per trace.
    pub fn trace_config(&self) -> Result<TraceConfig, String> {
        let material = self.material()?;
        let rays = self.rays.max(1);
        let batch_rays = (rays / 16).div_ceil(CHUNK_RAYS).max(1) * CHUNK_RAYS;
        let config = TraceConfig {
            lamp: Lamp {
                theta: self.lamp_theta_deg.to_radians(),
                phi: self.lamp_phi_deg.to_radians(),
                radius: self.lamp_radius_um * 1e-6,
                distance: self.lamp_distance_um * 1e-6,
                spread: self.lamp_spread_deg.to_radians(),
                sampling: LampSampling::Fibonacci,
            },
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
            ..TraceConfig::default()
        };
        config.validate().map_err(|e| e.to_string())?;
        Ok(config)
    }

    /// The next unused palette colour.
    pub fn next_colour(&self) -> [u8; 3] {
        let used = self.surfaces.len() + self.curves.len();
        PALETTE[used % PALETTE.len()]
    }
}

/// Display options (persisted with the scene but not part of a scene file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ViewSettings {
    pub log_scale: bool,
    pub show_single_scatter: bool,
    pub show_facet_model: bool,
    /// Every curve divided by its own maximum (otherwise measured curves are scaled to the first
    /// simulated one's maximum).
    pub normalise_to_max: bool,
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
            normalise_to_max: false,
            z_exaggeration: 1.0,
            recent_files: Vec::new(),
            show_timings: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scene_is_the_papers_setup() {
        let config = Scene::default().trace_config().unwrap();
        assert!((config.lamp.theta.to_degrees() - 75.0).abs() < 1e-12);
        assert_eq!(config.rays, 50_000);
        assert_eq!(config.batch_rays % CHUNK_RAYS, 0);
        assert!(
            config.batch_rays < config.rays,
            "progress comes in several batches"
        );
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
    fn scene_round_trips_through_json() {
        let mut scene = Scene::default();
        scene.surfaces.push(SurfaceEntry {
            source: SurfaceSource::File("a/b.al3d".into()),
            colour: PALETTE[1],
            visible: false,
        });
        let json = serde_json::to_string(&scene).unwrap();
        let back: Scene = serde_json::from_str(&json).unwrap();
        assert_eq!(back, scene);
    }
}
