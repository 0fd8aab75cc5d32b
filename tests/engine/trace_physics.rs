//! The tracer against closed forms and docs/physics.md (V1, V2, V4, V5, V6), energy conservation,
//! reciprocity, convergence and determinism.

use gonio::optics::{self, ComplexIndex, Material, Polarisation};
use gonio::surface::synthesis::{gaussian, GaussianSpec};
use gonio::surface::HeightMap;
use gonio::trace::{
    measure_masking, trace, trace_progressive, EdgeMode, Heightfield, Lamp, LampSampling, Receptor,
    TraceConfig, TraceError, GROUP_RAYS,
};
use std::sync::atomic::AtomicBool;

fn flat_map() -> HeightMap {
    HeightMap::from_fn(64, 48, 1e-6, 1e-6, |_, _| 0.0).unwrap()
}

fn config(theta_deg: f64, rays: usize, edges: EdgeMode) -> TraceConfig {
    TraceConfig {
        lamp: Lamp {
            theta: theta_deg.to_radians(),
            radius: 10e-6,
            ..Lamp::default()
        },
        rays,
        edges,
        ..TraceConfig::default()
    }
}

fn rough_map(sq: f64, lc: f64, n: usize, seed: u64) -> HeightMap {
    gaussian(&GaussianSpec {
        nx: n,
        ny: n,
        dx: 0.25e-6,
        sq_m: sq,
        lc_x_m: lc,
        lc_y_m: lc,
        seed,
    })
    .unwrap()
}

#[test]
fn flat_map_reflects_exactly_fresnel() {
    let map = flat_map();
    let field = Heightfield::new(&map, EdgeMode::Periodic).unwrap();
    for theta in [0.0, 20.0, 45.0, 60.0, 75.0, 85.0, 89.9] {
        let cos = f64::cos(f64::to_radians(theta));
        for (polarisation, expected) in [
            (
                Polarisation::Unpolarised,
                optics::fresnel_unpolarised(cos, 1.5),
            ),
            (Polarisation::S, optics::fresnel_s(cos, 1.5)),
            (Polarisation::P, optics::fresnel_p(cos, 1.5)),
        ] {
            let mut c = config(theta, 500, EdgeMode::Periodic);
            // Small enough that the disk stays above the map plane at 89.9 deg (r < d cos theta).
            c.lamp.radius = 1e-6;
            c.polarisation = polarisation;
            let r = trace(&field, &c).unwrap();
            let rel = (r.reflectance - expected).abs() / expected;
            assert!(
                rel < 1e-6,
                "{theta} deg {polarisation:?}: {} vs {expected}",
                r.reflectance
            );
            let rel_gloss = (r.gloss - expected).abs() / expected;
            assert!(rel_gloss < 1e-6, "gloss at {theta} deg");
            assert_eq!(r.bounce_histogram.get(1), Some(&500));
            assert!(r.lobe.in_plane_std_deg < 1e-6);
            assert!((r.lobe.in_plane_mean_deg - theta).abs() < 1e-6);
        }
        // An absorbing medium against the Born & Wolf closed form.
        let index = ComplexIndex::new(1.2, 7.0);
        let mut c = config(theta, 200, EdgeMode::Periodic);
        c.lamp.radius = 1e-6;
        c.material = Material::from_index(index).unwrap();
        let expected = optics::fresnel_complex(cos, index).unpolarised();
        let r = trace(&field, &c).unwrap();
        assert!(
            (r.reflectance - expected).abs() / expected < 1e-6,
            "complex at {theta} deg"
        );
        for polarisation in [Polarisation::S, Polarisation::P] {
            c.polarisation = polarisation;
            let sp = optics::fresnel_complex(cos, index);
            let expected = if polarisation == Polarisation::S {
                sp.s
            } else {
                sp.p
            };
            let r = trace(&field, &c).unwrap();
            assert!(
                (r.reflectance - expected).abs() / expected < 1e-6,
                "complex {polarisation:?} at {theta} deg"
            );
        }
    }
}

/// A tilted mirror sends the whole collimated lamp one way: the lobe's mean is the direction the
/// law of reflection gives about the tilted normal, and both spreads are zero. (On a flat map the
/// lobe sits on the specular angle, where a wrong sign or a lost term in the mean's offset from it
/// cannot show.)
#[test]
fn a_tilted_mirror_turns_the_lobe_to_its_reflected_direction() {
    let theta = 45f64.to_radians();
    // The lamp at phi = 0 lies towards +x; V(t) = (-sin t, 0, cos t).
    let incoming = -glam::DVec3::new(theta.sin(), 0.0, theta.cos());
    for (slope_x, slope_y) in [(0.05, 0.0), (-0.03, 0.0), (0.0, 0.04), (-0.03, 0.02)] {
        let map =
            HeightMap::from_fn(128, 128, 1e-6, 1e-6, |x, y| slope_x * x + slope_y * y).unwrap();
        let field = Heightfield::new(&map, EdgeMode::Clip).unwrap();
        let mut c = config(45.0, 2_000, EdgeMode::Clip);
        c.material = Material::perfect_mirror();
        let r = trace(&field, &c).unwrap();
        assert!((r.reflectance - 1.0).abs() < 1e-12, "{}", r.reflectance);
        let normal = glam::DVec3::new(-slope_x, -slope_y, 1.0).normalize();
        let e = incoming - 2.0 * incoming.dot(normal) * normal;
        let t_e = (-e.x).atan2(e.z).to_degrees();
        assert!(
            (r.lobe.in_plane_mean_deg - t_e).abs() < 1e-9,
            "slopes ({slope_x}, {slope_y}): mean {} against {t_e}",
            r.lobe.in_plane_mean_deg
        );
        assert!(
            r.lobe.in_plane_std_deg < 1e-5 && r.lobe.out_of_plane_std_deg < 1e-5,
            "slopes ({slope_x}, {slope_y}): spreads {:?} (the exit leaves the plane by {} deg)",
            r.lobe,
            e.y.asin().to_degrees()
        );
    }
}

