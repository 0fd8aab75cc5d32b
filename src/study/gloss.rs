//! The virtual gloss of a set of maps, per objective (paper Section 4C, Tables 2 and 3): every map
//! is ray traced with the lamp of its objective, and each group of maps gives the mean and the
//! dispersion (standard deviation / mean) of its simulated gloss and of the maximum of its
//! indicatrix; relative to a reference grade's maps (JET+ in the paper), the maxima give Table 2's
//! ray-tracing columns. "By analyzing the dispersion of the virtual gloss, it is possible to assess
//! the optical uniformity of the paper surface" (Section 5).

use super::magnification::MAGNIFICATIONS;
use super::model_choice::{answer_gloss, ModelRequest, ModelUsed};
use super::multiscale::{group_maps, mean_std, MapInfo, StudyError};
use crate::optics::gloss_units_at;
use crate::surface::HeightMap;
use crate::trace::{Lamp, TraceConfig};
use serde::Serialize;
use std::borrow::Cow;
use std::sync::atomic::AtomicBool;

/// How the lamp radius of each group is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LampRadius {
    /// The paper's radius for the group's objective (250 µm at x5 … 12 µm at x100, Section 4B)
    /// where the objective is known (the file's magnification, or a spacing within 5 % of one of
    /// the paper's) and the spot fits the map; otherwise [`LampRadius::Fitted`].
    Paper,
    /// A third of the map's smaller side times cos θ: the spot fits the map (as `gonio trace`).
    Fitted,
    /// This radius, metres, for every group.
    Fixed(f64),
}

/// What a gloss study traces.
#[derive(Debug, Clone, PartialEq)]
pub struct GlossStudyOptions {
    /// Everything but the lamp radius, which [`GlossStudyOptions::lamp_radius`] sets per group.
    pub config: TraceConfig,
    pub lamp_radius: LampRadius,
    /// The model answering for each map's gloss (the tracer with `config.rays` by default).
    pub model: ModelRequest,
}

impl Default for GlossStudyOptions {
    /// The paper's trace: TAPPI 75°, 50 000 rays, n = 1.5, clipped edges, the paper's lamps.
    fn default() -> Self {
        GlossStudyOptions {
            config: TraceConfig {
                rays: 50_000,
                ..TraceConfig::default()
            },
            lamp_radius: LampRadius::Paper,
            model: ModelRequest::default(),
        }
    }
}

impl GlossStudyOptions {
    /// Checks the trace set-up and a fixed lamp radius.
    pub fn validate(&self) -> Result<(), StudyError> {
        self.config
            .validate()
            .map_err(|e| StudyError::InvalidParameter(e.to_string()))?;
        if let LampRadius::Fixed(radius) = self.lamp_radius {
            if !(radius.is_finite() && radius > 0.0) {
                return Err(StudyError::InvalidParameter(format!(
                    "lamp radius {radius} m must be positive"
                )));
            }
        }
        self.model.validate()
    }
}

/// One traced map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapGloss {
    /// Position of the map in the list given to [`gloss_study`].
    pub index: usize,
    /// Angular gloss I(θ): the fraction of the incident energy inside the receptor cone around the
    /// specular direction.
    pub gloss: f64,
    /// Its Monte-Carlo standard error (see [`crate::trace::TraceResult::gloss_standard_error`]).
    pub gloss_standard_error: f64,
    /// The same in gloss units of the standard for θ (TAPPI T480 at 75°, ISO 2813 at 20/60/85°).
    pub gloss_units: f64,
    /// Maximum of the indicatrix and the viewing angle where it is reached.
    pub peak: f64,
    pub peak_angle_deg: f64,
    /// The energy leaving the surface (null when an analytic model answered).
    pub reflectance: Option<f64>,
    /// Share of the lamp's energy lost through the side of the map (clip edges; 0 for an analytic
    /// model, which answers only where the spot lies on the map).
    pub lost_side: f64,
    /// The model that answered (`trace` unless `--model` chose another).
    pub model_used: ModelUsed,
    /// Rays traced (0 for an analytic model).
    pub rays: u64,
    /// The indicatrix, [t_deg, value] at each viewing angle (kept for the group's mean curve,
    /// not written per map).
    #[serde(skip)]
    pub indicatrix: Vec<[f64; 2]>,
}

