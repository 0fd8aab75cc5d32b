//! Grade studies as one unit (manifest, folder, demo) and the representative surface, on maps
//! written to disk as a user's instrument would leave them.

use gonio::formats::{write_x3p, ReadOptions};
use gonio::study::agreement::r_squared_identity;
use gonio::study::demo::{demo_plan, synthetic_name, DEMO_ROWS, TABLE_ORDER};
use gonio::study::gloss::GlossStudyOptions;
use gonio::study::grade_study::{run_study, StudyReport};
use gonio::study::grades::measured_relative_gloss;
use gonio::study::manifest::{plan_from_folder, plan_from_manifest};
use gonio::study::representative::{representative_study, RepresentativeOptions};
use gonio::study::StudyError;
use gonio::surface::synthesis::{gaussian, GaussianSpec};
use gonio::surface::HeightMap;
use gonio::trace::TraceConfig;
use std::path::Path;

const UM: f64 = 1e-6;

/// A Gaussian map of 96 x 96 points at 0.5 µm with the given Sq (the correlation length 2 µm).
fn map(sq_um: f64, seed: u64) -> HeightMap {
    gaussian(&GaussianSpec {
        nx: 96,
        ny: 96,
        dx: 0.5 * UM,
        sq_m: sq_um * UM,
        lc_x_m: 2.0 * UM,
        lc_y_m: 2.0 * UM,
        seed,
    })
    .unwrap()
}

/// Three grades of increasing roughness, two objectives' folders each ("x50" and "fine"), three
/// maps per folder: `dir/GRADE/OBJECTIVE/k.x3p`.
fn write_study(dir: &Path) {
    for (g, (grade, sq)) in [("smooth", 0.02), ("medium", 0.06), ("rough", 0.2)]
        .into_iter()
        .enumerate()
    {
        for label in ["x50", "fine"] {
            let folder = dir.join(grade).join(label);
            std::fs::create_dir_all(&folder).unwrap();
            for k in 0..3 {
                let seed = 100 * g as u64 + 10 * u64::from(label == "fine") + k;
                write_x3p(&map(sq, seed), &folder.join(format!("{k}.x3p"))).unwrap();
            }
        }
    }
}

fn options() -> GlossStudyOptions {
    GlossStudyOptions {
        config: TraceConfig {
            rays: 4096,
            ..TraceConfig::default()
        },
        ..GlossStudyOptions::default()
    }
}

fn run(plan: &gonio::study::grade_study::StudyPlan) -> Result<StudyReport, StudyError> {
    run_study(plan, &ReadOptions::default(), &|_| true)
}

