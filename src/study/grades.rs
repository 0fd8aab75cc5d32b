//! What the paper publishes about its five grades (Vernhes et al. 2008): Table 1 (physical
//! properties), Table 2 (maximum of the scattering indicatrix, goniometer and ray tracing per
//! objective, normalised to JET+), Table 3 (dispersion of the simulated gloss) and the two Sq values
//! of Fig. 2 that the text states (Section 4A). Values are as printed; see the notes on each table.

pub use crate::surface::synthesis::PaperGrade;
use serde::Serialize;

/// One instrument reading of Table 1, which also prints "out of range" and "> 20000".
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reading {
    /// A measured value.
    Value(f64),
    /// Above the instrument's range; at least this value.
    AtLeast(f64),
    /// Outside the instrument's range (no value printed).
    OutOfRange,
}

/// Table 1: physical paper properties.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhysicalProperties {
    /// Basis weight, g/m².
    pub basis_weight_g_per_m2: f64,
    /// Thickness, metres.
    pub thickness_m: f64,
    /// Parker Print-Surf roughness, metres.
    pub pps_m: Reading,
    /// Bendtsen air-leak roughness, mL/min.
    pub bendtsen_ml_per_min: Reading,
    /// Bekk smoothness, seconds (higher is smoother).
    pub bekk_s: Reading,
}

/// Table 1 of the paper for `grade`.
pub fn physical_properties(grade: PaperGrade) -> PhysicalProperties {
    use Reading::{AtLeast, OutOfRange, Value};
    let (weight, thickness_um, pps, bendtsen, bekk) = match grade {
        PaperGrade::QMinus => (81.2, 110.8, Value(5.8e-6), Value(129.6), Value(16.9)),
        PaperGrade::QPlus => (120.4, 124.7, Value(3.2e-6), Value(25.0), Value(109.2)),
        PaperGrade::Coated => (114.7, 92.0, Value(1.8e-6), Value(13.9), Value(517.1)),
        PaperGrade::JetMinus => (126.8, 163.6, Value(3.4e-6), Value(38.9), Value(93.8)),
        PaperGrade::JetPlus => (255.6, 273.0, OutOfRange, OutOfRange, AtLeast(20000.0)),
    };
    PhysicalProperties {
        basis_weight_g_per_m2: weight,
        thickness_m: thickness_um * 1e-6,
        pps_m: pps,
        bendtsen_ml_per_min: bendtsen,
        bekk_s: bekk,
    }
}

/// Table 2, goniometer column: the measured maximum of the scattering indicatrix (75°, 550 nm),
/// normalised to JET+.
pub fn measured_relative_gloss(grade: PaperGrade) -> f64 {
    match grade {
        PaperGrade::QMinus => 0.02,
        PaperGrade::QPlus => 0.05,
        PaperGrade::Coated => 0.26,
        PaperGrade::JetMinus => 0.02,
        PaperGrade::JetPlus => 1.00,
    }
}

/// Table 2, ray-tracing columns: the simulated maximum of the indicatrix at objective `factor`
/// (5, 10, 20, 50, 100), normalised to JET+; None for another factor. (At x5 Q+ comes out above C,
/// which the text notes: "the x5 magnification does not allow a ranking".)
pub fn simulated_relative_gloss(grade: PaperGrade, factor: u32) -> Option<f64> {
    let row: [f64; 5] = match grade {
        PaperGrade::QMinus => [0.36, 0.18, 0.09, 0.04, 0.02],
        PaperGrade::QPlus => [0.43, 0.35, 0.19, 0.05, 0.04],
        PaperGrade::Coated => [0.42, 0.55, 0.42, 0.33, 0.24],
        PaperGrade::JetMinus => [0.25, 0.17, 0.09, 0.04, 0.02],
        PaperGrade::JetPlus => [1.0; 5],
    };
    factor_index(factor).map(|k| row[k])
}

/// Table 3: dispersion (standard deviation / mean) of the simulated gloss over the 20 maps, at x50 and
/// x100; None for another factor. Note: as printed, the columns disagree with the text ("the two worst
/// dispersions were obtained for Q- and JET-, and the best correspond to JET+"; "smaller when the
/// magnifications increase, except for paper Q-"), so the column order of the printed table is
/// doubtful; the values are kept as printed.
pub fn simulated_gloss_dispersion(grade: PaperGrade, factor: u32) -> Option<f64> {
    let (x50, x100) = match grade {
        PaperGrade::QMinus => (0.20, 0.15),
        PaperGrade::QPlus => (0.54, 0.61),
        PaperGrade::Coated => (0.15, 0.11),
        PaperGrade::JetMinus => (0.08, 0.03),
        PaperGrade::JetPlus => (0.14, 0.13),
    };
    match factor {
        50 => Some(x50),
        100 => Some(x100),
        _ => None,
    }
}

/// The Sq values of Fig. 2 that the text states (mean of 20 maps, mean-plane levelled): JET+ falls
/// "from 292 nm (x20) down to 44 nm (x100)". None elsewhere (the figure's other points are not
/// given as numbers).
pub fn published_sq_m(grade: PaperGrade, factor: u32) -> Option<f64> {
    match (grade, factor) {
        (PaperGrade::JetPlus, 20) => Some(292e-9),
        (PaperGrade::JetPlus, 100) => Some(44e-9),
        _ => None,
    }
}

fn factor_index(factor: u32) -> Option<usize> {
    [5, 10, 20, 50, 100].iter().position(|&f| f == factor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn published_ranking_of_gloss_at_high_magnification() {
        // Text: for magnifications above x10 the ranking of the goniometer is respected.
        for factor in [20, 50, 100] {
            let sim = |g| simulated_relative_gloss(g, factor).unwrap();
            assert!(sim(PaperGrade::JetPlus) > sim(PaperGrade::Coated));
            assert!(sim(PaperGrade::Coated) > sim(PaperGrade::QPlus));
            assert!(sim(PaperGrade::QPlus) >= sim(PaperGrade::QMinus));
        }
        assert!(
            simulated_relative_gloss(PaperGrade::QPlus, 5)
                > simulated_relative_gloss(PaperGrade::Coated, 5)
        );
        assert_eq!(published_sq_m(PaperGrade::JetPlus, 20), Some(292e-9));
        assert_eq!(simulated_relative_gloss(PaperGrade::QMinus, 7), None);
    }
}
