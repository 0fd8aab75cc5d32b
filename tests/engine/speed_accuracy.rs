//! The speed-accuracy study: every method is measured, its errors behave as the physics says
//! (Monte-Carlo errors fall with the ray count, a flat map is Fresnel), the front is a front,
//! and the chart and table the command writes are there.

use gonio::study::chart::{speed_accuracy_chart, speed_accuracy_csv, CHART_SIZE};
use gonio::study::model_choice::{coherent_plus_trace, scene_facts};
use gonio::study::speed_accuracy::{speed_accuracy, AccuracyOptions, AccuracyReport};
use gonio::surface::synthesis::{gaussian, GaussianSpec};
use gonio::surface::HeightMap;
use gonio::trace::{EdgeMode, Lamp, TraceConfig};

fn small_options() -> AccuracyOptions {
    AccuracyOptions {
        reference_rays: 400_000,
        ray_counts: vec![1_000, 10_000, 100_000],
        setting_rays: 20_000,
        seeds: 4,
        repeat: 1,
        decimations: vec![2, 4],
        bounce_limits: vec![1, 2],
        receptor_steps_deg: vec![5.0],
        auto_precisions: vec![0.1, 0.02],
    }
}

fn config(theta_deg: f64) -> TraceConfig {
    TraceConfig {
        lamp: Lamp {
            theta: theta_deg.to_radians(),
            radius: 15e-6,
            ..Lamp::default()
        },
        edges: EdgeMode::Periodic,
        ..TraceConfig::default()
    }
}

fn rough_map() -> HeightMap {
    gaussian(&GaussianSpec {
        nx: 256,
        ny: 256,
        dx: 0.25e-6,
        sq_m: 0.1e-6,
        lc_x_m: 2e-6,
        lc_y_m: 2e-6,
        seed: 3,
    })
    .unwrap()
}

fn points<'a>(
    report: &'a AccuracyReport,
    method: &str,
) -> Vec<&'a gonio::study::speed_accuracy::AccuracyPoint> {
    report
        .points
        .iter()
        .filter(|p| p.method == method)
        .collect()
}

#[test]
fn every_method_is_measured_and_errors_fall_with_the_ray_count() {
    let map = rough_map();
    let mut calls = 0;
    let report = speed_accuracy(&map, &config(60.0), &small_options(), &mut |_| {
        calls += 1;
        true
    })
    .unwrap();
    assert_eq!(
        calls,
        gonio::study::speed_accuracy::planned_traces(&small_options())
    );
    for method in [
        "trace",
        "single_scatter",
        "bounce_limited",
        "decimated",
        "receptor_step",
        "lamp_sampling",
        "threads",
        "facet_model",
        "fresnel",
        "auto",
    ] {
        assert!(!points(&report, method).is_empty(), "{method} is missing");
    }
    // Auto at 10 % and at 2 %: the tighter precision costs rays, and each meets its precision
    // against the reference with the coherent part of Eq. 3 added as the split does (this map,
    // Sq 0.1 µm at 550 nm and 60 deg, has g = 1.3: the coherent beam is a large part of its gloss,
    // which the geometric reference lacks).
    let auto = points(&report, "auto");
    assert_eq!(auto.len(), 2);
    assert!(auto[0].rays <= auto[1].rays, "{auto:?}");
    let facts = scene_facts(&map, &config(60.0), 550e-9);
    let expected = coherent_plus_trace(
        facts.fresnel_reflectance,
        facts.rayleigh_exponent,
        report.reference.gloss,
    );
    for (point, precision) in auto.iter().zip([0.1, 0.02]) {
        assert!(
            point.setting.ends_with(": coherent_plus_trace"),
            "{point:?}"
        );
        let error = (point.gloss - expected.gloss).abs() / expected.gloss;
        assert!(
            error <= precision + 3.0 * report.reference.relative_standard_error,
            "{point:?}: {error} against {expected:?}"
        );
    }
    // The tracer's errors fall with the ray count: 100 times the rays, several times less error
    // (N^-1/2 predicts 10 for random points; the lattice does at least as well), down to the
    // reference's own noise.
    let traced = points(&report, "trace");
    assert_eq!(traced.len(), 3);
    assert_eq!(traced[0].draws, 4);
    let floor = report.reference.relative_standard_error;
    assert!(
        traced[2].gloss_error < (traced[0].gloss_error / 4.0).max(3.0 * floor),
        "{} vs {}",
        traced[2].gloss_error,
        traced[0].gloss_error
    );
    assert!(traced[2].indicatrix_error < traced[0].indicatrix_error);
    // One thread and all threads trace the same draws: the same numbers.
    let threads = points(&report, "threads");
    assert_eq!(threads.len(), 2);
    assert_eq!(threads[0].gloss, threads[1].gloss);
    // Single scattering at 60 deg on slopes of Sdq ~ 0.07 loses little of the gloss, while the
    // flat surface's Fresnel value misses the lobe's spread entirely.
    let single = points(&report, "single_scatter")[0];
    let fresnel = points(&report, "fresnel")[0];
    assert!(
        single.gloss_error < fresnel.gloss_error,
        "{single:?} {fresnel:?}"
    );
    // The front: at least the fastest point is on it, and no front point is beaten.
    let fastest = report
        .points
        .iter()
        .min_by(|a, b| a.time_s.total_cmp(&b.time_s))
        .unwrap();
    assert!(fastest.pareto);
    for p in report.points.iter().filter(|p| p.pareto) {
        assert!(!report
            .points
            .iter()
            .any(|q| q.time_s < p.time_s && q.gloss_error < p.gloss_error));
    }
}

