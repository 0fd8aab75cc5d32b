//! The optically representative surface (the paper's title question, Sections 4A and 5): how
//! large a measured field, and how fine a step, must be for the virtual gloss to stop depending on
//! them.
//!
//! Each map is tiled into windows of decreasing size (the full map, 1/2, 1/4, … per side, down to
//! three correlation lengths or [`MIN_WINDOW_POINTS`] points), each window levelled on its own and
//! traced with a lamp whose spot fits it ([`Lamp::radius_fitting`], the rule `gonio trace` uses
//! by default), at the native step and at each coarser step ([`HeightMap::decimate`]). Per window
//! size and step: the mean gloss over the windows of every map, its dispersion (std / mean, as
//! Table 3), the part of that dispersion the ray count alone gives, and the windows' mean Sq and Lc
//! (the paper's Fig. 2 question beside the optical one).
//!
//! * The representative window is the smallest size `w` such that at every size `>= w` the mean
//!   gloss is within the tolerance (relative) of the full maps' and the dispersion is at most the
//!   tolerance: a window that size gives the gloss of the whole surface, with a spread over
//!   positions no larger than the tolerance.
//! * The representative step is the coarsest step whose full-map gloss, and that of every finer
//!   step, is within the tolerance of the native step's.
//!
//! The surface's own dispersion falls about as Lc / window (the spot averages (window / Lc)²
//! independent patches); the Monte-Carlo part, ∝ N^-1/2, does not fall with the window and is
//! reported apart so that it is not mistaken for the surface's.

use super::gloss::ratio;
use super::model_choice::{answer_gloss, ModelRequest};
use super::multiscale::{mean_std, StudyError};
use crate::roughness::{amplitude, correlation_length_x, correlation_length_y};
use crate::surface::{HeightMap, Levelling};
use crate::trace::{Lamp, TraceConfig};
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Fewest points across a window at the native step.
pub const MIN_WINDOW_POINTS: usize = 32;

/// Fewest points across a decimated window (a coarser step is skipped below it).
pub const MIN_DECIMATED_POINTS: usize = 8;

/// What a representative-surface study traces.
#[derive(Debug, Clone, PartialEq)]
pub struct RepresentativeOptions {
    /// The trace of every window; the lamp radius is set per window size.
    pub config: TraceConfig,
    /// Relative tolerance on the mean and bound on the dispersion.
    pub tolerance: f64,
    /// Steps as multiples of the native one (1 is always included).
    pub decimations: Vec<usize>,
    /// Window sides stop above this many correlation lengths.
    pub min_correlation_lengths: f64,
    /// Most windows traced per size and step, spread evenly over the tiles of every map: enough
    /// for a dispersion known to about 10 % (1 / √(2 (n - 1))), and a bound on the work at small
    /// sizes, where a 1280 x 1024 map has a thousand tiles.
    pub max_windows: usize,
    /// The model answering for each window's gloss (the tracer with `config.rays` by default).
    pub model: ModelRequest,
}

impl Default for RepresentativeOptions {
    fn default() -> Self {
        RepresentativeOptions {
            config: TraceConfig {
                rays: 20_000,
                ..TraceConfig::default()
            },
            tolerance: 0.05,
            decimations: vec![1, 2, 4],
            min_correlation_lengths: 3.0,
            max_windows: 64,
            model: ModelRequest::default(),
        }
    }
}

/// One window size at one step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WindowRow {
    /// Side of the windows along x, metres (windows keep the map's aspect ratio).
    pub window_size_m: f64,
    /// Side along y, metres.
    pub window_size_y_m: f64,
    /// Points across the window at the native step.
    pub window_points: usize,
    pub decimation: usize,
    pub spacing_m: f64,
    /// The lamp radius of this window size (its spot fits the window), metres.
    pub lamp_radius_m: f64,
    /// Windows traced (over every map).
    pub count: usize,
    pub gloss_mean: f64,
    pub gloss_std: f64,
    /// gloss_std / gloss_mean over the windows.
    pub gloss_dispersion: f64,
    /// The windows' mean Monte-Carlo standard error over gloss_mean.
    pub monte_carlo_dispersion: f64,
    /// gloss_mean relative to the full maps' at the same step, minus 1.
    pub mean_deviation: f64,
    /// Mean Sq and Lc of the windows (levelled), metres; null where no window could be analysed.
    pub sq_mean_m: Option<f64>,
    pub lc_mean_m: Option<f64>,
}

