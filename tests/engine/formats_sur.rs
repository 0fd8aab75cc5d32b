//! Digital Surf SUR reader against the real sample `tests/data/sur/sur-2.sur`.
//!
//! Independent expectations:
//! - SurfaceTopography `test/IO/test_sur.py`, `test_sur_non_measured_points`: sur-2.sur has 117
//!   non-measured points (marked by zmin - 2), and the lowest valid height is zmin x z spacing.
//! - The header as Gwyddion's `surffile.c` and SurfaceTopography read it: 563 points per line,
//!   484 lines, x and y spacing 0.003484 mm, z spacing 1.0e-7 mm (f32), zmin = 89120, all units mm.

use crate::common;

use gonio::formats::{detect_format, load, read_bytes, Format, FormatError, Limits, ReadOptions};
use std::io::Write;

const SAMPLE: &str = "tests/data/sur/sur-2.sur";
const HEADER_SIZE: usize = 512;

fn relative_error(got: f64, want: f64) -> f64 {
    ((got - want) / want).abs()
}

/// The sample re-encoded as DSCOMPRESSED, its points split over `streams` zlib streams.
fn compressed_sample(streams: usize) -> Vec<u8> {
    let bytes = std::fs::read(SAMPLE).unwrap();
    let (header, points) = bytes.split_at(HEADER_SIZE);
    let mut out = header.to_vec();
    out[..12].copy_from_slice(b"DSCOMPRESSED");
    // Whole 4-byte points per stream.
    let length = (points.len() / 4).div_ceil(streams) * 4;
    let zipped: Vec<Vec<u8>> = points
        .chunks(length)
        .map(|part| {
            let mut encoder =
                flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
            encoder.write_all(part).unwrap();
            encoder.finish().unwrap()
        })
        .collect();
    out.extend((zipped.len() as u32).to_le_bytes());
    for (part, zip) in points.chunks(length).zip(&zipped) {
        out.extend((part.len() as u32).to_le_bytes());
        out.extend((zip.len() as u32).to_le_bytes());
    }
    for zip in &zipped {
        out.extend(zip);
    }
    out
}

#[test]
fn detected_from_content() {
    let bytes = std::fs::read(SAMPLE).unwrap();
    assert_eq!(detect_format(&bytes, None), Some(Format::Sur));
    assert_eq!(
        detect_format(&compressed_sample(2), None),
        Some(Format::Sur)
    );
}

#[test]
fn size_spacing_and_non_measured_points() {
    let map = load(SAMPLE, &ReadOptions::default()).unwrap();
    assert_eq!((map.nx(), map.ny()), (563, 484));
    // 0.003484 mm stored as f32.
    assert!(
        relative_error(map.dx(), 3.484e-6) < 1e-6,
        "dx = {}",
        map.dx()
    );
    assert!(
        relative_error(map.dy(), 3.484e-6) < 1e-6,
        "dy = {}",
        map.dy()
    );
    let masked = map.nx() * map.ny() - map.valid_count();
    assert!(masked > 0);
    assert_eq!(
        masked, 117,
        "SurfaceTopography test_sur_non_measured_points"
    );
    // Lowest valid height = zmin x dz = 89120 x 1.0e-7 mm (SurfaceTopography checks this too).
    let (low, high) = map.height_range().unwrap();
    assert!(relative_error(low, 89120.0 * 1.0e-10) < 1e-6, "min {low}");
    // zmax = 103880 bounds the valid heights from above.
    assert!(high <= 103880.0 * 1.0000001e-10, "max {high}");
    assert_eq!(map.metadata.source_format.as_deref(), Some("SUR"));
}

#[test]
fn compressed_variant_reads_identically() {
    let plain = load(SAMPLE, &ReadOptions::default()).unwrap();
    for streams in [1, 3] {
        let map = read_bytes(&compressed_sample(streams), None, &ReadOptions::default()).unwrap();
        assert_eq!(
            (map.nx(), map.ny(), map.dx(), map.dy()),
            (563, 484, plain.dx(), plain.dy())
        );
        assert_eq!(map.mask(), plain.mask(), "{streams} streams");
        let same = map
            .heights()
            .iter()
            .zip(plain.heights())
            .all(|(a, b)| a == b || (a.is_nan() && b.is_nan()));
        assert!(same, "{streams} streams");
    }
}

#[test]
fn decompressed_size_is_capped() {
    let options = ReadOptions {
        limits: Limits {
            max_decompressed_bytes: 1 << 20,
            ..Limits::default()
        },
        ..ReadOptions::default()
    };
    // The points take 563 x 484 x 4 = 1 089 968 bytes, just over 1 MiB.
    let error = read_bytes(&compressed_sample(2), None, &options).unwrap_err();
    assert!(error.to_string().contains("limit"), "{error}");
}

