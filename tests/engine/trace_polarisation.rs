//! Polarised light through several reflections: the tracer's s and p fields on V-grooves against
//! closed forms where the planes of incidence coincide, and against a Jones-matrix product written
//! here from first principles where they do not.

use crate::common::transposed;
use crate::trace_physics::v_grooves;
use glam::DVec3;
use gonio::optics::{ComplexIndex, Material, Polarisation};
use gonio::trace::{trace, EdgeMode, Heightfield, Lamp, Receptor, TraceConfig, TraceResult};
use rustfft::num_complex::Complex64;

/// Rs and Rp of a dielectric of index n at the incidence angle `deg`, from Eq. 1's two terms
/// (w = sqrt(n^2 - sin^2)), written here rather than taken from the crate.
fn rs_rp(deg: f64, n: f64) -> (f64, f64) {
    let c = deg.to_radians().cos();
    let w = (n * n - (1.0 - c * c)).sqrt();
    let rs = (c - w) / (c + w);
    let rp = (n * n * c - w) / (n * n * c + w);
    (rs * rs, rp * rp)
}

fn groove_trace(
    map: &gonio::surface::HeightMap,
    theta_deg: f64,
    phi_deg: f64,
    polarisation: Polarisation,
    material: Material,
) -> TraceResult {
    // Rp(45)^2 = 7e-5 is below the default threshold (1e-4): without roulette every path
    // carries its exact energy.
    groove_trace_with_roulette(map, theta_deg, phi_deg, polarisation, material, 0.0)
}

fn groove_trace_with_roulette(
    map: &gonio::surface::HeightMap,
    theta_deg: f64,
    phi_deg: f64,
    polarisation: Polarisation,
    material: Material,
    roulette_threshold: f64,
) -> TraceResult {
    let field = Heightfield::new(map, EdgeMode::Clip).unwrap();
    let config = TraceConfig {
        lamp: Lamp {
            theta: theta_deg.to_radians(),
            phi: phi_deg.to_radians(),
            radius: 10e-6,
            ..Lamp::default()
        },
        receptor: Receptor {
            view_min: (-10f64).to_radians(),
            view_max: 10f64.to_radians(),
            hemisphere: None,
            ..Receptor::default()
        },
        rays: 4000,
        material,
        polarisation,
        edges: EdgeMode::Clip,
        roulette_threshold,
        ..TraceConfig::default()
    };
    trace(&field, &config).unwrap()
}

/// Russian roulette stays unbiased for polarised light. With a threshold of 0.5, every ray on the
/// 45-deg grooves is played after its first reflection (its weight is Rs(45) = 0.09): it survives
/// with probability Rs / 0.5 and goes on with weight 0.5, and its field must be scaled with it,
/// or its second reflection would give it back its unboosted energy (a fifth of the closed form).
/// The survivors are a binomial sample of the rays: the reflectance is Rs(45)^2 within five of its
/// standard errors. Grooves along y with the field along y, and grooves along x with the field
/// along x: between the walls the ray runs across the grooves, so a field component across them
/// lies along the ray and the next reflection drops it; each component is boosted where it
/// counts in one of the two.
#[test]
fn russian_roulette_keeps_polarised_light_unbiased() {
    let n = 1.5;
    let material = Material::dielectric(n).unwrap();
    let along_y = v_grooves(45.0, 8);
    // s light along the grooves stays s at both walls (p light's Rp(45)^2 = 7e-5 would drown in
    // the rays near the ridges that leave after one bounce).
    let (rs, _) = rs_rp(45.0, n);
    let (polarisation, r) = (Polarisation::S, rs);
    let threshold = 0.5;
    for (map, phi) in [(transposed(&along_y), 90.0), (along_y, 0.0)] {
        let result = groove_trace_with_roulette(&map, 0.0, phi, polarisation, material, threshold);
        let survive = r / threshold;
        let rays = result.rays as f64;
        // The reflectance is (survivors / rays) x 0.5 x r; its relative error is the binomial
        // one, besides the rays near the ridges (under 0.5 %, at most 0.2 each).
        let relative_error = ((1.0 - survive) / (survive * rays)).sqrt();
        let expected = r * r;
        assert!(result.roulette_killed > 0, "the roulette was played");
        assert!(
            (result.reflectance - expected).abs() < 5.0 * relative_error * expected + 0.005 * 0.2,
            "phi {phi}: {} vs {expected} (relative error {relative_error})",
            result.reflectance
        );
    }
}

