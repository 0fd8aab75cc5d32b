//! The areal autocovariance (the paper's Eq. (5)) and autocorrelation (Eq. (6)) functions, and the
//! row-/column-wise profile autocorrelations Gwyddion uses for correlation lengths.
//!
//! Both are unbiased linear estimators computed with zero-padded FFTs: each lag is divided by its
//! number of overlapping point pairs (Eq. (5)'s `1/((Lx - τx)(Ly - τy))`), and the padding (to a fast
//! size of at least `2n - 1`) keeps the FFT's periodicity from wrapping the map onto itself. Masked
//! points are first filled with the nearest valid height ([`FillMethod::Nearest`]), as the reference
//! values (tests/data/REFERENCE-VALUES.md) were computed.

use super::fft::{linear_autocovariance_2d, mean, mean_profile_autocovariance, transpose};
use super::RoughnessError;
use crate::surface::{FillMethod, HeightMap};

/// The heights of `map` with masked points filled (nearest valid height) and the mean removed.
pub(crate) fn complete_centred(map: &HeightMap) -> Result<Vec<f64>, RoughnessError> {
    if map.valid_count() == 0 {
        return Err(RoughnessError::TooFewValidPoints {
            valid: 0,
            required: 1,
            operation: "the autocorrelation function",
        });
    }
    let filled;
    let source = if map.has_masked_points() {
        filled = map.filled(FillMethod::Nearest)?;
        &filled
    } else {
        map
    };
    let m = mean(source.heights());
    let mut centred: Vec<f64> = source.heights().iter().map(|h| h - m).collect();
    // A constant map leaves only rounding noise after the mean is removed: make it exactly zero so
    // that the normalisations report it instead of dividing noise by noise.
    let magnitude = source.heights().iter().fold(0.0f64, |a, h| a.max(h.abs()));
    let spread = centred.iter().fold(0.0f64, |a, h| a.max(h.abs()));
    if spread <= NEGLIGIBLE_SPREAD * magnitude {
        centred.iter_mut().for_each(|h| *h = 0.0);
    }
    Ok(centred)
}

/// Height spread, relative to the largest height, below which a map counts as constant.
pub(crate) const NEGLIGIBLE_SPREAD: f64 = 1e-12;

/// The areal autocorrelation function (AACF, Eq. (6)) of a map: the unbiased areal autocovariance
/// (ACVF, Eq. (5)) of the mean-free heights divided by its zero-lag value.
///
/// Layout: lags `τi ∈ [-(nx-1), nx-1]` (along x, spacing `dx`) and `τj ∈ [-(ny-1), ny-1]` (along y,
/// spacing `dy`), stored row-major in a `(2nx-1) x (2ny-1)` grid with lag `(0, 0)` at its centre.
/// The function is point-symmetric: `value_at(τi, τj) == value_at(-τi, -τj)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Autocorrelation {
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    variance_m2: f64,
    values: Vec<f64>,
}

impl Autocorrelation {
    /// Builds the AACF from mean-free complete heights (row-major `nx x ny`).
    pub(crate) fn from_centred(
        heights: &[f64],
        nx: usize,
        ny: usize,
        dx: f64,
        dy: f64,
    ) -> Result<Self, RoughnessError> {
        if heights.len() != nx * ny || nx == 0 || ny == 0 {
            return Err(RoughnessError::InvalidParameter(format!(
                "{} heights for a {nx} x {ny} grid",
                heights.len()
            )));
        }
        let mut values = linear_autocovariance_2d(heights, nx, ny);
        let centre = (ny - 1) * (2 * nx - 1) + (nx - 1);
        let variance = values.get(centre).copied().unwrap_or(0.0);
        if !(variance > 0.0 && variance.is_finite()) {
            return Err(RoughnessError::ZeroVariance {
                operation: "the normalised autocorrelation function",
            });
        }
        values.iter_mut().for_each(|v| *v /= variance);
        Ok(Self {
            nx,
            ny,
            dx,
            dy,
            variance_m2: variance,
            values,
        })
    }

