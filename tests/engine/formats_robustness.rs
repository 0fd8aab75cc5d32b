//! Robustness of every reader: every file under tests/data, truncated at many offsets and with
//! bytes overwritten at seeded positions, goes through `gonio::formats::read_bytes`. Errors are
//! expected; a panic is a bug. Each panic is caught with `catch_unwind` and reported with the
//! file, the mutation and the panic message, and the test fails listing them all.
//!
//! Generated PNG, TIFF and GWY files are mutated too, since tests/data holds no image.

use crate::common::panic_message;
use gonio::formats::{read_bytes, ReadOptions};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use std::io::Cursor;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Files larger than this get fewer mutations, to keep the debug run short.
const LARGE_FILE: usize = 1 << 20;
/// A single read slower than this is reported (not failed: debug timings vary).
const SLOW_READ: Duration = Duration::from_secs(3);

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            files_under(&path, out);
        } else {
            out.push(path);
        }
    }
}

/// Offsets to truncate at: the first bytes, typical header sizes, evenly spread offsets and the
/// last byte.
fn truncation_offsets(len: usize, spread: usize) -> Vec<usize> {
    let mut offsets = vec![
        0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 64, 100, 128, 256, 512, 1024, 2048, 4096,
    ];
    offsets.extend((1..=spread).map(|k| k * len / (spread + 1)));
    offsets.push(len.saturating_sub(1));
    offsets.retain(|&o| o < len);
    offsets.sort_unstable();
    offsets.dedup();
    offsets
}

/// A deterministic seed from the file name (FNV-1a).
fn seed(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Reads with the options of the brief: a spacing given, everything else default.
fn read_all_formats(bytes: &[u8], extension: Option<&str>) -> Result<String, String> {
    let options = ReadOptions {
        spacing: Some((1e-6, 1e-6)),
        ..Default::default()
    };
    read_bytes(bytes, extension, &options)
        .map(|map| format!("{} x {}", map.nx(), map.ny()))
        .map_err(|e| e.to_string())
}

/// Mutates `bytes` in many ways, passing each version to `read`; returns one line per panic
/// (and per slow read, separately).
fn mutate(
    name: &str,
    bytes: &[u8],
    read: &dyn Fn(&[u8]) -> Result<String, String>,
) -> (Vec<String>, Vec<String>) {
    let mut panics = Vec::new();
    let mut slow = Vec::new();
    let mut readable = 0usize;
    let mut attempts = 0usize;
    let mut attempt = |what: String, input: &[u8]| {
        let start = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| read(input)));
        attempts += 1;
        if what == "unmodified" {
            eprintln!("{name}: unmodified: {:?}", outcome.as_ref().ok());
        }
        if let Ok(Ok(_)) = outcome {
            readable += 1;
        }
        let elapsed = start.elapsed();
        if let Err(payload) = outcome {
            panics.push(format!(
                "{name}: {what}: panicked: {}",
                panic_message(payload.as_ref())
            ));
        }
        if elapsed > SLOW_READ {
            slow.push(format!("{name}: {what}: {:.1} s", elapsed.as_secs_f64()));
        }
    };

    let len = bytes.len();
    let large = len > LARGE_FILE;
    attempt("unmodified".to_string(), bytes);
    for offset in truncation_offsets(len, if large { 12 } else { 40 }) {
        attempt(format!("truncated at {offset}"), &bytes[..offset]);
    }
    if len == 0 {
        return (panics, slow);
    }
    let mut rng = Pcg64::seed_from_u64(seed(name));
    let header = len.min(2048);
    let flips = if large { 12 } else { 40 };
    for k in 0..flips {
        // Half of the flips hit the header, where the sizes and counts are.
        let position = if k % 2 == 0 {
            rng.random_range(0..header)
        } else {
            rng.random_range(0..len)
        };
        let mask: u8 = rng.random_range(1..=255);
        let mut mutated = bytes.to_vec();
        mutated[position] ^= mask;
        attempt(format!("byte {position} xor {mask:#04x}"), &mutated);
    }
    // Counts and sizes set to extremes: 0, 0x7fffffff, 0xffffffff (4-byte stamps in the header).
    let stamps = if large { 4 } else { 10 };
    for stamp in [0u32, 0x7fff_ffff, u32::MAX] {
        for _ in 0..stamps {
            if len < 4 {
                break;
            }
            let position = rng.random_range(0..=header.min(len - 4).max(1) - 1);
            let mut mutated = bytes.to_vec();
            mutated[position..position + 4].copy_from_slice(&stamp.to_le_bytes());
            attempt(
                format!("bytes {position}..{} set to {stamp:#010x}", position + 4),
                &mutated,
            );
        }
    }
    eprintln!("{name}: {attempts} reads, {readable} gave a map");
    (panics, slow)
}