/// The same for a field that is p at both walls: on a metal, where Rp(45) is large, with the
/// roulette played after the first wall (threshold above Rp(45)). Between the walls the p field
/// stands vertical, so this is where the boost of its z component counts.
#[test]
fn russian_roulette_keeps_a_p_field_unbiased_on_a_metal() {
    let index = Complex64::new(1.2, 7.0);
    let material = Material::from_index(ComplexIndex::new(index.re, index.im)).unwrap();
    // Rp(45) from Fresnel's amplitude with the complex index, written here.
    let c = 45f64.to_radians().cos();
    let w = (index * index - (1.0 - c * c)).sqrt();
    let rp = ((index * index * c - w) / (index * index * c + w)).norm_sqr();
    let threshold = 0.95;
    assert!(rp < threshold && rp > 0.5, "Rp(45) = {rp}");
    let result = groove_trace_with_roulette(
        &v_grooves(45.0, 8),
        0.0,
        0.0,
        Polarisation::P,
        material,
        threshold,
    );
    let survive = rp / threshold;
    let relative_error = ((1.0 - survive) / (survive * result.rays as f64)).sqrt();
    let expected = rp * rp;
    assert!(result.roulette_killed > 0, "the roulette was played");
    // Besides the binomial error, the rays near the ridges (under 0.5 %, at most Rp each).
    assert!(
        (result.reflectance - expected).abs() < 5.0 * relative_error * expected + 0.005 * rp,
        "{} vs {expected} (relative error {relative_error})",
        result.reflectance
    );
}

/// The energy each ray that left after exactly `bounces` reflections carries: every such path on
/// these grooves meets the same walls at the same angles, so they all carry the closed form's
/// energy. Rays that strike within rounding of a ridge or valley line may do otherwise (the
/// unpolarised groove test sees under 0.5 % of them); more than that fails here.
fn energy_per_ray(result: &TraceResult, bounces: usize) -> f64 {
    let rays = result.bounce_histogram.get(bounces).copied().unwrap_or(0) as f64;
    assert!(
        rays > 0.995 * result.rays as f64,
        "{bounces} bounces: {:?}",
        result.bounce_histogram
    );
    result.bounce_fractions[bounces - 1] * result.rays as f64 / rays
}

/// Normal incidence on grooves along y, with the lamp's plane of incidence across them (phi = 0:
/// the xz plane, so s light is polarised along the grooves, y) and along them (phi = 90 deg: s
/// light is polarised across the grooves, x). Every reflection's plane of incidence is the xz
/// plane, so light polarised along y stays s and light along x stays p through every bounce: two
/// bounces at 45 deg give Rs(45)^2 or Rp(45)^2, three bounces at 60, 0, 60 deg give
/// Rs(60)^2 R(0) or Rp(60)^2 R(0). At normal incidence s and p follow the azimuth of the plane
/// of incidence, as they do in the limit theta -> 0.
#[test]
fn v_grooves_keep_s_and_p_where_the_planes_of_incidence_coincide() {
    let n = 1.5;
    let material = Material::dielectric(n).unwrap();
    let r0 = rs_rp(0.0, n).0;
    for (wall, bounces) in [(45.0, 2usize), (60.0, 3usize)] {
        let map = v_grooves(wall, 8);
        let (rs, rp) = rs_rp(wall, n);
        let (along, across) = if bounces == 2 {
            (rs * rs, rp * rp)
        } else {
            (rs * rs * r0, rp * rp * r0)
        };
        // The two closed forms differ by far more than the tolerance below (a factor 4-10).
        assert!(along > 3.0 * across);
        for (phi, polarisation, expected) in [
            (0.0, Polarisation::S, along),
            (0.0, Polarisation::P, across),
            (90.0, Polarisation::S, across),
            (90.0, Polarisation::P, along),
        ] {
            let result = groove_trace(&map, 0.0, phi, polarisation, material);
            let per_ray = energy_per_ray(&result, bounces);
            assert!(
                (per_ray - expected).abs() < 1e-9 * expected,
                "{wall} deg walls, phi {phi}, {polarisation:?}: {per_ray} vs {expected}"
            );
            // And the whole beam: the few rays near ridge or valley lines that did otherwise
            // (under 0.5 %) carry at most one or two bounces' reflectance (0.05 - 0.2) each.
            assert!(
                (result.reflectance - expected).abs() < 0.005 * 0.2 + 1e-3 * expected,
                "{wall} deg walls, phi {phi}, {polarisation:?}: {} vs {expected}",
                result.reflectance
            );
        }
    }
}