#[test]
fn clip_edges_lose_a_spot_larger_than_the_map() {
    // A 63 um wide map under a lamp of radius 20 um at 75 deg: the spot (77 um long) overflows.
    let field = Heightfield::new(&flat_map(), EdgeMode::Clip).unwrap();
    let mut c = config(75.0, 20_000, EdgeMode::Clip);
    c.lamp.radius = 20e-6;
    c.material = Material::perfect_mirror();
    let r = trace(&field, &c).unwrap();
    assert!(r.lost_side > 0.05 && r.missed_fraction > 0.05, "{r:?}");
    assert!((r.reflectance + r.lost_side - 1.0).abs() < 1e-12);
    // The lost fraction is the part of the ellipse outside the map: check against a direct count.
    let (a, b) = c.lamp.spot_semi_axes();
    let mut inside = 0usize;
    let n = 400;
    let mut total = 0usize;
    for i in 0..n {
        for j in 0..n {
            let x = (i as f64 + 0.5) / n as f64 * 2.0 - 1.0;
            let y = (j as f64 + 0.5) / n as f64 * 2.0 - 1.0;
            if x * x + y * y <= 1.0 {
                total += 1;
                if (x * b).abs() <= 31.5e-6 && (y * a).abs() <= 23.5e-6 {
                    inside += 1;
                }
            }
        }
    }
    let expected_lost = 1.0 - inside as f64 / total as f64;
    assert!(
        (r.lost_side - expected_lost).abs() < 0.01,
        "{} vs {expected_lost}",
        r.lost_side
    );
}

#[test]
fn perfect_mirror_conserves_energy_on_rough_maps() {
    for (sq, edges) in [
        (0.1e-6, EdgeMode::Clip),
        (0.4e-6, EdgeMode::Clip),
        (0.4e-6, EdgeMode::Periodic),
    ] {
        let mut map = rough_map(sq, 1.0e-6, 96, 3);
        // Holes: a masked block and scattered points.
        for j in 40..46 {
            for i in 30..38 {
                map.heights_mut()[j * 96 + i] = f64::NAN;
            }
        }
        map.heights_mut()[5 * 96 + 70] = f64::NAN;
        let field = Heightfield::new(&map, edges).unwrap();
        for theta in [0.0, 45.0, 75.0, 85.0] {
            let mut c = config(theta, 20_000, edges);
            c.material = Material::perfect_mirror();
            c.lamp.radius = 8e-6;
            c.max_bounces = 20;
            let r = trace(&field, &c).unwrap();
            let total = r.reflectance + r.lost_side + r.trapped + r.through_holes;
            assert!(
                (total - 1.0).abs() < 1e-6,
                "sq {sq} {edges:?} {theta}: {total}"
            );
            assert!(r.absorbed.abs() < 1e-12);
            if theta < 80.0 {
                assert!(r.through_holes > 0.0, "the holes must swallow some rays");
            }
        }
    }
}

#[test]
fn fresnel_energy_accounting_closes() {
    let map = rough_map(0.3e-6, 1.0e-6, 96, 5);
    let field = Heightfield::new(&map, EdgeMode::Periodic).unwrap();
    let mut c = config(60.0, 20_000, EdgeMode::Periodic);
    c.roulette_threshold = 0.0;
    c.diffuse_albedo = 0.3;
    let r = trace(&field, &c).unwrap();
    assert!(
        (r.energy_total() - 1.0).abs() < 1e-9,
        "{}",
        r.energy_total()
    );
    assert!(r.diffuse > 0.0 && r.absorbed > 0.0);
    // Bookkeeping, not physics: the albedo is defined as this ratio, so this only guards the
    // split against a refactor. The physical checks are in
    // `the_lambertian_term_is_the_albedo_of_the_light_entering_the_paper` below.
    assert!((r.diffuse / (r.diffuse + r.absorbed) - 0.3).abs() < 1e-9);
}

