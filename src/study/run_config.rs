//! A trace run as data: every input that decides the numbers of `gonio trace`, in the units the
//! command line takes them, so that a run's JSON carries what made it and `gonio trace --config`
//! replays it to the last bit.
//!
//! The command line, a replayed JSON and an app scene all go through [`RunConfig`] to reach the
//! tracer: the same arithmetic turns degrees into radians and micrometres into metres on every
//! path, so a value read back from JSON (parsed exactly, serde_json's `float_roundtrip`) gives the
//! same bits. Lengths are stored in metres as the tracer uses them (`lamp_radius_m`, not the µm of
//! `--lamp-radius-um`), so no unit conversion is repeated on a replay.

use super::model_choice::{ModelChoice, ModelRequest, MIN_PRECISION};
use super::scene::Scene;
use super::StudyError;
use crate::optics::{ComplexIndex, Material, Polarisation};
use crate::surface::Levelling;
use crate::trace::{DiskReceptor, EdgeMode, Lamp, LampSampling, TraceConfig};
use serde::{Deserialize, Serialize};

/// The paper's disk receptor of a run (absent: the angular receptor alone).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiskReceptorConfig {
    pub radius_m: f64,
    pub distance_m: f64,
}

/// How the map was read (for files that do not store their scales, or hold several channels).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InputConfig {
    /// Lateral spacing in µm as `--spacing-um` takes it (`DX` or `DX,DY`).
    pub spacing_um: Option<String>,
    /// Metres per height unit (`--z-scale`).
    pub z_scale: Option<f64>,
    /// Channel index or name (`--channel`).
    pub channel: Option<String>,
}

/// Every input of a trace. Missing keys take the command line's defaults, unknown keys are refused
/// (a misspelt key would otherwise be silently ignored).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// Lamp polar angle from the normal, degrees.
    pub theta_deg: f64,
    /// Lamp azimuth from +x towards +y, degrees.
    pub phi_deg: f64,
    /// Lamp rays (the budget of `model = "auto"` is `max_rays`).
    pub rays: usize,
    /// Lamp disk radius, metres. Absent: a third of the map's smaller side
    /// ([`Lamp::radius_fitting`]); a run's JSON always gives the radius it used.
    pub lamp_radius_m: Option<f64>,
    pub lamp_distance_m: f64,
    /// Half-angle of each lamp point's cone of directions, degrees (0: collimated).
    pub lamp_spread_deg: f64,
    /// Lamp points on the Fibonacci lattice or stratified and jittered.
    pub lamp_sampling: LampSampling,
    /// `--jitter`: the same as `lamp_sampling = "jittered"` (either one jitters).
    pub jitter: bool,
    /// Half-angle of the angular receptor's cone, degrees.
    pub aperture_deg: f64,
    pub receptor: Option<DiskReceptorConfig>,
    /// Complex refractive index n + ik of the surface.
    pub n: f64,
    pub k: f64,
    pub polarisation: Polarisation,
    /// A perfect mirror (R = 1) instead of Fresnel (n and k are then unused).
    pub mirror: bool,
    /// Albedo of the Lambertian bulk term.
    pub diffuse_albedo: f64,
    pub edges: EdgeMode,
    pub max_bounces: u32,
    /// Weight below which Russian roulette decides whether a ray goes on.
    pub roulette_threshold: f64,
    pub seed: u64,
    /// Levelling of the map before tracing.
    pub level: Levelling,
    /// Worker threads (absent: all cores). The numbers do not depend on it.
    pub threads: Option<usize>,
    pub model: ModelChoice,
    /// Relative precision of `model = "auto"`.
    pub precision: f64,
    /// Wavelength of the analytic models and the Rayleigh exponent, nm.
    pub wavelength_nm: f64,
    /// Ray budget of `model = "auto"`.
    pub max_rays: usize,
    pub input: InputConfig,
}

impl Default for RunConfig {
    /// The command line's defaults: the paper's 75 deg lamp, 50 000 rays, n = 1.5.
    fn default() -> Self {
        let trace = TraceConfig::default();
        let request = ModelRequest::default();
        RunConfig {
            theta_deg: 75.0,
            phi_deg: 0.0,
            rays: 50_000,
            lamp_radius_m: None,
            lamp_distance_m: 1e-3,
            lamp_spread_deg: 0.0,
            lamp_sampling: LampSampling::Fibonacci,
            jitter: false,
            aperture_deg: 2.0,
            receptor: None,
            n: 1.5,
            k: 0.0,
            polarisation: Polarisation::Unpolarised,
            mirror: false,
            diffuse_albedo: 0.0,
            edges: EdgeMode::Clip,
            max_bounces: 100,
            roulette_threshold: trace.roulette_threshold,
            seed: 1,
            level: Levelling::Plane,
            threads: None,
            model: ModelChoice::Trace,
            precision: request.precision,
            wavelength_nm: 550.0,
            max_rays: request.max_rays,
            input: InputConfig::default(),
        }
    }
}

