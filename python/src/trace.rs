//! `gonio.trace`: the virtual goniometer on a map, as `gonio trace --json` runs and reports it:
//! the options become the engine's run configuration and the command line's own report is
//! returned (the same defaults, the same levelling, the same document, `config` included).

use crate::errors::{positive_count, value_error};
use crate::height_map::PyHeightMap;
use crate::stats::levelling;
use gonio::optics::Polarisation;
use gonio::study::model_choice::ModelChoice;
use gonio::study::run_config::{DiskReceptorConfig, RunConfig};
use gonio::trace::{EdgeMode, LampSampling, TraceConfig};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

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
    let um = 1e-6;
    let threads = match threads {
        None => None,
        Some(count) if (1..=1024).contains(&count) => Some(count as usize),
        Some(count) => {
            return Err(PyValueError::new_err(format!(
                "threads must be between 1 and 1024, not {count}"
            )))
        }
    };
    let run = RunConfig {
        theta_deg: theta,
        phi_deg: phi,
        rays: positive_count("rays", rays)?,
        lamp_radius_m: lamp_radius_um.map(|r| r * um),
        lamp_distance_m: lamp_distance_um * um,
        lamp_spread_deg,
        lamp_sampling: if jitter {
            LampSampling::Jittered
        } else {
            LampSampling::Fibonacci
        },
        jitter,
        aperture_deg,
        receptor: receptor_radius_um.map(|r| DiskReceptorConfig {
            radius_m: r * um,
            distance_m: receptor_distance_um * um,
        }),
        n,
        k,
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
        max_bounces: u32::try_from(positive_count("max_bounces", max_bounces)?)
            .map_err(value_error)?,
        roulette_threshold: TraceConfig::default().roulette_threshold,
        seed,
        level: levelling(level)?,
        threads,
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
        input: Default::default(),
    };
    // Refused before any work: an impossible geometry or model request.
    run.model_request().map_err(value_error)?;
    let source = &*map;
    let height_map = &source.map;
    let file = source.file.clone();
    let report = py
        .allow_threads(|| -> anyhow::Result<_> {
            // The file's bytes as the command line hashes them (null for heights from an array).
            let sha256 = file
                .as_deref()
                .map(|path| gonio::cli::file_sha256(std::path::Path::new(path)))
                .transpose()?;
            let levelled = height_map.apply_levelling(run.level)?;
            gonio::cli::trace_report(file, sha256, &levelled, &run, false)
        })
        .map_err(value_error)?;
    serde_json::to_string(&report).map_err(value_error)
}
