//! The desktop app driven as a user would, with egui_kittest (no GPU needed: the 3D view shows its
//! placeholder without a wgpu renderer).

use crate::common::{harness, settle};
use eframe::egui::accesskit::Role;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use gonio::app::controls::LAMP_POLAR_LABEL;
use gonio::app::notifications::Level;
use gonio::app::GonioApp;

/// The viewing angle of the indicatrix's highest value (the first one on a tie).
fn peak_angle(points: &[f64], angles: &[f64]) -> f64 {
    let (index, _) = points
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |best, (i, &v)| {
            if v > best.1 {
                (i, v)
            } else {
                best
            }
        });
    angles[index]
}

#[test]
fn starts_traced_and_moving_the_lamp_slider_retraces() {
    let mut harness = harness();
    let before = harness.state().surfaces()[0]
        .result
        .clone()
        .expect("the start-up trace arrived");
    assert!(before.complete);
    assert_eq!(before.rays, 8192);
    // The peak of a smooth coated sheet sits at the specular angle (75 deg).
    assert!((peak_angle(&before.indicatrix, &before.view_angles_deg) - 75.0).abs() <= 3.0);
    let generation = harness.state().generation();

    harness
        .get_by_role_and_label(Role::Slider, LAMP_POLAR_LABEL)
        .set_value_accesskit(40.0);
    harness.run_steps(2);
    assert_eq!(harness.state().scene().lamp_theta_deg, 40.0);
    assert!(
        harness.state().generation() > generation,
        "moving the slider sent a new trace request"
    );
    settle(&mut harness);
    let after = harness.state().surfaces()[0].result.clone().unwrap();
    assert!(after.complete);
    assert!((after.theta_deg - 40.0).abs() < 1e-9);
    assert_ne!(after.indicatrix, before.indicatrix, "the plot data changed");
    assert!((peak_angle(&after.indicatrix, &after.view_angles_deg) - 40.0).abs() <= 3.0);
}

#[test]
fn loads_a_sample_file_and_a_measured_curve() {
    let mut harness = harness();
    let sample = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/al3d/al3d-1.al3d");
    harness.state_mut().open_surface(sample);
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("measured-jet.csv");
    std::fs::write(&csv, "angle_deg,value\n70,0.2\n75,1.0\n80,0.3\n").unwrap();
    harness.state_mut().open_curve(&csv);
    settle(&mut harness);

    // Listed in the surfaces panel (and named in the "loaded" notification).
    assert!(harness.query_all_by_label_contains("al3d-1.al3d").count() >= 1);
    harness.get_by_label("measured-jet.csv (3 points)");
    let app = harness.state();
    assert_eq!(app.surfaces().len(), 2);
    let alicona = &app.surfaces()[1];
    let loaded = alicona.loaded().expect("the Alicona sample loaded");
    assert_eq!((loaded.map.nx(), loaded.map.ny()), (200, 296));
    assert!(!loaded.synthetic);
    assert!(
        alicona.result.as_ref().is_some_and(|r| r.complete),
        "the sample was traced too"
    );
    assert_eq!(app.curves()[0].curve.as_ref().unwrap().max_value(), 1.0);
}

#[test]
fn a_file_of_several_curves_lets_the_user_pick_the_column() {
    let mut harness = harness();
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/measured/tab-columns.txt"
    );
    let id = harness.state_mut().open_curve(path);
    settle(&mut harness);
    let slot = &harness.state().curves()[0];
    let names: Vec<&str> = slot.choices.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["JET+", "C", "Q-"]);
    assert_eq!(slot.curve.as_ref().unwrap().name, "JET+");
    assert!(notified(&harness, Level::Info)
        .iter()
        .any(|t| t.contains("column JET+ of 3")));
    // The column choice is a combo box beside the curve, showing the first column.
    harness
        .query_all_by_role(Role::ComboBox)
        .find(|n| n.value().as_deref() == Some("JET+"))
        .expect("the column's combo box")
        .click();
    harness.run_steps(2);
    harness.get_by_label("Q-").click();
    harness.run_steps(2);
    let slot = &harness.state().curves()[0];
    assert_eq!(slot.curve.as_ref().unwrap().name, "Q-");
    assert_eq!(slot.curve.as_ref().unwrap().points.len(), 3);
    assert_eq!(
        harness.state().scene().curves[0].column.as_deref(),
        Some("Q-")
    );
    assert!(harness.state_mut().choose_curve_column(id, "C"));
    assert!(!harness.state_mut().choose_curve_column(id, "nothing"));
    let curve = harness.state().curves()[0].curve.clone().unwrap();
    assert_eq!(
        curve.points,
        vec![[60.0, 0.2], [70.0, 0.4], [75.0, 0.55], [80.0, 0.45]]
    );
    assert_eq!(
        harness.state().scene().curves[0].column.as_deref(),
        Some("C")
    );
}

