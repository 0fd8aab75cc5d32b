//! Gaussian random surfaces with an exponential autocorrelation function `Sq² exp(-r/Lc)`
//! (isotropic). Its PSD falls as q⁻³ and its slopes are not bounded (the profile is not differentiable
//! at the scale of the grid), which makes it the usual rough counterpart of the Gaussian ACF.
//! The 1/e correlation length is `Lc`; the ISO 25178 autocorrelation length at threshold 0.2 is
//! `Sal = ln(5) Lc ≈ 1.609 Lc`.

use rand::SeedableRng;
use rand_pcg::Pcg64;

use super::gaussian::{correlation_longer_than_the_map, field_warning, GaussianSpec};
use super::metadata::synthetic_metadata;
use super::spectral::{check_grid, field_from_acf, non_negative, positive, rescale_to_sq};
use crate::surface::{format_length, HeightMap, SurfaceError};

/// A periodic isotropic surface with ACF `exp(-r/Lc)`, `Lc = spec.lc_x_m` (`spec.lc_y_m` is not
/// used), scaled to Sq exactly `spec.sq_m`. Same method (circulant embedding) and caveats as
/// [`super::gaussian()`].
pub fn exponential(spec: &GaussianSpec) -> Result<HeightMap, SurfaceError> {
    check_grid(spec.nx, spec.ny, spec.dx, spec.dx)?;
    non_negative("Sq", spec.sq_m)?;
    let lc = positive("correlation length", spec.lc_x_m)?;
    let mut rng = Pcg64::seed_from_u64(spec.seed);
    let mut heights = field_from_acf(spec.nx, spec.ny, spec.dx, spec.dx, &mut rng, |tx, ty| {
        (-(tx * tx + ty * ty).sqrt() / lc).exp()
    });
    rescale_to_sq(&mut heights, spec.sq_m, || {
        correlation_longer_than_the_map(spec, lc, lc)
    })?;
    let mut metadata = synthetic_metadata(format!(
        "synthetic exponential ACF, Sq {}, Lc {}, seed {}",
        format_length(spec.sq_m),
        format_length(lc),
        spec.seed
    ));
    field_warning(&mut metadata.warnings, spec, lc, lc);
    Ok(HeightMap::new(spec.nx, spec.ny, spec.dx, spec.dx, heights)?.with_metadata(metadata))
}
