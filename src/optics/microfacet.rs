//! The single-bounce facet (microfacet) model the ray tracer is compared with: Beckmann slope
//! distribution, Smith masking and the Torrance-Sparrow / Cook-Torrance BRDF f = F D G2 / (4 cos_i cos_o).
//!
//! Roughness: `alpha` is the *total* rms slope, ISO Sdq = 2 sigma / tau for a Gaussian autocorrelation
//! sigma^2 exp(-r^2/tau^2) (the per-axis rms slope is alpha / sqrt 2). Directions are in the map frame,
//! z up (docs/conventions.md).

use super::material::{Material, Polarisation};
use super::special::not_positive;
use super::special::smith_difference;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which masking-shadowing term multiplies the facet BRDF.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shadowing {
    /// No masking or shadowing (G2 = 1): the plain facet model.
    None,
    /// Height-correlated Smith masking-shadowing G2 = 1 / (1 + Lambda_i + Lambda_o).
    #[default]
    HeightCorrelatedSmith,
}

/// Beckmann slope (normal) distribution D(m) = exp(-tan^2 theta_m / alpha^2) / (pi alpha^2 cos^4 theta_m),
/// normalised so that the integral of D cos theta_m over the hemisphere is 1. Zero for cos <= 0 and for
/// alpha <= 0 (a mirror's delta distribution has no finite value).
pub fn beckmann_distribution(cos_theta_m: f64, alpha: f64) -> f64 {
    if not_positive(cos_theta_m) || not_positive(alpha) {
        return 0.0;
    }
    let cos2 = (cos_theta_m * cos_theta_m).min(1.0);
    let tan2 = (1.0 - cos2) / cos2;
    (-tan2 / (alpha * alpha)).exp() / (PI * alpha * alpha * cos2 * cos2)
}

/// Smith Lambda of the Beckmann distribution for a direction at polar angle `theta` (rad; the sign is
/// ignored): Lambda = (erf(a) - 1)/2 + exp(-a^2) / (2 a sqrt(pi)), a = cot(theta) / alpha.
/// 0 at normal incidence, +infinity at and below the horizon.
pub fn smith_lambda(theta: f64, alpha: f64) -> f64 {
    smith_lambda_cos(theta.cos(), alpha)
}

/// Smith Lambda from the cosine of the polar angle (see [`smith_lambda`]).
pub fn smith_lambda_cos(cos_theta: f64, alpha: f64) -> f64 {
    if cos_theta.is_nan() || alpha.is_nan() {
        return f64::NAN;
    }
    if cos_theta <= 0.0 {
        return f64::INFINITY;
    }
    if alpha <= 0.0 {
        return 0.0;
    }
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    if sin_theta == 0.0 {
        return 0.0;
    }
    let a = cos_theta / (sin_theta * alpha);
    0.5 * smith_difference(a)
}

/// Smith masking G1 = 1 / (1 + Lambda(theta)): the fraction of the facets seen from `theta` that are not
/// hidden by others (first-hit masking on a Gaussian surface).
pub fn smith_g1(theta: f64, alpha: f64) -> f64 {
    1.0 / (1.0 + smith_lambda(theta, alpha))
}

/// Height-correlated Smith masking-shadowing G2 = 1 / (1 + Lambda(theta_i) + Lambda(theta_o)).
pub fn smith_g2_height_correlated(theta_i: f64, theta_o: f64, alpha: f64) -> f64 {
    1.0 / (1.0 + smith_lambda(theta_i, alpha) + smith_lambda(theta_o, alpha))
}

/// The facet BRDF (sr^-1) f = F(i.h) D(h) G2 / (4 cos_i cos_o), h = (i + o)/|i + o|, for unpolarised light.
/// `incoming` points towards the light, `outgoing` towards the viewer (need not be normalised). Zero when
/// either direction is at or below the horizon. `alpha` = Sdq (total rms slope); F from `material` (Eq. 1).
pub fn microfacet_brdf(
    incoming: DVec3,
    outgoing: DVec3,
    alpha: f64,
    material: &Material,
    shadowing: Shadowing,
) -> f64 {
    let (Some(light), Some(view)) = (incoming.try_normalize(), outgoing.try_normalize()) else {
        return 0.0;
    };
    let cos_i = light.z;
    let cos_o = view.z;
    if !(cos_i > 0.0 && cos_o > 0.0) {
        return 0.0;
    }
    let Some(half) = (light + view).try_normalize() else {
        return 0.0;
    };
    let fresnel = material.reflectance(light.dot(half), Polarisation::Unpolarised);
    let distribution = beckmann_distribution(half.z, alpha);
    let masking = match shadowing {
        Shadowing::None => 1.0,
        Shadowing::HeightCorrelatedSmith => {
            1.0 / (1.0 + smith_lambda_cos(cos_i, alpha) + smith_lambda_cos(cos_o, alpha))
        }
    };
    fresnel * distribution * masking / (4.0 * cos_i * cos_o)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::quadrature::GaussLegendre;

    #[test]
    fn beckmann_projected_area_is_one() {
        // integral of D cos over the hemisphere = 1 (substitution u = tan theta)
        let rule = GaussLegendre::new(96);
        for alpha in [0.1f64, 0.3, 1.0] {
            let upper = (8.0 * alpha).atan();
            let value = 2.0
                * PI
                * rule.integrate(0.0, upper, |theta: f64| {
                    beckmann_distribution(theta.cos(), alpha) * theta.cos() * theta.sin()
                });
            assert!((value - 1.0).abs() < 1e-9, "alpha {alpha}: {value}");
        }
    }

    #[test]
    fn lambda_limits() {
        assert_eq!(smith_lambda(0.0, 0.3), 0.0);
        assert_eq!(
            smith_lambda(std::f64::consts::FRAC_PI_2 + 0.1, 0.3),
            f64::INFINITY
        );
        assert_eq!(smith_g1(1.7, 0.3), 0.0);
        assert_eq!(smith_lambda(-0.5, 0.3), smith_lambda(0.5, 0.3));
        // grazing: Lambda ~ 1/(2 a sqrt(pi)) for small a
        let theta = 89.9f64.to_radians();
        let a = theta.cos() / (theta.sin() * 0.3);
        let approx = 1.0 / (2.0 * a * PI.sqrt()) - 0.5;
        assert!((smith_lambda(theta, 0.3) - approx).abs() / approx < 1e-2);
    }

    #[test]
    fn brdf_is_reciprocal_and_zero_below_horizon() -> Result<(), crate::optics::OpticsError> {
        let glass = Material::dielectric(1.5)?;
        let a = DVec3::new(0.5, 0.2, 0.8);
        let b = DVec3::new(-0.7, 0.1, 0.4);
        for shadowing in [Shadowing::None, Shadowing::HeightCorrelatedSmith] {
            let forward = microfacet_brdf(a, b, 0.3, &glass, shadowing);
            let backward = microfacet_brdf(b, a, 0.3, &glass, shadowing);
            assert!(forward > 0.0 && ((forward - backward) / forward).abs() < 1e-12);
        }
        assert_eq!(
            microfacet_brdf(a, DVec3::new(0.3, 0.0, -0.1), 0.3, &glass, Shadowing::None),
            0.0
        );
        assert_eq!(
            microfacet_brdf(DVec3::ZERO, b, 0.3, &glass, Shadowing::None),
            0.0
        );
        Ok(())
    }
}
