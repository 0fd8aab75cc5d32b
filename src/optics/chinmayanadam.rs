//! Eq. (2) of Vernhes et al. (2008): Chinmayanandam's (1919) specular intensity of a surface whose
//! height irregularities are normally distributed (the paper spells the name "Chinmayanadam").
//!
//! I = exp(-8 pi^2 cos^2 R / (alpha lambda^2)), with R the view (= incidence) angle, lambda the wavelength
//! and alpha (m^-2) the constant of the Gaussian height law p(h) ~ exp(-alpha h^2). That law has variance
//! sigma^2 = 1 / (2 alpha), so Eq. (2) is the same attenuation as the exponential of Eq. (3),
//! exp(-(4 pi sigma cos R / lambda)^2) (see [`chinmayanadam_alpha_from_sq`]). This alpha is *not* the
//! Beckmann rms slope used elsewhere in this module.

use super::special::not_positive;
use std::f64::consts::PI;

/// Eq. (2): relative specular intensity I = exp(-8 pi^2 cos^2(view_angle) / (alpha lambda^2)).
///
/// * `view_angle` — R, the viewing (specular) angle from the normal, radians;
/// * `alpha_per_square_metre` — alpha, the constant of the height distribution exp(-alpha h^2), m^-2
///   (alpha = 1 / (2 Sq^2)); alpha -> infinity is a perfectly smooth surface (I = 1);
/// * `wavelength_m` — lambda, metres.
///
/// Returns NaN for a non-positive alpha or wavelength.
pub fn chinmayanadam(view_angle: f64, alpha_per_square_metre: f64, wavelength_m: f64) -> f64 {
    if not_positive(alpha_per_square_metre) || not_positive(wavelength_m) {
        return f64::NAN;
    }
    let cos_view = view_angle.cos();
    (-8.0 * PI * PI * cos_view * cos_view / (alpha_per_square_metre * wavelength_m * wavelength_m))
        .exp()
}

/// The alpha of Eq. (2) (m^-2) for a Gaussian height distribution of rms `sq_m` (metres): 1 / (2 Sq^2).
pub fn chinmayanadam_alpha_from_sq(sq_m: f64) -> f64 {
    1.0 / (2.0 * sq_m * sq_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits() {
        assert!((chinmayanadam(std::f64::consts::FRAC_PI_2, 1e12, 550e-9) - 1.0).abs() < 1e-15);
        assert!(chinmayanadam(0.0, 0.0, 550e-9).is_nan());
        // rougher (smaller alpha) is less glossy
        assert!(chinmayanadam(0.3, 1e12, 550e-9) < chinmayanadam(0.3, 1e14, 550e-9));
    }
}
