//! A grade study as one unit (paper Section 4C, Tables 2 and 3): several grades, each measured at
//! several objectives with several maps, traced with one geometry, each grade's maximum indicatrix
//! normalised to the reference grade's at the same objective (Table 2), its gloss dispersion over
//! maps (Table 3), and, where the goniometer's values are known, how well the simulation predicts
//! and ranks them ([`super::agreement`]).
//!
//! A study is described by a [`StudyPlan`] (from a manifest or a folder, [`super::manifest`], or the
//! synthetic demonstration, [`super::demo`]); [`run_study`] traces it. Each cell (one grade at one
//! objective) is traced as [`super::gloss::trace_group`] traces a group of `gonio gloss`, with the
//! lamp chosen from the cell's first readable map; the maps of a cell are read in parallel, then
//! traced in parallel, a batch at a time, so that a study of many large maps does not hold them
//! all in memory. A grade's measured curve is compared with each objective's mean traced
//! indicatrix ([`super::curve_agreement`], the paper's Fig. 3).

use super::agreement::{mean_confidence_interval, r_squared_identity, ranking_matches, spearman};
use super::curve_agreement::{curve_agreement, CurveAgreement};
use super::gloss::{group_lamp, ratio, summarise_group, trace_map, GlossRow, GlossStudyOptions};
use super::magnification::Magnification;
use super::multiscale::{MapInfo, StudyError};
use crate::formats::ReadOptions;
use crate::surface::synthesis::{paper, PaperGrade};
use crate::surface::{HeightMap, Levelling};
use crate::trace::TraceConfig;
use rayon::prelude::*;
use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// Where one map of a study comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum MapSource {
    /// A height map file, read with the study's [`ReadOptions`].
    File(PathBuf),
    /// A map of the synthetic paper model ([`paper`]).
    Synthetic {
        grade: PaperGrade,
        objective: Magnification,
        nx: usize,
        ny: usize,
        seed: u64,
    },
}

impl MapSource {
    /// The file's path, or a description of the synthetic map.
    pub fn name(&self) -> String {
        match self {
            MapSource::File(path) => path.display().to_string(),
            MapSource::Synthetic {
                grade,
                objective,
                nx,
                ny,
                seed,
            } => format!(
                "synthetic {} {} {nx}x{ny} seed {seed}",
                grade.name(),
                objective.label
            ),
        }
    }

    /// About how many bytes the source holds: the file's size (0 when it cannot be read: the
    /// load reports that), or the synthetic map's heights.
    fn bytes_hint(&self) -> u64 {
        match self {
            MapSource::File(path) => std::fs::metadata(path).map_or(0, |m| m.len()),
            MapSource::Synthetic { nx, ny, .. } => (nx * ny * 8) as u64,
        }
    }

    /// The map, levelled by its least-squares mean plane (as the paper's parameters are).
    pub fn load(&self, read: &ReadOptions) -> Result<HeightMap, StudyError> {
        match self {
            MapSource::File(path) => self.levelled(crate::formats::load(path, read)),
            MapSource::Synthetic {
                grade,
                objective,
                nx,
                ny,
                seed,
            } => self.levelled(paper(*grade, objective, *nx, *ny, *seed)),
        }
    }

    /// The maps of `sources`, one result per source: what [`MapSource::load`] gives for each, with
    /// the files read together ([`crate::formats::load_together`]).
    pub fn load_together(
        sources: &[MapSource],
        read: &ReadOptions,
    ) -> Vec<Result<HeightMap, StudyError>> {
        let paths: Vec<&std::path::Path> = sources
            .iter()
            .filter_map(|source| match source {
                MapSource::File(path) => Some(path.as_path()),
                MapSource::Synthetic { .. } => None,
            })
            .collect();
        let mut files = crate::formats::load_together(&paths, read).into_iter();
        sources
            .iter()
            .map(|source| match source {
                MapSource::File(_) => source.levelled(files.next().expect("one result per file")),
                MapSource::Synthetic { .. } => source.load(read),
            })
            .collect()
    }

