//! The study windows: a grade study run from the window in the background, shown as the paper's
//! tables; the representative surface of the selected surface, cancelled when the geometry
//! changes under it.

use crate::common::{harness, settle, WAIT};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use gonio::app::controls::LAMP_POLAR_LABEL;
use gonio::app::representative_view::SHOW_WINDOW_LABEL;
use gonio::app::GonioApp;
use gonio::formats::write_x3p;
use gonio::surface::synthesis::{gaussian, GaussianSpec};
use std::path::Path;
use std::time::Instant;

fn open_studies_item(harness: &mut Harness<'static, GonioApp>, item: &str) {
    harness.get_by_label("Studies").click();
    harness.run_steps(2);
    harness.get_by_label(item).click();
    harness.run_steps(2);
}

/// Two grades, one objective, two small maps each, and their measured maxima.
fn write_folder_study(dir: &Path) {
    for (g, (grade, sq)) in [("JET+", 0.01e-6), ("Q-", 0.15e-6)].into_iter().enumerate() {
        let folder = dir.join(grade).join("x50");
        std::fs::create_dir_all(&folder).unwrap();
        for k in 0..2u64 {
            let map = gaussian(&GaussianSpec {
                nx: 64,
                ny: 64,
                dx: 0.5e-6,
                sq_m: sq,
                lc_x_m: 2e-6,
                lc_y_m: 2e-6,
                seed: 10 * g as u64 + k,
            })
            .unwrap();
            write_x3p(&map, &folder.join(format!("{k}.x3p"))).unwrap();
        }
    }
    std::fs::write(
        dir.join("measured.csv"),
        "grade,max_indicatrix\nJET+,1\nQ-,0.02\n",
    )
    .unwrap();
}

fn wait_for(harness: &mut Harness<'static, GonioApp>, done: impl Fn(&mut GonioApp) -> bool) {
    let start = Instant::now();
    while !done(harness.state_mut()) {
        assert!(start.elapsed() < WAIT, "the study did not finish");
        harness.step();
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    harness.run_steps(3);
}

/// Runs the study at `path` from the Grade study window: it starts in the background (running,
/// or already done), and its report is returned once it is done.
fn run_in_window(
    harness: &mut Harness<'static, GonioApp>,
    path: &Path,
) -> std::sync::Arc<gonio::study::grade_study::StudyReport> {
    harness.state_mut().study_view_mut().path_text = path.display().to_string();
    harness.run_steps(2);
    harness.get_by_label("Run").click();
    harness.run_steps(1);
    assert!(
        harness.state_mut().study_view_mut().is_running()
            || harness.state_mut().study_view_mut().report.is_some()
    );
    wait_for(harness, |app| !app.study_view_mut().is_running());
    harness
        .state_mut()
        .study_view_mut()
        .report
        .clone()
        .expect("a report")
}

#[test]
fn a_grade_study_runs_in_the_background_and_shows_the_papers_tables() {
    let dir = tempfile::tempdir().unwrap();
    write_folder_study(dir.path());
    let mut harness = harness();
    open_studies_item(&mut harness, "Grade study…");
    harness.get_by_label("Run the demo");
    let report = run_in_window(&mut harness, dir.path());
    let x50 = &report.magnifications[0];
    assert_eq!(x50.ranking_matches, Some(true));
    harness.get_by_label("Table 2: maximum of the indicatrix, normalised");
    harness.get_by_label("Table 3: dispersion of the gloss (std / mean)");
    harness.get_by_label("matches");
    harness.get_by_label(&format!(
        "{:.3}",
        x50.grade("Q-").unwrap().max_indicatrix_normalised
    ));
    harness.get_by_label("Export tables (CSV)…");
    // A folder that is not a study: the error is shown, nothing runs.
    let empty = tempfile::tempdir().unwrap();
    harness.state_mut().study_view_mut().path_text = empty.path().display().to_string();
    harness.run_steps(2);
    harness.get_by_label("Run").click();
    harness.run_steps(2);
    assert!(!harness.state_mut().study_view_mut().is_running());
    let error = harness.state_mut().study_view_mut().error.clone().unwrap();
    assert!(error.contains("no grade folder"), "{error}");
}

/// Measured curves in a manifest: the window adds a table of each grade's curve R² per objective.
#[test]
fn a_study_with_measured_curves_shows_their_agreement() {
    let dir = tempfile::tempdir().unwrap();
    write_folder_study(dir.path());
    for (grade, width) in [("JET+", 2.0), ("Q-", 12.0)] {
        let mut text = String::from("angle_deg,signal\n");
        for t in 50..90 {
            let x = (f64::from(t) - 75.0) / width;
            text.push_str(&format!("{t},{}\n", 800.0 * (-0.5 * x * x).exp()));
        }
        std::fs::write(dir.path().join(format!("{grade}.csv")), text).unwrap();
    }
    let manifest = dir.path().join("study.json");
    std::fs::write(
        &manifest,
        r#"{ "reference_grade": "JET+", "geometry": { "rays": 4096 },
             "grades": [
               { "name": "JET+", "maps": { "x50": "JET+/x50/*.x3p" }, "measured": { "curve": "JET+.csv" } },
               { "name": "Q-", "maps": { "x50": "Q-/x50/*.x3p" }, "measured": { "curve": "Q-.csv" } } ] }"#,
    )
    .unwrap();
    let mut harness = harness();
    open_studies_item(&mut harness, "Grade study…");
    let report = run_in_window(&mut harness, &manifest);
    assert_eq!(report.measured_curves.len(), 2);
    harness.get_by_label("Measured curves: R² of the traced indicatrix (y = x, peak-normalised)");
    let q_minus = report.magnifications[0].grade("Q-").unwrap();
    let r2 = q_minus.measured_curve_agreement.unwrap().r2.unwrap();
    assert!(
        !harness
            .query_all_by_label(&format!("{r2:.3}"))
            .collect::<Vec<_>>()
            .is_empty(),
        "the table shows Q-'s curve R² {r2:.3}"
    );
}

