//! The app's comparison and 3D features driven as a user would (egui_kittest, no GPU needed): the
//! polar plot, normalisation to a reference grade with the Table 2 peaks, the ACF/PSD plots, ray
//! paths and the exit hemisphere, dragging the lamp handle, and the load progress bar.

use crate::common::{harness, settle, WAIT};
use eframe::egui;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use gonio::app::loader::{LoadProgress, LoadStage};
use gonio::app::normalise::PeakInputs;
use gonio::app::plots::{ENERGY_HEADING, POLAR_LABEL, REFERENCE_LABEL};
use gonio::app::state::{Normalisation, SurfaceSource};
use gonio::app::surface_panel::{load_progress_ui, ACF_HEADING, PSD_HEADING};
use gonio::app::view3d::{HEMISPHERE_LABEL, RAY_PATHS_LABEL};
use gonio::app::GonioApp;
use gonio::surface::synthesis::PaperGrade;
use std::time::Duration;

fn rough_grade() -> SurfaceSource {
    SurfaceSource::Synthetic {
        grade: PaperGrade::QMinus,
        magnification: 3,
        nx: 128,
        ny: 128,
        seed: 1,
    }
}

#[test]
fn normalising_to_a_reference_grade_gives_the_papers_table_2() {
    let mut harness = harness();
    harness.state_mut().add_synthetic(rough_grade());
    let dir = tempfile::tempdir().unwrap();
    let jet = dir.path().join("jet.csv");
    std::fs::write(&jet, "angle_deg,value\n70,20\n75,80\n80,10\n").unwrap();
    let rough = dir.path().join("q-.csv");
    std::fs::write(&rough, "angle_deg,value\n70,6\n75,24\n80,9\n").unwrap();
    let jet_curve = harness.state_mut().open_curve(&jet);
    let rough_curve = harness.state_mut().open_curve(&rough);
    harness.state_mut().associate_curve(jet_curve, Some(0));
    harness.state_mut().associate_curve(rough_curve, Some(1));
    settle(&mut harness);

    harness.get_by_label(REFERENCE_LABEL).click();
    harness.run_steps(2);
    assert_eq!(
        harness.state().view().normalisation,
        Normalisation::Reference
    );
    harness.state_mut().set_reference(0);
    harness.run_steps(2);

    let app = harness.state();
    let shown = |s: &gonio::app::SurfaceSlot| s.entry.visible;
    let peaks = PeakInputs::from_slots(app.surfaces(), app.curves(), &shown);
    assert_eq!(peaks.reference(), Some(0));
    let table = peaks.table();
    assert_eq!(table.len(), 2);
    // The reference reads 1.00 in both columns: the normalisation's definition, kept as a guard.
    assert!((table[0].simulated.unwrap() - 1.0).abs() < 1e-12);
    assert!((table[0].measured.unwrap() - 1.0).abs() < 1e-12);
    // The rougher grade's row is its simulated peak over the reference's, the peaks being the
    // maxima of the two traced indicatrices (the definition again, checked against the traces
    // themselves), and the measured peaks' ratio (24 / 80).
    let peak = |i: usize| {
        let result = app.surfaces()[i].result.as_ref().unwrap();
        let value = result.indicatrix.iter().copied().fold(f64::MIN, f64::max);
        (value, result.rays as f64)
    };
    let ((reference, rays), (rough, rough_rays)) = (peak(0), peak(1));
    let rough_simulated = table[1].simulated.unwrap();
    assert!(
        (rough_simulated - rough / reference).abs() < 1e-12,
        "{rough_simulated} vs {rough} / {reference}"
    );
    assert!((table[1].measured.unwrap() - 0.3).abs() < 1e-12);
    // The physics: the rougher grade is less glossy, by more than chance. A cone value p is the
    // mean over N rays of weights of at most 1 (Fresnel), so its standard error is at most
    // sqrt(p / N); the ratio's relative error is the two relative errors in quadrature, and the
    // ratio must lie more than 4 of those below 1.
    let relative_error = ((1.0 / (reference * rays)) + (1.0 / (rough * rough_rays))).sqrt();
    assert!(
        1.0 - rough_simulated > 4.0 * relative_error * rough_simulated,
        "{rough_simulated} +- {}",
        relative_error * rough_simulated
    );
    // The table is on screen.
    harness.get_by_label("JET+ x50 (synthetic) (reference)");
    assert!(harness.query_all_by_label("1.00").count() >= 2);
    harness.get_by_label("0.30");
    harness.get_by_label(&format!("{rough_simulated:.2}"));
}

