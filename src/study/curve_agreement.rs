//! How well a simulated indicatrix agrees with a measured curve (docs/physics.md, "Simulated
//! against measured curves"): both normalised to their own peak, as the paper compares them, the
//! simulated curve interpolated linearly onto the measured angles inside its own range, then
//! R² of y = x, the rms difference, the ratio of the peaks (raw units) and of the full widths at
//! half maximum, and the offset of the peaks.

use super::agreement::r_squared_identity;
use serde::Serialize;

/// The comparison of one simulated and one measured curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurveAgreement {
    /// Simulated peak / measured peak in their raw units. Only meaningful when both are in the
    /// same unit (a measured signal in arbitrary units gives an arbitrary ratio).
    pub peak_ratio: f64,
    /// Angle of the simulated peak minus that of the measured one, degrees.
    pub peak_offset_deg: f64,
    /// R² of y = x between the normalised simulated (y) and measured (x) values at the measured
    /// angles: 1 - Σ (s - m)² / Σ (m - mean m)². None when the measured values are all equal.
    pub r2: Option<f64>,
    /// sqrt(mean (s - m)²) of the normalised values (fractions of the peaks).
    pub rms_difference: f64,
    /// FWHM of the simulated curve / FWHM of the measured one; None when either never falls to
    /// half its peak on one side within its angles.
    pub width_ratio: Option<f64>,
    /// Measured points inside the simulated range (the points compared).
    pub points_used: usize,
}

/// Why two curves cannot be compared.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CurveAgreementError {
    #[error("the {0} curve has no positive peak")]
    NoPeak(&'static str),
    #[error(
        "only {0} measured point(s) lie within the simulated angles {1:.1} to {2:.1} deg (at least 2 needed)"
    )]
    TooFewPoints(usize, f64, f64),
    #[error("the {0} curve has a value or angle that is not a number")]
    NotFinite(&'static str),
}

/// Points sorted by angle, checked finite.
fn sorted(points: &[[f64; 2]], what: &'static str) -> Result<Vec<[f64; 2]>, CurveAgreementError> {
    if points.iter().flatten().any(|v| !v.is_finite()) {
        return Err(CurveAgreementError::NotFinite(what));
    }
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| a[0].total_cmp(&b[0]));
    Ok(sorted)
}

/// The highest point (the first on a tie).
fn peak(points: &[[f64; 2]]) -> [f64; 2] {
    points
        .iter()
        .copied()
        .fold([f64::NAN, f64::NEG_INFINITY], |best, p| {
            if p[1] > best[1] {
                p
            } else {
                best
            }
        })
}

/// Linear interpolation of sorted `points` at `x` (inside their range).
fn interpolate(points: &[[f64; 2]], x: f64) -> f64 {
    let k = points.partition_point(|p| p[0] < x);
    if k == 0 {
        return points[0][1];
    }
    if k == points.len() {
        return points[k - 1][1];
    }
    if points[k][0] == x {
        return points[k][1];
    }
    let (a, b) = (points[k - 1], points[k]);
    if b[0] == a[0] {
        return b[1];
    }
    a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])
}

/// Full width at half maximum of sorted `points`, from the highest point outwards to the first
/// crossing of half its value on each side, interpolated linearly; None when a side never
/// crosses.
pub fn full_width_half_maximum(points: &[[f64; 2]]) -> Option<f64> {
    let top = points
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |best, (k, p)| {
            if p[1] > best.1 {
                (k, p[1])
            } else {
                best
            }
        });
    let (k, max) = top;
    if max <= 0.0 {
        return None;
    }
    let half = max / 2.0;
    let crossing = |a: [f64; 2], b: [f64; 2]| a[0] + (half - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
    let left = (1..=k)
        .rev()
        .find(|&j| points[j - 1][1] < half)
        .map(|j| crossing(points[j - 1], points[j]))?;
    let right = (k..points.len() - 1)
        .find(|&j| points[j + 1][1] < half)
        .map(|j| crossing(points[j], points[j + 1]))?;
    Some(right - left)
}

