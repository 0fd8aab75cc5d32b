//! Roughness parameters of the real sample files against tests/data/REFERENCE-VALUES.md
//! (surfalize 0.19.2 for Sa…Sku, Sdq, Sdr, Sal, Str; Gwyddion's profile ACF for Lc).
//!
//! Tolerances (relative): Sa, Sq, Ssk, Sku, Sdq, Sdr 1e-4; Lc 2 %; Sal, Str 3 %.

use gonio::formats::{load, ReadOptions};
use gonio::roughness::{roughness, roughness_report, Roughness};
use gonio::surface::{FillMethod, HeightMap};

const UM: f64 = 1e-6;

/// One row of REFERENCE-VALUES.md, lengths in micrometres.
struct Reference {
    sa: f64,
    sq: f64,
    ssk: f64,
    sku: f64,
    sdq: f64,
    sdr: f64,
    sal: f64,
    str_ratio: f64,
    lc_x: f64,
    lc_y: f64,
}

const AL3D_RAW: Reference = Reference {
    sa: 6.39404,
    sq: 7.68827,
    ssk: -0.0331128,
    sku: 2.24977,
    sdq: 0.241599,
    sdr: 2.86186,
    sal: 39.6145,
    str_ratio: 0.381508,
    lc_x: 22.1683,
    lc_y: 32.8665,
};

const AL3D_LEVELLED: Reference = Reference {
    sa: 0.230196,
    sq: 0.289822,
    ssk: -0.00497653,
    sku: 3.07128,
    sdq: 0.089687,
    sdr: 0.39978,
    sal: 12.3944,
    str_ratio: 0.272783,
    lc_x: 6.32577,
    lc_y: 7.47105,
};

const SKI_LEVELLED: Reference = Reference {
    sa: 15.2355,
    sq: 18.1528,
    ssk: -0.873929,
    sku: 2.54466,
    sdq: 0.357211,
    sdr: 5.72537,
    sal: 125.651,
    str_ratio: 0.0241731,
    lc_x: 203.915,
    lc_y: 123.65,
};

fn data(path: &str) -> HeightMap {
    let full = format!("{}/tests/data/{path}", env!("CARGO_MANIFEST_DIR"));
    load(&full, &ReadOptions::default()).unwrap_or_else(|e| panic!("loading {path}: {e}"))
}

/// Checks every parameter and reports all mismatches at once.
fn check(label: &str, got: &Roughness, want: &Reference) {
    let rows = [
        ("Sa", got.sa_m / UM, want.sa, 1e-4),
        ("Sq", got.sq_m / UM, want.sq, 1e-4),
        ("Ssk", got.ssk, want.ssk, 1e-4),
        ("Sku", got.sku, want.sku, 1e-4),
        ("Sdq", got.sdq, want.sdq, 1e-4),
        ("Sdr", got.sdr_percent, want.sdr, 1e-4),
        ("Sal", got.sal_m / UM, want.sal, 0.03),
        ("Str", got.str_ratio, want.str_ratio, 0.03),
        ("Lc_x", got.lc_x_m / UM, want.lc_x, 0.02),
        ("Lc_y", got.lc_y_m / UM, want.lc_y, 0.02),
    ];
    let failures: Vec<String> = rows
        .iter()
        .filter(|(_, value, expected, tolerance)| {
            (value / expected - 1.0).abs().is_nan() || (value / expected - 1.0).abs() > *tolerance
        })
        .map(|(name, value, expected, tolerance)| {
            format!(
                "{name}: {value} vs {expected} (relative {:.2e}, tolerance {tolerance:e})",
                value / expected - 1.0
            )
        })
        .collect();
    assert!(failures.is_empty(), "{label}:\n  {}", failures.join("\n  "));
    // Internal consistency the reference does not list.
    assert!((got.sz_m - got.sp_m - got.sv_m).abs() <= 1e-12 * got.sz_m);
    assert!(got.lc_min_m > 0.0 && got.lc_min_m <= got.lc_max_m);
}

#[test]
fn al3d_raw_matches_the_reference() {
    let map = data("al3d/al3d-1.al3d");
    assert_eq!((map.nx(), map.ny()), (200, 296));
    assert!((map.dx() / (0.438027 * UM) - 1.0).abs() < 1e-5);
    let report = roughness_report(&map).unwrap();
    check("al3d-1 raw", &report.parameters, &AL3D_RAW);
    // On the raw (tilted) map the region above 0.2 reaches the edge of the lag field: the listed
    // Str is surfalize's bound (Sal / longest decay measured), and it is flagged as such.
    assert!(report.bounded.str_ratio);
}

#[test]
fn al3d_levelled_matches_the_reference() {
    let map = data("al3d/al3d-1.al3d").levelled().unwrap();
    let report = roughness_report(&map).unwrap();
    check("al3d-1 levelled", &report.parameters, &AL3D_LEVELLED);
    assert!(!report.bounded.any(), "{:?}", report.bounded);
}

#[test]
fn ski_infinite_focus_levelled_matches_the_reference() {
    let map = data("x3p/SkiInfiniteFocus.x3p");
    assert_eq!((map.nx(), map.ny()), (1197, 940));
    assert!(map.has_masked_points());
    // surfalize cannot leave points out: the reference filled the non-measured points (nearest)
    // and then levelled, so this reproduces that pipeline.
    let filled = map.filled(FillMethod::Nearest).unwrap().levelled().unwrap();
    check(
        "SkiInfiniteFocus filled + levelled",
        &roughness(&filled).unwrap(),
        &SKI_LEVELLED,
    );

    // gonio's own pipeline leaves the 0.4 % masked points out of the height and slope parameters
    // instead: close to, but not within 1e-4 of, the filled-map values.
    let levelled = map.levelled().unwrap();
    let own = roughness(&levelled).unwrap();
    for (name, value, expected, tolerance) in [
        ("Sa", own.sa_m / UM, SKI_LEVELLED.sa, 1e-3),
        ("Sq", own.sq_m / UM, SKI_LEVELLED.sq, 1e-3),
        ("Sdq", own.sdq, SKI_LEVELLED.sdq, 5e-3),
        ("Sal", own.sal_m / UM, SKI_LEVELLED.sal, 0.03),
        ("Lc_x", own.lc_x_m / UM, SKI_LEVELLED.lc_x, 0.02),
    ] {
        assert!(
            (value / expected - 1.0).abs() < tolerance,
            "masked-points-excluded {name}: {value} vs {expected}"
        );
    }
}
