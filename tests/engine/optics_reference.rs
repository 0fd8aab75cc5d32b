//! The optics module against closed forms and the reference numbers of docs/physics.md (V1-V5), plus the
//! thresholds of its "Where methods fail" section.

use glam::DVec3;
use gonio::optics::*;
use std::f64::consts::{FRAC_PI_2, PI};

fn rad(degrees: f64) -> f64 {
    degrees.to_radians()
}

fn lamp(theta_deg: f64) -> DVec3 {
    DVec3::new(rad(theta_deg).sin(), 0.0, rad(theta_deg).cos())
}

fn view(t_deg: f64) -> DVec3 {
    DVec3::new(-rad(t_deg).sin(), 0.0, rad(t_deg).cos())
}

fn assert_close(actual: f64, expected: f64, tolerance: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= tolerance,
        "{what}: got {actual}, expected {expected} +- {tolerance}"
    );
}

fn assert_relative(actual: f64, expected: f64, tolerance: f64, what: &str) {
    assert!(
        ((actual - expected) / expected).abs() <= tolerance,
        "{what}: got {actual}, expected {expected} (relative tolerance {tolerance})"
    );
}

// ---------------------------------------------------------------- V1: Fresnel, Eq. (1)

#[test]
fn v1_fresnel_unpolarised_glass() {
    for (degrees, expected) in [
        (0.0, 0.0400),
        (20.0, 0.0403),
        (60.0, 0.0892),
        (75.0, 0.2531),
        (85.0, 0.6128),
    ] {
        assert_close(
            fresnel_unpolarised(rad(degrees).cos(), 1.5),
            expected,
            5e-5,
            &format!("R(n=1.5, {degrees} deg)"),
        );
    }
}

#[test]
fn fresnel_s_and_p_follow_the_sine_and_tangent_laws() {
    let n: f64 = 1.5;
    assert_close(
        fresnel_s(1.0, n),
        ((n - 1.0) / (n + 1.0)).powi(2),
        1e-15,
        "normal incidence, s",
    );
    assert_close(
        fresnel_p(1.0, n),
        ((n - 1.0) / (n + 1.0)).powi(2),
        1e-15,
        "normal incidence, p",
    );
    for degrees in [10.0, 35.0, 56.0, 70.0, 80.0, 89.0] {
        let incidence = rad(degrees);
        let refraction = (incidence.sin() / n).asin();
        let sine_law = ((incidence - refraction).sin() / (incidence + refraction).sin()).powi(2);
        let tangent_law = ((incidence - refraction).tan() / (incidence + refraction).tan()).powi(2);
        assert_close(
            fresnel_s(incidence.cos(), n),
            sine_law,
            1e-13,
            &format!("s at {degrees} deg"),
        );
        assert_close(
            fresnel_p(incidence.cos(), n),
            tangent_law,
            1e-13,
            &format!("p at {degrees} deg"),
        );
        let mean = 0.5 * (sine_law + tangent_law);
        assert_close(
            fresnel_unpolarised(incidence.cos(), n),
            mean,
            1e-13,
            "unpolarised = (s + p) / 2",
        );
    }
    for index in [1.5f64, 1.54, 1.567, 2.4] {
        let brewster = index.atan();
        assert!(
            fresnel_p(brewster.cos(), index) < 1e-25,
            "p vanishes at Brewster's angle for n = {index}"
        );
        assert!(fresnel_p((brewster + 0.01).cos(), index) > 1e-6);
    }
}

