//! Correlation lengths `L_c`: the lag at which the autocorrelation (the paper's Eq. (6)) has fallen to
//! 1/e of its zero-lag value, along x and y (Gwyddion's profile-wise definition, the one of
//! tests/data/REFERENCE-VALUES.md) and, from the areal function, its extremes over all directions
//! (paper surfaces are anisotropic: machine vs cross direction).

use std::f64::consts::PI;

use super::autocorrelation::{
    complete_centred, profile_autocorrelation_x_of, profile_autocorrelation_y_of, Autocorrelation,
    ProfileAutocorrelation,
};
use super::RoughnessError;
use crate::surface::HeightMap;

/// The 1/e threshold of the correlation length.
pub const CORRELATION_THRESHOLD: f64 = 0.367_879_441_171_442_33;

/// Number of directions, evenly spaced over [0, π), searched by [`directional_correlation`].
pub const DIRECTION_COUNT: usize = 180;

/// The first lag at which `values` (at lags `k · spacing`) drops below `threshold`, linearly
/// interpolated between the two samples that bracket it; None when it never does.
pub fn first_crossing(values: &[f64], spacing: f64, threshold: f64) -> Option<f64> {
    let k = values.iter().position(|&v| v < threshold)?;
    if k == 0 {
        return Some(0.0);
    }
    let (before, after) = (values.get(k - 1)?, values.get(k)?);
    let fraction = (before - threshold) / (before - after);
    Some(spacing * ((k - 1) as f64 + fraction))
}

/// Correlation length along a profile autocorrelation, or [`RoughnessError::NoDecay`].
pub(crate) fn profile_correlation_length(
    acf: &ProfileAutocorrelation,
    direction: &'static str,
) -> Result<f64, RoughnessError> {
    first_crossing(&acf.values, acf.spacing_m, CORRELATION_THRESHOLD).ok_or(
        RoughnessError::NoDecay {
            direction,
            threshold: CORRELATION_THRESHOLD,
            largest_lag_m: acf.largest_lag_m(),
        },
    )
}

/// The correlation length of a profile autocorrelation that may have failed because every profile
/// is constant (while the map, already checked, is not): such profiles never decorrelate, which is
/// [`RoughnessError::NoDecay`] with the largest lag `(len - 1) spacing` as the bound.
pub(crate) fn profile_length_or_no_decay(
    acf: Result<ProfileAutocorrelation, RoughnessError>,
    direction: &'static str,
    len: usize,
    spacing: f64,
) -> Result<f64, RoughnessError> {
    match acf {
        Ok(acf) => profile_correlation_length(&acf, direction),
        Err(RoughnessError::ZeroVariance { .. }) => Err(RoughnessError::NoDecay {
            direction,
            threshold: CORRELATION_THRESHOLD,
            largest_lag_m: len.saturating_sub(1) as f64 * spacing,
        }),
        Err(e) => Err(e),
    }
}

/// `L_c` along x, metres: the first 1/e crossing (linearly interpolated) of the row-wise
/// autocorrelation — the unbiased 1-D autocovariance of each row about its own mean, averaged over
/// the rows (Gwyddion's `gwy_data_field_acf`). Masked points are filled with the nearest valid height.
///
/// Never NaN: when the function stays above 1/e up to the largest lag `(nx - 1) dx` (or every row is
/// constant), the length is longer than the map can measure and [`RoughnessError::NoDecay`] says so,
/// with that lag as the known lower bound. [`super::roughness`] stores the lower bound instead and
/// flags it in [`super::BoundedParameters`].
///
/// Errors: no valid point; constant heights ([`RoughnessError::ZeroVariance`]); `NoDecay`.
pub fn correlation_length_x(map: &HeightMap) -> Result<f64, RoughnessError> {
    let centred = complete_centred(map)?;
    check_variance(&centred)?;
    let acf = profile_autocorrelation_x_of(&centred, map.nx(), map.ny(), map.dx());
    profile_length_or_no_decay(acf, "x", map.nx(), map.dx())
}

/// `L_c` along y, metres: as [`correlation_length_x`] with the columns.
pub fn correlation_length_y(map: &HeightMap) -> Result<f64, RoughnessError> {
    let centred = complete_centred(map)?;
    check_variance(&centred)?;
    let acf = profile_autocorrelation_y_of(&centred, map.nx(), map.ny(), map.dy());
    profile_length_or_no_decay(acf, "y", map.ny(), map.dy())
}

fn check_variance(centred: &[f64]) -> Result<(), RoughnessError> {
    if centred.iter().any(|&h| h != 0.0) {
        Ok(())
    } else {
        Err(RoughnessError::ZeroVariance {
            operation: "the correlation length",
        })
    }
}

