//! The instrument formats (Sensofar PLU, Wyko OPD, Zygo MetroPro, FRT, TrueMap TMD, Nanoscope,
//! Nanosurf NID, MI, Igor IBW) against the public samples under `tests/data/instruments/`.
//!
//! Independent expectations: tests/data/REFERENCE-VALUES.md, "Instrument formats": what
//! SurfaceTopography 1.27 reads from each sample (size, spacing, valid share, Sa and Sq over the
//! valid points after a least-squares plane fitted to them).

use crate::common;

use gonio::formats::{
    detect_format, list_channels, load, read_bytes, ChannelChoice, Format, FormatError,
    ReadOptions, FORMATS,
};
use gonio::surface::HeightMap;

/// (file, format, channel read by default, nx, ny, dx, dy, valid fraction, Sa, Sq), from
/// REFERENCE-VALUES.md.
#[allow(clippy::type_complexity)]
const REFERENCE: [(&str, Format, &str, usize, usize, f64, f64, f64, f64, f64); 10] = [
    (
        "di-1.di",
        Format::Nanoscope,
        "Height",
        512,
        512,
        9.76563e-10,
        9.76563e-10,
        1.0,
        8.06944e-09,
        9.84366e-09,
    ),
    (
        "di-3.di",
        Format::Nanoscope,
        "ZSensor",
        256,
        256,
        3.90625e-08,
        3.90625e-08,
        1.0,
        2.62281e-08,
        3.52229e-08,
    ),
    (
        "frt-2.frt",
        Format::Frt,
        "",
        150,
        300,
        0.0002,
        0.0002,
        0.726356,
        1.07945e-06,
        8.71655e-06,
    ),
    (
        "metropro-1.dat",
        Format::MetroPro,
        "",
        640,
        480,
        1.09825e-06,
        1.09825e-06,
        1.0,
        1.11057e-08,
        1.3335e-08,
    ),
    (
        "mi-1.mi",
        Format::Mi,
        "Topography",
        256,
        256,
        7.8125e-08,
        7.8125e-08,
        1.0,
        2.57896e-09,
        3.43396e-09,
    ),
    (
        "nid-1.nid",
        Format::Nid,
        "Scan forward (Z-Axis)",
        256,
        256,
        7.8125e-08,
        7.8125e-08,
        1.0,
        4.48973e-09,
        7.11192e-09,
    ),
    (
        "opd-1.opd",
        Format::Opd,
        "Raw",
        640,
        480,
        1.96733e-07,
        1.96733e-07,
        0.999622,
        5.20149e-09,
        6.7112e-09,
    ),
    (
        "plu-1.plu",
        Format::Plu,
        "layer0",
        768,
        576,
        1.66e-06,
        1.66e-06,
        1.0,
        1.4629e-08,
        1.8282e-08,
    ),
    (
        "spot_1-1000nm.ibw",
        Format::Ibw,
        "HeightTrace",
        256,
        256,
        7.84314e-08,
        7.84314e-08,
        1.0,
        4.10554e-09,
        9.55224e-09,
    ),
    (
        "tmd-1.tmd",
        Format::Tmd,
        "",
        300,
        300,
        6.31887e-05,
        6.31887e-05,
        1.0,
        6.55952e-05,
        7.43409e-05,
    ),
];

