//! Gaussian random surfaces with a Gaussian autocorrelation function
//! `ACF(τx, τy) = Sq² exp(-(τx/Lc_x)² - (τy/Lc_y)²)`, the model behind the Beckmann/Davies results
//! (Eq. (3) of the paper) and the classical test case of rough-surface scattering.
//!
//! The correlation lengths are the paper's `L_c`: the lag at which the normalised ACF (Eq. (6)) has
//! fallen to 1/e. The per-axis rms slope is `√2 Sq / Lc` and the total rms slope (Sdq) `2 Sq / Lc`
//! for an isotropic surface (docs/physics.md).

use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::metadata::synthetic_metadata;
use super::spectral::{check_grid, field_from_acf, non_negative, positive, rescale_to_sq};
use crate::surface::{format_length, format_length_pair, HeightMap, SurfaceError};

/// Parameters of a Gaussian (or, for [`super::exponential()`], exponential) random surface.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GaussianSpec {
    /// Points along x (columns).
    pub nx: usize,
    /// Points along y (rows).
    pub ny: usize,
    /// Spacing in both directions, metres.
    pub dx: f64,
    /// Root-mean-square height of the map, metres (met exactly: the field is rescaled).
    pub sq_m: f64,
    /// Correlation length along x (1/e of the ACF), metres.
    pub lc_x_m: f64,
    /// Correlation length along y, metres (ignored by the isotropic exponential generator).
    pub lc_y_m: f64,
    /// Seed of the PCG-64 generator: the same seed gives a bit-identical map.
    pub seed: u64,
}

/// A periodic Gaussian random surface with ACF `exp(-(τx/Lc_x)² - (τy/Lc_y)²)`, scaled so that its
/// Sq (Eq. (4), about the mean) is exactly `spec.sq_m`.
///
/// Method: circulant embedding. The ACF is sampled at the grid's (periodic) lags, its DFT is the
/// discrete PSD, seeded complex white noise is filtered by its square root and transformed back, so the
/// ensemble ACF at the grid's lags is exactly the requested one. The map is periodic (it tiles
/// seamlessly); it holds a useful ensemble only when it is many correlation lengths wide (a warning is
/// added to the metadata below 10).
pub fn gaussian(spec: &GaussianSpec) -> Result<HeightMap, SurfaceError> {
    check_grid(spec.nx, spec.ny, spec.dx, spec.dx)?;
    non_negative("Sq", spec.sq_m)?;
    let lc_x = positive("correlation length along x", spec.lc_x_m)?;
    let lc_y = positive("correlation length along y", spec.lc_y_m)?;
    let mut rng = Pcg64::seed_from_u64(spec.seed);
    let mut heights = field_from_acf(spec.nx, spec.ny, spec.dx, spec.dx, &mut rng, |tx, ty| {
        (-(tx / lc_x).powi(2) - (ty / lc_y).powi(2)).exp()
    });
    rescale_to_sq(&mut heights, spec.sq_m, || {
        correlation_longer_than_the_map(spec, lc_x, lc_y)
    })?;
    let title = if lc_x == lc_y {
        format!(
            "synthetic Gaussian, Sq {}, Lc {}",
            format_length(spec.sq_m),
            format_length(lc_x)
        )
    } else {
        format!(
            "synthetic Gaussian, Sq {}, Lc {} (x) {} (y)",
            format_length(spec.sq_m),
            format_length(lc_x),
            format_length(lc_y)
        )
    };
    let mut metadata = synthetic_metadata(format!("{title}, seed {}", spec.seed));
    field_warning(&mut metadata.warnings, spec, lc_x, lc_y);
    Ok(HeightMap::new(spec.nx, spec.ny, spec.dx, spec.dx, heights)?.with_metadata(metadata))
}

/// The map's width and height (points times spacing), metres.
fn field_size(spec: &GaussianSpec) -> (f64, f64) {
    (spec.nx as f64 * spec.dx, spec.ny as f64 * spec.dx)
}

/// Why a generated field can have no variance at all: a correlation length so much longer than the
/// map that the sampled ACF is 1 at every lag (the whole field is its mean, which is removed).
pub(crate) fn correlation_longer_than_the_map(
    spec: &GaussianSpec,
    lc_x: f64,
    lc_y: f64,
) -> Option<String> {
    let (width, height) = field_size(spec);
    (lc_x > width || lc_y > height).then(|| {
        format!(
            "its correlation length, {}, is far longer than the map, {}: the field is constant \
             over it",
            format_length_pair(lc_x, lc_y),
            format_length_pair(width, height)
        )
    })
}

/// Adds a warning when the map is fewer than 10 correlation lengths wide in a direction.
pub(crate) fn field_warning(warnings: &mut Vec<String>, spec: &GaussianSpec, lc_x: f64, lc_y: f64) {
    let (width, height) = field_size(spec);
    if width < 10.0 * lc_x || height < 10.0 * lc_y {
        warnings.push(format!(
            "the map ({} x {}) is fewer than 10 correlation lengths wide: its statistics scatter \
             widely from the requested ones",
            format_length(width),
            format_length(height)
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_correlation_length_far_beyond_the_map_is_named_as_the_cause() {
        let spec = GaussianSpec {
            nx: 32,
            ny: 32,
            dx: 1e-6,
            sq_m: 1e-7,
            lc_x_m: 1e300,
            lc_y_m: 1e300,
            seed: 1,
        };
        for result in [
            gaussian(&spec),
            super::super::exponential::exponential(&spec),
        ] {
            let message = result
                .expect_err("a constant field cannot be scaled")
                .to_string();
            assert!(
                message.contains("correlation length")
                    && message.contains("far longer than the map"),
                "{message}"
            );
        }
        // Long but not absurd: the field still varies, and only the warning is given.
        let long = GaussianSpec {
            lc_x_m: 64e-6,
            lc_y_m: 64e-6,
            ..spec
        };
        let map = gaussian(&long).expect("a few long waves still vary");
        assert!(map
            .metadata
            .warnings
            .iter()
            .any(|w| w.contains("fewer than 10")));
    }

    #[test]
    fn rejects_bad_parameters() {
        let good = GaussianSpec {
            nx: 16,
            ny: 16,
            dx: 1e-6,
            sq_m: 1e-7,
            lc_x_m: 2e-6,
            lc_y_m: 2e-6,
            seed: 1,
        };
        assert!(gaussian(&good).is_ok());
        assert!(gaussian(&GaussianSpec {
            lc_x_m: 0.0,
            ..good
        })
        .is_err());
        assert!(gaussian(&GaussianSpec { sq_m: -1.0, ..good }).is_err());
        assert!(gaussian(&GaussianSpec {
            dx: f64::NAN,
            ..good
        })
        .is_err());
        assert!(gaussian(&GaussianSpec { nx: 0, ..good }).is_err());
        assert!(gaussian(&GaussianSpec {
            nx: 1 << 20,
            ny: 1 << 20,
            ..good
        })
        .is_err());
    }
}
