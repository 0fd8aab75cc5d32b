//! `gonio trace FILE --measured CURVE.csv` as a user runs it: the `measured` object of the JSON,
//! the table's lines, the reader's options and its errors.

use crate::common::{gonio, json};

/// A rough synthetic map and the trace's arguments on it.
fn map(dir: &std::path::Path) -> String {
    let path = dir.join("g.x3p").display().to_string();
    let (code, _, err) = gonio(&[
        "synth", "gaussian", "--nx", "128", "--ny", "128", "--dx-um", "0.25", "--sq-um", "0.1",
        "--lc-um", "2", "-o", &path,
    ]);
    assert_eq!(code, 0, "{err}");
    path
}

const TRACE: [&str; 6] = ["--theta", "60", "--rays", "20000", "--edges", "periodic"];

#[test]
fn the_trace_against_its_own_curve_in_another_unit_and_layout() {
    let dir = tempfile::tempdir().unwrap();
    let map = map(dir.path());
    let mut args = vec!["trace", map.as_str(), "--json"];
    args.extend(TRACE);
    let (code, out, err) = gonio(&args);
    assert_eq!(code, 0, "{err}");
    let traced = json(&out);
    assert!(traced.get("measured").is_none(), "no --measured, no key");
    let points: Vec<(f64, f64)> = traced["indicatrix"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect();
    // The traced curve x 1000 as offsets from the specular direction, German style.
    let mut csv = String::from("# Winkel relativ zur Glanzrichtung\nOffset [°];Signal [mV]\n");
    let mut written = 0;
    for (t, v) in &points {
        if (-20.5..=25.5).contains(&(t - 60.0)) {
            csv.push_str(&format!("{};{:e}\n", t - 60.0, v * 1000.0).replace('.', ","));
            written += 1;
        }
    }
    assert!(written > 40);
    let curve = dir.path().join("curve.csv");
    std::fs::write(&curve, csv).unwrap();
    let curve_s = curve.display().to_string();
    let mut args = vec!["trace", map.as_str(), "--json", "--measured", &curve_s];
    args.extend(TRACE);
    args.extend(["--measured-angle-from", "specular"]);
    let (code, out, err) = gonio(&args);
    assert_eq!(code, 0, "{err}");
    let m = &json(&out)["measured"];
    assert_eq!(m["file"], curve_s.as_str());
    assert_eq!(m["column"], "Signal [mV]");
    assert_eq!(m["points"], written);
    assert_eq!(m["points_used"], written);
    assert!(
        (m["peak_ratio"].as_f64().unwrap() - 1e-3).abs() < 1e-9,
        "{m}"
    );
    assert!((m["r2"].as_f64().unwrap() - 1.0).abs() < 1e-9, "{m}");
    assert!(m["rms_difference"].as_f64().unwrap() < 1e-9, "{m}");
    assert!(
        (m["width_ratio"].as_f64().unwrap() - 1.0).abs() < 1e-9,
        "{m}"
    );
    assert!(m["peak_offset_deg"].as_f64().unwrap().abs() < 1e-9, "{m}");
    // The table says the same in words.
    let mut args = vec!["trace", map.as_str(), "--measured", &curve_s];
    args.extend(TRACE);
    args.extend(["--measured-angle-from", "specular"]);
    let (code, out, err) = gonio(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("measured ") && out.contains(&format!("{written} of {written} points")),
        "{out}"
    );
    assert!(out.contains("R² (y = x) 1.0000"), "{out}");
    // Read from the normal, the offsets sit 60 degrees off: the peaks disagree.
    let mut args = vec!["trace", map.as_str(), "--json", "--measured", &curve_s];
    args.extend(TRACE);
    let (code, out, err) = gonio(&args);
    assert_eq!(code, 0, "{err}");
    let m = &json(&out)["measured"];
    assert!(m["r2"].as_f64().unwrap() < 0.5, "{m}");
    assert!(
        (m["peak_offset_deg"].as_f64().unwrap() - 60.0).abs() < 1.5,
        "{m}"
    );
}

#[test]
fn measured_errors_are_clear() {
    let dir = tempfile::tempdir().unwrap();
    let map = map(dir.path());
    let curve = dir.path().join("c.csv");
    std::fs::write(&curve, "angle\tA\tB\n50\t1\t2\n60\t3\t4\n70\tx\t1\n").unwrap();
    let curve_s = curve.display().to_string();
    let mut args = vec!["trace", map.as_str(), "--measured", &curve_s];
    args.extend(TRACE);
    let (code, _, err) = gonio(&args);
    assert_ne!(code, 0);
    assert!(err.contains("line 4: column 1 (A)"), "{err}");
    std::fs::write(&curve, "angle\tA\tB\n50\t1\t2\n60\t3\t4\n").unwrap();
    args.extend(["--measured-column", "C"]);
    let (code, _, err) = gonio(&args);
    assert_ne!(code, 0);
    assert!(
        err.contains("no column \"C\"") && err.contains("1: A"),
        "{err}"
    );
    let mut args = vec!["trace", map.as_str(), "--measured-column", "A"];
    args.extend(TRACE);
    let (code, _, err) = gonio(&args);
    assert_ne!(code, 0);
    assert!(err.contains("--measured"), "{err}");
    // A scene traces several maps: one measured curve does not go with it.
    let (code, _, err) = gonio(&["trace", "--scene", "scene.json", "--measured", &curve_s]);
    assert_ne!(code, 0);
    assert!(err.contains("not --scene"), "{err}");
}

#[test]
fn a_curve_that_cannot_be_compared_keeps_the_trace_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let map = map(dir.path());
    let curve = dir.path().join("c.csv");
    std::fs::write(&curve, "angle,signal\n50,1\n60,3\n70,1\n").unwrap();
    let curve_s = curve.display().to_string();
    // A surface of the surrounding medium's index (n = 1) reflects nothing: the traced curve
    // has no peak to normalise by.
    let mut args = vec!["trace", map.as_str(), "--json", "--n", "1"];
    args.extend(["--measured", &curve_s]);
    args.extend(TRACE);
    let (code, out, err) = gonio(&args);
    assert_eq!(code, 0, "{err}");
    let report = json(&out);
    let m = &report["measured"];
    assert_eq!(m["points"], 3, "{m}");
    assert!(
        m["not_compared"]
            .as_str()
            .unwrap()
            .contains("no positive peak"),
        "{m}"
    );
    assert!(
        m.get("r2").is_none() && m.get("peak_ratio").is_none(),
        "{m}"
    );
    let warned = report["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("not compared"));
    assert!(warned, "{report}");
    // The table says it in words.
    let mut args = vec!["trace", map.as_str(), "--n", "1", "--measured", &curve_s];
    args.extend(TRACE);
    let (code, out, err) = gonio(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("not compared: the simulated curve has no positive peak"),
        "{out}"
    );
}