/// The diffuse bulk term, physically: on a flat dielectric the light entering the paper is
/// 1 - R(theta), so the Lambertian term carries A (1 - R(theta)); and a Lambertian emitter sends
/// into the cone of half-angle a around V(t) the share (1 / pi) of the cone's integral of cos(polar)
/// d omega, integrated here numerically over the cone (not the closed form cos t sin^2 a the
/// engine uses), at every viewing angle whose cone stays above the horizon. The traced indicatrix
/// minus its specular part is that share times A (1 - R).
#[test]
fn the_lambertian_term_is_the_albedo_of_the_light_entering_the_paper() {
    let field = Heightfield::new(&flat_map(), EdgeMode::Periodic).unwrap();
    let albedo = 0.37;
    for theta in [0.0, 40.0, 75.0] {
        let mut c = config(theta, 500, EdgeMode::Periodic);
        c.lamp.radius = 1e-6;
        c.diffuse_albedo = albedo;
        c.receptor.aperture = f64::to_radians(5.0);
        let r = trace(&field, &c).unwrap();
        let fresnel = optics::fresnel_unpolarised(f64::to_radians(theta).cos(), 1.5);
        let diffuse = albedo * (1.0 - fresnel);
        assert!(
            (r.diffuse - diffuse).abs() < 1e-12,
            "theta {theta}: {}",
            r.diffuse
        );
        assert!(
            (r.reflectance - (fresnel + diffuse)).abs() < 1e-12,
            "theta {theta}: {}",
            r.reflectance
        );
        let a = c.receptor.aperture;
        for (&t_deg, &value) in r.view_angles_deg.iter().zip(&r.indicatrix) {
            let t = t_deg.to_radians();
            if t.abs() + a > std::f64::consts::FRAC_PI_2 {
                continue;
            }
            // The cone in polar coordinates (beta, psi) about its axis V(t) in the xz plane:
            // the direction's z is cos t cos beta + sin t sin beta cos psi.
            let (nb, np) = (100, 64);
            let mut integral = 0.0;
            for ib in 0..nb {
                let beta = (ib as f64 + 0.5) / nb as f64 * a;
                for ip in 0..np {
                    let psi = (ip as f64 + 0.5) / np as f64 * 2.0 * std::f64::consts::PI;
                    let z = t.cos() * beta.cos() + t.sin() * beta.sin() * psi.cos();
                    integral += z * beta.sin();
                }
            }
            integral *= (a / nb as f64) * (2.0 * std::f64::consts::PI / np as f64);
            let lambert = diffuse * integral / std::f64::consts::PI;
            // The specular ray lies in every cone within the aperture of it (skip the borders,
            // where rounding decides).
            let offset = (t_deg - theta).abs() - a.to_degrees();
            if offset.abs() < 1e-6 {
                continue;
            }
            let specular = if offset < 0.0 { fresnel } else { 0.0 };
            // Midpoint rule on 100 cells in beta: error ~ (a / 100)^2 relative.
            assert!(
                (value - specular - lambert).abs() < 1e-5 * lambert + 1e-12,
                "theta {theta} t {t_deg}: {value} vs {specular} + {lambert}"
            );
        }
    }
}

#[test]
fn a_watertight_surface_never_leaks() {
    // No masked point: a ray that got below the lowest point would have passed through a facet.
    let map = rough_map(0.5e-6, 0.8e-6, 128, 11);
    for edges in [EdgeMode::Clip, EdgeMode::Periodic] {
        let field = Heightfield::new(&map, edges).unwrap();
        for (theta, phi) in [
            (0.0, 0.0),
            (33.0, 17.0),
            (60.0, 90.0),
            (75.0, 211.0),
            (88.0, 45.0),
            (45.0, 45.0),
        ] {
            let mut c = config(theta, 20_000, edges);
            c.lamp.phi = f64::to_radians(phi);
            c.material = Material::perfect_mirror();
            c.lamp.radius = 6e-6;
            c.lamp.sampling = LampSampling::Random;
            let r = trace(&field, &c).unwrap();
            assert_eq!(
                r.through_holes, 0.0,
                "{edges:?} theta {theta} phi {phi}: rays leaked"
            );
        }
    }
}

/// V-grooves along y: walls at `wall_deg` from the horizontal, period of `2 m` cells.
pub(crate) fn v_grooves(wall_deg: f64, cells_per_wall: usize) -> HeightMap {
    let dx = 1e-6;
    let nx = 2 * cells_per_wall * 16 + 1;
    let depth = cells_per_wall as f64 * dx * f64::tan(f64::to_radians(wall_deg));
    let mut heights = Vec::new();
    for _ in 0..64 {
        for i in 0..nx {
            let k = i % (2 * cells_per_wall);
            let d = if k <= cells_per_wall {
                k
            } else {
                2 * cells_per_wall - k
            };
            heights.push(-depth + depth * d as f64 / cells_per_wall as f64);
        }
    }
    HeightMap::new(nx, 64, dx, dx, heights).unwrap()
}

#[test]
fn v_grooves_follow_their_closed_form_paths() {
    let n = 1.5;
    let r = |deg: f64| optics::fresnel_unpolarised(f64::cos(f64::to_radians(deg)), n);
    // 45 deg walls: two bounces at 45 deg, retro-reflection. 60 deg walls: three bounces at 60, 0, 60 deg.
    for (wall, bounces, energy) in [
        (45.0, 2usize, r(45.0) * r(45.0)),
        (60.0, 3usize, r(60.0) * r(0.0) * r(60.0)),
    ] {
        let map = v_grooves(wall, 8);
        let field = Heightfield::new(&map, EdgeMode::Clip).unwrap();
        let mut c = config(0.0, 5000, EdgeMode::Clip);
        c.lamp.radius = 20e-6;
        c.receptor.view_min = f64::to_radians(-10.0);
        c.receptor.view_max = f64::to_radians(10.0);
        let result = trace(&field, &c).unwrap();
        let at = result.bounce_histogram.get(bounces).copied().unwrap_or(0) as f64;
        // Rays striking within rounding of a ridge or valley line may do otherwise: allow 0.5 %.
        assert!(
            at / 5000.0 > 0.995,
            "{wall} deg walls: {:?}",
            result.bounce_histogram
        );
        assert!(
            (result.reflectance - energy).abs() / energy < 5e-3,
            "{wall}: {} vs {energy}",
            result.reflectance
        );
        if wall == 45.0 {
            // Straight back to the lamp: the indicatrix peaks at t = -theta = 0.
            assert!((result.lobe.in_plane_mean_deg).abs() < 0.2);
            assert!(result.lobe.in_plane_std_deg < 1.0);
        }
    }
}

