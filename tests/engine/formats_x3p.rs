//! ISO 25178-72 X3P: every sample in tests/data/x3p, the writer's round trip, and hostile input.
//!
//! Expected values come from the files' own headers and documentation (tests/data/SOURCES.md,
//! REFERENCE-VALUES.md, x3p/x3pio/README.md) and from decoding the raw members independently here.

use gonio::formats::{
    detect_format, load, load_together, read_format, write_x3p, x3p_bytes, Format, FormatError,
    ReadOptions,
};
use gonio::surface::HeightMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

fn data(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/x3p")
        .join(relative)
}

fn open(relative: &str) -> HeightMap {
    load(data(relative), &ReadOptions::default())
        .unwrap_or_else(|e| panic!("{relative} should load: {e}"))
}

fn read(bytes: &[u8]) -> Result<HeightMap, FormatError> {
    read_format(Format::X3p, bytes, &ReadOptions::default())
}

/// Members of a zip archive, in order.
fn members(bytes: &[u8]) -> Vec<(String, Vec<u8>)> {
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    (0..archive.len())
        .map(|i| {
            let mut file = archive.by_index(i).unwrap();
            let mut content = Vec::new();
            file.read_to_end(&mut content).unwrap();
            (file.name().to_string(), content)
        })
        .collect()
}

fn member(bytes: &[u8], name: &str) -> Vec<u8> {
    members(bytes)
        .into_iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no member {name}"))
        .1
}

fn rezip(members: &[(String, Vec<u8>)]) -> Vec<u8> {
    let mut writer = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (name, content) in members {
        writer
            .start_file(name.as_str(), zip::write::SimpleFileOptions::default())
            .unwrap();
        writer.write_all(content).unwrap();
    }
    writer.finish().unwrap().into_inner()
}

