//! The disk receptor (the paper's virtual receptor, on by default in the app) against closed forms
//! on a flat map.
//!
//! The lamp's beam is a cylinder of radius r_L around the line through the map centre c along L;
//! a flat map mirrors it into a cylinder of radius r_L around the line through c along the
//! specular direction S, and every lamp point keeps its distance from the axis. A disk of radius
//! r_R centred on that axis and facing c (the receptor at the specular position) therefore catches
//! exactly the lamp points within r_R of the lamp's centre: the share min(1, (r_R / r_L)^2) of the
//! lattice's equal-area points, at any theta and phi, times the Fresnel reflectance R(theta) with
//! a dielectric. A disk whose centre lies farther than r_L + r_R from the axis catches nothing.

use gonio::optics::{self, Material};
use gonio::surface::HeightMap;
use gonio::trace::{
    trace, DiskReceptor, EdgeMode, Heightfield, Lamp, Receptor, TraceConfig, TraceResult,
};

const LAMP_RADIUS: f64 = 8e-6;
const DISTANCE: f64 = 1000e-6;
const RAYS: usize = 20_000;

fn flat(edges: EdgeMode) -> Heightfield {
    // 255 um square: the largest spot below (theta 75 deg) is 62 um long.
    let map = HeightMap::from_fn(256, 256, 1e-6, 1e-6, |_, _| 0.0).unwrap();
    Heightfield::new(&map, edges).unwrap()
}

fn disk_trace(
    field: &Heightfield,
    theta_deg: f64,
    phi_deg: f64,
    receptor_radius: f64,
    position: Option<f64>,
    material: Material,
) -> TraceResult {
    let config = TraceConfig {
        lamp: Lamp {
            theta: theta_deg.to_radians(),
            phi: phi_deg.to_radians(),
            radius: LAMP_RADIUS,
            distance: DISTANCE,
            ..Lamp::default()
        },
        receptor: Receptor {
            disk: Some(DiskReceptor {
                radius: receptor_radius,
                distance: DISTANCE,
                position,
            }),
            hemisphere: None,
            ..Receptor::default()
        },
        rays: RAYS,
        material,
        edges: field.edges(),
        ..TraceConfig::default()
    };
    trace(field, &config).unwrap()
}

/// The lattice puts point k of n at radius r_L sqrt((k + 1/2) / n): the disk holds the points
/// with (k + 1/2) / n < (r_R / r_L)^2, which is n (r_R / r_L)^2 rounded, so the share is exact to
/// one point in n. The rest is rounding.
const LATTICE_SLACK: f64 = 1.0 / RAYS as f64 + 1e-12;

#[test]
fn a_disk_at_the_specular_position_catches_the_area_ratio() {
    let dielectric = Material::dielectric(1.5).unwrap();
    for edges in [EdgeMode::Clip, EdgeMode::Periodic] {
        let field = flat(edges);
        for (theta, phi) in [
            (0.0, 0.0),
            (30.0, 37.0),
            (60.0, 200.0),
            (75.0, 0.0),
            (75.0, 290.0),
        ] {
            let fresnel = optics::fresnel_unpolarised(f64::to_radians(theta).cos(), 1.5);
            for receptor_radius in [2e-6, 6.5e-6, 8e-6, 12e-6] {
                let share = (receptor_radius / LAMP_RADIUS).powi(2).min(1.0);
                for (material, reflectance) in
                    [(Material::perfect_mirror(), 1.0), (dielectric, fresnel)]
                {
                    let result = disk_trace(&field, theta, phi, receptor_radius, None, material);
                    let caught = result.receptor.unwrap();
                    assert!(
                        (caught - share * reflectance).abs() <= LATTICE_SLACK * reflectance,
                        "{edges:?} theta {theta} phi {phi} r_R {receptor_radius}: {caught} vs \
                         {share} x {reflectance}"
                    );
                    if reflectance < 1.0 {
                        continue;
                    }
                    // The disk placed there explicitly reads the same.
                    let placed = disk_trace(
                        &field,
                        theta,
                        phi,
                        receptor_radius,
                        Some(theta.to_radians()),
                        material,
                    );
                    assert_eq!(placed.receptor, result.receptor);
                }
            }
        }
    }
}

/// A disk moved along the plane of incidence by an angle delta has its centre d_R sin(delta)
/// from the reflected beam's axis: beyond r_L + r_R it catches nothing, and a disk larger than
/// the beam still catches all of it while the beam stays well inside it (here 2 um in, where the
/// disk's tilt by delta moves the crossing points by under r_L delta^2 ~ 1e-11 m).
#[test]
fn a_disk_off_the_specular_axis_catches_nothing_beyond_the_beam() {
    let field = flat(EdgeMode::Clip);
    let dielectric = Material::dielectric(1.5).unwrap();
    for (theta, phi) in [(20.0, 0.0), (60.0, 135.0)] {
        let fresnel = optics::fresnel_unpolarised(f64::to_radians(theta).cos(), 1.5);
        let receptor_radius = 12e-6;
        let off = |gap: f64| (gap / DISTANCE).asin();
        for sign in [1.0, -1.0] {
            for (gap, expected) in [
                (LAMP_RADIUS + receptor_radius + 1e-6, 0.0),
                (LAMP_RADIUS + receptor_radius + 30e-6, 0.0),
                (2e-6, 1.0),
            ] {
                let position = theta.to_radians() + sign * off(gap);
                for (material, reflectance) in
                    [(Material::perfect_mirror(), 1.0), (dielectric, fresnel)]
                {
                    let result = disk_trace(
                        &field,
                        theta,
                        phi,
                        receptor_radius,
                        Some(position),
                        material,
                    );
                    let caught = result.receptor.unwrap();
                    assert!(
                        (caught - expected * reflectance).abs() < 1e-12,
                        "theta {theta} phi {phi} gap {gap} ({sign}): {caught} vs {expected}"
                    );
                }
            }
        }
    }
}

