//! Where methods fail (`gonio stability`): the sweeps show what the physics says. No number is
//! NaN, the energy adds up, each verdict changes where docs/physics.md puts its limit, the facet
//! model's error grows with slope and towards grazing incidence, clipped edges lose light that
//! periodic ones keep, holes let light through as their cells say, tiny maps give numbers or
//! clear errors, and the command writes its JSON, charts and CSV.

use crate::common::gonio;
use gonio::study::stability::{
    stability, StabilityInput, StabilityOptions, StabilityPoint, StabilityReport, Sweep,
    SWEEP_NAMES,
};
use gonio::surface::synthesis::{gaussian, GaussianSpec};
use gonio::surface::HeightMap;
use std::f64::consts::PI;
use std::sync::OnceLock;

/// One quick run on synthetic maps, shared by the tests (a few seconds).
fn report() -> &'static StabilityReport {
    static REPORT: OnceLock<StabilityReport> = OnceLock::new();
    REPORT.get_or_init(|| stability(None, &StabilityOptions::quick(), &mut |_| true).unwrap())
}

fn sweep(name: &str) -> &'static Sweep {
    report()
        .sweeps
        .iter()
        .find(|s| s.name == name)
        .unwrap_or_else(|| panic!("no sweep {name}"))
}

fn series<'a>(sweep: &'a Sweep, name: &str) -> Vec<&'a StabilityPoint> {
    sweep.points.iter().filter(|p| p.series == name).collect()
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let values: Vec<f64> = values.collect();
    assert!(!values.is_empty());
    values.iter().sum::<f64>() / values.len() as f64
}

fn facet_error(p: &StabilityPoint) -> f64 {
    p.errors
        .facet_model
        .unwrap_or_else(|| panic!("no facet error at x = {}", p.x))
}

#[test]
fn every_sweep_runs_and_every_number_is_finite() {
    let report = report();
    let names: Vec<&str> = report.sweeps.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, SWEEP_NAMES);
    for sweep in &report.sweeps {
        assert!(!sweep.points.is_empty(), "{}", sweep.name);
        assert!(!sweep.summary.is_empty() && !sweep.parameter.is_empty());
        for p in &sweep.points {
            let at = format!("{} {} x = {}", sweep.name, p.series, p.x);
            assert!(p.all_finite, "{at}: a number had to be dropped");
            assert!(p.error.is_none(), "{at}: {:?}", p.error);
            let m = &p.methods;
            for value in [m.tracer, m.tracer_standard_error, m.fresnel, m.facet_model]
                .into_iter()
                .chain([m.coherent_plus_trace])
            {
                let value = value.unwrap_or_else(|| panic!("{at}: a method has no value"));
                assert!(value.is_finite() && value >= 0.0, "{at}: {value}");
            }
            let e = p.energy.as_ref().unwrap();
            for value in [
                e.specular_reflectance,
                e.lost_side,
                e.trapped,
                e.through_holes,
                e.absorbed,
                e.missed_fraction,
                e.below_plane_fraction,
                e.multiple_scattering_share,
                e.mean_bounces,
            ] {
                assert!(value.is_finite() && value >= 0.0, "{at}: {value}");
            }
            assert!(p.verdicts.is_some(), "{at}");
        }
    }
    // The JSON holds no NaN (serde_json would write it as null): a method's value is null only
    // where it does not exist.
    let json = serde_json::to_value(report).unwrap();
    for sweep in json["sweeps"].as_array().unwrap() {
        for p in sweep["points"].as_array().unwrap() {
            for key in ["tracer", "fresnel", "facet_model", "coherent_plus_trace"] {
                assert!(p["methods"][key].is_number(), "{}: {key}", sweep["name"]);
            }
            assert!(p["energy"]["total"].is_number());
        }
    }
}

#[test]
fn the_energy_of_every_trace_adds_up_to_one() {
    for sweep in &report().sweeps {
        for p in &sweep.points {
            let e = p.energy.as_ref().unwrap();
            let sum = e.specular_reflectance
                + e.diffuse
                + e.lost_side
                + e.trapped
                + e.through_holes
                + e.absorbed;
            assert!((sum - e.total).abs() < 1e-12);
            // Russian roulette is unbiased: its noise at 50 000 rays is far below 1e-6.
            assert!(
                (e.total - 1.0).abs() < 1e-6,
                "{} {} x = {}: {}",
                sweep.name,
                p.series,
                p.x,
                e.total
            );
        }
    }
}