/// One objective (or spacing) of a gloss study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GlossRow {
    /// "x50" where the objective is known, else the spacing ("160 nm").
    pub label: String,
    pub magnification: Option<f64>,
    pub spacing_m: f64,
    pub count: usize,
    /// The lamp radius the group was traced with, metres, and why.
    pub lamp_radius_m: f64,
    pub lamp_radius_rule: String,
    pub gloss_mean: f64,
    /// Sample standard deviation over the maps (0 for one map).
    pub gloss_std: f64,
    /// gloss_std / gloss_mean: the paper's Table 3.
    pub gloss_dispersion: f64,
    /// The Monte-Carlo part of that spread: the maps' mean standard error of the gloss over
    /// gloss_mean. A dispersion well above it comes from the surfaces, not from the ray count.
    pub monte_carlo_dispersion: f64,
    pub gloss_units_mean: f64,
    pub gloss_standard: String,
    pub peak_mean: f64,
    pub peak_std: f64,
    pub peak_dispersion: f64,
    pub lost_side_mean: f64,
    /// peak_mean over the reference group's peak_mean at the same objective: the paper's Table 2
    /// ray-tracing column (None without a reference, or when it has no such objective).
    pub relative_peak: Option<f64>,
    /// The mean of the maps' indicatrices, [t_deg, value] at each viewing angle: the curve a
    /// goniometer's is compared with (the paper's Fig. 3).
    pub indicatrix_mean: Vec<[f64; 2]>,
    pub maps: Vec<MapGloss>,
}

/// The paper's objective for a group: its magnification when the files give one, else the
/// objective whose spacing is within 5 % of the group's.
fn paper_objective(
    magnification: Option<f64>,
    spacing_m: f64,
) -> Option<&'static super::Magnification> {
    match magnification {
        Some(factor) => MAGNIFICATIONS
            .iter()
            .find(|m| (f64::from(m.factor) - factor).abs() < 1e-9),
        None => MAGNIFICATIONS
            .iter()
            .find(|m| (spacing_m / m.spacing_m - 1.0).abs() <= 0.05),
    }
}

/// The lamp radius for a group whose smallest fields are `field_x` x `field_y` (metres), traced
/// with `lamp` (its radius aside), and the rule that gave it.
fn lamp_radius_for(
    rule: LampRadius,
    objective: Option<&super::Magnification>,
    (field_x, field_y): (f64, f64),
    lamp: &Lamp,
) -> (f64, String) {
    let fitted = (
        Lamp::radius_fitting(field_x, field_y, lamp.theta),
        "fitted to the field".to_string(),
    );
    match rule {
        LampRadius::Fixed(radius) => (radius, "given".into()),
        LampRadius::Fitted => fitted,
        LampRadius::Paper => match objective {
            Some(m)
                if Lamp {
                    radius: m.lamp_radius_m,
                    ..*lamp
                }
                .spot_fits(field_x, field_y) =>
            {
                (m.lamp_radius_m, format!("the paper's for {}", m.label))
            }
            Some(m) => (
                fitted.0,
                format!(
                    "fitted to the field (the paper's {} lamp would overflow it)",
                    m.label
                ),
            ),
            None => fitted,
        },
    }
}

/// The maximum of an indicatrix and where it is reached: the middle of the run of viewing angles
/// that share it (a narrow lobe fills every cone within the aperture equally); NaN (null in JSON)
/// when nothing came back.
fn peak_of(values: &[f64], angles_deg: &[f64]) -> (f64, f64) {
    let peak = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let first = match values.iter().position(|&v| v == peak) {
        // No light came back at all: there is no peak to place.
        Some(first) if peak > 0.0 => first,
        _ => return (peak.max(0.0), f64::NAN),
    };
    let run = values[first..].iter().take_while(|&&v| v == peak).count();
    let angle = |k: usize| angles_deg.get(k).copied().unwrap_or(f64::NAN);
    (peak, 0.5 * (angle(first) + angle(first + run - 1)))
}