fn md5_hex(bytes: &[u8]) -> String {
    use md5_reference::Digest;
    md5_reference::Md5::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn close(a: f64, b: f64, relative: f64) -> bool {
    (a - b).abs() <= relative * b.abs()
}

/// Same grid, same heights bit for bit, same masked points.
fn assert_same_heights(a: &HeightMap, b: &HeightMap, what: &str) {
    assert_eq!((a.nx(), a.ny()), (b.nx(), b.ny()), "{what}: size");
    assert_eq!((a.dx(), a.dy()), (b.dx(), b.dy()), "{what}: spacing");
    for (k, (x, y)) in a.heights().iter().zip(b.heights()).enumerate() {
        assert!(
            x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
            "{what}: point {k} differs: {x} vs {y}"
        );
    }
}

#[derive(Debug, Clone, Copy)]
enum Expect {
    /// nx, ny, dx, dy (metres).
    Map(usize, usize, f64, f64),
    NotAreal,
    Unsupported,
}

/// Every .x3p below tests/data/x3p, with what its header (or README) says it holds.
fn expectations() -> Vec<(&'static str, Expect)> {
    use Expect::*;
    let um = 1e-6;
    vec![
        ("ISO5436-sample1.x3p", Map(4, 4, 0.016016, 0.016016)),
        ("ISO5436-sample1_bin.x3p", Map(4, 4, 0.016016, 0.016016)),
        // FeatureType PCL: a 16-point list.
        ("ISO5436-sample2.x3p", NotAreal),
        // CY absolute int16: y = 1 + 2 * {1, 2, 3, 4}, a regular 2 m step.
        ("ISO5436-sample3.x3p", Map(4, 4, 0.016016, 2.0)),
        ("ISO5436-sample4.x3p", Map(4, 4, 0.016016, 0.016016)),
        ("ISO5436-sample4_bin.x3p", Map(4, 4, 0.016016, 0.016016)),
        (
            "SkiInfiniteFocus.x3p",
            Map(1197, 940, 3.67889 * um, 3.68027 * um),
        ),
        ("csafe-logo.x3p", Map(741, 419, 0.645 * um, 0.645 * um)),
        ("sample-land.x3p", Map(918, 256, 2.58 * um, 2.58 * um)),
        ("pyramid.x3p", Map(5, 5, 1.0, 1.0)),
        (
            "x3pio/iso25178-72-2017/surface_binary.x3p",
            Map(200, 150, um, um),
        ),
        (
            "x3pio/iso25178-72-2017/surface_extensions_binary.x3p",
            Map(100, 80, um, um),
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_binary.x3p",
            Map(200, 150, um, um),
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_xml.x3p",
            Map(200, 150, um, um),
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_extensions_binary.x3p",
            Map(100, 80, um, um),
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_int32_binary.x3p",
            Map(120, 90, um, um),
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_int32_xml.x3p",
            Map(120, 90, um, um),
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_placed_binary.x3p",
            Map(120, 90, um, um),
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_placed_xml.x3p",
            Map(120, 90, um, um),
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_absolute_placed_binary.x3p",
            Map(120, 90, um, um),
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_absolute_placed_xml.x3p",
            Map(120, 90, um, um),
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_layers_binary.x3p",
            Map(160, 120, um, um),
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_layers_xml.x3p",
            Map(160, 120, um, um),
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_irregular_binary.x3p",
            Unsupported,
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_irregular_xml.x3p",
            Unsupported,
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_irregular_layers_binary.x3p",
            Unsupported,
        ),
        (
            "x3pio/iso25178-72-fdam1/surface_irregular_layers_xml.x3p",
            Unsupported,
        ),
        ("x3pio/iso25178-72-fdam1/profile_binary.x3p", NotAreal),
        ("x3pio/iso25178-72-fdam1/profile_xml.x3p", NotAreal),
        ("x3pio/iso25178-72-fdam1/profile_int16_binary.x3p", NotAreal),
        ("x3pio/iso25178-72-fdam1/profile_int16_xml.x3p", NotAreal),
        ("x3pio/iso25178-72-fdam1/profile_int32_binary.x3p", NotAreal),
        ("x3pio/iso25178-72-fdam1/profile_int32_xml.x3p", NotAreal),
        (
            "x3pio/iso25178-72-fdam1/profile_layers_binary.x3p",
            NotAreal,
        ),
        ("x3pio/iso25178-72-fdam1/profile_layers_xml.x3p", NotAreal),
        ("x3pio/iso25178-72-fdam1/point_cloud_binary.x3p", NotAreal),
        ("x3pio/iso25178-72-fdam1/point_cloud_xml.x3p", NotAreal),
        (
            "x3pio/iso25178-72-fdam1/point_cloud_int16_binary.x3p",
            NotAreal,
        ),
        (
            "x3pio/iso25178-72-fdam1/point_cloud_int16_xml.x3p",
            NotAreal,
        ),
        (
            "x3pio/iso25178-72-fdam1/point_cloud_int32_binary.x3p",
            NotAreal,
        ),
        (
            "x3pio/iso25178-72-fdam1/point_cloud_int32_xml.x3p",
            NotAreal,
        ),
        (
            "x3pio/iso25178-72-fdam1/point_cloud_float64_binary.x3p",
            NotAreal,
        ),
        (
            "x3pio/iso25178-72-fdam1/point_cloud_float64_xml.x3p",
            NotAreal,
        ),
    ]
}

fn all_samples(folder: &Path, out: &mut Vec<String>) {
    for entry in std::fs::read_dir(folder).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            all_samples(&path, out);
        } else if path.extension().and_then(|e| e.to_str()) == Some("x3p") {
            let relative = path.strip_prefix(data("")).unwrap();
            out.push(relative.to_string_lossy().replace('\\', "/"));
        }
    }
}

