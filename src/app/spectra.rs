//! The surface panel's ACF and PSD curves, computed once on the loader thread and cached with the
//! surface (the FFTs of a large map take far longer than a frame).
//!
//! ACF: Gwyddion's profile-wise autocorrelation along x and y (the paper's Eq. 6 on profiles), with
//! the correlation length L_c where it falls to 1/e. PSD: the radially averaged power spectral
//! density, plotted on log-log axes.

use crate::roughness::{
    first_crossing, profile_autocorrelation_x, profile_autocorrelation_y, radial_psd,
    ProfileAutocorrelation, CORRELATION_THRESHOLD,
};
use crate::surface::HeightMap;

/// Most points kept per plotted curve.
pub const MAX_CURVE_POINTS: usize = 400;

/// A profile ACF ready to plot.
#[derive(Debug, Clone, PartialEq)]
pub struct AcfCurve {
    /// (lag in micrometres, ACF value), from lag 0.
    pub points: Vec<[f64; 2]>,
    /// Lag where the ACF first falls below 1/e, micrometres (None: it never does on this map).
    pub correlation_length_um: Option<f64>,
}

/// The cached curves of one surface.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceSpectra {
    /// Along x (rows), or why not (e.g. every row is constant).
    pub acf_x: Result<AcfCurve, String>,
    pub acf_y: Result<AcfCurve, String>,
    /// (log10 frequency in cycles per micrometre, log10 PSD in µm⁴), increasing frequency.
    pub psd_log: Vec<[f64; 2]>,
}

fn acf_curve(acf: &ProfileAutocorrelation) -> AcfCurve {
    let spacing_um = acf.spacing_m * 1e6;
    let correlation_length_um =
        first_crossing(&acf.values, acf.spacing_m, CORRELATION_THRESHOLD).map(|l| l * 1e6);
    // Show out to a few correlation lengths (the decay and the first oscillations), at most half
    // the profile (longer lags average too few pairs to mean much).
    let half = acf.values.len() / 2 + 1;
    let wanted = correlation_length_um
        .map(|l| ((6.0 * l / spacing_um.max(f64::MIN_POSITIVE)).ceil() as usize).max(8))
        .unwrap_or(half);
    let shown = wanted.min(half).max(2).min(acf.values.len());
    let step = shown.div_ceil(MAX_CURVE_POINTS).max(1);
    let points = acf
        .values
        .iter()
        .take(shown)
        .enumerate()
        .step_by(step)
        .map(|(k, &v)| [k as f64 * spacing_um, v])
        .collect();
    AcfCurve {
        points,
        correlation_length_um,
    }
}

/// Computes the ACF and PSD curves of a levelled map.
pub fn surface_spectra(map: &HeightMap) -> Result<SurfaceSpectra, String> {
    let acf_x = profile_autocorrelation_x(map)
        .map(|a| acf_curve(&a))
        .map_err(|e| e.to_string());
    let acf_y = profile_autocorrelation_y(map)
        .map(|a| acf_curve(&a))
        .map_err(|e| e.to_string());
    let psd = radial_psd(map).map_err(|e| e.to_string())?;
    // Up to the Nyquist frequency of the coarser axis: beyond it the annuli are only partly
    // sampled (the corners of the frequency plane).
    let nyquist = 0.5 / map.dx().max(map.dy());
    let positive: Vec<[f64; 2]> = psd
        .iter()
        .filter(|p| p.frequency_per_m > 0.0 && p.frequency_per_m <= nyquist && p.psd_m4 > 0.0)
        .map(|p| {
            [
                (p.frequency_per_m * 1e-6).log10(),
                (p.psd_m4 * 1e24).log10(),
            ]
        })
        .collect();
    // Thin the high frequencies (the annuli are dense there on a log axis) evenly in log f.
    let psd_log = match (positive.first(), positive.last()) {
        (Some(first), Some(last)) if positive.len() > MAX_CURVE_POINTS => {
            let step = (last[0] - first[0]) / MAX_CURVE_POINTS as f64;
            let mut kept: Vec<[f64; 2]> = Vec::with_capacity(MAX_CURVE_POINTS + 1);
            for point in positive {
                if kept.last().is_none_or(|k| point[0] - k[0] >= step) {
                    kept.push(point);
                }
            }
            kept
        }
        _ => positive,
    };
    Ok(SurfaceSpectra {
        acf_x,
        acf_y,
        psd_log,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::synthesis::sine;

    #[test]
    fn sine_profile_acf_is_a_cosine_with_its_closed_form_correlation_length() {
        // z = A sin(2 pi x / L): the profile ACF is cos(2 pi tau / L) (for lags short against the
        // map), which falls to 1/e at tau = L acos(1/e) / (2 pi).
        let (n, dx, wavelength) = (256, 0.5e-6, 16e-6);
        let map = sine(n, 64, dx, 50e-9, wavelength, 0.0).unwrap();
        let spectra = surface_spectra(&map).unwrap();
        let acf_x = spectra.acf_x.as_ref().unwrap();
        assert_eq!(acf_x.points[0], [0.0, 1.0]);
        let expected_um = wavelength * 1e6 * CORRELATION_THRESHOLD.acos() / std::f64::consts::TAU;
        let lc = acf_x.correlation_length_um.unwrap();
        assert!(
            (lc - expected_um).abs() < 0.05 * expected_um,
            "{lc} vs {expected_um}"
        );
        // Agrees with the roughness table's Lc x.
        let lc_x = crate::roughness::correlation_length_x(&map).unwrap();
        assert!((lc - lc_x * 1e6).abs() < 1e-9);
        // The PSD peaks at the sine's frequency, 1/16 per µm.
        let peak =
            spectra.psd_log.iter().fold(
                [0.0, f64::NEG_INFINITY],
                |a, p| if p[1] > a[1] { *p } else { a },
            );
        assert!((10f64.powf(peak[0]) - 1.0 / 16.0).abs() < 0.01, "{peak:?}");
        assert!(acf_x.points.len() <= MAX_CURVE_POINTS + 1);
    }
}