impl RunConfig {
    /// The material: Fresnel of n + ik, or the perfect mirror.
    pub fn material(&self) -> Result<Material, StudyError> {
        if self.mirror {
            Ok(Material::perfect_mirror())
        } else {
            Material::from_index(ComplexIndex::new(self.n, self.k))
                .map_err(|e| StudyError::InvalidParameter(e.to_string()))
        }
    }

    /// The lamp sampling the run uses (`jitter` or `lamp_sampling`).
    pub fn sampling(&self) -> LampSampling {
        if self.jitter {
            LampSampling::Jittered
        } else {
            self.lamp_sampling
        }
    }

    /// The tracer's configuration for a (levelled) map of the given extent, checked. The hemisphere
    /// of exit directions is not binned; batching stays at its defaults (it never changes the
    /// numbers).
    pub fn trace_config(
        &self,
        map_width_m: f64,
        map_height_m: f64,
    ) -> Result<TraceConfig, StudyError> {
        let mut config = TraceConfig::goniometer(
            self.theta_deg,
            self.phi_deg,
            self.aperture_deg,
            self.rays,
            self.material()?,
            self.max_bounces,
            self.seed,
        );
        config.lamp.radius = self
            .lamp_radius_m
            .unwrap_or_else(|| Lamp::radius_fitting(map_width_m, map_height_m, config.lamp.theta));
        config.lamp.distance = self.lamp_distance_m;
        config.lamp.spread = self.lamp_spread_deg.to_radians();
        config.lamp.sampling = self.sampling();
        config.receptor.disk = self.receptor.map(|disk| DiskReceptor {
            radius: disk.radius_m,
            distance: disk.distance_m,
            position: None,
        });
        config.receptor.hemisphere = None;
        config.polarisation = self.polarisation;
        config.diffuse_albedo = self.diffuse_albedo;
        config.edges = self.edges;
        config.roulette_threshold = self.roulette_threshold;
        config.validate()?;
        Ok(config)
    }

    /// The model request, checked.
    pub fn model_request(&self) -> Result<ModelRequest, StudyError> {
        let request = ModelRequest {
            choice: self.model,
            precision: self.precision,
            wavelength_m: self.wavelength_nm * 1e-9,
            max_rays: self.max_rays,
        };
        request.validate()?;
        Ok(request)
    }

    /// The run of one surface of an app scene: the scene's lamp, receptor, material, bounce limit,
    /// edges, levelling and model, with the tracer's seed and sampling as the app uses them.
    /// [`RunConfig::trace_config`] of it equals [`Scene::trace_config`] but for the batching.
    pub fn from_scene(scene: &Scene) -> RunConfig {
        let app = TraceConfig::default();
        let request = ModelRequest::default();
        RunConfig {
            theta_deg: scene.lamp_theta_deg,
            phi_deg: scene.lamp_phi_deg,
            rays: scene.rays.max(1),
            lamp_radius_m: Some(scene.lamp_radius_um * 1e-6),
            lamp_distance_m: scene.lamp_distance_um * 1e-6,
            lamp_spread_deg: scene.lamp_spread_deg,
            lamp_sampling: LampSampling::Fibonacci,
            jitter: false,
            aperture_deg: scene.aperture_deg,
            receptor: scene.disk_receptor.then_some(DiskReceptorConfig {
                radius_m: scene.receptor_radius_um * 1e-6,
                distance_m: scene.receptor_distance_um * 1e-6,
            }),
            n: scene.index_n,
            k: scene.index_k,
            polarisation: scene.polarisation,
            mirror: false,
            diffuse_albedo: app.diffuse_albedo,
            edges: scene.edges,
            max_bounces: scene.max_bounces.max(1),
            roulette_threshold: app.roulette_threshold,
            seed: app.seed,
            level: scene.levelling,
            threads: None,
            model: scene.model,
            // Clamped as the app's own request clamps them.
            precision: scene.precision.clamp(MIN_PRECISION, 1.0),
            wavelength_nm: scene.wavelength_nm.clamp(100.0, 100_000.0),
            max_rays: request.max_rays,
            input: InputConfig::default(),
        }
    }