#[test]
fn the_polar_toggle_is_remembered() {
    let mut harness = harness();
    assert!(!harness.state().view().polar);
    harness.get_by_label(POLAR_LABEL).click();
    harness.run_steps(2);
    assert!(harness.state().view().polar);
    harness.get_by_label("Cartesian").click();
    harness.run_steps(2);
    assert!(!harness.state().view().polar);
}

#[test]
fn the_surface_panel_shows_acf_and_psd_computed_at_load() {
    let harness = harness();
    harness.get_by_label(ACF_HEADING);
    harness.get_by_label(PSD_HEADING);
    let app = harness.state();
    let loaded = app.surfaces()[0].loaded().unwrap();
    let spectra = loaded.spectra.as_ref().expect("ACF and PSD were computed");
    let acf_x = spectra.acf_x.as_ref().unwrap();
    assert_eq!(acf_x.points[0][1], 1.0);
    // The marked correlation length is the roughness table's Lc x.
    let lc_x = loaded.roughness.as_ref().unwrap().parameters.lc_x_m * 1e6;
    assert!((acf_x.correlation_length_um.unwrap() - lc_x).abs() < 1e-9);
    assert!(spectra.psd_log.len() > 10);
}

#[test]
fn ray_paths_and_the_exit_hemisphere_come_from_the_worker() {
    let mut harness = harness();
    assert!(harness.state().surfaces()[0].paths.is_none());
    harness.get_by_label(RAY_PATHS_LABEL).click();
    harness.run_steps(1);
    harness.get_by_label(HEMISPHERE_LABEL).click();
    harness.run_steps(1);
    settle(&mut harness);
    let app = harness.state();
    let slot = &app.surfaces()[0];
    let paths = slot.paths.as_ref().expect("the worker sent ray paths");
    assert_eq!(paths.len(), app.view().ray_path_count);
    assert!(paths.iter().any(|p| p.bounces() >= 1));
    let result = slot.result.as_ref().unwrap();
    let hemisphere = result
        .hemisphere
        .as_ref()
        .expect("the hemisphere receptor was on");
    let total: f64 = hemisphere.energy.iter().sum();
    // Every escaped ray is binned once: the dome holds the whole reflectance.
    assert!(
        total > 0.0 && (total - result.reflectance).abs() < 1e-12,
        "{total} vs {}",
        result.reflectance
    );
}

#[test]
fn toggling_ray_paths_or_the_hemisphere_keeps_the_trace() {
    let mut harness = harness();
    let generation = harness.state().generation();
    let before = harness.state().surfaces()[0].result.clone().unwrap();
    assert!(before.complete);
    assert!(
        before.hemisphere.is_some(),
        "the hemisphere is tallied by every trace"
    );

    harness.get_by_label(RAY_PATHS_LABEL).click();
    harness.run_steps(2);
    assert!(harness.state().view().show_ray_paths);
    assert_eq!(
        harness.state().generation(),
        generation,
        "switching the paths on sent no trace request"
    );
    settle(&mut harness);
    let app = harness.state();
    let slot = &app.surfaces()[0];
    let paths = slot.paths.as_ref().expect("the paths arrived on their own");
    assert_eq!(paths.len(), app.view().ray_path_count);
    assert_eq!(
        slot.paths_for,
        Some((generation, app.view().ray_path_count))
    );
    let kept = slot.result.as_ref().unwrap();
    assert!(kept.complete && kept.rays == before.rays);
    // The very same result: a retrace would have measured its own time.
    assert_eq!(kept.elapsed_s, before.elapsed_s);
    assert_eq!(kept.indicatrix, before.indicatrix);

    // The dome and switching the paths off again do not retrace either.
    harness.get_by_label(HEMISPHERE_LABEL).click();
    harness.run_steps(2);
    harness.get_by_label(RAY_PATHS_LABEL).click();
    harness.run_steps(2);
    assert!(harness.state().view().show_hemisphere && !harness.state().view().show_ray_paths);
    settle(&mut harness);
    assert_eq!(harness.state().generation(), generation);
    let kept = harness.state().surfaces()[0].result.clone().unwrap();
    assert_eq!(kept.elapsed_s, before.elapsed_s);

    // A change of the scene does retrace, and the (off) paths of the old scene are dropped.
    harness.state_mut().scene_mut().lamp_theta_deg = 60.0;
    settle(&mut harness);
    assert!(harness.state().generation() > generation);
    assert!(harness.state().surfaces()[0].paths.is_none());
}

