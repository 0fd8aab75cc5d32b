//! The multiscale study of Section 4A (Fig. 2): how Sq and Lc depend on the field and the step of the
//! measurement. "Reducing the field of measurement (while keeping the same number of points taken
//! into account) acts as a filter. Only the smallest roughness wavelengths are maintained with the
//! bigger objectives."
//!
//! Two tables:
//! * [`magnification_table`]: maps grouped by objective (or by spacing), with the count, mean and
//!   standard deviation of Sq (Eq. (4)) and Lc (1/e of the AACF, Eq. (6)) per group, as the paper
//!   averages 20 maps per grade and objective;
//! * [`window_study`]: one map tiled into windows of decreasing size (full, 1/2, 1/4, … per side),
//!   optionally decimated to coarser steps, with the same statistics per window size — what a smaller
//!   field (and a coarser step) of the same surface would measure.
//!
//! Every map or window is levelled on its own (least-squares mean plane, "parameters are calculated
//! according to the mean plan") before [`crate::roughness::roughness_report`]. Lc is the mean of the
//! profile-wise correlation lengths along x and y; both are reported too. Standard deviations are
//! sample standard deviations (n - 1), 0 for a single map.

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;

pub use super::magnification::{Magnification, MAGNIFICATIONS, PAPER_NX, PAPER_NY};
use crate::roughness::{roughness_report, RoughnessError};
use crate::surface::synthesis::{paper, PaperGrade};
use crate::surface::{format_length, HeightMap, SurfaceError};