/// Traces every map and summarises them per objective (grouped as
/// [`super::multiscale::magnification_table`]: largest spacing first). Maps are traced one after
/// the other, each on all threads; `on_map(done, total)` is called after each.
pub fn gloss_study(
    maps: &[HeightMap],
    options: &GlossStudyOptions,
    on_map: impl FnMut(usize, usize),
) -> Result<Vec<GlossRow>, StudyError> {
    let infos: Vec<MapInfo> = maps.iter().map(MapInfo::of).collect();
    gloss_study_loading(&infos, |k| Ok(Cow::Borrowed(&maps[k])), options, on_map)
}

/// [`gloss_study`] over maps that are loaded one at a time when they are traced (`load(k)` gives
/// map `k`, described by `infos[k]`), so a study of hundreds of maps holds one in memory.
pub fn gloss_study_loading<'a>(
    infos: &[MapInfo],
    mut load: impl FnMut(usize) -> Result<Cow<'a, HeightMap>, StudyError>,
    options: &GlossStudyOptions,
    mut on_map: impl FnMut(usize, usize),
) -> Result<Vec<GlossRow>, StudyError> {
    if infos.is_empty() {
        return Err(StudyError::NoMaps);
    }
    options.validate()?;
    let mut done = 0;
    let total = infos.len();
    group_maps(infos)
        .into_iter()
        .map(|group| {
            trace_group(
                group.label,
                group.magnification,
                &group.indices,
                infos,
                &mut load,
                options,
                || {
                    done += 1;
                    on_map(done, total);
                },
            )
        })
        .collect()
}

/// Traces the maps `indices` (described by `infos`, loaded by `load`) as one group, labelled
/// `label`, with the lamp of objective `magnification` (or of their spacing) by the rule of
/// `options`, and summarises them: the gloss of one grade at one objective, the unit of Tables 2
/// and 3. `on_map()` is called after each map. [`gloss_study`] groups maps by their files'
/// objectives; [`super::grade_study`] by a study's manifest.
pub fn trace_group<'a>(
    label: String,
    magnification: Option<f64>,
    indices: &[usize],
    infos: &[MapInfo],
    mut load: impl FnMut(usize) -> Result<Cow<'a, HeightMap>, StudyError>,
    options: &GlossStudyOptions,
    mut on_map: impl FnMut(),
) -> Result<GlossRow, StudyError> {
    if indices.is_empty() {
        return Err(StudyError::NoMaps);
    }
    options.validate()?;
    let members: Vec<&MapInfo> = indices.iter().map(|&k| &infos[k]).collect();
    let spacing_m = members.iter().map(|m| m.dx).sum::<f64>() / members.len() as f64;
    let smallest = |side: fn(&MapInfo) -> f64| {
        members
            .iter()
            .map(|m| side(m))
            .fold(f64::INFINITY, f64::min)
    };
    let field = (smallest(|m| m.field_m().0), smallest(|m| m.field_m().1));
    let lamp = group_lamp(options, magnification, spacing_m, field);
    let mut config = options.config.clone();
    config.lamp.radius = lamp.0;
    let mut traced = Vec::with_capacity(members.len());
    for &index in indices {
        traced.push(trace_map(&*load(index)?, index, &config, &options.model)?);
        on_map();
    }
    Ok(summarise_group(
        label,
        magnification,
        spacing_m,
        lamp,
        traced,
        &config,
    ))
}

/// The lamp radius (metres) of a group of maps at objective `magnification` (or of spacing
/// `spacing_m` when it is unknown) whose smallest field is `field` (metres along x and y), by the
/// rule of `options`, and the rule's words.
pub fn group_lamp(
    options: &GlossStudyOptions,
    magnification: Option<f64>,
    spacing_m: f64,
    field: (f64, f64),
) -> (f64, String) {
    let objective = paper_objective(magnification, spacing_m);
    lamp_radius_for(options.lamp_radius, objective, field, &options.config.lamp)
}

