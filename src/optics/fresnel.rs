//! Fresnel reflectance of an optically smooth interface between air (index 1) and a medium:
//! Eq. (1) of Vernhes et al. (2008) for a real index, and the exact closed form for a complex index
//! n + i k (Born & Wolf, *Principles of Optics*, sec. 14.2).
//!
//! All functions take the cosine of the angle of incidence (measured from the local normal), clamped to
//! [0, 1]; a NaN cosine propagates.

use serde::{Deserialize, Serialize};

/// A complex refractive index `n + i k` (k >= 0 absorbs: metals, inks).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ComplexIndex {
    /// Real part (phase index).
    pub n: f64,
    /// Extinction coefficient (imaginary part), k >= 0.
    #[serde(default)]
    pub k: f64,
}

impl ComplexIndex {
    /// `n + i k`.
    pub const fn new(n: f64, k: f64) -> Self {
        Self { n, k }
    }

    /// A non-absorbing dielectric, k = 0.
    pub const fn real(n: f64) -> Self {
        Self { n, k: 0.0 }
    }
}

/// Reflectances (power, not amplitude) for s (TE) and p (TM) polarisation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FresnelReflectance {
    /// s polarisation (electric field perpendicular to the plane of incidence).
    pub s: f64,
    /// p polarisation (electric field in the plane of incidence).
    pub p: f64,
}

impl FresnelReflectance {
    /// Unpolarised (natural) light: the mean of s and p.
    pub fn unpolarised(&self) -> f64 {
        0.5 * (self.s + self.p)
    }
}

/// Eq. (1): unpolarised Fresnel reflectance of a dielectric of real index `n` at the incidence angle
/// theta whose cosine is `cos_incidence`:
/// rho = 1/2 [((cos - w)/(cos + w))^2 + ((n^2 cos - w)/(n^2 cos + w))^2], w = sqrt(n^2 - sin^2 theta).
/// For n < 1 beyond the critical angle (total internal reflection) the result is 1.
pub fn fresnel_unpolarised(cos_incidence: f64, n: f64) -> f64 {
    let (s, p) = real_sp(cos_incidence, n);
    0.5 * (s + p)
}

/// The s (TE) term of Eq. (1): ((cos - w)/(cos + w))^2.
pub fn fresnel_s(cos_incidence: f64, n: f64) -> f64 {
    real_sp(cos_incidence, n).0
}

/// The p (TM) term of Eq. (1): ((n^2 cos - w)/(n^2 cos + w))^2; zero at Brewster's angle atan(n).
pub fn fresnel_p(cos_incidence: f64, n: f64) -> f64 {
    real_sp(cos_incidence, n).1
}

/// Exact Fresnel reflectances of a medium of complex index `index` = n + i k (Born & Wolf):
/// with eps = (n + i k)^2 and w = sqrt(eps - sin^2 theta) (principal root),
/// r_s = (cos - w)/(cos + w), r_p = (eps cos - w)/(eps cos + w), R = |r|^2.
/// For k = 0 this is Eq. (1).
pub fn fresnel_complex(cos_incidence: f64, index: ComplexIndex) -> FresnelReflectance {
    let eps_re = index.n * index.n - index.k * index.k;
    let eps_im = 2.0 * index.n * index.k;
    let (s, p) = complex_sp(cos_incidence, eps_re, eps_im);
    FresnelReflectance { s, p }
}

/// (R_s, R_p) of a real index (fast path of the tracer's hot loop).
#[inline]
pub(crate) fn real_sp(cos_incidence: f64, n: f64) -> (f64, f64) {
    let c = cos_incidence.clamp(0.0, 1.0);
    let n2 = n * n;
    let w2 = n2 - (1.0 - c * c);
    if w2 <= 0.0 {
        // total internal reflection (n < 1), or grazing incidence on n = 1
        return (1.0, 1.0);
    }
    let w = w2.sqrt();
    let r_s = amplitude_ratio(c - w, c + w);
    let r_p = amplitude_ratio(n2 * c - w, n2 * c + w);
    (r_s * r_s, r_p * r_p)
}

/// (R_s, R_p) for the permittivity eps = eps_re + i eps_im (eps_im >= 0).
#[inline]
pub(crate) fn complex_sp(cos_incidence: f64, eps_re: f64, eps_im: f64) -> (f64, f64) {
    let c = cos_incidence.clamp(0.0, 1.0);
    let (u, v) = complex_sqrt(eps_re - (1.0 - c * c), eps_im);
    let r_s = power_ratio(c - u, v, c + u, v);
    let (a_re, a_im) = (eps_re * c, eps_im * c);
    let r_p = power_ratio(a_re - u, a_im - v, a_re + u, a_im + v);
    (r_s, r_p)
}

/// num / den, with the grazing-incidence limit 0/0 taken as total reflection.
#[inline]
fn amplitude_ratio(numerator: f64, denominator: f64) -> f64 {
    if denominator == 0.0 {
        1.0
    } else {
        numerator / denominator
    }
}

/// |a + i b|^2 / |c + i d|^2, with 0/0 taken as 1.
#[inline]
fn power_ratio(a: f64, b: f64, c: f64, d: f64) -> f64 {
    let denominator = c * c + d * d;
    if denominator == 0.0 {
        1.0
    } else {
        (a * a + b * b) / denominator
    }
}

/// Principal square root of a + i b (real part >= 0), stable on both half-planes.
#[inline]
pub(crate) fn complex_sqrt(a: f64, b: f64) -> (f64, f64) {
    let modulus = a.hypot(b);
    if modulus == 0.0 {
        return (0.0, 0.0);
    }
    if a >= 0.0 {
        let u = (0.5 * (modulus + a)).sqrt();
        (u, 0.5 * b / u)
    } else {
        let v = (0.5 * (modulus - a)).sqrt().copysign(b);
        (0.5 * b / v, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn complex_sqrt_squares_back() {
        for (a, b) in [
            (2.0, 0.0),
            (-2.0, 0.0),
            (-3.0, 4.0),
            (3.0, 4.0),
            (-1e-3, 1e-9),
            (0.0, 2.0),
        ] {
            let (u, v) = complex_sqrt(a, b);
            assert!(u >= 0.0);
            assert!(
                (u * u - v * v - a).abs() < 1e-12 && (2.0 * u * v - b).abs() < 1e-12,
                "{a} {b}"
            );
        }
    }

    #[test]
    fn total_internal_reflection_and_grazing_limits() {
        // n = 1/1.5 (glass to air): critical angle asin(1/1.5) = 41.81 deg
        let n = 1.0 / 1.5;
        let beyond = 45f64.to_radians().cos();
        assert_eq!(fresnel_unpolarised(beyond, n), 1.0);
        assert!(fresnel_unpolarised(40f64.to_radians().cos(), n) < 1.0);
        assert!((fresnel_unpolarised(0.0, 1.5) - 1.0).abs() < 1e-15);
        let complex = fresnel_complex(0.0, ComplexIndex::new(1.5, 0.3));
        assert!((complex.unpolarised() - 1.0).abs() < 1e-15);
        // out-of-range cosines are clamped
        assert_eq!(fresnel_unpolarised(1.2, 1.5), fresnel_unpolarised(1.0, 1.5));
    }
}
