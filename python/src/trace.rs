//! `gonio.trace`: the virtual goniometer on a map, as `gonio trace --json` runs and reports it
//! (the same defaults, the same levelling before the trace, the same document).

use crate::errors::{positive_count, value_error};
use crate::height_map::PyHeightMap;
use crate::stats::levelling;
use gonio::optics::{gloss_units_at, ComplexIndex, Material, Polarisation};
use gonio::study::model_choice::{
    answer_gloss, CoherentSplit, ModelAnswer, ModelChoice, ModelRequest,
};
use gonio::surface::HeightMap;
use gonio::trace::warnings::trace_warnings;
use gonio::trace::{
    DiskReceptor, EdgeMode, Heightfield, Lamp, LampSampling, TraceConfig, TraceResult,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde::Serialize;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// The options of `gonio trace`, in the command line's units (degrees, µm, nm).
struct TraceOptions {
    theta_deg: f64,
    phi_deg: f64,
    rays: usize,
    aperture_deg: f64,
    n: f64,
    k: f64,
    max_bounces: u32,
    seed: u64,
    model: ModelChoice,
    precision: f64,
    wavelength_nm: f64,
    max_rays: usize,
    lamp_radius_um: Option<f64>,
    lamp_distance_um: f64,
    lamp_spread_deg: f64,
    receptor_radius_um: Option<f64>,
    receptor_distance_um: f64,
    polarisation: Polarisation,
    mirror: bool,
    diffuse_albedo: f64,
    edges: EdgeMode,
    jitter: bool,
}

/// The JSON document of `gonio trace` (the same keys in the same order); `file` is null for a
/// map that was not read from a file.
#[derive(Debug, Serialize)]
struct TraceReport {
    file: Option<String>,
    synthetic: bool,
    theta_deg: f64,
    phi_deg: f64,
    lamp_radius_m: f64,
    model_used: &'static str,
    model_reason: String,
    precision: Option<f64>,
    precision_reached: Option<f64>,
    rays: u64,
    max_bounces_used: Option<u32>,
    wavelength_nm: f64,
    rayleigh_exponent: f64,
    coherent: Option<CoherentSplit>,
    reflectance: Option<f64>,
    lost_side: Option<f64>,
    trapped: Option<f64>,
    through_holes: Option<f64>,
    absorbed: Option<f64>,
    diffuse: Option<f64>,
    missed_fraction: Option<f64>,
    below_plane_fraction: Option<f64>,
    mean_bounces: Option<f64>,
    bounce_fractions: Vec<f64>,
    bounce_histogram: Vec<u64>,
    gloss: f64,
    gloss_standard_error: f64,
    gloss_units: f64,
    gloss_standard: String,
    receptor: Option<f64>,
    indicatrix: Vec<[f64; 2]>,
    single_scatter_indicatrix: Vec<[f64; 2]>,
    lobe_in_plane_std_deg: Option<f64>,
    lobe_out_of_plane_std_deg: Option<f64>,
    build_s: Option<f64>,
    elapsed_s: f64,
    rays_per_second: Option<f64>,
    warnings: Vec<String>,
}

/// The trace set-up of these options for a map of `width_m` x `height_m`, as the command line
/// builds it.
fn config(options: &TraceOptions, width_m: f64, height_m: f64) -> anyhow::Result<TraceConfig> {
    let um = 1e-6;
    let material = if options.mirror {
        Material::perfect_mirror()
    } else {
        Material::from_index(ComplexIndex::new(options.n, options.k))?
    };
    let mut config = TraceConfig::goniometer(
        options.theta_deg,
        options.phi_deg,
        options.aperture_deg,
        options.rays,
        material,
        options.max_bounces,
        options.seed,
    );
    config.lamp.radius = options
        .lamp_radius_um
        .map(|r| r * um)
        .unwrap_or_else(|| Lamp::radius_fitting(width_m, height_m, config.lamp.theta));
    config.lamp.distance = options.lamp_distance_um * um;
    config.lamp.spread = options.lamp_spread_deg.to_radians();
    config.lamp.sampling = if options.jitter {
        LampSampling::Jittered
    } else {
        LampSampling::Fibonacci
    };
    config.receptor.disk = options.receptor_radius_um.map(|r| DiskReceptor {
        radius: r * um,
        distance: options.receptor_distance_um * um,
        position: None,
    });
    config.receptor.hemisphere = None;
    config.polarisation = options.polarisation;
    config.diffuse_albedo = options.diffuse_albedo;
    config.edges = options.edges;
    Ok(config)
}

/// The report of one answer, as the command line writes it.
fn report(
    file: Option<String>,
    map: &HeightMap,
    config: &TraceConfig,
    request: &ModelRequest,
    answer: &ModelAnswer,
    build_s: Option<f64>,
) -> TraceReport {
    let (gloss_units, gloss_standard) =
        gloss_units_at(answer.gloss, config.lamp.theta.to_degrees());
    let traced = answer.trace.as_ref();
    let of_trace = |value: fn(&TraceResult) -> f64| traced.map(value);
    let indicatrix = answer
        .view_angles_deg
        .iter()
        .zip(&answer.indicatrix)
        .map(|(&t, &v)| [t, v])
        .collect();
    TraceReport {
        file,
        synthetic: map.metadata.synthetic,
        theta_deg: config.lamp.theta.to_degrees(),
        phi_deg: config.lamp.phi.to_degrees(),
        lamp_radius_m: config.lamp.radius,
        model_used: answer.model_used.name(),
        model_reason: answer.model_reason.clone(),
        precision: (request.choice == ModelChoice::Auto).then_some(request.precision),
        precision_reached: answer.precision_reached,
        rays: answer.rays,
        max_bounces_used: answer.max_bounces,
        wavelength_nm: request.wavelength_m * 1e9,
        rayleigh_exponent: answer.facts.rayleigh_exponent,
        coherent: answer.coherent,
        reflectance: of_trace(|t| t.reflectance),
        lost_side: of_trace(|t| t.lost_side),
        trapped: of_trace(|t| t.trapped),
        through_holes: of_trace(|t| t.through_holes),
        absorbed: of_trace(|t| t.absorbed),
        diffuse: of_trace(|t| t.diffuse),
        missed_fraction: of_trace(|t| t.missed_fraction),
        below_plane_fraction: of_trace(|t| t.below_plane_fraction),
        mean_bounces: of_trace(|t| t.mean_bounces),
        bounce_fractions: traced
            .map(|t| t.bounce_fractions.clone())
            .unwrap_or_default(),
        bounce_histogram: traced
            .map(|t| t.bounce_histogram.clone())
            .unwrap_or_default(),
        gloss: answer.gloss,
        gloss_standard_error: answer.gloss_standard_error,
        gloss_units,
        gloss_standard,
        receptor: traced.and_then(|t| t.receptor),
        indicatrix,
        single_scatter_indicatrix: traced
            .map(|t| t.single_scatter_points())
            .unwrap_or_default(),
        lobe_in_plane_std_deg: of_trace(|t| t.lobe.in_plane_std_deg),
        lobe_out_of_plane_std_deg: of_trace(|t| t.lobe.out_of_plane_std_deg),
        build_s,
        elapsed_s: traced.map_or(0.0, |t| t.elapsed_s),
        rays_per_second: of_trace(|t| t.rays_per_second),
        warnings: traced
            .map(|t| trace_warnings(t, &config.lamp, map))
            .unwrap_or_default(),
    }
}

/// Levels the map, traces (or answers with the model asked for) and reports, on `threads`
/// worker threads when given.
fn run(
    map: &HeightMap,
    file: Option<String>,
    levelling: gonio::surface::Levelling,
    options: &TraceOptions,
    request: &ModelRequest,
    threads: Option<usize>,
) -> anyhow::Result<TraceReport> {
    let map = map.apply_levelling(levelling)?;
    let config = config(options, map.width(), map.height())?;
    let work = || -> anyhow::Result<TraceReport> {
        // The tracer asked for by name gets its heightfield here, timed; auto builds one only
        // when it traces.
        let (field, build_s) = if request.choice == ModelChoice::Trace {
            let started = Instant::now();
            let field = Heightfield::new(&map, config.edges)?;
            (Some(field), Some(started.elapsed().as_secs_f64()))
        } else {
            (None, None)
        };
        let answer = answer_gloss(
            &map,
            field.as_ref(),
            &config,
            request,
            &AtomicBool::new(false),
            &mut |_| {},
        )?;
        Ok(report(file, &map, &config, request, &answer, build_s))
    };
    match threads {
        Some(threads) => rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?
            .install(work),
        None => work(),
    }
}

/// `name` as one of `choices`, compared without regard to case.
fn choose<T: Copy>(what: &str, name: &str, choices: &[(&str, T)]) -> PyResult<T> {
    choices
        .iter()
        .find(|(choice, _)| choice.eq_ignore_ascii_case(name))
        .map(|&(_, value)| value)
        .ok_or_else(|| {
            let names: Vec<String> = choices.iter().map(|(c, _)| format!("{c:?}")).collect();
            PyValueError::new_err(format!(
                "{what} must be one of {}, not {name:?}",
                names.join(", ")
            ))
        })
}

/// The traced goniometer on `map`, as the JSON of `gonio trace --json`.
#[pyfunction]
#[pyo3(signature = (
    map, theta = 75.0, phi = 0.0, rays = 50_000, aperture_deg = 2.0, n = 1.5, k = 0.0,
    max_bounces = 100, seed = 1, model = "trace", precision = 0.01, wavelength_nm = 550.0,
    max_rays = 16_000_000, lamp_radius_um = None, lamp_distance_um = 1000.0,
    lamp_spread_deg = 0.0, receptor_radius_um = None, receptor_distance_um = 1000.0,
    polarisation = "unpolarised", mirror = false, diffuse_albedo = 0.0, edges = "clip",
    jitter = false, threads = None, level = "plane"
))]
#[allow(clippy::too_many_arguments)]
pub fn trace(
    py: Python<'_>,
    map: PyRef<'_, PyHeightMap>,
    theta: f64,
    phi: f64,
    rays: i64,
    aperture_deg: f64,
    n: f64,
    k: f64,
    max_bounces: i64,
    seed: u64,
    model: &str,
    precision: f64,
    wavelength_nm: f64,
    max_rays: i64,
    lamp_radius_um: Option<f64>,
    lamp_distance_um: f64,
    lamp_spread_deg: f64,
    receptor_radius_um: Option<f64>,
    receptor_distance_um: f64,
    polarisation: &str,
    mirror: bool,
    diffuse_albedo: f64,
    edges: &str,
    jitter: bool,
    threads: Option<i64>,
    level: &str,
) -> PyResult<String> {
    let options = TraceOptions {
        theta_deg: theta,
        phi_deg: phi,
        rays: positive_count("rays", rays)?,
        aperture_deg,
        n,
        k,
        max_bounces: u32::try_from(positive_count("max_bounces", max_bounces)?)
            .map_err(value_error)?,
        seed,
        model: choose(
            "model",
            model,
            &[
                ("trace", ModelChoice::Trace),
                ("auto", ModelChoice::Auto),
                ("facet", ModelChoice::Facet),
                ("fresnel", ModelChoice::Fresnel),
            ],
        )?,
        precision,
        wavelength_nm,
        max_rays: positive_count("max_rays", max_rays)?,
        lamp_radius_um,
        lamp_distance_um,
        lamp_spread_deg,
        receptor_radius_um,
        receptor_distance_um,
        polarisation: choose(
            "polarisation",
            polarisation,
            &[
                ("unpolarised", Polarisation::Unpolarised),
                ("s", Polarisation::S),
                ("p", Polarisation::P),
            ],
        )?,
        mirror,
        diffuse_albedo,
        edges: choose(
            "edges",
            edges,
            &[("clip", EdgeMode::Clip), ("periodic", EdgeMode::Periodic)],
        )?,
        jitter,
    };
    let threads = match threads {
        None => None,
        Some(count) if (1..=1024).contains(&count) => Some(count as usize),
        Some(count) => {
            return Err(PyValueError::new_err(format!(
                "threads must be between 1 and 1024, not {count}"
            )))
        }
    };
    let request = ModelRequest {
        choice: options.model,
        precision: options.precision,
        wavelength_m: options.wavelength_nm * 1e-9,
        max_rays: options.max_rays,
    };
    request.validate().map_err(value_error)?;
    let levelling = levelling(level)?;
    let source = &*map;
    let height_map = &source.map;
    let file = source.file.clone();
    let report = py
        .allow_threads(|| run(height_map, file, levelling, &options, &request, threads))
        .map_err(value_error)?;
    serde_json::to_string(&report).map_err(value_error)
}
