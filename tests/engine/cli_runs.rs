//! Reproducible runs from the command line: a trace's JSON says what made it, `--config` replays
//! it to the last bit, given flags override it, and `--scene` traces what the app saved.

use crate::common::{data, gonio, json};
use std::path::PathBuf;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gonio-runs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The report without what depends on the machine's speed.
fn numbers(mut report: serde_json::Value) -> serde_json::Value {
    let object = report.as_object_mut().unwrap();
    for timing in ["elapsed_s", "rays_per_second", "build_s"] {
        object.remove(timing);
    }
    report
}

#[test]
fn a_trace_says_what_made_it_and_its_config_replays_it_to_the_last_bit() {
    let file = data("al3d/al3d-1.al3d");
    let (code, out, err) = gonio(&[
        "trace",
        &file,
        "--theta",
        "60",
        "--rays",
        "20000",
        "--jitter",
        "--seed",
        "7",
        "--aperture-deg",
        "1.5",
        "--receptor-radius-um",
        "5",
        "--max-bounces",
        "4",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let first = json(&out);
    let config = &first["config"];
    for key in [
        "theta_deg",
        "phi_deg",
        "rays",
        "lamp_radius_m",
        "lamp_distance_m",
        "lamp_spread_deg",
        "lamp_sampling",
        "aperture_deg",
        "receptor",
        "n",
        "k",
        "polarisation",
        "mirror",
        "diffuse_albedo",
        "edges",
        "max_bounces",
        "seed",
        "jitter",
        "level",
        "threads",
        "model",
        "precision",
    ] {
        assert!(config.get(key).is_some(), "config lacks {key}: {config}");
    }
    assert_eq!(config["theta_deg"], 60.0);
    assert_eq!(config["seed"], 7);
    assert_eq!(config["lamp_sampling"], "jittered");
    assert_eq!(config["receptor"]["radius_m"], 5.0 * 1e-6);
    assert!(
        config["lamp_radius_m"].as_f64().unwrap() > 0.0,
        "the fitted radius is written"
    );
    assert_eq!(first["gonio_version"], env!("CARGO_PKG_VERSION"));
    let sha = first["input_sha256"].as_str().unwrap();
    assert_eq!(sha.len(), 64);
    assert!(sha.chars().all(|c| c.is_ascii_hexdigit()));

    // Replayed from the whole output, on one thread: the same numbers to the last bit.
    let saved = temp("run.json");
    std::fs::write(&saved, &out).unwrap();
    let saved = saved.display().to_string();
    let (code, replay, err) = gonio(&[
        "trace",
        &file,
        "--config",
        &saved,
        "--threads",
        "1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let replay = json(&replay);
    let mut expected = numbers(first.clone());
    expected["config"]["threads"] = serde_json::json!(1);
    assert_eq!(numbers(replay.clone()), expected);
    assert!(first["gloss"].as_f64().unwrap() > 0.0);

    // A bare config file works too; a flag given on the command line overrides its value only.
    let bare = temp("bare.json");
    std::fs::write(&bare, serde_json::to_string(config).unwrap()).unwrap();
    let bare = bare.display().to_string();
    let (code, changed, err) = gonio(&[
        "trace", &file, "--config", &bare, "--rays", "5000", "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let changed = json(&changed);
    assert_eq!(changed["config"]["rays"], 5000);
    assert_eq!(changed["rays"], 5000);
    let mut rest = changed["config"].clone();
    rest["rays"] = config["rays"].clone();
    assert_eq!(&rest, config, "nothing but the rays changed");
    assert_ne!(changed["gloss"], first["gloss"]);

    // Replaying on another file warns that the heights are not the run's.
    let (code, other, err) = gonio(&[
        "trace",
        &data("sur/sur-2.sur"),
        "--config",
        &saved,
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let warnings = json(&other)["warnings"].to_string();
    assert!(warnings.contains("SHA-256"), "{warnings}");

    // Bad configurations are refused with the reason.
    let typo = temp("typo.json");
    std::fs::write(&typo, r#"{"theta": 60}"#).unwrap();
    let (code, _, err) = gonio(&["trace", &file, "--config", &typo.display().to_string()]);
    assert_ne!(code, 0);
    assert!(err.contains("theta"), "{err}");
    let absurd = temp("absurd.json");
    std::fs::write(&absurd, r#"{"theta_deg": 120}"#).unwrap();
    let (code, _, err) = gonio(&["trace", &file, "--config", &absurd.display().to_string()]);
    assert_ne!(code, 0);
    assert!(err.contains("polar angle"), "{err}");
}

#[test]
fn a_scene_saved_by_the_app_traces_each_surface_with_its_settings() {
    // A scene as the app writes it: a file (relative to the scene's folder) and a synthetic grade.
    let folder = temp("scene");
    std::fs::create_dir_all(&folder).unwrap();
    std::fs::copy(data("al3d/al3d-1.al3d"), folder.join("sample.al3d")).unwrap();
    let scene = serde_json::json!({
        "lamp_theta_deg": 60.0,
        "lamp_radius_um": 10.0,
        "aperture_deg": 2.2,
        "rays": 4000,
        "max_bounces": 5,
        "disk_receptor": false,
        "surfaces": [
            {"source": {"File": "sample.al3d"}, "colour": [0, 114, 178], "visible": true},
            {"source": {"Synthetic": {"grade": "JET+", "magnification": 4, "nx": 256, "ny": 256, "seed": 2}},
             "colour": [213, 94, 0], "visible": true}
        ],
        "view": {"polar": true}
    });
    let path = folder.join("scene.json");
    std::fs::write(&path, serde_json::to_string_pretty(&scene).unwrap()).unwrap();
    let path = path.display().to_string();
    let (code, out, err) = gonio(&["trace", "--scene", &path, "--json"]);
    assert_eq!(code, 0, "{err}");
    let reports = json(&out);
    let reports = reports.as_array().unwrap();
    assert_eq!(reports.len(), 2);
    for report in reports {
        assert_eq!(report["config"]["theta_deg"], 60.0);
        assert_eq!(report["config"]["rays"], 4000);
        assert_eq!(report["config"]["max_bounces"], 5);
        assert_eq!(report["config"]["lamp_radius_m"], 10.0 * 1e-6);
        assert_eq!(report["config"]["aperture_deg"], 2.2);
        assert!(report["config"]["receptor"].is_null());
    }
    assert!(reports[0]["input_sha256"].is_string());
    assert!(reports[1]["input_sha256"].is_null());
    assert_eq!(reports[1]["synthetic"], true);

    // The same surface traced by FILE with the scene's config gives the same numbers.
    let config = temp("scene-config.json");
    std::fs::write(&config, reports[0]["config"].to_string()).unwrap();
    let (code, single, err) = gonio(&[
        "trace",
        &folder.join("sample.al3d").display().to_string(),
        "--config",
        &config.display().to_string(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let mut scene_report = numbers(reports[0].clone());
    let single = numbers(json(&single));
    scene_report["file"] = single["file"].clone();
    assert_eq!(scene_report, single);

    // A flag overrides the scene; a missing file is reported and the others still traced.
    let broken = serde_json::json!({
        "rays": 3000,
        "surfaces": [
            {"source": {"File": "missing.al3d"}, "colour": [0, 0, 0], "visible": true},
            {"source": {"File": "sample.al3d"}, "colour": [0, 0, 0], "visible": true}
        ]
    });
    let broken_path = folder.join("broken.json");
    std::fs::write(&broken_path, broken.to_string()).unwrap();
    let (code, out, err) = gonio(&[
        "trace",
        "--scene",
        &broken_path.display().to_string(),
        "--theta",
        "45",
        "--json",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("missing.al3d"), "{err}");
    let reports = json(&out);
    assert_eq!(reports.as_array().unwrap().len(), 1);
    assert_eq!(reports[0]["config"]["theta_deg"], 45.0);
    assert_eq!(reports[0]["config"]["rays"], 3000);

    let (code, _, err) = gonio(&["trace", &data("al3d/al3d-1.al3d"), "--scene", &path]);
    assert_ne!(code, 0);
    assert!(err.contains("no FILE"), "{err}");
    let (code, _, err) = gonio(&["trace"]);
    assert_ne!(code, 0);
    assert!(err.contains("FILE"), "{err}");
}