#[test]
fn every_sample_loads_with_its_size_or_is_refused() {
    let expected = expectations();
    let mut found = Vec::new();
    all_samples(&data(""), &mut found);
    found.sort();
    let mut listed: Vec<String> = expected.iter().map(|(n, _)| n.to_string()).collect();
    listed.sort();
    assert_eq!(found, listed, "every sample file must be classified here");
    for (name, expect) in expected {
        let bytes = std::fs::read(data(name)).unwrap();
        assert_eq!(
            detect_format(&bytes, Some("x3p")),
            Some(Format::X3p),
            "{name} should be detected"
        );
        let result = load(data(name), &ReadOptions::default());
        match (expect, result) {
            (Expect::Map(nx, ny, dx, dy), Ok(map)) => {
                assert_eq!((map.nx(), map.ny()), (nx, ny), "{name}");
                assert!(close(map.dx(), dx, 1e-5), "{name}: dx {}", map.dx());
                assert!(close(map.dy(), dy, 1e-5), "{name}: dy {}", map.dy());
                assert!(map.valid_count() > 0, "{name}");
                assert_eq!(map.metadata.source_format.as_deref(), Some("X3P"));
            }
            (Expect::NotAreal, Err(FormatError::NotAnArealMap { .. })) => {}
            (Expect::Unsupported, Err(FormatError::Unsupported { what, .. })) => {
                assert!(what.contains("irregular"), "{name}: {what}");
            }
            (expect, result) => panic!("{name}: expected {expect:?}, got {result:?}"),
        }
    }
}

#[test]
fn opengps_samples_decode_as_documented() {
    // SOURCES.md: sample4's first raw point 986 decodes to 0.486 (986 * 0.001 - 0.5).
    let sample4 = open("ISO5436-sample4.x3p");
    assert!((sample4.get(0, 0) - 0.486).abs() < 1e-12);
    assert!((sample4.get(1, 0) - 0.003).abs() < 1e-12); // raw 503
                                                        // The eighth Datum is empty: column 3 of row 1 is masked, nothing else.
    assert!(!sample4.is_valid(3, 1));
    assert_eq!(sample4.valid_count(), 15);
    // The binary twin stores the same integers, with valid.bin 0x7F 0xFF masking the same point.
    assert_same_heights(
        &sample4,
        &open("ISO5436-sample4_bin.x3p"),
        "sample4 xml vs bin",
    );

    let sample1 = open("ISO5436-sample1.x3p");
    assert_eq!(sample1.get(0, 0), 4.86219120804151E-0001);
    assert_eq!(sample1.get(3, 3), -2.15696638464903E-0001);
    assert!(!sample1.is_valid(3, 1));
    assert_same_heights(
        &sample1,
        &open("ISO5436-sample1_bin.x3p"),
        "sample1 xml vs bin",
    );
    assert_eq!(
        sample1.metadata.instrument.as_deref(),
        Some("NanoFocus AG µSurf X")
    );
    assert!(
        sample1.metadata.warnings.is_empty(),
        "{:?}",
        sample1.metadata.warnings
    );

    // sample3: z has Offset 2, so its first point is 2 + 0.486219120804151.
    let sample3 = open("ISO5436-sample3.x3p");
    assert!((sample3.get(0, 0) - (2.0 + 4.86219120804151E-0001)).abs() < 1e-12);
}

#[test]
fn ski_infinite_focus_matches_reference_values() {
    let map = open("SkiInfiniteFocus.x3p");
    assert_eq!((map.nx(), map.ny()), (1197, 940));
    // REFERENCE-VALUES.md: dx = 3.67889 um, dy = 3.68027 um.
    assert!((map.dx() * 1e6 - 3.67889).abs() < 5e-6);
    assert!((map.dy() * 1e6 - 3.68027).abs() < 5e-6);
    assert_eq!(
        map.metadata.instrument.as_deref(),
        Some("Alicona Imaging GmbH OpenGPS Export")
    );
    // Float32 heights in metres, non-measured points stored as infinity.
    assert!(map.has_masked_points());
    let (low, high) = map.height_range().unwrap();
    assert!(
        low > -1e-3 && high < 1e-3 && high - low > 1e-5,
        "{low} {high}"
    );
    assert!(
        map.metadata.warnings.is_empty(),
        "{:?}",
        map.metadata.warnings
    );
}

