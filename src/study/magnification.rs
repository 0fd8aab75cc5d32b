//! The objectives of the paper's focus-variation microscope (Alicona IFM, Section 2A) and the virtual
//! lamp used with each (Section 4B).

use serde::Serialize;

/// Points across (x, columns) of the paper's topography images.
pub const PAPER_NX: usize = 1280;
/// Points along y (rows) of the paper's topography images ("1024 x 1280 pixels").
pub const PAPER_NY: usize = 1024;

/// One objective: its sampling step and the radius of the virtual lamp and receptor used with it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Magnification {
    /// Label as the paper writes it, "x5" … "x100".
    pub label: &'static str,
    /// Objective magnification.
    pub factor: u32,
    /// Lateral sampling step, metres (Section 2A: 1.6 µm, 800, 400, 160 and 80 nm).
    pub spacing_m: f64,
    /// Radius of the virtual lamp and receptor, metres (Section 4B: 250, 120, 60, 25 and 12 µm).
    pub lamp_radius_m: f64,
}

/// The paper's five objectives, from the largest field to the smallest.
pub const MAGNIFICATIONS: [Magnification; 5] = [
    Magnification {
        label: "x5",
        factor: 5,
        spacing_m: 1.6e-6,
        lamp_radius_m: 250e-6,
    },
    Magnification {
        label: "x10",
        factor: 10,
        spacing_m: 0.8e-6,
        lamp_radius_m: 120e-6,
    },
    Magnification {
        label: "x20",
        factor: 20,
        spacing_m: 0.4e-6,
        lamp_radius_m: 60e-6,
    },
    Magnification {
        label: "x50",
        factor: 50,
        spacing_m: 0.16e-6,
        lamp_radius_m: 25e-6,
    },
    Magnification {
        label: "x100",
        factor: 100,
        spacing_m: 0.08e-6,
        lamp_radius_m: 12e-6,
    },
];

impl Magnification {
    /// The objective of magnification `factor` (5, 10, 20, 50 or 100).
    pub fn by_factor(factor: u32) -> Option<&'static Magnification> {
        MAGNIFICATIONS.iter().find(|m| m.factor == factor)
    }

    /// The objective named `label`: "x20", "X20", "×20" or "20".
    pub fn from_label(label: &str) -> Option<&'static Magnification> {
        let trimmed = label.trim();
        let digits = trimmed
            .strip_prefix(['x', 'X', '×'])
            .unwrap_or(trimmed)
            .trim();
        digits.parse::<u32>().ok().and_then(Self::by_factor)
    }

    /// The field of a paper-sized image (`PAPER_NX x PAPER_NY` points), metres:
    /// 2.05 x 1.64 mm at x5 down to 102 x 82 µm at x100.
    pub fn paper_field_m(&self) -> (f64, f64) {
        (
            PAPER_NX as f64 * self.spacing_m,
            PAPER_NY as f64 * self.spacing_m,
        )
    }

    /// The same objective sampled with `nx` points across the paper's field instead of
    /// [`PAPER_NX`]: the spacing becomes `spacing_m * PAPER_NX / nx`. Useful for small, fast maps that
    /// still cover the paper's field (the synthetic paper model is specified physically, so the field
    /// is what sets the measured Sq).
    pub fn with_points_across(&self, nx: usize) -> Magnification {
        Magnification {
            spacing_m: self.spacing_m * PAPER_NX as f64 / nx.max(1) as f64,
            ..*self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_matches_the_paper() {
        let labels: Vec<_> = MAGNIFICATIONS.iter().map(|m| m.label).collect();
        assert_eq!(labels, ["x5", "x10", "x20", "x50", "x100"]);
        let x100 = Magnification::from_label("×100").unwrap();
        assert_eq!(x100.spacing_m, 0.08e-6);
        assert_eq!(x100.lamp_radius_m, 12e-6);
        let (fx, fy) = Magnification::by_factor(5).unwrap().paper_field_m();
        assert!((fx - 2.048e-3).abs() < 1e-12 && (fy - 1.6384e-3).abs() < 1e-12);
        assert!(Magnification::from_label("x7").is_none());
        let small = MAGNIFICATIONS[2].with_points_across(256);
        assert!((small.spacing_m - 2.0e-6).abs() < 1e-18);
    }
}
