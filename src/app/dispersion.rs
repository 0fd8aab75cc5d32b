//! The spread of the gloss over repeat maps of one grade at one objective (the paper's Table 3:
//! load several maps of a grade and read how uniform its gloss is), beside the part of it that
//! the ray count explains. Maps of different grades are never pooled: their spread is the grades'
//! difference, not a dispersion.

use super::gonio_app::SurfaceSlot;
use crate::study::gloss::{gloss_dispersion, GlossDispersion};
use crate::study::multiscale::group_maps;
use crate::study::MapInfo;
use eframe::egui::{self, Ui};
use std::collections::BTreeMap;

/// Label of the dispersion table (tests find it by it).
pub const DISPERSION_HEADING: &str = "gloss over repeat maps of one grade";

/// One grade at one objective: the dispersion of its surfaces' gloss.
#[derive(Debug, Clone, PartialEq)]
pub struct DispersionLine {
    pub grade: String,
    /// The objective (or spacing) label.
    pub label: String,
    pub spread: GlossDispersion,
}

/// The (grade, objective) pairs with at least two loaded surfaces whose trace is complete, by
/// grade name and then from the coarsest objective to the finest.
pub fn dispersion_lines(slots: &[&SurfaceSlot]) -> Vec<DispersionLine> {
    let mut by_grade: BTreeMap<String, Vec<(MapInfo, f64, f64)>> = BTreeMap::new();
    for slot in slots {
        let (Some(result), Some(surface)) =
            (slot.result.as_ref().filter(|r| r.complete), slot.loaded())
        else {
            continue;
        };
        by_grade.entry(slot.entry.grade()).or_default().push((
            MapInfo::of(&surface.map),
            result.gloss,
            result.gloss_standard_error,
        ));
    }
    let mut lines = Vec::new();
    for (grade, traced) in by_grade {
        let infos: Vec<MapInfo> = traced.iter().map(|t| t.0).collect();
        for group in group_maps(&infos) {
            if group.indices.len() < 2 {
                continue;
            }
            let values: Vec<(f64, f64)> = group
                .indices
                .iter()
                .map(|&k| (traced[k].1, traced[k].2))
                .collect();
            lines.push(DispersionLine {
                grade: grade.clone(),
                label: group.label,
                spread: gloss_dispersion(&values),
            });
        }
    }
    lines
}

/// The lines under the readouts (nothing when no objective has two traced surfaces).
pub fn dispersion_ui(ui: &mut Ui, slots: &[&SurfaceSlot]) {
    let lines = dispersion_lines(slots);
    if lines.is_empty() {
        return;
    }
    ui.strong(DISPERSION_HEADING).on_hover_text(
        "Per grade and objective: mean and sample standard deviation of the gloss I(θ) of the \
         visible maps of that grade, and their dispersion (std / mean, the reference study's Table \
         3). Maps of different grades are not pooled. A map's grade is its synthetic grade or its \
         file name without the map number (set it in the surface panel). The Monte-Carlo part is \
         the maps' mean standard error over the mean: a dispersion well above it comes from the \
         surface, not from the number of rays.",
    );
    egui::Grid::new("dispersion-grid")
        .striped(true)
        .show(ui, |ui| {
            for line in &lines {
                let spread = &line.spread;
                ui.label(format!(
                    "{} {} · {} maps",
                    line.grade, line.label, spread.count
                ));
                ui.label(format!("gloss {:.4} ± {:.4}", spread.mean, spread.std));
                if spread.dispersion.is_finite() {
                    ui.label(format!(
                        "dispersion {:.3} (Monte-Carlo part {:.3})",
                        spread.dispersion, spread.monte_carlo_dispersion
                    ));
                } else {
                    ui.label("dispersion undefined: no gloss");
                }
                ui.end_row();
            }
        });
}
