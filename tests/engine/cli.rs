//! The command line as a user runs it: JSON keys, exit codes, error messages.

use crate::common::{data, gonio, json};

#[test]
fn stats_json_has_every_key_and_matches_the_reference() {
    let (code, out, err) = gonio(&["stats", &data("al3d/al3d-1.al3d"), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    for key in [
        "nx",
        "ny",
        "dx_m",
        "dy_m",
        "valid_fraction",
        "sa_m",
        "sq_m",
        "ssk",
        "sku",
        "sp_m",
        "sv_m",
        "sz_m",
        "sdq",
        "sdr_percent",
        "lc_x_m",
        "lc_y_m",
        "lc_min_m",
        "lc_max_m",
        "sal_m",
        "str",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(v["nx"], 200);
    assert_eq!(v["ny"], 296);
    // REFERENCE-VALUES.md, al3d-1 levelled: Sq 0.289822 um.
    let sq = v["sq_m"].as_f64().unwrap();
    assert!((sq - 0.289822e-6).abs() / 0.289822e-6 < 1e-4, "{sq}");
    let (code, out, _) = gonio(&[
        "stats",
        &data("al3d/al3d-1.al3d"),
        "--json",
        "--level",
        "none",
    ]);
    assert_eq!(code, 0);
    let raw = json(&out)["sq_m"].as_f64().unwrap();
    assert!((raw - 7.68827e-6).abs() / 7.68827e-6 < 1e-4, "{raw}");
}

#[test]
fn stats_of_many_files_equals_each_single_run_and_goes_on_past_a_bad_file() {
    let files = [
        data("al3d/al3d-1.al3d"),
        data("sur/sur-2.sur"),
        data("instruments/nid-1.nid"),
    ];
    let junk = std::env::temp_dir().join(format!("gonio-batch-junk-{}.sur", std::process::id()));
    std::fs::write(&junk, b"not a surface at all").unwrap();
    let junk = junk.display().to_string();
    let singles: Vec<serde_json::Value> = files
        .iter()
        .map(|f| {
            let (code, out, err) = gonio(&["stats", f, "--json"]);
            assert_eq!(code, 0, "{err}");
            json(&out)
        })
        .collect();

    // JSON: an array of the single objects, the failing file reported on stderr, exit code 1.
    let (code, out, err) = gonio(&["stats", &files[0], &junk, &files[1], &files[2], "--json"]);
    assert_ne!(code, 0, "a failed file makes the exit code non-zero");
    assert!(err.contains(&junk) && err.contains("1 of 4"), "{err}");
    let array = json(&out);
    assert_eq!(array.as_array().unwrap().as_slice(), singles.as_slice());

    // CSV: a row per readable file whose values are the single runs' values.
    let (code, out, err) = gonio(&["stats", &files[0], &files[1], &files[2], "--csv"]);
    assert_eq!(code, 0, "{err}");
    let mut reader = csv::Reader::from_reader(out.as_bytes());
    let header = reader.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), files.len());
    for (row, single) in rows.iter().zip(&singles) {
        assert_eq!(&row[0], single["file"].as_str().unwrap());
        for key in [
            "nx",
            "ny",
            "dx_m",
            "sq_m",
            "sdq",
            "lc_x_m",
            "str",
            "valid_fraction",
        ] {
            let column = header.iter().position(|h| h == key).unwrap();
            let value: f64 = row[column].parse().unwrap();
            assert_eq!(value, single[key].as_f64().unwrap(), "{key} of {}", &row[0]);
        }
        let format = header.iter().position(|h| h == "format").unwrap();
        assert_eq!(&row[format], single["format"].as_str().unwrap_or(""));
    }
    // One file with --csv is a one-row table.
    let (code, out, _) = gonio(&["stats", &files[0], "--csv"]);
    assert_eq!(code, 0);
    assert_eq!(out.lines().count(), 2);
    let _ = std::fs::remove_file(&junk);
}

#[test]
fn synth_convert_and_stats_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g.x3p");
    let out_s = out.display().to_string();
    let (code, _, err) = gonio(&[
        "synth", "gaussian", "--nx", "256", "--ny", "200", "--dx-um", "0.2", "--sq-um", "0.15",
        "--lc-um", "2", "--seed", "4", "-o", &out_s,
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, text, err) = gonio(&["stats", &out_s, "--json", "--level", "none"]);
    assert_eq!(code, 0, "{err}");
    let v = json(&text);
    assert_eq!(v["nx"], 256);
    assert_eq!(v["synthetic"], true);
    let sq = v["sq_m"].as_f64().unwrap();
    assert!((sq - 0.15e-6).abs() / 0.15e-6 < 1e-6, "{sq}");
    let converted = dir.path().join("c.x3p").display().to_string();
    let (code, _, err) = gonio(&["convert", &data("sdf/sdf-1.sdf"), &converted]);
    assert_eq!(code, 0, "{err}");
    let (code, text, _) = gonio(&["stats", &converted, "--json", "--level", "none"]);
    assert_eq!(code, 0);
    assert_eq!(json(&text)["nx"], 7);
    let (code, _, err) = gonio(&[
        "synth",
        "paper",
        "--grade",
        "JET+",
        "--magnification",
        "x100",
        "--nx",
        "128",
        "--ny",
        "100",
        "-o",
        &out_s,
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = gonio(&["synth", "paper", "--grade", "nonsense", "-o", &out_s]);
    assert_ne!(code, 0);
    assert!(err.contains("--grade"), "{err}");
}

#[test]
fn trace_json_has_the_documented_fields() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g.x3p").display().to_string();
    let (code, _, err) = gonio(&[
        "synth", "gaussian", "--nx", "200", "--ny", "200", "--dx-um", "0.25", "--sq-um", "0.1",
        "--lc-um", "2", "-o", &out,
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, text, err) = gonio(&[
        "trace",
        &out,
        "--rays",
        "20000",
        "--lamp-radius-um",
        "10",
        "--receptor-radius-um",
        "25",
        "--json",
        "--threads",
        "2",
    ]);
    assert_eq!(code, 0, "{err}");
    let v = json(&text);
    for key in [
        "rays",
        "reflectance",
        "lost_side",
        "trapped",
        "through_holes",
        "mean_bounces",
        "bounce_fractions",
        "gloss",
        "gloss_standard_error",
        "model_used",
        "model_reason",
        "precision_reached",
        "gloss_units",
        "gloss_standard",
        "receptor",
        "indicatrix",
        "single_scatter_indicatrix",
        "elapsed_s",
        "rays_per_second",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(v["rays"], 20000);
    assert_eq!(v["indicatrix"].as_array().unwrap().len(), 179);
    assert!(v["gloss_standard"].as_str().unwrap().contains("TAPPI"));
    let gloss = v["gloss"].as_f64().unwrap();
    let standard_error = v["gloss_standard_error"].as_f64().unwrap();
    assert!(
        standard_error > 0.0 && standard_error < 0.1 * gloss,
        "{standard_error} of {gloss}"
    );
    let gu = v["gloss_units"].as_f64().unwrap();
    // GU = 100 x signal / R_Fresnel(75 deg, 1.540).
    let reference = gonio::optics::fresnel_unpolarised(f64::to_radians(75.0).cos(), 1.540);
    assert!((gu - 100.0 * gloss / reference).abs() < 1e-9);
    assert!(v["receptor"].as_f64().unwrap() > 0.0);
    let (code, text, _) = gonio(&["model", &out, "--theta", "75", "--json"]);
    assert_eq!(code, 0);
    let m = json(&text);
    assert!(m["validity"]["geometric_optics_tracer"]["reason"]
        .as_str()
        .is_some());
}

#[test]
fn trace_model_auto_says_which_model_and_why() {
    let dir = tempfile::tempdir().unwrap();
    let flat = dir.path().join("flat.x3p").display().to_string();
    let rough = dir.path().join("rough.x3p").display().to_string();
    for (kind, out) in [("flat", &flat), ("gaussian", &rough)] {
        let (code, _, err) = gonio(&[
            "synth", kind, "--nx", "128", "--ny", "128", "--dx-um", "0.25", "--sq-um", "0.5",
            "--lc-um", "2", "-o", out,
        ]);
        assert_eq!(code, 0, "{err}");
    }
    let auto = |file: &str, precision: &str| {
        let (code, text, err) = gonio(&[
            "trace",
            file,
            "--model",
            "auto",
            "--precision",
            precision,
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        json(&text)
    };
    let v = auto(&flat, "0.01");
    assert_eq!(v["model_used"], "fresnel");
    assert_eq!(v["rays"], 0);
    assert!(v["model_reason"].as_str().unwrap().contains("flat"));
    assert!(v["reflectance"].is_null(), "no trace, no energy accounting");
    let fresnel = gonio::optics::fresnel_unpolarised(f64::to_radians(75.0).cos(), 1.5);
    assert_eq!(v["gloss"].as_f64().unwrap(), fresnel);
    // Sq = 0.5 µm at 75 deg: g = 3.5, the rough map is traced, with the coherent part or
    // without it, to the precision asked.
    let tight = auto(&rough, "0.02");
    let loose = auto(&rough, "0.2");
    for v in [&tight, &loose] {
        let used = v["model_used"].as_str().unwrap();
        assert!(used == "trace" || used == "coherent_plus_trace", "{used}");
        assert!(v["precision_reached"].as_f64().unwrap() <= v["precision"].as_f64().unwrap());
        assert!(v["reflectance"].as_f64().is_some());
    }
    assert!(loose["rays"].as_u64().unwrap() < tight["rays"].as_u64().unwrap());
    // The studies take the same choice, per map.
    let (code, text, err) = gonio(&["gloss", &flat, "--model", "auto", "--fit-lamp", "--json"]);
    assert_eq!(code, 0, "{err}");
    let map = &json(&text)["objectives"][0]["maps"][0];
    assert_eq!(map["model_used"], "fresnel");
    assert_eq!(map["rays"], 0);
    assert_eq!(map["gloss"].as_f64().unwrap(), fresnel);
    let (code, _, err) = gonio(&["trace", &rough, "--model", "auto", "--precision", "0"]);
    assert_ne!(code, 0);
    assert!(err.contains("precision"), "{err}");
}

#[test]
fn bad_input_gives_a_message_and_a_failure_code() {
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("junk.x3p");
    std::fs::write(&junk, b"PK\x03\x04 this is not really a zip main.xml").unwrap();
    let (code, out, err) = gonio(&["stats", &junk.display().to_string()]);
    assert_ne!(code, 0);
    assert!(out.is_empty());
    assert!(err.contains("error"), "{err}");
    let (code, _, err) = gonio(&["stats", "/no/such/file.al3d"]);
    assert_ne!(code, 0);
    assert!(err.contains("/no/such/file.al3d"), "{err}");
    let (code, _, err) = gonio(&["trace", &data("al3d/al3d-1.al3d"), "--theta", "120"]);
    assert_ne!(code, 0);
    assert!(err.contains("polar angle"), "{err}");
    let (code, _, err) = gonio(&["stats", &data("ascii/matrix-5.txt")]);
    assert_ne!(code, 0, "an ASCII matrix without spacing must be refused");
    assert!(err.to_lowercase().contains("spacing"), "{err}");
    let (code, _, err) = gonio(&[
        "stats",
        &data("ascii/matrix-5.txt"),
        "--spacing-um",
        "1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
}

/// Absurd numbers (whose squares overflow, or NaN) are refused with the option named, never
/// reported as infinite or NaN results.
#[test]
fn absurd_numbers_are_refused_not_computed() {
    let sample = data("al3d/al3d-1.al3d");
    let matrix = data("ascii/matrix-5.txt");
    for (args, says) in [
        (
            vec!["model", &sample, "--wavelength-nm", "1e-300"],
            "--wavelength-nm",
        ),
        (
            vec!["model", &sample, "--aperture-deg", "NaN"],
            "--aperture-deg",
        ),
        (vec!["model", &sample, "--n", "1e300"], "refractive index"),
        (
            vec!["trace", &sample, "--rays", "100", "--k", "1e300"],
            "extinction",
        ),
        (
            vec!["stats", &matrix, "--spacing-um", "1,1e-300"],
            "spacing",
        ),
        (vec!["stats", &matrix, "--spacing-um", "1e300"], "spacing"),
    ] {
        let (code, out, err) = gonio(&args);
        assert_ne!(code, 0, "{args:?}: {out}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(
            !out.contains("NaN") && !out.contains("inf"),
            "{args:?}: {out}"
        );
    }
}

#[test]
fn scales_tabulates_groups_and_windows() {
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for (i, dx) in ["0.4", "0.4", "0.16"].iter().enumerate() {
        let f = dir.path().join(format!("m{i}.x3p")).display().to_string();
        let (code, _, err) = gonio(&[
            "synth",
            "gaussian",
            "--nx",
            "128",
            "--ny",
            "128",
            "--dx-um",
            dx,
            "--sq-um",
            "0.1",
            "--lc-um",
            "2",
            "--seed",
            &i.to_string(),
            "-o",
            &f,
        ]);
        assert_eq!(code, 0, "{err}");
        files.push(f);
    }
    let mut args = vec!["scales"];
    args.extend(files.iter().map(|s| s.as_str()));
    args.extend(["--windows", "3", "--json"]);
    let (code, text, err) = gonio(&args);
    assert_eq!(code, 0, "{err}");
    let v = json(&text);
    let groups = v["magnifications"].as_array().unwrap();
    assert_eq!(groups.len(), 2, "two spacings, two groups");
    assert_eq!(
        groups
            .iter()
            .map(|g| g["count"].as_u64().unwrap())
            .sum::<u64>(),
        3
    );
    assert_eq!(v["windows"].as_array().unwrap().len(), 3);
}

#[test]
fn synth_paper_is_the_papers_whole_image_unless_a_size_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.x3p").display().to_string();
    let (code, _, err) = gonio(&[
        "synth",
        "paper",
        "--grade",
        "C",
        "--magnification",
        "x20",
        "-o",
        &out,
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, text, _) = gonio(&["stats", &out, "--json"]);
    assert_eq!(code, 0);
    let v = json(&text);
    assert_eq!(
        (v["nx"].as_u64(), v["ny"].as_u64()),
        (Some(1280), Some(1024))
    );
    // The objective's step: 400 nm at x20.
    assert!((v["dx_m"].as_f64().unwrap() - 0.4e-6).abs() < 1e-15, "{v}");
}

#[test]
fn gloss_study_groups_by_objective_and_compares_with_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for (magnification, seed) in [("x50", "1"), ("x50", "2"), ("x100", "1")] {
        let out = dir
            .path()
            .join(format!("c-{magnification}-{seed}.x3p"))
            .display()
            .to_string();
        let (code, _, err) = gonio(&[
            "synth",
            "paper",
            "--grade",
            "C",
            "--magnification",
            magnification,
            "--nx",
            "320",
            "--ny",
            "256",
            "--dx-um",
            if magnification == "x50" {
                "0.64"
            } else {
                "0.32"
            },
            "--seed",
            seed,
            "-o",
            &out,
        ]);
        assert_eq!(code, 0, "{err}");
        files.push(out);
    }
    let mut args: Vec<&str> = vec!["gloss", "--rays", "4096", "--json"];
    args.extend(files.iter().map(String::as_str));
    for file in &files {
        args.extend(["--reference", file.as_str()]);
    }
    let (code, text, err) = gonio(&args);
    assert_eq!(code, 0, "{err}");
    let v = json(&text);
    let rows = v["objectives"].as_array().unwrap();
    let labels: Vec<&str> = rows.iter().map(|r| r["label"].as_str().unwrap()).collect();
    assert_eq!(labels, ["x50", "x100"]);
    assert_eq!(rows[0]["count"], 2);
    assert_eq!(rows[1]["count"], 1);
    // The paper's lamps fit the paper's fields (205 x 164 µm at x50, 102 x 82 µm at x100).
    assert!((rows[0]["lamp_radius_m"].as_f64().unwrap() - 25e-6).abs() < 1e-15);
    assert!((rows[1]["lamp_radius_m"].as_f64().unwrap() - 12e-6).abs() < 1e-15);
    for row in rows {
        // Relative to the same maps: exactly 1.
        assert_eq!(row["relative_peak"].as_f64(), Some(1.0), "{row}");
        let gloss = row["gloss_mean"].as_f64().unwrap();
        assert!(gloss > 0.0 && gloss < 0.1, "{row}");
        for key in [
            "gloss_std",
            "gloss_dispersion",
            "gloss_units_mean",
            "peak_mean",
            "peak_dispersion",
            "lost_side_mean",
        ] {
            assert!(row[key].is_number(), "{key} in {row}");
        }
        assert_eq!(
            row["maps"].as_array().unwrap().len(),
            row["count"].as_u64().unwrap() as usize
        );
    }
    assert_eq!(rows[1]["gloss_std"], 0.0, "one map has no spread");
    assert!(rows[0]["gloss_std"].as_f64().unwrap() > 0.0);

    let (code, _, err) = gonio(&["gloss", "missing.x3p"]);
    assert_ne!(code, 0);
    assert!(err.contains("missing.x3p"), "{err}");
    let (code, _, err) = gonio(&["gloss", &files[0], "--theta", "95"]);
    assert_ne!(code, 0);
    assert!(err.contains("theta") || err.contains("polar"), "{err}");
}

#[test]
fn an_error_says_why_once() {
    // The reason of an unreadable file reaches the user once, not repeated by the error chain.
    let (code, _, err) = gonio(&["stats", "no-such-file.x3p"]);
    assert_ne!(code, 0);
    assert!(err.contains("no-such-file.x3p"), "{err}");
    assert_eq!(err.matches("os error").count(), 1, "{err}");
    // A file without any valid point: the surface problem is stated once too.
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.txt");
    std::fs::write(&empty, "nan nan\nnan nan\n").unwrap();
    let empty = empty.display().to_string();
    let (code, _, err) = gonio(&["stats", &empty, "--spacing-um", "1", "--z-scale", "1e-6"]);
    assert_ne!(code, 0);
    let first_line = err.lines().next().unwrap_or_default();
    let words: Vec<&str> = first_line.split(": ").collect();
    let mut unique = words.clone();
    unique.dedup();
    assert_eq!(words, unique, "a part of the message repeats: {err}");
}

#[test]
fn output_into_a_closed_pipe_ends_without_a_panic() {
    use std::process::Stdio;
    let sample = data("al3d/al3d-1.al3d");
    for args in [["model", sample.as_str()], ["stats", sample.as_str()]] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_gonio"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("run gonio");
        // The reader goes away before gonio has written anything (as `| head -0` would).
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn bench_reports_every_step_and_refuses_no_repetition() {
    let (code, out, err) = gonio(&["bench", "--repeat", "3", "--rays", "8192", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    for key in [
        "read_file_s",
        "load_x3p_s",
        "level_and_parameters_s",
        "load_level_parameters_s",
        "heightfield_build_s",
        "trace_50k_s",
    ] {
        let seconds = v[key].as_f64().unwrap_or(f64::NAN);
        assert!(seconds > 0.0 && seconds < 600.0, "{key}: {}", v[key]);
    }
    assert_eq!(v["throughput_rays"], 8192);
    assert!(v["throughput_rays_per_second"].as_f64().unwrap_or(0.0) > 0.0);
    assert!(v["threads"].as_u64().unwrap_or(0) >= 1);
    assert!(v["heightfield_bytes"].as_u64().unwrap_or(0) > 1280 * 1024 * 8);
    let (code, _, err) = gonio(&["bench", "--repeat", "0"]);
    assert_ne!(code, 0);
    assert!(err.contains("--repeat"), "{err}");
}

/// `gonio accuracy`: the JSON holds the reference, the machine and the points with their keys;
/// `--out` writes the chart and the table; nothing but JSON reaches stdout.
#[test]
fn accuracy_writes_its_points_chart_and_table() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("map.x3p");
    let map_s = map.display().to_string();
    let (code, _, err) = gonio(&[
        "synth", "gaussian", "--nx", "128", "--ny", "128", "--dx-um", "0.25", "--sq-um", "0.1",
        "-o", &map_s,
    ]);
    assert_eq!(code, 0, "{err}");
    let out = dir.path().join("charts");
    let out_s = out.display().to_string();
    let (code, stdout, err) = gonio(&[
        "accuracy",
        &map_s,
        "--theta",
        "60",
        "--rays",
        "5000",
        "--reference-rays",
        "50000",
        "--ray-counts",
        "1000,4000",
        "--seeds",
        "2",
        "--repeat",
        "1",
        "--json",
        "--out",
        &out_s,
    ]);
    assert_eq!(code, 0, "{err}");
    let v = json(&stdout);
    assert_eq!(v["reference"]["rays"], 50000);
    assert!(v["machine"]["threads"].as_u64().unwrap() >= 1);
    let points = v["points"].as_array().unwrap();
    for key in [
        "method",
        "setting",
        "rays",
        "time_s",
        "gloss",
        "gloss_error",
        "indicatrix_error",
        "pareto",
    ] {
        assert!(points.iter().all(|p| p.get(key).is_some()), "{key}");
    }
    assert!(points.iter().any(|p| p["pareto"] == true));
    assert!(out.join("speed-accuracy.png").is_file());
    let csv = std::fs::read_to_string(out.join("speed-accuracy.csv")).unwrap();
    assert_eq!(csv.lines().count(), points.len() + 1);
    // Absurd settings are refused with a message, not a panic.
    let (code, _, err) = gonio(&["accuracy", &map_s, "--seeds", "0"]);
    assert_ne!(code, 0);
    assert!(err.contains("seeds"), "{err}");
}