    /// The map read from this source, levelled; an error names the source.
    fn levelled<E: std::fmt::Display>(
        &self,
        map: Result<HeightMap, E>,
    ) -> Result<HeightMap, StudyError> {
        let failed = |e: &dyn std::fmt::Display| StudyError::Input(format!("{}: {e}", self.name()));
        map.map_err(|e| failed(&e))?
            .into_levelled(Levelling::Plane)
            .map_err(|e| failed(&e))
    }
}

/// Most maps one thread reads together (their checksums in one set of SIMD lanes).
const MAPS_READ_TOGETHER: usize = 8;

/// The maps `range` as groups that threads read together: as few groups as give every thread the
/// same number, each of at most [`MAPS_READ_TOGETHER`] maps, their sizes differing by one at most.
fn read_groups(range: std::ops::Range<usize>, threads: usize) -> Vec<std::ops::Range<usize>> {
    let count = range.len();
    let threads = threads.max(1);
    let groups = (threads * count.div_ceil(threads * MAPS_READ_TOGETHER)).clamp(1, count.max(1));
    (0..groups)
        .map(|g| range.start + g * count / groups..range.start + (g + 1) * count / groups)
        .filter(|group| !group.is_empty())
        .collect()
}

/// Most bytes of map files (or synthetic heights) a cell reads before it traces them: a cell's
/// maps are read in batches within it, so a study of many large maps does not hold them all in
/// memory at once. The paper's cells (20 maps of 1280 x 1024) fit in one batch.
const BATCH_BYTES: u64 = 512 << 20;

/// The cell's maps as consecutive batches of at most `budget` bytes and at least `threads` maps
/// (fewer only at the end), so that every batch keeps every thread busy.
fn batches(maps: &[MapSource], threads: usize, budget: u64) -> Vec<std::ops::Range<usize>> {
    let mut batches = Vec::new();
    let (mut start, mut bytes) = (0, 0u64);
    for (k, source) in maps.iter().enumerate() {
        let size = source.bytes_hint();
        if k - start >= threads.max(1) && bytes.saturating_add(size) > budget {
            batches.push(start..k);
            (start, bytes) = (k, 0);
        }
        bytes = bytes.saturating_add(size);
    }
    if start < maps.len() {
        batches.push(start..maps.len());
    }
    batches
}

/// One grade at one objective: the maps to trace.
#[derive(Debug, Clone, PartialEq)]
pub struct CellPlan {
    /// The objective's label ("x50"), or any label the study gives a set of maps.
    pub label: String,
    /// The objective's magnification when the label names one of the paper's ("x50" → 50).
    pub magnification: Option<f64>,
    pub maps: Vec<MapSource>,
}

/// One grade of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct GradePlan {
    pub name: String,
    pub cells: Vec<CellPlan>,
    /// The goniometer's maximum indicatrix normalised to the reference grade's (Table 2's first
    /// column), when measured.
    pub measured: Option<f64>,
    /// The goniometer's indicatrix of this grade, [t_deg, value], when measured as a curve: each
    /// objective's mean traced curve is compared with it (the paper's Fig. 3).
    pub measured_curve: Option<Vec<[f64; 2]>>,
}

/// Everything a study traces.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyPlan {
    pub grades: Vec<GradePlan>,
    /// The grade every maximum is normalised to (the paper's is JET+).
    pub reference_grade: String,
    pub options: GlossStudyOptions,
    /// Where the measured values come from (a file, or the published paper), for the report.
    pub measured_source: Option<String>,
    /// The grades are the synthetic model's, not measured papers.
    pub synthetic: bool,
    /// A map that cannot be read is skipped with a warning instead of ending the study.
    pub skip_unreadable: bool,
}