/// The continuity of s and p at normal incidence: with the lamp at 0.5 deg the two-bounce paths
/// meet the walls at 45 +- 0.5 deg, which changes their energy only to second order (under 1 %;
/// near the ridges some paths now leave after one bounce, so the whole reflectance is not
/// compared).
#[test]
fn s_and_p_at_normal_incidence_are_the_limit_of_oblique_incidence() {
    let map = v_grooves(45.0, 8);
    let material = Material::dielectric(1.5).unwrap();
    let two_bounce = |result: &TraceResult| {
        result.bounce_fractions[1] * result.rays as f64 / result.bounce_histogram[2] as f64
    };
    for phi in [0.0, 90.0, 30.0] {
        for polarisation in [Polarisation::S, Polarisation::P] {
            let normal = two_bounce(&groove_trace(&map, 0.0, phi, polarisation, material));
            let oblique = two_bounce(&groove_trace(&map, 0.5, phi, polarisation, material));
            assert!(
                (normal - oblique).abs() < 0.01 * normal,
                "phi {phi} {polarisation:?}: {normal} at 0 deg, {oblique} at 0.5 deg"
            );
        }
    }
}

/// A complex 3-vector (the electric field).
type Field3 = [Complex64; 3];

fn dot(e: &Field3, v: DVec3) -> Complex64 {
    e[0] * v.x + e[1] * v.y + e[2] * v.z
}

fn combine(a: Complex64, u: DVec3, b: Complex64, w: DVec3) -> Field3 {
    [a * u.x + b * w.x, a * u.y + b * w.y, a * u.z + b * w.z]
}

/// Amplitude coefficients from air onto N = n + ik at incidence cosine c (Born & Wolf):
/// r_s = (c - N cos t) / (c + N cos t), r_p = (N^2 c - N cos t) / (N^2 c + N cos t), with
/// N cos t = sqrt(N^2 - sin^2). With this sign of r_p, the p axes are s x d before and s x d'
/// after: at normal incidence (r_p = -r_s, d' = -d) the reflection is then r_s times the field
/// whatever its direction, and a perfect conductor (r_s = -1, r_p = 1) gives E' = -E + 2 (E.n) n
/// (the tangential field reverses), as it must.
fn amplitudes(c: f64, index: Complex64) -> (Complex64, Complex64) {
    let n_cos_t = (index * index - (1.0 - c * c)).sqrt();
    let c = Complex64::new(c, 0.0);
    (
        (c - n_cos_t) / (c + n_cos_t),
        (index * index * c - n_cos_t) / (index * index * c + n_cos_t),
    )
}

/// One reflection of the field `e` of a ray along `d` at a facet of unit normal `n`: the Jones
/// matrix r_s s s^T + r_p p' p^T in the bounce's own s, p axes. Returns the new field and direction.
fn jones_reflection(e: &Field3, d: DVec3, n: DVec3, index: Complex64) -> (Field3, DVec3) {
    let d_out = d - 2.0 * d.dot(n) * n;
    let s = d.cross(n).normalize();
    let (p_in, p_out) = (s.cross(d), s.cross(d_out));
    let (r_s, r_p) = amplitudes(-d.dot(n), index);
    (
        combine(r_s * dot(e, s), s, r_p * dot(e, p_in), p_out),
        d_out,
    )
}