#[test]
fn the_eq3_verdict_changes_at_g_1_and_g_4() {
    use gonio::optics::ValidityLevel::*;
    let sweep = sweep("sigma_over_lambda");
    let cos = 75f64.to_radians().cos();
    let mut seen = Vec::new();
    for p in &sweep.points {
        // Independently of the engine: g = (4 pi sigma cos theta / lambda)^2 with sigma = x
        // lambda; k tau = 2 pi tau / lambda with tau = 20 sigma (Sdq 0.1).
        let g = (4.0 * PI * p.x * cos).powi(2);
        let k_tau = 2.0 * PI * 20.0 * p.x;
        let mut expected = if g <= 1.0 {
            Valid
        } else if g <= 4.0 {
            Marginal
        } else {
            Invalid
        };
        if k_tau <= 6.0 {
            expected = expected.worst(Marginal);
        }
        let verdict = &p.verdicts.as_ref().unwrap().beckmann_davies;
        assert_eq!(verdict.level, expected, "x = {}, g = {g}", p.x);
        // Eq. 3's value exists only where it applies.
        assert_eq!(p.methods.beckmann_davies.is_some(), expected != Invalid);
        if !seen.contains(&verdict.level) {
            seen.push(verdict.level);
        }
    }
    // Along the sweep: valid where g <= 1, then marginal, then invalid for good.
    assert!(seen.contains(&Valid) && seen.contains(&Marginal) && seen.contains(&Invalid));
    let first_invalid = sweep
        .points
        .iter()
        .position(|p| p.verdicts.as_ref().unwrap().beckmann_davies.level == Invalid)
        .unwrap();
    let last_valid = sweep
        .points
        .iter()
        .rposition(|p| p.verdicts.as_ref().unwrap().beckmann_davies.level == Valid)
        .unwrap();
    assert!(last_valid < first_invalid);
    assert!(sweep.points[last_valid + 1..first_invalid].iter().all(|p| p
        .verdicts
        .as_ref()
        .unwrap()
        .beckmann_davies
        .level
        == Marginal));
    assert!(sweep.points[first_invalid..].iter().all(|p| p
        .verdicts
        .as_ref()
        .unwrap()
        .beckmann_davies
        .level
        == Invalid));
}

#[test]
fn the_geometric_verdict_becomes_valid_at_the_tang_buckius_and_kirchhoff_limits() {
    use gonio::optics::ValidityLevel::*;
    let sweep = sweep("sigma_over_lambda");
    let cos = 75f64.to_radians().cos();
    for p in &sweep.points {
        let x = p.x;
        let tang_buckius = x >= 1.0 && 20.0 * x >= 1.0;
        let kirchhoff = (2.0 * PI * x * cos).powi(2) > 10.0
            && 2.0 * PI * 20.0 * x > 6.0
            && (20.0 * x).powi(2) / x > 2.76;
        let expected = match (tang_buckius, kirchhoff) {
            (true, true) => Valid,
            (false, false) => Invalid,
            _ => Marginal,
        };
        let verdicts = p.verdicts.as_ref().unwrap();
        assert_eq!(verdicts.geometric_tracer.level, expected, "x = {x}");
        // The facet model is geometric optics too, never better than the tracer's verdict.
        assert_eq!(
            verdicts.facet_model.level.worst(expected),
            verdicts.facet_model.level,
            "x = {x}"
        );
    }
    let levels: Vec<_> = sweep
        .points
        .iter()
        .map(|p| p.verdicts.as_ref().unwrap().geometric_tracer.level)
        .collect();
    assert_eq!(levels.first(), Some(&Invalid));
    assert_eq!(levels.last(), Some(&Valid));
    assert!(levels.contains(&Marginal));
}