    /// Spacing of the lags along x, metres.
    pub fn dx(&self) -> f64 {
        self.dx
    }
    /// Spacing of the lags along y, metres.
    pub fn dy(&self) -> f64 {
        self.dy
    }
    /// Largest lag index along x, `nx - 1`.
    pub fn max_lag_i(&self) -> usize {
        self.nx - 1
    }
    /// Largest lag index along y, `ny - 1`.
    pub fn max_lag_j(&self) -> usize {
        self.ny - 1
    }
    /// Number of columns of the lag grid, `2nx - 1`.
    pub fn width(&self) -> usize {
        2 * self.nx - 1
    }
    /// Number of rows of the lag grid, `2ny - 1`.
    pub fn height(&self) -> usize {
        2 * self.ny - 1
    }
    /// Zero-lag autocovariance `ACVF(0, 0)`, i.e. Sq² of the (filled) map, m².
    pub fn variance_m2(&self) -> f64 {
        self.variance_m2
    }
    /// The AACF at lag `(lag_i dx, lag_j dy)`, or None outside `|lag_i| < nx`, `|lag_j| < ny`.
    pub fn value_at(&self, lag_i: isize, lag_j: isize) -> Option<f64> {
        let col = lag_i.checked_add(self.nx as isize - 1)?;
        let row = lag_j.checked_add(self.ny as isize - 1)?;
        if col < 0 || row < 0 || col as usize >= self.width() || row as usize >= self.height() {
            return None;
        }
        self.values
            .get(row as usize * self.width() + col as usize)
            .copied()
    }
    /// The autocovariance (Eq. (5)) at a lag, m².
    pub fn covariance_at(&self, lag_i: isize, lag_j: isize) -> Option<f64> {
        self.value_at(lag_i, lag_j).map(|v| v * self.variance_m2)
    }
    /// All AACF values, row-major over the lag grid (see the type's documentation).
    pub fn values(&self) -> &[f64] {
        &self.values
    }
}

/// The areal autocorrelation function (Eq. (6)) of `map` as given (level it first); masked points
/// are filled with the nearest valid height.
///
/// Errors: no valid point; constant heights (the normalisation is 0/0).
pub fn autocorrelation(map: &HeightMap) -> Result<Autocorrelation, RoughnessError> {
    let centred = complete_centred(map)?;
    Autocorrelation::from_centred(&centred, map.nx(), map.ny(), map.dx(), map.dy())
}

/// A 1-D autocorrelation function at lags `0, spacing, 2 spacing, …`, normalised to 1 at lag 0.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileAutocorrelation {
    /// Lag spacing, metres.
    pub spacing_m: f64,
    /// Values at lags `k · spacing_m`, `k = 0..n`.
    pub values: Vec<f64>,
    /// Zero-lag autocovariance (mean over profiles of each profile's variance), m².
    pub variance_m2: f64,
}

impl ProfileAutocorrelation {
    /// The largest lag, metres.
    pub fn largest_lag_m(&self) -> f64 {
        self.values.len().saturating_sub(1) as f64 * self.spacing_m
    }
}

/// Gwyddion's row-wise (x) autocorrelation: the unbiased 1-D autocovariance of every row about its
/// own mean, averaged over the rows, then normalised to 1 at lag 0. Masked points are filled first.
pub fn profile_autocorrelation_x(
    map: &HeightMap,
) -> Result<ProfileAutocorrelation, RoughnessError> {
    let centred = complete_centred(map)?;
    profile_autocorrelation_x_of(&centred, map.nx(), map.ny(), map.dx())
}

/// Gwyddion's column-wise (y) autocorrelation (see [`profile_autocorrelation_x`]).
pub fn profile_autocorrelation_y(
    map: &HeightMap,
) -> Result<ProfileAutocorrelation, RoughnessError> {
    let centred = complete_centred(map)?;
    profile_autocorrelation_y_of(&centred, map.nx(), map.ny(), map.dy())
}

pub(crate) fn profile_autocorrelation_x_of(
    heights: &[f64],
    nx: usize,
    ny: usize,
    dx: f64,
) -> Result<ProfileAutocorrelation, RoughnessError> {
    let acv =
        mean_profile_autocovariance(ny, nx, |j| heights.get(j * nx..(j + 1) * nx).unwrap_or(&[]));
    normalise_profile(acv, dx, "the row-wise autocorrelation")
}

pub(crate) fn profile_autocorrelation_y_of(
    heights: &[f64],
    nx: usize,
    ny: usize,
    dy: f64,
) -> Result<ProfileAutocorrelation, RoughnessError> {
    let transposed = transpose(heights, ny, nx);
    let acv = mean_profile_autocovariance(nx, ny, |i| {
        transposed.get(i * ny..(i + 1) * ny).unwrap_or(&[])
    });
    normalise_profile(acv, dy, "the column-wise autocorrelation")
}