#[test]
fn a_folder_study_normalises_to_the_reference_and_ranks_by_roughness() {
    let dir = tempfile::tempdir().unwrap();
    write_study(dir.path());
    std::fs::write(
        dir.path().join("measured.csv"),
        "grade,max_indicatrix\nsmooth,0.8\nmedium,0.4\nrough,0.08\n",
    )
    .unwrap();
    let plan = plan_from_folder(dir.path(), Some("smooth"), options()).unwrap();
    assert_eq!(plan.map_count(), 18);
    let report = run(&plan).unwrap();
    assert_eq!(report.grades, ["medium", "rough", "smooth"]);
    // The paper's objective first, then the other label.
    let labels: Vec<&str> = report
        .magnifications
        .iter()
        .map(|m| m.label.as_str())
        .collect();
    assert_eq!(labels, ["x50", "fine"]);
    for m in &report.magnifications {
        let smooth = m.grade("smooth").unwrap();
        let (medium, rough) = (m.grade("medium").unwrap(), m.grade("rough").unwrap());
        assert_eq!(smooth.max_indicatrix_normalised, 1.0);
        assert_eq!(
            rough.max_indicatrix_normalised,
            rough.max_indicatrix_mean / smooth.max_indicatrix_mean
        );
        assert!(smooth.max_indicatrix_mean > medium.max_indicatrix_mean);
        assert!(medium.max_indicatrix_mean > rough.max_indicatrix_mean);
        // Measured values normalised by the reference's 0.8.
        assert!((rough.measured_max_indicatrix_normalised.unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(m.measured_grades, 3);
        assert_eq!(m.ranking_matches, Some(true));
        assert!((m.rank_correlation.unwrap() - 1.0).abs() < 1e-12);
        let pairs: Vec<(f64, f64)> = m
            .grades
            .iter()
            .map(|(_, c)| {
                (
                    c.max_indicatrix_normalised,
                    c.measured_max_indicatrix_normalised.unwrap(),
                )
            })
            .collect();
        assert_eq!(m.r2, r_squared_identity(&pairs));
        // Three maps: a finite interval around the mean, and a dispersion the maps explain.
        let [lo, hi] = rough.gloss_mean_ci95.unwrap();
        assert!(lo < rough.gloss_mean && rough.gloss_mean < hi);
        assert_eq!(rough.count, 3);
        assert!(rough.dispersion > 0.0);
        assert!((0.0..=1.0).contains(&rough.monte_carlo_share));
        assert_eq!(rough.files.len(), 3);
    }
    // A measurement that ranks the rough grade above the medium one is not matched.
    let mut swapped = plan.clone();
    gonio::study::manifest::set_measured(
        &mut swapped,
        &[
            ("smooth".into(), 1.0),
            ("medium".into(), 0.05),
            ("rough".into(), 0.3),
        ],
    )
    .unwrap();
    let report = run(&swapped).unwrap();
    for m in &report.magnifications {
        assert_eq!(m.ranking_matches, Some(false), "{}", m.label);
        assert!(m.r2.unwrap() < 1.0);
    }
}

/// Each map of a study gives the same numbers as `gonio gloss` on it: a grade of the study is the
/// one-grade case of the same code.
#[test]
fn a_manifest_study_traces_each_cell_as_the_gloss_study_does() {
    let dir = tempfile::tempdir().unwrap();
    write_study(dir.path());
    let manifest = dir.path().join("study.json");
    std::fs::write(
        &manifest,
        r#"{
          "reference_grade": "smooth",
          "geometry": { "rays": 4096, "theta_deg": 60 },
          "grades": [
            { "name": "smooth", "maps": { "x50": "smooth/x50/*.x3p" }, "measured": { "max_indicatrix": 1.0 } },
            { "name": "rough", "maps": { "x50": ["rough/x50/0.x3p", "rough/x50/1.x3p"] } }
          ]
        }"#,
    )
    .unwrap();
    let plan = plan_from_manifest(&manifest).unwrap();
    let report = run(&plan).unwrap();
    assert!((report.theta_deg - 60.0).abs() < 1e-9);
    let m = &report.magnifications[0];
    assert_eq!(m.grade("rough").unwrap().count, 2);
    // One measured grade: no R² and no ranking.
    assert_eq!(
        (m.r2, m.ranking_matches, m.measured_grades),
        (None, None, 1)
    );
    let files: Vec<_> = (0..2)
        .map(|k| {
            gonio::formats::load(
                dir.path().join(format!("rough/x50/{k}.x3p")),
                &ReadOptions::default(),
            )
            .unwrap()
            .apply_levelling(gonio::surface::Levelling::Plane)
            .unwrap()
        })
        .collect();
    let mut gloss_options = options();
    gloss_options.config.lamp.theta = 60f64.to_radians();
    let rows = gonio::study::gloss::gloss_study(&files, &gloss_options, |_, _| {}).unwrap();
    let cell = m.grade("rough").unwrap();
    assert_eq!(rows[0].gloss_mean, cell.gloss_mean);
    assert_eq!(rows[0].peak_mean, cell.max_indicatrix_mean);
    assert_eq!(rows[0].lamp_radius_m, cell.lamp_radius_m);
}

/// Measured curves in a manifest: each objective's mean traced indicatrix is compared with the
/// grade's curve (the paper's Fig. 3). A grade's own traced curve in another unit agrees exactly;
/// the same curve read 3 degrees off agrees less and says by how much; the maxima are normalised
/// by the reference's curve.
#[test]
fn measured_curves_are_compared_with_each_objectives_mean_traced_curve() {
    let dir = tempfile::tempdir().unwrap();
    write_study(dir.path());
    let manifest = |measured: [&str; 2]| {
        format!(
            r#"{{
              "reference_grade": "smooth",
              "geometry": {{ "rays": 4096, "theta_deg": 60 }},
              "grades": [
                {{ "name": "smooth", "maps": {{ "x50": "smooth/x50/*.x3p" }}{} }},
                {{ "name": "rough", "maps": {{ "x50": "rough/x50/*.x3p" }}{} }}
              ]
            }}"#,
            measured[0], measured[1]
        )
    };
    let path = dir.path().join("study.json");
    std::fs::write(&path, manifest(["", ""])).unwrap();
    let traced = run(&plan_from_manifest(&path).unwrap()).unwrap();
    let m = &traced.magnifications[0];
    let (smooth, rough) = (m.grade("smooth").unwrap(), m.grade("rough").unwrap());
    assert!(smooth.measured_curve_agreement.is_none());
    // The mean curve is the mean of the maps' curves: its peak is at most the maps' mean peak.
    let peak = |c: &[[f64; 2]]| c.iter().map(|p| p[1]).fold(0.0, f64::max);
    assert!(peak(&smooth.indicatrix_mean) <= smooth.max_indicatrix_mean * (1.0 + 1e-12));
    assert!(peak(&smooth.indicatrix_mean) > 0.5 * smooth.max_indicatrix_mean);
    // The goniometer's curves: the traced mean in millivolts, the rough one read 3 degrees late.
    let write_curve = |name: &str, curve: &[[f64; 2]], shift: f64| {
        let mut text = String::from("angle_deg,signal_mV\n");
        for p in curve.iter().filter(|p| (p[0] + shift).abs() <= 90.0) {
            text.push_str(&format!("{},{:e}\n", p[0] + shift, p[1] * 1000.0));
        }
        std::fs::write(dir.path().join(name), text).unwrap();
    };
    write_curve("smooth.csv", &smooth.indicatrix_mean, 0.0);
    write_curve("rough.csv", &rough.indicatrix_mean, 3.0);
    std::fs::write(
        &path,
        manifest([
            r#", "measured": { "curve": "smooth.csv" }"#,
            r#", "measured": { "curve": "rough.csv" }"#,
        ]),
    )
    .unwrap();
    let report = run(&plan_from_manifest(&path).unwrap()).unwrap();
    assert_eq!(report.measured_curves.len(), 2);
    let m = &report.magnifications[0];
    let (smooth_again, rough_again) = (m.grade("smooth").unwrap(), m.grade("rough").unwrap());
    assert_eq!(smooth_again.indicatrix_mean, smooth.indicatrix_mean);
    let own = smooth_again.measured_curve_agreement.unwrap();
    assert!((own.r2.unwrap() - 1.0).abs() < 1e-9, "{own:?}");
    assert!(
        own.rms_difference < 1e-9 && own.peak_offset_deg.abs() < 1e-9,
        "{own:?}"
    );
    assert!((own.peak_ratio - 1e-3).abs() < 1e-12, "{own:?}");
    let late = rough_again.measured_curve_agreement.unwrap();
    assert!((late.peak_offset_deg + 3.0).abs() < 1e-9, "{late:?}");
    assert!(late.r2.unwrap() < own.r2.unwrap(), "{late:?}");
    // Table 2's measured column: each curve's maximum over the reference curve's.
    let expected = peak(&rough.indicatrix_mean) / peak(&smooth.indicatrix_mean);
    let measured = rough_again.measured_max_indicatrix_normalised.unwrap();
    assert!(
        (measured - expected).abs() < 1e-9 * expected,
        "{measured} {expected}"
    );
    // The CSV has a row of curve R² per grade; the charts include the curves.
    let csv =
        String::from_utf8(gonio::study::study_chart::study_tables_csv(&report).unwrap()).unwrap();
    let row = csv
        .lines()
        .find(|l| l.starts_with("curve_r2,smooth,"))
        .unwrap();
    assert!(row.ends_with(",1.000000"), "{row}");
    let charts = gonio::study::study_chart::study_charts(&report).unwrap();
    assert!(charts
        .iter()
        .any(|(name, png)| *name == "study-curves.png" && png.len() > 1000));
    // Without the reference's curve the others cannot be normalised.
    let message = manifest_error(
        dir.path(),
        &manifest(["", r#", "measured": { "curve": "rough.csv" }"#]),
    );
    assert!(
        message.contains("reference grade \"smooth\" needs a curve"),
        "{message}"
    );
}

fn manifest_error(dir: &Path, text: &str) -> String {
    let manifest = dir.join("bad.json");
    std::fs::write(&manifest, text).unwrap();
    match plan_from_manifest(&manifest) {
        Ok(plan) => match run(&plan) {
            Ok(_) => panic!("accepted: {text}"),
            Err(e) => e.to_string(),
        },
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_manifests_name_the_entry() {
    let dir = tempfile::tempdir().unwrap();
    write_study(dir.path());
    let path = dir.path();
    let message = manifest_error(
        path,
        r#"{"reference_grade": "smooth", "grades": [
            {"name": "smooth", "maps": {"x50": "smooth/x50/*.x3p"}},
            {"name": "rough", "maps": {"x50": "rough/x20/*.x3p"}}]}"#,
    );
    assert!(
        message.contains("rough") && message.contains("matches no file"),
        "{message}"
    );
    let message = manifest_error(
        path,
        r#"{"reference_grade": "smooth", "grades": [
            {"name": "smooth", "maps": {"x50": "smooth/x50/*.x3p"}},
            {"name": "rough", "maps": {"x50": "rough/x50/*.x3p", "fine": "rough/fine/*.x3p"}}]}"#,
    );
    assert!(
        message.contains("\"rough\" has maps at fine") && message.contains("reference"),
        "{message}"
    );
    let message = manifest_error(
        path,
        r#"{"reference_grade": "JET+", "grades": [{"name": "smooth", "maps": {"x50": "smooth/x50/*.x3p"}}]}"#,
    );
    assert!(
        message.contains("\"JET+\" is not among the grades"),
        "{message}"
    );
    let message = manifest_error(
        path,
        r#"{"reference_grade": "smooth", "grades": [{"name": "smooth", "maps": {"x50": "smooth/x50/0.x3p"}}], "colour": 1}"#,
    );
    assert!(message.contains("unknown field"), "{message}");
    let message = manifest_error(
        path,
        r#"{"reference_grade": "smooth", "geometry": {"rays": 0}, "grades": [{"name": "smooth", "maps": {"x50": "smooth/x50/0.x3p"}}]}"#,
    );
    assert!(message.contains("geometry"), "{message}");
    let message = manifest_error(path, "{ not json");
    assert!(message.contains("bad.json"), "{message}");
}

