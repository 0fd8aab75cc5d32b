//! Facet-model prediction of the tracer's indicatrix: the fraction of the incident energy whose exit
//! direction lies in a cone of half-angle `aperture` around the viewing direction V(t) (the angular
//! receptor of docs/conventions.md; the paper's "fraction of the light scattered into Theta +- Delta theta").
//!
//! I(t) = integral over the cone of f(L, o) cos_o d omega_o, with f the single-bounce facet BRDF
//! (Beckmann, height-correlated Smith, Fresnel of the material). The cone is integrated in polar
//! coordinates (beta, psi) around its axis with nested adaptive Gauss-Kronrod quadrature; breakpoints are
//! placed around the specular direction so that narrow lobes (small alpha, large aperture) are resolved.

use super::material::{Material, Polarisation};
use super::microfacet::{microfacet_brdf, Shadowing};
use super::quadrature::{integrate_adaptive, AdaptiveTolerance};
use super::special::not_positive;
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::{PI, SQRT_2};

const OUTER_TOLERANCE: AdaptiveTolerance = AdaptiveTolerance {
    absolute: 1e-15,
    relative: 1e-5,
    max_panels: 120,
};
const INNER_TOLERANCE: AdaptiveTolerance = AdaptiveTolerance {
    absolute: 1e-17,
    relative: 1e-7,
    max_panels: 120,
};

/// Predicted indicatrix I(t) of the single-bounce facet model (height-correlated Smith shadowing) for the
/// lamp at polar angle `theta_i` (rad, azimuth 0), total rms slope `alpha` (= the map's Sdq), the
/// `material`'s unpolarised Fresnel reflectance and an angular receptor of half-angle `aperture` (rad)
/// around V(t) = (-sin t, 0, cos t), for each t of `view_angles_deg` (degrees, t > 0 on the specular side).
/// Each value is a fraction of the incident energy (the tracer's escaped weight in the cone / rays sent).
pub fn facet_indicatrix(
    theta_i: f64,
    alpha: f64,
    material: &Material,
    aperture: f64,
    view_angles_deg: &[f64],
) -> Vec<f64> {
    facet_indicatrix_with_shadowing(
        theta_i,
        alpha,
        material,
        aperture,
        view_angles_deg,
        Shadowing::HeightCorrelatedSmith,
    )
}

/// [`facet_indicatrix`] with a choice of masking-shadowing term.
pub fn facet_indicatrix_with_shadowing(
    theta_i: f64,
    alpha: f64,
    material: &Material,
    aperture: f64,
    view_angles_deg: &[f64],
    shadowing: Shadowing,
) -> Vec<f64> {
    view_angles_deg
        .par_iter()
        .map(|&t| {
            let t = t.to_radians();
            let axis = DVec3::new(-t.sin(), 0.0, t.cos());
            energy_in_cone(theta_i, alpha, material, shadowing, axis, aperture)
        })
        .collect()
}

