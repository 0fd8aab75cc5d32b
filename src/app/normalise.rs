//! Normalisation of the plotted indicatrices, and the peak table of the paper's Table 2.
//!
//! The paper compares grades by the maximum of their indicatrices "normalized to JET+": every
//! simulated indicatrix is divided by the simulated peak of the reference grade, every measured one
//! by the peak of the reference grade's measured curve, so that the reference reads 1.00 in both
//! columns and the others read their gloss relative to it.

use super::gonio_app::{CurveSlot, SurfaceSlot};
use super::state::Normalisation;

/// The peaks the normalisation is computed from, in the order of the scene's lists.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PeakInputs {
    /// Per surface: whether it is shown, whether it is flagged as the reference, and the peak of
    /// its simulated indicatrix (None until traced).
    pub surfaces: Vec<SurfacePeak>,
    /// Per measured curve: the index of the surface it was measured on and its peak (None until
    /// loaded or when not positive).
    pub curves: Vec<CurvePeak>,
}

/// One surface's entry in [`PeakInputs`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SurfacePeak {
    pub label: String,
    pub shown: bool,
    pub reference: bool,
    pub simulated_peak: Option<f64>,
}

/// One measured curve's entry in [`PeakInputs`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CurvePeak {
    pub surface: Option<usize>,
    pub peak: Option<f64>,
}

/// One row of the peak table: a shown surface's peak relative to the reference's.
#[derive(Debug, Clone, PartialEq)]
pub struct PeakRow {
    /// Index of the surface in the scene.
    pub surface: usize,
    pub label: String,
    /// Simulated peak / the reference's simulated peak.
    pub simulated: Option<f64>,
    /// Peak of this surface's measured curve / peak of the reference's measured curve.
    pub measured: Option<f64>,
}

fn positive(value: f64) -> Option<f64> {
    (value.is_finite() && value > 0.0).then_some(value)
}

/// The largest value of a curve, when positive.
pub fn peak_of(values: &[f64]) -> Option<f64> {
    positive(values.iter().copied().fold(f64::NEG_INFINITY, f64::max))
}

impl PeakInputs {
    /// Collects the peaks from the app's slots.
    pub fn from_slots(
        surfaces: &[SurfaceSlot],
        curves: &[CurveSlot],
        shown: &dyn Fn(&SurfaceSlot) -> bool,
    ) -> Self {
        PeakInputs {
            surfaces: surfaces
                .iter()
                .map(|s| SurfacePeak {
                    label: s.label(),
                    shown: shown(s),
                    reference: s.entry.reference,
                    simulated_peak: s.result.as_ref().and_then(|r| peak_of(&r.indicatrix)),
                })
                .collect(),
            curves: curves
                .iter()
                .map(|c| CurvePeak {
                    surface: c.entry.surface,
                    peak: c.curve.as_ref().and_then(|m| positive(m.max_value())),
                })
                .collect(),
        }
    }

    /// The reference surface: the shown surface flagged as reference, else the first shown one.
    pub fn reference(&self) -> Option<usize> {
        self.surfaces
            .iter()
            .position(|s| s.shown && s.reference)
            .or_else(|| self.surfaces.iter().position(|s| s.shown))
    }

    /// Peak of the first measured curve associated with surface `index`.
    pub fn measured_peak_of(&self, index: usize) -> Option<f64> {
        self.curves
            .iter()
            .filter(|c| c.surface == Some(index))
            .find_map(|c| c.peak)
    }

    fn first_shown_simulated_peak(&self) -> Option<f64> {
        self.surfaces
            .iter()
            .filter(|s| s.shown)
            .find_map(|s| s.simulated_peak)
    }

    /// Factor the simulated indicatrix of surface `index` is multiplied by.
    pub fn surface_scale(&self, mode: Normalisation, index: usize) -> f64 {
        let own = self.surfaces.get(index).and_then(|s| s.simulated_peak);
        match mode {
            Normalisation::Raw => 1.0,
            Normalisation::OwnMax => own.map(|p| 1.0 / p).unwrap_or(1.0),
            Normalisation::Reference => self
                .reference()
                .and_then(|r| self.surfaces.get(r))
                .and_then(|s| s.simulated_peak)
                .or(own)
                .map(|p| 1.0 / p)
                .unwrap_or(1.0),
        }
    }

