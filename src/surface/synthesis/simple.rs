//! Deterministic test surfaces with closed forms: a flat map, a tilted plane and a sinusoidal grating.
//! They are exact references for the levelling, the roughness parameters and the tracer
//! (a plane of slope `m` reflects a beam by `2 atan(m)`; a sine of amplitude `A` has `Sq = A/√2` over
//! whole periods).

use super::metadata::synthetic_metadata;
use super::spectral::{check_grid, non_negative, positive};
use crate::surface::{format_length, HeightMap, SurfaceError};

/// A perfectly flat map (all heights 0) of `nx x ny` points at spacing `dx` in both directions.
pub fn flat(nx: usize, ny: usize, dx: f64) -> Result<HeightMap, SurfaceError> {
    check_grid(nx, ny, dx, dx)?;
    let map = HeightMap::new(nx, ny, dx, dx, vec![0.0; nx * ny])?;
    Ok(map.with_metadata(synthetic_metadata("synthetic flat surface".to_string())))
}

/// A plane `z = slope_x x + slope_y y` (x, y from the map centre, slopes dimensionless: dz/dx, dz/dy).
pub fn plane(
    nx: usize,
    ny: usize,
    dx: f64,
    slope_x: f64,
    slope_y: f64,
) -> Result<HeightMap, SurfaceError> {
    check_grid(nx, ny, dx, dx)?;
    if !(slope_x.is_finite() && slope_y.is_finite()) {
        return Err(SurfaceError::InvalidParameter(format!(
            "plane slopes must be finite, got {slope_x}, {slope_y}"
        )));
    }
    let map = HeightMap::from_fn(nx, ny, dx, dx, |x, y| slope_x * x + slope_y * y)?;
    Ok(map.with_metadata(synthetic_metadata(format!(
        "synthetic plane, slopes {slope_x} (x), {slope_y} (y)"
    ))))
}

/// A sinusoidal grating `z = A sin(2π (x cos φ + y sin φ) / λ)` with amplitude `A = amplitude_m`,
/// wavelength `λ = wavelength_m` and crests perpendicular to the direction `φ = direction_rad`
/// (0 = varying along x). x, y are measured from the map centre, so `z = 0` there.
pub fn sine(
    nx: usize,
    ny: usize,
    dx: f64,
    amplitude_m: f64,
    wavelength_m: f64,
    direction_rad: f64,
) -> Result<HeightMap, SurfaceError> {
    check_grid(nx, ny, dx, dx)?;
    non_negative("sine amplitude", amplitude_m)?;
    positive("sine wavelength", wavelength_m)?;
    if !direction_rad.is_finite() {
        return Err(SurfaceError::InvalidParameter(format!(
            "sine direction must be finite, got {direction_rad}"
        )));
    }
    let (sin_phi, cos_phi) = direction_rad.sin_cos();
    let wavenumber = std::f64::consts::TAU / wavelength_m;
    let map = HeightMap::from_fn(nx, ny, dx, dx, |x, y| {
        amplitude_m * (wavenumber * (x * cos_phi + y * sin_phi)).sin()
    })?;
    Ok(map.with_metadata(synthetic_metadata(format!(
        "synthetic sine, amplitude {}, wavelength {}, direction {:.1}°",
        format_length(amplitude_m),
        format_length(wavelength_m),
        direction_rad.to_degrees()
    ))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_forms() {
        let map = plane(5, 3, 1e-6, 0.1, -0.2).unwrap();
        assert!((map.get(4, 1) - 0.1 * 2e-6).abs() < 1e-18);
        assert!((map.get(2, 0) - 0.2 * 1e-6).abs() < 1e-18);
        assert!(flat(3, 3, 1e-6)
            .unwrap()
            .heights()
            .iter()
            .all(|&h| h == 0.0));
        assert!(sine(4, 4, 1e-6, 1e-6, 0.0, 0.0).is_err());
        assert!(flat(0, 3, 1e-6).is_err());
        assert!(flat(3, 3, -1.0).is_err());
    }
}