fn intensity(e: &Field3) -> f64 {
    e.iter().map(|c| c.norm_sqr()).sum()
}

/// A lamp in the yz plane (phi = 90 deg, along the grooves) at 40 deg over 90-degree V-grooves:
/// seen along y every path is the normal-incidence one (one wall, then the other, then out), but
/// each reflection's plane of incidence now holds the ray's y component and the two planes
/// differ, so s light arrives at the second wall partly as p and the reverse. The tracer's
/// reflectance for s and p light equals the intensity of the Jones-matrix product, for a
/// dielectric and for an absorbing index (where the phases of r_s and r_p matter too), and differs
/// from the product of the single-bounce reflectances that would ignore the mixing.
#[test]
fn v_grooves_mix_s_and_p_where_the_planes_of_incidence_differ() {
    let map = v_grooves(45.0, 8);
    let theta = 40f64.to_radians();
    let d = -DVec3::new(0.0, theta.sin(), theta.cos());
    let h = std::f64::consts::FRAC_1_SQRT_2;
    // The wall rising with x (its normal leans towards -x) and the one falling with x.
    let (rising, falling) = (DVec3::new(-h, 0.0, h), DVec3::new(h, 0.0, h));
    // The lamp's s axis (across its plane of incidence, the yz plane) and p axis (s x d).
    let s_lamp = DVec3::new(-1.0, 0.0, 0.0);
    let p_lamp = s_lamp.cross(d);
    for (n, k) in [(1.5, 0.0), (1.2, 7.0)] {
        let index = Complex64::new(n, k);
        let material = Material::from_index(ComplexIndex::new(n, k)).unwrap();
        for (polarisation, axis) in [(Polarisation::S, s_lamp), (Polarisation::P, p_lamp)] {
            let e0 = combine(
                Complex64::new(1.0, 0.0),
                axis,
                Complex64::new(0.0, 0.0),
                axis,
            );
            // Half the rays meet the rising wall first, half the falling one: by the mirror
            // symmetry x -> -x both orders carry the same energy.
            let mut expected = Vec::new();
            for (first, second) in [(rising, falling), (falling, rising)] {
                let (e1, d1) = jones_reflection(&e0, d, first, index);
                let (e2, d2) = jones_reflection(&e1, d1, second, index);
                // Out along the specular direction (0, -sin, cos): xz reversed, y kept.
                assert!((d2 - DVec3::new(0.0, -theta.sin(), theta.cos())).length() < 1e-12);
                expected.push(intensity(&e2));
            }
            assert!((expected[0] - expected[1]).abs() < 1e-12 * expected[0]);
            let expected = expected[0];
            // Without mixing each bounce would keep the lamp's s or p: the product of single-bounce
            // reflectances at the same angle, which the test must be able to tell apart.
            let cos_i = theta.cos() * h;
            let (a_s, a_p) = amplitudes(cos_i, index);
            let unmixed = if polarisation == Polarisation::S {
                a_s.norm_sqr().powi(2)
            } else {
                a_p.norm_sqr().powi(2)
            };
            let result = groove_trace(&map, 40.0, 90.0, polarisation, material);
            assert!(
                (expected - unmixed).abs() > 0.02 * expected,
                "n {n} k {k} {polarisation:?}: the mixing must show ({expected} vs {unmixed})"
            );
            // Every two-bounce ray carries exactly the Jones energy (the field is followed
            // exactly, nothing is random).
            let per_ray = energy_per_ray(&result, 2);
            assert!(
                (per_ray - expected).abs() < 1e-9 * expected,
                "n {n} k {k} {polarisation:?}: {per_ray} vs Jones {expected} (unmixed {unmixed})"
            );
        }
    }
}
