//! The radially averaged power spectral density of a map.
//!
//! Normalisation: the 2-D PSD is the periodogram `C(fx, fy) = dx dy |Z(fx, fy)|² / (nx ny)` of the
//! mean-free heights (unnormalised DFT `Z`), in m⁴, so that its integral over the frequency plane is
//! the height variance: `Σ C Δfx Δfy = Sq²` (Parseval), with `Δfx = 1/(nx dx)`, `Δfy = 1/(ny dy)`.
//! The radial PSD `P(f)` averages `C` over annuli `|f| ∈ [(b - ½) Δf, (b + ½) Δf)` with
//! `Δf = max(Δfx, Δfy)`, so `Σ_b P_b · area_b = Sq²` exactly and `∫ 2π f P(f) df ≈ Sq²`.
//! Frequencies are in cycles per metre; masked points are filled (nearest) first, no window is
//! applied, and the map is used as given (level it first).

use super::autocorrelation::complete_centred;
use super::fft::power_spectrum_2d;
use super::RoughnessError;
use crate::surface::HeightMap;

/// One annulus of the radially averaged PSD.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PsdPoint {
    /// Centre frequency of the annulus, cycles per metre (`b Δf`).
    pub frequency_per_m: f64,
    /// Mean 2-D PSD over the annulus, m⁴.
    pub psd_m4: f64,
    /// Area of the frequency plane the annulus's DFT bins cover (`count Δfx Δfy`), m⁻²;
    /// `Σ psd_m4 · area_per_m2 = Sq²`.
    pub area_per_m2: f64,
    /// Number of DFT bins averaged.
    pub bins: usize,
}

/// The radially averaged PSD of `map`, annuli `b = 1, 2, …` out to the corner frequency, empty ones
/// left out (the zero-frequency bin, which holds nothing after mean removal, is not listed).
///
/// Errors: no valid point; a map narrower than 2 points in either direction.
pub fn radial_psd(map: &HeightMap) -> Result<Vec<PsdPoint>, RoughnessError> {
    let (nx, ny) = (map.nx(), map.ny());
    if nx < 2 || ny < 2 {
        return Err(RoughnessError::MapTooSmall {
            nx,
            ny,
            min: 2,
            operation: "the power spectral density",
        });
    }
    let centred = complete_centred(map)?;
    let power = power_spectrum_2d(&centred, nx, ny);
    let (dx, dy) = (map.dx(), map.dy());
    let (dfx, dfy) = (1.0 / (nx as f64 * dx), 1.0 / (ny as f64 * dy));
    let df = dfx.max(dfy);
    let scale = dx * dy / (nx as f64 * ny as f64);
    let signed = |k: usize, n: usize| {
        if k <= n / 2 {
            k as f64
        } else {
            k as f64 - n as f64
        }
    };
    let f_max = ((nx / 2) as f64 * dfx).hypot((ny / 2) as f64 * dfy);
    let bin_count = (f_max / df + 0.5).floor() as usize + 1;
    let mut sums = vec![0.0f64; bin_count];
    let mut counts = vec![0usize; bin_count];
    for l in 0..ny {
        let fy = signed(l, ny) * dfy;
        for k in 0..nx {
            let fx = signed(k, nx) * dfx;
            let b = (fx.hypot(fy) / df + 0.5).floor() as usize;
            if let (Some(sum), Some(count), Some(&p)) =
                (sums.get_mut(b), counts.get_mut(b), power.get(l * nx + k))
            {
                *sum += p * scale;
                *count += 1;
            }
        }
    }
    Ok((1..bin_count)
        .filter(|&b| counts[b] > 0)
        .map(|b| PsdPoint {
            frequency_per_m: b as f64 * df,
            psd_m4: sums[b] / counts[b] as f64,
            area_per_m2: counts[b] as f64 * dfx * dfy,
            bins: counts[b],
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn parseval_holds_exactly_over_the_annuli() {
        let map = HeightMap::from_fn(48, 36, 1e-6, 1.5e-6, |x, y| {
            (x * 3.1e5).sin() * 1e-7 + (x * y * 4e10).cos() * 5e-8 + (y * 2e5).sin() * 2e-7
        })
        .unwrap();
        let points = radial_psd(&map).unwrap();
        let integral: f64 = points.iter().map(|p| p.psd_m4 * p.area_per_m2).sum();
        let mean = map.mean_height().unwrap();
        let variance = map
            .heights()
            .iter()
            .map(|h| (h - mean).powi(2))
            .sum::<f64>()
            / map.heights().len() as f64;
        assert!(
            (integral / variance - 1.0).abs() < 1e-10,
            "{integral} vs {variance}"
        );
    }

    #[test]
    fn a_sinusoid_peaks_at_its_frequency() {
        let (nx, period) = (128usize, 16.0);
        let dx = 0.5e-6;
        let map = HeightMap::new(nx, 64, dx, dx, {
            (0..nx * 64)
                .map(|k| 1e-6 * (2.0 * PI * (k % nx) as f64 / period).sin())
                .collect()
        })
        .unwrap();
        let points = radial_psd(&map).unwrap();
        let peak = points
            .iter()
            .max_by(|a, b| a.psd_m4.total_cmp(&b.psd_m4))
            .unwrap();
        assert!((peak.frequency_per_m * period * dx - 1.0).abs() < 1e-9);
    }
}
