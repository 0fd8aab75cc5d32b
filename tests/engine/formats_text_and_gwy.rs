//! Readers of the Gwyddion native file, the Gwyddion ASCII export, plain ASCII matrices,
//! x y z triplets and greyscale height images, checked on the sample files in tests/data and
//! on files built here with known content.

use crate::common::data_bytes as data;
use gonio::formats::{
    detect_format, read_bytes, read_format, Format, FormatError, Limits, ReadOptions,
};
use std::io::Cursor;

fn close(a: f64, b: f64, relative: f64) -> bool {
    (a - b).abs() <= relative * a.abs().max(b.abs())
}

fn with_spacing(dx: f64, dy: f64) -> ReadOptions {
    ReadOptions {
        spacing: Some((dx, dy)),
        ..Default::default()
    }
}

// ---------------------------------------------------------------- GWY

/// Serialises GWY objects and components (Gwyddion user guide, "Format of Gwyddion Files").
mod gwy_writer {
    pub fn object(type_name: &str, components: &[Vec<u8>]) -> Vec<u8> {
        let body: Vec<u8> = components.concat();
        let mut out = type_name.as_bytes().to_vec();
        out.push(0);
        out.extend_from_slice(&(body.len() as u32).to_le_bytes());
        out.extend_from_slice(&body);
        out
    }
    fn head(name: &str, kind: u8) -> Vec<u8> {
        let mut out = name.as_bytes().to_vec();
        out.push(0);
        out.push(kind);
        out
    }
    pub fn int(name: &str, v: i32) -> Vec<u8> {
        [head(name, b'i'), v.to_le_bytes().to_vec()].concat()
    }
    pub fn double(name: &str, v: f64) -> Vec<u8> {
        [head(name, b'd'), v.to_le_bytes().to_vec()].concat()
    }
    pub fn string(name: &str, v: &str) -> Vec<u8> {
        [head(name, b's'), v.as_bytes().to_vec(), vec![0]].concat()
    }
    pub fn obj(name: &str, object: Vec<u8>) -> Vec<u8> {
        [head(name, b'o'), object].concat()
    }
    pub fn doubles(name: &str, v: &[f64]) -> Vec<u8> {
        let mut out = head(name, b'D');
        out.extend_from_slice(&(v.len() as u32).to_le_bytes());
        for x in v {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out
    }
    pub fn strings(name: &str, v: &[&str]) -> Vec<u8> {
        let mut out = head(name, b'S');
        out.extend_from_slice(&(v.len() as u32).to_le_bytes());
        for s in v {
            out.extend_from_slice(s.as_bytes());
            out.push(0);
        }
        out
    }
    pub fn unit(name: &str, unit: &str) -> Vec<u8> {
        obj(name, object("GwySIUnit", &[string("unitstr", unit)]))
    }
    #[allow(clippy::too_many_arguments)]
    pub fn field(
        xres: i32,
        yres: i32,
        xreal: f64,
        yreal: f64,
        xy: &str,
        z: &str,
        values: &[f64],
    ) -> Vec<u8> {
        object(
            "GwyDataField",
            &[
                int("xres", xres),
                int("yres", yres),
                double("xreal", xreal),
                double("yreal", yreal),
                unit("si_unit_xy", xy),
                unit("si_unit_z", z),
                doubles("data", values),
            ],
        )
    }
    pub fn file(components: &[Vec<u8>]) -> Vec<u8> {
        [b"GWYP".to_vec(), object("GwyContainer", components)].concat()
    }
}

#[test]
fn gwy_sample_is_read_with_its_units_warning() {
    let bytes = data("gwy/test.gwy");
    assert_eq!(detect_format(&bytes, Some("gwy")), Some(Format::Gwy));
    let map = read_bytes(&bytes, Some("gwy"), &ReadOptions::default()).unwrap();
    // SOURCES.md: 128 x 128, no units; xreal = yreal = 128 (unitless, taken as metres).
    assert_eq!((map.nx(), map.ny()), (128, 128));
    assert!(close(map.dx(), 1.0, 1e-12) && close(map.dy(), 1.0, 1e-12));
    assert_eq!(map.metadata.title.as_deref(), Some("Test"));
    assert!(
        map.metadata.warnings.iter().any(|w| w.contains("no units")),
        "{:?}",
        map.metadata.warnings
    );
    // Independent decoding of the data array: the component "data", type 'D', u32 count, doubles.
    let at = bytes.windows(6).position(|w| w == b"data\0D").unwrap() + 6;
    let count = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    assert_eq!(count, 128 * 128);
    for (k, chunk) in bytes[at + 4..at + 4 + 8 * count]
        .chunks_exact(8)
        .enumerate()
    {
        let expected = f64::from_le_bytes(chunk.try_into().unwrap());
        assert_eq!(map.get(k % 128, k / 128), expected, "point {k}");
    }
}

#[test]
fn gwy_with_a_huge_count_fails_fast() {
    let mut bytes = data("gwy/test.gwy");
    // The watch sees the reader's allocations: the intact file's 128 x 128 doubles.
    let (intact, largest) =
        crate::common::largest_allocation(|| read_bytes(&bytes, None, &ReadOptions::default()));
    assert!(intact.is_ok() && largest >= 128 * 128 * 8, "{largest}");
    let at = bytes.windows(6).position(|w| w == b"data\0D").unwrap() + 6;
    bytes[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    // Refused before anything of the declared 34 GB is allocated: no single allocation beyond
    // a few times the 130 kB file (counted, not timed).
    let (outcome, largest) =
        crate::common::largest_allocation(|| read_bytes(&bytes, None, &ReadOptions::default()));
    let error = outcome.unwrap_err();
    assert!(
        largest < 4 * bytes.len(),
        "{largest} bytes allocated at once"
    );
    assert!(matches!(error, FormatError::Truncated { .. }), "{error}");
    // The container's own size.
    let mut bytes = data("gwy/test.gwy");
    bytes[17..21].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(read_bytes(&bytes, None, &ReadOptions::default()).is_err());
    // Truncated in the data.
    let bytes = data("gwy/test.gwy");
    assert!(matches!(
        read_bytes(&bytes[..bytes.len() / 2], None, &ReadOptions::default()),
        Err(FormatError::Truncated { .. })
    ));
}

#[test]
fn gwy_units_mask_and_channel_choice() {
    use gwy_writer::*;
    let values = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    let file = file(&[
        string("/0/data/title", "Phase"),
        obj("/0/data", field(3, 2, 3.0, 2.0, "µm", "deg", &values)),
        strings("/0/data/log", &["a", "b"]),
        string("/1/data/title", "Height"),
        obj("/1/data", field(3, 2, 3.0, 2.0, "µm", "nm", &values)),
        obj(
            "/1/mask",
            field(3, 2, 3.0, 2.0, "µm", "", &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
        ),
    ]);
    let map = read_format(Format::Gwy, &file, &ReadOptions::default()).unwrap();
    assert_eq!(map.metadata.title.as_deref(), Some("Height"));
    assert_eq!((map.nx(), map.ny()), (3, 2));
    assert!(close(map.dx(), 1e-6, 1e-12) && close(map.dy(), 1e-6, 1e-12));
    assert!(close(map.get(1, 0), 2e-9, 1e-12));
    assert!(close(map.get(2, 1), 6e-9, 1e-12));
    assert!(!map.is_valid(2, 0), "the mask marks (2, 0)");
    assert_eq!(map.valid_count(), 5);
    assert!(
        map.metadata.warnings.is_empty(),
        "{:?}",
        map.metadata.warnings
    );

    // Both channels listed under their Gwyddion numbers; the phase can be named but not read,
    // and a second height channel is read when asked for.
    let channels =
        gonio::formats::list_channels(&file, Some("gwy"), &ReadOptions::default()).unwrap();
    let listed: Vec<(usize, &str, bool)> = channels
        .iter()
        .map(|c| (c.index, c.name.as_str(), c.topography))
        .collect();
    assert_eq!(listed, [(0, "Phase", false), (1, "Height", true)]);
    assert_eq!(map.metadata.channel.as_deref(), Some("Height"));
    let asked = |choice: &str| ReadOptions {
        channel: choice.parse().unwrap(),
        ..ReadOptions::default()
    };
    assert!(matches!(
        read_format(Format::Gwy, &file, &asked("Phase")),
        Err(FormatError::NotAnArealMap { .. })
    ));
    assert!(matches!(
        read_format(Format::Gwy, &file, &asked("7")),
        Err(FormatError::NoSuchChannel { .. })
    ));
    let doubled: Vec<f64> = values.iter().map(|v| 2.0 * v).collect();
    let two_heights = gwy_writer::file(&[
        string("/0/data/title", "Height"),
        obj("/0/data", field(3, 2, 3.0, 2.0, "µm", "nm", &values)),
        string("/2/data/title", "Height retrace"),
        obj("/2/data", field(3, 2, 3.0, 2.0, "µm", "nm", &doubled)),
    ]);
    let retrace = read_format(Format::Gwy, &two_heights, &asked("2")).unwrap();
    assert!(close(retrace.get(1, 0), 4e-9, 1e-12));
    let by_name = read_format(Format::Gwy, &two_heights, &asked("height retrace")).unwrap();
    assert_eq!(by_name.heights(), retrace.heights());
    let default = read_format(Format::Gwy, &two_heights, &ReadOptions::default()).unwrap();
    assert!(close(default.get(1, 0), 2e-9, 1e-12));

    // Only a non-height channel: refused.
    let only_phase = gwy_writer::file(&[obj("/0/data", field(3, 2, 3.0, 2.0, "m", "V", &values))]);
    assert!(matches!(
        read_format(Format::Gwy, &only_phase, &ReadOptions::default()),
        Err(FormatError::NotAnArealMap { .. })
    ));
    // Wrong value count.
    let short = gwy_writer::file(&[obj(
        "/0/data",
        field(3, 2, 3.0, 2.0, "m", "m", &values[..5]),
    )]);
    assert!(matches!(
        read_format(Format::Gwy, &short, &ReadOptions::default()),
        Err(FormatError::Corrupt { .. })
    ));
    // Dimensions beyond the limit are refused before anything is allocated.
    let options = ReadOptions {
        limits: Limits {
            max_points: 5,
            ..Limits::default()
        },
        ..Default::default()
    };
    assert!(matches!(
        read_format(Format::Gwy, &file, &options),
        Err(FormatError::TooLarge { .. })
    ));
}

// ---------------------------------------------------------------- Gwyddion ASCII

#[test]
fn gwyddion_ascii_exports_english_and_german() {
    for name in [
        "ascii/gwyddion-export-english.txt",
        "ascii/gwyddion-export-german.txt",
    ] {
        let bytes = data(name);
        assert_eq!(
            detect_format(&bytes, Some("txt")),
            Some(Format::GwyddionAscii),
            "{name}"
        );
        let map = read_bytes(&bytes, Some("txt"), &ReadOptions::default()).unwrap();
        // Header: Width 12.34 µm, Height 5678.9 nm, values in m; data 3 columns x 4 rows.
        assert_eq!((map.nx(), map.ny()), (3, 4), "{name}");
        assert!(
            close(map.dx(), 12.34e-6 / 3.0, 1e-12),
            "{name}: dx = {}",
            map.dx()
        );
        assert!(
            close(map.dy(), 5678.9e-9 / 4.0, 1e-12),
            "{name}: dy = {}",
            map.dy()
        );
        assert_eq!(map.get(1, 0), 1.5);
        assert_eq!(map.get(2, 1), -6.0);
        assert_eq!(map.get(0, 3), 9.0);
        assert_eq!(
            map.metadata.title.as_deref(),
            Some("My Channel Name"),
            "{name}"
        );
        assert!(
            map.metadata.warnings.is_empty(),
            "{name}: {:?}",
            map.metadata.warnings
        );
    }
}

#[test]
fn gwyddion_ascii_with_decimal_commas_and_micrometre_values() {
    let text = "# Kanal: Höhe\n# Breite: 2,5 µm\n# Höhe: 1,0 um\n# Werteinheit: µm\n1,5\t2,5\n-1,0\t0,25\n";
    let map = read_bytes(text.as_bytes(), None, &ReadOptions::default()).unwrap();
    assert!(close(map.dx(), 1.25e-6, 1e-12));
    assert!(close(map.dy(), 0.5e-6, 1e-12));
    assert!(close(map.get(1, 0), 2.5e-6, 1e-12));
    assert!(close(map.get(1, 1), 0.25e-6, 1e-12));
}

// ---------------------------------------------------------------- ASCII matrix

#[test]
fn ascii_matrix_sample_needs_a_spacing() {
    let bytes = data("ascii/matrix-5.txt");
    assert_eq!(
        detect_format(&bytes, Some("txt")),
        Some(Format::AsciiMatrix)
    );
    assert!(matches!(
        read_bytes(&bytes, Some("txt"), &ReadOptions::default()),
        Err(FormatError::MissingScale { .. })
    ));
    let map = read_bytes(&bytes, Some("txt"), &with_spacing(1e-6, 2e-6)).unwrap();
    // The file: 10 rows of 10 values, five rows of 2 then five rows of 0.
    let text = String::from_utf8(bytes).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
        .collect();
    assert_eq!((map.nx(), map.ny()), (rows[0].len(), rows.len()));
    for (j, row) in rows.iter().enumerate() {
        for (i, &v) in row.iter().enumerate() {
            assert_eq!(map.get(i, j), v);
        }
    }
    assert_eq!((map.dx(), map.dy()), (1e-6, 2e-6));
    assert!(map.metadata.warnings.iter().any(|w| w.contains("metres")));
}

#[test]
fn ascii_matrix_masks_and_row_errors() {
    let options = ReadOptions {
        spacing: Some((1e-6, 1e-6)),
        z_scale: Some(1e-6),
        ..Default::default()
    };
    let map = read_format(Format::AsciiMatrix, b"1;2;3\n4;;NaN\n", &options).unwrap();
    assert_eq!(map.valid_count(), 4);
    assert!(!map.is_valid(1, 1) && !map.is_valid(2, 1));
    assert!(close(map.get(0, 1), 4e-6, 1e-12));
    assert!(map.metadata.warnings.is_empty());
    let error = read_format(Format::AsciiMatrix, b"1 2 3\n4 5\n", &options).unwrap_err();
    assert!(
        matches!(error, FormatError::Corrupt { .. }) && error.to_string().contains("same length"),
        "{error}"
    );
}

// ---------------------------------------------------------------- x y z

#[test]
fn xyz_sample_is_a_regular_grid() {
    let bytes = data("ascii/xyz-1.txt");
    assert_eq!(detect_format(&bytes, Some("txt")), Some(Format::Xyz));
    let map = read_bytes(&bytes, Some("txt"), &ReadOptions::default()).unwrap();
    assert_eq!((map.nx(), map.ny()), (4, 4));
    assert_eq!((map.dx(), map.dy()), (1.0, 1.0));
    // Every line "x y z" must land at column x, row y.
    for line in String::from_utf8(bytes).unwrap().lines() {
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        assert_eq!(map.get(v[0] as usize, v[1] as usize), v[2], "{line}");
    }
}

#[test]
fn xyz_missing_points_are_masked_and_clouds_refused() {
    // A 3 x 2 grid at 0.5 um with one point missing, shuffled, in micrometres.
    let text = "1.0 0.5 3\n0.0 0.0 1\n0.5 0.0 2\n0.0 0.5 4\n1.0 0.0 5\n";
    let options = ReadOptions {
        z_scale: Some(1e-6),
        ..Default::default()
    };
    let map = read_format(Format::Xyz, text.as_bytes(), &options).unwrap();
    assert_eq!((map.nx(), map.ny()), (3, 2));
    assert!(close(map.dx(), 0.5e-6, 1e-9) && close(map.dy(), 0.5e-6, 1e-9));
    assert!(close(map.get(2, 1), 3e-6, 1e-12));
    assert!(close(map.get(2, 0), 5e-6, 1e-12));
    assert!(!map.is_valid(1, 1));
    assert_eq!(map.valid_count(), 5);

    let cloud = "0 0 1\n0.37 0.1 2\n1.0 0.77 3\n0.61 0.3 4\n0.1 1.0 1\n";
    let error = read_format(Format::Xyz, cloud.as_bytes(), &options).unwrap_err();
    assert!(
        matches!(error, FormatError::NotAnArealMap { .. })
            && error.to_string().contains("regular grid"),
        "{error}"
    );

    let limited = ReadOptions {
        limits: Limits {
            max_points: 4,
            ..Limits::default()
        },
        ..options
    };
    assert!(matches!(
        read_format(Format::Xyz, text.as_bytes(), &limited),
        Err(FormatError::TooLarge { .. })
    ));
}

// ---------------------------------------------------------------- images

fn png16(width: u32, height: u32, levels: &[u16]) -> Vec<u8> {
    let buffer =
        image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(width, height, levels.to_vec())
            .unwrap();
    let mut out = Vec::new();
    image::DynamicImage::ImageLuma16(buffer)
        .write_to(&mut Cursor::new(&mut out), image::ImageFormat::Png)
        .unwrap();
    out
}

/// Inserts tEXt chunks right after IHDR (8-byte signature + 25-byte IHDR chunk).
fn with_text(png: &[u8], entries: &[(&str, &str)]) -> Vec<u8> {
    let mut out = png[..33].to_vec();
    for (key, value) in entries {
        let data = [key.as_bytes(), b"\0", value.as_bytes()].concat();
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let typed = [b"tEXt".as_slice(), &data].concat();
        let mut crc = flate2::Crc::new();
        crc.update(&typed);
        out.extend_from_slice(&typed);
        out.extend_from_slice(&crc.sum().to_be_bytes());
    }
    out.extend_from_slice(&png[33..]);
    out
}

#[test]
fn png16_without_keys_uses_the_options() {
    let levels = [0u16, 1000, 65535, 7, 8, 9];
    let png = png16(3, 2, &levels);
    assert_eq!(detect_format(&png, None), Some(Format::Png));
    assert!(matches!(
        read_bytes(&png, None, &with_spacing(1e-6, 1e-6)),
        Err(FormatError::MissingScale { .. })
    ));
    let options = ReadOptions {
        spacing: Some((2e-6, 3e-6)),
        z_scale: Some(1e-9),
        ..Default::default()
    };
    let map = read_bytes(&png, None, &options).unwrap();
    assert_eq!((map.nx(), map.ny()), (3, 2));
    assert_eq!((map.dx(), map.dy()), (2e-6, 3e-6));
    for (k, &level) in levels.iter().enumerate() {
        assert!(close(map.get(k % 3, k / 3), f64::from(level) * 1e-9, 1e-12));
    }
}

#[test]
fn png16_with_gwyddion_keys_is_scaled_by_them() {
    let levels = [0u16, 1000, 65535, 7, 8, 9];
    let png = with_text(
        &png16(3, 2, &levels),
        &[
            ("Gwy::XReal", "6"),
            ("Gwy::YReal", "2"),
            ("Gwy::XYUnit", "µm"),
            ("Gwy::ZMin", "-1e-07"),
            ("Gwy::ZMax", "5.5e-07"),
            ("Gwy::ZUnit", "m"),
            ("Gwy::Title", "Topo"),
        ],
    );
    // Keys win over the options.
    let map = read_bytes(&png, None, &with_spacing(1.0, 1.0)).unwrap();
    assert!(
        close(map.dx(), 2e-6, 1e-12),
        "XReal 6 µm over 3 columns: {}",
        map.dx()
    );
    assert!(
        close(map.dy(), 1e-6, 1e-12),
        "YReal 2 µm over 2 rows: {}",
        map.dy()
    );
    for (k, &level) in levels.iter().enumerate() {
        let expected = -1e-7 + f64::from(level) * (5.5e-7 + 1e-7) / 65535.0;
        assert!(
            close(map.get(k % 3, k / 3), expected, 1e-12),
            "level {level}"
        );
    }
    assert_eq!(map.metadata.title.as_deref(), Some("Topo"));
}

#[test]
fn png_grey_alpha_masks_and_colour_is_refused() {
    let options = ReadOptions {
        spacing: Some((1e-6, 1e-6)),
        z_scale: Some(1e-6),
        ..Default::default()
    };
    let buffer = image::ImageBuffer::<image::LumaA<u8>, Vec<u8>>::from_raw(
        2,
        2,
        vec![10, 255, 20, 0, 30, 255, 40, 255],
    )
    .unwrap();
    let mut png = Vec::new();
    image::DynamicImage::ImageLumaA8(buffer)
        .write_to(&mut Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let map = read_bytes(&png, None, &options).unwrap();
    assert!(!map.is_valid(1, 0));
    assert!(close(map.get(0, 1), 30e-6, 1e-12));

    let rgb = image::RgbImage::from_raw(1, 1, vec![1, 2, 3]).unwrap();
    let mut png = Vec::new();
    image::DynamicImage::ImageRgb8(rgb)
        .write_to(&mut Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    assert!(matches!(
        read_bytes(&png, None, &options),
        Err(FormatError::Unsupported { .. })
    ));
}

#[test]
fn tiff_16_bit_and_float() {
    use tiff::encoder::{colortype, TiffEncoder};
    let mut tiff16 = Cursor::new(Vec::new());
    TiffEncoder::new(&mut tiff16)
        .unwrap()
        .write_image::<colortype::Gray16>(2, 2, &[1, 2, 3, 60000])
        .unwrap();
    let tiff16 = tiff16.into_inner();
    assert_eq!(detect_format(&tiff16, None), Some(Format::Tiff));
    let options = ReadOptions {
        spacing: Some((1e-6, 1e-6)),
        z_scale: Some(1e-9),
        ..Default::default()
    };
    let map = read_bytes(&tiff16, None, &options).unwrap();
    assert!(close(map.get(1, 1), 60000e-9, 1e-12));
    assert!(matches!(
        read_bytes(&tiff16, None, &with_spacing(1e-6, 1e-6)),
        Err(FormatError::MissingScale { .. })
    ));

    let mut float = Cursor::new(Vec::new());
    TiffEncoder::new(&mut float)
        .unwrap()
        .write_image::<colortype::Gray32Float>(3, 1, &[1.5e-6, f32::NAN, -2e-7])
        .unwrap();
    let float = float.into_inner();
    // Float heights without a z scale are taken as metres, with a warning; NaN is masked.
    let map = read_bytes(&float, None, &with_spacing(1e-6, 1e-6)).unwrap();
    assert!(close(map.get(0, 0), f64::from(1.5e-6f32), 1e-12));
    assert!(!map.is_valid(1, 0));
    assert!(!map.metadata.warnings.is_empty());
}