#[test]
fn complex_index_reduces_to_real_and_matches_metal_closed_forms() {
    for degrees in [0.0, 30.0, 60.0, 75.0, 85.0, 89.5] {
        let c = rad(degrees).cos();
        let complex = fresnel_complex(c, ComplexIndex::real(1.5));
        assert_close(complex.s, fresnel_s(c, 1.5), 1e-14, "k = 0, s");
        assert_close(complex.p, fresnel_p(c, 1.5), 1e-14, "k = 0, p");
        assert_close(
            complex.unpolarised(),
            fresnel_unpolarised(c, 1.5),
            1e-14,
            "k = 0, unpolarised",
        );
    }
    // aluminium-like metal at normal incidence: ((n-1)^2 + k^2) / ((n+1)^2 + k^2)
    let (n, k) = (1.2, 7.0);
    let expected = ((n - 1.0) * (n - 1.0) + k * k) / ((n + 1.0) * (n + 1.0) + k * k);
    let normal = fresnel_complex(1.0, ComplexIndex::new(n, k));
    assert_close(normal.s, expected, 1e-14, "metal, normal incidence, s");
    assert_close(normal.p, expected, 1e-14, "metal, normal incidence, p");
    assert_close(expected, 0.910847, 1e-6, "closed form value");
    // Abeles: at 45 deg R_p = R_s^2 for any complex index
    for index in [
        ComplexIndex::new(1.2, 7.0),
        ComplexIndex::new(1.5, 0.3),
        ComplexIndex::new(0.2, 3.0),
    ] {
        let at45 = fresnel_complex(rad(45.0).cos(), index);
        assert_close(
            at45.p,
            at45.s * at45.s,
            1e-13,
            &format!("Abeles relation for {index:?}"),
        );
    }
    // a metal's p reflectance dips (pseudo-Brewster) but never reaches zero, and tends to 1 at grazing
    let metal = Material::from_index(ComplexIndex::new(n, k)).expect("valid metal");
    let minimum = (0..900)
        .map(|i| metal.reflectance(rad(i as f64 * 0.1).cos(), Polarisation::P))
        .fold(1.0, f64::min);
    assert!(
        minimum > 0.3 && minimum < expected,
        "pseudo-Brewster minimum {minimum}"
    );
    assert_close(
        metal.reflectance(0.0, Polarisation::S),
        1.0,
        1e-12,
        "grazing",
    );
}

#[test]
fn gloss_units_of_mirror_and_glass() {
    let tappi = GlossStandard::TAPPI_T480;
    assert_close(
        tappi.gloss_units(1.0, rad(75.0)),
        384.4,
        0.05,
        "perfect mirror, TAPPI 75",
    );
    let glass = fresnel_unpolarised(rad(75.0).cos(), 1.5);
    assert_close(
        tappi.gloss_units(glass, rad(75.0)),
        97.3,
        0.05,
        "smooth n = 1.5, TAPPI 75",
    );
    let black_glass = fresnel_unpolarised(rad(75.0).cos(), 1.540);
    assert_close(
        tappi.gloss_units(black_glass, rad(75.0)),
        100.0,
        1e-10,
        "the standard itself",
    );
    let iso = GlossStandard::ISO_2813;
    for (degrees, expected) in [(20.0, 2037.6), (60.0, 999.4), (85.0, 161.5)] {
        assert_close(
            iso.gloss_units(1.0, rad(degrees)),
            expected,
            0.05,
            &format!("perfect mirror, ISO {degrees}"),
        );
    }
    assert_eq!(
        GlossStandard::for_angle_deg(75.0),
        Some(GlossStandard::TAPPI_T480)
    );
    assert_eq!(
        GlossStandard::for_angle_deg(60.0),
        Some(GlossStandard::ISO_2813)
    );
    assert_eq!(GlossStandard::for_angle_deg(45.0), None);
}

// ---------------------------------------------------------------- Eqs. (2) and (3)

#[test]
fn beckmann_davies_exponent_reaches_one_at_169_nm() {
    let theta = rad(75.0);
    let wavelength = 550e-9;
    let sigma = rayleigh_sigma(theta, wavelength, 1.0);
    assert_close(sigma, 169e-9, 0.5e-9, "sigma at exponent 1");
    assert_close(
        rayleigh_exponent(theta, 169e-9, wavelength),
        1.0,
        0.01,
        "exponent at 169 nm",
    );
    // Eq. (3) = Fresnel x exp(-exponent), decreasing with roughness
    assert_close(
        beckmann_davies_specular(theta, 0.0, wavelength, 1.5),
        fresnel_unpolarised(theta.cos(), 1.5),
        1e-15,
        "smooth",
    );
    let at_169 = beckmann_davies_specular(theta, sigma, wavelength, 1.5);
    assert_close(
        at_169,
        fresnel_unpolarised(theta.cos(), 1.5) / std::f64::consts::E,
        1e-12,
        "one e-fold at 169 nm",
    );
    assert!(beckmann_davies_specular(theta, 300e-9, wavelength, 1.5) < at_169);
}