#[test]
fn csafe_logo_main_xml_in_a_sub_folder() {
    let map = open("csafe-logo.x3p");
    assert_eq!((map.nx(), map.ny()), (741, 419));
    // Its md5checksum.hex does not match its main.xml (checked with Python's hashlib).
    assert!(
        map.metadata
            .warnings
            .iter()
            .any(|w| w.contains("mismatch") && w.contains("main.xml")),
        "{:?}",
        map.metadata.warnings
    );
    // It states CZ Increment 1e-6 over float64 data: applied, with a warning about it.
    assert!(map
        .metadata
        .warnings
        .iter()
        .any(|w| w.contains("Increment")));
}

#[test]
fn sensofar_land_names_its_objective() {
    let map = open("sample-land.x3p");
    assert_eq!(map.metadata.instrument.as_deref(), Some("Sensofar Sneox1"));
    assert_eq!(map.metadata.magnification, Some(20.0));
    assert!(map.has_masked_points());
}

/// Decodes an x3pio int16 surface from its raw members, independently of the reader.
fn x3pio_int16(relative: &str, increment: f64) -> Vec<f64> {
    let bytes = std::fs::read(data(relative)).unwrap();
    let points = member(&bytes, "bindata/data.bin");
    let valid = member(&bytes, "bindata/valid.bin");
    points
        .chunks_exact(2)
        .enumerate()
        .map(|(k, b)| {
            if valid[k / 8] >> (k % 8) & 1 == 1 {
                f64::from(i16::from_le_bytes([b[0], b[1]])) * increment
            } else {
                f64::NAN
            }
        })
        .collect()
}

#[test]
fn x3pio_int16_surface_has_its_missing_region() {
    let name = "x3pio/iso25178-72-fdam1/surface_binary.x3p";
    let map = open(name);
    assert_eq!((map.nx(), map.ny()), (200, 150));
    let masked = map.heights().len() - map.valid_count();
    assert!(masked > 0, "the README promises a region of missing points");
    let expected = x3pio_int16(name, 3.849507590541495e-11);
    assert_eq!(expected.iter().filter(|h| h.is_nan()).count(), masked);
    for (k, (a, b)) in map.heights().iter().zip(&expected).enumerate() {
        assert!(
            a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
            "point {k}"
        );
    }
    assert!(
        map.metadata.warnings.is_empty(),
        "{:?}",
        map.metadata.warnings
    );
    // The 2017 revision holds the same data.
    assert_same_heights(
        &map,
        &open("x3pio/iso25178-72-2017/surface_binary.x3p"),
        "2017 vs fdam1",
    );
}

#[test]
fn x3pio_xml_and_binary_twins_are_identical() {
    for stem in [
        "surface",
        "surface_int32",
        "surface_layers",
        "surface_placed",
        "surface_absolute_placed",
    ] {
        let binary = open(&format!("x3pio/iso25178-72-fdam1/{stem}_binary.x3p"));
        let text = open(&format!("x3pio/iso25178-72-fdam1/{stem}_xml.x3p"));
        assert_same_heights(&binary, &text, stem);
    }
    let int32 = open("x3pio/iso25178-72-fdam1/surface_int32_binary.x3p");
    assert!(int32.has_masked_points());
}

#[test]
fn x3pio_layers_give_the_first_layer_with_a_warning() {
    let name = "x3pio/iso25178-72-fdam1/surface_layers_binary.x3p";
    let map = open(name);
    let bytes = std::fs::read(data(name)).unwrap();
    let points = member(&bytes, "bindata/data.bin");
    assert_eq!(points.len(), 160 * 120 * 3 * 8);
    let first_layer: Vec<f64> = points
        .chunks_exact(8)
        .take(160 * 120)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(map.heights(), first_layer.as_slice());
    // The layers differ, so taking another one would have been noticed.
    let second = f64::from_le_bytes(points[160 * 120 * 8..160 * 120 * 8 + 8].try_into().unwrap());
    assert_ne!(second, first_layer[0]);
    assert!(map.metadata.warnings.iter().any(|w| w.contains("3 layers")));
}