/// Why a study could not be made.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum StudyError {
    /// Levelling, tiling, decimating or generating a map failed.
    #[error(transparent)]
    Surface(#[from] SurfaceError),
    /// A roughness parameter could not be computed.
    #[error(transparent)]
    Roughness(#[from] RoughnessError),
    /// A trace was refused or failed.
    #[error(transparent)]
    Trace(#[from] crate::trace::TraceError),
    /// A map could not be prepared for tracing.
    #[error(transparent)]
    Heightfield(#[from] crate::trace::HeightfieldError),
    /// A map could not be read (the message names it and says why).
    #[error("{0}")]
    Input(String),
    /// No map was given.
    #[error("the study needs at least one map")]
    NoMaps,
    /// A study option is out of its range.
    #[error("invalid study parameter: {0}")]
    InvalidParameter(String),
    /// A study's manifest, folder or table of measured values is wrong (the message names the
    /// entry).
    #[error("{path}: {message}")]
    Manifest { path: String, message: String },
    /// The study was cancelled before it ended.
    #[error("the study was cancelled")]
    Cancelled,
    /// Every window of every size failed the roughness analysis.
    #[error("no window of the map could be analysed (first failure: {0})")]
    NoUsableWindow(String),
}

/// Sq and Lc of one levelled map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MapStatistics {
    /// Root-mean-square height of the levelled map, metres.
    pub sq_m: f64,
    /// Mean of `lc_x_m` and `lc_y_m`, metres.
    pub lc_m: f64,
    /// 1/e correlation length along x, metres.
    pub lc_x_m: f64,
    /// 1/e correlation length along y, metres.
    pub lc_y_m: f64,
    /// Whether `lc_x_m` or `lc_y_m` is only a lower bound (the ACF never reached 1/e in the map).
    pub lc_bounded: bool,
}

/// Levels `map` (mean plane) and measures its Sq and Lc.
pub fn map_statistics(map: &HeightMap) -> Result<MapStatistics, StudyError> {
    let levelled = map.levelled()?;
    let report = roughness_report(&levelled)?;
    let p = report.parameters;
    Ok(MapStatistics {
        sq_m: p.sq_m,
        lc_m: 0.5 * (p.lc_x_m + p.lc_y_m),
        lc_x_m: p.lc_x_m,
        lc_y_m: p.lc_y_m,
        lc_bounded: report.bounded.lc_x || report.bounded.lc_y,
    })
}

/// One row of [`magnification_table`]: the statistics of a group of maps with the same objective.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MagnificationRow {
    /// "x20" when the objective is known, otherwise the spacing ("400 nm").
    pub label: String,
    /// Objective magnification from the maps' metadata, when known.
    pub magnification: Option<f64>,
    /// Mean spacing along x of the group, metres.
    pub spacing_m: f64,
    /// Mean field of the maps, `nx dx` by `ny dy`, metres.
    pub field_x_m: f64,
    pub field_y_m: f64,
    /// Number of maps.
    pub count: usize,
    pub sq_mean_m: f64,
    pub sq_std_m: f64,
    pub lc_mean_m: f64,
    pub lc_std_m: f64,
    pub lc_x_mean_m: f64,
    pub lc_y_mean_m: f64,
    /// Number of maps whose Lc is only a lower bound.
    pub lc_bounded: usize,
}

/// Mean and sample standard deviation (0 for fewer than two values).
pub(crate) fn mean_std(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = values.clone().count();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = values.clone().sum::<f64>() / n as f64;
    if n < 2 {
        return (mean, 0.0);
    }
    let variance = values.map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64;
    (mean, variance.sqrt())
}

/// What a group of maps shares, for its row.
struct GroupGeometry {
    label: String,
    magnification: Option<f64>,
    spacing_m: f64,
    field_x_m: f64,
    field_y_m: f64,
}

fn row_from(geometry: GroupGeometry, stats: &[MapStatistics]) -> MagnificationRow {
    let (sq_mean_m, sq_std_m) = mean_std(stats.iter().map(|s| s.sq_m));
    let (lc_mean_m, lc_std_m) = mean_std(stats.iter().map(|s| s.lc_m));
    let (lc_x_mean_m, _) = mean_std(stats.iter().map(|s| s.lc_x_m));
    let (lc_y_mean_m, _) = mean_std(stats.iter().map(|s| s.lc_y_m));
    MagnificationRow {
        label: geometry.label,
        magnification: geometry.magnification,
        spacing_m: geometry.spacing_m,
        field_x_m: geometry.field_x_m,
        field_y_m: geometry.field_y_m,
        count: stats.len(),
        sq_mean_m,
        sq_std_m,
        lc_mean_m,
        lc_std_m,
        lc_x_mean_m,
        lc_y_mean_m,
        lc_bounded: stats.iter().filter(|s| s.lc_bounded).count(),
    }
}

fn magnification_label(factor: f64) -> String {
    if factor.fract() == 0.0 && factor.abs() < 1e9 {
        format!("x{}", factor as i64)
    } else {
        format!("x{factor}")
    }
}

/// The statistics of `maps` taken as one group labelled `label` (e.g. the 20 maps of one grade at
/// one objective).
pub fn summarize_maps(label: &str, maps: &[HeightMap]) -> Result<MagnificationRow, StudyError> {
    if maps.is_empty() {
        return Err(StudyError::NoMaps);
    }
    let stats = maps
        .par_iter()
        .map(map_statistics)
        .collect::<Result<Vec<_>, _>>()?;
    let first = maps[0].metadata.magnification;
    let magnification = first.filter(|f| maps.iter().all(|m| m.metadata.magnification == Some(*f)));
    let n = maps.len() as f64;
    Ok(row_from(
        GroupGeometry {
            label: label.to_string(),
            magnification,
            spacing_m: maps.iter().map(|m| m.dx()).sum::<f64>() / n,
            field_x_m: maps.iter().map(|m| m.nx() as f64 * m.dx()).sum::<f64>() / n,
            field_y_m: maps.iter().map(|m| m.ny() as f64 * m.dy()).sum::<f64>() / n,
        },
        &stats,
    ))
}

/// Maps that belong to one objective (or one spacing).
pub(crate) struct MapGroup {
    /// "x50" where the objective is known, else the spacing ("160 nm").
    pub label: String,
    pub magnification: Option<f64>,
    /// Positions of the group's maps in the list given.
    pub indices: Vec<usize>,
}

/// What grouping needs to know of a map: its objective (when the file gives it) and its grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapInfo {
    pub magnification: Option<f64>,
    pub nx: usize,
    pub ny: usize,
    pub dx: f64,
    pub dy: f64,
}

impl MapInfo {
    pub fn of(map: &HeightMap) -> Self {
        MapInfo {
            magnification: map.metadata.magnification,
            nx: map.nx(),
            ny: map.ny(),
            dx: map.dx(),
            dy: map.dy(),
        }
    }

    /// Field along x and y, metres.
    pub fn field_m(&self) -> (f64, f64) {
        (self.nx as f64 * self.dx, self.ny as f64 * self.dy)
    }
}