/// Fraction of the incident energy the single-bounce facet model sends into the cone of half-angle
/// `half_angle` (rad) around `axis` (any direction, need not be normalised), lamp at polar angle `theta_i`
/// and azimuth 0. With `axis` = z and `half_angle` = pi/2 this is the directional albedo.
pub fn energy_in_cone(
    theta_i: f64,
    alpha: f64,
    material: &Material,
    shadowing: Shadowing,
    axis: DVec3,
    half_angle: f64,
) -> f64 {
    if theta_i.is_nan() || alpha.is_nan() || half_angle.is_nan() {
        return f64::NAN;
    }
    let Some(axis) = axis.try_normalize() else {
        return 0.0;
    };
    let half_angle = half_angle.min(PI);
    if not_positive(half_angle) {
        return 0.0;
    }
    let light = DVec3::new(theta_i.sin(), 0.0, theta_i.cos());
    if not_positive(light.z) {
        return 0.0;
    }
    let specular = DVec3::new(-light.x, 0.0, light.z);
    let specular_offset = axis.dot(specular).clamp(-1.0, 1.0).acos();
    if not_positive(alpha) {
        // mirror: the whole reflected beam or nothing
        return if specular_offset <= half_angle {
            material.reflectance(light.z, Polarisation::Unpolarised)
        } else {
            0.0
        };
    }

    // frame around the axis: first_perpendicular in the plane of incidence when the axis is in it
    let first_perpendicular = DVec3::Y.cross(axis).try_normalize().unwrap_or(DVec3::X);
    let second_perpendicular = axis.cross(first_perpendicular);
    let symmetric = axis.y.abs() < 1e-12;
    let specular_azimuth = specular
        .dot(second_perpendicular)
        .atan2(specular.dot(first_perpendicular));
    let (psi_low, psi_high, symmetry_factor) = if symmetric {
        (0.0, PI, 2.0)
    } else {
        (specular_azimuth - PI, specular_azimuth + PI, 1.0)
    };

    // lobe widths of the reflected directions (docs/physics.md V2): in plane sqrt2 alpha, out of plane sqrt2 alpha cos
    let width_in = SQRT_2 * alpha;
    let width_out = (SQRT_2 * alpha * light.z).max(1e-9);
    let radial_breaks = breakpoints(0.0, half_angle, specular_offset, &[width_out, width_in]);

    let ring = |beta: f64| -> f64 {
        let sin_beta = beta.sin();
        let cos_beta = beta.cos();
        let arc_width = width_out / sin_beta.max(1e-300);
        let centre = if symmetric {
            specular_azimuth.abs()
        } else {
            specular_azimuth
        };
        let azimuth_breaks = if (beta - specular_offset).abs() < 8.0 * width_in {
            breakpoints(
                psi_low,
                psi_high,
                centre,
                &[arc_width, arc_width * width_in / width_out],
            )
        } else {
            vec![psi_low, psi_high]
        };
        let value = integrate_adaptive(
            |psi: f64| {
                let direction = cos_beta * axis
                    + sin_beta
                        * (psi.cos() * first_perpendicular + psi.sin() * second_perpendicular);
                if direction.z <= 0.0 {
                    return 0.0;
                }
                microfacet_brdf(light, direction, alpha, material, shadowing) * direction.z
            },
            &azimuth_breaks,
            INNER_TOLERANCE,
        );
        symmetry_factor * sin_beta * value
    };
    integrate_adaptive(ring, &radial_breaks, OUTER_TOLERANCE)
}

/// Sorted breakpoints on [low, high]: the ends, `centre`, and centre +- 2 and 6 times each width, when the
/// lobe is narrow compared with the interval (otherwise only the centre).
fn breakpoints(low: f64, high: f64, centre: f64, widths: &[f64]) -> Vec<f64> {
    let mut points = vec![low, high];
    let span = high - low;
    if centre > low && centre < high {
        points.push(centre);
    }
    for &width in widths {
        if not_positive(width) || 12.0 * width > span {
            continue;
        }
        for multiple in [-6.0, -2.0, 2.0, 6.0] {
            let point = centre + multiple * width;
            if point > low && point < high {
                points.push(point);
            }
        }
    }
    points.sort_by(f64::total_cmp);
    points.dedup();
    points
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::albedo::directional_albedo;

    #[test]
    fn whole_hemisphere_is_the_albedo_without_shadowing_too(
    ) -> Result<(), crate::optics::OpticsError> {
        let glass = Material::dielectric(1.5)?;
        for (degrees, alpha) in [(60.0f64, 0.2), (20.0, 0.05)] {
            let theta = degrees.to_radians();
            let cone = energy_in_cone(
                theta,
                alpha,
                &glass,
                Shadowing::HeightCorrelatedSmith,
                DVec3::Z,
                PI / 2.0,
            );
            let albedo = directional_albedo(theta, alpha, &glass, Shadowing::HeightCorrelatedSmith);
            assert!(
                (cone - albedo).abs() < 2e-5,
                "{degrees} {alpha}: {cone} vs {albedo}"
            );
        }
        Ok(())
    }

    #[test]
    fn mirror_surface_is_all_or_nothing() {
        let mirror = Material::perfect_mirror();
        let values = facet_indicatrix(
            75f64.to_radians(),
            0.0,
            &mirror,
            1f64.to_radians(),
            &[74.5, 76.5],
        );
        assert_eq!(values, vec![1.0, 0.0]);
    }

    #[test]
    fn off_plane_axis_matches_its_mirror_image() {
        let mirror = Material::perfect_mirror();
        let theta = 60f64.to_radians();
        let up = energy_in_cone(
            theta,
            0.2,
            &mirror,
            Shadowing::HeightCorrelatedSmith,
            DVec3::new(-0.8, 0.3, 0.5),
            0.05,
        );
        let down = energy_in_cone(
            theta,
            0.2,
            &mirror,
            Shadowing::HeightCorrelatedSmith,
            DVec3::new(-0.8, -0.3, 0.5),
            0.05,
        );
        assert!(up > 0.0 && ((up - down) / up).abs() < 1e-6, "{up} {down}");
    }
}