/// Extremes over directions of the 1/e decay length of the areal autocorrelation function.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DirectionalCorrelation {
    /// Shortest decay length to 1/e over all directions, metres.
    pub lc_min_m: f64,
    /// Longest decay length to 1/e over all directions, metres.
    pub lc_max_m: f64,
    /// Direction of the shortest length, radians in [0, π) from +x towards +y.
    pub direction_min_rad: f64,
    /// Direction of the longest length, radians in [0, π) from +x towards +y.
    pub direction_max_rad: f64,
    /// False when the function stays above 1/e out to the edge of the lag field in at least one
    /// direction: that direction's length is then only a lower bound (the ray's length), and so may
    /// be `lc_max_m`.
    pub decays_in_every_direction: bool,
}

/// Shortest and longest 1/e decay lengths of the areal autocorrelation function (Eq. (6)) of `map`
/// over [`DIRECTION_COUNT`] directions (see [`directional_correlation_of`]).
pub fn directional_correlation(map: &HeightMap) -> Result<DirectionalCorrelation, RoughnessError> {
    let acf = super::autocorrelation(map)?;
    directional_correlation_of(&acf)
}

/// Shortest and longest 1/e decay lengths of an areal autocorrelation function over
/// [`DIRECTION_COUNT`] directions `θ = m π / DIRECTION_COUNT`.
///
/// Along each direction the function is sampled every quarter of the finer spacing by bilinear
/// interpolation of the lag grid, from lag 0 out to the edge of the lag field (more coarsely where
/// that would take more than 64 samples per lag index of the field: spacings that differ by orders
/// of magnitude), and the first sample below 1/e is interpolated linearly against the one before
/// it.
///
/// Errors: [`RoughnessError::NoDecay`] when the function decays to 1/e in no direction at all.
pub fn directional_correlation_of(
    acf: &Autocorrelation,
) -> Result<DirectionalCorrelation, RoughnessError> {
    let (dx, dy) = (acf.dx(), acf.dy());
    let finest_step = 0.25 * dx.min(dy);
    let (max_i, max_j) = (acf.max_lag_i() as f64, acf.max_lag_j() as f64);
    let most_samples = 64.0 * (max_i + max_j) + 1024.0;
    let mut shortest: Option<(f64, f64)> = None;
    let mut longest: Option<(f64, f64)> = None;
    let mut all_decayed = true;
    let mut any_decayed = false;
    for m in 0..DIRECTION_COUNT {
        let theta = m as f64 * PI / DIRECTION_COUNT as f64;
        let (c, s) = (theta.cos(), theta.sin());
        // Distance to the edge of the lag field along this direction, reached in at most
        // `most_samples` steps (a grid whose spacings differ by orders of magnitude would otherwise
        // take billions).
        let edge = (max_i * dx / c.abs()).min(max_j * dy / s.abs());
        let step = finest_step.max(edge / most_samples);
        let mut previous = 1.0;
        let mut length = None;
        let mut reach = 0.0;
        for k in 1usize.. {
            let r = k as f64 * step;
            let (u, v) = (r * c / dx, r * s / dy);
            if u.abs() > max_i || v.abs() > max_j {
                break;
            }
            reach = r;
            let value = bilinear(acf, u, v);
            if value < CORRELATION_THRESHOLD {
                let fraction = (previous - CORRELATION_THRESHOLD) / (previous - value);
                length = Some(r - step + fraction * step);
                break;
            }
            previous = value;
        }
        let value = match length {
            Some(l) => {
                any_decayed = true;
                l
            }
            None => {
                all_decayed = false;
                reach
            }
        };
        if shortest.is_none_or(|(l, _)| value < l) {
            shortest = Some((value, theta));
        }
        if longest.is_none_or(|(l, _)| value > l) {
            longest = Some((value, theta));
        }
    }
    match (shortest, longest, any_decayed) {
        (Some((lc_min_m, direction_min_rad)), Some((lc_max_m, direction_max_rad)), true) => {
            Ok(DirectionalCorrelation {
                lc_min_m,
                lc_max_m,
                direction_min_rad,
                direction_max_rad,
                decays_in_every_direction: all_decayed,
            })
        }
        _ => Err(RoughnessError::NoDecay {
            direction: "every direction",
            threshold: CORRELATION_THRESHOLD,
            largest_lag_m: (max_i * dx).min(max_j * dy),
        }),
    }
}

