//! `gonio.synth`: the synthetic surfaces of `gonio synth` (flat, plane, sine, Gaussian,
//! exponential, fractal, and the paper's grades as an objective sees them).

use crate::errors::{positive_count, value_error};
use crate::height_map::PyHeightMap;
use gonio::surface::synthesis::{
    self, FractalSpec, GaussianSpec, Magnification, PaperGrade, MAGNIFICATIONS,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// What `gonio synth` generates.
const KINDS: [&str; 7] = [
    "flat",
    "plane",
    "sine",
    "gaussian",
    "exponential",
    "fractal",
    "paper",
];

/// The surface asked for, checked before any work.
enum Kind {
    Flat,
    Plane,
    Sine,
    Gaussian,
    Exponential,
    Fractal,
    Paper(PaperGrade, Magnification),
}

/// A synthetic map, with the options and defaults of `gonio synth` (lengths in µm).
#[pyfunction]
#[pyo3(signature = (
    kind, nx = None, ny = None, dx_um = None, sq_um = 0.1, lc_um = 2.0, lc_y_um = None, seed = 1,
    amplitude_um = 0.5, wavelength_um = 20.0, direction_deg = 0.0, slope_x = 0.01, slope_y = 0.0,
    hurst = 0.8, rolloff_um = 50.0, grade = "JET+", magnification = "x50"
))]
#[allow(clippy::too_many_arguments)]
pub fn synth(
    py: Python<'_>,
    kind: &str,
    nx: Option<i64>,
    ny: Option<i64>,
    dx_um: Option<f64>,
    sq_um: f64,
    lc_um: f64,
    lc_y_um: Option<f64>,
    seed: u64,
    amplitude_um: f64,
    wavelength_um: f64,
    direction_deg: f64,
    slope_x: f64,
    slope_y: f64,
    hurst: f64,
    rolloff_um: f64,
    grade: &str,
    magnification: &str,
) -> PyResult<PyHeightMap> {
    let um = 1e-6;
    let kind = kind.to_ascii_lowercase();
    if !KINDS.contains(&kind.as_str()) {
        return Err(PyValueError::new_err(format!(
            "kind must be one of {}, not {kind:?}",
            KINDS.join(", ")
        )));
    }
    // The paper's grade at an objective is the paper's whole image unless a size is given.
    let (default_nx, default_ny) = match kind.as_str() {
        "paper" => (gonio::study::PAPER_NX, gonio::study::PAPER_NY),
        _ => (512, 512),
    };
    let nx = nx.map_or(Ok(default_nx), |n| positive_count("nx", n))?;
    let ny = ny.map_or(Ok(default_ny), |n| positive_count("ny", n))?;
    let dx = dx_um.unwrap_or(0.25) * um;
    let gaussian_spec = GaussianSpec {
        nx,
        ny,
        dx,
        sq_m: sq_um * um,
        lc_x_m: lc_um * um,
        lc_y_m: lc_y_um.unwrap_or(lc_um) * um,
        seed,
    };
    let kind = match kind.as_str() {
        "flat" => Kind::Flat,
        "plane" => Kind::Plane,
        "sine" => Kind::Sine,
        "gaussian" => Kind::Gaussian,
        "exponential" => Kind::Exponential,
        "fractal" => Kind::Fractal,
        _ => {
            let grade: PaperGrade = grade.parse().map_err(|_| {
                PyValueError::new_err(format!(
                    "grade must be one of Q-, Q+, C, JET-, JET+, not {grade:?}"
                ))
            })?;
            let mut objective = *MAGNIFICATIONS
                .iter()
                .find(|m| m.label.eq_ignore_ascii_case(magnification))
                .ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "magnification must be one of x5, x10, x20, x50, x100, not {magnification:?}"
                    ))
                })?;
            if let Some(d) = dx_um {
                objective.spacing_m = d * um;
            }
            Kind::Paper(grade, objective)
        }
    };
    let map = py
        .allow_threads(|| match kind {
            Kind::Flat => synthesis::flat(nx, ny, dx),
            Kind::Plane => synthesis::plane(nx, ny, dx, slope_x, slope_y),
            Kind::Sine => synthesis::sine(
                nx,
                ny,
                dx,
                amplitude_um * um,
                wavelength_um * um,
                direction_deg.to_radians(),
            ),
            Kind::Gaussian => synthesis::gaussian(&gaussian_spec),
            Kind::Exponential => synthesis::exponential(&gaussian_spec),
            Kind::Fractal => synthesis::fractal(&FractalSpec {
                nx,
                ny,
                dx,
                sq_m: sq_um * um,
                hurst,
                rolloff_wavelength_m: rolloff_um * um,
                seed,
            }),
            Kind::Paper(grade, objective) => synthesis::paper(grade, &objective, nx, ny, seed),
        })
        .map_err(value_error)?;
    Ok(PyHeightMap { map, file: None })
}