impl StudyPlan {
    /// The objectives of the study in order: the paper's by magnification (x5 … x100), then other
    /// labels in the order they first appear.
    pub fn labels(&self) -> Vec<(String, Option<f64>)> {
        let mut labels: Vec<(String, Option<f64>)> = Vec::new();
        for cell in self.grades.iter().flat_map(|g| &g.cells) {
            if !labels.iter().any(|(l, _)| *l == cell.label) {
                labels.push((cell.label.clone(), cell.magnification));
            }
        }
        // Known objectives first, by magnification; a stable sort keeps the others in order.
        labels.sort_by(|a, b| match (a.1, b.1) {
            (Some(x), Some(y)) => x.total_cmp(&y),
            (Some(_), None) => std::cmp::Ordering::Less,
            (None, Some(_)) => std::cmp::Ordering::Greater,
            (None, None) => std::cmp::Ordering::Equal,
        });
        labels
    }

    /// Checks the plan before anything is traced: grades named once, the reference among them, no
    /// empty cell, every objective of every grade also measured on the reference grade (Table 2
    /// normalises at the same objective), measured values positive and finite.
    pub fn validate(&self) -> Result<(), StudyError> {
        let invalid = |message: String| Err(StudyError::InvalidParameter(message));
        if self.grades.is_empty() {
            return Err(StudyError::NoMaps);
        }
        self.options.validate()?;
        for (k, grade) in self.grades.iter().enumerate() {
            if self.grades[..k].iter().any(|g| g.name == grade.name) {
                return invalid(format!("grade {:?} is listed twice", grade.name));
            }
            if grade.cells.is_empty() {
                return invalid(format!("grade {:?} has no maps", grade.name));
            }
            for (j, cell) in grade.cells.iter().enumerate() {
                if cell.maps.is_empty() {
                    return invalid(format!("grade {:?} at {}: no maps", grade.name, cell.label));
                }
                if grade.cells[..j].iter().any(|c| c.label == cell.label) {
                    return invalid(format!(
                        "grade {:?}: objective {} is listed twice",
                        grade.name, cell.label
                    ));
                }
            }
            if let Some(value) = grade.measured {
                if !(value.is_finite() && value > 0.0) {
                    return invalid(format!(
                        "grade {:?}: the measured maximum {value} must be positive",
                        grade.name
                    ));
                }
            }
        }
        let Some(reference) = self.reference() else {
            return invalid(format!(
                "the reference grade {:?} is not among the grades ({})",
                self.reference_grade,
                self.grades
                    .iter()
                    .map(|g| g.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        };
        for grade in &self.grades {
            for cell in &grade.cells {
                if !reference.cells.iter().any(|c| c.label == cell.label) {
                    return invalid(format!(
                        "grade {:?} has maps at {} but the reference grade {:?} has none there: \
                         its maxima cannot be normalised (Table 2 divides by the reference's at \
                         the same objective)",
                        grade.name, cell.label, reference.name
                    ));
                }
            }
        }
        Ok(())
    }

    fn reference(&self) -> Option<&GradePlan> {
        self.grades.iter().find(|g| g.name == self.reference_grade)
    }

    /// Maps in the whole study.
    pub fn map_count(&self) -> usize {
        self.grades
            .iter()
            .flat_map(|g| &g.cells)
            .map(|c| c.maps.len())
            .sum()
    }
}

/// One grade at one objective, traced.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GradeCell {
    pub count: usize,
    /// The maps traced, in order (file paths or synthetic descriptions).
    pub files: Vec<String>,
    pub spacing_m: f64,
    pub lamp_radius_m: f64,
    pub lamp_radius_rule: String,
    /// Angular gloss I(θ) over the maps: mean, sample standard deviation and the 95 % confidence
    /// interval of the mean (Student's t; null for one map).
    pub gloss_mean: f64,
    pub gloss_std: f64,
    pub gloss_mean_ci95: Option<[f64; 2]>,
    /// The maximum of the indicatrix over the maps: mean, standard deviation, interval.
    pub max_indicatrix_mean: f64,
    pub max_indicatrix_std: f64,
    pub max_indicatrix_mean_ci95: Option<[f64; 2]>,
    /// max_indicatrix_mean over the reference grade's at the same objective (Table 2).
    pub max_indicatrix_normalised: f64,
    /// The goniometer's normalised maximum of this grade, when measured (Table 2's first column).
    pub measured_max_indicatrix_normalised: Option<f64>,
    /// gloss_std / gloss_mean (Table 3).
    pub dispersion: f64,
    /// The maps' mean Monte-Carlo standard error of the gloss over gloss_mean: the dispersion the
    /// ray count alone would give.
    pub monte_carlo_dispersion: f64,
    /// (monte_carlo_dispersion / dispersion)², at most 1: the share of the variance over maps that
    /// the ray count explains; the rest comes from the surfaces.
    pub monte_carlo_share: f64,
    /// Mean share of the lamp's energy lost through the side of the maps.
    pub lost_side_mean: f64,
    /// The mean of the maps' indicatrices, [t_deg, value] at each viewing angle.
    pub indicatrix_mean: Vec<[f64; 2]>,
    /// The mean indicatrix against the grade's measured curve, both normalised to their peak
    /// (null without a measured curve, or when the two cannot be compared).
    pub measured_curve_agreement: Option<CurveAgreement>,
    /// Why the measured curve could not be compared (absent when it was, or without one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub measured_curve_not_compared: Option<String>,
    /// Per map, as `gonio gloss` reports it.
    pub maps: Vec<super::gloss::MapGloss>,
}

/// One objective of a study: every grade traced at it, and the agreement with the measurement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MagnificationResult {
    pub label: String,
    pub magnification: Option<f64>,
    /// R² of the simulated normalised maxima against the measured ones for the line y = x (null
    /// with fewer than two measured grades).
    pub r2: Option<f64>,
    /// Whether the simulation ranks the measured grades as the goniometer does (grades the
    /// goniometer cannot tell apart may come in any order; null with fewer than two).
    pub ranking_matches: Option<bool>,
    /// Spearman's rank correlation of the same pairs.
    pub rank_correlation: Option<f64>,
    /// Grades with a measured value at this objective (the pairs behind r2 and the ranking).
    pub measured_grades: usize,
    /// Per grade, in the study's order, keyed by grade name.
    #[serde(serialize_with = "serialize_ordered")]
    pub grades: Vec<(String, GradeCell)>,
}

impl MagnificationResult {
    /// The cell of `grade`, if it was traced at this objective.
    pub fn grade(&self, grade: &str) -> Option<&GradeCell> {
        self.grades.iter().find(|(g, _)| g == grade).map(|(_, c)| c)
    }
}

/// A map skipped because it could not be read.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkippedMap {
    pub grade: String,
    pub label: String,
    pub file: String,
    pub reason: String,
}

