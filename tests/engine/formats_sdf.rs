//! ISO 25178-71 SDF reader against every sample in `tests/data/sdf/`.
//!
//! Independent expectations:
//! - sdfio 2.0 `tests/test_interop_samples.py`: `input_iso2_ascii.sdf` and each MountainsMap 11
//!   re-export `mm11_*.sdf` hold 20 profiles of 30 points whose height at (point i, profile j) is
//!   (30 j + i) x 1e-9 m, except the non-measured point (i = 29, j = 0); sdfio compares with an
//!   absolute tolerance of 1e-13 m (the binary64 re-exports are shifted by -4.0e-15 m: the file
//!   itself starts with -0.004023 at Zscale 1e-12).
//! - SurfaceTopography `test/IO/test_sdf.py`: sdf-1.sdf is 7 x 4 points over 7 um x 4 um.
//! - The sample files' own headers and data (Xscale = Yscale = 1e-6, Zscale = 1e-6 in sdf-1.sdf).

use crate::common;

use gonio::formats::{detect_format, load, read_bytes, Format, FormatError, ReadOptions};
use gonio::surface::HeightMap;
use std::path::PathBuf;

const DIRECTORY: &str = "tests/data/sdf";

fn sample(name: &str) -> HeightMap {
    load(format!("{DIRECTORY}/{name}"), &ReadOptions::default())
        .unwrap_or_else(|error| panic!("{name}: {error}"))
}

fn sdf_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(DIRECTORY)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == "sdf"))
        .collect();
    files.sort();
    files
}

fn mm11_names() -> Vec<String> {
    sdf_files()
        .iter()
        .filter_map(|path| path.file_name()?.to_str().map(str::to_string))
        .filter(|name| name.starts_with("mm11_"))
        .collect()
}

#[test]
fn every_sample_is_detected_and_loads() {
    let files = sdf_files();
    assert_eq!(files.len(), 10, "{files:?}");
    for path in files {
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(detect_format(&bytes, None), Some(Format::Sdf), "{path:?}");
        let map = load(&path, &ReadOptions::default())
            .unwrap_or_else(|error| panic!("{path:?}: {error}"));
        assert!(map.valid_count() > 0, "{path:?}");
    }
}

#[test]
fn softgauge_example_size_scales_and_values() {
    let map = sample("sdf-1.sdf");
    assert_eq!((map.nx(), map.ny()), (7, 4));
    assert_eq!((map.dx(), map.dy()), (1.0e-6, 1.0e-6));
    // SurfaceTopography's physical size is nx dx x ny dy.
    let size = (map.nx() as f64 * map.dx(), map.ny() as f64 * map.dy());
    assert!(
        (size.0 - 7e-6).abs() < 1e-18 && (size.1 - 4e-6).abs() < 1e-18,
        "{size:?}"
    );
    assert_eq!(map.valid_count(), 28);
    // Values straight from the data record, times Zscale = 1e-6.
    assert!((map.get(0, 0) - 1.0e-6).abs() < 1e-18);
    assert!(
        (map.get(1, 0) - 0.99874e-6).abs() < 1e-18,
        "x runs along a profile"
    );
    assert!((map.get(0, 1) - 0.99874e-6).abs() < 1e-18);
    assert!((map.get(5, 3) - 0.94907e-6).abs() < 1e-18, "last profile");
    assert_eq!(map.metadata.title.as_deref(), Some("S2 Softgauges Example"));
    assert_eq!(map.metadata.instrument.as_deref(), Some("ISOTC213"));
    assert_eq!(map.metadata.source_format.as_deref(), Some("SDF"));
}