fn normalise_profile(
    mut acv: Vec<f64>,
    spacing_m: f64,
    operation: &'static str,
) -> Result<ProfileAutocorrelation, RoughnessError> {
    let variance = acv.first().copied().unwrap_or(0.0);
    if !(variance > 0.0 && variance.is_finite()) {
        return Err(RoughnessError::ZeroVariance { operation });
    }
    acv.iter_mut().for_each(|v| *v /= variance);
    Ok(ProfileAutocorrelation {
        spacing_m,
        values: acv,
        variance_m2: variance,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn sinusoid_autocorrelation_is_a_cosine() {
        // z = sin(2π x/λ) with whole periods: AACF(τ, 0) = cos(2π τ/λ) up to the edge term of the
        // unbiased estimator, -(1/(n-τ)) Σ_{i<n-τ} cos(k(2i+τ)), bounded by 1/((n-τ) sin(2π/λ)).
        let (nx, ny, period) = (256usize, 16usize, 32.0);
        let map = HeightMap::new(nx, ny, 1.0, 1.0, {
            (0..nx * ny)
                .map(|k| (2.0 * PI * (k % nx) as f64 / period).sin())
                .collect()
        })
        .unwrap();
        let acf = autocorrelation(&map).unwrap();
        assert!((acf.variance_m2() - 0.5).abs() < 1e-12);
        for lag in [0isize, 3, 8, 16, 40] {
            let expected = (2.0 * PI * lag as f64 / period).cos();
            let got = acf.value_at(lag, 0).unwrap();
            let bound = 1.0 / ((nx as f64 - lag as f64) * (2.0 * PI / period).sin()) + 1e-12;
            assert!(
                (got - expected).abs() <= bound,
                "lag {lag}: {got} vs {expected}"
            );
            // Constant along y.
            assert!((acf.value_at(lag, 5).unwrap() - got).abs() < 1e-9);
            assert!((acf.value_at(-lag, 0).unwrap() - got).abs() < 1e-12);
        }
        assert_eq!(acf.value_at(nx as isize, 0), None);
        assert!(acf
            .value_at(-(nx as isize - 1), -(ny as isize - 1))
            .is_some());
        let profile = profile_autocorrelation_x(&map).unwrap();
        for lag in [0usize, 5, 16] {
            let expected = (2.0 * PI * lag as f64 / period).cos();
            let bound = 1.0 / ((nx - lag) as f64 * (2.0 * PI / period).sin()) + 1e-12;
            assert!((profile.values[lag] - expected).abs() <= bound);
        }
    }

    #[test]
    fn profile_functions_remove_each_profile_mean() {
        // Each row is a different constant plus the same ramp-free pattern: offsets between rows must
        // not enter the row-wise ACF, but they do enter the column-wise one.
        let (nx, ny) = (8usize, 6usize);
        let heights: Vec<f64> = (0..nx * ny)
            .map(|k| {
                let (i, j) = (k % nx, k / nx);
                10.0 * j as f64 + if i % 2 == 0 { 1.0 } else { -1.0 }
            })
            .collect();
        let map = HeightMap::new(nx, ny, 1.0, 1.0, heights).unwrap();
        let x = profile_autocorrelation_x(&map).unwrap();
        assert!((x.variance_m2 - 1.0).abs() < 1e-12);
        assert!((x.values[1] + 1.0).abs() < 1e-12);
        assert!((x.values[2] - 1.0).abs() < 1e-12);
        let y = profile_autocorrelation_y(&map).unwrap();
        // Columns are ramps 10 j (+/- 1 constant): variance of 0,10,..,50 about the mean.
        let ramp: Vec<f64> = (0..ny).map(|j| 10.0 * j as f64).collect();
        let m = mean(&ramp);
        let var = ramp.iter().map(|v| (v - m).powi(2)).sum::<f64>() / ny as f64;
        assert!((y.variance_m2 - var).abs() < 1e-9);
    }

    #[test]
    fn masked_points_are_filled_and_constant_maps_fail() {
        let nan = f64::NAN;
        let map = HeightMap::new(3, 1, 1.0, 1.0, vec![1.0, nan, -1.0]).unwrap();
        let acf = autocorrelation(&map).unwrap();
        // Filled (nearest, breadth-first) to [1, 1, -1] or [1, -1, -1]: either way a valid AACF.
        assert_eq!(acf.value_at(0, 0), Some(1.0));
        let flat = HeightMap::new(4, 4, 1.0, 1.0, vec![2.0; 16]).unwrap();
        assert!(matches!(
            autocorrelation(&flat),
            Err(RoughnessError::ZeroVariance { .. })
        ));
    }
}