/// What a study found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyReport {
    /// The grades are the synthetic model's (`gonio study --demo`), not measured papers.
    pub synthetic: bool,
    pub grades: Vec<String>,
    pub reference_grade: String,
    pub theta_deg: f64,
    pub aperture_deg: f64,
    pub rays_per_map: usize,
    /// Where the measured values come from.
    pub measured_source: Option<String>,
    /// The measured normalised maximum per grade (Table 2's goniometer column), null where absent.
    #[serde(serialize_with = "serialize_ordered")]
    pub measured: Vec<(String, Option<f64>)>,
    /// The measured curves, [t_deg, value] in the instrument's unit, per grade that has one
    /// (absent when none has).
    #[serde(
        serialize_with = "serialize_ordered",
        skip_serializing_if = "Vec::is_empty"
    )]
    pub measured_curves: Vec<(String, Vec<[f64; 2]>)>,
    pub magnifications: Vec<MagnificationResult>,
    pub skipped: Vec<SkippedMap>,
    pub maps_traced: usize,
}

/// Serialises `(key, value)` pairs as a JSON object in their order.
fn serialize_ordered<S: Serializer, V: Serialize>(
    pairs: &[(String, V)],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    let mut map = serializer.serialize_map(Some(pairs.len()))?;
    for (key, value) in pairs {
        map.serialize_entry(key, value)?;
    }
    map.end()
}

