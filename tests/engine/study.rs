//! The multiscale study (Section 4A, Fig. 2) on synthetic surfaces.

use gonio::roughness::amplitude;
use gonio::study::grades::published_sq_m;
use gonio::study::{
    magnification_table, paper_magnification_study, window_study, Magnification, ScaleRow,
    WindowStudyOptions, MAGNIFICATIONS,
};
use gonio::surface::synthesis::{gaussian, paper, GaussianRoughness, GaussianSpec, PaperGrade};
use gonio::surface::HeightMap;
use rayon::prelude::*;

const UM: f64 = 1e-6;

fn levelled_sq(map: &HeightMap) -> f64 {
    amplitude(&map.levelled().unwrap()).unwrap().sq_m
}

/// Mean levelled Sq of `seeds` synthetic maps of `grade` at `objective`, `nx` points across the
/// paper's field.
fn mean_sq(grade: PaperGrade, objective: &Magnification, nx: usize, seeds: u64) -> f64 {
    let ny = nx * 4 / 5;
    let sampled = objective.with_points_across(nx);
    let total: f64 = (0..seeds)
        .into_par_iter()
        .map(|seed| levelled_sq(&paper(grade, &sampled, nx, ny, seed).unwrap()))
        .sum();
    total / seeds as f64
}

#[test]
fn jet_plus_reproduces_the_two_published_sq_values() {
    // "S_q value can be divided by a factor of 6 from 292 nm (x20) down to 44 nm (x100)", each the
    // mean of 20 measurements: here the mean of 20 synthetic maps of 192 x 153 over the same fields.
    for factor in [20, 100] {
        let objective = Magnification::by_factor(factor).unwrap();
        let published = published_sq_m(PaperGrade::JetPlus, factor).unwrap();
        let measured = mean_sq(PaperGrade::JetPlus, objective, 192, 20);
        assert!(
            (measured / published - 1.0).abs() < 0.15,
            "x{factor}: {measured:e} m vs {published:e} m"
        );
    }
}

#[test]
fn sq_falls_with_magnification_and_grades_keep_their_ranking() {
    let nx = 160;
    let table: Vec<Vec<f64>> = PaperGrade::SMOOTHEST_FIRST
        .iter()
        .map(|&grade| {
            MAGNIFICATIONS
                .iter()
                .map(|objective| mean_sq(grade, objective, nx, 4))
                .collect()
        })
        .collect();
    for (grade, row) in PaperGrade::SMOOTHEST_FIRST.iter().zip(&table) {
        for pair in row.windows(2) {
            assert!(pair[1] < pair[0], "{grade}: Sq does not fall: {row:?}");
        }
    }
    // Ranking JET+ < C < Q+ < JET- < Q- at x50 and x100 (the column index of MAGNIFICATIONS).
    for column in [3, 4] {
        for pair in table.windows(2) {
            assert!(
                pair[0][column] < pair[1][column],
                "{}: ranking broken: {:?} vs {:?}",
                MAGNIFICATIONS[column].label,
                pair[0],
                pair[1]
            );
        }
    }
    // Office paper Q-: a few um at x5, a few hundred nm at x100.
    let q_minus = &table[4];
    assert!(q_minus[0] > 2e-6 && q_minus[0] < 8e-6, "{q_minus:?}");
    assert!(q_minus[4] > 2e-7 && q_minus[4] < 1.2e-6, "{q_minus:?}");
}

#[test]
fn model_prediction_matches_its_maps_for_a_gaussian_component() {
    // A model with only the coating's Gaussian roughness is a Gaussian field of known PSD: the mean
    // Sq² of its levelled maps must be what expected_sq sums (mean plane removal included).
    let mut model = PaperGrade::JetPlus.model();
    model.formation.sigma_m = 0.0;
    model.fibres.coverage = 0.0;
    model.fines.sigma_m = 0.0;
    model.coating.as_mut().unwrap().roughness = GaussianRoughness {
        sigma_m: 50e-9,
        correlation_m: 20.0 * UM,
    };
    let (nx, ny, spacing) = (128, 100, 1.0 * UM);
    let expected = model.expected_sq(nx, ny, spacing).unwrap();
    // The field holds few correlation areas: the levelled Sq is clearly below sigma.
    assert!(expected < 0.9 * 50e-9, "{expected:e}");
    let seeds = 24;
    let mean_square: f64 = (0..seeds)
        .into_par_iter()
        .map(|seed| levelled_sq(&model.generate(nx, ny, spacing, seed).unwrap()).powi(2))
        .sum::<f64>()
        / seeds as f64;
    assert!(
        (mean_square.sqrt() / expected - 1.0).abs() < 0.06,
        "{:e} vs {expected:e}",
        mean_square.sqrt()
    );
}