#[test]
fn on_a_flat_map_fresnel_is_exact_and_the_chart_is_drawn() {
    let map = HeightMap::from_fn(64, 64, 1e-6, 1e-6, |_, _| 0.0).unwrap();
    let options = AccuracyOptions {
        reference_rays: 20_000,
        ray_counts: vec![1_000, 5_000],
        setting_rays: 2_000,
        seeds: 2,
        repeat: 1,
        decimations: vec![2],
        bounce_limits: vec![1],
        receptor_steps_deg: vec![],
        auto_precisions: vec![0.01],
    };
    // An aperture between two viewing steps: no viewing angle sits on the cone's edge, where
    // rounding alone decides.
    let mut flat_config = config(45.0);
    flat_config.receptor.aperture = 1.5f64.to_radians();
    let report = speed_accuracy(&map, &flat_config, &options, &mut |_| true).unwrap();
    let fresnel = points(&report, "fresnel")[0];
    assert!(fresnel.gloss_error < 1e-9, "{fresnel:?}");
    assert!(fresnel.indicatrix_error < 1e-9, "{fresnel:?}");
    let facet = points(&report, "facet_model")[0];
    assert!(facet.gloss_error < 1e-9, "{facet:?}");
    // Auto sees a flat map: Fresnel, no ray traced.
    let auto = points(&report, "auto")[0];
    assert_eq!(auto.setting, "precision 1 %: fresnel");
    assert_eq!(auto.rays, 0);
    assert!(auto.gloss_error < 1e-9, "{auto:?}");
    // Every trace of a mirror-flat map is exact whatever its rays.
    for p in points(&report, "trace") {
        assert!(p.gloss_error < 1e-9, "{p:?}");
    }

    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("speed-accuracy.png");
    speed_accuracy_chart(&report, &png).unwrap();
    let image = image::open(&png).unwrap();
    assert_eq!((image.width(), image.height()), CHART_SIZE);
    // Not a blank page: the markers and text put many non-white pixels on it.
    let ink = image
        .to_rgb8()
        .pixels()
        .filter(|p| p.0 != [255, 255, 255])
        .count();
    assert!(ink > 10_000, "{ink} inked pixels");
    let csv = String::from_utf8(speed_accuracy_csv(&report).unwrap()).unwrap();
    let mut lines = csv.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("method,setting,rays,draws,time_s"));
    assert_eq!(lines.count(), report.points.len());
}

#[test]
fn a_reference_without_gloss_and_absurd_options_are_refused() {
    let map = HeightMap::from_fn(64, 64, 1e-6, 1e-6, |_, _| 0.0).unwrap();
    let options = AccuracyOptions {
        reference_rays: 2_000,
        ray_counts: vec![1_000],
        seeds: 1,
        repeat: 1,
        ..small_options()
    };
    // An index-matched surface (n = 1) reflects nothing: no gloss to be relative to.
    let mut matched = config(45.0);
    matched.material = gonio::optics::Material::dielectric(1.0).unwrap();
    let error = speed_accuracy(&map, &matched, &options, &mut |_| true).unwrap_err();
    assert!(
        error.to_string().contains("no light into the gloss cone"),
        "{error}"
    );
    let empty = AccuracyOptions {
        ray_counts: vec![],
        ..options.clone()
    };
    assert!(speed_accuracy(&map, &config(45.0), &empty, &mut |_| true).is_err());
}