/// The disk indicatrix (the disk moved along the plane of incidence to each viewing angle t) is
/// the specular disk's value at t = theta and zero wherever d_R sin|t - theta| > r_L + r_R; in
/// between (only the neighbouring degrees here) it lies between the two.
#[test]
fn the_disk_indicatrix_is_the_beam_crossing_each_disk() {
    let field = flat(EdgeMode::Clip);
    for (theta, phi, receptor_radius) in [(45.0f64, 10.0, 4e-6), (75.0, 180.0, 12e-6)] {
        let result = disk_trace(
            &field,
            theta,
            phi,
            receptor_radius,
            None,
            Material::perfect_mirror(),
        );
        let share = (receptor_radius / LAMP_RADIUS).powi(2).min(1.0);
        let disk = result.disk_indicatrix.as_ref().unwrap();
        let mut between = 0;
        for (&t, &value) in result.view_angles_deg.iter().zip(disk) {
            let gap = DISTANCE * f64::to_radians(t - theta).sin().abs();
            if (t - theta).abs() < 1e-9 {
                assert!((value - share).abs() <= LATTICE_SLACK, "t {t}: {value}");
                assert_eq!(Some(value), result.receptor);
            } else if gap > LAMP_RADIUS + receptor_radius {
                assert_eq!(value, 0.0, "theta {theta} t {t}");
            } else {
                between += 1;
                assert!(value > 0.0 && value < share, "theta {theta} t {t}: {value}");
            }
        }
        // 1 deg is 17.5 um at 1 mm: the 12 um disk overlaps the 8 um beam at t = theta +- 1 deg.
        assert_eq!(between, if receptor_radius > 9.5e-6 { 2 } else { 0 });
    }
}

/// The bulk's Lambertian term reaches the disk too. On a flat map of the surrounding medium's
/// index (n = 1, so nothing is reflected and everything enters the bulk) with albedo A, the disk
/// receives A times the share of a cosine emitter that its disk catches. That share is integrated
/// here by Monte Carlo, independently of the tracer's closed form: emission points uniform over
/// the lamp's spot, cosine-weighted directions, each line tested against the disk.
#[test]
fn the_disk_receives_the_bulk_term_a_cosine_emitter_sends_it() {
    use rand::{Rng, SeedableRng};
    let albedo = 0.6;
    let (theta, phi) = (60f64.to_radians(), 0.0f64);
    let (disk_radius, disk_distance) = (100e-6, DISTANCE);
    let field = flat(EdgeMode::Clip);
    let index_matched = Material::dielectric(1.0).unwrap();
    let config = TraceConfig {
        lamp: Lamp {
            theta,
            phi,
            radius: LAMP_RADIUS,
            distance: DISTANCE,
            ..Lamp::default()
        },
        receptor: Receptor {
            disk: Some(DiskReceptor {
                radius: disk_radius,
                distance: disk_distance,
                position: None,
            }),
            hemisphere: None,
            ..Receptor::default()
        },
        rays: RAYS,
        material: index_matched,
        diffuse_albedo: albedo,
        edges: EdgeMode::Clip,
        ..TraceConfig::default()
    };
    let traced = trace(&field, &config).unwrap();
    assert!(
        (traced.diffuse - albedo).abs() < 1e-12,
        "{}",
        traced.diffuse
    );
    // Monte Carlo: the lamp's axis L, its disk's points projected along L onto the map.
    let lamp_axis = glam::DVec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    );
    let across = glam::DVec3::Z.cross(lamp_axis).normalize();
    let up = lamp_axis.cross(across);
    let specular = glam::DVec3::new(-lamp_axis.x, -lamp_axis.y, lamp_axis.z);
    let centre = specular * disk_distance;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let samples = 400_000;
    let mut hits = 0usize;
    for _ in 0..samples {
        let (r, a) = (
            LAMP_RADIUS * rng.random::<f64>().sqrt(),
            std::f64::consts::TAU * rng.random::<f64>(),
        );
        let q = across * (r * a.cos()) + up * (r * a.sin());
        let p = q - lamp_axis * (q.z / lamp_axis.z);
        let (u, w) = (
            rng.random::<f64>(),
            std::f64::consts::TAU * rng.random::<f64>(),
        );
        let e = glam::DVec3::new(u.sqrt() * w.cos(), u.sqrt() * w.sin(), (1.0 - u).sqrt());
        let along = e.dot(specular);
        if along <= 0.0 {
            continue;
        }
        let s = (centre - p).dot(specular) / along;
        if s > 0.0 && (p + e * s - centre).length_squared() < disk_radius * disk_radius {
            hits += 1;
        }
    }
    let share = hits as f64 / samples as f64;
    let sigma = (share * (1.0 - share) / samples as f64).sqrt();
    let received = traced.receptor.unwrap();
    assert!(
        (received - albedo * share).abs() < 4.0 * albedo * sigma,
        "disk {received} against A x {share} ± {sigma} (Monte Carlo)"
    );
    // And at normal viewing, the disk indicatrix holds A sin^2 of its rim's half-angle.
    let k = traced
        .view_angles_deg
        .iter()
        .position(|&t| t == 0.0)
        .unwrap();
    let rim = disk_radius.powi(2) / (disk_radius.powi(2) + disk_distance.powi(2));
    let normal = traced.disk_indicatrix.as_ref().unwrap()[k];
    assert!(
        (normal - albedo * rim).abs() < 1e-12 * albedo,
        "{normal} against {}",
        albedo * rim
    );
}