#[test]
fn chinmayanadam_is_the_gaussian_height_form_of_eq3() {
    // p(h) ~ exp(-alpha h^2) has sigma^2 = 1/(2 alpha): Eq. (2) equals the exponential of Eq. (3)
    for (sigma, degrees) in [(50e-9, 75.0), (169e-9, 75.0), (100e-9, 20.0)] {
        let alpha = chinmayanadam_alpha_from_sq(sigma);
        let eq2 = chinmayanadam(rad(degrees), alpha, 550e-9);
        let eq3 = beckmann_davies_specular(rad(degrees), sigma, 550e-9, 1.5)
            / fresnel_unpolarised(rad(degrees).cos(), 1.5);
        assert_relative(eq2, eq3, 1e-12, "Eq. 2 vs Eq. 3");
    }
}

// ---------------------------------------------------------------- V3, V4: facet BRDF and Smith masking

#[test]
fn v3_facet_brdf_values() {
    let glass = Material::dielectric(1.5).expect("glass");
    let cases = [
        (0.1, 75.0, 30.062, Shadowing::None),
        (0.1, 80.0, 45.824, Shadowing::None),
        (0.1, 85.0, 64.595, Shadowing::None),
        (0.3, 75.0, 3.3403, Shadowing::None),
        (0.3, 60.0, 0.83267, Shadowing::None),
        (0.3, 75.0, 3.0988, Shadowing::HeightCorrelatedSmith),
        (0.3, 80.0, 5.1299, Shadowing::HeightCorrelatedSmith),
        (0.3, 85.0, 8.9281, Shadowing::HeightCorrelatedSmith),
    ];
    for (alpha, t, expected, shadowing) in cases {
        let value = microfacet_brdf(lamp(75.0), view(t), alpha, &glass, shadowing);
        assert_relative(
            value,
            expected,
            3e-5,
            &format!("f(75 -> {t}), alpha {alpha}, {shadowing:?}"),
        );
    }
    // the specular value is F D(0) / (4 cos^2): closed form
    let specular =
        fresnel_unpolarised(rad(75.0).cos(), 1.5) / (PI * 0.01 * 4.0 * rad(75.0).cos().powi(2));
    assert_relative(
        microfacet_brdf(lamp(75.0), view(75.0), 0.1, &glass, Shadowing::None),
        specular,
        1e-12,
        "closed form",
    );
}

#[test]
fn v4_smith_masking_values() {
    // docs/physics.md V4 is first-hit masking measured on Gaussian maps; the Smith closed form agrees to ~1e-3
    for (alpha, degrees, expected) in [
        (0.3, 75.0, 0.9625),
        (0.3, 80.0, 0.8799),
        (0.3, 85.0, 0.6462),
        (0.5, 75.0, 0.853),
        (0.5, 80.0, 0.715),
        (0.5, 85.0, 0.462),
    ] {
        assert_close(
            smith_g1(rad(degrees), alpha),
            expected,
            1.5e-3,
            &format!("G1({degrees} deg, alpha {alpha})"),
        );
    }
    // exact Smith value where a = cot(theta)/alpha = 1: Lambda = (erf(1) - 1)/2 + exp(-1)/(2 sqrt(pi)),
    // erf(1) = 0.8427007929497149 (tabulated)
    let lambda_at_one = (0.8427007929497149 - 1.0) / 2.0 + (-1.0f64).exp() / (2.0 * PI.sqrt());
    for alpha in [0.3f64, 0.5] {
        let theta = (1.0 / alpha).atan();
        assert_close(
            smith_lambda(theta, alpha),
            lambda_at_one,
            1e-14,
            "Lambda at a = 1",
        );
        assert_close(
            smith_g1(theta, alpha),
            1.0 / (1.0 + lambda_at_one),
            1e-14,
            "G1 at a = 1",
        );
    }
    // G2 height-correlated from Lambda, and G2 <= G1 G1 is not required but G2 <= min(G1)
    let g2 = smith_g2_height_correlated(rad(75.0), rad(80.0), 0.3);
    let expected = 1.0 / (1.0 + smith_lambda(rad(75.0), 0.3) + smith_lambda(rad(80.0), 0.3));
    assert_close(g2, expected, 1e-15, "G2 definition");
    assert!(
        g2 <= smith_g1(rad(80.0), 0.3) && g2 >= smith_g1(rad(75.0), 0.3) * smith_g1(rad(80.0), 0.3)
    );
    // Beckmann D closed form at normal: 1/(pi alpha^2)
    assert_relative(
        beckmann_distribution(1.0, 0.3),
        1.0 / (PI * 0.09),
        1e-14,
        "D(0)",
    );
}