#[test]
fn the_split_joins_eq3_and_the_tracer() {
    let sweep = sweep("sigma_over_lambda");
    let first = sweep.points.first().unwrap();
    let last = sweep.points.last().unwrap();
    let (eq3, split) = (
        first.methods.beckmann_davies.unwrap(),
        first.methods.coherent_plus_trace.unwrap(),
    );
    // g << 1: the coherent term is nearly all of it.
    assert!((split - eq3).abs() < 0.01 * split, "{split} {eq3}");
    // g >> 1: the split is the tracer.
    let tracer = last.methods.tracer.unwrap();
    assert!((last.methods.coherent_plus_trace.unwrap() - tracer).abs() < 1e-9 * tracer);
    // The tracer alone is far off where the surface is a mirror to the light, and right where
    // it is optically rough; Eq. 3 alone the other way round.
    assert!(first.errors.tracer.unwrap() > 0.5);
    assert!(last.errors.tracer.unwrap() < 1e-6);
    assert!(first.errors.beckmann_davies.unwrap() < 0.01);
    let eq3_errors: Vec<f64> = sweep
        .points
        .iter()
        .filter_map(|p| p.errors.beckmann_davies)
        .collect();
    assert!(
        eq3_errors.windows(2).all(|w| w[1] >= w[0]),
        "{eq3_errors:?}"
    );
    assert!(*eq3_errors.last().unwrap() > 0.5);
}

#[test]
fn the_facet_models_error_grows_with_slope() {
    let sweep = sweep("rms_slope");
    let gentle = mean(sweep.points.iter().filter(|p| p.x <= 0.1).map(facet_error));
    let steep = mean(sweep.points.iter().filter(|p| p.x >= 0.2).map(facet_error));
    assert!(gentle < 0.03, "{gentle}");
    assert!(steep > 3.0 * gentle, "gentle {gentle}, steep {steep}");
    // The share of light reflected more than once grows with the slope.
    let share = |p: &&StabilityPoint| p.energy.as_ref().unwrap().multiple_scattering_share;
    let most_gentle = sweep
        .points
        .iter()
        .filter(|p| p.x <= 0.05)
        .map(|p| share(&p))
        .fold(0.0, f64::max);
    let least_steep = sweep
        .points
        .iter()
        .filter(|p| p.x >= 0.2)
        .map(|p| share(&p))
        .fold(1.0, f64::min);
    assert!(
        least_steep > most_gentle + 0.01,
        "{most_gentle} {least_steep}"
    );
    // The facet verdict is marginal at best once shadowing or multiple scattering matter.
    for p in sweep.points.iter().filter(|p| p.x >= 0.5) {
        assert_ne!(
            p.verdicts.as_ref().unwrap().facet_model.level,
            gonio::optics::ValidityLevel::Valid
        );
    }
}

#[test]
fn the_facet_models_error_grows_towards_grazing_incidence() {
    let sweep = sweep("incidence");
    let low = mean(sweep.points.iter().filter(|p| p.x <= 45.0).map(facet_error));
    let grazing = mean(sweep.points.iter().filter(|p| p.x >= 88.0).map(facet_error));
    assert!(
        grazing > 2.0 * low && grazing > 0.1,
        "low {low}, grazing {grazing}"
    );
    for p in &sweep.points {
        let e = p.energy.as_ref().unwrap();
        // The lamp was placed so that its disk clears the mean plane.
        assert!(
            e.below_plane_fraction < 1e-3,
            "{}: {}",
            p.x,
            e.below_plane_fraction
        );
        assert!(p.warnings.is_empty(), "{}: {:?}", p.x, p.warnings);
    }
    // Near grazing every surface looks smooth to a wave: g = (4 pi sigma cos / lambda)^2 falls
    // below 1 and Eq. 3 becomes valid, while geometric optics becomes doubtful.
    let last = sweep.points.last().unwrap();
    let verdicts = last.verdicts.as_ref().unwrap();
    assert!(verdicts.beckmann_davies.valid);
    assert!(!verdicts.geometric_tracer.valid);
    assert!(
        sweep.points[0]
            .verdicts
            .as_ref()
            .unwrap()
            .geometric_tracer
            .valid
    );
}