/// How far a study has got, for a progress bar.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StudyProgress {
    pub maps_done: usize,
    pub maps_total: usize,
}

/// Traces every cell of `plan` (maps read with `read`) and compares with the measured values.
/// `progress` is called after each map (from any thread); when it returns false the study stops
/// with [`StudyError::Cancelled`].
pub fn run_study(
    plan: &StudyPlan,
    read: &ReadOptions,
    progress: &(dyn Fn(StudyProgress) -> bool + Sync),
) -> Result<StudyReport, StudyError> {
    plan.validate()?;
    let total = plan.map_count();
    let done = AtomicUsize::new(0);
    let cancelled = AtomicBool::new(false);
    let skipped = Mutex::new(Vec::new());
    let on_map = || {
        let maps_done = done.fetch_add(1, Ordering::Relaxed) + 1;
        if !progress(StudyProgress {
            maps_done,
            maps_total: total,
        }) {
            cancelled.store(true, Ordering::Relaxed);
        }
    };
    let mut traced: Vec<Vec<Option<GlossRow>>> = Vec::with_capacity(plan.grades.len());
    let mut files: Vec<Vec<Vec<String>>> = Vec::with_capacity(plan.grades.len());
    for grade in &plan.grades {
        let mut rows = Vec::with_capacity(grade.cells.len());
        let mut names = Vec::with_capacity(grade.cells.len());
        for cell in &grade.cells {
            let (row, traced_names) = trace_cell(
                plan,
                grade,
                cell,
                (read, BATCH_BYTES),
                &on_map,
                &cancelled,
                &skipped,
            )?;
            rows.push(row);
            names.push(traced_names);
        }
        traced.push(rows);
        files.push(names);
    }
    let skipped = skipped.into_inner().unwrap_or_else(|e| e.into_inner());
    let reference_index = plan
        .grades
        .iter()
        .position(|g| g.name == plan.reference_grade)
        .ok_or_else(|| StudyError::InvalidParameter("no reference grade".into()))?;
    let mut magnifications = Vec::new();
    for (label, magnification) in plan.labels() {
        let cell_of = |g: usize| {
            plan.grades[g]
                .cells
                .iter()
                .position(|c| c.label == label)
                .and_then(|k| traced[g][k].as_ref().map(|row| (k, row)))
        };
        let Some((_, reference_row)) = cell_of(reference_index) else {
            return Err(StudyError::InvalidParameter(format!(
                "every map of the reference grade {:?} at {label} was skipped: nothing to \
                 normalise to",
                plan.reference_grade
            )));
        };
        let reference_peak = reference_row.peak_mean;
        let mut grades = Vec::new();
        for (g, grade) in plan.grades.iter().enumerate() {
            let Some((k, row)) = cell_of(g) else { continue };
            grades.push((
                grade.name.clone(),
                grade_cell(row, files[g][k].clone(), reference_peak, grade),
            ));
        }
        let pairs: Vec<(f64, f64)> = grades
            .iter()
            .filter_map(|(_, c)| {
                c.measured_max_indicatrix_normalised
                    .map(|m| (c.max_indicatrix_normalised, m))
            })
            .collect();
        magnifications.push(MagnificationResult {
            label,
            magnification,
            r2: r_squared_identity(&pairs),
            ranking_matches: ranking_matches(&pairs),
            rank_correlation: spearman(&pairs),
            measured_grades: pairs.len(),
            grades,
        });
    }
    Ok(StudyReport {
        synthetic: plan.synthetic,
        grades: plan.grades.iter().map(|g| g.name.clone()).collect(),
        reference_grade: plan.reference_grade.clone(),
        theta_deg: plan.options.config.lamp.theta.to_degrees(),
        aperture_deg: plan.options.config.receptor.aperture.to_degrees(),
        rays_per_map: plan.options.config.rays,
        measured_source: plan.measured_source.clone(),
        measured: plan
            .grades
            .iter()
            .map(|g| (g.name.clone(), g.measured))
            .collect(),
        measured_curves: plan
            .grades
            .iter()
            .filter_map(|g| Some((g.name.clone(), g.measured_curve.clone()?)))
            .collect(),
        magnifications,
        maps_traced: done.load(Ordering::Relaxed) - skipped.len(),
        skipped,
    })
}