/// The gloss of one (levelled) map, the `index`-th of its study, with `config`, from the model
/// `model` asks for (the tracer by default).
pub fn trace_map(
    map: &HeightMap,
    index: usize,
    config: &TraceConfig,
    model: &ModelRequest,
) -> Result<MapGloss, StudyError> {
    let failed =
        |e: &dyn std::fmt::Display| StudyError::InvalidParameter(format!("map {}: {e}", index + 1));
    let answer = answer_gloss(
        map,
        None,
        config,
        model,
        &AtomicBool::new(false),
        &mut |_| {},
    )
    .map_err(|e| failed(&e))?;
    let (peak, peak_angle_deg) = peak_of(&answer.indicatrix, &answer.view_angles_deg);
    Ok(MapGloss {
        index,
        gloss: answer.gloss,
        gloss_standard_error: answer.gloss_standard_error,
        gloss_units: gloss_units_at(answer.gloss, config.lamp.theta.to_degrees()).0,
        peak,
        peak_angle_deg,
        reflectance: answer.trace.as_ref().map(|t| t.reflectance),
        lost_side: answer.trace.as_ref().map_or(0.0, |t| t.lost_side),
        model_used: answer.model_used,
        rays: answer.rays,
        indicatrix: answer
            .view_angles_deg
            .iter()
            .zip(&answer.indicatrix)
            .map(|(&t, &v)| [t, v])
            .collect(),
    })
}

/// The row of a group from its traced maps: means, spreads and dispersions (Table 3).
pub fn summarise_group(
    label: String,
    magnification: Option<f64>,
    spacing_m: f64,
    (lamp_radius_m, lamp_radius_rule): (f64, String),
    traced: Vec<MapGloss>,
    config: &TraceConfig,
) -> GlossRow {
    let theta_deg = config.lamp.theta.to_degrees();
    let spread = gloss_dispersion(
        &traced
            .iter()
            .map(|m| (m.gloss, m.gloss_standard_error))
            .collect::<Vec<_>>(),
    );
    let (peak_mean, peak_std) = mean_std(traced.iter().map(|m| m.peak));
    let (lost_side_mean, _) = mean_std(traced.iter().map(|m| m.lost_side));
    let (gloss_units_mean, gloss_standard) = gloss_units_at(spread.mean, theta_deg);
    GlossRow {
        label,
        magnification,
        spacing_m,
        count: traced.len(),
        lamp_radius_m,
        lamp_radius_rule,
        gloss_mean: spread.mean,
        gloss_std: spread.std,
        gloss_dispersion: spread.dispersion,
        monte_carlo_dispersion: spread.monte_carlo_dispersion,
        gloss_units_mean,
        gloss_standard,
        peak_mean,
        peak_std,
        peak_dispersion: ratio(peak_std, peak_mean),
        lost_side_mean,
        relative_peak: None,
        indicatrix_mean: mean_indicatrix(&traced),
        maps: traced,
    }
}

/// The mean of the maps' indicatrices at each viewing angle (every map of a group is traced with
/// the same receptor, so the angles are the same).
fn mean_indicatrix(traced: &[MapGloss]) -> Vec<[f64; 2]> {
    let Some(first) = traced.first() else {
        return Vec::new();
    };
    let count = traced.len() as f64;
    first
        .indicatrix
        .iter()
        .enumerate()
        .map(|(k, &[t, _])| {
            let sum: f64 = traced
                .iter()
                .map(|m| m.indicatrix.get(k).map_or(0.0, |p| p[1]))
                .sum();
            [t, sum / count]
        })
        .collect()
}

/// Mean, spread and dispersion of the gloss of several maps of one grade and objective.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GlossDispersion {
    pub count: usize,
    pub mean: f64,
    /// Sample standard deviation (0 for one map).
    pub std: f64,
    /// std / mean (the paper's Table 3).
    pub dispersion: f64,
    /// The maps' mean Monte-Carlo standard error over the mean: the part of the dispersion the
    /// ray count alone would give.
    pub monte_carlo_dispersion: f64,
}

/// The dispersion of `(gloss, standard error)` pairs, one per map.
pub fn gloss_dispersion(values: &[(f64, f64)]) -> GlossDispersion {
    let (mean, std) = mean_std(values.iter().map(|v| v.0));
    let (standard_error, _) = mean_std(values.iter().map(|v| v.1));
    GlossDispersion {
        count: values.len(),
        mean,
        std,
        dispersion: ratio(std, mean),
        monte_carlo_dispersion: ratio(standard_error, mean),
    }
}

