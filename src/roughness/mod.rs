//! ISO 25178 areal roughness parameters of a height map: height (amplitude) parameters, slopes,
//! the areal autocorrelation function (the paper's Eqs. (5), (6)), correlation lengths `L_c`,
//! Sal/Str and the radially averaged PSD.
//!
//! Definitions follow tests/data/REFERENCE-VALUES.md: surfalize 0.19.2 for the ISO parameters
//! (Sa…Sku, Sdq, Sdr, Sal, Str) and Gwyddion's profile-wise autocorrelation for `L_c` along x and y.
//! Every function takes the map as given: level it first (`HeightMap::levelled`).
//!
//! Masked (non-measured) points are left out of the height and slope parameters and filled with the
//! nearest valid height ([`crate::surface::FillMethod::Nearest`]) for the FFT-based functions (ACF,
//! correlation lengths, Sal/Str, PSD). Note that surfalize itself cannot leave points out: the
//! reference values of a map with masked points were computed on the filled map.

mod amplitude;
mod autocorrelation;
mod correlation_length;
mod error;
mod fft;
mod psd;
mod slopes;
mod spline;
mod texture;

pub use amplitude::{amplitude, AmplitudeParameters};
pub use autocorrelation::{
    autocorrelation, profile_autocorrelation_x, profile_autocorrelation_y, Autocorrelation,
    ProfileAutocorrelation,
};
pub use correlation_length::{
    correlation_length_x, correlation_length_y, directional_correlation,
    directional_correlation_of, first_crossing, DirectionalCorrelation, CORRELATION_THRESHOLD,
    DIRECTION_COUNT,
};
pub use error::RoughnessError;
pub use psd::{radial_psd, PsdPoint};
pub use slopes::{slopes, SlopeParameters};
pub use texture::{texture, texture_of, TextureParameters, SAL_THRESHOLD};

use crate::surface::HeightMap;

/// All roughness parameters of a map. Lengths in metres.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Roughness {
    /// Arithmetic mean height Sa.
    pub sa_m: f64,
    /// Root-mean-square height Sq, the paper's Eq. (4).
    pub sq_m: f64,
    /// Skewness Ssk.
    pub ssk: f64,
    /// Kurtosis Sku.
    pub sku: f64,
    /// Maximum peak height Sp.
    pub sp_m: f64,
    /// Maximum pit depth Sv.
    pub sv_m: f64,
    /// Maximum height Sz = Sp + Sv.
    pub sz_m: f64,
    /// Root-mean-square gradient Sdq.
    pub sdq: f64,
    /// Developed interfacial area ratio Sdr, percent.
    pub sdr_percent: f64,
    /// Correlation length along x (1/e of the row-wise ACF).
    pub lc_x_m: f64,
    /// Correlation length along y (1/e of the column-wise ACF).
    pub lc_y_m: f64,
    /// Shortest 1/e decay length of the areal ACF over directions.
    pub lc_min_m: f64,
    /// Longest 1/e decay length of the areal ACF over directions.
    pub lc_max_m: f64,
    /// Autocorrelation length Sal (s = 0.2).
    pub sal_m: f64,
    /// Texture aspect ratio Str (s = 0.2).
    #[serde(rename = "str")]
    pub str_ratio: f64,
}

/// Which fields of a [`Roughness`] are only bounds because the map is too small for the lengths:
/// the autocorrelation did not decay to its threshold within the lags the map offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct BoundedParameters {
    /// `lc_x_m` is the largest lag `(nx - 1) dx`, a lower bound.
    pub lc_x: bool,
    /// `lc_y_m` is the largest lag `(ny - 1) dy`, a lower bound.
    pub lc_y: bool,
    /// Some direction never decays: `lc_max_m` (and possibly `lc_min_m`) are lower bounds.
    pub lc_directional: bool,
    /// The AACF exceeds 0.2 over the whole lag field: `sal_m` is the smallest half-extent of the
    /// lag field (a lower bound) and `str_ratio` is 1.
    pub sal: bool,
    /// The region above 0.2 reaches the edge of the lag field: `str_ratio` is an upper bound.
    pub str_ratio: bool,
}

impl BoundedParameters {
    /// Whether any parameter is a bound.
    pub fn any(&self) -> bool {
        self.lc_x || self.lc_y || self.lc_directional || self.sal || self.str_ratio
    }
}

/// [`Roughness`] with the flags that tell which of its lengths are bounds.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RoughnessReport {
    /// The parameters (bounds where flagged).
    pub parameters: Roughness,
    /// Which parameters are bounds rather than values.
    pub bounded: BoundedParameters,
}