/// Bilinear interpolation of the AACF at fractional lag indices `(u, v)` inside the lag field.
fn bilinear(acf: &Autocorrelation, u: f64, v: f64) -> f64 {
    let (i0, j0) = (u.floor(), v.floor());
    let (fu, fv) = (u - i0, v - j0);
    let (i0, j0) = (i0 as isize, j0 as isize);
    let at = |i: isize, j: isize| acf.value_at(i, j);
    let v00 = at(i0, j0).unwrap_or(0.0);
    // At the very edge of the field the far neighbours do not exist; their weight is then zero.
    let v10 = at(i0 + 1, j0).unwrap_or(v00);
    let v01 = at(i0, j0 + 1).unwrap_or(v00);
    let v11 = at(i0 + 1, j0 + 1).unwrap_or(v01);
    (1.0 - fv) * ((1.0 - fu) * v00 + fu * v10) + fv * ((1.0 - fu) * v01 + fu * v11)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_crossing_interpolates_linearly() {
        let values = [1.0, 0.8, 0.5, 0.2, -0.1];
        // Crosses 0.35 between lag 2 (0.5) and lag 3 (0.2): 2 + 0.15/0.3 = 2.5.
        assert!((first_crossing(&values, 2.0, 0.35).unwrap() - 5.0).abs() < 1e-12);
        assert_eq!(first_crossing(&values, 1.0, -0.5), None);
    }

    #[test]
    fn sinusoid_correlation_length_is_lambda_acos_over_two_pi() {
        // ACF along x of A sin(2π x/λ) is cos(2π τ/λ): Lc_x = λ acos(1/e) / (2π).
        let (nx, ny, lambda_px, dx) = (4096usize, 4usize, 64.0, 0.5e-6);
        let map = HeightMap::new(nx, ny, dx, dx, {
            (0..nx * ny)
                .map(|k| 3e-6 * (2.0 * PI * (k % nx) as f64 / lambda_px).sin())
                .collect()
        })
        .unwrap();
        let expected = lambda_px * dx * CORRELATION_THRESHOLD.acos() / (2.0 * PI);
        let lc = correlation_length_x(&map).unwrap();
        // The edge term of the unbiased estimator, below 1/((n - τ) sin(2π/λ)) ≈ 0.0025 in the ACF,
        // moves the crossing by at most 0.0025 / |dACF/dτ| ≈ 0.03 samples (0.23 %); linear
        // interpolation of the cosine between samples adds < 0.1 %.
        assert!((lc / expected - 1.0).abs() < 5e-3, "{lc} vs {expected}");
        // Constant along y: the columns never decorrelate.
        match correlation_length_y(&map) {
            Err(RoughnessError::NoDecay { largest_lag_m, .. }) => {
                assert!((largest_lag_m - (ny - 1) as f64 * dx).abs() < 1e-18)
            }
            other => panic!("expected NoDecay, got {other:?}"),
        }
        let flat = HeightMap::new(4, 4, 1.0, 1.0, vec![1.0; 16]).unwrap();
        assert!(matches!(
            correlation_length_x(&flat),
            Err(RoughnessError::ZeroVariance { .. })
        ));
    }

    /// Spacings a billion times apart (a corrupt or mistyped header) must not take billions of
    /// samples per direction; the fine direction still gives its closed-form length.
    #[test]
    fn spacings_orders_of_magnitude_apart_are_sampled_in_bounded_steps() {
        let (nx, ny, lambda_px, dy) = (6usize, 256usize, 32.0, 1e-6);
        let dx = 1e9 * dy;
        let map = HeightMap::new(nx, ny, dx, dy, {
            (0..nx * ny)
                .map(|k| 2e-6 * (2.0 * PI * (k / nx) as f64 / lambda_px).sin())
                .collect()
        })
        .unwrap();
        let started = std::time::Instant::now();
        let dc = directional_correlation(&map).unwrap();
        eprintln!("{:?} in {:?}", dc, started.elapsed());
        let expected = lambda_px * dy * CORRELATION_THRESHOLD.acos() / (2.0 * PI);
        assert!(
            (dc.lc_min_m / expected - 1.0).abs() < 0.02,
            "{dc:?} vs {expected}"
        );
        assert!((dc.direction_min_rad - PI / 2.0).abs() < 1e-12, "{dc:?}");
        // Along x the columns never decorrelate: that direction reaches the edge of the field.
        assert!(!dc.decays_in_every_direction);
    }

    #[test]
    fn directional_extremes_of_an_anisotropic_gaussian_acf() {
        // A single Gaussian bump exp(-(x/a)² - (y/b)²) has the autocorrelation
        // exp(-(τx/a)²/2 - (τy/b)²/2): 1/e at √2 a along x (shortest) and √2 b along y (longest).
        // Mean removal and the overlap normalisation move this by a few per cent on a field many
        // bump widths across.
        let (nx, ny) = (161usize, 161usize);
        let (a, b) = (4.0, 9.0);
        let map = HeightMap::from_fn(nx, ny, 1.0, 1.0, |x, y| {
            (-(x / a).powi(2) - (y / b).powi(2)).exp()
        })
        .unwrap();
        let dc = directional_correlation(&map).unwrap();
        assert!(dc.decays_in_every_direction);
        assert!(
            dc.direction_min_rad.abs() < 1e-12,
            "{}",
            dc.direction_min_rad
        );
        assert!((dc.direction_max_rad - PI / 2.0).abs() < 1e-12);
        assert!(dc.lc_min_m < dc.lc_max_m);
        assert!(
            (dc.lc_min_m / (2f64.sqrt() * a) - 1.0).abs() < 0.05,
            "{}",
            dc.lc_min_m
        );
        assert!(
            (dc.lc_max_m / (2f64.sqrt() * b) - 1.0).abs() < 0.05,
            "{}",
            dc.lc_max_m
        );
        let ratio = dc.lc_max_m / dc.lc_min_m;
        assert!((ratio / (b / a) - 1.0).abs() < 0.05, "ratio {ratio}");
    }
}