#[test]
fn a_corrupt_file_shows_an_error_and_the_app_keeps_working() {
    let mut harness = harness();
    let dir = tempfile::tempdir().unwrap();
    let sample = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/al3d/al3d-1.al3d"
    ))
    .unwrap();
    let truncated = dir.path().join("truncated.al3d");
    std::fs::write(&truncated, &sample[..4000]).unwrap();
    harness.state_mut().open_surface(&truncated);
    let bad_csv = dir.path().join("bad.csv");
    std::fs::write(&bad_csv, "angle_deg,value\n10,1\nnot,numbers\n").unwrap();
    harness.state_mut().open_curve(&bad_csv);
    settle(&mut harness);

    let errors: Vec<String> = harness
        .state()
        .notifications()
        .iter()
        .filter(|n| n.level == Level::Error)
        .map(|n| n.text.clone())
        .collect();
    assert_eq!(errors.len(), 2, "{errors:?}");
    assert!(errors[0].contains("truncated.al3d"));
    harness.get_by_label_contains("cannot load truncated.al3d");
    harness.get_by_label_contains("line 3");
    // The readouts say the surface did not load instead of waiting for it.
    harness.get_by_label_contains("not loaded: ");
    assert!(!harness.state().is_busy());

    // Still working: the lamp slider retraces the good surface.
    let generation = harness.state().generation();
    harness
        .get_by_role_and_label(Role::Slider, LAMP_POLAR_LABEL)
        .set_value_accesskit(60.0);
    settle(&mut harness);
    assert!(harness.state().generation() > generation);
    let result = harness.state().surfaces()[0].result.clone().unwrap();
    assert!(result.complete && (result.theta_deg - 60.0).abs() < 1e-9);
}

/// The texts of the notifications of `level` posted so far.
fn notified(harness: &Harness<'static, GonioApp>, level: Level) -> Vec<String> {
    harness
        .state()
        .notifications()
        .iter()
        .filter(|n| n.level == level)
        .map(|n| n.text.clone())
        .collect()
}

#[test]
fn saving_exporting_and_opening_files_runs_off_the_ui_thread_with_notifications() {
    let mut harness = harness();
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("scene.json");
    let csv_path = dir.path().join("indicatrix.csv");
    harness.state_mut().scene_mut().lamp_theta_deg = 62.0;
    settle(&mut harness);
    harness.state_mut().save_scene(&scene_path).unwrap();
    harness.state_mut().export_indicatrix(&csv_path).unwrap();
    // Queued, not written by the calls themselves: the app is busy until the file thread answers.
    assert!(harness.state().is_busy());
    settle(&mut harness);

    // Both files are complete, and no temporary is left next to them.
    let text = std::fs::read_to_string(&scene_path).unwrap();
    let (saved, _) = gonio::app::state::parse_scene_file(&text).unwrap();
    assert_eq!(saved.lamp_theta_deg, 62.0);
    let csv = std::fs::read_to_string(&csv_path).unwrap();
    let result = harness.state().surfaces()[0].result.clone().unwrap();
    assert_eq!(csv.lines().count(), 1 + result.view_angles_deg.len());
    assert!(csv.starts_with("angle_deg,JET+ x50 (synthetic) total"));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    let infos = notified(&harness, Level::Info);
    assert!(
        infos.iter().any(|t| t.starts_with("saved scene")),
        "{infos:?}"
    );
    assert!(infos.iter().any(|t| t.starts_with("exported")), "{infos:?}");

    // Opening the scene applies it once the file thread has read it.
    harness.state_mut().scene_mut().lamp_theta_deg = 30.0;
    settle(&mut harness);
    harness.state_mut().open_scene(&scene_path);
    assert_eq!(harness.state().scene().lamp_theta_deg, 30.0);
    settle(&mut harness);
    assert_eq!(harness.state().scene().lamp_theta_deg, 62.0);
    let result = harness.state().surfaces()[0].result.clone().unwrap();
    assert!(result.complete && (result.theta_deg - 62.0).abs() < 1e-9);
    assert!(notified(&harness, Level::Info)
        .iter()
        .any(|t| t.starts_with("opened scene")));

    // A missing scene and a folder that does not exist are errors on screen; the scene stays.
    harness
        .state_mut()
        .open_scene(&dir.path().join("missing.json"));
    harness
        .state_mut()
        .save_scene(&dir.path().join("no-such-folder/scene.json"))
        .unwrap();
    settle(&mut harness);
    let errors = notified(&harness, Level::Error);
    assert_eq!(errors.len(), 2, "{errors:?}");
    assert!(errors[0].contains("cannot open scene") && errors[0].contains("missing.json"));
    assert!(errors[1].contains("cannot save the scene") && errors[1].contains("no-such-folder"));
    harness.get_by_label_contains("cannot open scene");
    assert_eq!(harness.state().scene().lamp_theta_deg, 62.0);
}