/// All parameters of a map as given (the caller levels it first); masked points are excluded from
/// the amplitude and slope parameters and filled (`FillMethod::Nearest`) for the FFT-based ACF/PSD,
/// as REFERENCE-VALUES.md did. Lengths the map is too small to measure hold their bounds (see
/// [`roughness_report`] for the flags); the result never holds NaN.
///
/// Errors: no valid point, constant heights, a map narrower than 2 points in either direction.
pub fn roughness(map: &HeightMap) -> Result<Roughness, RoughnessError> {
    roughness_report(map).map(|report| report.parameters)
}

/// [`roughness`] with the flags of the parameters that are only bounds.
pub fn roughness_report(map: &HeightMap) -> Result<RoughnessReport, RoughnessError> {
    let (nx, ny, dx, dy) = (map.nx(), map.ny(), map.dx(), map.dy());
    // The point-wise parameters run beside the FFT work.
    let ((heights, slope), spectral) = rayon::join(
        || (amplitude(map), slopes(map)),
        || -> Result<_, RoughnessError> {
            let centred = autocorrelation::complete_centred(map)?;
            let (areal, (profile_x, profile_y)) = rayon::join(
                || Autocorrelation::from_centred(&centred, nx, ny, dx, dy),
                || {
                    rayon::join(
                        || autocorrelation::profile_autocorrelation_x_of(&centred, nx, ny, dx),
                        || autocorrelation::profile_autocorrelation_y_of(&centred, nx, ny, dy),
                    )
                },
            );
            Ok((areal, profile_x, profile_y))
        },
    );
    let (heights, slope) = (heights?, slope?);
    let (areal, profile_x, profile_y) = spectral?;
    let areal = areal?;
    let mut bounded = BoundedParameters::default();
    let profile_length = |acf, len: usize, spacing: f64, flag: &mut bool| {
        match correlation_length::profile_length_or_no_decay(acf, "", len, spacing) {
            Ok(length) => Ok(length),
            Err(RoughnessError::NoDecay { largest_lag_m, .. }) => {
                *flag = true;
                Ok(largest_lag_m)
            }
            Err(e) => Err(e),
        }
    };
    let lc_x_m = profile_length(profile_x, nx, dx, &mut bounded.lc_x)?;
    let lc_y_m = profile_length(profile_y, ny, dy, &mut bounded.lc_y)?;

    let largest_radius = (areal.max_lag_i() as f64 * dx).min(areal.max_lag_j() as f64 * dy);
    let (lc_min_m, lc_max_m) = match directional_correlation_of(&areal) {
        Ok(d) => {
            bounded.lc_directional = !d.decays_in_every_direction;
            (d.lc_min_m, d.lc_max_m)
        }
        Err(_) => {
            bounded.lc_directional = true;
            (largest_radius, largest_radius)
        }
    };

    let (sal_m, str_ratio) = match texture_of(&areal, SAL_THRESHOLD) {
        Ok(t) => {
            bounded.str_ratio = !t.decays_within_field;
            (t.sal_m, t.str_ratio)
        }
        Err(RoughnessError::NoDecay { .. }) => {
            bounded.sal = true;
            bounded.str_ratio = true;
            (largest_radius, 1.0)
        }
        Err(e) => return Err(e),
    };

    Ok(RoughnessReport {
        parameters: Roughness {
            sa_m: heights.sa_m,
            sq_m: heights.sq_m,
            ssk: heights.ssk,
            sku: heights.sku,
            sp_m: heights.sp_m,
            sv_m: heights.sv_m,
            sz_m: heights.sz_m,
            sdq: slope.sdq,
            sdr_percent: slope.sdr_percent,
            lc_x_m,
            lc_y_m,
            lc_min_m,
            lc_max_m,
            sal_m,
            str_ratio,
        },
        bounded,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;
    use rustfft::num_complex::Complex;
    use rustfft::FftPlanner;
    use std::f64::consts::PI;

    /// Standard normal deviates by Box–Muller.
    fn normal(rng: &mut Pcg64) -> f64 {
        let u: f64 = rng.random::<f64>().max(1e-300);
        let v: f64 = rng.random();
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }

    /// An `n x n` periodic Gaussian random field with the Gaussian ACF `exp(-r²/ξ²)`: white noise
    /// filtered in Fourier space by the square root of its PSD, `exp(-π² ξ² f² / 2)`.
    fn gaussian_surface(n: usize, dx: f64, xi: f64, seed: u64) -> HeightMap {
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut field: Vec<Complex<f64>> = (0..n * n)
            .map(|_| Complex::new(normal(&mut rng), 0.0))
            .collect();
        let mut planner = FftPlanner::<f64>::new();
        let forward = planner.plan_fft_forward(n);
        let inverse = planner.plan_fft_inverse(n);
        let transform_2d =
            |field: &mut Vec<Complex<f64>>, fft: &std::sync::Arc<dyn rustfft::Fft<f64>>| {
                for row in field.chunks_mut(n) {
                    fft.process(row);
                }
                let mut column = vec![Complex::new(0.0, 0.0); n];
                for i in 0..n {
                    for j in 0..n {
                        column[j] = field[j * n + i];
                    }
                    fft.process(&mut column);
                    for j in 0..n {
                        field[j * n + i] = column[j];
                    }
                }
            };
        transform_2d(&mut field, &forward);
        let frequency = |k: usize| {
            let signed = if k <= n / 2 {
                k as f64
            } else {
                k as f64 - n as f64
            };
            signed / (n as f64 * dx)
        };
        for j in 0..n {
            for i in 0..n {
                let f2 = frequency(i).powi(2) + frequency(j).powi(2);
                field[j * n + i] *= (-PI * PI * xi * xi * f2 / 2.0).exp();
            }
        }
        transform_2d(&mut field, &inverse);
        // Scale to Sq = 20 nm: gentle slopes (Sdq ~ 0.02 at ξ of a few µm).
        let raw: Vec<f64> = field.iter().map(|c| c.re).collect();
        let mean = raw.iter().sum::<f64>() / raw.len() as f64;
        let rms = (raw.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / raw.len() as f64).sqrt();
        let heights = raw.iter().map(|h| (h - mean) / rms * 20e-9).collect();
        HeightMap::new(n, n, dx, dx, heights).unwrap()
    }

    #[test]
    fn gaussian_random_surface_matches_its_acf() {
        // ACF exp(-r²/ξ²): Lc (1/e) = ξ in every direction, Sal (0.2) = ξ √(ln 5) = 1.269 ξ, Str ≈ 1,
        // Ssk ≈ 0, Sku ≈ 3. Forward-difference Sdq² = 4 Sq² (1 - exp(-(dx/ξ)²)) / dx² (→ 2 Sq/ξ).
        // 512² points at ξ = 5 samples hold ~10⁴ correlation areas: a few per cent of scatter.
        let (n, dx) = (512usize, 0.5e-6);
        let xi = 5.0 * dx;
        let map = gaussian_surface(n, dx, xi, 7);
        let report = roughness_report(&map).unwrap();
        let r = report.parameters;
        assert!(!report.bounded.any(), "{:?}", report.bounded);
        let within = |value: f64, expected: f64, tolerance: f64, what: &str| {
            assert!(
                (value / expected - 1.0).abs() < tolerance,
                "{what}: {value:e} vs {expected:e}"
            );
        };
        within(r.lc_x_m, xi, 0.05, "Lc_x");
        within(r.lc_y_m, xi, 0.05, "Lc_y");
        within(r.lc_min_m, xi, 0.10, "Lc_min");
        within(r.lc_max_m, xi, 0.10, "Lc_max");
        assert!(r.lc_min_m <= r.lc_max_m);
        within(r.sal_m, xi * 5f64.ln().sqrt(), 0.06, "Sal");
        assert!(
            r.str_ratio > 0.8 && r.str_ratio <= 1.0,
            "Str {}",
            r.str_ratio
        );
        // Sample moments of ~10⁴ independent areas: sd(Ssk) ≈ √(6/10⁴), sd(Sku) ≈ √(24/10⁴); 3 sd.
        assert!(r.ssk.abs() < 0.08, "Ssk {}", r.ssk);
        assert!((r.sku - 3.0).abs() < 0.15, "Sku {}", r.sku);
        let sdq = 2.0 * r.sq_m * (1.0 - (-(dx / xi).powi(2)).exp()).sqrt() / dx;
        within(r.sdq, sdq, 0.03, "Sdq");
        within(r.sdq, 2.0 * r.sq_m / xi, 0.04, "Sdq (continuous)");
        // Sdr of a gently sloped surface ≈ Sdq²/2 (in per cent).
        within(r.sdr_percent, 50.0 * r.sdq * r.sdq, 0.01, "Sdr");
        assert!((r.sz_m - (r.sp_m + r.sv_m)).abs() < 1e-20);
    }

    #[test]
    fn psd_integrates_to_the_variance() {
        let map = gaussian_surface(128, 1e-6, 4e-6, 3);
        let points = radial_psd(&map).unwrap();
        let sq = amplitude(&map).unwrap().sq_m;
        // Exact discrete Parseval over the annuli.
        let exact: f64 = points.iter().map(|p| p.psd_m4 * p.area_per_m2).sum();
        assert!((exact / (sq * sq) - 1.0).abs() < 1e-9);
        // The continuous radial form ∫ 2π f P(f) df.
        let df = points[1].frequency_per_m - points[0].frequency_per_m;
        let radial: f64 = points
            .iter()
            .map(|p| 2.0 * PI * p.frequency_per_m * p.psd_m4 * df)
            .sum();
        assert!(
            (radial / (sq * sq) - 1.0).abs() < 0.03,
            "{radial:e} vs {:e}",
            sq * sq
        );
    }

    #[test]
    fn masked_points_do_not_change_sq_of_noise_on_a_plateau() {
        // 1 µm plateau plus 10 nm white noise; mask a random 10 % and a 40 x 40 block. Masked points
        // must neither enter as numbers (NaN, or the plateau height as zeros) nor bias Sq.
        let (n, sigma) = (200usize, 10e-9);
        let mut rng = Pcg64::seed_from_u64(11);
        let heights: Vec<f64> = (0..n * n)
            .map(|_| 1e-6 + sigma * normal(&mut rng))
            .collect();
        let full = HeightMap::new(n, n, 1e-6, 1e-6, heights.clone()).unwrap();
        let mut masked_heights = heights;
        for (k, h) in masked_heights.iter_mut().enumerate() {
            let (i, j) = (k % n, k / n);
            if rng.random::<f64>() < 0.1 || (50..90).contains(&i) && (20..60).contains(&j) {
                *h = f64::NAN;
            }
        }
        let masked = HeightMap::new(n, n, 1e-6, 1e-6, masked_heights).unwrap();
        let (a, b) = (roughness(&full).unwrap(), roughness(&masked).unwrap());
        assert!((a.sq_m / sigma - 1.0).abs() < 0.02, "Sq {}", a.sq_m);
        assert!(
            (b.sq_m / a.sq_m - 1.0).abs() < 0.02,
            "masked Sq {} vs {}",
            b.sq_m,
            a.sq_m
        );
        assert!((b.sa_m / a.sa_m - 1.0).abs() < 0.02);
        assert!((b.sku - 3.0).abs() < 0.15);
        // White noise: forward differences have variance 2σ² per axis, so Sdq = 2σ/dx.
        assert!(
            (b.sdq / (2.0 * sigma / 1e-6) - 1.0).abs() < 0.03,
            "Sdq {}",
            b.sdq
        );
        // Every number finite.
        let json = serde_json::to_value(b).unwrap();
        assert!(json
            .as_object()
            .unwrap()
            .values()
            .all(|v| v.as_f64().is_some()));
    }

    #[test]
    fn serialises_with_the_iso_name_of_str_and_round_trips() {
        let map = gaussian_surface(64, 1e-6, 3e-6, 5);
        let r = roughness(&map).unwrap();
        let json = serde_json::to_string(&r).unwrap();
        assert!(json.contains("\"str\":"));
        let back: Roughness = serde_json::from_str(&json).unwrap();
        // serde_json's default float parsing may differ from the written value in the last bit.
        let (a, b) = (
            serde_json::to_value(r).unwrap(),
            serde_json::to_value(back).unwrap(),
        );
        let (a, b) = (a.as_object().unwrap(), b.as_object().unwrap());
        assert_eq!(a.len(), 15);
        for (key, value) in a {
            let (x, y) = (value.as_f64().unwrap(), b[key].as_f64().unwrap());
            assert!((x - y).abs() <= 1e-15 * x.abs(), "{key}: {x} vs {y}");
        }
    }

    #[test]
    fn lengths_a_map_cannot_measure_are_flagged_bounds() {
        // Ridges along y (z depends on x only): the columns never decorrelate.
        let map = HeightMap::from_fn(64, 32, 1e-6, 1e-6, |x, _| (x / 3e-6).sin() * 1e-7).unwrap();
        let report = roughness_report(&map).unwrap();
        assert!(report.bounded.lc_y && !report.bounded.lc_x);
        assert!(report.bounded.str_ratio && report.bounded.lc_directional);
        assert!((report.parameters.lc_y_m - 31.0 * 1e-6).abs() < 1e-15);
        assert!(report.parameters.str_ratio > 0.0 && report.parameters.str_ratio.is_finite());
        assert!(matches!(
            correlation_length_y(&map),
            Err(RoughnessError::NoDecay { .. })
        ));
        let flat = HeightMap::new(8, 8, 1e-6, 1e-6, vec![3e-6; 64]).unwrap();
        assert!(matches!(
            roughness(&flat),
            Err(RoughnessError::ZeroVariance { .. })
        ));
        let line = HeightMap::new(8, 1, 1e-6, 1e-6, (0..8).map(|k| k as f64).collect()).unwrap();
        assert!(matches!(
            roughness(&line),
            Err(RoughnessError::MapTooSmall { .. })
        ));
    }
}