fn drag(
    harness: &mut Harness<'static, GonioApp>,
    from: egui::Pos2,
    to: egui::Pos2,
    modifiers: egui::Modifiers,
) {
    harness.event(egui::Event::ModifiersChanged(modifiers));
    harness.event(egui::Event::PointerMoved(from));
    harness.step();
    harness.event(egui::Event::PointerButton {
        pos: from,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers,
    });
    harness.step();
    for k in 1..=6 {
        let p = from + (to - from) * (k as f32 / 6.0);
        harness.event(egui::Event::PointerMoved(p));
        harness.step();
    }
    harness.event(egui::Event::PointerButton {
        pos: to,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers,
    });
    harness.step();
    harness.event(egui::Event::ModifiersChanged(egui::Modifiers::NONE));
    harness.step();
}

#[test]
fn dragging_the_lamp_handle_moves_the_lamp_and_not_the_camera() {
    let mut harness = harness();
    let (handle, radius) = harness
        .state()
        .lamp_handle()
        .expect("the lamp is on screen");
    assert!(radius >= 14.0);
    let camera = harness.state().camera();
    let (theta, phi) = (
        harness.state().scene().lamp_theta_deg,
        harness.state().scene().lamp_phi_deg,
    );
    drag(
        &mut harness,
        handle,
        handle + egui::vec2(40.0, 30.0),
        egui::Modifiers::NONE,
    );
    // A plain drag sweeps θ in the plane of incidence: the azimuth does not move.
    let moved = harness.state().scene().clone();
    assert!(
        (moved.lamp_theta_deg - theta).abs() > 1.0,
        "the lamp moved: {theta} -> {}",
        moved.lamp_theta_deg
    );
    assert_eq!(moved.lamp_phi_deg, phi, "the azimuth stayed");
    assert_eq!(harness.state().camera(), camera, "the camera did not orbit");
    // Alt-drag moves it freely: the handle follows the pointer to where it let go.
    let (handle, _) = harness.state().lamp_handle().unwrap();
    let target = handle + egui::vec2(30.0, 20.0);
    drag(&mut harness, handle, target, egui::Modifiers::ALT);
    let (after, _) = harness.state().lamp_handle().unwrap();
    assert!(after.distance(target) < 12.0, "{after:?} vs {target:?}");
    assert_ne!(harness.state().scene().lamp_phi_deg, phi);
    let moved = harness.state().scene().clone();
    assert!((-180.0..=180.0).contains(&moved.lamp_phi_deg));

    // A drag elsewhere orbits the camera and leaves the lamp alone...
    let elsewhere = handle + egui::vec2(-300.0, 60.0);
    drag(
        &mut harness,
        elsewhere,
        elsewhere + egui::vec2(50.0, 0.0),
        egui::Modifiers::NONE,
    );
    assert_ne!(harness.state().camera(), camera);
    assert_eq!(harness.state().scene().lamp_theta_deg, moved.lamp_theta_deg);
    // ...and ctrl-drag anywhere still moves the lamp.
    drag(
        &mut harness,
        elsewhere,
        elsewhere + egui::vec2(0.0, 40.0),
        egui::Modifiers::COMMAND,
    );
    assert!((harness.state().scene().lamp_theta_deg - moved.lamp_theta_deg).abs() > 1.0);
}

#[test]
fn the_load_progress_bar_names_the_file_and_the_stage() {
    let progress = LoadProgress {
        stage: LoadStage::Heightfield,
        name: "al3d-1.al3d".into(),
        synthetic: false,
    };
    assert!((progress.fraction() - 0.6).abs() < 1e-6);
    let harness = Harness::new_ui(move |ui| load_progress_ui(ui, Some(&progress)));
    harness.get_by_label("al3d-1.al3d: building the heightfield (4/5)");
}

#[test]
fn the_screenshot_scene_files_open_with_their_display_options() {
    let folder = concat!(env!("CARGO_MANIFEST_DIR"), "/screenshots/scenes");
    let read = |name: &str| {
        let text = std::fs::read_to_string(format!("{folder}/{name}")).unwrap();
        gonio::app::state::parse_scene_file(&text).unwrap()
    };
    let (scene, view) = read("paths-polar.json");
    let view = view.unwrap();
    assert!(view.polar && view.show_ray_paths && view.show_hemisphere);
    assert_eq!(scene.surfaces.len(), 1);
    let (scene, view) = read("grades-reference.json");
    assert_eq!(view.unwrap().normalisation, Normalisation::Reference);
    assert_eq!(scene.surfaces.len(), 3);
    assert!(scene.surfaces[0].reference && !scene.surfaces[1].reference);
}