/// sdfio's expected ramp: (30 j + i) nm, NaN at (29, 0).
fn assert_ramp(map: &HeightMap, tolerance: f64, name: &str) {
    assert_eq!((map.nx(), map.ny()), (30, 20), "{name}");
    assert!(
        (map.dx() - 1e-6).abs() < 1e-18 && (map.dy() - 1e-6).abs() < 1e-18,
        "{name}"
    );
    assert_eq!(map.valid_count(), 599, "{name}");
    for j in 0..20 {
        for i in 0..30 {
            let got = map.get(i, j);
            if (i, j) == (29, 0) {
                assert!(got.is_nan(), "{name}: the non-measured point is masked");
            } else {
                let want = (30 * j + i) as f64 * 1e-9;
                assert!(
                    (got - want).abs() <= tolerance,
                    "{name} ({i}, {j}): {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn input_file_is_sdfio_ramp() {
    // Written by sdfio with 15 significant digits: exact to ~1e-24 m.
    assert_ramp(
        &sample("input_iso2_ascii.sdf"),
        1e-21,
        "input_iso2_ascii.sdf",
    );
}

#[test]
fn mountainsmap_reexports_match_the_input() {
    let input = sample("input_iso2_ascii.sdf");
    let names = mm11_names();
    assert_eq!(names.len(), 8, "{names:?}");
    for name in &names {
        let map = sample(name);
        // sdfio's interop tolerance.
        assert_ramp(&map, 1e-13, name);
        assert_eq!(
            (map.nx(), map.ny(), map.dx(), map.dy()),
            (input.nx(), input.ny(), input.dx(), input.dy()),
            "{name}"
        );
        assert_eq!(map.mask(), input.mask(), "{name}");
        if name.contains("int32") {
            // Integer export at Zscale = 1e-14 m: the input is recovered within the quantisation.
            for (got, want) in map.heights().iter().zip(input.heights()) {
                assert!(
                    got.is_nan() || (got - want).abs() <= 0.5e-14,
                    "{name}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn ascii_and_binary_exports_of_the_same_data_agree() {
    // The README: ASCII binary64 carries 6 decimals of the Zscale = 1e-12 m unit, so ASCII and
    // binary differ by at most 5e-19 m; int32 exports must agree exactly.
    for (a, b, tolerance) in [
        (
            "mm11_iso1_ascii_binary64.sdf",
            "mm11_iso1_binary_binary64.sdf",
            5e-19,
        ),
        (
            "mm11_iso2_ascii_binary64.sdf",
            "mm11_iso2_binary_binary64.sdf",
            5e-19,
        ),
        (
            "mm11_iso1_binary_binary64.sdf",
            "mm11_iso2_binary_binary64.sdf",
            0.0,
        ),
        (
            "mm11_iso1_ascii_int32.sdf",
            "mm11_iso1_binary_int32.sdf",
            0.0,
        ),
        (
            "mm11_iso2_ascii_int32.sdf",
            "mm11_iso2_binary_int32.sdf",
            0.0,
        ),
    ] {
        let (first, second) = (sample(a), sample(b));
        assert_eq!(first.mask(), second.mask());
        for (x, y) in first.heights().iter().zip(second.heights()) {
            assert!(
                x.is_nan() || (x - y).abs() <= tolerance,
                "{a} vs {b}: {x} vs {y}"
            );
        }
    }
}

#[test]
fn truncated_samples_are_typed_errors() {
    for (name, cuts) in [
        ("mm11_iso1_binary_int32.sdf", vec![40, 81, 81 + 2399]),
        ("mm11_iso2_binary_binary64.sdf", vec![84, 85 + 4000]),
        ("input_iso2_ascii.sdf", vec![100, 5000]),
    ] {
        let bytes = std::fs::read(format!("{DIRECTORY}/{name}")).unwrap();
        for cut in cuts {
            match read_bytes(&bytes[..cut], None, &ReadOptions::default()) {
                Err(FormatError::Truncated { .. }) => {}
                other => panic!("{name} cut at {cut}: {other:?}"),
            }
        }
    }
}

const DAMAGE_SAMPLES: [&str; 4] = [
    "tests/data/sdf/sdf-1.sdf",
    "tests/data/sdf/input_iso2_ascii.sdf",
    "tests/data/sdf/mm11_iso1_binary_int32.sdf",
    "tests/data/sdf/mm11_iso2_binary_binary64.sdf",
];

/// Damaged copies (cut anywhere, header bytes overwritten) give a map or a typed error, never a
/// panic.
#[test]
fn damaged_copies_never_panic() {
    common::damaged_copies_never_panic(&DAMAGE_SAMPLES);
}
