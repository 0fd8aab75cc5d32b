//! File dialogs run on a thread of their own: while one is open the window keeps drawing and the
//! lamp can be moved (a retrace is sent), the other dialog items wait, and the user's answer is
//! acted on when it comes.

use crate::common::{harness, settle};
use eframe::egui::accesskit::Role;
use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::Harness;
use gonio::app::controls::LAMP_POLAR_LABEL;
use gonio::app::dialogs::{DialogAnswer, DialogBackend, DialogKind, DialogPurpose, DialogRequest};
use gonio::app::path_prompt::PATH_FIELD_LABEL;
use gonio::app::GonioApp;
use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// A dialog the test answers: requests come out of the first receiver, answers go into the sender.
fn scripted_dialog() -> (
    DialogBackend,
    Receiver<DialogRequest>,
    Sender<Option<PathBuf>>,
) {
    let (asked, requests) = channel::<DialogRequest>();
    let (answer, answers) = channel::<Option<PathBuf>>();
    let asked = Mutex::new(asked);
    let answers = Mutex::new(answers);
    let backend: DialogBackend = Arc::new(move |request: &DialogRequest, _parent| {
        let _ = asked.lock().unwrap().send(request.clone());
        DialogAnswer::from(answers.lock().unwrap().recv().ok().flatten())
    });
    (backend, requests, answer)
}

fn open_file_menu_item(harness: &mut Harness<'static, GonioApp>, item: &str) {
    harness.get_by_label("File").click();
    harness.run_steps(2);
    harness.get_by_label(item).click();
    harness.run_steps(2);
}

/// Draws frames until the app has taken the dialog's answer.
fn wait_until_the_dialog_closes(harness: &mut Harness<'static, GonioApp>) {
    for _ in 0..1000 {
        harness.step();
        if !harness.state().is_dialog_open() {
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!("the dialog's answer never arrived");
}

#[test]
fn the_window_keeps_working_while_a_file_dialog_is_open_and_acts_on_the_answer() {
    let mut harness = harness();
    let (backend, requests, answer) = scripted_dialog();
    harness.state_mut().set_dialog_backend(backend);

    open_file_menu_item(&mut harness, "Open measured curve (CSV)…");
    let request = requests
        .recv_timeout(Duration::from_secs(10))
        .expect("the dialog was shown");
    assert_eq!(request.purpose, DialogPurpose::OpenCurve);
    assert!(
        matches!(&request.kind, DialogKind::Open { filters } if filters[0].1 == ["csv", "txt"])
    );

    // The dialog thread is still waiting for the user, yet frames are drawn and the lamp moves.
    assert!(harness.state().is_dialog_open());
    harness.get_by_label("a file dialog is open");
    let generation = harness.state().generation();
    harness
        .get_by_role_and_label(Role::Slider, LAMP_POLAR_LABEL)
        .set_value_accesskit(60.0);
    harness.run_steps(2);
    assert_eq!(harness.state().scene().lamp_theta_deg, 60.0);
    assert!(
        harness.state().generation() > generation,
        "a retrace was sent"
    );

    // Another dialog item waits until this one closes.
    harness.get_by_label("File").click();
    harness.run_steps(2);
    assert!(harness
        .get_by_label("Save scene…")
        .accesskit_node()
        .is_disabled());
    harness.key_press(eframe::egui::Key::Escape);
    harness.run_steps(2);

    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("from-dialog.csv");
    std::fs::write(&csv, "angle_deg,value\n70,0.2\n75,1.0\n80,0.3\n").unwrap();
    answer.send(Some(csv)).unwrap();
    wait_until_the_dialog_closes(&mut harness);
    settle(&mut harness);
    harness.get_by_label("from-dialog.csv (3 points)");

    // A cancelled save writes nothing and lets the next dialog open.
    open_file_menu_item(&mut harness, "Save scene…");
    let request = requests.recv_timeout(Duration::from_secs(10)).unwrap();
    assert_eq!(request.purpose, DialogPurpose::SaveScene);
    assert!(
        matches!(&request.kind, DialogKind::Save { file_name, extension }
        if file_name == "scene.json" && extension == "json")
    );
    answer.send(None).unwrap();
    wait_until_the_dialog_closes(&mut harness);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

/// Replaces the path field's text with `path` and clicks Save.
fn save_as_typed(harness: &mut Harness<'static, GonioApp>, path: &std::path::Path) {
    harness
        .get_by_role_and_label(Role::TextInput, PATH_FIELD_LABEL)
        .focus();
    harness.run_steps(1);
    harness.key_press_modifiers(eframe::egui::Modifiers::COMMAND, eframe::egui::Key::A);
    harness.run_steps(1);
    harness
        .get_by_role_and_label(Role::TextInput, PATH_FIELD_LABEL)
        .type_text(&path.display().to_string());
    harness.run_steps(2);
    harness.get_by_label("Save").click();
    harness.run_steps(2);
}

#[test]
fn without_a_file_dialog_the_app_asks_for_the_path_and_confirms_the_save() {
    let mut harness = harness();
    let backend: DialogBackend = Arc::new(|_request: &DialogRequest, _parent| {
        DialogAnswer::Unavailable("the desktop's file dialog did not open".into())
    });
    harness.state_mut().set_dialog_backend(backend);
    open_file_menu_item(&mut harness, "Save scene…");
    for _ in 0..100 {
        harness.step();
        if harness.state().path_prompt().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(harness.state().path_prompt().is_some(), "no path field");
    harness.run_steps(2);
    harness.get_by_label_contains("No file dialog: the desktop's file dialog did not open");
    // A folder that does not exist is refused with a reason, and nothing is written.
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no/such/scene.json");
    save_as_typed(&mut harness, &missing);
    harness.get_by_label_contains("does not exist");
    assert!(!missing.exists());
    // A path in a folder that exists is saved, without the extension typed, and confirmed.
    let chosen = dir.path().join("mine");
    save_as_typed(&mut harness, &chosen);
    assert!(harness.state().path_prompt().is_none());
    settle(&mut harness);
    let written = dir.path().join("mine.json");
    assert!(written.is_file(), "the scene was not written");
    let confirmed = format!("saved scene {}", written.display());
    let texts: Vec<String> = harness
        .state()
        .notifications()
        .iter()
        .map(|n| n.text.clone())
        .collect();
    assert!(texts.contains(&confirmed), "{texts:?}");
}