#[test]
fn an_unreadable_map_stops_the_study_or_is_skipped_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    write_study(dir.path());
    let truncate = |name: &str| {
        let broken = dir.path().join(name);
        let bytes = std::fs::read(&broken).unwrap();
        std::fs::write(&broken, &bytes[..bytes.len() / 2]).unwrap();
    };
    truncate("rough/x50/1.x3p");
    let plan = plan_from_folder(dir.path(), Some("smooth"), options()).unwrap();
    let error = run(&plan).unwrap_err().to_string();
    assert!(error.contains("rough/x50/1.x3p"), "{error}");
    let mut lenient = plan.clone();
    lenient.skip_unreadable = true;
    let report = run(&lenient).unwrap();
    assert_eq!(report.skipped.len(), 1);
    assert!(report.skipped[0].file.ends_with("rough/x50/1.x3p"));
    let rough = report.magnifications[0].grade("rough").unwrap();
    assert_eq!(rough.count, 2);
    assert!(rough.files[0].ends_with("0.x3p") && rough.files[1].ends_with("2.x3p"));
    assert_eq!(report.maps_traced, 17);
    // A cell's first map (which would set its lamp) and its last one unreadable too: the lamp
    // comes from the first that reads, and the cell is what its one good map gives alone.
    truncate("medium/fine/0.x3p");
    truncate("medium/fine/2.x3p");
    let report = run(&lenient).unwrap();
    assert_eq!(report.skipped.len(), 3);
    assert_eq!(report.maps_traced, 15);
    let fine = &report.magnifications[1];
    let medium = fine.grade("medium").unwrap();
    assert_eq!(medium.count, 1);
    assert!(
        medium.files[0].ends_with("medium/fine/1.x3p"),
        "{:?}",
        medium.files
    );
    let alone = gonio::study::grade_study::StudyPlan {
        grades: lenient
            .grades
            .iter()
            .map(|g| {
                let mut g = g.clone();
                for cell in &mut g.cells {
                    if g.name == "medium" && cell.label == "fine" {
                        cell.maps.retain(|m| m.name().ends_with("1.x3p"));
                    }
                }
                g
            })
            .collect(),
        ..lenient.clone()
    };
    let alone = run(&alone).unwrap();
    let medium_alone = alone.magnifications[1].grade("medium").unwrap();
    assert_eq!(medium.gloss_mean, medium_alone.gloss_mean);
    assert_eq!(medium.lamp_radius_m, medium_alone.lamp_radius_m);
}