#[test]
fn the_brdf_of_the_exit_hemisphere_is_exported_as_csv() {
    let mut harness = harness();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("brdf.csv");
    harness.state_mut().scene_mut().lamp_phi_deg = 20.0;
    settle(&mut harness);
    harness.state_mut().export_brdf(&path).unwrap();
    settle(&mut harness);
    let result = harness.state().surfaces()[0].result.clone().unwrap();
    let map = result.hemisphere.clone().unwrap();
    let mut reader = csv::Reader::from_path(&path).unwrap();
    assert_eq!(
        reader.headers().unwrap().iter().collect::<Vec<_>>(),
        [
            "theta_i_deg",
            "phi_i_deg",
            "theta_o_deg",
            "phi_o_deg",
            "brdf_per_sr",
            "solid_angle_sr",
            "standard_error"
        ]
    );
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), map.energy.len());
    let number = |row: &csv::StringRecord, k: usize| row[k].parse::<f64>().unwrap();
    assert!(rows
        .iter()
        .all(|r| number(r, 0) == result.theta_deg && number(r, 1) == 20.0));
    // The hemisphere's energy is the trace's reflectance: the BRDF holds it.
    let held: f64 = rows
        .iter()
        .map(|r| number(r, 4) * number(r, 2).to_radians().cos() * number(r, 5))
        .sum();
    assert!(
        (held - result.reflectance).abs() < 1e-9,
        "{held} vs {}",
        result.reflectance
    );
    assert!(notified(&harness, Level::Info)
        .iter()
        .any(|t| t.starts_with("exported the BRDF")));
}

#[test]
fn a_lamp_spot_larger_than_the_map_is_explained() {
    // The test scene is a 128 x 128 synthetic x50 grade (20 x 20 µm) under the paper's x50 lamp (25 µm
    // at 75°: a 193 x 50 µm spot), so most of the light misses the map and the readouts say so.
    let mut harness = harness();
    let missed = harness.state().surfaces()[0]
        .result
        .as_ref()
        .map(|r| r.missed_fraction)
        .unwrap_or(0.0);
    assert!(missed > 0.1, "the test scene should lose light: {missed}");
    harness.get_by_label_contains("of the lamp's rays miss the map");
    // A 2 µm lamp (a 15 x 4 µm spot) lands entirely on the map: the warning goes away.
    harness.state_mut().scene_mut().lamp_radius_um = 2.0;
    settle(&mut harness);
    let result = harness.state().surfaces()[0].result.clone().unwrap();
    assert!(
        result.missed_fraction < 0.02,
        "a 2 µm lamp lands on the map: {}",
        result.missed_fraction
    );
    assert!(harness
        .query_by_label_contains("of the lamp's rays miss the map")
        .is_none());
}
