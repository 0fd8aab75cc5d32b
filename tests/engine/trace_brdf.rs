//! The traced BRDF (study::brdf, trace::BrdfIncidence) against closed forms: energy (sum of f cos
//! theta_o dOmega is the trace's reflectance), Fresnel in the specular bin of a flat map, a / pi
//! for a Lambertian bulk alone, and reciprocity on a rough surface within its standard errors.

use gonio::optics::{self, Material};
use gonio::study::brdf::trace_brdf;
use gonio::surface::synthesis::{gaussian, GaussianSpec};
use gonio::surface::HeightMap;
use gonio::trace::{
    trace, BrdfIncidence, EdgeMode, Heightfield, HemisphereBins, Lamp, TraceConfig, TraceError,
};
use std::f64::consts::PI;

const BINS: HemisphereBins = HemisphereBins {
    polar_bins: 45,
    azimuth_bins: 45,
};

fn flat_field() -> Heightfield {
    let map = HeightMap::from_fn(64, 48, 1e-6, 1e-6, |_, _| 0.0).unwrap();
    Heightfield::new(&map, EdgeMode::Periodic).unwrap()
}

fn config(theta_deg: f64, phi_deg: f64, rays: usize) -> TraceConfig {
    let mut c = TraceConfig {
        lamp: Lamp {
            theta: theta_deg.to_radians(),
            phi: phi_deg.to_radians(),
            radius: 1e-6,
            ..Lamp::default()
        },
        rays,
        edges: EdgeMode::Periodic,
        ..TraceConfig::default()
    };
    c.receptor.hemisphere = Some(BINS);
    c
}

/// A periodic Gaussian map of rms slope about 0.3 (Sdq = 2 Sq / Lc).
fn rough_field(seed: u64) -> Heightfield {
    let lc = 2.0e-6;
    let map = gaussian(&GaussianSpec {
        nx: 256,
        ny: 256,
        dx: 0.25e-6,
        sq_m: 0.3 * lc / 2.0,
        lc_x_m: lc,
        lc_y_m: lc,
        seed,
    })
    .unwrap();
    Heightfield::new(&map, EdgeMode::Periodic).unwrap()
}

/// The polar angle (degrees) of band `band`'s direction: cos theta = 1 - (band + 1/2) / bands.
fn band_theta(band: usize) -> f64 {
    (1.0 - (band as f64 + 0.5) / BINS.polar_bins as f64)
        .acos()
        .to_degrees()
}

#[test]
fn the_brdf_holds_the_traces_reflectance() {
    let field = rough_field(3);
    for (theta, albedo) in [(20.0, 0.0), (60.0, 0.4), (75.0, 0.1)] {
        let mut c = config(theta, 30.0, 20_000);
        c.lamp.radius = 15e-6;
        c.diffuse_albedo = albedo;
        let result = trace(&field, &c).unwrap();
        let one = BrdfIncidence::from_trace(&result, 30.0).unwrap();
        assert!(
            (one.integrated_reflectance() - result.reflectance).abs() < 1e-12,
            "theta {theta}: {} vs {}",
            one.integrated_reflectance(),
            result.reflectance
        );
        assert!(result.reflectance > 0.02);
        let table = trace_brdf(&field, &[c], 3, &mut |_| true).unwrap();
        let brdf = &table.incidences[0];
        assert_eq!(brdf.traces, 3);
        assert!(
            (brdf.integrated_reflectance() - brdf.reflectance).abs() < 1e-12,
            "theta {theta}: {} vs {}",
            brdf.integrated_reflectance(),
            brdf.reflectance
        );
        // Independent traces: a rough surface has noise in its bins.
        assert!(brdf.samples.iter().any(|s| s.standard_error.unwrap() > 0.0));
    }
}

#[test]
fn a_flat_map_puts_fresnel_in_the_specular_bin() {
    let field = flat_field();
    for theta in [10.0, 40.0, 70.0] {
        let c = config(theta, 0.0, 4096);
        let table = trace_brdf(&field, &[c], 2, &mut |_| true).unwrap();
        let brdf = &table.incidences[0];
        let fresnel = optics::fresnel_unpolarised(f64::to_radians(theta).cos(), 1.5);
        // The specular direction: theta, on the far side of the lamp (phi + 180).
        let specular = brdf.sample_at(theta, 180.0).unwrap();
        let energy = specular.brdf_per_sr
            * specular.theta_o_deg.to_radians().cos()
            * specular.solid_angle_sr;
        assert!(
            (energy - fresnel).abs() < 1e-12,
            "theta {theta}: {energy} vs {fresnel}"
        );
        assert_eq!(specular.standard_error, Some(0.0));
        let elsewhere: f64 = brdf
            .samples
            .iter()
            .filter(|s| !std::ptr::eq(*s, specular))
            .map(|s| s.brdf_per_sr.abs())
            .sum();
        assert_eq!(elsewhere, 0.0, "theta {theta}");
    }
}