#[test]
fn periodic_edges_lose_nothing_and_clipped_ones_more_as_the_spot_grows() {
    let sweep = sweep("spot_over_map");
    let lost = |p: &StabilityPoint| p.energy.as_ref().unwrap().lost_side;
    for p in series(sweep, "periodic") {
        assert!(lost(p) < 1e-12, "{}: {}", p.x, lost(p));
    }
    let clip = series(sweep, "clip");
    assert!(lost(clip[0]) < 0.01);
    assert!(lost(clip.last().unwrap()) > 0.8);
    let beyond: Vec<f64> = clip
        .iter()
        .filter(|p| p.x >= 1.0)
        .map(|p| lost(p))
        .collect();
    assert!(
        beyond.windows(2).all(|w| w[1] > w[0]),
        "lost through the side: {beyond:?}"
    );
    // Clipping biases the gloss (against the periodic trace) more as the spot grows.
    let bias: Vec<f64> = clip
        .iter()
        .filter(|p| p.x >= 1.5)
        .map(|p| p.errors.tracer.unwrap())
        .collect();
    assert!(bias.windows(2).all(|w| w[1] > w[0]), "{bias:?}");
    // Periodic edges keep the gloss of spots the map's size and larger.
    let gloss: Vec<f64> = series(sweep, "periodic")
        .iter()
        .filter(|p| p.x >= 1.0)
        .map(|p| p.methods.tracer.unwrap())
        .collect();
    let (lo, hi) = gloss
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &g| (lo.min(g), hi.max(g)));
    assert!((hi - lo) / lo < 0.15, "{gloss:?}");
}

#[test]
fn holes_let_light_through_as_their_cells_say() {
    let sweep = sweep("masked_fraction");
    let holes = |p: &StabilityPoint| p.energy.as_ref().unwrap().through_holes;
    // A cell with a masked corner is a hole: with scattered points masked at random, a share
    // 1 - (1 - f)^4 of the cells.
    for p in series(sweep, "scattered") {
        let expected = 1.0 - (1.0 - p.x).powi(4);
        assert!((holes(p) - expected).abs() < 0.05, "{}: {}", p.x, holes(p));
    }
    // Clustered holes share their cells: less light falls through for the same share.
    let scattered = series(sweep, "scattered");
    let clustered = series(sweep, "clustered");
    for (s, c) in scattered.iter().zip(&clustered) {
        if s.x > 0.0 && s.x < 0.9 {
            assert!(holes(c) < holes(s), "{}", s.x);
        }
    }
    // Filled maps have no hole, and their gloss is biased: nearest-point plateaus are mirrors.
    for name in ["scattered_filled", "clustered_filled"] {
        let filled = series(sweep, name);
        assert!(filled.iter().all(|p| holes(p) == 0.0));
        assert!(filled.last().unwrap().errors.tracer.unwrap() > 1.0);
    }
    // Errors are against the map without holes, which is each series' first point.
    assert!(scattered[0].errors.tracer.is_none() && scattered[0].reference.is_some());
    assert!(scattered[3].errors.tracer.unwrap() > 0.3);
}

#[test]
fn tiny_maps_give_finite_numbers_or_clear_errors() {
    let sweep = sweep("map_size");
    let sides: Vec<f64> = sweep.points.iter().map(|p| p.x).collect();
    assert_eq!(sides.first(), Some(&2.0));
    assert_eq!(sides.last(), Some(&128.0));
    for p in &sweep.points {
        match &p.error {
            Some(message) => assert!(message.len() > 10, "{message}"),
            None => assert!(p.methods.tracer.is_some_and(f64::is_finite) && p.all_finite),
        }
        assert_eq!(p.surface.as_ref().map(|s| s.nx as f64), Some(p.x));
    }
    // A map smaller than a correlation length is one facet or two: its gloss is far from the
    // large map's.
    assert!(sweep.points[0].errors.tracer.unwrap() > 0.5);
    // A map that cannot be traced at all is refused with a clear error.
    let line = HeightMap::new(5, 1, 1e-6, 1e-6, vec![0.0; 5]).unwrap();
    let input = StabilityInput {
        map: &line,
        name: "line".into(),
    };
    let error = stability(Some(&input), &StabilityOptions::quick(), &mut |_| true).unwrap_err();
    assert!(error.to_string().contains("2 x 2"), "{error}");
}

