//! Snapshot of the main view rendered by wgpu (mesa lavapipe in CI), 3D view included.
//!
//! Without a GPU adapter the test fails when the environment variable CI is set and is skipped
//! (with a message) elsewhere. Update the reference with `UPDATE_SNAPSHOTS=1 cargo test --test app
//! snapshot`.

use egui_kittest::kittest::Queryable;
use egui_kittest::wgpu::WgpuTestRenderer;
use egui_kittest::{Harness, SnapshotOptions};
use gonio::app::GonioApp;
use std::time::Duration;

fn renderer_or_skip() -> Option<WgpuTestRenderer> {
    let previous_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let renderer = std::panic::catch_unwind(WgpuTestRenderer::new).ok();
    std::panic::set_hook(previous_hook);
    if renderer.is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "no wgpu adapter found (install mesa-vulkan-drivers for lavapipe)"
        );
        eprintln!("skipping the snapshot test: no wgpu adapter (install mesa-vulkan-drivers)");
    }
    renderer
}

/// The test app (1400 x 900) drawn by wgpu, or None (skipped) without an adapter.
fn wgpu_harness() -> Option<Harness<'static, GonioApp>> {
    let renderer = renderer_or_skip()?;
    Some(
        Harness::builder()
            .with_size([1400.0, 900.0])
            .renderer(renderer)
            .build_eframe(|cc| GonioApp::new_for_test(cc, GonioApp::test_scene())),
    )
}

/// [`wgpu_harness`] once its first trace has finished and been drawn.
fn idle_wgpu_harness() -> Option<Harness<'static, GonioApp>> {
    let mut harness = wgpu_harness()?;
    harness.step();
    assert!(harness
        .state_mut()
        .wait_until_idle(Duration::from_secs(120)));
    harness.run_steps(4);
    Some(harness)
}

