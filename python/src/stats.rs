//! `gonio.stats`: the ISO 25178 parameters of a map, the command line's own `gonio stats --json`
//! report.

use crate::errors::value_error;
use crate::height_map::PyHeightMap;
use gonio::surface::Levelling;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// `level` as the command line spells it: "plane" or "none".
pub fn levelling(level: &str) -> PyResult<Levelling> {
    match level.to_ascii_lowercase().as_str() {
        "plane" => Ok(Levelling::Plane),
        "none" => Ok(Levelling::None),
        _ => Err(PyValueError::new_err(format!(
            "level must be \"plane\" or \"none\", not {level:?}"
        ))),
    }
}

/// The roughness report of `map` after levelling, as JSON.
#[pyfunction]
#[pyo3(signature = (map, level = "plane"))]
pub fn stats(py: Python<'_>, map: PyRef<'_, PyHeightMap>, level: &str) -> PyResult<String> {
    let levelling = levelling(level)?;
    let source = &*map;
    let height_map = &source.map;
    let report = py
        .allow_threads(|| gonio::cli::stats_report(source.file.as_deref(), height_map, levelling))
        .map_err(value_error)?;
    serde_json::to_string(&report).map_err(value_error)
}
