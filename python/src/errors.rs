//! Engine errors as Python exceptions, and the checks of the numbers Python hands over.

use gonio::formats::FormatError;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::PyErr;

/// A `ValueError` with the error's message (with its causes, for an `anyhow` chain).
pub fn value_error(error: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{error:#}"))
}

/// A reader's error: `OSError` when the file cannot be read at all, else `ValueError`; both say
/// which file.
pub fn format_error(path: &str, error: FormatError) -> PyErr {
    let message = format!("cannot read {path}: {error}");
    match error {
        FormatError::Io { .. } => PyOSError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// A count (rays, points) that must be at least 1, as a `usize`.
pub fn positive_count(name: &str, value: i64) -> Result<usize, PyErr> {
    usize::try_from(value)
        .ok()
        .filter(|&count| count >= 1)
        .ok_or_else(|| PyValueError::new_err(format!("{name} must be at least 1, not {value}")))
}
