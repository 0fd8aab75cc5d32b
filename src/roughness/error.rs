use thiserror::Error;

use crate::surface::SurfaceError;

/// Why a roughness parameter could not be computed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RoughnessError {
    /// Fewer valid (measured) points, or valid neighbour pairs, than the parameter needs.
    #[error("too few valid points ({valid}) for {operation}: at least {required} needed")]
    TooFewValidPoints {
        valid: usize,
        required: usize,
        operation: &'static str,
    },
    /// The grid is too small in one direction for the parameter.
    #[error("a {nx} x {ny} map is too small for {operation}: it needs at least {min} points in each direction")]
    MapTooSmall {
        nx: usize,
        ny: usize,
        min: usize,
        operation: &'static str,
    },
    /// Every valid height is the same: Ssk, Sku and the normalised autocorrelation are 0/0.
    #[error("the valid heights are all equal (Sq = 0): {operation} is undefined")]
    ZeroVariance { operation: &'static str },
    /// The autocorrelation never falls to the threshold within the lags the map offers, so the
    /// length is longer than the map can measure (only a lower bound, `largest_lag_m`, is known).
    #[error(
        "the autocorrelation along {direction} never falls to {threshold:.4} within the largest lag \
         ({largest_lag_m:e} m): the map is too small for this length"
    )]
    NoDecay {
        direction: &'static str,
        threshold: f64,
        largest_lag_m: f64,
    },
    /// A parameter given to a function is out of its range.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// An error from the surface layer (e.g. filling masked points).
    #[error(transparent)]
    Surface(#[from] SurfaceError),
}