#[test]
fn the_representative_study_is_cancelled_when_the_geometry_changes_and_then_completes() {
    let mut harness = harness();
    open_studies_item(&mut harness, "Representative surface…");
    harness.get_by_label("Run").click();
    harness.run_steps(1);
    assert!(harness.state_mut().representative_view_mut().is_running());
    // Moving the lamp changes the geometry the study was asked for: it stops.
    harness
        .get_by_role_and_label(eframe::egui::accesskit::Role::Slider, LAMP_POLAR_LABEL)
        .set_value_accesskit(60.0);
    harness.run_steps(2);
    assert!(!harness.state_mut().representative_view_mut().is_running());
    harness.get_by_label("cancelled: the surface or the geometry changed");
    settle(&mut harness);
    harness.get_by_label("Run").click();
    harness.run_steps(1);
    wait_for(&mut harness, |app| {
        !app.representative_view_mut().is_running()
    });
    let (_, report) = harness
        .state_mut()
        .representative_view_mut()
        .report()
        .expect("a report");
    assert!((report.theta_deg - 60.0).abs() < 1e-9);
    // The full 128-point map and smaller windows (down to three correlation lengths), at the
    // native step and two coarser ones each.
    assert_eq!(report.windows[0].window_points, 128);
    assert!(
        report.windows.len() >= 6 && report.windows.len() % 3 == 0,
        "{:?}",
        report.windows
    );
    harness.get_by_label("Export chart (PNG)…");

    // A window size picked in the study is drawn on the 3D view's map; picked again, it goes.
    let mut sizes: Vec<f64> = report.windows.iter().map(|r| r.window_size_m).collect();
    sizes.sort_by(|a, b| b.total_cmp(a));
    sizes.dedup();
    let smaller = sizes[1];
    let mut label = gonio::surface::format_length(smaller);
    if report.representative_window_m == Some(smaller) {
        label.push_str(" (representative)");
    }
    assert_eq!(harness.state().window_in_3d_view(), None);
    harness.get_by_label_contains(SHOW_WINDOW_LABEL);
    harness.get_by_label(&label).click();
    harness.run_steps(2);
    assert_eq!(harness.state().window_in_3d_view(), Some(smaller));
    harness.get_by_label(&label).click();
    harness.run_steps(2);
    assert_eq!(harness.state().window_in_3d_view(), None);
}

