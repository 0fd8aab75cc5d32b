//! Directional albedo of the single-bounce facet model: the fraction of the incident energy that leaves
//! after one reflection, E(theta_i) = integral over the upper hemisphere of f(i, o) cos_o d omega_o.
//!
//! The integral is taken in half-vector space with the Beckmann distribution as weight,
//! f cos_o d omega_o = F G2 (i.h) / (cos_i cos_h) [D cos_h d omega_h], and
//! D cos_h d omega_h = s exp(-s^2) / pi ds dphi with s = tan(theta_h) / alpha. The region where the
//! reflected direction o = 2 (i.h) h - i is above the horizon is known in closed form: all phi for
//! theta_h < 45 deg - theta_i / 2, cos(phi) > -cot(theta_i) cot(2 theta_h) up to 45 deg + theta_i / 2, nothing
//! beyond, so Gauss-Legendre rules only ever see smooth integrands (no peak, no step).

use super::material::{Material, Polarisation};
use super::microfacet::{smith_lambda_cos, Shadowing};
use super::quadrature::GaussLegendre;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// Beyond s = tan(theta_h)/alpha = 7 the Beckmann weight exp(-s^2) is below 1e-21.
const S_MAX: f64 = 7.0;
/// Gauss-Legendre points per radial segment and in azimuth.
const RADIAL_ORDER: usize = 48;
const AZIMUTH_ORDER: usize = 48;

/// Single-scattering albedo with R = 1, the Beckmann distribution of total rms slope `alpha` (= Sdq) and
/// height-correlated Smith masking-shadowing, at incidence `theta_i` (rad from the normal): the energy
/// leaving after one bounce (docs/physics.md, table V5). 1 for alpha = 0 (a mirror), 0 at grazing incidence.
pub fn single_scattering_albedo(theta_i: f64, alpha: f64) -> f64 {
    directional_albedo(
        theta_i,
        alpha,
        &Material::perfect_mirror(),
        Shadowing::HeightCorrelatedSmith,
    )
}

/// Directional albedo of the facet BRDF f = F D G2 / (4 cos_i cos_o) for any material and shadowing term
/// (unpolarised). With `Shadowing::None` and R = 1 it is the energy the plain facet model sends above the
/// horizon (not bounded by 1).
pub fn directional_albedo(
    theta_i: f64,
    alpha: f64,
    material: &Material,
    shadowing: Shadowing,
) -> f64 {
    if theta_i.is_nan() || alpha.is_nan() {
        return f64::NAN;
    }
    let theta_i = theta_i.abs();
    if theta_i >= FRAC_PI_2 {
        return 0.0;
    }
    if alpha <= 0.0 {
        return material.reflectance(theta_i.cos(), Polarisation::Unpolarised);
    }
    let integrand = AlbedoIntegrand::new(theta_i, alpha, material, shadowing);
    let radial = GaussLegendre::new(RADIAL_ORDER);
    let azimuth = GaussLegendre::new(AZIMUTH_ORDER);
    // theta_h limits of the full-azimuth and partial-azimuth regions, in s = tan(theta_h)/alpha
    let s_full = (FRAC_PI_4 - 0.5 * theta_i).tan() / alpha;
    let s_end = if theta_i > 0.0 {
        ((FRAC_PI_4 + 0.5 * theta_i).tan() / alpha).min(f64::MAX)
    } else {
        s_full
    };
    let ring = |s: f64| -> f64 {
        let phi_max = integrand.azimuth_limit(s);
        if phi_max <= 0.0 {
            return 0.0;
        }
        let weight = s * (-s * s).exp() / PI;
        2.0 * weight * azimuth.integrate(0.0, phi_max, |phi| integrand.value(s, phi))
    };
    let mut total = radial.integrate(0.0, s_full.min(S_MAX), ring);
    if s_full < S_MAX && s_end > s_full {
        if s_end <= S_MAX {
            // phi_max vanishes like sqrt(s_end - s): substitute s = s_end - (s_end - s_full) t^2
            let span = s_end - s_full;
            total += radial.integrate(0.0, 1.0, |t| 2.0 * span * t * ring(s_end - span * t * t));
        } else {
            total += radial.integrate(s_full, S_MAX, ring);
        }
    }
    total
}

/// The integrand F G2 (i.h) / (cos_i cos_h) on the (s, phi) half-vector grid.
struct AlbedoIntegrand<'a> {
    sin_i: f64,
    cos_i: f64,
    alpha: f64,
    lambda_i: f64,
    material: &'a Material,
    shadowing: Shadowing,
}