    /// The `gonio trace` arguments (after the file) that give this run: every value the command
    /// line can set, in its units (lengths in µm), numbers in their shortest exact form. The
    /// roulette threshold has no flag (its default is the only value the command line uses).
    pub fn command_line_arguments(&self) -> Vec<String> {
        let mut words: Vec<String> = Vec::new();
        let mut flag = |name: &str, value: String| {
            words.push(format!("--{name}"));
            words.push(value);
        };
        flag("theta", self.theta_deg.to_string());
        flag("phi", self.phi_deg.to_string());
        flag("rays", self.rays.to_string());
        flag("aperture-deg", self.aperture_deg.to_string());
        flag("n", self.n.to_string());
        flag("k", self.k.to_string());
        flag("max-bounces", self.max_bounces.to_string());
        flag("seed", self.seed.to_string());
        if let Some(radius) = self.lamp_radius_m {
            flag("lamp-radius-um", micrometres(radius));
        }
        flag("lamp-distance-um", micrometres(self.lamp_distance_m));
        if self.lamp_spread_deg != 0.0 {
            flag("lamp-spread-deg", self.lamp_spread_deg.to_string());
        }
        if let Some(disk) = self.receptor {
            flag("receptor-radius-um", micrometres(disk.radius_m));
            flag("receptor-distance-um", micrometres(disk.distance_m));
        }
        let polarisation = match self.polarisation {
            Polarisation::Unpolarised => "unpolarised",
            Polarisation::S => "s",
            Polarisation::P => "p",
        };
        flag("polarisation", polarisation.to_owned());
        if self.diffuse_albedo != 0.0 {
            flag("diffuse-albedo", self.diffuse_albedo.to_string());
        }
        let edges = match self.edges {
            EdgeMode::Clip => "clip",
            EdgeMode::Periodic => "periodic",
        };
        flag("edges", edges.to_owned());
        let level = match self.level {
            Levelling::Plane => "plane",
            Levelling::None => "none",
        };
        flag("level", level.to_owned());
        flag("model", self.model.name().to_owned());
        if self.model == ModelChoice::Auto {
            flag("precision", self.precision.to_string());
            flag("max-rays", self.max_rays.to_string());
        }
        flag("wavelength-nm", self.wavelength_nm.to_string());
        if let Some(threads) = self.threads {
            flag("threads", threads.to_string());
        }
        if let Some(spacing) = &self.input.spacing_um {
            flag("spacing-um", spacing.clone());
        }
        if let Some(scale) = self.input.z_scale {
            flag("z-scale", scale.to_string());
        }
        if let Some(channel) = &self.input.channel {
            flag("channel", channel.clone());
        }
        if self.mirror {
            words.push("--mirror".to_owned());
        }
        if self.sampling() == LampSampling::Jittered {
            words.push("--jitter".to_owned());
        }
        words
    }

    /// Reads a run's configuration from JSON: the `config` object of a `gonio trace --json`
    /// output, or a bare configuration object.
    pub fn from_json(text: &str) -> Result<RunConfig, String> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
        let object = match value.get("config") {
            Some(config) => config.clone(),
            None => value,
        };
        if !object.is_object() {
            return Err("expected a JSON object (a run's configuration, or a trace's JSON with a \"config\" key)".into());
        }
        serde_json::from_value(object).map_err(|e| e.to_string())
    }
}

/// A length in metres as the µm a flag takes: the shortest decimal whose value times 1e-6 (the
/// command line's conversion) gives back the same metres, bit for bit: always found for a length
/// that came from µm (the app's controls, the flags); otherwise the nearest µm value.
fn micrometres(metres: f64) -> String {
    let scaled = metres * 1e6;
    (1..=17)
        .map(|digits| format!("{scaled:.*e}", digits - 1))
        .filter_map(|text| text.parse::<f64>().ok())
        .find(|value| value * 1e-6 == metres)
        .map(|value| value.to_string())
        .unwrap_or_else(|| scaled.to_string())
}