#[test]
fn a_lambertian_bulk_alone_gives_albedo_over_pi() {
    let field = flat_field();
    let albedo = 0.45;
    // n = 1: no surface reflection, all the light enters the paper and returns as the bulk term.
    let mut c = config(35.0, 0.0, 2048);
    c.material = Material::dielectric(1.0).unwrap();
    c.diffuse_albedo = albedo;
    let table = trace_brdf(&field, &[c.clone()], 2, &mut |_| true).unwrap();
    for s in &table.incidences[0].samples {
        assert!(
            (s.brdf_per_sr - albedo / PI).abs() < 1e-12,
            "{s:?} vs {}",
            albedo / PI
        );
    }
    // With Fresnel (n = 1.5), every bin but the specular one holds A (1 - R(theta_i)) / pi.
    c.material = Material::dielectric(1.5).unwrap();
    let table = trace_brdf(&field, &[c], 2, &mut |_| true).unwrap();
    let brdf = &table.incidences[0];
    let specular = brdf.sample_at(35.0, 180.0).unwrap();
    let bulk = albedo * (1.0 - optics::fresnel_unpolarised(35f64.to_radians().cos(), 1.5)) / PI;
    for s in brdf.samples.iter().filter(|s| !std::ptr::eq(*s, specular)) {
        assert!((s.brdf_per_sr - bulk).abs() < 1e-12, "{s:?} vs {bulk}");
    }
}

#[test]
fn the_brdf_is_reciprocal_within_its_standard_errors() {
    let field = rough_field(13);
    // Both angles at the centre of a band (bands 13 and 22 of 45): the lamp of one incidence is
    // where the other is read, in the forward plane (phi_o = phi_i + 180, a sector's centre
    // with 45 sectors).
    let (a, b) = (band_theta(13), band_theta(22));
    let configs: Vec<TraceConfig> = [a, b]
        .iter()
        .map(|&theta| {
            let mut c = config(theta, 0.0, 400_000);
            c.lamp.radius = 20e-6;
            c.seed = 5;
            c
        })
        .collect();
    let table = trace_brdf(&field, &configs, 8, &mut |_| true).unwrap();
    let forward = |incidence: &BrdfIncidence, theta_o: f64| {
        let s = incidence.sample_at(theta_o, 180.0).unwrap();
        assert!((s.theta_o_deg - theta_o).abs() < 1e-9);
        (s.brdf_per_sr, s.standard_error.unwrap())
    };
    let (f_ab, se_ab) = forward(&table.incidences[0], b);
    let (f_ba, se_ba) = forward(&table.incidences[1], a);
    assert!(f_ab > 0.05 && f_ba > 0.05, "{f_ab} {f_ba}");
    assert!(se_ab > 0.0 && se_ba > 0.0);
    // Four standard errors of the difference, plus 5 % for the bins' finite size (f is averaged
    // over the exit bin, not over the lamp's).
    let tolerance = 4.0 * (se_ab * se_ab + se_ba * se_ba).sqrt() + 0.05 * f_ab;
    assert!(
        (f_ab - f_ba).abs() < tolerance,
        "f({a:.2} -> {b:.2}) = {f_ab} ± {se_ab}, f({b:.2} -> {a:.2}) = {f_ba} ± {se_ba}"
    );
}

#[test]
fn bad_requests_are_refused() {
    let field = flat_field();
    let c = config(30.0, 0.0, 1000);
    assert!(matches!(
        trace_brdf(&field, std::slice::from_ref(&c), 1, &mut |_| true),
        Err(TraceError::InvalidParameter(_))
    ));
    assert!(matches!(
        trace_brdf(&field, &[], 4, &mut |_| true),
        Err(TraceError::InvalidParameter(_))
    ));
    let mut other = c.clone();
    other.receptor.hemisphere = Some(HemisphereBins {
        polar_bins: 10,
        azimuth_bins: 10,
    });
    assert!(trace_brdf(&field, &[c.clone(), other], 2, &mut |_| true).is_err());
    assert!(matches!(
        trace_brdf(&field, &[c], 2, &mut |_| false),
        Err(TraceError::Cancelled)
    ));
}