/// Compares a simulated curve (angle, value) with a measured one: see the module's summary.
pub fn curve_agreement(
    simulated: &[[f64; 2]],
    measured: &[[f64; 2]],
) -> Result<CurveAgreement, CurveAgreementError> {
    let simulated = sorted(simulated, "simulated")?;
    let measured = sorted(measured, "measured")?;
    let (sim_peak, meas_peak) = (peak(&simulated), peak(&measured));
    if sim_peak[1] <= 0.0 {
        return Err(CurveAgreementError::NoPeak("simulated"));
    }
    if meas_peak[1] <= 0.0 {
        return Err(CurveAgreementError::NoPeak("measured"));
    }
    let (lo, hi) = (simulated[0][0], simulated[simulated.len() - 1][0]);
    let pairs: Vec<(f64, f64)> = measured
        .iter()
        .filter(|p| p[0] >= lo && p[0] <= hi)
        .map(|p| {
            (
                interpolate(&simulated, p[0]) / sim_peak[1],
                p[1] / meas_peak[1],
            )
        })
        .collect();
    if pairs.len() < 2 {
        return Err(CurveAgreementError::TooFewPoints(pairs.len(), lo, hi));
    }
    let rms = (pairs.iter().map(|(s, m)| (s - m).powi(2)).sum::<f64>() / pairs.len() as f64).sqrt();
    let width_ratio = match (
        full_width_half_maximum(&simulated),
        full_width_half_maximum(&measured),
    ) {
        (Some(s), Some(m)) if m > 0.0 => Some(s / m),
        _ => None,
    };
    Ok(CurveAgreement {
        peak_ratio: sim_peak[1] / meas_peak[1],
        peak_offset_deg: sim_peak[0] - meas_peak[0],
        r2: r_squared_identity(&pairs),
        rms_difference: rms,
        width_ratio,
        points_used: pairs.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gaussian(centre: f64, sigma: f64, height: f64, step: f64) -> Vec<[f64; 2]> {
        let n = (178.0 / step) as usize;
        (0..=n)
            .map(|k| {
                let t = -89.0 + k as f64 * step;
                [
                    t,
                    height * (-(t - centre).powi(2) / (2.0 * sigma * sigma)).exp(),
                ]
            })
            .collect()
    }

    #[test]
    fn the_fwhm_of_a_gaussian_is_its_closed_form() {
        let sigma = 3.0;
        let fwhm = full_width_half_maximum(&gaussian(40.0, sigma, 1.0, 0.05)).unwrap();
        let exact = 2.0 * (2.0 * 2f64.ln()).sqrt() * sigma;
        assert!((fwhm - exact).abs() < 1e-3, "{fwhm} vs {exact}");
        // A curve that never falls to half on one side has no width.
        assert_eq!(
            full_width_half_maximum(&[[0.0, 1.0], [1.0, 0.9], [2.0, 0.1]]),
            None
        );
    }

    #[test]
    fn a_curve_against_itself_agrees_exactly() {
        let sim = gaussian(75.0, 4.0, 0.02, 1.0);
        let meas = gaussian(75.0, 4.0, 812.0, 0.5);
        let a = curve_agreement(&sim, &meas).unwrap();
        assert!((a.peak_ratio - 0.02 / 812.0).abs() < 1e-15);
        assert_eq!(a.peak_offset_deg, 0.0);
        // Linear interpolation of a 1-degree grid onto half degrees: close to, not exactly, 1.
        assert!(a.r2.unwrap() > 0.999, "{:?}", a.r2);
        assert!(a.rms_difference < 0.01);
        assert!((a.width_ratio.unwrap() - 1.0).abs() < 0.01);
        let same = curve_agreement(&sim, &sim).unwrap();
        assert_eq!(same.r2, Some(1.0));
        assert_eq!(same.rms_difference, 0.0);
        assert_eq!(same.width_ratio, Some(1.0));
        assert_eq!(same.points_used, sim.len());
    }

    #[test]
    fn width_and_shift_are_seen() {
        let sim = gaussian(60.0, 3.0, 1.0, 0.25);
        let wide = gaussian(60.0, 6.0, 1.0, 0.25);
        let a = curve_agreement(&sim, &wide).unwrap();
        assert!(
            (a.width_ratio.unwrap() - 0.5).abs() < 0.005,
            "{:?}",
            a.width_ratio
        );
        assert!(a.r2.unwrap() < 1.0);
        let r2_of_shift = |shift: f64| {
            curve_agreement(&sim, &gaussian(60.0 + shift, 3.0, 1.0, 0.25))
                .unwrap()
                .r2
                .unwrap()
        };
        let (r1, r3, r6) = (r2_of_shift(1.0), r2_of_shift(3.0), r2_of_shift(6.0));
        assert!(r1 < 1.0 && r3 < r1 && r6 < r3, "{r1} {r3} {r6}");
        let shifted = curve_agreement(&sim, &gaussian(63.0, 3.0, 1.0, 0.25)).unwrap();
        assert!((shifted.peak_offset_deg + 3.0).abs() < 1e-9);
        assert!((shifted.width_ratio.unwrap() - 1.0).abs() < 1e-3);
    }

    #[test]
    fn only_the_simulated_range_is_compared_and_bad_curves_are_refused() {
        let sim: Vec<[f64; 2]> = gaussian(30.0, 5.0, 1.0, 1.0)
            .into_iter()
            .filter(|p| p[0] >= 0.0)
            .collect();
        let meas = gaussian(30.0, 5.0, 1.0, 1.0);
        let a = curve_agreement(&sim, &meas).unwrap();
        assert_eq!(a.points_used, sim.len());
        assert!(matches!(
            curve_agreement(&sim, &[[-50.0, 1.0], [-40.0, 2.0]]),
            Err(CurveAgreementError::TooFewPoints(0, _, _))
        ));
        assert!(matches!(
            curve_agreement(&sim, &[[10.0, 0.0], [20.0, 0.0]]),
            Err(CurveAgreementError::NoPeak("measured"))
        ));
        assert!(matches!(
            curve_agreement(&[[0.0, f64::NAN]], &meas),
            Err(CurveAgreementError::NotFinite("simulated"))
        ));
    }
}