/// Groups maps by objective (`metadata.magnification`) or, where it is unknown, by spacing
/// (equal to 1 part in 10⁶); groups run from the largest mean spacing to the smallest, as the
/// paper's x5 … x100.
pub(crate) fn group_maps(maps: &[MapInfo]) -> Vec<MapGroup> {
    // Key: (has no magnification, magnification or spacing rounded to 1 ppm in log scale).
    let mut groups: BTreeMap<(bool, i64), Vec<usize>> = BTreeMap::new();
    for (index, map) in maps.iter().enumerate() {
        let key = match map.magnification {
            Some(factor) if factor.is_finite() && factor > 0.0 => (false, log_key(factor)),
            _ => (true, -log_key(map.dx)),
        };
        groups.entry(key).or_default().push(index);
    }
    let mut listed: Vec<(f64, MapGroup)> = groups
        .into_iter()
        .map(|((unknown, _), indices)| {
            let first = &maps[indices[0]];
            let magnification = if unknown { None } else { first.magnification };
            let label = match magnification {
                Some(factor) => magnification_label(factor),
                None => format_length(first.dx),
            };
            let spacing = indices.iter().map(|&k| maps[k].dx).sum::<f64>() / indices.len() as f64;
            (
                spacing,
                MapGroup {
                    label,
                    magnification,
                    indices,
                },
            )
        })
        .collect();
    // Largest spacing first (a stable sort keeps the key order among equal spacings).
    listed.sort_by(|a, b| b.0.total_cmp(&a.0));
    listed.into_iter().map(|(_, group)| group).collect()
}

/// Groups `maps` by objective (`metadata.magnification`) or, where it is unknown, by spacing, and
/// summarises each group; rows run from the largest field (coarsest step) to the smallest, as the
/// paper's x5 … x100.
pub fn magnification_table(maps: &[HeightMap]) -> Result<Vec<MagnificationRow>, StudyError> {
    if maps.is_empty() {
        return Err(StudyError::NoMaps);
    }
    let infos: Vec<MapInfo> = maps.iter().map(MapInfo::of).collect();
    group_maps(&infos)
        .into_iter()
        .map(|group| {
            let members: Vec<HeightMap> = group.indices.iter().map(|&k| maps[k].clone()).collect();
            summarize_maps(&group.label, &members)
        })
        .collect()
}

fn log_key(value: f64) -> i64 {
    (value.ln() * 1e6).round() as i64
}

/// The Fig. 2 experiment on the synthetic model: `repeats` maps of `grade` at each of the paper's
/// objectives, `nx x ny` points covering the paper's field (the spacing is
/// [`Magnification::with_points_across`]`(nx)`; 1280 x 1024 is the paper's own grid), seeds
/// `first_seed, first_seed + 1, …`.
pub fn paper_magnification_study(
    grade: PaperGrade,
    nx: usize,
    ny: usize,
    repeats: usize,
    first_seed: u64,
) -> Result<Vec<MagnificationRow>, StudyError> {
    if repeats == 0 {
        return Err(StudyError::NoMaps);
    }
    let mut rows = Vec::with_capacity(MAGNIFICATIONS.len());
    for objective in MAGNIFICATIONS.iter() {
        let sampled = objective.with_points_across(nx);
        let mut stats = Vec::with_capacity(repeats);
        for k in 0..repeats {
            let map = paper(grade, &sampled, nx, ny, first_seed.wrapping_add(k as u64))?;
            stats.push(map_statistics(&map)?);
        }
        rows.push(row_from(
            GroupGeometry {
                label: objective.label.to_string(),
                magnification: Some(f64::from(objective.factor)),
                spacing_m: sampled.spacing_m,
                field_x_m: nx as f64 * sampled.spacing_m,
                field_y_m: ny as f64 * sampled.spacing_m,
            },
            &stats,
        ));
    }
    Ok(rows)
}

/// Options of [`window_study`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WindowStudyOptions {
    /// Smallest window side, in points (at least 4); the full map is always studied.
    pub min_points: usize,
    /// Decimation factors (1 = the map's own step); each gives its own series of windows.
    pub decimations: Vec<usize>,
}

impl Default for WindowStudyOptions {
    fn default() -> Self {
        Self {
            min_points: 32,
            decimations: vec![1],
        }
    }
}

