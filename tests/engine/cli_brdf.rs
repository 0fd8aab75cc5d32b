//! `gonio brdf` as a user runs it: the CSV's columns and energy, the ASTM layout, bad input.

use crate::common::gonio;

fn synth_flat(dir: &std::path::Path) -> String {
    let path = dir.join("flat.x3p").display().to_string();
    let (code, _, err) = gonio(&[
        "synth", "flat", "--nx", "64", "--ny", "64", "--dx-um", "1", "-o", &path,
    ]);
    assert_eq!(code, 0, "{err}");
    path
}

#[test]
fn brdf_writes_the_csv_with_fresnel_in_the_specular_bin() {
    let dir = tempfile::tempdir().unwrap();
    let map = synth_flat(dir.path());
    let out = dir.path().join("brdf.csv");
    let out_s = out.display().to_string();
    let (code, text, err) = gonio(&[
        "brdf",
        &map,
        "--theta",
        "20,60",
        "--rays",
        "4000",
        "--traces",
        "2",
        "--edges",
        "periodic",
        "--lamp-radius-um",
        "5",
        "--out",
        &out_s,
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("2 incidences"), "{text}");
    let mut reader = csv::Reader::from_path(&out).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "theta_i_deg",
            "phi_i_deg",
            "theta_o_deg",
            "phi_o_deg",
            "brdf_per_sr",
            "solid_angle_sr",
            "standard_error"
        ]
    );
    let rows: Vec<Vec<f64>> = reader
        .records()
        .map(|r| r.unwrap().iter().map(|v| v.parse().unwrap()).collect())
        .collect();
    // Default bins: 45 x 45 per incidence.
    assert_eq!(rows.len(), 2 * 45 * 45);
    for theta in [20.0f64, 60.0] {
        let of: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] == theta).collect();
        assert_eq!(of.len(), 45 * 45);
        let energy: f64 = of
            .iter()
            .map(|r| r[4] * r[2].to_radians().cos() * r[5])
            .sum();
        let fresnel = gonio::optics::fresnel_unpolarised(theta.to_radians().cos(), 1.5);
        assert!(
            (energy - fresnel).abs() < 1e-9,
            "{theta}: {energy} vs {fresnel}"
        );
        let solid: f64 = of.iter().map(|r| r[5]).sum();
        assert!((solid - 2.0 * std::f64::consts::PI).abs() < 1e-9);
    }
    // An ASTM file of the same trace: header keywords and radians.
    let astm = dir.path().join("brdf.astm");
    let (code, _, err) = gonio(&[
        "brdf",
        &map,
        "--theta",
        "30",
        "--rays",
        "2000",
        "--format",
        "astm",
        "--out",
        &astm.display().to_string(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&astm).unwrap();
    assert!(text.contains("NUM_POINTS 2025"), "{text:.300}");
    assert!(text.contains("VARS theta_i,phi_i,theta_s,phi_s,BRDF"));
    let first = text.lines().find(|l| l.starts_with("0.5")).unwrap();
    let theta_i: f64 = first.split(',').next().unwrap().parse().unwrap();
    assert!((theta_i - 30f64.to_radians()).abs() < 1e-6);
}

#[test]
fn brdf_refuses_bad_input_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let map = synth_flat(dir.path());
    let out = dir.path().join("x.csv").display().to_string();
    let (code, _, err) = gonio(&["brdf", &map, "--theta", "20,abc", "--out", &out]);
    assert_ne!(code, 0);
    assert!(err.contains("abc"), "{err}");
    let (code, _, err) = gonio(&["brdf", &map, "--theta", "95", "--out", &out]);
    assert_ne!(code, 0);
    assert!(err.contains("lamp polar angle"), "{err}");
    let (code, _, err) = gonio(&[
        "brdf", &map, "--theta", "20", "--traces", "1", "--out", &out,
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("--traces"), "{err}");
    assert!(!std::path::Path::new(&out).exists());
}