/// Each stage of a load shows in the progress bar. The loader is held at every stage (stepped
/// by the test) so that a frame is drawn while each stage is under way however fast the load
/// is: the test counts stages, not frames or time.
#[test]
fn a_loading_surface_shows_its_stage_in_a_progress_bar() {
    let mut harness = harness();
    let step = harness.state().step_loads().expect("the app has a loader");
    let id = harness.state_mut().add_synthetic(SurfaceSource::Synthetic {
        grade: PaperGrade::Coated,
        magnification: 3,
        nx: 128,
        ny: 128,
        seed: 1,
    });
    let slot_of = |app: &GonioApp| {
        app.surfaces()
            .iter()
            .find(|s| s.id == id)
            .map(|s| (s.load_progress.clone(), s.loaded().is_some()))
            .unwrap()
    };
    // (progress text, how many widgets showed it) per stage.
    let mut seen: Vec<(String, usize)> = Vec::new();
    let deadline = std::time::Instant::now() + WAIT;
    loop {
        // The loader waits after reporting a stage: draw frames until that report shows.
        let shown = loop {
            assert!(
                std::time::Instant::now() < deadline,
                "stalled after {seen:?}"
            );
            harness.step();
            let (progress, loaded) = slot_of(harness.state());
            match progress {
                Some(progress) if seen.last().map(|s| &s.0) != Some(&progress.text()) => {
                    // The loader holds this stage: another frame draws it whatever the order
                    // in which the last one polled and drew.
                    harness.step();
                    let text = progress.text();
                    let count = harness.query_all_by_label(&text).count();
                    break Some((text, count));
                }
                _ if loaded => break None,
                _ => std::thread::sleep(Duration::from_millis(1)),
            }
        };
        let Some(stage) = shown else { break };
        seen.push(stage);
        // On to the next stage.
        let _ = step.send(());
    }
    // Every stage of the load came with its report, in order, each shown in the menu bar and
    // in the surfaces list.
    let stages: Vec<String> = LoadStage::ALL
        .iter()
        .map(|stage| {
            LoadProgress {
                stage: *stage,
                name: "C x50 (synthetic)".into(),
                synthetic: true,
            }
            .text()
        })
        .collect();
    assert_eq!(
        seen.iter().map(|s| s.0.clone()).collect::<Vec<_>>(),
        stages,
        "{seen:?}"
    );
    assert!(seen.iter().all(|(_, shown)| *shown >= 2), "{seen:?}");
    drop(step);
    settle(&mut harness);
    let (progress, loaded) = slot_of(harness.state());
    assert!(progress.is_none() && loaded);
}