fn synthetic_map() -> HeightMap {
    let (nx, ny) = (37, 23);
    let mut map = HeightMap::from_fn(nx, ny, 0.438027e-6, 0.51e-6, |x, y| {
        1e-6 * (x * 3.1e5).sin() * (y * 1.7e5).cos() + 1e-7
    })
    .unwrap();
    for k in [0, 5, 40, 41, 42, nx * ny - 1] {
        map.heights_mut()[k] = f64::NAN;
    }
    map.metadata.synthetic = true;
    map.metadata.title = Some("gaussian <paper> & co".to_string());
    map.metadata.instrument = Some("Virtual probe".to_string());
    map.metadata.magnification = Some(50.0);
    map
}

#[test]
fn round_trip_is_exact_with_masked_points_and_valid_checksums() {
    let map = synthetic_map();
    let bytes = x3p_bytes(&map).unwrap();
    assert_eq!(detect_format(&bytes, None), Some(Format::X3p));
    let back = read(&bytes).unwrap();
    assert_same_heights(&map, &back, "round trip");
    assert_eq!(back.mask(), map.mask());
    assert!(
        back.metadata.warnings.is_empty(),
        "{:?}",
        back.metadata.warnings
    );
    assert!(back.metadata.synthetic);
    assert_eq!(back.metadata.title, map.metadata.title);
    assert_eq!(back.metadata.instrument, map.metadata.instrument);
    assert_eq!(back.metadata.magnification, Some(50.0));

    // The members, checked independently of the reader.
    let xml = member(&bytes, "main.xml");
    let points = member(&bytes, "bindata/data.bin");
    let valid = member(&bytes, "bindata/valid.bin");
    let text = String::from_utf8(xml.clone()).unwrap();
    assert_eq!(
        String::from_utf8(member(&bytes, "md5checksum.hex"))
            .unwrap()
            .trim_end(),
        format!("{} *main.xml", md5_hex(&xml))
    );
    assert!(text.contains(&format!("<MD5ChecksumPointData>{}<", md5_hex(&points))));
    assert!(text.contains(&format!("<MD5ChecksumValidPoints>{}<", md5_hex(&valid))));
    assert!(text.contains("<DataType>D</DataType>") && text.contains("<Creator>gonio</Creator>"));
    assert!(text.contains("synthetic"));
    assert_eq!(points.len(), map.nx() * map.ny() * 8);
    for (k, chunk) in points.chunks_exact(8).enumerate() {
        let stored = f64::from_le_bytes(chunk.try_into().unwrap());
        let bit = valid[k / 8] >> (k % 8) & 1;
        assert_eq!(stored.is_nan(), !map.heights()[k].is_finite(), "point {k}");
        assert_eq!(bit == 1, map.heights()[k].is_finite(), "valid bit {k}");
    }
}

#[test]
fn write_x3p_replaces_the_file_atomically() {
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("map.x3p");
    std::fs::write(&path, b"old content").unwrap();
    let map = synthetic_map();
    write_x3p(&map, &path).unwrap();
    let back = load(&path, &ReadOptions::default()).unwrap();
    assert_same_heights(&map, &back, "written file");
    let names: Vec<_> = std::fs::read_dir(folder.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        names,
        vec![std::ffi::OsString::from("map.x3p")],
        "no temporary file left"
    );
    // A folder that does not exist: an Io error, no panic.
    let missing = folder.path().join("no/such/folder/map.x3p");
    assert!(matches!(
        write_x3p(&map, &missing),
        Err(FormatError::Io { .. })
    ));
}

