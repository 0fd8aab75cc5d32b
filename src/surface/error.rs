use thiserror::Error;

/// Errors raised when a height map is built or transformed with parameters that make no sense.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SurfaceError {
    /// The grid has no points, or the number of heights does not match `nx * ny`.
    #[error("invalid grid: {0}")]
    InvalidGrid(String),
    /// A spacing is not finite, below [`MIN_SPACING_M`](crate::surface::MIN_SPACING_M) or above
    /// [`MAX_LENGTH_M`](crate::surface::MAX_LENGTH_M).
    #[error(
        "invalid spacing: dx = {dx:?} m, dy = {dy:?} m (both must be between {min:e} and {max:e} m)",
        min = crate::surface::MIN_SPACING_M,
        max = crate::surface::MAX_LENGTH_M
    )]
    InvalidSpacing { dx: f64, dy: f64 },
    /// A height beyond ±[`MAX_LENGTH_M`](crate::surface::MAX_LENGTH_M): no surface topography has
    /// it (a wrong unit, or a corrupt file).
    #[error(
        "height {height:?} m at point ({i}, {j}) is beyond ±{max:e} m: not a surface topography (a wrong unit, or a corrupt file?)",
        max = crate::surface::MAX_LENGTH_M
    )]
    ImplausibleHeight { height: f64, i: usize, j: usize },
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
