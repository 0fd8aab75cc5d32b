//! The spread of the gloss over the visible surfaces of one objective (the paper's Table 3: load
//! several maps of a grade and read how uniform its gloss is), beside the part of it that the ray
//! count explains.

use super::gonio_app::SurfaceSlot;
use crate::study::gloss::{gloss_dispersion, GlossDispersion};
use crate::study::multiscale::group_maps;
use crate::study::MapInfo;
use eframe::egui::{self, Ui};

/// Label of the dispersion lines (tests find them by it).
pub const DISPERSION_HEADING: &str = "gloss over maps of one objective";

/// One objective's line: its label and the dispersion of its surfaces' gloss.
#[derive(Debug, Clone, PartialEq)]
pub struct DispersionLine {
    pub label: String,
    pub spread: GlossDispersion,
}

/// The objectives (or spacings) with at least two loaded surfaces whose trace is complete.
pub fn dispersion_lines(slots: &[&SurfaceSlot]) -> Vec<DispersionLine> {
    let traced: Vec<(MapInfo, f64, f64)> = slots
        .iter()
        .filter_map(|slot| {
            let result = slot.result.as_ref().filter(|r| r.complete)?;
            let surface = slot.loaded()?;
            Some((
                MapInfo::of(&surface.map),
                result.gloss,
                result.gloss_standard_error,
            ))
        })
        .collect();
    let infos: Vec<MapInfo> = traced.iter().map(|t| t.0).collect();
    group_maps(&infos)
        .into_iter()
        .filter(|group| group.indices.len() >= 2)
        .map(|group| DispersionLine {
            label: group.label,
            spread: gloss_dispersion(
                &group
                    .indices
                    .iter()
                    .map(|&k| (traced[k].1, traced[k].2))
                    .collect::<Vec<_>>(),
            ),
        })
        .collect()
}

/// The lines under the readouts (nothing when no objective has two traced surfaces).
pub fn dispersion_ui(ui: &mut Ui, slots: &[&SurfaceSlot]) {
    let lines = dispersion_lines(slots);
    if lines.is_empty() {
        return;
    }
    ui.strong(DISPERSION_HEADING).on_hover_text(
        "Mean and sample standard deviation of the gloss I(θ) of the visible surfaces measured with \
         the same objective, and their dispersion (std / mean, the paper's Table 3). The Monte-Carlo \
         part is the surfaces' mean standard error over the mean: a dispersion well above it comes \
         from the surfaces, not from the number of rays.",
    );
    egui::Grid::new("dispersion-grid")
        .striped(true)
        .show(ui, |ui| {
            for line in &lines {
                let spread = &line.spread;
                ui.label(format!("{} · {} surfaces", line.label, spread.count));
                ui.label(format!("gloss {:.4} ± {:.4}", spread.mean, spread.std));
                ui.label(format!(
                    "dispersion {:.3} (Monte-Carlo part {:.3})",
                    spread.dispersion, spread.monte_carlo_dispersion
                ));
                ui.end_row();
            }
        });
}
