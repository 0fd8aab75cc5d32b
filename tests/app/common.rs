//! The app harness shared by the egui_kittest test modules (`crate::common`).

use egui_kittest::Harness;
use gonio::app::GonioApp;
use std::time::Duration;

/// How long background loads and traces may take in a debug build.
pub const WAIT: Duration = Duration::from_secs(120);

/// The app on its test scene, settled (first trace complete).
pub fn harness() -> Harness<'static, GonioApp> {
    let mut harness = Harness::builder()
        .with_size([1400.0, 900.0])
        .build_eframe(|cc| GonioApp::new_for_test(cc, GonioApp::test_scene()));
    settle(&mut harness);
    harness
}

/// Lets the background threads finish, then draws a few frames.
pub fn settle(harness: &mut Harness<'static, GonioApp>) {
    harness.step();
    assert!(
        harness.state_mut().wait_until_idle(WAIT),
        "the app did not become idle"
    );
    harness.run_steps(3);
}