/// The demonstration carries the paper's published goniometer column as its measured values, under
/// synthetic grade names; its R² is the identity-line R² of what it traced against that column.
#[test]
fn the_demo_carries_the_published_column_and_scores_against_it() {
    let mut options = GlossStudyOptions::default();
    options.config.rays = 5000;
    let mut plan = demo_plan(1, DEMO_ROWS, options);
    assert!(plan.synthetic);
    assert_eq!(plan.map_count(), 25);
    // One objective keeps the test short; the demo itself runs all five.
    for grade in &mut plan.grades {
        grade.cells.retain(|c| c.label == "x50");
    }
    let report = run(&plan).unwrap();
    assert!(report.synthetic);
    assert!(report
        .measured_source
        .as_deref()
        .unwrap()
        .contains("Vernhes et al. 2008"));
    for (grade, (name, measured)) in TABLE_ORDER.iter().zip(&report.measured) {
        assert_eq!(*name, synthetic_name(*grade));
        assert!(name.contains("synthetic"));
        assert_eq!(*measured, Some(measured_relative_gloss(*grade)));
    }
    let x50 = &report.magnifications[0];
    let pairs: Vec<(f64, f64)> = x50
        .grades
        .iter()
        .map(|(_, c)| {
            (
                c.max_indicatrix_normalised,
                c.measured_max_indicatrix_normalised.unwrap(),
            )
        })
        .collect();
    assert_eq!(x50.r2, r_squared_identity(&pairs));
    // The paper's lamp (25 µm) fits the demo's field at x50.
    assert_eq!(
        x50.grade(&synthetic_name(TABLE_ORDER[4]))
            .unwrap()
            .lamp_radius_m,
        25e-6
    );
}