/// A bounce limit of N lets light escape after up to N reflections and traps only what would
/// reflect an (N+1)-th time.
#[test]
fn the_bounce_limit_counts_reflections_that_happen() {
    let n = 1.5;
    let r = |deg: f64| optics::fresnel_unpolarised(f64::cos(f64::to_radians(deg)), n);
    // A flat map with limit 1 is Fresnel, with nothing trapped.
    let flat = Heightfield::new(&flat_map(), EdgeMode::Periodic).unwrap();
    for theta in [0.0, 45.0, 75.0] {
        let mut c = config(theta, 500, EdgeMode::Periodic);
        c.lamp.radius = 1e-6;
        c.max_bounces = 1;
        let result = trace(&flat, &c).unwrap();
        let expected = r(theta);
        assert!(
            (result.reflectance - expected).abs() < 1e-9,
            "theta {theta}: {} vs {expected}",
            result.reflectance
        );
        assert_eq!(result.trapped, 0.0, "theta {theta}");
    }
    // 45-deg V-grooves at normal incidence: every path reflects exactly twice.
    let grooves = Heightfield::new(&v_grooves(45.0, 8), EdgeMode::Clip).unwrap();
    let groove_trace = |limit: u32| {
        let mut c = config(0.0, 5000, EdgeMode::Clip);
        c.lamp.radius = 20e-6;
        c.receptor.view_min = f64::to_radians(-10.0);
        c.receptor.view_max = f64::to_radians(10.0);
        c.max_bounces = limit;
        trace(&grooves, &c).unwrap()
    };
    // Limit 1: the first reflection happens (its energy R(45) goes on), the second does not.
    let one = groove_trace(1);
    assert!(one.reflectance < 0.005 * r(45.0), "{}", one.reflectance);
    assert!(
        (one.trapped - r(45.0)).abs() / r(45.0) < 5e-3,
        "trapped {} vs R(45) {}",
        one.trapped,
        r(45.0)
    );
    // Limit 2: both reflections happen, R(45)^2 escapes and nothing is trapped.
    let two = groove_trace(2);
    let expected = r(45.0) * r(45.0);
    assert!(
        (two.reflectance - expected).abs() / expected < 5e-3,
        "{} vs {expected}",
        two.reflectance
    );
    assert!(two.trapped < 1e-3 * expected, "trapped {}", two.trapped);
    // Energy closes at both limits.
    for result in [&one, &two] {
        let total = result.energy_total();
        assert!((total - 1.0).abs() < 1e-9, "{total}");
    }
}

#[test]
fn sinusoid_single_bounce_matches_its_closed_form() {
    // z = A sin(2 pi x / lambda), normal incidence: each ray leaves at t = 2 atan(slope), once.
    let (a, lambda, dx) = (0.125e-6, 16e-6, 0.125e-6);
    let k = 2.0 * std::f64::consts::PI / lambda;
    let nx = (4.0 * lambda / dx) as usize + 1;
    let ny = (3.2 * lambda / dx) as usize;
    let map = HeightMap::from_fn(nx, ny, dx, dx, |x, _| a * (k * x).sin()).unwrap();
    let field = Heightfield::new(&map, EdgeMode::Clip).unwrap();
    let mut c = config(0.0, 40_000, EdgeMode::Clip);
    c.lamp.radius = 1.5 * lambda;
    c.lamp.phi = 0.0;
    let r = trace(&field, &c).unwrap();
    assert_eq!(r.bounce_histogram.get(1).copied(), Some(40_000));
    // Closed forms by quadrature over one period (the disk samples x non-uniformly, so weight by the
    // disk's chord length at each x: rays land at x with density proportional to sqrt(R^2 - x^2)).
    let radius = c.lamp.radius;
    let steps = 200_000;
    let (mut w_sum, mut r_sum, mut t2_sum) = (0.0, 0.0, 0.0);
    for s in 0..steps {
        let x = -radius + (s as f64 + 0.5) / steps as f64 * 2.0 * radius;
        let w = (radius * radius - x * x).sqrt();
        let slope = a * k * (k * x).cos();
        let incidence = slope.atan();
        let t = 2.0 * incidence;
        w_sum += w;
        r_sum += w * optics::fresnel_unpolarised(incidence.cos(), 1.5);
        t2_sum += w * optics::fresnel_unpolarised(incidence.cos(), 1.5) * t * t;
    }
    let expected_r = r_sum / w_sum;
    let expected_std = (t2_sum / r_sum).sqrt().to_degrees();
    assert!(
        (r.reflectance - expected_r).abs() / expected_r < 2e-3,
        "{} vs {expected_r}",
        r.reflectance
    );
    assert!(
        (r.lobe.in_plane_std_deg - expected_std).abs() / expected_std < 1e-2,
        "{} vs {expected_std}",
        r.lobe.in_plane_std_deg
    );
    let max_angle = 2.0 * (a * k).atan().to_degrees();
    for [t, v] in r.indicatrix_points() {
        if t.abs() > max_angle + c.receptor.aperture.to_degrees() + 1.0 {
            assert_eq!(v, 0.0, "light beyond the steepest facet at t = {t}");
        }
    }
}

