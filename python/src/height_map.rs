//! `gonio.HeightMap`: a height map on the Python side, and `gonio.load` / `gonio.channels`, the
//! readers of every format the engine knows.

use crate::errors::{format_error, value_error};
use gonio::formats::{self, ChannelChoice, ReadOptions};
use gonio::surface::HeightMap;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A regular grid of heights in metres, with its spacing and what is known of where it came from.
///
/// `heights[j, i]` is the height of column `i` (x = i dx) in row `j` (y = j dy); masked
/// (unmeasured) points are NaN. The map is immutable: `heights` gives a copy.
#[pyclass(frozen, name = "HeightMap", module = "gonio")]
pub struct PyHeightMap {
    pub map: HeightMap,
    /// The file it was read from (None for an array or a synthetic surface).
    pub file: Option<String>,
}

#[pymethods]
impl PyHeightMap {
    /// A map from a 2-D array of heights in metres (rows along y, columns along x; NaN or inf
    /// for unmeasured points) and the spacings `dx`, `dy` in metres (`dy` defaults to `dx`).
    #[new]
    #[pyo3(signature = (heights, dx, dy = None))]
    fn new(heights: &Bound<'_, PyAny>, dx: f64, dy: Option<f64>) -> PyResult<Self> {
        let py = heights.py();
        let numpy = py.import("numpy")?;
        let array = numpy.call_method1("asarray", (heights, "float64"))?;
        let ndim: usize = array.getattr("ndim")?.extract()?;
        if ndim != 2 {
            return Err(PyValueError::new_err(format!(
                "heights must be a 2-D array (rows along y, columns along x), not {ndim}-D"
            )));
        }
        let array = array.downcast::<PyArray2<f64>>()?.readonly();
        let view = array.as_array();
        let (ny, nx) = view.dim();
        let values: Vec<f64> = view.iter().copied().collect();
        let map = HeightMap::new(nx, ny, dx, dy.unwrap_or(dx), values).map_err(value_error)?;
        Ok(PyHeightMap { map, file: None })
    }

    /// The heights in metres, shape (ny, nx), NaN where unmeasured (a copy).
    #[getter]
    fn heights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let grid =
            Array2::from_shape_vec((self.map.ny(), self.map.nx()), self.map.heights().to_vec())
                .map_err(value_error)?;
        Ok(grid.into_pyarray(py))
    }

    /// Spacing along x (between columns), metres.
    #[getter]
    fn dx(&self) -> f64 {
        self.map.dx()
    }

    /// Spacing along y (between rows), metres.
    #[getter]
    fn dy(&self) -> f64 {
        self.map.dy()
    }

    /// Points along x (columns).
    #[getter]
    fn nx(&self) -> usize {
        self.map.nx()
    }

    /// Points along y (rows).
    #[getter]
    fn ny(&self) -> usize {
        self.map.ny()
    }

    /// (ny, nx), the shape of `heights`.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        (self.map.ny(), self.map.nx())
    }

    /// Fraction of the points that were measured.
    #[getter]
    fn valid_fraction(&self) -> f64 {
        self.map.valid_fraction()
    }

    /// The file the map was read from, or None.
    #[getter]
    fn file(&self) -> Option<String> {
        self.file.clone()
    }

    /// What the file or generator said about the map: `format`, `instrument`, `channel`,
    /// `acquired`, `title`, `magnification`, `synthetic` and `warnings`.
    #[getter]
    fn metadata<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let metadata = &self.map.metadata;
        let dict = PyDict::new(py);
        dict.set_item("format", metadata.source_format.clone())?;
        dict.set_item("instrument", metadata.instrument.clone())?;
        dict.set_item("channel", metadata.channel.clone())?;
        dict.set_item("acquired", metadata.acquired.clone())?;
        dict.set_item("title", metadata.title.clone())?;
        dict.set_item("magnification", metadata.magnification)?;
        dict.set_item("synthetic", metadata.synthetic)?;
        dict.set_item("warnings", PyList::new(py, &metadata.warnings)?)?;
        Ok(dict)
    }

    fn __repr__(&self) -> String {
        let source = match (&self.file, &self.map.metadata.title) {
            (Some(file), _) => format!(", file={file:?}"),
            (None, Some(title)) => format!(", title={title:?}"),
            (None, None) => String::new(),
        };
        format!(
            "HeightMap({} x {} points, dx={:e} m, dy={:e} m{source})",
            self.map.nx(),
            self.map.ny(),
            self.map.dx(),
            self.map.dy()
        )
    }
}

/// The reader options of `--channel`, `--spacing-um` and `--z-scale`.
fn read_options(
    channel: Option<String>,
    spacing_um: Option<(f64, f64)>,
    z_scale: Option<f64>,
) -> ReadOptions {
    ReadOptions {
        spacing: spacing_um.map(|(dx, dy)| (dx * 1e-6, dy * 1e-6)),
        z_scale,
        channel: match channel {
            Some(text) => text.parse().unwrap_or_default(),
            None => ChannelChoice::Default,
        },
        ..ReadOptions::default()
    }
}

/// Reads a height map file (any format the engine knows), as `gonio stats FILE` reads it.
#[pyfunction]
#[pyo3(signature = (path, channel = None, spacing_um = None, z_scale = None))]
pub fn load(
    py: Python<'_>,
    path: std::path::PathBuf,
    channel: Option<String>,
    spacing_um: Option<(f64, f64)>,
    z_scale: Option<f64>,
) -> PyResult<PyHeightMap> {
    let options = read_options(channel, spacing_um, z_scale);
    let name = path.display().to_string();
    let map = py
        .allow_threads(|| formats::load(&path, &options))
        .map_err(|error| format_error(&name, error))?;
    Ok(PyHeightMap {
        map,
        file: Some(name),
    })
}

/// The channels of a file, as JSON (`gonio stats FILE --list-channels --json`).
#[pyfunction]
#[pyo3(signature = (path, spacing_um = None, z_scale = None))]
pub fn channels(
    py: Python<'_>,
    path: std::path::PathBuf,
    spacing_um: Option<(f64, f64)>,
    z_scale: Option<f64>,
) -> PyResult<String> {
    let options = read_options(None, spacing_um, z_scale);
    let name = path.display().to_string();
    let channels = py
        .allow_threads(|| formats::load_channels(&path, &options))
        .map_err(|error| format_error(&name, error))?;
    serde_json::to_string(&channels).map_err(value_error)
}
