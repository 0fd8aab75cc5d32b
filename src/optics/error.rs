//! Errors of the optics module: material parameters that describe no physical medium.
use thiserror::Error;

/// A material (refractive index) that cannot be used by the Fresnel formulas.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum OpticsError {
    /// The real part of the refractive index is not finite or not positive.
    #[error("refractive index must be finite and positive, got n = {n}")]
    InvalidRefractiveIndex { n: f64 },
    /// The extinction coefficient is not finite or negative (a gain medium).
    #[error("extinction coefficient must be finite and non-negative, got k = {k}")]
    InvalidExtinction { k: f64 },
}