#[test]
fn corrupted_checksums_load_with_warnings() {
    let map = synthetic_map();
    let bytes = x3p_bytes(&map).unwrap();
    let original = members(&bytes);

    // A wrong md5checksum.hex: main.xml is reported, the data still load.
    let mut edited = original.clone();
    for (name, content) in &mut edited {
        if name == "md5checksum.hex" {
            *content = b"0123456789abcdef0123456789abcdef *main.xml\n".to_vec();
        }
    }
    let back = read(&rezip(&edited)).unwrap();
    assert_same_heights(&map, &back, "bad main.xml checksum");
    assert_eq!(
        back.metadata.warnings.len(),
        1,
        "{:?}",
        back.metadata.warnings
    );
    assert!(back.metadata.warnings[0].contains("main.xml"));

    // A flipped byte in data.bin: the point data checksum is reported.
    let mut edited = original.clone();
    for (name, content) in &mut edited {
        if name == "bindata/data.bin" {
            content[8 * 3] ^= 0x01;
        }
    }
    let back = read(&rezip(&edited)).unwrap();
    assert_eq!(
        back.metadata.warnings.len(),
        1,
        "{:?}",
        back.metadata.warnings
    );
    assert!(back.metadata.warnings[0].contains("data.bin"));

    // A changed valid.bin: its checksum is reported too.
    let mut edited = original;
    for (name, content) in &mut edited {
        if name == "bindata/valid.bin" {
            content[0] = 0xFF;
        }
    }
    let back = read(&rezip(&edited)).unwrap();
    assert!(back
        .metadata
        .warnings
        .iter()
        .any(|w| w.contains("valid.bin")));
}

#[test]
fn truncated_archives_are_errors_not_panics() {
    let bytes = std::fs::read(data("x3pio/iso25178-72-fdam1/surface_binary.x3p")).unwrap();
    for cut in (0..bytes.len())
        .step_by(61)
        .chain([bytes.len() - 1, bytes.len() / 2])
    {
        assert!(read(&bytes[..cut]).is_err(), "cut at {cut}");
    }
    assert!(matches!(
        read(&bytes[..bytes.len() / 2]),
        Err(FormatError::Truncated { .. })
    ));
}

fn huge_header(size: &str, record3_data: &str) -> Vec<u8> {
    let xml = format!(
        "<?xml version=\"1.0\"?><p:ISO5436_2 xmlns:p=\"http://www.opengps.eu/2008/ISO5436_2\"><Record1>\
         <FeatureType>SUR</FeatureType><Axes><CX><AxisType>I</AxisType><Increment>1e-6</Increment></CX>\
         <CY><AxisType>I</AxisType><Increment>1e-6</Increment></CY><CZ><AxisType>A</AxisType>\
         <DataType>D</DataType></CZ></Axes></Record1><Record3><MatrixDimension><SizeX>{size}</SizeX>\
         <SizeY>{size}</SizeY><SizeZ>1</SizeZ></MatrixDimension>{record3_data}</Record3></p:ISO5436_2>"
    );
    rezip(&[
        ("main.xml".to_string(), xml.into_bytes()),
        ("bindata/data.bin".to_string(), vec![0u8; 64]),
    ])
}

#[test]
fn enormous_declared_grids_are_too_large_before_allocation() {
    let link = "<DataLink><PointDataLink>bindata/data.bin</PointDataLink></DataLink>";
    for record3 in [link, "<DataList><Datum>1</Datum></DataList>"] {
        let bytes = huge_header("1000000000", record3);
        assert!(
            matches!(read(&bytes), Err(FormatError::TooLarge { .. })),
            "{record3}"
        );
    }
    // Within the point limit but not backed by data: truncated, not a huge allocation.
    assert!(matches!(
        read(&huge_header("4000", link)),
        Err(FormatError::Truncated { .. })
    ));
}

#[test]
fn decompression_limit_is_enforced() {
    let mut options = ReadOptions::default();
    options.limits.max_decompressed_bytes = 1 << 20; // the Ski data member is 4.5 MB
    let result = load(data("SkiInfiniteFocus.x3p"), &options);
    match result {
        Err(FormatError::DecompressionLimit { limit, .. }) => assert_eq!(limit, 1 << 20),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn a_zip_without_main_xml_is_not_x3p() {
    let bytes = rezip(&[("readme.txt".to_string(), b"hello".to_vec())]);
    assert_ne!(detect_format(&bytes, Some("x3p")), Some(Format::X3p));
    assert!(matches!(read(&bytes), Err(FormatError::Corrupt { .. })));
}

/// The float64 points of an X3P's data member, read here: x fastest, then y (ISO 25178-72's
/// point order), little-endian, each times the Z increment `scale`.
fn raw_float64(relative: &str, member_name: &str, scale: f64) -> Vec<f64> {
    let bytes = std::fs::read(data(relative)).unwrap();
    member(&bytes, member_name)
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()) * scale)
        .collect()
}