// ---------------------------------------------------------------- V5: single-scattering albedo

#[test]
fn v5_single_scattering_albedo_table() {
    let angles = [0.0, 45.0, 60.0, 75.0, 85.0];
    let table = [
        (0.1, [1.0000, 1.0000, 0.9998, 0.9751, 0.9133]),
        (0.3, [0.9997, 0.9672, 0.9233, 0.9025, 0.9473]),
        (0.5, [0.9430, 0.8746, 0.8694, 0.9052, 0.9601]),
        (1.0, [0.4616, 0.6509, 0.7666, 0.8808, 0.9587]),
    ];
    for (alpha, row) in table {
        for (degrees, expected) in angles.iter().zip(row) {
            let value = single_scattering_albedo(rad(*degrees), alpha);
            assert_close(
                value,
                expected,
                2e-4,
                &format!("albedo alpha {alpha} at {degrees} deg"),
            );
        }
    }
}

// ---------------------------------------------------------------- facet indicatrix

#[test]
fn facet_indicatrix_over_the_hemisphere_is_the_albedo() {
    let mirror = Material::perfect_mirror();
    for (degrees, alpha) in [(75.0, 0.1), (85.0, 0.1), (45.0, 0.5), (0.0, 1.0)] {
        // a cone of half-angle 90 deg around the normal (t = 0) is the whole upper hemisphere
        let cone = facet_indicatrix(rad(degrees), alpha, &mirror, FRAC_PI_2, &[0.0]);
        let albedo = single_scattering_albedo(rad(degrees), alpha);
        assert_close(
            cone[0],
            albedo,
            5e-5,
            &format!("{degrees} deg, alpha {alpha}"),
        );
    }
}

#[test]
fn facet_indicatrix_with_a_small_aperture_is_brdf_times_solid_angle() {
    let glass = Material::dielectric(1.5).expect("glass");
    let aperture = rad(0.2);
    let solid_angle = 2.0 * PI * (1.0 - aperture.cos());
    let views = [60.0, 75.0, 80.0, 85.0, -30.0];
    let values = facet_indicatrix(rad(75.0), 0.3, &glass, aperture, &views);
    for (t, value) in views.iter().zip(values) {
        let expected = microfacet_brdf(
            lamp(75.0),
            view(*t),
            0.3,
            &glass,
            Shadowing::HeightCorrelatedSmith,
        ) * rad(*t).cos()
            * solid_angle;
        assert_relative(value, expected, 2e-3, &format!("I({t})"));
    }
}