/// A Gaussian map with total rms slope about `alpha` (Sdq = 2 Sq / Lc), periodic.
fn gaussian_for_alpha(alpha: f64, seed: u64) -> (Heightfield, f64) {
    let lc = 2.0e-6;
    let map = rough_map(alpha * lc / 2.0, lc, 256, seed);
    let field = Heightfield::new(&map, EdgeMode::Periodic).unwrap();
    let measured = field.facet_rms_slope();
    (field, measured)
}

#[test]
fn small_slope_lobe_width_v2() {
    // docs/physics.md V2: std in plane = sqrt(2) alpha, out of plane = sqrt(2) alpha cos(theta_i).
    let (field, alpha) = gaussian_for_alpha(0.01, 21);
    let mut c = config(75.0, 100_000, EdgeMode::Periodic);
    c.lamp.radius = 20e-6;
    c.material = Material::perfect_mirror();
    let r = trace(&field, &c).unwrap();
    let expected_in = (2f64.sqrt() * alpha).to_degrees();
    let expected_out = (2f64.sqrt() * alpha * f64::to_radians(75.0).cos()).to_degrees();
    assert!(
        (r.lobe.in_plane_std_deg - expected_in).abs() / expected_in < 0.05,
        "{} vs {expected_in}",
        r.lobe.in_plane_std_deg
    );
    assert!(
        (r.lobe.out_of_plane_std_deg - expected_out).abs() / expected_out < 0.05,
        "{} vs {expected_out}",
        r.lobe.out_of_plane_std_deg
    );
}

#[test]
fn masking_matches_smith_v4() {
    // docs/physics.md V4, at the map's own measured alpha, with the visible fraction weighted by area
    // projected onto the direction (what Smith's G1 describes). Measured here: 0.5-1.2 % above Smith
    // for alpha 0.3 and 0.5 at 75-85 deg. (Weighted by microsurface area instead, the same maps come
    // out 2-10 % below: facets turned away from the direction are masked more often.)
    for alpha_wanted in [0.3, 0.5] {
        let (field, alpha) = gaussian_for_alpha(alpha_wanted, 7);
        let mut previous = 1.0;
        for theta in [75.0, 80.0, 85.0] {
            let measured = measure_masking(&field, f64::to_radians(theta), 0.3, 40_000, 9);
            let smith = optics::smith_g1(f64::to_radians(theta), alpha);
            assert!(
                (measured - smith).abs() / smith < 0.03,
                "alpha {alpha} at {theta}: {measured} vs {smith}"
            );
            assert!(
                measured < previous,
                "masking grows towards grazing incidence"
            );
            previous = measured;
        }
    }
}

#[test]
fn masking_obeys_the_projected_area_balance() {
    // Every line from a direction meets a periodic height map exactly once, so the visible projected
    // area equals cos(theta) times the footprint: G1 = cos(theta) / mean(<omega . m> / m_z) over the
    // map, whatever the slope distribution. A traversal that missed facets, or hit hidden ones, breaks it.
    let lc = 2.0e-6;
    let map = rough_map(0.5 * lc / 2.0, lc, 256, 13);
    let field = Heightfield::new(&map, EdgeMode::Periodic).unwrap();
    for (theta, phi) in [(60.0f64, 0.0f64), (80.0, 1.1), (85.0, 2.5)] {
        let omega = gonio::trace::direction(theta.to_radians(), phi);
        let measured = measure_masking(&field, theta.to_radians(), phi, 60_000, 3);
        let mean_projected = mean_projected_area(&map, omega);
        let balance = theta.to_radians().cos() / mean_projected;
        assert!(
            (measured - balance).abs() < 0.012,
            "theta {theta}: measured {measured} vs balance {balance}"
        );
    }
}

/// mean over the map's facets of <omega . m> / m_z (facet area projected onto omega per unit plane area).
fn mean_projected_area(map: &HeightMap, omega: glam::DVec3) -> f64 {
    let (nx, ny) = (map.nx(), map.ny());
    let h = map.heights();
    let (dx, dy) = (map.dx(), map.dy());
    let mut sum = 0.0;
    let mut count = 0usize;
    for j in 0..ny {
        for i in 0..nx {
            let (i1, j1) = ((i + 1) % nx, (j + 1) % ny);
            let (z00, z10, z01, z11) = (
                h[j * nx + i],
                h[j * nx + i1],
                h[j1 * nx + i],
                h[j1 * nx + i1],
            );
            for (sx, sy) in [
                ((z10 - z00) / dx, (z11 - z10) / dy),
                ((z11 - z01) / dx, (z01 - z00) / dy),
            ] {
                // <omega . m> / m_z with m = (-sx, -sy, 1) / |.|: the |.| cancels.
                sum += (-sx * omega.x - sy * omega.y + omega.z).max(0.0);
                count += 1;
            }
        }
    }
    sum / count as f64
}

