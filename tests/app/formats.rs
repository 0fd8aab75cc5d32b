//! The instrument formats in the app: each sample opens (as File > Open or a drop does, through
//! `open_surface`), and a multi-channel file offers its channels, reloading the one picked.

use crate::common::{harness, settle};
use egui_kittest::kittest::Queryable;
use gonio::app::state::SurfaceSource;
use gonio::app::SlotStatus;
use std::path::PathBuf;

fn sample(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/instruments")
        .join(name)
}

#[test]
fn every_instrument_sample_opens_in_the_app() {
    let mut harness = harness();
    let names = [
        "di-1.di",
        "frt-2.frt",
        "metropro-1.dat",
        "mi-1.mi",
        "nid-1.nid",
        "opd-1.opd",
        "plu-1.plu",
        "spot_1-1000nm.ibw",
        "tmd-1.tmd",
    ];
    let ids: Vec<u64> = names
        .iter()
        .map(|name| harness.state_mut().open_surface(sample(name)))
        .collect();
    settle(&mut harness);
    for (name, id) in names.iter().zip(ids) {
        let slot = harness
            .state()
            .surfaces()
            .iter()
            .find(|s| s.id == id)
            .unwrap();
        assert!(
            matches!(slot.status, SlotStatus::Ready(_)),
            "{name}: {:?}",
            match &slot.status {
                SlotStatus::Failed(e) => e.clone(),
                _ => "not loaded".into(),
            }
        );
    }
}

#[test]
fn a_multi_channel_file_reloads_the_channel_picked() {
    let mut harness = harness();
    let id = harness.state_mut().open_surface(sample("di-3.di"));
    settle(&mut harness);
    // The default is the first topography channel, ZSensor; Height is the other one.
    harness.get_by_label("Channel");
    harness.get_by_value("0: ZSensor").click();
    harness.run_steps(2);
    harness.get_by_label("3: Height (nm)").click();
    harness.run_steps(2);
    settle(&mut harness);
    let slot = harness
        .state()
        .surfaces()
        .iter()
        .find(|s| s.id == id)
        .unwrap();
    assert!(
        matches!(
            &slot.entry.source,
            SurfaceSource::FileChannel { channel: 3, .. }
        ),
        "{:?}",
        slot.entry.source
    );
    match &slot.status {
        SlotStatus::Ready(surface) => assert_eq!(surface.channel.as_deref(), Some("Height")),
        _ => panic!("the picked channel did not load"),
    }
    harness.get_by_value("3: Height");
}