fn gaussian_map(nx: usize, lc: f64, seed: u64) -> HeightMap {
    gaussian(&GaussianSpec {
        nx,
        ny: nx,
        dx: UM,
        sq_m: 0.1 * UM,
        lc_x_m: lc,
        lc_y_m: lc,
        seed,
    })
    .unwrap()
}

#[test]
fn windows_of_a_gaussian_map_lose_variance_as_the_closed_form_says() {
    let (sigma, lc) = (0.1 * UM, 3.0 * UM);
    let map = gaussian_map(512, lc, 7);
    let options = WindowStudyOptions {
        min_points: 32,
        decimations: vec![1, 2],
    };
    let rows = window_study(&map, &options).unwrap();
    let own: Vec<&ScaleRow> = rows.iter().filter(|r| r.decimation == 1).collect();
    let sizes: Vec<usize> = own.iter().map(|r| r.window_points).collect();
    assert_eq!(sizes, [512, 256, 128, 64, 32]);
    assert_eq!(own[4].count, 256);
    // Small windows measure a smaller Sq, converging to the full map's as they grow.
    for pair in own.windows(2) {
        assert!(pair[1].sq_mean_m < pair[0].sq_mean_m, "{:?}", sizes);
    }
    assert!((own[0].sq_mean_m / sigma - 1.0).abs() < 0.01);
    assert!((own[1].sq_mean_m / own[0].sq_mean_m - 1.0).abs() < 0.02);
    // Removing the mean plane of a window of area A takes about 3 pi Lc² / A of the variance of a
    // Gaussian-ACF field (three basis functions, each holding sigma² ∫ρ dA / A = sigma² pi Lc² / A).
    for row in &own[2..] {
        let area = row.window_size_m * row.window_size_y_m;
        let expected = sigma * sigma * (1.0 - 3.0 * std::f64::consts::PI * lc * lc / area);
        let measured = row.sq_mean_m * row.sq_mean_m;
        assert!(
            (measured / expected - 1.0).abs() < 0.03,
            "{} points: {measured:e} vs {expected:e}",
            row.window_points
        );
    }
    // Lc of the whole map is the requested one; decimated rows have twice the step.
    assert!(
        (own[0].lc_mean_m / lc - 1.0).abs() < 0.08,
        "{}",
        own[0].lc_mean_m
    );
    let decimated: Vec<&ScaleRow> = rows.iter().filter(|r| r.decimation == 2).collect();
    assert_eq!(decimated[0].window_points, 256);
    assert!(decimated
        .iter()
        .all(|r| (r.spacing_m - 2.0 * UM).abs() < 1e-18));
    assert!((decimated[0].sq_mean_m / sigma - 1.0).abs() < 0.02);
    let json = serde_json::to_value(own[2]).unwrap();
    for field in [
        "window_points",
        "window_size_m",
        "spacing_m",
        "count",
        "sq_mean_m",
        "sq_std_m",
        "lc_mean_m",
        "lc_std_m",
    ] {
        assert!(json.get(field).is_some(), "{field} missing from {json}");
    }
}

