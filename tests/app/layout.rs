//! The window at the common laptop and desktop sizes: the plot's toolbar, the menus and the
//! readouts neither overlap nor leave the window, with two surfaces, Auto's model rows and the
//! "to reference" normalisation on (the busiest layout).

use crate::common::settle;
use eframe::egui;
use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::Harness;
use gonio::app::controls::LAMP_POLAR_LABEL;
use gonio::app::plots::{ray_count, ENERGY_HEADING, MODEL_HEADING, POLAR_LABEL, REFERENCE_LABEL};
use gonio::app::state::ANGLE_PRESETS;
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
        // The readouts table's last column and the progress beside its bar are in the window
        // without scrolling sideways.
        let requested = harness.state().scene().rays as u64;
        let progress = format!("{} rays", ray_count(requested));
        for label in ["R · side", "disk receptor", progress.as_str()] {
            let rect = harness.get_all_by_label(label).next().unwrap().rect();
            assert!(
                window.contains_rect(rect),
                "{size:?}: {label:?} at {rect:?} is cut off"
            );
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

/// The plot's y-axis label is drawn along the plot, centred on it: a wording longer than the plot
/// is tall runs into the toolbar above. In every mode the label drawn fits.
#[test]
fn the_y_axis_label_fits_along_the_plot_in_every_mode() {
    let mut harness = busy_app([1366.0, 768.0]);
    let mut shortened = 0;
    for polar in [false, true] {
        for log_scale in [false, true] {
            for normalisation in [
                Normalisation::Raw,
                Normalisation::OwnMax,
                Normalisation::Reference,
            ] {
                let view = harness.state_mut().view_mut();
                (view.polar, view.log_scale, view.normalisation) =
                    (polar, log_scale, normalisation);
                harness.run_steps(3);
                let plot = harness.state().plot_rect().expect("the plot is drawn");
                let (label, length) = harness.state().plot_y_label();
                assert!(!label.is_empty());
                assert!(
                    length <= plot.height(),
                    "polar {polar}, log {log_scale}, {normalisation:?}: {label:?} is {length} long on a plot {} tall",
                    plot.height()
                );
                if polar
                    && normalisation == Normalisation::Reference
                    && !label.contains("along the normal")
                {
                    shortened += 1;
                }
            }
        }
    }
    assert!(
        shortened > 0,
        "at 1366 x 768 the polar reference wording is shortened to fit"
    );
}

/// A toast (here what a preset changed) sits over the 3D view: not over the surfaces panel's
/// validity report, the controls or the plot and its readouts.
#[test]
fn toasts_cover_neither_the_side_panels_nor_the_plot() {
    let mut harness = busy_app([1366.0, 768.0]);
    harness.get_by_label(ANGLE_PRESETS[1].label).click();
    harness.run_steps(3);
    let toast = harness.get_by_label_contains("(was 75°)").rect();
    let plot = harness.state().plot_rect().expect("the plot is drawn");
    assert!(
        toast.max.y <= plot.min.y,
        "toast {toast:?} over the plot {plot:?}"
    );
    for label in [
        "Validity of the models",
        LAMP_POLAR_LABEL,
        ANGLE_PRESETS[1].label,
    ] {
        let rect = harness.get_all_by_label(label).next().unwrap().rect();
        assert!(
            !toast.intersects(rect),
            "toast {toast:?} over {label:?} at {rect:?}"
        );
    }
}

/// Hovering a slider's label text shows the same tooltip as hovering the slider.
#[test]
fn a_slider_label_shows_the_sliders_tooltip() {
    let mut harness = busy_app([1366.0, 768.0]);
    let tooltip = "Angle of incidence from the surface normal";
    assert!(harness.query_by_label_contains(tooltip).is_none());
    // The label text is drawn right of the slider's number field (the field's end plus a few
    // points, at its height).
    let field = harness
        .get_all_by_label(LAMP_POLAR_LABEL)
        .find(|node| node.accesskit_node().role() == egui::accesskit::Role::SpinButton)
        .expect("the slider's number field")
        .rect();
    let on_label = egui::pos2(field.max.x + 20.0, field.center().y);
    harness.event(egui::Event::PointerMoved(on_label));
    // Past egui's tooltip delay (the harness steps 1/60 s a frame).
    harness.run_steps(40);
    assert!(
        harness.query_by_label_contains(tooltip).is_some(),
        "no tooltip over the label text"
    );

    // A drop-down's label likewise.
    let tooltip = "Fresnel reflectance depends on polarisation";
    assert!(harness.query_by_label_contains(tooltip).is_none());
    let button = harness
        .get_all_by_label("Polarisation")
        .find(|node| node.accesskit_node().role() == egui::accesskit::Role::ComboBox)
        .expect("the polarisation drop-down")
        .rect();
    harness.event(egui::Event::PointerMoved(egui::pos2(
        button.max.x + 24.0,
        button.center().y,
    )));
    harness.run_steps(40);
    assert!(
        harness.query_by_label_contains(tooltip).is_some(),
        "no tooltip over the drop-down's label"
    );
}

/// Two maps of one grade and size under a lamp larger than their field: the same warning is shown
/// once, naming both surfaces, and below the readouts table (which it never pushes away).
#[test]
fn a_warning_shared_by_surfaces_is_shown_once_below_the_readouts_table() {
    let mut scene = GonioApp::test_scene();
    let mut second = scene.surfaces[0].clone();
    if let SurfaceSource::Synthetic { seed, .. } = &mut second.source {
        *seed = 2;
    }
    second.colour = PALETTE[1];
    scene.surfaces.push(second);
    scene.lamp_radius_um = 200.0;
    let mut harness = Harness::builder()
        .with_size([1366.0, 768.0])
        .build_eframe(move |cc| GonioApp::new_for_test(cc, scene.clone()));
    settle(&mut harness);
    let warning = "of the lamp's rays miss the map";
    let shown: Vec<egui::Rect> = harness
        .get_all_by_label_contains(warning)
        .map(|node| node.rect())
        .collect();
    assert_eq!(shown.len(), 1, "one warning for both surfaces: {shown:?}");
    let header = harness.get_by_label("gloss I(θ)").rect();
    assert!(
        shown[0].min.y > header.max.y,
        "the warning is below the table"
    );
}