/// On Gaussian maps of equal slopes (Sq / Lc fixed), a surface twice as coarse needs a window twice
/// as large: over windows many correlation lengths across (8 and more here), the dispersion falls
/// about as Lc / window, so doubling Lc doubles it at every size, and a tolerance set between two
/// sizes' dispersions of the fine surface is met by the coarse one at twice the size. Both surfaces
/// are sampled at 4 points per Lc or more: under-resolved, the fine one would lose slopes to the
/// triangulation and stop being the coarse one scaled.
#[test]
fn the_representative_window_grows_with_the_correlation_length() {
    let surface = |lc_um: f64, seed: u64| {
        gaussian(&GaussianSpec {
            nx: 512,
            ny: 512,
            dx: 0.5 * UM,
            sq_m: 0.05 * lc_um * UM,
            lc_x_m: lc_um * UM,
            lc_y_m: lc_um * UM,
            seed,
        })
        .unwrap()
    };
    let options = RepresentativeOptions {
        config: TraceConfig {
            rays: 20_000,
            lamp: gonio::trace::Lamp {
                theta: 20f64.to_radians(),
                ..Default::default()
            },
            receptor: gonio::trace::Receptor {
                aperture: 5f64.to_radians(),
                ..Default::default()
            },
            ..TraceConfig::default()
        },
        tolerance: 0.05,
        decimations: vec![1],
        min_correlation_lengths: 0.0,
        max_windows: 64,
        ..RepresentativeOptions::default()
    };
    let study = |lc_um: f64| {
        let maps = [surface(lc_um, 1), surface(lc_um, 2), surface(lc_um, 3)];
        representative_study(&maps, &options, &|_, _| true).unwrap()
    };
    let fine = study(2.0);
    let coarse = study(4.0);
    let row = |report: &gonio::study::representative::RepresentativeReport, points| {
        report
            .windows
            .iter()
            .find(|r| r.window_points == points)
            .unwrap()
            .clone()
    };
    // Windows of 64 and 128 points (32 and 64 µm: 8 and 16 correlation lengths of the coarse
    // surface), 64 and 48 of them: each dispersion is known to 9 % and 10 % (1 / √(2 (n - 1))), so
    // a ratio of 2 lies within 1.4 .. 2.8 by more than two standard errors of the ratio.
    for points in [64, 128] {
        let ratio = row(&coarse, points).gloss_dispersion / row(&fine, points).gloss_dispersion;
        assert!(
            (1.4..2.8).contains(&ratio),
            "window {points}: ratio {ratio}"
        );
    }
    let d32 = row(&fine, 64).gloss_dispersion;
    let d64 = row(&fine, 128).gloss_dispersion;
    assert!(d32 > 1.5 * d64, "{d32} {d64}");
    let tolerance = (d32 * d64).sqrt();
    let window = |report: &gonio::study::representative::RepresentativeReport| {
        gonio::study::representative::representative_window(&report.windows, tolerance)
    };
    assert_eq!(window(&fine), Some(64.0 * UM), "{:?}", fine.windows);
    assert_eq!(window(&coarse), Some(128.0 * UM), "{:?}", coarse.windows);
    // The Monte-Carlo part is reported apart, below the surfaces' own at these sizes.
    let small = row(&fine, 128);
    assert!(
        small.monte_carlo_dispersion < 0.5 * small.gloss_dispersion,
        "{small:?}"
    );
}