/// Rows and columns of the two heike/x3ptools samples where the files put them: a few heights at
/// known indices, the RMS of rows and columns (both computed from the raw data member with
/// Python's zipfile and struct modules), and every point against the member decoded here. Each
/// pinned index was chosen where the mirrored row and the mirrored column hold a height at least
/// 5 % different, so a row or column flip fails.
#[test]
fn heike_samples_keep_their_rows_and_columns() {
    use crate::formats_sur::profile_rms;
    // (file, data member, nx, ny, z scale the reader applies, pinned raw heights, row RMS,
    // column RMS: (index, RMS of the raw values, valid points)).
    type Profiles = [(usize, f64, usize); 3];
    type Sample<'a> = (&'a str, &'a str, usize, usize, f64);
    type Pins = [(usize, usize, f64); 4];
    type Case<'a> = (Sample<'a>, Pins, Profiles, Profiles);
    let cases: [Case; 2] = [
        (
            // The CZ Increment 1e-6 it states over float64 data is applied (see
            // csafe_logo_main_xml_in_a_sub_folder).
            (
                "csafe-logo.x3p",
                "csafe-logo/bindata/data.bin",
                741,
                419,
                1e-6,
            ),
            [
                (120, 253, 3.411764705882353e-07),
                (667, 194, 5.098039215686274e-07),
                (456, 136, 5.098039215686274e-07),
                (104, 162, 5.96078431372549e-07),
            ],
            [
                (0, 5.293955920339377e-21, 741),
                (139, 7.252137220880276e-08, 741),
                (418, 5.293955920339377e-21, 741),
            ],
            [
                (0, 1.7999450129153882e-21, 419),
                (247, 3.337135840401762e-08, 419),
                (740, 1.7999450129153882e-21, 419),
            ],
        ),
        (
            (
                "sample-land.x3p",
                "sample-land/bindata/data.bin",
                918,
                256,
                1.0,
            ),
            [
                (137, 32, -2.4058717826846987e-05),
                (261, 60, 1.9329403585288674e-05),
                (507, 230, -5.367983703763457e-06),
                (483, 194, 3.603110235417262e-05),
            ],
            [
                (0, 3.398656223693986e-05, 906),
                (85, 3.478714449602218e-05, 835),
                (255, 1.9907298853001425e-05, 500),
            ],
            [
                (0, 6.679551236351134e-06, 216),
                (306, 8.753606144343749e-06, 256),
                (917, 4.865444132667638e-06, 135),
            ],
        ),
    ];
    for ((name, member_name, nx, ny, scale), pins, rows, columns) in cases {
        let map = open(name);
        assert_eq!((map.nx(), map.ny()), (nx, ny), "{name}");
        for (i, j, raw) in pins {
            let got = map.get(i, j);
            assert!(
                close(got, raw * scale, 1e-12),
                "{name} ({i}, {j}): {got} vs {raw} x {scale}"
            );
        }
        for (j, rms, count) in rows {
            let (got, got_count) = profile_rms((0..nx).map(|i| map.get(i, j)));
            // The rows of the logo's blank border are flat to rounding: compare those absolutely.
            assert_eq!(got_count, count, "{name} row {j}");
            assert!(
                close(got, rms * scale, 1e-9) || (rms < 1e-18 && got < 1e-18 * scale.max(1.0)),
                "{name} row {j}: {got} vs {rms} x {scale}"
            );
        }
        for (i, rms, count) in columns {
            let (got, got_count) = profile_rms((0..ny).map(|j| map.get(i, j)));
            assert_eq!(got_count, count, "{name} column {i}");
            assert!(
                close(got, rms * scale, 1e-9) || (rms < 1e-18 && got < 1e-18 * scale.max(1.0)),
                "{name} column {i}: {got} vs {rms} x {scale}"
            );
        }
        let raw = raw_float64(name, member_name, scale);
        assert_eq!(raw.len(), nx * ny);
        for (k, (a, b)) in map.heights().iter().zip(&raw).enumerate() {
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && !b.is_finite()),
                "{name} point {k}: {a} vs {b}"
            );
        }
    }
}