/// Quotes one word for a POSIX shell where it needs it (`'...'`, with `'` written as `'\''`).
pub fn shell_quote(word: &str) -> String {
    let plain = !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./:=+,@%".contains(c));
    if plain {
        word.to_owned()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::scene::{SurfaceEntry, SurfaceSource, PALETTE};

    #[test]
    fn a_scene_run_converts_the_apps_units() {
        let mut scene = Scene {
            lamp_theta_deg: 61.3,
            lamp_phi_deg: 17.0,
            lamp_radius_um: 12.0,
            lamp_distance_um: 850.0,
            lamp_spread_deg: 0.4,
            aperture_deg: 0.9,
            receptor_radius_um: 30.0,
            index_n: 1.57,
            index_k: 0.01,
            polarisation: Polarisation::S,
            max_bounces: 7,
            rays: 1234,
            edges: EdgeMode::Periodic,
            ..Scene::default()
        };
        scene.surfaces.push(SurfaceEntry::new(
            SurfaceSource::File("a.x3p".into()),
            PALETTE[1],
        ));
        let config = RunConfig::from_scene(&scene)
            .trace_config(1e-4, 1e-4)
            .unwrap();
        assert_eq!(config.lamp.theta, 61.3f64.to_radians());
        assert_eq!(config.lamp.phi, 17f64.to_radians());
        assert_eq!(
            config.lamp.radius, 12e-6,
            "µm to metres, not fitted to the map"
        );
        assert!((config.lamp.distance - 850e-6).abs() < 1e-18);
        assert_eq!(config.lamp.spread, 0.4f64.to_radians());
        assert_eq!(config.lamp.sampling, LampSampling::Fibonacci);
        assert_eq!(config.receptor.aperture, 0.9f64.to_radians());
        let disk = config.receptor.disk.unwrap();
        assert!((disk.radius - 30e-6).abs() < 1e-18 && (disk.distance - 1e-3).abs() < 1e-18);
        assert_eq!(config.material.index(), Some(ComplexIndex::new(1.57, 0.01)));
        assert_eq!(config.polarisation, Polarisation::S);
        assert_eq!(config.edges, EdgeMode::Periodic);
        assert_eq!((config.max_bounces, config.rays, config.seed), (7, 1234, 1));
        // The app's own configuration is this run with its batching and the exit dome.
        let app = scene.trace_config().unwrap();
        assert!(app.receptor.hemisphere.is_some() && app.batch_seconds > 0.0);
        assert_eq!(app.lamp, config.lamp);
        scene.disk_receptor = false;
        assert_eq!(RunConfig::from_scene(&scene).receptor, None);
        scene.model = ModelChoice::Auto;
        scene.precision = 0.03;
        scene.wavelength_nm = 633.0;
        let request = scene.model_request().unwrap();
        assert_eq!(
            (request.precision, request.wavelength_m),
            (0.03, 633.0 * 1e-9)
        );
        scene.precision = 7.0;
        assert_eq!(
            scene.model_request().unwrap().precision,
            1.0,
            "clamped as the control is"
        );
    }

    #[test]
    fn a_config_survives_json_to_the_last_bit() {
        let run = RunConfig {
            theta_deg: 0.1 + 0.2,
            lamp_radius_m: Some(1.0 / 3.0 * 1e-5),
            lamp_distance_m: 7.000000000000001e-4,
            receptor: Some(DiskReceptorConfig {
                radius_m: 2.5e-5,
                distance_m: 1e-3,
            }),
            model: ModelChoice::Auto,
            threads: Some(3),
            input: InputConfig {
                channel: Some("Height".into()),
                ..InputConfig::default()
            },
            ..RunConfig::default()
        };
        let text = serde_json::to_string(&run).unwrap();
        assert_eq!(RunConfig::from_json(&text).unwrap(), run);
        let wrapped = format!("{{\"gloss\": 0.1, \"config\": {text}}}");
        assert_eq!(RunConfig::from_json(&wrapped).unwrap(), run);
        // Partial configs take the defaults; misspelt keys are refused.
        let partial = RunConfig::from_json(r#"{"theta_deg": 60, "edges": "periodic"}"#).unwrap();
        assert_eq!(partial.theta_deg, 60.0);
        assert_eq!(partial.edges, EdgeMode::Periodic);
        assert_eq!(partial.rays, RunConfig::default().rays);
        let error = RunConfig::from_json(r#"{"theta": 60}"#).unwrap_err();
        assert!(error.contains("theta"), "{error}");
        assert!(RunConfig::from_json("[1, 2]").is_err());
        assert!(RunConfig::from_json("{").is_err());
    }

    #[test]
    fn impossible_runs_are_refused_with_the_reason() {
        let run = RunConfig {
            theta_deg: 95.0,
            ..RunConfig::default()
        };
        assert!(run.trace_config(1e-4, 1e-4).is_err());
        let run = RunConfig {
            precision: -1.0,
            ..RunConfig::default()
        };
        assert!(run.model_request().is_err());
        let run = RunConfig {
            n: f64::NAN,
            ..RunConfig::default()
        };
        assert!(run.trace_config(1e-4, 1e-4).is_err());
    }

    #[test]
    fn shell_words_are_quoted_only_where_needed() {
        assert_eq!(shell_quote("maps/a_1.x3p"), "maps/a_1.x3p");
        assert_eq!(shell_quote("my map.x3p"), "'my map.x3p'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
        assert_eq!(shell_quote(""), "''");
    }
}