/// The dispersion (Table 3) is over repeat maps of one grade: maps of other grades at the same
/// objective get lines of their own, never a pooled one.
#[test]
fn repeat_maps_of_a_grade_show_the_dispersion_of_their_gloss() {
    use gonio::app::dispersion::{dispersion_lines, DISPERSION_HEADING};
    use gonio::surface::synthesis::PaperGrade;
    let mut harness = harness();
    assert_eq!(harness.query_all_by_label(DISPERSION_HEADING).count(), 0);
    // Adding a grade again gives new samples of it (the next free seeds), not the same map.
    for grade in [PaperGrade::JetPlus, PaperGrade::JetPlus, PaperGrade::Coated] {
        harness.state_mut().add_synthetic(SurfaceSource::Synthetic {
            grade,
            magnification: 3,
            nx: 128,
            ny: 128,
            seed: 1,
        });
    }
    settle(&mut harness);
    assert!(
        harness
            .query_all_by_label("JET+ x50 (synthetic, seed 3)")
            .count()
            >= 1
    );
    // One map of C: no line for it, and it is not pooled with JET+.
    harness.get_by_label(DISPERSION_HEADING);
    harness.get_by_label("JET+ x50 · 3 maps");
    let slots: Vec<_> = harness.state().surfaces().iter().collect();
    let lines = dispersion_lines(&slots);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert_eq!(lines[0].grade, PaperGrade::JetPlus.name());
    let gloss_of = |grade: PaperGrade| -> Vec<f64> {
        slots
            .iter()
            .filter(|s| s.entry.grade() == grade.name())
            .map(|s| s.result.as_ref().unwrap().gloss)
            .collect()
    };
    let gloss = gloss_of(PaperGrade::JetPlus);
    let spread = lines[0].spread;
    let mean = gloss.iter().sum::<f64>() / 3.0;
    let std = (gloss.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
    assert_eq!(spread.count, 3);
    assert!((spread.mean - mean).abs() < 1e-15 && (spread.std - std).abs() < 1e-15);
    assert!(spread.std > 0.0, "three different maps");
    assert!(spread.monte_carlo_dispersion > 0.0);
    harness.get_by_label(&format!("gloss {:.4} ± {:.4}", mean, std));

    // A second map of C gives C its own line.
    harness.state_mut().add_synthetic(SurfaceSource::Synthetic {
        grade: PaperGrade::Coated,
        magnification: 3,
        nx: 128,
        ny: 128,
        seed: 1,
    });
    settle(&mut harness);
    harness.get_by_label("C x50 · 2 maps");
    harness.get_by_label("JET+ x50 · 3 maps");
    let slots: Vec<_> = harness.state().surfaces().iter().collect();
    let lines = dispersion_lines(&slots);
    assert_eq!(lines.len(), 2, "{lines:?}");
    assert_eq!(lines[0].grade, PaperGrade::Coated.name());
    assert_eq!(lines[0].spread.count, 2);
    assert_eq!(lines[1].spread.count, 3);
}

/// The energy accounting is a table with one column per destination: its figures are the trace's
/// and they add up to 1.
#[test]
fn the_energy_table_shows_where_the_light_went() {
    let harness = harness();
    harness.get_by_label(ENERGY_HEADING);
    for header in ["R", "absorbed", "side", "trapped", "holes", "Σ", "bounces"] {
        harness.get_by_label(header);
    }
    let result = harness.state().surfaces()[0].result.clone().unwrap();
    assert!(result.complete);
    assert!((result.energy_total() - 1.0).abs() < 1e-9);
    harness.get_by_label("1.0000");
    for value in [result.reflectance, result.absorbed, result.lost_side] {
        assert!(
            harness.query_all_by_label(&format!("{value:.4}")).count() >= 1,
            "{value:.4} is not shown"
        );
    }
    harness.get_by_label(&format!("{:.2}", result.mean_bounces));
    // The readouts row keeps the headline pair.
    harness.get_by_label(&format!(
        "{:.4} · {:.4}",
        result.reflectance, result.lost_side
    ));
}

/// Settings in memory, as eframe keeps them between runs.
#[derive(Default)]
struct MemoryStorage(std::collections::HashMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_owned(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

/// A screenshot run (`gonio app --screenshot ... --theta 60`) saves nothing, so the user's next
/// start opens as the last interactive session left it; an interactive run saves its scene.
#[test]
fn a_screenshot_run_leaves_the_saved_settings_alone() {
    use gonio::app::AppOptions;
    let dir = tempfile::tempdir().unwrap();
    let build = |screenshot: Option<std::path::PathBuf>| {
        let mut scene = GonioApp::test_scene();
        scene.lamp_theta_deg = 60.0;
        Harness::builder()
            .with_size([800.0, 600.0])
            .build_eframe(move |cc| {
                GonioApp::new(
                    cc,
                    AppOptions {
                        scene: Some(scene),
                        screenshot,
                        view: None,
                    },
                )
            })
    };
    let mut storage = MemoryStorage::default();
    let batch = build(Some(dir.path().join("shot.png")));
    batch.state().persist(&mut storage);
    assert!(storage.0.is_empty(), "{:?}", storage.0.keys());
    drop(batch);
    let interactive = build(None);
    interactive.state().persist(&mut storage);
    let saved: gonio::app::Scene = eframe::get_value(&storage, "gonio-scene").unwrap();
    assert_eq!(saved.lamp_theta_deg, 60.0);
}

#[test]
fn the_command_line_window_gives_the_scenes_commands_and_copies_them() {
    use gonio::app::command_view::COMMAND_WINDOW_TITLE;
    let mut harness = harness();
    harness.state_mut().scene_mut().lamp_theta_deg = 61.5;
    harness.run_steps(2);
    harness.get_by_label("File").click();
    harness.run_steps(2);
    harness
        .get_by_label(&format!("{COMMAND_WINDOW_TITLE}…"))
        .click();
    harness.run_steps(3);
    let expected = harness.state_mut().scene().command_lines().join("\n");
    assert!(expected.contains("gonio trace") && expected.contains("--theta 61.5"));
    // The window shows the commands of the scene as it is now.
    harness.get_by_value(&expected);
    harness.get_by_label("Copy").click();
    harness.step();
    let copied =
        harness
            .output()
            .platform_output
            .commands
            .iter()
            .find_map(|command| match command {
                egui::OutputCommand::CopyText(text) => Some(text.clone()),
                _ => None,
            });
    assert_eq!(copied.as_deref(), Some(expected.as_str()));
}

#[test]
fn a_preset_says_what_it_changed() {
    let mut harness = harness();
    let before = harness.state_mut().scene().aperture_deg;
    harness.get_by_label("ISO 20°").click();
    harness.run_steps(2);
    let scene = harness.state_mut().scene().clone();
    assert_eq!(scene.lamp_theta_deg, 20.0);
    assert_eq!(scene.aperture_deg, 0.9);
    let said: Vec<String> = harness
        .state_mut()
        .notifications()
        .iter()
        .map(|n| n.text.clone())
        .collect();
    let preset = said
        .iter()
        .find(|text| text.starts_with("ISO 20°:"))
        .unwrap_or_else(|| panic!("no word of the preset in {said:?}"));
    assert!(
        preset.contains(&format!("receptor aperture 0.9° (was {before}°)")),
        "{preset}"
    );
    // The toast is on screen for the user.
    harness.get_by_label_contains("receptor aperture");
}

#[test]
fn frame_all_brings_a_steep_lamp_into_view_and_solo_shows_its_surface_in_3d() {
    use gonio::app::view3d::FRAME_ALL_LABEL;
    let mut harness = harness();
    harness.state_mut().scene_mut().lamp_theta_deg = 20.0;
    harness.run_steps(2);
    let before = harness.state().camera();
    harness.get_by_label(FRAME_ALL_LABEL).click();
    harness.run_steps(2);
    let framed = harness.state().camera();
    assert_ne!(framed, before, "the camera moved");
    assert_eq!(framed.pan, [0.0, 0.0]);
    let (handle, _) = harness
        .state()
        .lamp_handle()
        .expect("the lamp handle is drawn");
    let screen = harness.ctx.content_rect();
    assert!(
        screen.contains(handle),
        "the lamp at {handle:?} is in the window"
    );

    // "solo" on a second surface shows that surface in the 3D view too.
    harness.state_mut().add_synthetic(SurfaceSource::Synthetic {
        grade: PaperGrade::QMinus,
        magnification: 3,
        nx: 128,
        ny: 128,
        seed: 1,
    });
    settle(&mut harness);
    let ids: Vec<u64> = harness.state().surfaces().iter().map(|s| s.id).collect();
    assert_eq!(ids.len(), 2);
    // The new surface is selected, and shown.
    assert_eq!(harness.state().surface_in_3d_view(), Some(ids[1]));
    harness.get_all_by_label("solo").next().unwrap().click();
    harness.run_steps(2);
    assert_eq!(harness.state().surface_in_3d_view(), Some(ids[0]));
}

#[test]
fn a_ray_count_above_the_apps_limit_is_cut_with_a_word() {
    use eframe::egui::accesskit::Role;
    use gonio::app::controls::MAX_APP_RAYS;
    let mut harness = harness();
    harness
        .get_by_role_and_label(Role::Slider, "Rays")
        .set_value_accesskit(5_000_000.0);
    harness.run_steps(2);
    assert_eq!(harness.state().scene().rays, MAX_APP_RAYS);
    let said = harness
        .state()
        .notifications()
        .iter()
        .any(|n| n.text.contains("5000000 asked") && n.text.contains("at most 2000000"));
    assert!(said, "the cut is said");
}

#[test]
fn a_surfaces_curves_share_one_legend_entry_told_apart_by_line_style() {
    use gonio::app::plots::CURVE_STYLE_KEY;
    let mut harness = harness();
    harness.state_mut().view_mut().show_single_scatter = true;
    harness.state_mut().view_mut().show_facet_model = true;
    harness.run_steps(3);
    let name = harness.state().surfaces()[0].label();
    assert!(harness.query_by_label(&format!("{name} single")).is_none());
    assert!(harness
        .query_by_label(&format!("{name} facet model"))
        .is_none());
    harness.get_by_label(CURVE_STYLE_KEY);
    harness.state_mut().view_mut().show_single_scatter = false;
    harness.state_mut().view_mut().show_facet_model = false;
    harness.run_steps(3);
    assert!(
        harness.query_by_label(CURVE_STYLE_KEY).is_none(),
        "no key without the styles"
    );
}
