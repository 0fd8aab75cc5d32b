use thiserror::Error;

/// Errors raised when a height map is built or transformed with parameters that make no sense.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SurfaceError {
    /// The grid has no points, or the number of heights does not match `nx * ny`.
    #[error("invalid grid: {0}")]
    InvalidGrid(String),
    /// A spacing is zero, negative or not finite.
    #[error("invalid spacing: dx = {dx} m, dy = {dy} m (both must be finite and positive)")]
    InvalidSpacing { dx: f64, dy: f64 },
    /// A window does not lie inside the map.
    #[error("window {i0},{j0} of {width} x {height} points does not fit in a {nx} x {ny} map")]
    WindowOutside {
        i0: usize,
        j0: usize,
        width: usize,
        height: usize,
        nx: usize,
        ny: usize,
    },
    /// Too few valid points for the operation.
    #[error("too few valid points ({valid}) for {operation}")]
    TooFewValidPoints {
        valid: usize,
        operation: &'static str,
    },
    /// A parameter of a synthesis or transformation is out of its range.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
}
