//! Eq. (3) of Vernhes et al. (2008), the Davies (1954) / Beckmann (1963) coherent specular reflectance of
//! a slightly rough surface with Gaussian heights of rms sigma (= Sq):
//! I / I0 = rho(theta) exp(-(4 pi sigma cos theta / lambda)^2).
//!
//! The paper prints the exponent as exp((-4 pi sigma cos / lambda)^2), which would grow with roughness;
//! the physical form (docs/physics.md) has the minus sign outside the square. This is a wave-optics term (the
//! coherent, mirror-like part of the reflected field): a geometric-optics tracer cannot reproduce it, and
//! it assumes sigma << lambda (see [`crate::optics::validity_report`]).

use super::fresnel::fresnel_unpolarised;
use std::f64::consts::PI;

/// The Rayleigh (roughness) exponent g = (4 pi sigma cos theta / lambda)^2 of Eq. (3).
pub fn rayleigh_exponent(theta: f64, sigma_m: f64, wavelength_m: f64) -> f64 {
    let phase = 4.0 * PI * sigma_m * theta.cos() / wavelength_m;
    phase * phase
}

/// The rms height at which the Rayleigh exponent reaches `exponent` at incidence `theta` and wavelength
/// `wavelength_m`: sigma = lambda sqrt(g) / (4 pi cos theta). (g = 1 at 75 deg, 550 nm: 169 nm.)
pub fn rayleigh_sigma(theta: f64, wavelength_m: f64, exponent: f64) -> f64 {
    wavelength_m * exponent.sqrt() / (4.0 * PI * theta.cos())
}

/// Eq. (3): coherent specular reflectance rho(theta) exp(-(4 pi sigma cos theta / lambda)^2) of a dielectric
/// of index `n` with rms roughness `sigma_m` (metres) at incidence `theta` (radians), wavelength in metres.
pub fn beckmann_davies_specular(theta: f64, sigma_m: f64, wavelength_m: f64, n: f64) -> f64 {
    fresnel_unpolarised(theta.cos(), n) * (-rayleigh_exponent(theta, sigma_m, wavelength_m)).exp()
}
