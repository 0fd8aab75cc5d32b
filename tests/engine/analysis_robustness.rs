//! Robustness of everything after the reader: the numbers of text headers (ASCII exports, SDF
//! headers, X3P main.xml) are replaced, one at a time, by extremes (0, -1, huge, tiny, NaN, inf,
//! nothing), and every mutant that still reads as a map goes through what a user does next:
//! levelling, every ISO 25178 parameter, and traces with both edge modes.
//!
//! A panic is a bug; so is an analysis that answers with numbers no map can have (a NaN or infinite
//! parameter, a perfect mirror's trace whose energy does not add up to one). Errors are fine.
//! `formats_robustness` mutates bytes; this catches what only shows once a corrupt header has made
//! a plausible-looking but absurd map (it found `gonio stats` hanging on an ASCII map ten orders of
//! magnitude wider than high, and NaN parameters from squares of 1e300 m heights).

use crate::common::{data_bytes, panic_message};
use gonio::formats::{read_bytes, ReadOptions};
use gonio::roughness::roughness;
use gonio::surface::{HeightMap, Levelling};
use gonio::trace::{trace, EdgeMode, Heightfield, TraceConfig};
use std::io::{Read, Write};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

/// What a number of a header becomes.
const EXTREMES: [&str; 10] = [
    "0",
    "-1",
    "1e300",
    "-1e300",
    "1e-300",
    "4294967296",
    "1e10",
    "NaN",
    "inf",
    "",
];
/// Numbers replaced per section of a file (the first ones: the header's).
const NUMBERS_PER_FILE: usize = 14;
/// A mutant slower than this to read and analyse is reported (not failed: debug timings vary).
const SLOW: Duration = Duration::from_secs(5);

/// Byte ranges of the numbers in `text`: runs of digits, signs, points and exponents that hold a
/// digit.
fn numbers(text: &[u8]) -> Vec<(usize, usize)> {
    let mut found = Vec::new();
    let mut i = 0;
    while i < text.len() {
        let starts = text[i].is_ascii_digit()
            || ((text[i] == b'-' || text[i] == b'+' || text[i] == b'.')
                && text
                    .get(i + 1)
                    .is_some_and(|c| c.is_ascii_digit() || *c == b'.'));
        let after_word = i > 0 && (text[i - 1].is_ascii_alphabetic() || text[i - 1] == b'_');
        if !starts || after_word {
            i += 1;
            continue;
        }
        let mut j = i + 1;
        while j < text.len()
            && (text[j].is_ascii_digit()
                || text[j] == b'.'
                || ((text[j] == b'e' || text[j] == b'E')
                    && text
                        .get(j + 1)
                        .is_some_and(|c| c.is_ascii_digit() || *c == b'-' || *c == b'+'))
                || ((text[j] == b'-' || text[j] == b'+')
                    && (text[j - 1] == b'e' || text[j - 1] == b'E')))
        {
            j += 1;
        }
        found.push((i, j));
        i = j;
    }
    found
}

/// The unmodified text, and every version of it with one of the first numbers of a section
/// (`sections`: byte ranges) replaced by one of the extremes.
fn mutants(text: &[u8], sections: &[(usize, usize)]) -> Vec<(String, Vec<u8>)> {
    let mut out = vec![("unmodified".to_string(), text.to_vec())];
    let chosen = sections.iter().flat_map(|&(from, to)| {
        numbers(&text[..to.min(text.len())])
            .into_iter()
            .filter(move |&(start, _)| start >= from)
            .take(NUMBERS_PER_FILE)
    });
    for (start, end) in chosen {
        let original = String::from_utf8_lossy(&text[start..end]).to_string();
        for extreme in EXTREMES {
            let mut mutated = text[..start].to_vec();
            mutated.extend_from_slice(extreme.as_bytes());
            mutated.extend_from_slice(&text[end..]);
            out.push((
                format!("number at {start} ({original}) -> '{extreme}'"),
                mutated,
            ));
        }
    }
    out
}