/// The answer of a representative-surface study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RepresentativeReport {
    pub maps: usize,
    pub theta_deg: f64,
    pub rays_per_window: usize,
    pub tolerance: f64,
    /// The full maps' mean correlation length, metres (sets the smallest window).
    pub lc_m: f64,
    pub windows: Vec<WindowRow>,
    /// The smallest representative window side along x, metres; null when none qualifies.
    pub representative_window_m: Option<f64>,
    /// The coarsest representative step, metres; null when even the native step's gloss is
    /// undefined.
    pub representative_step_m: Option<f64>,
    /// A sentence each on what the two answers mean for these maps.
    pub summary: Vec<String>,
}

impl RepresentativeReport {
    /// "representative window: 102 µm; representative step: 320 nm" ("none" where null).
    pub fn answer(&self) -> String {
        let length = |value: Option<f64>| {
            value
                .map(crate::surface::format_length)
                .unwrap_or_else(|| "none".into())
        };
        format!(
            "representative window: {}; representative step: {}",
            length(self.representative_window_m),
            length(self.representative_step_m)
        )
    }
}

/// The window sides (points along x, along y) from the full map down by halves while the smaller
/// side keeps at least `min_points` points.
pub fn window_sizes(nx: usize, ny: usize, min_points: usize) -> Vec<(usize, usize)> {
    let mut sizes = vec![(nx, ny)];
    let (mut w, mut h) = (nx, ny);
    while w.min(h) / 2 >= min_points.max(2) {
        w /= 2;
        h /= 2;
        sizes.push((w, h));
    }
    sizes
}