#[test]
fn v2_small_slope_lobe_widths() {
    // in plane: the indicatrix of a tiny receptor scanned through the lobe, std of t = sqrt(2) alpha
    let mirror = Material::perfect_mirror();
    let alpha = 0.01;
    let views: Vec<f64> = (0..=160).map(|i| 71.0 + 0.05 * i as f64).collect();
    let values = facet_indicatrix(rad(75.0), alpha, &mirror, rad(0.02), &views);
    let total: f64 = values.iter().sum();
    let mean: f64 = views.iter().zip(&values).map(|(t, v)| t * v).sum::<f64>() / total;
    let variance: f64 = views
        .iter()
        .zip(&values)
        .map(|(t, v)| (t - mean).powi(2) * v)
        .sum::<f64>()
        / total;
    assert_close(variance.sqrt(), 0.810, 0.004, "in-plane std (deg)");
    assert_close(mean, 75.0, 0.05, "lobe centred on the specular direction");

    // out of plane: the BRDF across the plane of incidence at t = 75, std = sqrt(2) alpha cos(75)
    let offsets: Vec<f64> = (-100..=100).map(|i| 0.01 * i as f64).collect();
    let weights: Vec<f64> = offsets
        .iter()
        .map(|offset| {
            let (t, y) = (rad(75.0), rad(*offset));
            let direction = DVec3::new(-t.sin() * y.cos(), y.sin(), t.cos() * y.cos());
            microfacet_brdf(
                lamp(75.0),
                direction,
                alpha,
                &mirror,
                Shadowing::HeightCorrelatedSmith,
            ) * direction.z
        })
        .collect();
    let total: f64 = weights.iter().sum();
    let variance: f64 = offsets
        .iter()
        .zip(&weights)
        .map(|(y, w)| y * y * w)
        .sum::<f64>()
        / total;
    assert_close(variance.sqrt(), 0.210, 0.002, "out-of-plane std (deg)");
}

#[test]
fn facet_indicatrix_summed_over_t_matches_the_albedo_times_the_receptor_chord() {
    // alpha = 0.01 at 75 deg: the lobe is Gaussian, sqrt2 alpha in plane, sqrt2 alpha cos(75) = 0.21 deg across.
    // Summing I(t) dt over t counts each reflected ray with the chord 2 sqrt(a^2 - y^2) of the receptor disk
    // at its out-of-plane offset y.
    let mirror = Material::perfect_mirror();
    let (alpha, aperture_deg, step) = (0.01, 1.0, 0.1);
    let views: Vec<f64> = (0..=100).map(|i| 70.0 + step * i as f64).collect();
    let values = facet_indicatrix(rad(75.0), alpha, &mirror, rad(aperture_deg), &views);
    let integral: f64 = values.iter().sum::<f64>() * step;
    let width = (2.0f64.sqrt() * alpha * rad(75.0).cos()).to_degrees();
    let samples = 2000;
    let mean_chord: f64 = (0..samples)
        .map(|i| {
            let y = -aperture_deg + 2.0 * aperture_deg * (i as f64 + 0.5) / samples as f64;
            let density = (-0.5 * (y / width).powi(2)).exp() / (width * (2.0 * PI).sqrt());
            density
                * 2.0
                * (aperture_deg * aperture_deg - y * y).sqrt()
                * (2.0 * aperture_deg / samples as f64)
        })
        .sum();
    let expected = single_scattering_albedo(rad(75.0), alpha) * mean_chord;
    assert_relative(integral, expected, 3e-3, "sum of I(t) dt (deg)");
}

// ---------------------------------------------------------------- validity report

#[test]
fn validity_eq3_flips_at_exponent_one() {
    let wavelength = 550e-9;
    let theta = rad(75.0);
    let tau = 20e-6; // k tau >> 6
    let smooth = validity_report(165e-9, tau, 0.02, wavelength, theta);
    let rough = validity_report(173e-9, tau, 0.02, wavelength, theta);
    assert_eq!(
        smooth.beckmann_davies.level,
        ValidityLevel::Valid,
        "{}",
        smooth.beckmann_davies.reason
    );
    assert!(smooth.beckmann_davies.valid);
    assert_eq!(
        rough.beckmann_davies.level,
        ValidityLevel::Marginal,
        "{}",
        rough.beckmann_davies.reason
    );
    assert!(!rough.beckmann_davies.valid);
    let very_rough = validity_report(400e-9, tau, 0.02, wavelength, theta);
    assert_eq!(very_rough.beckmann_davies.level, ValidityLevel::Invalid);
    // a smooth surface is no case for geometric optics (sigma/lambda = 0.3, (k sigma cos)^2 = 0.24)
    assert_eq!(
        smooth.geometric_optics_tracer.level,
        ValidityLevel::Invalid,
        "{}",
        smooth.geometric_optics_tracer.reason
    );
    assert!(!smooth.tang_buckius_ok && !smooth.kirchhoff.all_ok);
    // k tau <= 6 makes even a smooth surface's Eq. (3) doubtful
    let short = validity_report(100e-9, 0.5e-6, 0.02, wavelength, theta);
    assert_eq!(
        short.beckmann_davies.level,
        ValidityLevel::Marginal,
        "{}",
        short.beckmann_davies.reason
    );
}