/// Traces one cell, a batch of maps of at most `budget` bytes at a time ([`batches`]): each batch
/// read in parallel, then traced in parallel, the lamp from the first readable map. None when every map was skipped; the names of
/// the maps traced.
fn trace_cell(
    plan: &StudyPlan,
    grade: &GradePlan,
    cell: &CellPlan,
    (read, budget): (&ReadOptions, u64),
    on_map: &(dyn Fn() + Sync),
    cancelled: &AtomicBool,
    skipped: &Mutex<Vec<SkippedMap>>,
) -> Result<(Option<GlossRow>, Vec<String>), StudyError> {
    let skip = |source: &MapSource, error: StudyError| -> Result<(), StudyError> {
        if !plan.skip_unreadable {
            return Err(error);
        }
        let mut list = skipped.lock().unwrap_or_else(|e| e.into_inner());
        list.push(SkippedMap {
            grade: grade.name.clone(),
            label: cell.label.clone(),
            file: source.name(),
            reason: error.to_string(),
        });
        Ok(())
    };
    // Each batch is read in parallel (for a study of files, reading is most of the work), then
    // traced in parallel; the first map that reads sets the cell's lamp.
    let mut lamp_and_config: Option<(MapInfo, (f64, String), TraceConfig)> = None;
    let mut traced: Vec<Option<super::gloss::MapGloss>> = Vec::with_capacity(cell.maps.len());
    for batch in batches(&cell.maps, rayon::current_num_threads(), budget) {
        let offset = batch.start;
        let groups = read_groups(batch, rayon::current_num_threads());
        let loaded: Vec<Vec<Option<HeightMap>>> = groups
            .into_par_iter()
            .map(|group| {
                if cancelled.load(Ordering::Relaxed) {
                    return Err(StudyError::Cancelled);
                }
                let sources = &cell.maps[group];
                let maps = MapSource::load_together(sources, read);
                sources
                    .iter()
                    .zip(maps)
                    .map(|(source, map)| match map {
                        Ok(map) => Ok(Some(map)),
                        Err(error) => {
                            skip(source, error)?;
                            on_map();
                            Ok(None)
                        }
                    })
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<_, _>>()?;
        let loaded: Vec<Option<HeightMap>> = loaded.into_iter().flatten().collect();
        if lamp_and_config.is_none() {
            if let Some(first) = loaded.iter().flatten().next() {
                let info = MapInfo::of(first);
                let lamp = group_lamp(&plan.options, cell.magnification, info.dx, info.field_m());
                let mut config = plan.options.config.clone();
                config.lamp.radius = lamp.0;
                lamp_and_config = Some((info, lamp, config));
            }
        }
        let Some((_, _, config)) = &lamp_and_config else {
            // Nothing read yet: every map of the batch was skipped.
            traced.extend(loaded.iter().map(|_| None));
            continue;
        };
        let batch_traced: Vec<Option<super::gloss::MapGloss>> = loaded
            .into_par_iter()
            .enumerate()
            .map(|(k, map)| {
                if cancelled.load(Ordering::Relaxed) {
                    return Err(StudyError::Cancelled);
                }
                let Some(map) = map else { return Ok(None) };
                let outcome = trace_map(&map, offset + k, config, &plan.options.model);
                drop(map);
                on_map();
                outcome.map(Some)
            })
            .collect::<Result<_, _>>()?;
        traced.extend(batch_traced);
    }
    let Some((info, lamp, config)) = lamp_and_config else {
        return Ok((None, Vec::new()));
    };
    let mut maps = Vec::with_capacity(traced.len());
    let mut names = Vec::with_capacity(traced.len());
    for (source, map) in cell.maps.iter().zip(traced) {
        if let Some(map) = map {
            maps.push(map);
            names.push(source.name());
        }
    }
    let row = summarise_group(
        cell.label.clone(),
        cell.magnification,
        info.dx,
        lamp,
        maps,
        &config,
    );
    Ok((Some(row), names))
}

fn grade_cell(
    row: &GlossRow,
    files: Vec<String>,
    reference_peak: f64,
    grade: &GradePlan,
) -> GradeCell {
    let interval = |values: Vec<f64>| mean_confidence_interval(&values).map(|(a, b)| [a, b]);
    let compared = grade
        .measured_curve
        .as_ref()
        .map(|curve| curve_agreement(&row.indicatrix_mean, curve));
    let (measured_curve_agreement, measured_curve_not_compared) = match compared {
        Some(Ok(agreement)) => (Some(agreement), None),
        Some(Err(error)) => (None, Some(error.to_string())),
        None => (None, None),
    };
    let share = ratio(row.monte_carlo_dispersion, row.gloss_dispersion);
    GradeCell {
        count: row.count,
        files,
        spacing_m: row.spacing_m,
        lamp_radius_m: row.lamp_radius_m,
        lamp_radius_rule: row.lamp_radius_rule.clone(),
        gloss_mean: row.gloss_mean,
        gloss_std: row.gloss_std,
        gloss_mean_ci95: interval(row.maps.iter().map(|m| m.gloss).collect()),
        max_indicatrix_mean: row.peak_mean,
        max_indicatrix_std: row.peak_std,
        max_indicatrix_mean_ci95: interval(row.maps.iter().map(|m| m.peak).collect()),
        max_indicatrix_normalised: ratio(row.peak_mean, reference_peak),
        measured_max_indicatrix_normalised: grade.measured,
        dispersion: row.gloss_dispersion,
        monte_carlo_dispersion: row.monte_carlo_dispersion,
        // One map has no spread to share out.
        monte_carlo_share: if row.count < 2 {
            f64::NAN
        } else if share.is_finite() {
            (share * share).min(1.0)
        } else {
            // Maps that all give the same gloss: whatever spread there is, is Monte Carlo.
            1.0
        },
        lost_side_mean: row.lost_side_mean,
        indicatrix_mean: row.indicatrix_mean.clone(),
        measured_curve_agreement,
        measured_curve_not_compared,
        maps: row.maps.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn synthetic(nx: usize, ny: usize) -> MapSource {
        MapSource::Synthetic {
            grade: PaperGrade::JetPlus,
            objective: crate::study::MAGNIFICATIONS[3],
            nx,
            ny,
            seed: 1,
        }
    }

    #[test]
    fn read_groups_cover_the_batch_evenly_in_groups_of_at_most_the_lane_count() {
        for threads in [1, 2, 3, 8] {
            for count in [0, 1, 2, 5, 8, 16, 17, 20, 100] {
                let range = 7..7 + count;
                let groups = read_groups(range.clone(), threads);
                let covered: Vec<usize> = groups.iter().flat_map(|g| g.clone()).collect();
                assert_eq!(
                    covered,
                    range.collect::<Vec<_>>(),
                    "{threads} threads, {count} maps"
                );
                let sizes: Vec<usize> = groups.iter().map(|g| g.len()).collect();
                let (smallest, largest) = (sizes.iter().min(), sizes.iter().max());
                if let (Some(&smallest), Some(&largest)) = (smallest, largest) {
                    assert!(
                        largest <= MAPS_READ_TOGETHER && largest - smallest <= 1,
                        "{sizes:?}"
                    );
                    if count >= threads {
                        assert_eq!(sizes.len() % threads, 0, "every thread as many: {sizes:?}");
                    }
                }
            }
        }
        // The paper's cell on two threads: four groups of five.
        assert_eq!(read_groups(0..20, 2), vec![0..5, 5..10, 10..15, 15..20]);
    }

    #[test]
    fn batches_hold_at_most_the_byte_budget_and_at_least_one_map_per_thread() {
        // The paper's cell: 20 maps of 1280 x 1024 (10 MB of heights each) in one batch.
        let paper = vec![synthetic(1280, 1024); 20];
        assert_eq!(batches(&paper, 2, BATCH_BYTES), vec![0..20]);
        // Maps of 4096 x 4096 (128 MiB each): four per batch, the rest at the end.
        let large = vec![synthetic(4096, 4096); 10];
        assert_eq!(batches(&large, 2, BATCH_BYTES), vec![0..4, 4..8, 8..10]);
        // Larger than the budget alone: still a map per thread in every batch.
        let huge = vec![synthetic(16384, 16384); 5];
        assert_eq!(batches(&huge, 2, BATCH_BYTES), vec![0..2, 2..4, 4..5]);
        assert_eq!(
            batches(&[], 2, BATCH_BYTES),
            Vec::<std::ops::Range<usize>>::new()
        );
        // A file that cannot be read counts for nothing here (its load reports it).
        let missing = vec![MapSource::File("/no/such/map.x3p".into()); 3];
        assert_eq!(batches(&missing, 2, BATCH_BYTES), vec![0..3]);
    }

    /// A cell read in many small batches gives what it gives in one, also when its first map (the
    /// one that would set the lamp) cannot be read.
    #[test]
    fn a_cell_in_small_batches_gives_what_one_batch_gives() {
        let dir = tempfile::tempdir().unwrap();
        let mut maps = vec![MapSource::File(dir.path().join("missing.x3p"))];
        for k in 0..5u64 {
            let map =
                crate::surface::synthesis::gaussian(&crate::surface::synthesis::GaussianSpec {
                    nx: 48,
                    ny: 48,
                    dx: 0.5e-6,
                    sq_m: 0.05e-6,
                    lc_x_m: 2e-6,
                    lc_y_m: 2e-6,
                    seed: k,
                })
                .unwrap();
            let path = dir.path().join(format!("{k}.x3p"));
            crate::formats::write_x3p(&map, &path).unwrap();
            maps.push(MapSource::File(path));
        }
        let cell = CellPlan {
            label: "x50".into(),
            magnification: Some(50.0),
            maps,
        };
        let grade = GradePlan {
            name: "g".into(),
            cells: vec![cell.clone()],
            measured: None,
            measured_curve: None,
        };
        let mut options = GlossStudyOptions::default();
        options.config.rays = 2048;
        let plan = StudyPlan {
            grades: vec![grade.clone()],
            reference_grade: "g".into(),
            options,
            measured_source: None,
            synthetic: false,
            skip_unreadable: true,
        };
        let run = |budget: u64| {
            let skipped = Mutex::new(Vec::new());
            let (row, names) = trace_cell(
                &plan,
                &grade,
                &cell,
                (&ReadOptions::default(), budget),
                &|| {},
                &AtomicBool::new(false),
                &skipped,
            )
            .unwrap();
            (row.unwrap(), names, skipped.into_inner().unwrap().len())
        };
        let (whole, whole_names, whole_skipped) = run(BATCH_BYTES);
        let (small, small_names, small_skipped) = run(1);
        assert_eq!((whole_skipped, small_skipped), (1, 1));
        assert_eq!(whole_names.len(), 5);
        assert_eq!(small_names, whole_names);
        assert_eq!(small, whole);
    }
}