/// Options small enough to run twice in a test.
fn tiny() -> StabilityOptions {
    StabilityOptions {
        rays: 2_000,
        map_points: 32,
        maps: 1,
        max_map_size: 16,
        ..StabilityOptions::quick()
    }
}

#[test]
fn a_file_runs_the_sweeps_that_can_and_the_seed_fixes_the_numbers() {
    let map = gaussian(&GaussianSpec {
        nx: 40,
        ny: 36,
        dx: 0.5e-6,
        sq_m: 0.2e-6,
        lc_x_m: 2e-6,
        lc_y_m: 2e-6,
        seed: 9,
    })
    .unwrap();
    let input = StabilityInput {
        map: &map,
        name: "sample.x3p".into(),
    };
    let mut calls = 0;
    let first = stability(Some(&input), &tiny(), &mut |_| {
        calls += 1;
        true
    })
    .unwrap();
    assert_eq!(
        calls,
        gonio::study::stability::planned_points(&tiny(), Some(&map))
    );
    assert_eq!(first.file.as_deref(), Some("sample.x3p"));
    for sweep in &first.sweeps {
        assert!(sweep.surface.contains("sample.x3p"), "{}", sweep.surface);
        assert!(sweep.points.iter().all(|p| p.all_finite));
    }
    let sizes = &first.sweeps[5];
    assert_eq!(sizes.points.last().unwrap().x, 16.0);
    let again = stability(Some(&input), &tiny(), &mut |_| true).unwrap();
    for (a, b) in first.sweeps.iter().zip(&again.sweeps) {
        assert_eq!(a.points, b.points, "{}", a.name);
    }
    let other = stability(
        Some(&input),
        &StabilityOptions { seed: 2, ..tiny() },
        &mut |_| true,
    )
    .unwrap();
    assert_ne!(first.sweeps[4].points, other.sweeps[4].points);
}

#[test]
fn the_command_writes_the_json_the_charts_and_the_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("charts");
    let (code, stdout, err) = gonio(&[
        "stability",
        "--quick",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let sweeps = v["sweeps"].as_array().unwrap();
    let names: Vec<&str> = sweeps.iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(names, SWEEP_NAMES);
    for sweep in sweeps {
        for key in ["parameter", "surface", "reference", "summary"] {
            assert!(sweep[key].is_string(), "{key}");
        }
        let point = &sweep["points"][0];
        for key in [
            "x",
            "series",
            "methods",
            "errors",
            "verdicts",
            "energy",
            "all_finite",
            "reference",
        ] {
            assert!(!point[key].is_null() || key == "reference", "{key}");
        }
        for key in [
            "tracer",
            "facet_model",
            "beckmann_davies",
            "fresnel",
            "coherent_plus_trace",
        ] {
            assert!(point["methods"].get(key).is_some(), "{key}");
        }
        for key in ["geometric_tracer", "beckmann_davies", "facet_model"] {
            assert!(point["verdicts"][key]["reason"].is_string(), "{key}");
        }
        let png =
            std::fs::read(out.join(format!("stability-{}.png", sweep["name"].as_str().unwrap())))
                .unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }
    let csv = std::fs::read_to_string(out.join("stability.csv")).unwrap();
    assert!(csv.starts_with("sweep,series,x,"));
    assert_eq!(
        csv.lines().count() - 1,
        sweeps
            .iter()
            .map(|s| s["points"].as_array().unwrap().len())
            .sum::<usize>()
    );
    // Progress never reaches stdout; a bad option is a clear error.
    let (code, _, err) = gonio(&["stability", "--rays", "0", "--quick"]);
    assert_ne!(code, 0);
    assert!(err.contains("rays per point"), "{err}");
}

#[test]
fn a_run_stops_when_its_progress_callback_says_so() {
    let mut seen = 0;
    let error = stability(None, &StabilityOptions::quick(), &mut |done| {
        seen = done;
        done < 3
    })
    .unwrap_err();
    assert!(
        matches!(error, gonio::study::StudyError::Cancelled),
        "{error}"
    );
    // It stops after the sweep under way, not after all six.
    let planned = gonio::study::stability::planned_points(&StabilityOptions::quick(), None);
    assert!(seen < planned, "{seen} of {planned}");
}