#[test]
fn validity_geometric_optics_flips_at_tang_buckius_and_kirchhoff_thresholds() {
    let wavelength = 550e-9;
    // normal incidence: (k sigma)^2 ~ 39 > 10, tau/lambda = 10 -> only sigma/lambda = 1 decides
    let above = validity_report(1.01 * wavelength, 10.0 * wavelength, 0.2, wavelength, 0.0);
    let below = validity_report(0.99 * wavelength, 10.0 * wavelength, 0.2, wavelength, 0.0);
    assert_eq!(
        above.geometric_optics_tracer.level,
        ValidityLevel::Valid,
        "{}",
        above.geometric_optics_tracer.reason
    );
    assert_eq!(
        below.geometric_optics_tracer.level,
        ValidityLevel::Marginal,
        "{}",
        below.geometric_optics_tracer.reason
    );
    assert!(below.kirchhoff.all_ok && !below.tang_buckius_ok);

    // (k sigma cos)^2 = 10 at 60 deg: sigma/lambda = sqrt(10) / (2 pi cos 60) = 1.0066
    let critical = 10f64.sqrt() / (2.0 * PI * 0.5);
    let pass = validity_report(
        1.005 * critical * wavelength,
        10.0 * wavelength,
        0.2,
        wavelength,
        rad(60.0),
    );
    let fail = validity_report(
        0.995 * critical * wavelength,
        10.0 * wavelength,
        0.2,
        wavelength,
        rad(60.0),
    );
    assert!(pass.kirchhoff.k_sigma_cos_squared_ok && !fail.kirchhoff.k_sigma_cos_squared_ok);
    assert_eq!(pass.geometric_optics_tracer.level, ValidityLevel::Valid);
    assert_eq!(fail.geometric_optics_tracer.level, ValidityLevel::Marginal);

    // k tau = 6 at tau = 0.955 lambda
    let tau_critical = 6.0 / (2.0 * PI) * wavelength;
    assert!(
        validity_report(0.1e-6, 1.01 * tau_critical, 0.1, wavelength, 0.0)
            .kirchhoff
            .k_tau_ok
    );
    assert!(
        !validity_report(0.1e-6, 0.99 * tau_critical, 0.1, wavelength, 0.0)
            .kirchhoff
            .k_tau_ok
    );
    // tau^2 = 2.76 sigma lambda
    let sigma = 2e-6;
    let tau_squared_critical = (2.76 * sigma * wavelength).sqrt();
    assert!(
        validity_report(sigma, 1.01 * tau_squared_critical, 0.1, wavelength, 0.0)
            .kirchhoff
            .tau_squared_ok
    );
    assert!(
        !validity_report(sigma, 0.99 * tau_squared_critical, 0.1, wavelength, 0.0)
            .kirchhoff
            .tau_squared_ok
    );

    // nothing holds: invalid
    let tiny = validity_report(20e-9, 200e-9, 0.2, wavelength, rad(75.0));
    assert_eq!(tiny.geometric_optics_tracer.level, ValidityLevel::Invalid);
    assert_eq!(tiny.facet_single_bounce.level, ValidityLevel::Invalid);
}