/// Runs the study on `maps` (each levelled by its mean plane before tiling); `on_step(done,
/// total)` after each window size and step; when it returns false the study stops with
/// [`StudyError::Cancelled`].
pub fn representative_study(
    maps: &[HeightMap],
    options: &RepresentativeOptions,
    on_step: &(dyn Fn(usize, usize) -> bool + Sync),
) -> Result<RepresentativeReport, StudyError> {
    let first = maps.first().ok_or(StudyError::NoMaps)?;
    if !(options.tolerance.is_finite() && options.tolerance > 0.0 && options.tolerance < 1.0) {
        return Err(StudyError::InvalidParameter(format!(
            "tolerance {} must be between 0 and 1",
            options.tolerance
        )));
    }
    if options.decimations.iter().any(|&d| d == 0 || d > 64) {
        return Err(StudyError::InvalidParameter(
            "decimation factors must be between 1 and 64".into(),
        ));
    }
    options
        .config
        .validate()
        .map_err(|e| StudyError::InvalidParameter(e.to_string()))?;
    let (nx, ny) = (first.nx(), first.ny());
    if maps.iter().any(|m| m.nx() != nx || m.ny() != ny) {
        return Err(StudyError::InvalidParameter(
            "every map of a representative study must have the same grid".into(),
        ));
    }
    let levelled: Vec<HeightMap> = maps
        .iter()
        .map(|m| m.apply_levelling(Levelling::Plane))
        .collect::<Result<_, _>>()?;
    if options.max_windows < 2 {
        return Err(StudyError::InvalidParameter(
            "at least two windows per size are needed for a dispersion".into(),
        ));
    }
    let lc_values: Vec<f64> = levelled
        .iter()
        .filter_map(|m| height_and_correlation(m).map(|s| s.1))
        .filter(|l| l.is_finite() && *l > 0.0)
        .collect();
    let lc_m = if lc_values.is_empty() {
        f64::NAN
    } else {
        lc_values.iter().sum::<f64>() / lc_values.len() as f64
    };
    let lc_points = if lc_m.is_finite() {
        (options.min_correlation_lengths * lc_m / first.dx().max(first.dy())).ceil() as usize
    } else {
        0
    };
    let sizes = window_sizes(nx, ny, MIN_WINDOW_POINTS.max(lc_points));
    let mut decimations = options.decimations.clone();
    decimations.push(1);
    decimations.sort_unstable();
    decimations.dedup();
    let total = sizes.len() * decimations.len();
    let done = AtomicUsize::new(0);
    let mut rows = Vec::with_capacity(total);
    let (dx, dy) = (first.dx(), first.dy());
    for &(w, h) in &sizes {
        let tiles: Vec<HeightMap> = levelled
            .iter()
            .map(|m| m.tiles(w, h))
            .collect::<Result<Vec<_>, _>>()?
            .into_iter()
            .flatten()
            .collect();
        let windows = evenly_chosen(tiles, options.max_windows);
        let (field_x, field_y) = (w as f64 * dx, h as f64 * dy);
        let lamp_radius_m = Lamp::radius_fitting(field_x, field_y, options.config.lamp.theta);
        let mut config = options.config.clone();
        config.lamp.radius = lamp_radius_m;
        for &decimation in &decimations {
            if w.min(h) / decimation < MIN_DECIMATED_POINTS {
                done.fetch_add(1, Ordering::Relaxed);
                continue;
            }
            // Per window: gloss, its standard error, and (Sq, Lc) where they can be computed.
            type Traced = (f64, f64, Option<(f64, f64)>);
            let traced: Vec<Traced> = windows
                .par_iter()
                .map(|window| -> Result<_, StudyError> {
                    let sampled = window
                        .decimate(decimation)?
                        .apply_levelling(Levelling::Plane)?;
                    let answer = answer_gloss(
                        &sampled,
                        None,
                        &config,
                        &options.model,
                        &AtomicBool::new(false),
                        &mut |_| {},
                    )?;
                    let statistics = height_and_correlation(&sampled);
                    Ok((answer.gloss, answer.gloss_standard_error, statistics))
                })
                .collect::<Result<_, _>>()?;
            let (gloss_mean, gloss_std) = mean_std(traced.iter().map(|t| t.0));
            let (error_mean, _) = mean_std(traced.iter().map(|t| t.1));
            let finite_mean = |values: Vec<f64>| {
                let values: Vec<f64> = values.into_iter().filter(|v| v.is_finite()).collect();
                (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
            };
            rows.push(WindowRow {
                window_size_m: field_x,
                window_size_y_m: field_y,
                window_points: w,
                decimation,
                spacing_m: dx * decimation as f64,
                lamp_radius_m,
                count: traced.len(),
                gloss_mean,
                gloss_std,
                gloss_dispersion: ratio(gloss_std, gloss_mean),
                monte_carlo_dispersion: ratio(error_mean, gloss_mean),
                mean_deviation: f64::NAN,
                sq_mean_m: finite_mean(traced.iter().filter_map(|t| t.2.map(|s| s.0)).collect()),
                lc_mean_m: finite_mean(traced.iter().filter_map(|t| t.2.map(|s| s.1)).collect()),
            });
            if !on_step(done.fetch_add(1, Ordering::Relaxed) + 1, total) {
                return Err(StudyError::Cancelled);
            }
        }
    }
    // Each row against the full maps at its own step.
    let full: Vec<(usize, f64)> = rows
        .iter()
        .filter(|r| r.window_points == nx)
        .map(|r| (r.decimation, r.gloss_mean))
        .collect();
    for row in &mut rows {
        if let Some(&(_, reference)) = full.iter().find(|(d, _)| *d == row.decimation) {
            row.mean_deviation = ratio(row.gloss_mean, reference) - 1.0;
        }
    }
    let representative_window_m = representative_window(&rows, options.tolerance);
    let representative_step_m = representative_step(&rows, nx, options.tolerance);
    let summary = summary(
        representative_window_m,
        representative_step_m,
        &rows,
        options.tolerance,
        dx,
    );
    Ok(RepresentativeReport {
        maps: maps.len(),
        theta_deg: options.config.lamp.theta.to_degrees(),
        rays_per_window: options.config.rays,
        tolerance: options.tolerance,
        lc_m,
        windows: rows,
        representative_window_m,
        representative_step_m,
        summary,
    })
}

/// Sq and the mean of the profile correlation lengths along x and y (1/e, Eq. (6)) of a levelled
/// map; None when either cannot be computed (a window too small for its ACF to reach 1/e).
fn height_and_correlation(map: &HeightMap) -> Option<(f64, f64)> {
    let sq = amplitude(map).ok()?.sq_m;
    let lc = 0.5 * (correlation_length_x(map).ok()? + correlation_length_y(map).ok()?);
    Some((sq, lc))
}

/// At most `count` of `items`, evenly spaced through the list (all of them when there are fewer).
fn evenly_chosen<T>(items: Vec<T>, count: usize) -> Vec<T> {
    let n = items.len();
    if n <= count {
        return items;
    }
    items
        .into_iter()
        .enumerate()
        .filter(|(k, _)| (k * count) % n < count)
        .map(|(_, item)| item)
        .collect()
}

/// The smallest window side (native step) such that every side at least as large keeps its mean
/// within `tolerance` of the full maps' and its dispersion at most `tolerance`. The full maps
/// themselves always keep the mean; their dispersion is over maps.
pub fn representative_window(rows: &[WindowRow], tolerance: f64) -> Option<f64> {
    let mut native: Vec<&WindowRow> = rows.iter().filter(|r| r.decimation == 1).collect();
    // Largest first: walk down while every size qualifies.
    native.sort_by(|a, b| b.window_size_m.total_cmp(&a.window_size_m));
    let mut smallest = None;
    for row in native {
        let dispersion_ok = row.count < 2 || row.gloss_dispersion <= tolerance;
        if row.mean_deviation.abs() <= tolerance && dispersion_ok {
            smallest = Some(row.window_size_m);
        } else {
            break;
        }
    }
    smallest
}

/// The coarsest step whose full-map gloss, and every finer step's, is within `tolerance` of the
/// native step's.
pub fn representative_step(rows: &[WindowRow], nx: usize, tolerance: f64) -> Option<f64> {
    let mut full: Vec<&WindowRow> = rows.iter().filter(|r| r.window_points == nx).collect();
    full.sort_by_key(|r| r.decimation);
    let native = full.first().filter(|r| r.decimation == 1)?;
    if !(native.gloss_mean.is_finite() && native.gloss_mean > 0.0) {
        return None;
    }
    let mut coarsest = native.spacing_m;
    for row in &full[1..] {
        if (row.gloss_mean / native.gloss_mean - 1.0).abs() <= tolerance {
            coarsest = row.spacing_m;
        } else {
            break;
        }
    }
    Some(coarsest)
}

fn summary(
    window: Option<f64>,
    step: Option<f64>,
    rows: &[WindowRow],
    tolerance: f64,
    native_step: f64,
) -> Vec<String> {
    use crate::surface::format_length;
    let percent = tolerance * 100.0;
    let mut lines = Vec::new();
    let full = rows.iter().map(|r| r.window_size_m).fold(0.0, f64::max);
    match window {
        Some(w) if w >= full => lines.push(format!(
            "only the full map ({}) keeps the gloss within {percent:.0} % with a dispersion of at \
             most {percent:.0} %: no smaller window is representative; measure fields at least \
             this large",
            format_length(w)
        )),
        Some(w) => lines.push(format!(
            "a window of {} across (native step) gives the full maps' gloss within {percent:.0} % \
             with a dispersion over positions of at most {percent:.0} %",
            format_length(w)
        )),
        None => lines.push(format!(
            "no window smaller than the full map keeps the gloss within {percent:.0} % with a \
             dispersion of at most {percent:.0} %: measure larger fields"
        )),
    }
    match step {
        Some(s) if s > native_step * 1.0001 => lines.push(format!(
            "a step of {} (instead of {}) changes the gloss by at most {percent:.0} %",
            format_length(s),
            format_length(native_step)
        )),
        Some(_) => lines.push(format!(
            "every coarser step changes the gloss by more than {percent:.0} %: keep the native step"
        )),
        None => lines.push("the native step's gloss is undefined (no light came back)".into()),
    }
    if rows
        .iter()
        .any(|r| r.count >= 2 && r.monte_carlo_dispersion > 0.5 * r.gloss_dispersion)
    {
        lines.push(
            "at some window sizes the ray count explains more than half of the dispersion: \
             trace more rays before reading those rows as the surface's"
                .into(),
        );
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_are_chosen_evenly() {
        assert_eq!(
            evenly_chosen((0..10).collect(), 20),
            (0..10).collect::<Vec<_>>()
        );
        let chosen = evenly_chosen((0..100).collect::<Vec<usize>>(), 10);
        assert_eq!(chosen, [0, 10, 20, 30, 40, 50, 60, 70, 80, 90]);
        assert_eq!(
            evenly_chosen((0..1024).collect::<Vec<usize>>(), 64).len(),
            64
        );
    }

    #[test]
    fn window_sizes_halve_down_to_the_floor() {
        assert_eq!(
            window_sizes(256, 128, 32),
            [(256, 128), (128, 64), (64, 32)]
        );
        assert_eq!(window_sizes(40, 40, 32), [(40, 40)]);
    }

    fn row(size: f64, decimation: usize, mean_deviation: f64, dispersion: f64) -> WindowRow {
        WindowRow {
            window_size_m: size,
            window_size_y_m: size,
            window_points: size as usize,
            decimation,
            spacing_m: decimation as f64,
            lamp_radius_m: 1.0,
            count: 4,
            gloss_mean: 0.1 * (1.0 + mean_deviation),
            gloss_std: 0.0,
            gloss_dispersion: dispersion,
            monte_carlo_dispersion: 0.0,
            mean_deviation,
            sq_mean_m: None,
            lc_mean_m: None,
        }
    }

    /// The walk stops at the first size that fails, even if a smaller one passes again.
    #[test]
    fn the_representative_window_is_the_end_of_the_run_of_passing_sizes() {
        let rows = [
            row(256.0, 1, 0.0, 0.0),
            row(128.0, 1, 0.01, 0.02),
            row(64.0, 1, 0.02, 0.08),
            row(32.0, 1, 0.01, 0.03),
            row(256.0, 2, 0.0, 0.0),
        ];
        assert_eq!(representative_window(&rows, 0.05), Some(128.0));
        assert_eq!(representative_window(&rows, 0.1), Some(32.0));
        let shifted = [row(256.0, 1, 0.0, 0.0), row(128.0, 1, 0.2, 0.0)];
        assert_eq!(representative_window(&shifted, 0.05), Some(256.0));
    }

    #[test]
    fn the_representative_step_is_the_coarsest_before_the_first_failure() {
        let rows = [
            row(256.0, 1, 0.0, 0.0),
            row(256.0, 2, 0.03, 0.0),
            row(256.0, 4, 0.09, 0.0),
            row(256.0, 8, 0.01, 0.0),
        ];
        // gloss_mean carries the deviation from the native step's 0.1.
        assert_eq!(representative_step(&rows, 256, 0.05), Some(2.0));
        assert_eq!(representative_step(&rows, 256, 0.1), Some(8.0));
        assert_eq!(representative_step(&rows, 256, 0.01), Some(1.0));
    }
}