#[test]
fn single_and_multiple_scattering_match_v5_v6() {
    // (alpha, theta, docs/physics.md V6 fractions after 1 / 2 / 3+ bounces, mean bounces)
    let cases = [
        (0.3, 75.0, [0.902, 0.093, 0.005], 1.103),
        (0.5, 45.0, [0.874, 0.117, 0.009], 1.135),
        (1.0, 45.0, [0.651, 0.310, 0.039], 1.390),
        (1.0, 0.0, [0.464, 0.454, 0.082], 1.624),
    ];
    for (alpha_wanted, theta, v6, mean_v6) in cases {
        let (field, alpha) = gaussian_for_alpha(alpha_wanted, 5);
        let mut c = config(theta, 100_000, EdgeMode::Periodic);
        c.lamp.radius = 25e-6;
        c.material = Material::perfect_mirror();
        let r = trace(&field, &c).unwrap();
        assert!(
            (r.reflectance - 1.0).abs() < 1e-3,
            "all energy escapes: {}",
            r.reflectance
        );
        let single = r.bounce_fractions[0];
        // The run's own noise is negligible here: 100 000 lamp points give each share a standard
        // error under sqrt(p (1 - p) / N) = 1.6e-3, and the lattice does better than chance. What
        // separates the trace from the tables is the surface model: one realisation of a
        // triangulated Gaussian map against Smith's statistics (V5) and the random walk on a
        // Gaussian surface behind V6. Measured here: single scattering 0.003 - 0.008 above
        // Smith, the two-bounce share 0.83 - 1.06 times V6, the share of three or more
        // bounces 0.7 - 2.5 times V6 (0.013 against 0.005 at alpha 0.3, 75 deg, steady with the
        // map's resolution from 4 to 32 points per correlation length), the mean bounce count
        // within 2.5 %. The bounds sit just outside those spreads, so a factor of two in any
        // bounce class, or in the mean's excess over one bounce, fails.
        // V5 at the map's own alpha (Smith, height-correlated).
        let smith = optics::single_scattering_albedo(f64::to_radians(theta), alpha);
        assert!(
            (single - smith).abs() < 0.012,
            "alpha {alpha} theta {theta}: single {single} vs Smith {smith}"
        );
        let double = r.bounce_fractions.get(1).copied().unwrap_or(0.0);
        let more: f64 = r.bounce_fractions.iter().skip(2).sum();
        assert!(
            (single - v6[0]).abs() < 0.012,
            "V6 single {single} vs {}",
            v6[0]
        );
        assert!(
            (double / v6[1] - 1.0).abs() < 0.25,
            "V6 double {double} vs {}",
            v6[1]
        );
        assert!(
            more / v6[2] > 0.5 && more / v6[2] < 3.0,
            "V6 3+ {more} vs {}",
            v6[2]
        );
        assert!(
            ((r.mean_bounces - 1.0) / (mean_v6 - 1.0) - 1.0).abs() < 0.12,
            "mean bounces {} vs {mean_v6}",
            r.mean_bounces
        );
    }
}

#[test]
fn angular_reciprocity() {
    let (field, _) = gaussian_for_alpha(0.3, 13);
    let measure = |theta: f64, phi: f64, view: f64| {
        let mut c = config(theta, 400_000, EdgeMode::Periodic);
        c.lamp.phi = f64::to_radians(phi);
        c.lamp.radius = 25e-6;
        c.material = Material::perfect_mirror();
        c.receptor = Receptor {
            aperture: f64::to_radians(5.0),
            view_min: f64::to_radians(view),
            view_max: f64::to_radians(view),
            hemisphere: None,
            ..Receptor::default()
        };
        let r = trace(&field, &c).unwrap();
        r.indicatrix[0]
    };
    // Lamp at 30 deg, view at 50 deg on the far side  <->  lamp at 50 deg there, view at 30 deg.
    let a = measure(30.0, 0.0, 50.0) / f64::to_radians(50.0).cos();
    let b = measure(50.0, 180.0, 30.0) / f64::to_radians(30.0).cos();
    // Monte-Carlo error of a fraction p from N rays: sqrt(p (1 - p) / N); allow 4 sigma of the difference.
    let sigma = |p: f64, cos: f64| (p * cos * (1.0 - p * cos) / 400_000.0).sqrt() / cos;
    let tolerance = 4.0
        * (sigma(a, f64::to_radians(50.0).cos()).powi(2)
            + sigma(b, f64::to_radians(30.0).cos()).powi(2))
        .sqrt();
    assert!(a > 0.0 && b > 0.0);
    assert!(
        (a - b).abs() < tolerance.max(0.02 * a),
        "{a} vs {b} (tolerance {tolerance})"
    );
}

#[test]
fn error_falls_as_inverse_square_root_of_rays() {
    let (field, _) = gaussian_for_alpha(0.3, 17);
    let spread = |rays: usize| {
        let estimates: Vec<f64> = (0..16)
            .map(|seed| {
                let mut c = config(60.0, rays, EdgeMode::Periodic);
                c.lamp.sampling = LampSampling::Random;
                c.lamp.radius = 25e-6;
                c.seed = seed;
                c.receptor.hemisphere = None;
                trace(&field, &c).unwrap().gloss
            })
            .collect();
        let mean = estimates.iter().sum::<f64>() / 16.0;
        (estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / 15.0).sqrt()
    };
    let ratio = spread(1000) / spread(16_000);
    // Expected 4 (sqrt 16); the spread of a 16-sample standard deviation is about 18 %.
    assert!(ratio > 2.7 && ratio < 5.8, "error ratio {ratio}");
}