#[test]
fn truncation_and_profiles_are_typed_errors() {
    let bytes = std::fs::read(SAMPLE).unwrap();
    for cut in [12, 300, HEADER_SIZE + 1000, bytes.len() - 1] {
        match read_bytes(&bytes[..cut], None, &ReadOptions::default()) {
            Err(FormatError::Truncated { .. }) => {}
            other => panic!("cut at {cut}: {other:?}"),
        }
    }
    let compressed = compressed_sample(3);
    match read_bytes(
        &compressed[..compressed.len() - 10],
        None,
        &ReadOptions::default(),
    ) {
        Err(FormatError::Truncated { .. }) => {}
        other => panic!("{other:?}"),
    }
    // The same file relabelled as a profile (object type 1) is refused as not areal.
    let mut profile = bytes.clone();
    profile[18..20].copy_from_slice(&1u16.to_le_bytes());
    match read_bytes(&profile, None, &ReadOptions::default()) {
        Err(FormatError::NotAnArealMap { .. }) => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn grid_limit_is_checked_first() {
    let options = ReadOptions {
        limits: Limits {
            max_points: 100_000,
            ..Limits::default()
        },
        ..ReadOptions::default()
    };
    match read_bytes(&std::fs::read(SAMPLE).unwrap(), None, &options) {
        Err(FormatError::TooLarge {
            nx: 563, ny: 484, ..
        }) => {}
        other => panic!("{other:?}"),
    }
}

const DAMAGE_SAMPLES: [&str; 1] = [SAMPLE];

/// Damaged copies (cut anywhere, header bytes overwritten) give a map or a typed error, never a
/// panic.
#[test]
fn damaged_copies_never_panic() {
    common::damaged_copies_never_panic(&DAMAGE_SAMPLES);
}

/// The RMS of a profile's valid heights about their mean, and how many there are.
pub(crate) fn profile_rms(heights: impl Iterator<Item = f64>) -> (f64, usize) {
    let valid: Vec<f64> = heights.filter(|h| h.is_finite()).collect();
    let n = valid.len() as f64;
    let mean = valid.iter().sum::<f64>() / n;
    let rms = (valid.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / n).sqrt();
    (rms, valid.len())
}

/// Rows and columns where the file puts them: the SUR layout (a 512-byte header, then int32
/// points, x fastest, line after line from y = 0, no inversion flag) read here byte by byte and
/// scaled by the header's z spacing (1.0e-7 mm), as SurfaceTopography's reader does (its
/// `test_sur_inversion`: heights = data[y][x] x scale when inversion is 0). Pinned values: raw
/// points at known indices and the RMS of the first and last rows and columns (computed from the
/// raw points with Python's struct module, leaving out the points at zmin - 2), which a row or
/// column flip would swap.
#[test]
fn rows_and_columns_are_where_the_file_puts_them() {
    let map = load(SAMPLE, &ReadOptions::default()).unwrap();
    let (nx, ny) = (563, 484);
    let dz = 1.0e-10;
    for (i, j, raw) in [
        (0, 0, 101477),
        (562, 0, 101139),
        (0, 483, 101275),
        (281, 242, 101589),
        (100, 400, 101493),
    ] {
        let got = map.get(i, j);
        assert!(
            relative_error(got, raw as f64 * dz) < 1e-6,
            "({i}, {j}): {got} vs {raw} x dz"
        );
    }
    let row = |j: usize| profile_rms((0..nx).map(|i| map.get(i, j)));
    let column = |i: usize| profile_rms((0..ny).map(|j| map.get(i, j)));
    for ((rms, count), (want, want_count)) in [
        (row(0), (170.17201728880238, 559)),
        (row(483), (36.6368817202456, 555)),
        (column(0), (153.06944351427765, 484)),
        (column(562), (155.67705547024673, 474)),
    ] {
        assert_eq!(count, want_count);
        assert!(
            relative_error(rms, want * dz) < 1e-5,
            "{rms} vs {want} x dz"
        );
    }
    // Every point against the raw bytes: masked (zmin - 2 = 89118) or raw x dz.
    let bytes = std::fs::read(SAMPLE).unwrap();
    for (k, raw) in bytes[HEADER_SIZE..HEADER_SIZE + 4 * nx * ny]
        .chunks_exact(4)
        .map(|b| i32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .enumerate()
    {
        let got = map.heights()[k];
        if raw == 89118 {
            assert!(got.is_nan(), "point {k}");
        } else {
            assert!(relative_error(got, raw as f64 * dz) < 1e-6, "point {k}");
        }
    }
}
