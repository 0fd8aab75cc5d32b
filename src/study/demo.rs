//! The demonstration study (`gonio study --demo`): the five grades of the synthetic paper model
//! ([`crate::surface::synthesis::paper()`], labelled synthetic everywhere) at each of the paper's
//! objectives, several maps each, compared with the goniometer column of the paper's Table 2 as
//! published (Vernhes et al. 2008), which it carries as its "measured" values.
//!
//! To run in seconds, the demo's maps are narrower than the paper's images across the plane of
//! incidence and as wide along it: 1280 points along x (the spot of the paper's lamp at 75° spans
//! 1932 of the 2048 µm at x5, and the same share at every objective, since the lamp radius scales
//! with the step), [`DEMO_ROWS`] rows along y, where the spot is only the lamp's diameter across
//! (500 µm of the x5 field's 512 µm). The step is each objective's own, so the slopes the light
//! sees are the paper's; only the levelling plane is fitted over the smaller field.

use super::gloss::GlossStudyOptions;
use super::grade_study::{CellPlan, GradePlan, MapSource, StudyPlan};
use super::grades::measured_relative_gloss;
use super::magnification::{MAGNIFICATIONS, PAPER_NX};
use crate::surface::synthesis::PaperGrade;

/// Rows of each demonstration map: the paper lamp's diameter across is 300 to 312 steps at every
/// objective (500 µm at 1.6 µm … 24 µm at 80 nm), so 320 rows hold it at every objective.
pub const DEMO_ROWS: usize = 320;

/// Maps per grade and objective in the demonstration.
pub const DEMO_MAPS: usize = 3;

/// The grades in the order of the paper's tables.
pub const TABLE_ORDER: [PaperGrade; 5] = [
    PaperGrade::QMinus,
    PaperGrade::QPlus,
    PaperGrade::Coated,
    PaperGrade::JetMinus,
    PaperGrade::JetPlus,
];

/// The name a synthetic grade carries in a study: "JET+ (synthetic)".
pub fn synthetic_name(grade: PaperGrade) -> String {
    format!("{} (synthetic)", grade.name())
}

/// Where the demonstration's measured values come from.
pub const PUBLISHED_SOURCE: &str =
    "published goniometer values (Vernhes et al. 2008, Table 2; 75 deg, 550 nm), not measured here";

/// The demonstration study: every grade of [`TABLE_ORDER`] at every objective, `maps` maps of
/// [`PAPER_NX`] x `rows` points each (seeds 1, 2, … per cell, different for every cell), traced
/// with `options` (the paper's trace: [`GlossStudyOptions::default`]).
pub fn demo_plan(maps: usize, rows: usize, options: GlossStudyOptions) -> StudyPlan {
    let grades = TABLE_ORDER
        .iter()
        .enumerate()
        .map(|(g, &grade)| GradePlan {
            name: synthetic_name(grade),
            cells: MAGNIFICATIONS
                .iter()
                .enumerate()
                .map(|(m, objective)| CellPlan {
                    label: objective.label.to_string(),
                    magnification: Some(f64::from(objective.factor)),
                    maps: (0..maps)
                        .map(|k| MapSource::Synthetic {
                            grade,
                            objective: *objective,
                            nx: PAPER_NX,
                            ny: rows,
                            seed: 1 + (100_000 * g + 10_000 * m + k) as u64,
                        })
                        .collect(),
                })
                .collect(),
            measured: Some(measured_relative_gloss(grade)),
            measured_curve: None,
        })
        .collect();
    StudyPlan {
        grades,
        reference_grade: synthetic_name(PaperGrade::JetPlus),
        options,
        measured_source: Some(PUBLISHED_SOURCE.to_string()),
        synthetic: true,
        skip_unreadable: false,
    }
}