/// An X3P archive rebuilt with `main_xml` and its MD5 (so that the checksum does not reject it
/// before the header is parsed); every other entry copied.
fn rezip_x3p(original: &[u8], main_xml: &[u8]) -> Vec<u8> {
    use md5_reference::{Digest, Md5};
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(original)).expect("a zip");
    let mut out = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default();
    for k in 0..archive.len() {
        let mut entry = archive.by_index(k).expect("an entry");
        let name = entry.name().to_string();
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).expect("entry bytes");
        let bytes = match name.as_str() {
            "main.xml" => main_xml.to_vec(),
            "md5checksum.hex" => {
                let digest: String = Md5::digest(main_xml)
                    .iter()
                    .map(|b| format!("{b:02x}"))
                    .collect();
                format!("{digest} *main.xml\n").into_bytes()
            }
            _ => bytes,
        };
        out.start_file(name, options).expect("start entry");
        out.write_all(&bytes).expect("write entry");
    }
    out.finish().expect("finish").into_inner()
}

fn x3p_main_xml(archive: &[u8]) -> Vec<u8> {
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(archive)).expect("a zip");
    let mut entry = archive.by_name("main.xml").expect("main.xml");
    let mut bytes = Vec::new();
    entry.read_to_end(&mut bytes).expect("main.xml bytes");
    bytes
}

/// What a user does with a map after reading it; returns the problems found (an impossible result),
/// or an empty list. Errors of the engine are fine.
fn analyse(map: &HeightMap) -> Vec<String> {
    let mut problems = Vec::new();
    let mut plane_levelled = None;
    for levelling in [Levelling::Plane, Levelling::None] {
        let Ok(levelled) = map.apply_levelling(levelling) else {
            continue;
        };
        if let Ok(r) = roughness(&levelled) {
            let values = [
                ("Sa", r.sa_m),
                ("Sq", r.sq_m),
                ("Ssk", r.ssk),
                ("Sku", r.sku),
                ("Sp", r.sp_m),
                ("Sv", r.sv_m),
                ("Sz", r.sz_m),
                ("Sdq", r.sdq),
                ("Sdr", r.sdr_percent),
                ("Lc x", r.lc_x_m),
                ("Lc y", r.lc_y_m),
                ("Sal", r.sal_m),
                ("Str", r.str_ratio),
            ];
            for (name, value) in values {
                if !value.is_finite() {
                    problems.push(format!("{levelling:?}: {name} = {value}"));
                }
            }
            if r.sq_m < 0.0 || r.sz_m < 0.0 {
                problems.push(format!(
                    "{levelling:?}: negative Sq {} or Sz {}",
                    r.sq_m, r.sz_m
                ));
            }
        }
        if levelling == Levelling::Plane {
            plane_levelled = Some(levelled);
        }
    }
    // The traces run on the map as the app shows it: levelled by the mean plane.
    let Some(levelled) = plane_levelled else {
        return problems;
    };
    for edges in [EdgeMode::Clip, EdgeMode::Periodic] {
        let Ok(field) = Heightfield::new(&levelled, edges) else {
            continue;
        };
        let mut config = TraceConfig {
            rays: 300,
            edges,
            ..TraceConfig::default()
        };
        // Spot about the map's size, so that the rays meet it whatever its spacing.
        let size = (levelled.nx() as f64 * levelled.dx()).min(levelled.ny() as f64 * levelled.dy());
        config.lamp.radius = 0.4 * size;
        config.lamp.distance = 10.0 * size.max(f64::MIN_POSITIVE);
        config.material = gonio::optics::Material::perfect_mirror();
        let Ok(result) = trace(&field, &config) else {
            continue;
        };
        let total = result.reflectance + result.lost_side + result.trapped + result.through_holes;
        // Written so that a NaN total fails too.
        if (total - 1.0).abs() >= 1e-9 || total.is_nan() {
            problems.push(format!(
                "{edges:?} mirror trace: reflectance {} + side {} + trapped {} + holes {} = {total}",
                result.reflectance, result.lost_side, result.trapped, result.through_holes
            ));
        }
    }
    problems
}

