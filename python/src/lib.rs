//! The native part of the `gonio` Python package: the engine's height maps, roughness report,
//! traced goniometer and synthetic surfaces, exposed through pyo3.
//!
//! Every function here mirrors a command of the `gonio` command line and returns what its `--json`
//! prints (as a JSON string the Python side parses), so that Python and the command line give the
//! same numbers for the same inputs. Long work runs with the GIL released. Errors become Python
//! exceptions carrying the engine's message: `OSError` for a file that cannot be read, `ValueError`
//! for everything else; nothing panics on bad input.

mod errors;
mod height_map;
mod stats;
mod synth;
mod trace;

use pyo3::prelude::*;

#[pymodule]
fn _gonio(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add("__version__", env!("CARGO_PKG_VERSION"))?;
    module.add_class::<height_map::PyHeightMap>()?;
    module.add_function(wrap_pyfunction!(height_map::load, module)?)?;
    module.add_function(wrap_pyfunction!(height_map::channels, module)?)?;
    module.add_function(wrap_pyfunction!(stats::stats, module)?)?;
    module.add_function(wrap_pyfunction!(trace::trace, module)?)?;
    module.add_function(wrap_pyfunction!(synth::synth, module)?)?;
    Ok(())
}