fn path(file: &str) -> String {
    format!(
        "{}/tests/data/instruments/{file}",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn relative(got: f64, want: f64) -> f64 {
    ((got - want) / want).abs()
}

/// Sa and Sq over the valid points after a least-squares plane.
fn sa_sq(map: &HeightMap) -> (f64, f64) {
    let levelled = map.levelled().unwrap();
    let valid: Vec<f64> = levelled
        .heights()
        .iter()
        .copied()
        .filter(|h| h.is_finite())
        .collect();
    let n = valid.len() as f64;
    let mean = valid.iter().sum::<f64>() / n;
    let sa = valid.iter().map(|h| (h - mean).abs()).sum::<f64>() / n;
    let sq = (valid.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / n).sqrt();
    (sa, sq)
}

#[test]
fn every_sample_matches_the_reference_values() {
    let mut failures = Vec::new();
    for (file, format, channel, nx, ny, dx, dy, valid, sa, sq) in REFERENCE {
        let bytes = std::fs::read(path(file)).unwrap();
        assert_eq!(
            detect_format(&bytes, None),
            Some(format),
            "{file}: detection from content"
        );
        let map = match load(path(file), &ReadOptions::default()) {
            Ok(map) => map,
            Err(e) => {
                failures.push(format!("{file}: {e}"));
                continue;
            }
        };
        let (got_sa, got_sq) = sa_sq(&map);
        let line = format!(
            "{file}: {} x {}, dx {:e}, dy {:e}, valid {:.6}, Sa {got_sa:e}, Sq {got_sq:e}, channel {:?}",
            map.nx(),
            map.ny(),
            map.dx(),
            map.dy(),
            map.valid_fraction(),
            map.metadata.channel
        );
        eprintln!("{line}");
        let ok = (map.nx(), map.ny()) == (nx, ny)
            && relative(map.dx(), dx) < 1e-4
            && relative(map.dy(), dy) < 1e-4
            && (map.valid_fraction() - valid).abs() < 1e-5
            && relative(got_sq, sq) < 1e-3
            && relative(got_sa, sa) < 1e-3
            && (channel.is_empty() || map.metadata.channel.as_deref() == Some(channel));
        if !ok {
            failures.push(line);
        }
        assert_eq!(map.metadata.source_format.as_deref(), Some(format.name()));
        assert!(map.metadata.instrument.is_some(), "{file}: instrument");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn dates_and_instruments_are_in_the_metadata() {
    for (file, instrument, acquired) in [
        (
            "di-1.di",
            "Bruker Dimension V",
            "09:57:48 AM Tue Jan 12 2016",
        ),
        ("nid-1.nid", "Nanosurf DriveAFM", "03-11-2022 11:46:25"),
        (
            "mi-1.mi",
            "Molecular Imaging / Agilent (PicoView 0x10c04)",
            "Tue Feb 18 15:00:51 2014",
        ),
        ("plu-1.plu", "Sensofar", "Fri Mar 10 16:35:59 2023"),
        (
            "metropro-1.dat",
            "Zygo MetroPro (serial 59407)",
            "2011-07-23T16:49:36Z",
        ),
    ] {
        let map = load(path(file), &ReadOptions::default()).unwrap();
        assert_eq!(
            map.metadata.instrument.as_deref(),
            Some(instrument),
            "{file}"
        );
        assert_eq!(map.metadata.acquired.as_deref(), Some(acquired), "{file}");
    }
}

#[test]
fn multi_channel_files_list_and_select_channels() {
    let bytes = std::fs::read(path("mi-1.mi")).unwrap();
    let channels = list_channels(&bytes, None, &ReadOptions::default()).unwrap();
    let names: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["Topography", "Deflection", "Friction", "Friction"]);
    assert!(channels[0].topography && !channels[1].topography);
    // A channel that holds volts is refused with a typed error naming it.
    let options = ReadOptions {
        channel: ChannelChoice::Index(1),
        ..Default::default()
    };
    match read_bytes(&bytes, None, &options) {
        Err(e @ FormatError::NotAnArealMap { .. }) => {
            assert!(e.to_string().contains("Deflection"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    let options = ReadOptions {
        channel: ChannelChoice::Name("Phase".into()),
        ..Default::default()
    };
    match read_bytes(&bytes, None, &options) {
        Err(e @ FormatError::NoSuchChannel { .. }) => {
            assert!(e.to_string().contains("Topography"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    // The Asylum IBW: heights, then the cantilever's amplitude (metres, but not the surface's),
    // phase and potential. Only the height channels are heights; asked for, the amplitude is
    // refused with a reason.
    let bytes = std::fs::read(path("spot_1-1000nm.ibw")).unwrap();
    let channels = list_channels(&bytes, None, &ReadOptions::default()).unwrap();
    let heights: Vec<&str> = channels
        .iter()
        .filter(|c| c.topography)
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(heights, ["HeightTrace", "HeightRetrace"], "{channels:?}");
    let options = ReadOptions {
        channel: ChannelChoice::Name("AmplitudeTrace".into()),
        ..Default::default()
    };
    match read_bytes(&bytes, None, &options) {
        Err(e @ FormatError::NotAnArealMap { .. }) => assert!(
            e.to_string()
                .contains("'AmplitudeTrace' holds a signal in m, not the surface's heights"),
            "{e}"
        ),
        other => panic!("{other:?}"),
    }
    // di-1 holds two height channels: the second is read by index or not at all by name clash.
    let bytes = std::fs::read(path("di-1.di")).unwrap();
    let channels = list_channels(&bytes, None, &ReadOptions::default()).unwrap();
    assert!(channels.len() >= 4, "{channels:?}");
    let second = read_bytes(
        &bytes,
        None,
        &ReadOptions {
            channel: ChannelChoice::Index(1),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(second.metadata.channel.as_deref(), Some("Height"));
    // di-3: the default is ZSensor (first); Height is there too, by name.
    let bytes = std::fs::read(path("di-3.di")).unwrap();
    let height = read_bytes(
        &bytes,
        None,
        &ReadOptions {
            channel: "height".parse().unwrap(),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(height.metadata.channel.as_deref(), Some("Height"));
    // NID: the group-less name picks the forward scan's channel when only one matches... both
    // groups have Z-Axis, so the full name is needed.
    let bytes = std::fs::read(path("nid-1.nid")).unwrap();
    let backward = read_bytes(
        &bytes,
        None,
        &ReadOptions {
            channel: "Scan backward (Z-Axis)".parse().unwrap(),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(
        backward.metadata.channel.as_deref(),
        Some("Scan backward (Z-Axis)")
    );
    // Single-channel formats accept only channel 0.
    let bytes = std::fs::read(path("tmd-1.tmd")).unwrap();
    assert!(matches!(
        read_bytes(
            &bytes,
            None,
            &ReadOptions {
                channel: ChannelChoice::Index(2),
                ..Default::default()
            }
        ),
        Err(FormatError::NoSuchChannel { .. })
    ));
}

#[test]
fn truncated_samples_give_typed_errors() {
    for (file, ..) in REFERENCE {
        let bytes = std::fs::read(path(file)).unwrap();
        // Cut inside the default channel's data (or before it): every format stores its heights
        // after its header, and the default channel of these samples starts in the first eighth.
        let cut = bytes.len() / 8;
        match read_bytes(&bytes[..cut], None, &ReadOptions::default()) {
            Err(FormatError::Truncated { .. }) | Err(FormatError::Corrupt { .. }) => {}
            Ok(map) => panic!("{file} cut at {cut}: read {} x {}", map.nx(), map.ny()),
            Err(other) => panic!("{file} cut at {cut}: {other}"),
        }
    }
}

#[test]
fn the_point_limit_is_checked_before_allocating() {
    let options = ReadOptions {
        limits: gonio::formats::Limits {
            max_points: 1000,
            ..Default::default()
        },
        ..Default::default()
    };
    for (file, ..) in REFERENCE {
        let bytes = std::fs::read(path(file)).unwrap();
        match read_bytes(&bytes, None, &options) {
            Err(FormatError::TooLarge { .. }) => {}
            other => panic!("{file}: {other:?}"),
        }
    }
}

#[test]
fn damaged_copies_never_panic() {
    let paths: Vec<String> = REFERENCE.iter().map(|r| path(r.0)).collect();
    let paths: Vec<&str> = paths.iter().map(String::as_str).collect();
    common::damaged_copies_never_panic(&paths);
}

/// The format list drives the README's table: every format has its row.
#[test]
fn the_readme_table_names_every_format() {
    let readme =
        std::fs::read_to_string(format!("{}/README.md", env!("CARGO_MANIFEST_DIR"))).unwrap();
    for info in FORMATS {
        let row = format!("| {} |", info.description);
        assert!(
            readme.contains(&row),
            "README.md has no format table row starting '{row}'"
        );
    }
    let message = FormatError::UnknownFormat {
        hint: String::new(),
    }
    .to_string();
    for info in FORMATS {
        assert!(message.contains(info.description), "{message}");
    }
}
