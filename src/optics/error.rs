//! Errors of the optics module: material parameters that describe no physical medium.
use thiserror::Error;

/// A material (refractive index) that cannot be used by the Fresnel formulas.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum OpticsError {
    /// The real part of the refractive index is not finite, not positive, or above
    /// [`MAX_INDEX`](crate::optics::MAX_INDEX).
    #[error(
        "refractive index must be positive and at most {max:e}, got n = {n:?} (an ideal reflector is the perfect mirror)",
        max = crate::optics::MAX_INDEX
    )]
    InvalidRefractiveIndex { n: f64 },
    /// The extinction coefficient is not finite, negative (a gain medium), or above
    /// [`MAX_INDEX`](crate::optics::MAX_INDEX).
    #[error(
        "extinction coefficient must be non-negative and at most {max:e}, got k = {k:?} (an ideal reflector is the perfect mirror)",
        max = crate::optics::MAX_INDEX
    )]
    InvalidExtinction { k: f64 },
}