pub(crate) fn ratio(numerator: f64, denominator: f64) -> f64 {
    if denominator > 0.0 {
        numerator / denominator
    } else {
        f64::NAN
    }
}

/// Sets each row's [`GlossRow::relative_peak`] against the reference row with the same label
/// (same objective, or same spacing when the objective is unknown).
pub fn relative_to_reference(rows: &mut [GlossRow], reference: &[GlossRow]) {
    for row in rows {
        row.relative_peak = reference
            .iter()
            .find(|r| r.label == row.label)
            .map(|r| ratio(row.peak_mean, r.peak_mean));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::fresnel_unpolarised;
    use crate::surface::synthesis::{paper, PaperGrade};
    use crate::trace::{trace, EdgeMode, Heightfield};

    fn flat(nx: usize, dx: f64) -> HeightMap {
        HeightMap::new(nx, nx, dx, dx, vec![0.0; nx * nx]).unwrap()
    }

    #[test]
    fn flat_maps_give_fresnel_gloss_with_no_dispersion() {
        // 64 x 64 points at the x50 step: 10 µm, too small for the paper's 25 µm lamp.
        let maps = vec![flat(64, 0.16e-6), flat(64, 0.16e-6), flat(40, 1.6e-6)];
        let options = GlossStudyOptions {
            config: TraceConfig {
                rays: 4096,
                ..TraceConfig::default()
            },
            ..GlossStudyOptions::default()
        };
        let mut calls = Vec::new();
        let rows = gloss_study(&maps, &options, |done, total| calls.push((done, total))).unwrap();
        assert_eq!(calls, [(1, 3), (2, 3), (3, 3)]);
        // Largest spacing first: x5 (one map), then x50 (two).
        assert_eq!(
            rows.iter()
                .map(|r| (r.label.as_str(), r.count))
                .collect::<Vec<_>>(),
            [("1.60 µm", 1), ("160 nm", 2)]
        );
        let fresnel = fresnel_unpolarised(75f64.to_radians().cos(), 1.5);
        for row in &rows {
            assert!((row.gloss_mean - fresnel).abs() < 1e-9, "{row:?}");
            assert_eq!(row.gloss_std, 0.0);
            assert_eq!(row.gloss_dispersion, 0.0);
            assert!(row.lost_side_mean < 1e-12);
            assert!(
                row.lamp_radius_rule.starts_with("fitted"),
                "{}",
                row.lamp_radius_rule
            );
            for map in &row.maps {
                assert!((map.peak_angle_deg - 75.0).abs() < 1e-9);
            }
        }
        // 40 points at 1.6 µm = 64 µm: the x5 lamp (250 µm) would overflow it.
        assert!(rows[0].lamp_radius_rule.contains("x5"));
        assert_eq!(
            rows[1].maps.iter().map(|m| m.index).collect::<Vec<_>>(),
            [0, 1]
        );
    }

    #[test]
    fn each_map_is_traced_as_a_single_trace_would_and_the_rough_grade_ranks_below() {
        let objective = MAGNIFICATIONS[3].with_points_across(160);
        let (nx, ny) = (160, 128);
        let grade_maps = |grade, seeds: std::ops::Range<u64>| -> Vec<HeightMap> {
            seeds
                .map(|seed| {
                    let mut map = paper(grade, &objective, nx, ny, seed).unwrap();
                    map.metadata.magnification = Some(50.0);
                    map.apply_levelling(crate::surface::Levelling::Plane)
                        .unwrap()
                })
                .collect()
        };
        let jet = grade_maps(PaperGrade::JetPlus, 1..4);
        let rough = grade_maps(PaperGrade::QMinus, 1..4);
        let options = GlossStudyOptions {
            config: TraceConfig {
                rays: 8192,
                ..TraceConfig::default()
            },
            ..GlossStudyOptions::default()
        };
        let mut reference = gloss_study(&jet, &options, |_, _| {}).unwrap();
        let mut rows = gloss_study(&rough, &options, |_, _| {}).unwrap();
        assert_eq!(reference.len(), 1);
        assert_eq!(reference[0].label, "x50");
        // The paper's x50 lamp (25 µm) fits a 205 x 164 µm field.
        assert_eq!(reference[0].lamp_radius_m, 25e-6);

        // The same numbers as tracing each map by itself.
        let mut config = options.config.clone();
        config.lamp.radius = 25e-6;
        let single: Vec<f64> = jet
            .iter()
            .map(|m| {
                trace(&Heightfield::new(m, EdgeMode::Clip).unwrap(), &config)
                    .unwrap()
                    .gloss
            })
            .collect();
        let row = &reference[0];
        assert_eq!(row.maps.iter().map(|m| m.gloss).collect::<Vec<_>>(), single);
        let mean = single.iter().sum::<f64>() / 3.0;
        let std = (single.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
        assert!((row.gloss_mean - mean).abs() < 1e-15);
        assert!((row.gloss_std - std).abs() < 1e-15);
        assert!(row.gloss_std > 0.0, "different maps give different gloss");

        // Table 2: relative to itself 1, the rough grade far below (the paper: 0.02 at x50).
        let copy = reference.clone();
        relative_to_reference(&mut reference, &copy);
        assert_eq!(reference[0].relative_peak, Some(1.0));
        relative_to_reference(&mut rows, &copy);
        let relative = rows[0].relative_peak.unwrap();
        // The definition (a guard): the rough grade's mean peak over the reference's.
        assert!((relative - rows[0].peak_mean / copy[0].peak_mean).abs() < 1e-15);
        // The physics, bounded by the maps' statistics: each mean peak has the standard error
        // peak_std / sqrt(count) (its spread over the maps, which holds both the rays' noise and
        // the maps'), and the ratio the two relative errors in quadrature.
        let error = |row: &GlossRow| row.peak_std / (row.count as f64).sqrt() / row.peak_mean;
        let sigma = relative * (error(&rows[0]).powi(2) + error(&copy[0]).powi(2)).sqrt();
        // Below the reference by far more than chance.
        assert!(relative < 1.0 - 4.0 * sigma, "{relative} +- {sigma}");
        // And near the paper's 0.02 at x50, though not within the statistics: these synthetic
        // grades give 0.061 +- 0.003 (their models are fitted to the grades' roughness, not to
        // their gloss), so the band is a factor 4 either way of the published value: the rough
        // grade's peak doubled (0.12) falls outside it.
        assert!(
            relative > 0.02 / 4.0 && relative < 0.02 * 4.0,
            "{relative} +- {sigma} against the paper's 0.02"
        );
    }

    #[test]
    fn the_peak_sits_in_the_middle_of_its_plateau_and_is_absent_without_light() {
        let angles = [70.0, 71.0, 72.0, 73.0, 74.0];
        assert_eq!(peak_of(&[0.1, 0.3, 0.3, 0.3, 0.2], &angles), (0.3, 72.0));
        assert_eq!(peak_of(&[0.1, 0.2, 0.4, 0.3, 0.2], &angles), (0.4, 72.0));
        let (peak, angle) = peak_of(&[0.0; 5], &angles);
        assert_eq!(peak, 0.0);
        assert!(angle.is_nan());
    }

    #[test]
    fn bad_requests_are_errors() {
        let options = GlossStudyOptions::default();
        assert_eq!(
            gloss_study(&[], &options, |_, _| {}),
            Err(StudyError::NoMaps)
        );
        let maps = vec![flat(16, 1e-6)];
        let fixed = GlossStudyOptions {
            lamp_radius: LampRadius::Fixed(-1.0),
            ..GlossStudyOptions::default()
        };
        assert!(gloss_study(&maps, &fixed, |_, _| {}).is_err());
        let mut absurd = GlossStudyOptions::default();
        absurd.config.lamp.theta = f64::NAN;
        assert!(gloss_study(&maps, &absurd, |_, _| {}).is_err());
        let masked = HeightMap::new(4, 4, 1e-6, 1e-6, vec![f64::NAN; 16]).unwrap();
        let error = gloss_study(&[masked], &options, |_, _| {}).unwrap_err();
        assert!(error.to_string().contains("map 1"), "{error}");
    }
}
