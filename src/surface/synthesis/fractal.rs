//! Self-affine (fractal) random surfaces: isotropic PSD `C(q) ∝ q^-(2+2H)` above a roll-off
//! frequency `q0 = 1/λ0` and flat below it (the usual "roll-off" model of self-affine roughness,
//! e.g. Persson et al., J. Phys.: Condens. Matter 17 (2005) R1). `H` is the Hurst exponent, related to
//! the fractal dimension by `D = 3 - H`. Heights are Gaussian; Sq is set exactly.

use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::metadata::synthetic_metadata;
use super::spectral::{check_grid, field_from_psd, non_negative, positive, rescale_to_sq};
use crate::surface::{format_length, HeightMap, SurfaceError};

/// Parameters of a self-affine surface.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FractalSpec {
    /// Points along x (columns).
    pub nx: usize,
    /// Points along y (rows).
    pub ny: usize,
    /// Spacing in both directions, metres.
    pub dx: f64,
    /// Root-mean-square height of the map, metres (met exactly).
    pub sq_m: f64,
    /// Hurst exponent `H`, in (0, 1].
    pub hurst: f64,
    /// Roll-off wavelength `λ0 = 1/q0`, metres: the PSD is flat for wavelengths longer than this.
    /// A value larger than the map gives a pure power law over the whole map.
    pub rolloff_wavelength_m: f64,
    /// Seed of the PCG-64 generator.
    pub seed: u64,
}

/// The normalised PSD shape of [`fractal`]: 1 below `q0`, `(q/q0)^-(2+2H)` above (q in cycles/m).
pub fn fractal_psd_shape(q: f64, q0: f64, hurst: f64) -> f64 {
    if q <= q0 {
        1.0
    } else {
        (q / q0).powf(-(2.0 + 2.0 * hurst))
    }
}

/// A periodic self-affine surface with PSD [`fractal_psd_shape`], filtered out of seeded white noise by
/// FFT on the map's own grid (so the map's periodogram follows the model exactly, up to the noise) and
/// scaled to Sq exactly `spec.sq_m`.
pub fn fractal(spec: &FractalSpec) -> Result<HeightMap, SurfaceError> {
    check_grid(spec.nx, spec.ny, spec.dx, spec.dx)?;
    non_negative("Sq", spec.sq_m)?;
    let lambda0 = positive("roll-off wavelength", spec.rolloff_wavelength_m)?;
    if !(spec.hurst.is_finite() && spec.hurst > 0.0 && spec.hurst <= 1.0) {
        return Err(SurfaceError::InvalidParameter(format!(
            "the Hurst exponent must lie in (0, 1], got {}",
            spec.hurst
        )));
    }
    let q0 = 1.0 / lambda0;
    let hurst = spec.hurst;
    let mut rng = Pcg64::seed_from_u64(spec.seed);
    let mut heights = field_from_psd(spec.nx, spec.ny, spec.dx, spec.dx, &mut rng, |qx, qy| {
        fractal_psd_shape((qx * qx + qy * qy).sqrt(), q0, hurst)
    });
    rescale_to_sq(&mut heights, spec.sq_m, || None)?;
    let metadata = synthetic_metadata(format!(
        "synthetic self-affine, Sq {}, H {:.2}, roll-off {}, seed {}",
        format_length(spec.sq_m),
        hurst,
        format_length(lambda0),
        spec.seed
    ));
    Ok(HeightMap::new(spec.nx, spec.ny, spec.dx, spec.dx, heights)?.with_metadata(metadata))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hurst_range() {
        let spec = FractalSpec {
            nx: 8,
            ny: 8,
            dx: 1e-6,
            sq_m: 1e-7,
            hurst: 0.8,
            rolloff_wavelength_m: 4e-6,
            seed: 0,
        };
        assert!(fractal(&spec).is_ok());
        assert!(fractal(&FractalSpec { hurst: 1.0, ..spec }).is_ok());
        assert!(fractal(&FractalSpec { hurst: 0.0, ..spec }).is_err());
        assert!(fractal(&FractalSpec { hurst: 1.5, ..spec }).is_err());
        assert!(fractal(&FractalSpec {
            rolloff_wavelength_m: 0.0,
            ..spec
        })
        .is_err());
    }
}