/// A map large enough for its point data to span several pieces of the streamed inflate, so that
/// maps read together have their digests computed in SIMD lanes.
fn larger_map(seed: u64) -> HeightMap {
    let s = seed as f64;
    HeightMap::from_fn(300, 200, 0.5e-6, 0.5e-6, |x, y| {
        1e-7 * ((x * (2.1e5 + 1e4 * s)).sin()
            + (y * 3.3e5).cos()
            + (x * y * 1e11 * (1.0 + s)).sin())
    })
    .unwrap()
}

#[test]
fn reading_files_together_gives_what_reading_each_gives() {
    let folder = tempfile::tempdir().unwrap();
    let mut paths: Vec<PathBuf> = Vec::new();
    let mut samples = Vec::new();
    all_samples(&data(""), &mut samples);
    paths.extend(samples.iter().map(|relative| data(relative)));
    // Other formats, a missing file and an empty one among them.
    paths.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/sur/sur-2.sur"));
    paths.push(folder.path().join("missing.x3p"));
    std::fs::write(folder.path().join("empty.x3p"), b"").unwrap();
    paths.push(folder.path().join("empty.x3p"));
    // Ten larger maps, more than one set of lanes holds: one with a flipped height byte (a
    // checksum warning), one cut short (an error on opening), one with damaged compressed data in
    // the middle of its point data (an error while streaming), the others intact.
    for seed in 0..10u64 {
        let bytes = x3p_bytes(&larger_map(seed)).unwrap();
        let bytes = match seed {
            3 => {
                let mut edited = members(&bytes);
                for (name, content) in &mut edited {
                    if name == "bindata/data.bin" {
                        content[8 * 4321 + 2] ^= 0x10;
                    }
                }
                rezip(&edited)
            }
            6 => bytes[..bytes.len() / 2].to_vec(),
            8 => {
                let mut damaged = bytes;
                let middle = damaged.len() / 2;
                damaged[middle..middle + 64].fill(0xff);
                damaged
            }
            _ => bytes,
        };
        let path = folder.path().join(format!("larger-{seed}.x3p"));
        std::fs::write(&path, bytes).unwrap();
        paths.push(path);
    }
    let options = ReadOptions::default();
    let together = load_together(&paths, &options);
    assert_eq!(together.len(), paths.len());
    let mut warned = 0;
    for (path, map) in paths.iter().zip(&together) {
        let what = path.display().to_string();
        match (load(path, &options), map) {
            (Ok(alone), Ok(map)) => {
                assert_same_heights(&alone, map, &what);
                assert_eq!(alone.metadata, map.metadata, "{what}: metadata");
                warned += usize::from(map.metadata.warnings.iter().any(|w| w.contains("MD5")));
            }
            (Err(alone), Err(error)) => assert_eq!(alone.to_string(), error.to_string(), "{what}"),
            (alone, map) => panic!("{what}: alone {alone:?}, together {:?}", map.as_ref().err()),
        }
    }
    let edited = &together[paths.len() - 7];
    assert!(
        edited.as_ref().unwrap().metadata.warnings[0].contains("MD5 checksum mismatch"),
        "the edited map is reported"
    );
    assert!(
        together[paths.len() - 4].is_err(),
        "the cut map is an error"
    );
    assert!(
        together[paths.len() - 2].is_err(),
        "the damaged map is an error"
    );
    assert!(together[paths.len() - 1]
        .as_ref()
        .unwrap()
        .metadata
        .warnings
        .is_empty());
    assert!(warned >= 1);
}
