//! `gonio study` and `gonio representative` as a user runs them: JSON keys, the paper's tables as
//! CSV, charts in `--out`, and clear errors that leave nothing half-written.

use crate::common::gonio;
use std::path::Path;

fn synth(path: &Path, sq_um: f64, seed: u64) {
    let (code, _, err) = gonio(&[
        "synth",
        "gaussian",
        "--nx",
        "96",
        "--ny",
        "96",
        "--dx-um",
        "0.5",
        "--sq-um",
        &sq_um.to_string(),
        "--lc-um",
        "2",
        "--seed",
        &seed.to_string(),
        "-o",
        path.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
}

/// `dir/GRADE/x50/k.x3p` for two grades, two maps each, and a measured table.
fn folder_study(dir: &Path) {
    for (grade, sq) in [("JET+", 0.02), ("Q-", 0.2)] {
        let folder = dir.join(grade).join("x50");
        std::fs::create_dir_all(&folder).unwrap();
        for k in 0..2 {
            synth(&folder.join(format!("{k}.x3p")), sq, 1 + k);
        }
    }
    std::fs::write(
        dir.join("measured.csv"),
        "grade,max_indicatrix\nJET+,1\nQ-,0.02\n",
    )
    .unwrap();
}

#[test]
fn study_json_has_the_documented_keys_and_the_csv_the_papers_layout() {
    let dir = tempfile::tempdir().unwrap();
    folder_study(dir.path());
    let csv = dir.path().join("tables.csv");
    let out = dir.path().join("charts");
    let (code, stdout, err) = gonio(&[
        "study",
        dir.path().to_str().unwrap(),
        "--rays",
        "4000",
        "--json",
        "--csv",
        csv.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["reference_grade"], "JET+");
    assert_eq!(v["grades"], serde_json::json!(["JET+", "Q-"]));
    let x50 = &v["magnifications"][0];
    assert_eq!(x50["label"], "x50");
    // Two measured grades, the rough one far below: the ranking holds.
    assert_eq!(x50["ranking_matches"], true);
    assert!(x50["r2"].is_number());
    let rough = &x50["grades"]["Q-"];
    for key in [
        "gloss_mean",
        "gloss_std",
        "max_indicatrix_normalised",
        "dispersion",
        "monte_carlo_dispersion",
        "monte_carlo_share",
        "gloss_mean_ci95",
        "count",
    ] {
        assert!(!rough[key].is_null(), "{key} in {rough}");
    }
    assert_eq!(x50["grades"]["JET+"]["max_indicatrix_normalised"], 1.0);
    let table = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines[0], "table,grade,goniometer,x50");
    assert!(
        lines[1].starts_with("table_2,JET+,1.000000,1.000000"),
        "{table}"
    );
    assert!(lines[2].starts_with("table_2,Q-,0.020000,"), "{table}");
    assert!(lines[3].starts_with("table_3,JET+,,"), "{table}");
    assert_eq!(lines.len(), 5);
    for name in [
        "study-simulated-vs-measured.png",
        "study-maxima.png",
        "study-dispersion.png",
        "study.csv",
        "study.json",
    ] {
        let bytes = std::fs::read(out.join(name)).unwrap();
        assert!(bytes.len() > 100, "{name}");
        if name.ends_with(".png") {
            assert_eq!(&bytes[1..4], b"PNG", "{name}");
        }
    }
}

#[test]
fn a_bad_study_is_a_clear_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    folder_study(dir.path());
    // A third grade at an objective the reference lacks.
    let extra = dir.path().join("C").join("x20");
    std::fs::create_dir_all(&extra).unwrap();
    synth(&extra.join("0.x3p"), 0.05, 9);
    let out = dir.path().join("charts");
    let (code, stdout, err) = gonio(&[
        "study",
        dir.path().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(stdout.is_empty());
    assert!(err.contains("\"C\" has maps at x20"), "{err}");
    assert!(!out.exists());
    // A corrupt map: named, nothing written; skipped with --skip-unreadable.
    std::fs::remove_dir_all(dir.path().join("C")).unwrap();
    std::fs::write(dir.path().join("Q-/x50/1.x3p"), b"PK\x03\x04 truncated").unwrap();
    let (code, _, err) = gonio(&[
        "study",
        dir.path().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("Q-/x50/1.x3p"), "{err}");
    assert!(!out.exists());
    let (code, stdout, err) = gonio(&[
        "study",
        dir.path().to_str().unwrap(),
        "--skip-unreadable",
        "--rays",
        "2000",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning: skipped") && err.contains("1.x3p"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["skipped"].as_array().unwrap().len(), 1);
    assert_eq!(v["magnifications"][0]["grades"]["Q-"]["count"], 1);
    // No reference among the folders and none named.
    let lonely = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(lonely.path().join("A/x50")).unwrap();
    synth(&lonely.path().join("A/x50/0.x3p"), 0.05, 1);
    let (code, _, err) = gonio(&["study", lonely.path().to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("--reference"), "{err}");
}

#[test]
fn representative_json_has_the_documented_keys() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("map.x3p");
    synth(&map, 0.05, 3);
    let out = dir.path().join("out");
    let (code, stdout, err) = gonio(&[
        "representative",
        map.to_str().unwrap(),
        "--rays",
        "3000",
        "--decimate",
        "1,2",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let windows = v["windows"].as_array().unwrap();
    // 96 points: the full map and 48 (32 is the floor) at two steps.
    assert_eq!(windows.len(), 4, "{v}");
    for key in [
        "window_size_m",
        "decimation",
        "spacing_m",
        "count",
        "gloss_mean",
        "gloss_std",
        "gloss_dispersion",
        "monte_carlo_dispersion",
        "sq_mean_m",
        "lc_mean_m",
    ] {
        assert!(!windows[2][key].is_null(), "{key}");
    }
    // Rows by size, then step: the 48-point windows at the native step third.
    assert_eq!(
        (
            windows[2]["count"].clone(),
            windows[2]["decimation"].clone()
        ),
        (4.into(), 1.into())
    );
    assert!(v.get("representative_window_m").is_some());
    assert!(v["representative_step_m"].is_number());
    assert!(std::fs::read(out.join("representative.png")).unwrap().len() > 1000);
    let (code, _, err) = gonio(&["representative", map.to_str().unwrap(), "--tolerance", "2"]);
    assert_ne!(code, 0);
    assert!(err.contains("tolerance"), "{err}");
}