#[test]
fn magnification_table_groups_and_averages() {
    // Three maps "at x20" and two at an unknown objective with another spacing.
    let mut maps = Vec::new();
    for seed in 0..3 {
        let mut map = gaussian_map(64, 3.0 * UM, seed).scaled_heights(1.0 + seed as f64);
        map.metadata.magnification = Some(20.0);
        maps.push(map);
    }
    for seed in 0..2 {
        let map = gaussian(&GaussianSpec {
            nx: 64,
            ny: 64,
            dx: 2.0 * UM,
            sq_m: 0.5 * UM,
            lc_x_m: 6.0 * UM,
            lc_y_m: 6.0 * UM,
            seed,
        })
        .unwrap();
        let mut map = map;
        map.metadata.magnification = None;
        maps.push(map);
    }
    let rows = magnification_table(&maps).unwrap();
    assert_eq!(rows.len(), 2);
    // Largest spacing (2 um) first.
    assert_eq!(rows[0].count, 2);
    assert_eq!(rows[0].label, "2.00 µm");
    assert_eq!(rows[1].label, "x20");
    assert_eq!(rows[1].magnification, Some(20.0));
    // Mean and sample standard deviation of the three levelled Sq values.
    let sq: Vec<f64> = maps[..3].iter().map(levelled_sq).collect();
    let mean = sq.iter().sum::<f64>() / 3.0;
    let std = (sq.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
    assert!((rows[1].sq_mean_m / mean - 1.0).abs() < 1e-12);
    assert!((rows[1].sq_std_m / std - 1.0).abs() < 1e-9);
    // Scaling heights does not change Lc: its spread is only the seeds' scatter.
    assert!(rows[1].lc_std_m < 0.2 * rows[1].lc_mean_m);
    assert!((rows[1].field_x_m - 64.0 * UM).abs() < 1e-15);
}

#[test]
fn paper_study_has_one_row_per_objective() {
    let rows = paper_magnification_study(PaperGrade::Coated, 96, 76, 2, 11).unwrap();
    let labels: Vec<&str> = rows.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(labels, ["x5", "x10", "x20", "x50", "x100"]);
    for (row, objective) in rows.iter().zip(MAGNIFICATIONS.iter()) {
        assert_eq!(row.count, 2);
        let (field_x, _) = objective.paper_field_m();
        assert!((row.field_x_m / field_x - 1.0).abs() < 1e-12);
    }
    assert!(rows[0].sq_mean_m > rows[4].sq_mean_m);
    let map = paper(
        PaperGrade::Coated,
        &MAGNIFICATIONS[2].with_points_across(96),
        96,
        76,
        1,
    )
    .unwrap();
    assert_eq!(map.metadata.magnification, Some(20.0));
    assert!(map.metadata.synthetic);
    let title = map.metadata.title.unwrap();
    assert!(
        title.contains("synthetic") && title.contains("C") && title.contains("x20"),
        "{title}"
    );
}

/// The synthetic Fig. 2 and the trend the paper reports with it [V08 Section 4A]: from x5 to x100
/// both Sq and the correlation length fall, because each objective's smaller field holds fewer of
/// the long wavelengths (formation, fibres) and its finer step more of the short ones. Each step
/// down must exceed three standard errors of the difference of the two means (the maps' spread
/// over sqrt(count) each), so the trend is the surfaces', not the seeds'. Small maps (128 x 102
/// over the paper's fields), twelve per point.
#[test]
fn synthetic_fig2_sq_and_lc_fall_with_magnification() {
    let count = 12;
    for grade in [PaperGrade::JetPlus, PaperGrade::QMinus] {
        let rows = paper_magnification_study(grade, 128, 102, count, 0).unwrap();
        let labels: Vec<&str> = rows.iter().map(|r| r.label.as_str()).collect();
        assert_eq!(labels, ["x5", "x10", "x20", "x50", "x100"]);
        let error = |std: f64| std / (count as f64).sqrt();
        for pair in rows.windows(2) {
            let (low, high) = (&pair[0], &pair[1]);
            for (what, a, a_std, b, b_std) in [
                (
                    "Sq",
                    low.sq_mean_m,
                    low.sq_std_m,
                    high.sq_mean_m,
                    high.sq_std_m,
                ),
                (
                    "Lc",
                    low.lc_mean_m,
                    low.lc_std_m,
                    high.lc_mean_m,
                    high.lc_std_m,
                ),
            ] {
                let noise = (error(a_std).powi(2) + error(b_std).powi(2)).sqrt();
                assert!(
                    a - b > 3.0 * noise,
                    "{grade} {what} {} -> {}: {a:e} +- {:e} -> {b:e} +- {:e}",
                    low.label,
                    high.label,
                    error(a_std),
                    error(b_std)
                );
            }
        }
    }
}
