//! ISO 25178-2 height (amplitude) parameters of the valid points of a map, about their mean.

use super::autocorrelation::NEGLIGIBLE_SPREAD;
use super::RoughnessError;
use crate::surface::HeightMap;

/// Height parameters of a map (ISO 25178-2), lengths in metres. Heights are taken about the mean of
/// the valid points (the caller levels the map first); masked points are left out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmplitudeParameters {
    /// Arithmetic mean height `Sa = (1/n) Σ |z - z̄|`.
    pub sa_m: f64,
    /// Root-mean-square height, the paper's Eq. (4): `Sq = sqrt((1/n) Σ (z - z̄)²)`.
    pub sq_m: f64,
    /// Skewness `Ssk = (1/n) Σ (z - z̄)³ / Sq³` (population moment).
    pub ssk: f64,
    /// Kurtosis `Sku = (1/n) Σ (z - z̄)⁴ / Sq⁴` (population moment; 3 for a Gaussian).
    pub sku: f64,
    /// Maximum peak height `Sp = max(z - z̄)`.
    pub sp_m: f64,
    /// Maximum pit depth `Sv = -min(z - z̄)` (a positive number).
    pub sv_m: f64,
    /// Maximum height `Sz = Sp + Sv`.
    pub sz_m: f64,
}

/// Sa, Sq (Eq. (4)), Ssk, Sku, Sp, Sv and Sz of the valid points of `map`, about their mean, as
/// surfalize computes them.
///
/// Errors: no valid point; all valid heights equal, to rounding (Ssk and Sku are then 0/0).
pub fn amplitude(map: &HeightMap) -> Result<AmplitudeParameters, RoughnessError> {
    let valid = || map.heights().iter().copied().filter(|h| h.is_finite());
    let count = valid().count();
    if count == 0 {
        return Err(RoughnessError::TooFewValidPoints {
            valid: 0,
            required: 1,
            operation: "height parameters",
        });
    }
    let n = count as f64;
    let mean = valid().sum::<f64>() / n;
    let (mut abs_sum, mut m2, mut m3, mut m4) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut lowest, mut highest) = (f64::INFINITY, f64::NEG_INFINITY);
    for h in valid() {
        let d = h - mean;
        let d2 = d * d;
        abs_sum += d.abs();
        m2 += d2;
        m3 += d2 * d;
        m4 += d2 * d2;
        lowest = lowest.min(d);
        highest = highest.max(d);
    }
    let sq = (m2 / n).sqrt();
    let magnitude = valid().fold(0.0f64, |a, h| a.max(h.abs()));
    let spread = highest.max(-lowest);
    if sq <= 0.0 || !sq.is_finite() || spread <= NEGLIGIBLE_SPREAD * magnitude {
        return Err(RoughnessError::ZeroVariance {
            operation: "skewness and kurtosis",
        });
    }
    let sp = highest;
    let sv = -lowest;
    Ok(AmplitudeParameters {
        sa_m: abs_sum / n,
        sq_m: sq,
        ssk: m3 / n / sq.powi(3),
        sku: m4 / n / sq.powi(4),
        sp_m: sp,
        sv_m: sv,
        sz_m: sp + sv,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn sinusoid_has_the_closed_form_moments() {
        // z = A sin(2π x / λ) over whole periods: Sq = A/√2, Sa = 2A/π, Ssk = 0, Sku = 3/2.
        let (a, lambda, dx) = (2e-6, 64e-6, 1e-6);
        let map = HeightMap::new(256, 8, dx, dx, {
            let mut h = Vec::new();
            for _ in 0..8 {
                for i in 0..256 {
                    h.push(a * (2.0 * PI * i as f64 * dx / lambda).sin());
                }
            }
            h
        })
        .unwrap();
        let p = amplitude(&map).unwrap();
        assert!((p.sq_m / (a / 2f64.sqrt()) - 1.0).abs() < 1e-12);
        // Sa of the samples is exactly (2/N) cot(π/N) for N = 64 samples per period, which tends to
        // the continuous 2A/π as O(1/N²).
        let samples = lambda / dx;
        let discrete_sa = a * 2.0 / samples / (PI / samples).tan();
        assert!((p.sa_m / discrete_sa - 1.0).abs() < 1e-12);
        assert!((p.sa_m / (2.0 * a / PI) - 1.0).abs() < 1e-3);
        assert!(p.ssk.abs() < 1e-10);
        assert!((p.sku - 1.5).abs() < 1e-10);
        assert!((p.sp_m - a).abs() < 1e-18);
        assert!((p.sv_m - a).abs() < 1e-18);
        assert!((p.sz_m - 2.0 * a).abs() < 1e-18);
    }

    #[test]
    fn two_level_surface_moments() {
        // Heights 0 (3 points) and 1 (1 point): mean 1/4, Sq = √3/4, Ssk = 2/√3, Sku = 7/3.
        let map = HeightMap::new(2, 2, 1.0, 1.0, vec![0.0, 0.0, 0.0, 1.0]).unwrap();
        let p = amplitude(&map).unwrap();
        assert!((p.sq_m - 3f64.sqrt() / 4.0).abs() < 1e-15);
        assert!((p.sa_m - 0.375).abs() < 1e-15);
        assert!((p.ssk - 2.0 / 3f64.sqrt()).abs() < 1e-12);
        assert!((p.sku - 7.0 / 3.0).abs() < 1e-12);
        assert!((p.sp_m - 0.75).abs() < 1e-15);
        assert!((p.sv_m - 0.25).abs() < 1e-15);
    }

    #[test]
    fn masked_points_are_left_out_and_degenerate_maps_fail() {
        let nan = f64::NAN;
        let map = HeightMap::new(3, 2, 1.0, 1.0, vec![0.0, nan, 0.0, nan, 0.0, 1.0]).unwrap();
        let p = amplitude(&map).unwrap();
        assert!((p.sq_m - 3f64.sqrt() / 4.0).abs() < 1e-15);
        let flat = HeightMap::new(2, 2, 1.0, 1.0, vec![5.0; 4]).unwrap();
        assert!(matches!(
            amplitude(&flat),
            Err(RoughnessError::ZeroVariance { .. })
        ));
        let empty = HeightMap::new(2, 1, 1.0, 1.0, vec![nan, nan]).unwrap();
        assert!(matches!(
            amplitude(&empty),
            Err(RoughnessError::TooFewValidPoints { .. })
        ));
    }
}
