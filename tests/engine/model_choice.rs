//! `--model auto`: the cheapest model that meets the precision. Whatever it picks agrees with a
//! long full trace (with the coherent part of Eq. 3 where the wave needs it) within the precision,
//! on every sample file and on synthetic maps; a flat map is Fresnel exactly; a scene that needs
//! wave optics gets the coherent split; a looser precision traces fewer rays.

use gonio::formats::{load, ReadOptions};
use gonio::study::model_choice::{
    answer_gloss, coherent_plus_trace, scene_facts, ModelAnswer, ModelChoice, ModelRequest,
    ModelUsed,
};
use gonio::study::{Magnification, PaperGrade, MAGNIFICATIONS};
use gonio::surface::synthesis::{gaussian, paper, GaussianSpec};
use gonio::surface::HeightMap;
use gonio::trace::{trace, Heightfield, Lamp, LampSampling, TraceConfig};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn config_for(map: &HeightMap, theta_deg: f64) -> TraceConfig {
    let theta = theta_deg.to_radians();
    TraceConfig {
        lamp: Lamp {
            theta,
            radius: Lamp::radius_fitting(map.width(), map.height(), theta),
            ..Lamp::default()
        },
        ..TraceConfig::default()
    }
}

fn auto(map: &HeightMap, config: &TraceConfig, precision: f64) -> ModelAnswer {
    let request = ModelRequest {
        precision,
        ..ModelRequest::of(ModelChoice::Auto)
    };
    answer_gloss(
        map,
        None,
        config,
        &request,
        &AtomicBool::new(false),
        &mut |_| {},
    )
    .unwrap()
}

/// A long full trace on the lattice with every bounce, three times tighter than `answer` (nine
/// times its rays, at least 200 000), with the coherent part of Eq. 3 added as the split does:
/// where the coherent part is negligible the split is the trace itself. Returns (gloss, relative
/// standard error).
fn long_reference(map: &HeightMap, config: &TraceConfig, answer: &ModelAnswer) -> (f64, f64) {
    let rays = (answer.rays as usize * 9).clamp(1_000_000, 6_000_000);
    let long = TraceConfig {
        rays,
        seed: 0xABCDEF,
        lamp: Lamp {
            sampling: LampSampling::Fibonacci,
            ..config.lamp
        },
        ..config.clone()
    };
    let field = Heightfield::new(map, long.edges).unwrap();
    let traced = trace(&field, &long).unwrap();
    let facts = scene_facts(map, config, 550e-9);
    let landed = 1.0 - traced.missed_fraction - traced.through_holes;
    let split = coherent_plus_trace(
        facts.fresnel_reflectance * landed,
        facts.rayleigh_exponent,
        traced.gloss,
    );
    let incoherent = 1.0 - split.coherent_fraction;
    (
        split.gloss,
        incoherent * traced.gloss_standard_error / split.gloss,
    )
}

fn check_against_long_trace(
    name: &str,
    map: &HeightMap,
    theta_deg: f64,
    precision: f64,
) -> ModelAnswer {
    let config = config_for(map, theta_deg);
    let answer = auto(map, &config, precision);
    let (reference, reference_error) = long_reference(map, &config, &answer);
    let error = (answer.gloss - reference).abs() / reference;
    eprintln!(
        "{name} at {theta_deg} deg: {} ({} rays) gloss {:.5} vs {:.5} (error {:.4}, reference \
         ±{:.4}): {}",
        answer.model_used.name(),
        answer.rays,
        answer.gloss,
        reference,
        error,
        reference_error,
        answer.model_reason
    );
    assert!(answer.gloss.is_finite() && answer.gloss > 0.0, "{name}");
    if let Some(reached) = answer.precision_reached {
        assert!(reached <= precision || answer.rays as usize >= ModelRequest::default().max_rays);
    }
    // The reference's own noise (three of its standard errors) on top of the precision.
    assert!(
        error <= precision + 3.0 * reference_error,
        "{name}: auto ({}) gives {:.5}, the long trace {:.5}: {error:.4} off, beyond {precision}",
        answer.model_used.name(),
        answer.gloss,
        reference
    );
    answer
}

fn data(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(relative)
}

/// Every areal sample under tests/data, levelled, cut to at most 256 x 256 points about its
/// centre (the tracer's cost in a debug build).
fn sample_maps() -> Vec<(String, HeightMap)> {
    fn walk(folder: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(folder).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else if !matches!(path.extension().and_then(|e| e.to_str()), Some("md") | None) {
                out.push(path);
            }
        }
    }
    let mut paths = Vec::new();
    walk(&data(""), &mut paths);
    paths.sort();
    let mut maps = Vec::new();
    for path in paths {
        let Ok(map) = load(&path, &ReadOptions::default()) else {
            continue;
        };
        if map.nx() < 16 || map.ny() < 16 || map.valid_fraction() < 0.5 {
            continue;
        }
        let (w, h) = (map.nx().min(256), map.ny().min(256));
        let cut = map
            .crop((map.nx() - w) / 2, (map.ny() - h) / 2, w, h)
            .unwrap()
            .levelled()
            .unwrap();
        let name = path.strip_prefix(data("")).unwrap().display().to_string();
        maps.push((name, cut));
    }
    maps
}

#[test]
fn auto_agrees_with_a_long_trace_on_every_sample() {
    let maps = sample_maps();
    assert!(maps.len() >= 10, "only {} samples", maps.len());
    for (name, map) in &maps {
        check_against_long_trace(name, map, 60.0, 0.05);
    }
}

fn objective(label: &str) -> Magnification {
    *MAGNIFICATIONS.iter().find(|m| m.label == label).unwrap()
}