/// The reported Monte-Carlo standard error of the gloss is the spread seen over independent runs
/// (random lamp points, so the runs are independent samples), with Russian roulette at work.
#[test]
fn the_gloss_standard_error_is_the_spread_over_independent_runs() {
    let (field, _) = gaussian_for_alpha(0.3, 17);
    let runs: Vec<(f64, f64)> = (0..100)
        .map(|seed| {
            let mut c = config(60.0, 2000, EdgeMode::Periodic);
            c.lamp.sampling = LampSampling::Random;
            c.lamp.radius = 25e-6;
            c.seed = seed;
            c.roulette_threshold = 0.05;
            c.receptor.hemisphere = None;
            let result = trace(&field, &c).unwrap();
            (result.gloss, result.gloss_standard_error)
        })
        .collect();
    let n = runs.len() as f64;
    let mean = runs.iter().map(|r| r.0).sum::<f64>() / n;
    let spread = (runs.iter().map(|r| (r.0 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let reported = runs.iter().map(|r| r.1).sum::<f64>() / n;
    // A 100-sample standard deviation scatters by 1 / sqrt(2 (n - 1)) = 7 % (the runs' means of
    // 2000 rays are close to normal): 3 sigma either way is 0.79 - 1.21, which a reported error
    // off by sqrt(2) either way (0.71 or 1.41) fails.
    let ratio = spread / reported;
    assert!(
        ratio > 0.79 && ratio < 1.21,
        "spread {spread}, reported {reported}: ratio {ratio}"
    );
    // And it is not trivially small: a sizeable part of this small gloss at 4000 rays.
    assert!(
        reported > 0.02 * mean && reported < 0.5 * mean,
        "{reported} of {mean}"
    );
}

#[test]
fn same_seed_same_result_whatever_the_threads() {
    let (field, _) = gaussian_for_alpha(0.5, 19);
    let mut c = config(75.0, 30_000, EdgeMode::Periodic);
    c.lamp.sampling = LampSampling::Jittered;
    c.lamp.spread = f64::to_radians(1.0);
    c.roulette_threshold = 0.02;
    c.seed = 42;
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut r = pool.install(|| trace(&field, &c).unwrap());
        r.elapsed_s = 0.0;
        r.rays_per_second = 0.0;
        serde_json::to_string(&r).unwrap()
    };
    let one = run(1);
    assert_eq!(one, run(3));
    assert_eq!(one, run(2));
    c.seed = 43;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let other = pool.install(|| trace(&field, &c).unwrap());
    assert_ne!(
        serde_json::from_str::<gonio::trace::TraceResult>(&one)
            .unwrap()
            .gloss,
        other.gloss
    );
}

#[test]
fn progressive_batches_and_cancellation() {
    let (field, _) = gaussian_for_alpha(0.3, 23);
    let mut c = config(75.0, 3 * GROUP_RAYS + 5000, EdgeMode::Periodic);
    c.batch_rays = 4096;
    let mut seen = Vec::new();
    let final_result = trace_progressive(&field, &c, &AtomicBool::new(false), |r| {
        seen.push((r.rays, r.complete))
    })
    .unwrap();
    assert_eq!(seen.len(), 4, "a report per group: {seen:?}");
    assert!(seen.windows(2).all(|w| w[0].0 < w[1].0));
    assert_eq!(seen.last(), Some(&(3 * GROUP_RAYS as u64 + 5000, true)));
    let mut plain = trace(&field, &c).unwrap();
    plain.elapsed_s = final_result.elapsed_s;
    plain.rays_per_second = final_result.rays_per_second;
    assert_eq!(plain, final_result);
    let cancel = AtomicBool::new(false);
    let mut batches = 0;
    let outcome = trace_progressive(&field, &c, &cancel, |_| {
        batches += 1;
        cancel.store(true, std::sync::atomic::Ordering::Relaxed);
    });
    assert!(matches!(outcome, Err(TraceError::Cancelled)));
    assert_eq!(batches, 1);
}

/// Every partial result of a progressive trace estimates the whole lamp spot: it lies within a
/// few of its own standard errors of the final result. The scenes are those where the spot's
/// parts differ most: a spot whose rim misses a small map, and a rough map whose lamp rays fall
/// on differently tilted regions.
#[test]
fn partial_results_estimate_the_whole_spot() {
    let small = HeightMap::from_fn(40, 40, 1e-6, 1e-6, |_, _| 0.0).unwrap();
    let small = Heightfield::new(&small, EdgeMode::Clip).unwrap();
    let rays = 6 * GROUP_RAYS;
    let mut rim_lost = config(60.0, rays, EdgeMode::Clip);
    rim_lost.lamp.radius = 15e-6;
    let (rough, _) = gaussian_for_alpha(0.3, 31);
    let mut rough_config = config(75.0, rays, EdgeMode::Periodic);
    rough_config.lamp.radius = 25e-6;
    for (name, field, mut c) in [("rim", small, rim_lost), ("rough", rough, rough_config)] {
        // One group per batch: the smallest batch that reports.
        c.batch_rays = 1;
        let mut partial = Vec::new();
        let done = trace_progressive(&field, &c, &AtomicBool::new(false), |r| {
            if !r.complete {
                partial.push((r.rays, r.gloss, r.gloss_standard_error));
            }
        })
        .unwrap();
        assert_eq!(
            partial.len(),
            5,
            "{name}: one report per group but the last"
        );
        if name == "rim" {
            // A good share of the spot misses the map, so a partial trace of its centre would be
            // far off.
            assert!(
                (0.2..0.8).contains(&done.missed_fraction),
                "{}",
                done.missed_fraction
            );
        }
        for (rays, gloss, error) in partial {
            assert!(error > 0.0, "{name} at {rays} rays");
            assert!(
                (gloss - done.gloss).abs() <= 4.0 * error,
                "{name} at {rays} rays: {gloss} +- {error}, final {}",
                done.gloss
            );
        }
    }
}

#[test]
fn timed_batches_change_the_pace_not_the_result() {
    let (field, _) = gaussian_for_alpha(0.3, 29);
    let mut c = config(75.0, 4 * GROUP_RAYS, EdgeMode::Periodic);
    c.batch_rays = 1;
    let plain = trace(&field, &c).unwrap();
    // A tiny target keeps every batch at the minimum (one group of rays, a whole lattice over
    // the lamp); a large one lets the batches grow (at most fourfold each time).
    for (target, expect_many) in [(1e-9, true), (1000.0, false)] {
        c.batch_seconds = target;
        let mut seen = Vec::new();
        let timed =
            trace_progressive(&field, &c, &AtomicBool::new(false), |r| seen.push(r.rays)).unwrap();
        let steps: Vec<u64> = seen.windows(2).map(|w| w[1] - w[0]).collect();
        // Every report ends on a group's end.
        assert!(seen.iter().all(|&r| r % GROUP_RAYS as u64 == 0), "{seen:?}");
        if expect_many {
            assert!(steps.iter().all(|&s| s == GROUP_RAYS as u64), "{steps:?}");
        } else {
            assert!(seen.len() <= 2, "batches grew: {seen:?}");
        }
        let mut timed = timed;
        timed.elapsed_s = plain.elapsed_s;
        timed.rays_per_second = plain.rays_per_second;
        assert_eq!(timed, plain);
    }
    c.batch_seconds = f64::NAN;
    assert!(trace(&field, &c).is_err());
}

#[test]
fn absurd_parameters_are_refused() {
    let field = Heightfield::new(&flat_map(), EdgeMode::Clip).unwrap();
    let base = config(75.0, 100, EdgeMode::Clip);
    let mut bad = Vec::new();
    let mut c = base.clone();
    c.lamp.theta = f64::to_radians(95.0);
    bad.push(c);
    let mut c = base.clone();
    c.lamp.radius = f64::NAN;
    bad.push(c);
    let mut c = base.clone();
    c.rays = 0;
    bad.push(c);
    let mut c = base.clone();
    c.rays = usize::MAX;
    bad.push(c);
    let mut c = base.clone();
    c.receptor.aperture = 0.0;
    bad.push(c);
    let mut c = base.clone();
    c.max_bounces = 0;
    bad.push(c);
    let mut c = base.clone();
    c.diffuse_albedo = 2.0;
    bad.push(c);
    let mut c = base.clone();
    c.edges = EdgeMode::Periodic;
    bad.push(c);
    for c in bad {
        assert!(
            matches!(trace(&field, &c), Err(TraceError::InvalidParameter(_))),
            "{c:?}"
        );
    }
}

/// Near grazing incidence the lamp disk reaches below the mean plane when r > d cot(theta): the
/// share of its rays that start there is the disk's segment beyond the chord at h = d cot(theta),
/// (acos(h/r) - (h/r) sqrt(1 - (h/r)^2)) / pi, reported apart (and warned about) instead of
/// passing unnoticed among the rays lost through the side.
#[test]
fn a_lamp_reaching_below_the_plane_is_reported_as_such() {
    use gonio::trace::warnings::trace_warnings;
    let map = HeightMap::from_fn(400, 400, 1e-6, 1e-6, |_, _| 0.0).unwrap();
    let field = Heightfield::new(&map, EdgeMode::Clip).unwrap();
    for theta in [75.0, 88.0, 89.0, 89.5] {
        let mut c = config(theta, 20_000, EdgeMode::Clip);
        c.lamp.radius = 25e-6;
        c.lamp.distance = 1000e-6;
        let result = trace(&field, &c).unwrap();
        let h = c.lamp.distance / f64::tan(f64::to_radians(theta)) / c.lamp.radius;
        let expected = if h >= 1.0 {
            0.0
        } else {
            (h.acos() - h * (1.0 - h * h).sqrt()) / std::f64::consts::PI
        };
        assert!(
            (result.below_plane_fraction - expected).abs() < 2e-3,
            "theta {theta}: {} vs {expected}",
            result.below_plane_fraction
        );
        assert!(result.missed_fraction >= result.below_plane_fraction);
        let warnings = trace_warnings(&result, &c.lamp, &map);
        assert_eq!(
            warnings
                .iter()
                .any(|w| w.contains("below the map's mean plane")),
            expected > 1e-3,
            "theta {theta}: {warnings:?}"
        );
        // A lamp far enough away clears the plane: nothing starts below it.
        c.lamp.distance = 1.1 * c.lamp.radius * f64::tan(f64::to_radians(theta));
        c.lamp.distance = c.lamp.distance.max(1000e-6);
        let farther = trace(&field, &c).unwrap();
        assert_eq!(farther.below_plane_fraction, 0.0, "theta {theta}");
    }
}
