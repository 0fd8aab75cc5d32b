//! Alicona AL3D reader against the real sample `tests/data/al3d/al3d-1.al3d`.
//!
//! Independent expectations:
//! - tests/data/REFERENCE-VALUES.md (surfalize 0.19.2 / Gwyddion algorithms, cross-checked with
//!   SurfaceTopography 1.27.1): 200 x 296 points at dx = dy = 0.438027 um; raw Sa = 6.39404 um,
//!   Sq = 7.68827 um.
//! - SurfaceTopography `test/IO/test_al3d.py`: rms_height_from_profile = 3.915731160953795e-06 m
//!   (profiles along x, each levelled by its mean) and 6.620876133506353e-06 m for the transposed
//!   map (profiles along y). These two fix the orientation: the transposed reading swaps them.

use crate::common;

use gonio::formats::{detect_format, load, read_bytes, Format, FormatError, ReadOptions};
use gonio::surface::HeightMap;

const SAMPLE: &str = "tests/data/al3d/al3d-1.al3d";

fn sample() -> HeightMap {
    load(SAMPLE, &ReadOptions::default()).unwrap()
}

fn relative_error(got: f64, want: f64) -> f64 {
    ((got - want) / want).abs()
}

/// RMS of the heights about the mean of each profile; `along_x` takes rows as profiles.
fn rms_from_profiles(map: &HeightMap, along_x: bool) -> f64 {
    let (outer, inner) = if along_x {
        (map.ny(), map.nx())
    } else {
        (map.nx(), map.ny())
    };
    let at = |o: usize, k: usize| {
        if along_x {
            map.get(k, o)
        } else {
            map.get(o, k)
        }
    };
    let mut sum = 0.0;
    for o in 0..outer {
        let mean = (0..inner).map(|k| at(o, k)).sum::<f64>() / inner as f64;
        sum += (0..inner).map(|k| (at(o, k) - mean).powi(2)).sum::<f64>();
    }
    (sum / (outer * inner) as f64).sqrt()
}

#[test]
fn detected_from_content() {
    let bytes = std::fs::read(SAMPLE).unwrap();
    assert_eq!(detect_format(&bytes, None), Some(Format::Al3d));
    assert_eq!(detect_format(&bytes, Some("txt")), Some(Format::Al3d));
}

#[test]
fn size_spacing_and_metadata() {
    let map = sample();
    assert_eq!((map.nx(), map.ny()), (200, 296));
    assert!(relative_error(map.dx(), 0.438027e-6) < 1e-6);
    assert!(relative_error(map.dy(), 0.438027e-6) < 1e-6);
    assert_eq!(
        map.valid_count(),
        200 * 296,
        "this sample has no invalid pixel"
    );
    assert_eq!(
        map.metadata.instrument.as_deref(),
        Some("Alicona InfiniteFocus")
    );
    assert_eq!(map.metadata.source_format.as_deref(), Some("AL3D"));
}

#[test]
fn raw_roughness_matches_reference_values() {
    let map = sample();
    let heights = map.heights();
    let n = heights.len() as f64;
    let mean = heights.iter().sum::<f64>() / n;
    let sq = (heights.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / n).sqrt();
    let sa = heights.iter().map(|h| (h - mean).abs()).sum::<f64>() / n;
    // REFERENCE-VALUES.md gives 6 significant digits.
    assert!(relative_error(sq, 7.68827e-6) < 2e-6, "Sq = {sq}");
    assert!(relative_error(sa, 6.39404e-6) < 2e-6, "Sa = {sa}");
    // Absolute heights in metres: the stage sits about 76 mm up.
    assert!((0.07..0.08).contains(&mean), "mean height {mean} m");
}

#[test]
fn orientation_matches_surface_topography_profiles() {
    let map = sample();
    // SurfaceTopography computes in f32 arithmetic; 1e-5 relative separates the two directions
    // (they differ by 70 %) with a wide margin.
    let along_x = rms_from_profiles(&map, true);
    let along_y = rms_from_profiles(&map, false);
    assert!(
        relative_error(along_x, 3.915731160953795e-06) < 1e-5,
        "{along_x}"
    );
    assert!(
        relative_error(along_y, 6.620876133506353e-06) < 1e-5,
        "{along_y}"
    );
}

#[test]
fn every_truncation_is_a_typed_error() {
    let bytes = std::fs::read(SAMPLE).unwrap();
    // Inside the tags, inside the comment, inside the depth image.
    for cut in [17, 100, 1100, 1261 + 4 * 200 * 100] {
        match read_bytes(&bytes[..cut], Some("al3d"), &ReadOptions::default()) {
            Err(FormatError::Truncated { .. }) => {}
            other => panic!("cut at {cut}: {other:?}"),
        }
    }
}

const DAMAGE_SAMPLES: [&str; 1] = [SAMPLE];

/// Damaged copies (cut anywhere, header bytes overwritten) give a map or a typed error, never a
/// panic.
#[test]
fn damaged_copies_never_panic() {
    common::damaged_copies_never_panic(&DAMAGE_SAMPLES);
}