    /// Factor measured curve `index` is multiplied by (None: it has no positive peak yet).
    pub fn curve_scale(&self, mode: Normalisation, index: usize) -> Option<f64> {
        let curve = self.curves.get(index)?;
        let own = curve.peak?;
        Some(match mode {
            Normalisation::Raw => {
                // To the simulated peak of the surface it was measured on, else the first shown.
                let target = curve
                    .surface
                    .and_then(|s| self.surfaces.get(s))
                    .filter(|s| s.shown)
                    .and_then(|s| s.simulated_peak)
                    .or_else(|| self.first_shown_simulated_peak())
                    .unwrap_or(1.0);
                target / own
            }
            Normalisation::OwnMax => 1.0 / own,
            Normalisation::Reference => {
                let reference = self
                    .reference()
                    .and_then(|r| self.measured_peak_of(r))
                    .unwrap_or(own);
                1.0 / reference
            }
        })
    }

    /// Why the reference normalisation cannot be fully applied, if it cannot.
    pub fn reference_note(&self) -> Option<String> {
        let Some(reference) = self.reference() else {
            return Some("no surface is shown".into());
        };
        let label = self
            .surfaces
            .get(reference)
            .map(|s| s.label.clone())
            .unwrap_or_default();
        if !self.curves.is_empty() && self.measured_peak_of(reference).is_none() {
            return Some(format!(
                "no measured curve is associated with the reference {label}: measured curves \
                 are shown to their own maximum (choose \"measured on\" in the surfaces panel)"
            ));
        }
        None
    }

    /// The paper's Table 2 for the shown surfaces: peaks relative to the reference's.
    pub fn table(&self) -> Vec<PeakRow> {
        let reference = self.reference();
        let reference_simulated = reference
            .and_then(|r| self.surfaces.get(r))
            .and_then(|s| s.simulated_peak);
        let reference_measured = reference.and_then(|r| self.measured_peak_of(r));
        self.surfaces
            .iter()
            .enumerate()
            .filter(|(_, s)| s.shown)
            .map(|(index, s)| PeakRow {
                surface: index,
                label: s.label.clone(),
                simulated: s
                    .simulated_peak
                    .zip(reference_simulated)
                    .map(|(p, r)| p / r),
                measured: self
                    .measured_peak_of(index)
                    .zip(reference_measured)
                    .map(|(p, r)| p / r),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs() -> PeakInputs {
        PeakInputs {
            surfaces: vec![
                SurfacePeak {
                    label: "rough".into(),
                    shown: true,
                    reference: false,
                    simulated_peak: Some(0.02),
                },
                SurfacePeak {
                    label: "smooth".into(),
                    shown: true,
                    reference: true,
                    simulated_peak: Some(0.08),
                },
            ],
            curves: vec![
                CurvePeak {
                    surface: Some(1),
                    peak: Some(500.0),
                },
                CurvePeak {
                    surface: Some(0),
                    peak: Some(100.0),
                },
            ],
        }
    }

    #[test]
    fn reference_divides_simulated_and_measured_by_the_references_peaks() {
        let peaks = inputs();
        assert_eq!(peaks.reference(), Some(1));
        let mode = Normalisation::Reference;
        assert!((peaks.surface_scale(mode, 0) - 1.0 / 0.08).abs() < 1e-12);
        assert!((peaks.curve_scale(mode, 1).unwrap() - 1.0 / 500.0).abs() < 1e-12);
        let table = peaks.table();
        assert_eq!(table.len(), 2);
        assert!((table[1].simulated.unwrap() - 1.0).abs() < 1e-12);
        assert!((table[1].measured.unwrap() - 1.0).abs() < 1e-12);
        assert!((table[0].simulated.unwrap() - 0.25).abs() < 1e-12);
        assert!((table[0].measured.unwrap() - 0.2).abs() < 1e-12);
        assert_eq!(peaks.reference_note(), None);
    }

    #[test]
    fn raw_and_own_max() {
        let peaks = inputs();
        assert_eq!(peaks.surface_scale(Normalisation::Raw, 0), 1.0);
        assert!((peaks.surface_scale(Normalisation::OwnMax, 0) - 50.0).abs() < 1e-9);
        // Raw: a measured curve is scaled to its own surface's simulated peak.
        assert!((peaks.curve_scale(Normalisation::Raw, 1).unwrap() - 0.02 / 100.0).abs() < 1e-15);
        assert!((peaks.curve_scale(Normalisation::OwnMax, 0).unwrap() - 1.0 / 500.0).abs() < 1e-15);
    }

    #[test]
    fn without_a_flag_the_first_shown_surface_is_the_reference() {
        let mut peaks = inputs();
        peaks.surfaces[1].reference = false;
        peaks.surfaces[0].shown = false;
        assert_eq!(peaks.reference(), Some(1));
        peaks.curves[0].surface = None;
        assert!(peaks.reference_note().is_some());
        // No measured curve of the reference: measured curves fall back to their own maximum.
        assert!(
            (peaks.curve_scale(Normalisation::Reference, 1).unwrap() - 1.0 / 100.0).abs() < 1e-15
        );
    }
}