#[test]
fn main_view_snapshot() {
    let Some(mut harness) = idle_wgpu_harness() else {
        return;
    };
    assert!(
        harness.state().has_3d_view(),
        "the 3D view got a wgpu render state"
    );
    // Text rendering and the lavapipe rasteriser differ a little between machines.
    harness.snapshot_options(
        "app_main_view",
        &SnapshotOptions::new()
            .threshold(2.0)
            .max_failed_pixels(2000),
    );

    // "Export plot as PNG": the window screenshot cropped to the plot, written atomically.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plot.png");
    harness.state_mut().export_plot_png(&path).unwrap();
    // The screenshot arrives in a frame; the file thread crops, encodes and writes it.
    harness.run_steps(2);
    assert!(harness.state_mut().wait_until_idle(Duration::from_secs(30)));
    harness.run_steps(1);
    let image = image::open(&path)
        .expect("the plot PNG was written")
        .to_rgba8();
    let rect = harness.state().plot_rect().unwrap();
    let ppp = harness.ctx.pixels_per_point();
    let (width, height) = image.dimensions();
    assert!(
        (width as f32 - rect.width() * ppp).abs() <= 1.0,
        "{width} vs {rect:?}"
    );
    assert!(
        (height as f32 - rect.height() * ppp).abs() <= 1.0,
        "{height} vs {rect:?}"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    assert!(harness
        .state()
        .notifications()
        .iter()
        .any(|n| n.text.contains("saved the plot as")));

    // "Save screenshot…": the whole window, encoded and written off the UI thread.
    let window = dir.path().join("window.png");
    harness.state_mut().save_screenshot(&window);
    let saved = format!("saved {}", window.display());
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while std::time::Instant::now() < deadline
        && !harness
            .state()
            .notifications()
            .iter()
            .any(|n| n.text == saved)
    {
        harness.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    let image = image::open(&window)
        .expect("the screenshot was written")
        .to_rgba8();
    let size = harness.ctx.content_rect().size() * ppp;
    assert!((image.width() as f32 - size.x).abs() <= 1.0, "{size:?}");
    assert!((image.height() as f32 - size.y).abs() <= 1.0, "{size:?}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

/// The 3D view's overlay (lamp, beam, receptor lines, ray paths, exit dome) is built once per change
/// of what it shows, not on every frame: redrawing an unchanged scene reuses it; moving the lamp or
/// turning the ray paths on rebuilds it. (Needs the wgpu renderer: without one there is no 3D view.)
#[test]
fn the_3d_overlay_is_rebuilt_only_when_what_it_shows_changes() {
    use crate::common::settle;
    use eframe::egui::accesskit::Role;
    use egui_kittest::kittest::Queryable;
    use gonio::app::controls::LAMP_POLAR_LABEL;
    use gonio::app::view3d::RAY_PATHS_LABEL;
    let Some(mut harness) = wgpu_harness() else {
        return;
    };
    settle(&mut harness);
    let builds = harness.state().overlay_builds();
    assert!(builds >= 1, "the 3D view drew its overlay");
    harness.run_steps(5);
    assert_eq!(harness.state().overlay_builds(), builds, "nothing changed");

    harness
        .get_by_role_and_label(Role::Slider, LAMP_POLAR_LABEL)
        .set_value_accesskit(60.0);
    harness.run_steps(2);
    assert!(
        harness.state().overlay_builds() > builds,
        "the lamp moved: the overlay follows"
    );
    settle(&mut harness);
    let settled = harness.state().overlay_builds();
    harness.run_steps(5);
    assert_eq!(harness.state().overlay_builds(), settled);

    harness.get_by_label(RAY_PATHS_LABEL).click();
    settle(&mut harness);
    assert!(
        harness.state().overlay_builds() > settled,
        "ray paths added"
    );
}

/// The 3D view's offscreen pass is drawn again only when what it shows changes: frames that egui
/// paints for the panels copy the last image (which still shows the view), and moving the lamp
/// draws a new one.
#[test]
fn the_3d_pass_is_drawn_again_only_when_the_view_changes() {
    use crate::common::settle;
    use eframe::egui::accesskit::Role;
    use egui_kittest::kittest::Queryable;
    use gonio::app::controls::LAMP_POLAR_LABEL;
    let Some(mut harness) = wgpu_harness() else {
        return;
    };
    settle(&mut harness);
    let first = harness.render().expect("the first frame renders");
    let drawn = harness.state().view3d_renders();
    assert!(drawn >= 1, "the 3D view was drawn");
    let mut last = first.clone();
    for _ in 0..3 {
        harness.run_steps(1);
        last = harness.render().expect("a frame renders");
    }
    assert_eq!(harness.state().view3d_renders(), drawn, "nothing changed");
    assert!(
        first.as_raw() == last.as_raw(),
        "the frames without a new pass show the same picture"
    );

    harness
        .get_by_role_and_label(Role::Slider, LAMP_POLAR_LABEL)
        .set_value_accesskit(45.0);
    harness.run_steps(2);
    let moved = harness.render().expect("a frame renders");
    assert!(
        harness.state().view3d_renders() > drawn,
        "the lamp moved: the view is drawn again"
    );
    assert!(
        first.as_raw() != moved.as_raw(),
        "and it shows the new lamp"
    );
}

/// The main view at `size`, compared with the snapshot `name` (the layout test checks that
/// nothing overlaps at these sizes; the pictures show it).
fn main_view_snapshot_at(name: &str, size: [f32; 2]) {
    let Some(renderer) = renderer_or_skip() else {
        return;
    };
    let mut harness = Harness::builder()
        .with_size(size)
        .renderer(renderer)
        .build_eframe(|cc| GonioApp::new_for_test(cc, GonioApp::test_scene()));
    harness.step();
    assert!(harness
        .state_mut()
        .wait_until_idle(Duration::from_secs(120)));
    harness.run_steps(4);
    harness.snapshot_options(
        name,
        &SnapshotOptions::new()
            .threshold(2.0)
            .max_failed_pixels(2000),
    );
}

#[test]
fn main_view_snapshot_at_a_laptops_1366_by_768() {
    main_view_snapshot_at("app_main_view_1366x768", [1366.0, 768.0]);
}

#[test]
fn main_view_snapshot_at_a_desktops_1920_by_1080() {
    main_view_snapshot_at("app_main_view_1920x1080", [1920.0, 1080.0]);
}

/// The exit hemisphere draws the dome's outline besides its lit cells, so a smooth grade, whose
/// light leaves through a few cells around the specular direction, still reads as a dome.
#[test]
fn the_exit_hemisphere_draws_the_domes_outline() {
    let Some(mut harness) = idle_wgpu_harness() else {
        return;
    };
    let (lines_without, triangles_without) = harness.state().overlay_vertex_counts();
    assert!(lines_without > 0 && triangles_without == 0);
    harness
        .get_by_label(gonio::app::view3d::HEMISPHERE_LABEL)
        .click();
    harness.run_steps(3);
    let (lines_with, triangles_with) = harness.state().overlay_vertex_counts();
    assert!(triangles_with > 0, "the lit cells are drawn");
    // The outline: three parallels of 72 segments and four meridians of 24, two vertices each.
    assert_eq!(lines_with - lines_without, 2 * (3 * 72 + 4 * 24));
}