/// One row of [`window_study`]: all windows of one size at one step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScaleRow {
    /// Decimation factor applied before tiling (1 = the map's step).
    pub decimation: usize,
    /// Window size in points along x (and y).
    pub window_points: usize,
    pub window_points_y: usize,
    /// Window field along x (and y), `points * spacing`, metres.
    pub window_size_m: f64,
    pub window_size_y_m: f64,
    /// Spacing along x after decimation, metres.
    pub spacing_m: f64,
    /// Number of windows analysed.
    pub count: usize,
    /// Windows left out because their roughness could not be computed (e.g. masked or flat).
    pub skipped: usize,
    pub sq_mean_m: f64,
    pub sq_std_m: f64,
    pub lc_mean_m: f64,
    pub lc_std_m: f64,
    /// Windows whose Lc is only a lower bound (the window is too small for the correlation length).
    pub lc_bounded: usize,
}

/// Tiles `map` into non-overlapping windows of `nx / 2^k x ny / 2^k` points (k = 0, 1, … while the
/// smaller side holds at least `options.min_points`), for each decimation factor, levels each window
/// on its own and tabulates Sq and Lc per window size. Rows are ordered by decimation, then from the
/// full map down to the smallest window.
pub fn window_study(
    map: &HeightMap,
    options: &WindowStudyOptions,
) -> Result<Vec<ScaleRow>, StudyError> {
    if options.min_points < 4 {
        return Err(StudyError::InvalidParameter(format!(
            "the smallest window must hold at least 4 points per side, got {}",
            options.min_points
        )));
    }
    if options.decimations.is_empty() || options.decimations.contains(&0) {
        return Err(StudyError::InvalidParameter(
            "decimation factors must be at least 1 (and at least one given)".into(),
        ));
    }
    let mut rows = Vec::new();
    let mut first_failure: Option<String> = None;
    for &factor in &options.decimations {
        let sampled = if factor == 1 {
            map.clone()
        } else {
            map.decimate(factor)?
        };
        let mut level = 0u32;
        loop {
            let width = sampled.nx() >> level;
            let height = sampled.ny() >> level;
            if level > 0 && width.min(height) < options.min_points {
                break;
            }
            if width < 2 || height < 2 {
                break;
            }
            let windows = sampled.tiles(width, height)?;
            let results: Vec<Result<MapStatistics, StudyError>> =
                windows.par_iter().map(map_statistics).collect();
            let mut stats = Vec::with_capacity(results.len());
            let mut skipped = 0;
            for result in results {
                match result {
                    Ok(s) => stats.push(s),
                    Err(error) => {
                        skipped += 1;
                        first_failure.get_or_insert_with(|| error.to_string());
                    }
                }
            }
            if !stats.is_empty() {
                let (sq_mean_m, sq_std_m) = mean_std(stats.iter().map(|s| s.sq_m));
                let (lc_mean_m, lc_std_m) = mean_std(stats.iter().map(|s| s.lc_m));
                rows.push(ScaleRow {
                    decimation: factor,
                    window_points: width,
                    window_points_y: height,
                    window_size_m: width as f64 * sampled.dx(),
                    window_size_y_m: height as f64 * sampled.dy(),
                    spacing_m: sampled.dx(),
                    count: stats.len(),
                    skipped,
                    sq_mean_m,
                    sq_std_m,
                    lc_mean_m,
                    lc_std_m,
                    lc_bounded: stats.iter().filter(|s| s.lc_bounded).count(),
                });
            }
            level += 1;
        }
    }
    if rows.is_empty() {
        return Err(StudyError::NoUsableWindow(
            first_failure.unwrap_or_else(|| "no window".to_string()),
        ));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_sample_deviation() {
        let (m, s) = mean_std([1.0, 2.0, 3.0, 4.0].into_iter());
        assert_eq!(m, 2.5);
        assert!((s - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(mean_std([7.0].into_iter()), (7.0, 0.0));
    }

    #[test]
    fn bad_options_are_rejected() {
        let map = HeightMap::from_fn(16, 16, 1e-6, 1e-6, |x, y| (x * 1e6).sin() * 1e-7 + y * 0.0)
            .unwrap();
        let small = WindowStudyOptions {
            min_points: 2,
            ..Default::default()
        };
        assert!(matches!(
            window_study(&map, &small),
            Err(StudyError::InvalidParameter(_))
        ));
        let zero = WindowStudyOptions {
            min_points: 8,
            decimations: vec![0],
        };
        assert!(window_study(&map, &zero).is_err());
        assert_eq!(magnification_table(&[]), Err(StudyError::NoMaps));
    }
}
