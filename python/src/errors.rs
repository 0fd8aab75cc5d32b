//! Engine errors as Python exceptions, and the checks of the numbers Python hands over.

use gonio::formats::FormatError;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyPermissionError, PyValueError};
use pyo3::PyErr;

/// A `ValueError` with the error's message (with its causes, for an `anyhow` chain).
pub fn value_error(error: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{error:#}"))
}

/// A reader's error: `OSError` when the file cannot be read at all (`FileNotFoundError`,
/// `PermissionError` where the system says so), else `ValueError`; both say which file.
pub fn format_error(path: &str, error: FormatError) -> PyErr {
    match &error {
        FormatError::Io { reason, .. } => {
            let message = error.to_string();
            match reason.kind() {
                std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
                std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
                _ => PyOSError::new_err(message),
            }
        }
        _ => PyValueError::new_err(format!("cannot read {path}: {error}")),
    }
}

/// A count (rays, points) that must be at least 1, as a `usize`.
pub fn positive_count(name: &str, value: i64) -> Result<usize, PyErr> {
    usize::try_from(value)
        .ok()
        .filter(|&count| count >= 1)
        .ok_or_else(|| PyValueError::new_err(format!("{name} must be at least 1, not {value}")))
}