fn check_folder(folder: &str) {
    let root = data_dir();
    let mut files = Vec::new();
    if folder.is_empty() {
        // Files directly in tests/data (README-like text).
        for entry in std::fs::read_dir(&root).unwrap() {
            let path = entry.unwrap().path();
            if path.is_file() {
                files.push(path);
            }
        }
        files.sort();
    } else {
        files_under(&root.join(folder), &mut files);
    }
    assert!(!files.is_empty(), "no files in tests/data/{folder}");
    let mut panics = Vec::new();
    for path in &files {
        let bytes = std::fs::read(path).unwrap();
        let name = path.strip_prefix(&root).unwrap().display().to_string();
        let extension = path.extension().and_then(|e| e.to_str());
        let (p, slow) = mutate(&name, &bytes, &|input| read_all_formats(input, extension));
        for line in &slow {
            eprintln!("slow read: {line}");
        }
        panics.extend(p);
    }
    assert!(
        panics.is_empty(),
        "{} mutated inputs panicked:\n{}",
        panics.len(),
        panics.join("\n")
    );
}

#[test]
fn mutated_al3d_files_do_not_panic() {
    check_folder("al3d");
}

#[test]
fn mutated_x3p_files_do_not_panic() {
    check_folder("x3p");
}

#[test]
fn mutated_sur_files_do_not_panic() {
    check_folder("sur");
}

#[test]
fn mutated_sdf_files_do_not_panic() {
    check_folder("sdf");
}

#[test]
fn mutated_gwy_files_do_not_panic() {
    check_folder("gwy");
}

#[test]
fn mutated_ascii_files_do_not_panic() {
    check_folder("ascii");
}

#[test]
fn mutated_top_level_files_do_not_panic() {
    check_folder("");
}

/// Inserts Gwyddion's scale keys as tEXt chunks after IHDR (8-byte signature + 25-byte chunk).
fn with_gwyddion_keys(png: &[u8]) -> Vec<u8> {
    let mut out = png[..33].to_vec();
    for (key, value) in [
        ("Gwy::XReal", "6.4e-05"),
        ("Gwy::YReal", "4.8e-05"),
        ("Gwy::XYUnit", "m"),
        ("Gwy::ZMin", "0"),
        ("Gwy::ZMax", "1e-06"),
        ("Gwy::ZUnit", "m"),
    ] {
        let typed = [b"tEXt".as_slice(), key.as_bytes(), b"\0", value.as_bytes()].concat();
        out.extend_from_slice(&((typed.len() - 4) as u32).to_be_bytes());
        let mut crc = flate2::Crc::new();
        crc.update(&typed);
        out.extend_from_slice(&typed);
        out.extend_from_slice(&crc.sum().to_be_bytes());
    }
    out.extend_from_slice(&png[33..]);
    out
}

#[test]
fn mutated_generated_images_do_not_panic() {
    let levels: Vec<u16> = (0..64 * 48).map(|k| (k * 37 % 65536) as u16).collect();
    let buffer =
        image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(64, 48, levels.clone()).unwrap();
    let mut png = Vec::new();
    image::DynamicImage::ImageLuma16(buffer)
        .write_to(&mut Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let mut tiff16 = Cursor::new(Vec::new());
    tiff::encoder::TiffEncoder::new(&mut tiff16)
        .unwrap()
        .write_image::<tiff::encoder::colortype::Gray16>(64, 48, &levels)
        .unwrap();
    let floats: Vec<f32> = levels.iter().map(|&l| f32::from(l) * 1e-9).collect();
    let mut tiff32 = Cursor::new(Vec::new());
    tiff::encoder::TiffEncoder::new(&mut tiff32)
        .unwrap()
        .write_image::<tiff::encoder::colortype::Gray32Float>(64, 48, &floats)
        .unwrap();
    let png_with_keys = with_gwyddion_keys(&png);
    // A height scale too, so that the scaling after decoding runs as well.
    let options = ReadOptions {
        spacing: Some((1e-6, 1e-6)),
        z_scale: Some(1e-9),
        ..Default::default()
    };
    let read = |input: &[u8]| {
        read_bytes(input, None, &options)
            .map(|map| format!("{} x {}", map.nx(), map.ny()))
            .map_err(|e| e.to_string())
    };
    assert!(read(&png_with_keys).is_ok());
    let mut panics = Vec::new();
    for (name, bytes) in [
        ("generated 16-bit PNG", png),
        ("generated 16-bit PNG with Gwyddion keys", png_with_keys),
        ("generated 16-bit TIFF", tiff16.into_inner()),
        ("generated float TIFF", tiff32.into_inner()),
    ] {
        panics.extend(mutate(name, &bytes, &read).0);
    }
    assert!(
        panics.is_empty(),
        "{} mutated inputs panicked:\n{}",
        panics.len(),
        panics.join("\n")
    );
}