#[test]
fn auto_agrees_with_a_long_trace_on_synthetic_maps() {
    let x50 = objective("x50");
    let mut used = Vec::new();
    for grade in [PaperGrade::JetPlus, PaperGrade::Coated, PaperGrade::QMinus] {
        let map = paper(grade, &x50, 256, 256, 1).unwrap().levelled().unwrap();
        used.push(check_against_long_trace(grade.name(), &map, 75.0, 0.05).model_used);
    }
    // A glossy Gaussian surface: gentle slopes, heights well above the wave's reach.
    let gentle = gaussian(&GaussianSpec {
        nx: 512,
        ny: 512,
        dx: 0.5e-6,
        sq_m: 0.3e-6,
        lc_x_m: 4e-6,
        lc_y_m: 4e-6,
        seed: 5,
    })
    .unwrap();
    used.push(check_against_long_trace("gentle Gaussian", &gentle, 60.0, 0.05).model_used);
    // At a looser precision its spot has facets enough to confirm the Beckmann slopes: the facet
    // model answers, with no ray traced.
    let loose = check_against_long_trace("gentle Gaussian, 10 %", &gentle, 60.0, 0.1);
    assert_eq!(loose.model_used, ModelUsed::Facet, "{}", loose.model_reason);
    assert_eq!(loose.rays, 0);
    // Nanometre roughness: flat to the wave.
    let polished = gaussian(&GaussianSpec {
        sq_m: 2e-9,
        ..GaussianSpec {
            nx: 128,
            ny: 128,
            dx: 0.5e-6,
            sq_m: 0.0,
            lc_x_m: 4e-6,
            lc_y_m: 4e-6,
            seed: 6,
        }
    })
    .unwrap();
    let answer = check_against_long_trace("polished", &polished, 60.0, 0.05);
    assert_eq!(
        answer.model_used,
        ModelUsed::Fresnel,
        "{}",
        answer.model_reason
    );
    assert_eq!(answer.rays, 0);
    // The rough grade needs the tracer.
    assert_eq!(used[2], ModelUsed::Trace);
}

#[test]
fn the_bundled_example_needs_the_coherent_part_of_eq_3() {
    // Synthetic JET+ over the x50 objective's field (the app's example, 640 x 512 at twice the
    // step): sigma / lambda below 0.2, the geometric tracer's verdict invalid.
    let x50 = objective("x50").with_points_across(640);
    let map = paper(PaperGrade::JetPlus, &x50, 640, 512, 1)
        .unwrap()
        .levelled()
        .unwrap();
    let answer = check_against_long_trace("JET+ x50 field", &map, 75.0, 0.01);
    assert_eq!(
        answer.model_used,
        ModelUsed::CoherentPlusTrace,
        "{}",
        answer.model_reason
    );
    let split = answer.coherent.unwrap();
    assert!((0.05..1.0).contains(&split.rayleigh_exponent), "{split:?}");
    assert!(split.coherent_gloss > split.incoherent_gloss);
    assert!((split.coherent_gloss + split.incoherent_gloss - answer.gloss).abs() < 1e-15);
}

#[test]
fn a_looser_precision_traces_fewer_rays() {
    let map = paper(PaperGrade::QMinus, &objective("x50"), 256, 256, 2)
        .unwrap()
        .levelled()
        .unwrap();
    let config = config_for(&map, 75.0);
    let tight = auto(&map, &config, 0.02);
    let loose = auto(&map, &config, 0.1);
    assert_eq!(tight.model_used, ModelUsed::Trace);
    assert!(loose.rays < tight.rays, "{} vs {}", loose.rays, tight.rays);
    assert!(tight.precision_reached.unwrap() <= 0.02);
    assert!(loose.precision_reached.unwrap() <= 0.1);
}

#[test]
fn a_flat_map_is_fresnel_exactly_and_named_models_answer_as_asked() {
    let flat = HeightMap::new(64, 64, 1e-6, 1e-6, vec![3e-6; 64 * 64]).unwrap();
    let config = config_for(&flat, 75.0);
    let answer = auto(&flat, &config, 0.001);
    assert_eq!(answer.model_used, ModelUsed::Fresnel);
    assert_eq!(answer.rays, 0);
    let fresnel = gonio::optics::fresnel_unpolarised(75f64.to_radians().cos(), 1.5);
    assert!((answer.gloss - fresnel).abs() < 1e-15);
    let rough = paper(PaperGrade::Coated, &objective("x50"), 128, 128, 3)
        .unwrap()
        .levelled()
        .unwrap();
    let config = config_for(&rough, 75.0);
    for (choice, used) in [
        (ModelChoice::Trace, ModelUsed::Trace),
        (ModelChoice::Facet, ModelUsed::Facet),
        (ModelChoice::Fresnel, ModelUsed::Fresnel),
    ] {
        let answer = answer_gloss(
            &rough,
            None,
            &config,
            &ModelRequest::of(choice),
            &AtomicBool::new(false),
            &mut |_| {},
        )
        .unwrap();
        assert_eq!(answer.model_used, used);
        assert_eq!(
            answer.rays,
            if choice == ModelChoice::Trace {
                50_000
            } else {
                0
            }
        );
    }
    // Absurd precisions are refused with a clear error.
    for precision in [0.0, -1.0, f64::NAN, 2.0] {
        let request = ModelRequest {
            precision,
            ..ModelRequest::of(ModelChoice::Auto)
        };
        let error = answer_gloss(
            &rough,
            None,
            &config,
            &request,
            &AtomicBool::new(false),
            &mut |_| {},
        )
        .unwrap_err();
        assert!(error.to_string().contains("precision"), "{error}");
    }
}
