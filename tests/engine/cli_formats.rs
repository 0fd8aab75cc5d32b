//! The instrument formats from the command line: every sample converts to X3P with its grid and
//! heights intact, and multi-channel files list their channels and read the one asked for.

use crate::common::gonio;
use std::path::Path;

fn sample(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/instruments")
        .join(name)
        .display()
        .to_string()
}

fn stats(path: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["stats", path, "--json"];
    args.extend_from_slice(extra);
    let (code, out, err) = gonio(&args);
    assert_eq!(code, 0, "{path}: {err}");
    serde_json::from_str(&out).unwrap()
}

const SAMPLES: [&str; 10] = [
    "di-1.di",
    "di-3.di",
    "frt-2.frt",
    "metropro-1.dat",
    "mi-1.mi",
    "nid-1.nid",
    "opd-1.opd",
    "plu-1.plu",
    "spot_1-1000nm.ibw",
    "tmd-1.tmd",
];

/// X3P keeps the grid, the spacing, the mask and the heights (float64): the converted file's
/// parameters are the original's.
#[test]
fn every_instrument_sample_converts_to_x3p_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    for name in SAMPLES {
        let original = stats(&sample(name), &[]);
        let out = dir.path().join(format!("{name}.x3p"));
        let (code, _, err) = gonio(&["convert", &sample(name), out.to_str().unwrap()]);
        assert_eq!(code, 0, "{name}: {err}");
        let converted = stats(out.to_str().unwrap(), &[]);
        assert_eq!(converted["format"], "X3P", "{name}");
        for key in ["nx", "ny"] {
            assert_eq!(converted[key], original[key], "{name}: {key}");
        }
        for key in ["dx_m", "dy_m", "valid_fraction", "sq_m", "sa_m"] {
            let (a, b) = (
                original[key].as_f64().unwrap(),
                converted[key].as_f64().unwrap(),
            );
            assert!(
                (a - b).abs() <= 1e-12 * a.abs().max(1e-30),
                "{name}: {key} {a} vs {b}"
            );
        }
    }
}

#[test]
fn channels_are_listed_and_chosen_by_index_or_name() {
    let file = sample("di-1.di");
    let (code, out, err) = gonio(&["stats", &file, "--list-channels", "--json"]);
    assert_eq!(code, 0, "{err}");
    let channels: Vec<serde_json::Value> = serde_json::from_str(&out).unwrap();
    assert!(!channels.is_empty());
    let heights: Vec<&serde_json::Value> = channels
        .iter()
        .filter(|c| c["topography"] == true)
        .collect();
    assert!(!heights.is_empty(), "{out}");
    // The default is the first topography channel; naming it or giving its index reads the same.
    let default = stats(&file, &[]);
    let first = heights[0];
    let index = first["index"].as_u64().unwrap().to_string();
    let name = first["name"].as_str().unwrap().to_string();
    for choice in [index.as_str(), name.as_str()] {
        let chosen = stats(&file, &["--channel", choice]);
        assert_eq!(chosen["sq_m"], default["sq_m"], "--channel {choice}");
        assert_eq!(chosen["channel"], default["channel"]);
    }
    // A channel that does not exist is a clear error naming what there is.
    let (code, _, err) = gonio(&["stats", &file, "--channel", "no such channel", "--json"]);
    assert_ne!(code, 0);
    assert!(err.contains("no such channel"), "{err}");
    let (code, _, err) = gonio(&["stats", &file, "--channel", "999"]);
    assert_ne!(code, 0);
    assert!(err.contains("999"), "{err}");
}