/// Reads and analyses every mutant; fails listing the panics and impossible results.
fn check(name: &str, extension: &str, cases: Vec<(String, Vec<u8>)>) {
    let options = ReadOptions {
        spacing: Some((1e-6, 1e-6)),
        ..Default::default()
    };
    let mut failures = Vec::new();
    let (mut read, mut total) = (0usize, 0usize);
    for (what, bytes) in cases {
        total += 1;
        let started = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            read_bytes(&bytes, Some(extension), &options)
                .ok()
                .map(|map| analyse(&map))
        }));
        match outcome {
            Err(payload) => failures.push(format!(
                "{name}: {what}: panicked: {}",
                panic_message(payload.as_ref())
            )),
            Ok(Some(problems)) => {
                read += 1;
                failures.extend(problems.into_iter().map(|p| format!("{name}: {what}: {p}")));
            }
            Ok(None) => {}
        }
        if started.elapsed() > SLOW {
            eprintln!(
                "slow: {name}: {what}: {:.1} s",
                started.elapsed().as_secs_f64()
            );
        }
    }
    eprintln!("{name}: {total} mutants, {read} read as a map and were analysed");
    assert!(read > 0, "{name}: no mutant read, so nothing was analysed");
    assert!(
        failures.is_empty(),
        "{} problems:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn finds_the_numbers_of_a_header() {
    let text = b"# Width: 12.34 um\nx3 -2.5e-3 +7 .5 h2o 1e+9\n";
    let found: Vec<String> = numbers(text)
        .into_iter()
        .map(|(a, b)| String::from_utf8_lossy(&text[a..b]).to_string())
        .collect();
    assert_eq!(found, ["12.34", "-2.5e-3", "+7", ".5", "1e+9"]);
}

/// [`check`] on files read as they are, mutating the numbers of their first `header_bytes`.
fn check_files(files: &[&str], extension: &str, header_bytes: usize) {
    for file in files {
        check(
            file,
            extension,
            mutants(&data_bytes(file), &[(0, header_bytes)]),
        );
    }
}

#[test]
fn ascii_exports_with_extreme_header_numbers_are_analysed_without_panic() {
    let files = [
        "ascii/gwyddion-export-english.txt",
        "ascii/gwyddion-export-german.txt",
        "ascii/matrix-5.txt",
        "ascii/xyz-1.txt",
    ];
    check_files(&files, "txt", 4096);
}

#[test]
fn sdf_headers_with_extreme_numbers_are_analysed_without_panic() {
    let files = [
        "sdf/sdf-1.sdf",
        "sdf/mm11_iso1_ascii_int32.sdf",
        "sdf/mm11_iso2_binary_binary64.sdf",
        "sdf/input_iso2_ascii.sdf",
    ];
    // The header: up to the data (the first numbers of the ASCII ones are the header's too).
    check_files(&files, "sdf", 1024);
}

#[test]
fn x3p_headers_with_extreme_numbers_are_analysed_without_panic() {
    for file in [
        "x3p/ISO5436-sample1.x3p",
        "x3p/ISO5436-sample4_bin.x3p",
        "x3p/pyramid.x3p",
    ] {
        let archive = data_bytes(file);
        let main_xml = x3p_main_xml(&archive);
        let text = String::from_utf8_lossy(&main_xml).to_string();
        // Record1 (axes: increments, offsets) and Record3 (matrix sizes, point count).
        let section = |tag: &str| {
            let start = text.find(&format!("<{tag}>")).expect("the record");
            let end = text.find(&format!("</{tag}>")).expect("the record's end");
            (start, end)
        };
        let cases = mutants(&main_xml, &[section("Record1"), section("Record3")])
            .into_iter()
            .map(|(what, xml)| (what, rezip_x3p(&archive, &xml)))
            .collect();
        check(file, "x3p", cases);
    }
}