#[test]
fn validity_shadowing_and_multiple_scattering_flags() {
    let wavelength = 550e-9;
    let (sigma, tau) = (2e-6, 40e-6); // geometric optics holds everywhere below
                                      // shadowing at 75 deg from a per-axis slope of cot(75)/2 = 0.134, i.e. Sdq = 0.1895
    let threshold = 2f64.sqrt() * 0.5 / rad(75.0).tan();
    assert_close(threshold, 0.18947, 1e-4, "Sdq threshold at 75 deg");
    let below = validity_report(sigma, tau, 0.98 * threshold, wavelength, rad(75.0));
    let above = validity_report(sigma, tau, 1.02 * threshold, wavelength, rad(75.0));
    assert!(!below.shadowing.significant && above.shadowing.significant);
    assert_eq!(below.geometric_optics_tracer.level, ValidityLevel::Valid);
    assert_eq!(
        above.geometric_optics_tracer.level,
        ValidityLevel::Valid,
        "the tracer handles shadowing itself"
    );
    assert_eq!(above.facet_single_bounce.level, ValidityLevel::Marginal);
    // the facet model is valid for gentle slopes: alpha 0.1 at 75 deg loses 2.5 % to multiple scattering
    let gentle = validity_report(sigma, tau, 0.1, wavelength, rad(75.0));
    assert_eq!(
        gentle.facet_single_bounce.level,
        ValidityLevel::Valid,
        "{}",
        gentle.facet_single_bounce.reason
    );
    // ... but alpha 0.14 at 75 deg already sends 5.8 % into further bounces (before shadowing's threshold)
    let steeper = validity_report(sigma, tau, 0.14, wavelength, rad(75.0));
    assert!(!steeper.shadowing.significant && steeper.multiple_scattering.significant);
    assert_eq!(steeper.facet_single_bounce.level, ValidityLevel::Marginal);
    // at 85 deg even alpha = 0.05 shadows noticeably (per-axis 0.035 < 0.044 is the edge; 0.07 is past it)
    assert!(
        validity_report(sigma, tau, 0.07, wavelength, rad(85.0))
            .shadowing
            .significant
    );

    // multiple scattering: steep slopes (Sdq >= 0.5) even where one bounce misses < 5 %
    let just_below = validity_report(sigma, tau, 0.49, wavelength, rad(85.0));
    let at = validity_report(sigma, tau, 0.5, wavelength, rad(85.0));
    assert!(
        just_below.multiple_scattering.measure < 0.05,
        "{}",
        just_below.multiple_scattering.reason
    );
    assert!(!just_below.multiple_scattering.significant && at.multiple_scattering.significant);
    // or where a single bounce misses >= 5 % (alpha 0.5 at normal incidence: 1 - 0.943)
    let normal = validity_report(sigma, tau, 0.45, wavelength, 0.0);
    let expected_deficit = 1.0 - single_scattering_albedo(0.0, 0.45);
    assert_close(
        normal.multiple_scattering.measure,
        expected_deficit,
        1e-12,
        "deficit",
    );
    assert_eq!(
        normal.multiple_scattering.significant,
        expected_deficit >= 0.05
    );
    assert!(
        validity_report(sigma, tau, 0.1, wavelength, rad(85.0))
            .multiple_scattering
            .significant,
        "alpha 0.1 at 85 deg: 8.7 %"
    );
    assert!(
        !validity_report(sigma, tau, 0.1, wavelength, rad(60.0))
            .multiple_scattering
            .significant
    );
}

#[test]
fn validity_report_rejects_nonsense_and_serialises() {
    let report = validity_report(-1e-6, 10e-6, 0.2, 550e-9, rad(75.0));
    assert!(!report.input_problems.is_empty());
    assert_eq!(report.geometric_optics_tracer.level, ValidityLevel::Invalid);
    let grazing = validity_report(1e-6, 10e-6, 0.2, 550e-9, FRAC_PI_2);
    assert_eq!(grazing.facet_single_bounce.level, ValidityLevel::Invalid);
    let good = validity_report(1.2e-6, 15e-6, 0.16, 550e-9, rad(75.0));
    assert_close(good.gaussian_rms_slope, 0.16, 1e-12, "2 sigma / tau");
    let json = serde_json::to_string(&good).expect("serialise");
    assert!(json.contains("\"level\":\"marginal\"") || json.contains("\"level\":\"valid\""));
    assert!(!good.to_string().is_empty());
}
