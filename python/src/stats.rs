//! `gonio.stats`: the ISO 25178 parameters of a map, as `gonio stats --json` reports them.

use crate::errors::value_error;
use crate::height_map::PyHeightMap;
use gonio::roughness::{roughness, Roughness};
use gonio::surface::Levelling;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde::Serialize;

/// The JSON document of `gonio stats` (the same keys in the same order); `file` is null for a
/// map that was not read from a file.
#[derive(Debug, Serialize)]
struct StatsReport<'a> {
    file: Option<&'a str>,
    format: Option<&'a str>,
    synthetic: bool,
    nx: usize,
    ny: usize,
    dx_m: f64,
    dy_m: f64,
    valid_fraction: f64,
    instrument: Option<&'a str>,
    channel: Option<&'a str>,
    acquired: Option<&'a str>,
    levelling: Levelling,
    #[serde(flatten)]
    roughness: Roughness,
    warnings: &'a [String],
}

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
    let roughness = py
        .allow_threads(|| -> anyhow::Result<Roughness> {
            let levelled = height_map.apply_levelling(levelling)?;
            Ok(roughness(&levelled)?)
        })
        .map_err(value_error)?;
    let metadata = &height_map.metadata;
    let report = StatsReport {
        file: source.file.as_deref(),
        format: metadata.source_format.as_deref(),
        synthetic: metadata.synthetic,
        nx: height_map.nx(),
        ny: height_map.ny(),
        dx_m: height_map.dx(),
        dy_m: height_map.dy(),
        valid_fraction: height_map.valid_fraction(),
        instrument: metadata.instrument.as_deref(),
        channel: metadata.channel.as_deref(),
        acquired: metadata.acquired.as_deref(),
        levelling,
        roughness,
        warnings: &metadata.warnings,
    };
    serde_json::to_string(&report).map_err(value_error)
}