#[test]
fn the_speed_accuracy_view_marks_the_scene_and_applies_a_point() {
    let mut harness = harness();
    open_studies_item(&mut harness, "Speed vs accuracy…");
    harness.get_by_label("Run").click();
    harness.run_steps(1);
    assert!(harness.state_mut().accuracy_view_mut().is_running());
    // A change of geometry stops it: its chart would describe another scene.
    harness
        .get_by_role_and_label(eframe::egui::accesskit::Role::Slider, LAMP_POLAR_LABEL)
        .set_value_accesskit(60.0);
    harness.run_steps(2);
    assert!(!harness.state_mut().accuracy_view_mut().is_running());
    settle(&mut harness);
    harness.get_by_label("Run").click();
    harness.run_steps(1);
    wait_for(&mut harness, |app| !app.accuracy_view_mut().is_running());
    let (_, report) = harness
        .state_mut()
        .accuracy_view_mut()
        .report()
        .expect("a report");
    let scene_rays = harness.state().scene().rays as u64;
    // The scene's own ray count is one of the tracer's points, and marked.
    assert!(report
        .points
        .iter()
        .any(|p| p.method == "trace" && p.rays == scene_rays));
    harness.get_by_label("trace (current)");
    assert!(report.points.iter().any(|p| p.pareto));
    // Applying the single-scattering point sets the bounce limit and its rays.
    harness.get_by_label("Apply limit 1").click();
    harness.run_steps(2);
    assert_eq!(harness.state().scene().max_bounces, 1);
    assert_eq!(harness.state().scene().rays, 50_000);
    harness.get_by_label("Apply 1000 rays").click();
    harness.run_steps(2);
    assert_eq!(harness.state().scene().rays, 1000);
}

#[test]
fn where_methods_fail_runs_the_sweeps_in_the_background_and_charts_each() {
    let mut harness = harness();
    open_studies_item(&mut harness, "Where methods fail…");
    harness.get_by_label("Run").click();
    harness.run_steps(1);
    assert!(harness.state_mut().stability_view_mut().is_running());
    // A change of the scene's wavelength is a change of the sweeps' inputs: the run stops.
    harness.state_mut().scene_mut().wavelength_nm = 600.0;
    harness.run_steps(2);
    assert!(!harness.state_mut().stability_view_mut().is_running());
    harness.get_by_label("cancelled: the surface or the geometry changed");
    harness.get_by_label("Run").click();
    harness.run_steps(1);
    wait_for(&mut harness, |app| !app.stability_view_mut().is_running());
    let (key, report) = harness
        .state_mut()
        .stability_view_mut()
        .report()
        .expect("a report");
    assert_eq!(key.wavelength_nm, 600.0);
    assert!((report.wavelength_m - 600e-9).abs() < 1e-15);
    let names: Vec<&str> = report.sweeps.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "incidence",
            "rms_slope",
            "sigma_over_lambda",
            "spot_over_map",
            "masked_fraction",
            "map_size"
        ]
    );
    // The first sweep is shown with its summary; picking another shows it.
    harness.get_by_label(report.sweeps[0].summary.as_str());
    harness.get_by_value("incidence").click();
    harness.run_steps(2);
    harness.get_by_label("sigma_over_lambda").click();
    harness.run_steps(2);
    assert_eq!(harness.state_mut().stability_view_mut().sweep, 2);
    harness.get_by_label(report.sweeps[2].summary.as_str());
    // Along Sq / lambda, Eq. 3's verdict changes (valid, then marginal, then invalid).
    harness.get_by_label_contains("Eq. 3: valid to marginal");
}