impl<'a> AlbedoIntegrand<'a> {
    fn new(theta_i: f64, alpha: f64, material: &'a Material, shadowing: Shadowing) -> Self {
        let cos_i = theta_i.cos();
        Self {
            sin_i: theta_i.sin(),
            cos_i,
            alpha,
            lambda_i: smith_lambda_cos(cos_i, alpha),
            material,
            shadowing,
        }
    }

    /// Largest azimuth of h (from the plane of incidence, lamp side) whose reflection stays above the
    /// horizon: o_z > 0 <=> cos(phi) > -cot(theta_i) cot(2 theta_h).
    fn azimuth_limit(&self, s: f64) -> f64 {
        let tan_h = self.alpha * s;
        let theta_h = tan_h.atan();
        let cos_2h = (2.0 * theta_h).cos();
        let sin_2h = (2.0 * theta_h).sin();
        if self.sin_i == 0.0 {
            return if cos_2h > 0.0 { PI } else { 0.0 };
        }
        let threshold = -self.cos_i * cos_2h / (self.sin_i * sin_2h);
        if threshold <= -1.0 {
            PI
        } else if threshold >= 1.0 {
            0.0
        } else {
            threshold.acos()
        }
    }

    fn value(&self, s: f64, phi: f64) -> f64 {
        let tan_h = self.alpha * s;
        let cos_h = 1.0 / (1.0 + tan_h * tan_h).sqrt();
        let sin_h = tan_h * cos_h;
        let i_dot_h = self.sin_i * sin_h * phi.cos() + self.cos_i * cos_h;
        if i_dot_h <= 0.0 {
            return 0.0;
        }
        let cos_o = 2.0 * i_dot_h * cos_h - self.cos_i;
        if cos_o <= 0.0 {
            return 0.0;
        }
        let masking = match self.shadowing {
            Shadowing::None => 1.0,
            Shadowing::HeightCorrelatedSmith => {
                1.0 / (1.0 + self.lambda_i + smith_lambda_cos(cos_o, self.alpha))
            }
        };
        let fresnel = self
            .material
            .reflectance(i_dot_h, Polarisation::Unpolarised);
        fresnel * masking * i_dot_h / (self.cos_i * cos_h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::microfacet::microfacet_brdf;
    use glam::DVec3;

    /// Brute-force reference: the albedo integral taken over outgoing directions with many points
    /// (independent of the half-vector mapping).
    fn brute_force(theta_i: f64, alpha: f64) -> f64 {
        let light = DVec3::new(theta_i.sin(), 0.0, theta_i.cos());
        let mirror = Material::perfect_mirror();
        let polar = GaussLegendre::new(400);
        let azimuth = GaussLegendre::new(200);
        2.0 * polar.integrate(0.0, FRAC_PI_2, |theta_o: f64| {
            theta_o.sin()
                * theta_o.cos()
                * azimuth.integrate(0.0, PI, |phi_o: f64| {
                    let view = DVec3::new(
                        theta_o.sin() * phi_o.cos(),
                        theta_o.sin() * phi_o.sin(),
                        theta_o.cos(),
                    );
                    microfacet_brdf(
                        light,
                        view,
                        alpha,
                        &mirror,
                        Shadowing::HeightCorrelatedSmith,
                    )
                })
        })
    }

    #[test]
    fn half_vector_quadrature_matches_brute_force_for_wide_lobes() {
        for (degrees, alpha) in [(45.0f64, 1.0), (75.0, 0.5), (0.0, 0.5)] {
            let fast = single_scattering_albedo(degrees.to_radians(), alpha);
            let slow = brute_force(degrees.to_radians(), alpha);
            assert!(
                (fast - slow).abs() < 2e-4,
                "{degrees} deg alpha {alpha}: {fast} vs {slow}"
            );
        }
    }

    #[test]
    fn mirror_limit_and_fresnel_weighting() -> Result<(), crate::optics::OpticsError> {
        assert_eq!(single_scattering_albedo(0.3, 0.0), 1.0);
        assert_eq!(single_scattering_albedo(FRAC_PI_2, 0.3), 0.0);
        // very smooth dielectric: albedo -> Fresnel reflectance at theta_i
        let glass = Material::dielectric(1.5)?;
        let theta = 60f64.to_radians();
        let value = directional_albedo(theta, 0.005, &glass, Shadowing::HeightCorrelatedSmith);
        let fresnel = glass.reflectance(theta.cos(), Polarisation::Unpolarised);
        assert!((value - fresnel).abs() < 1e-4, "{value} vs {fresnel}");
        Ok(())
    }
}
