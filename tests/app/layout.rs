//! The window at the common laptop and desktop sizes: the plot's toolbar, the menus and the
//! readouts neither overlap nor leave the window, with two surfaces, Auto's model rows and the
//! "to reference" normalisation on (the busiest layout).

use crate::common::settle;
use eframe::egui;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use gonio::app::plots::{ENERGY_HEADING, MODEL_HEADING, POLAR_LABEL, REFERENCE_LABEL};
use gonio::app::state::{Normalisation, SurfaceEntry, SurfaceSource, PALETTE};
use gonio::app::GonioApp;
use gonio::study::model_choice::ModelChoice;
use gonio::surface::synthesis::PaperGrade;

/// The labels of the plot's toolbar, left to right.
const TOOLBAR: [&str; 8] = [
    "Log scale",
    "Single scatter",
    "Facet model",
    "Cartesian",
    POLAR_LABEL,
    "Normalise:",
    "Raw",
    "Own max",
];

fn busy_app(size: [f32; 2]) -> Harness<'static, GonioApp> {
    let mut scene = GonioApp::test_scene();
    let second = scene.surfaces[0].source.clone();
    if let SurfaceSource::Synthetic {
        magnification,
        nx,
        ny,
        ..
    } = second
    {
        scene.surfaces.push(SurfaceEntry::new(
            SurfaceSource::Synthetic {
                grade: PaperGrade::QMinus,
                magnification,
                nx,
                ny,
                seed: 1,
            },
            PALETTE[1],
        ));
    }
    scene.model = ModelChoice::Auto;
    scene.precision = 0.1;
    let mut harness = Harness::builder()
        .with_size(size)
        .build_eframe(move |cc| GonioApp::new_for_test(cc, scene.clone()));
    harness.state_mut().view_mut().normalisation = Normalisation::Reference;
    settle(&mut harness);
    harness
}

fn rect_of(harness: &Harness<'static, GonioApp>, label: &str) -> egui::Rect {
    harness.get_by_label(label).rect()
}

#[test]
fn nothing_overlaps_or_leaves_the_window_at_1366_by_768_and_1920_by_1080() {
    for size in [[1366.0, 768.0], [1920.0, 1080.0]] {
        let mut harness = busy_app(size);
        let window = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(size[0], size[1]));
        let mut labels: Vec<&str> = TOOLBAR.to_vec();
        labels.push(REFERENCE_LABEL);
        let rects: Vec<(&str, egui::Rect)> = labels
            .iter()
            .map(|label| (*label, rect_of(&harness, label)))
            .collect();
        for (i, (a, ra)) in rects.iter().enumerate() {
            assert!(
                window.contains_rect(*ra),
                "{size:?}: {a:?} at {ra:?} leaves the window"
            );
            for (b, rb) in &rects[i + 1..] {
                assert!(
                    !ra.shrink(0.5).intersects(rb.shrink(0.5)),
                    "{size:?}: {a:?} {ra:?} overlaps {b:?} {rb:?}"
                );
            }
        }
        for label in ["File", "Studies"] {
            assert!(
                window.contains_rect(rect_of(&harness, label)),
                "{size:?}: {label}"
            );
        }
        // The readouts show the chosen model's rows and the energy accounting inside the window,
        // scrolled to where they do not fit.
        for heading in [MODEL_HEADING, ENERGY_HEADING] {
            harness.get_by_label_contains(heading).scroll_to_me();
            harness.run_steps(3);
            let node = harness.get_by_label_contains(heading);
            assert!(
                window.contains_rect(node.rect()),
                "{size:?}: {heading:?} at {:?} is cut off",
                node.rect()
            );
        }
    }
}
