//! Speed against accuracy: every way gonio can answer "what is this map's gloss in this
//! geometry", timed and compared with a long full trace (docs/physics.md, "Where methods fail").
//!
//! The reference is the full model (every bounce, the map at its own step) traced with many rays.
//! Each point is one method at one setting: the tracer at several ray counts (a randomised lattice,
//! several seeds, so that its error is the root mean square over draws, not one lucky draw), the
//! bounce limit (1 = single scattering, 2, 3), the map decimated 2, 4 and 8 times, the receptor's
//! angular step, plain random lamp points against the deterministic lattice, one thread against
//! all, the single-bounce facet model at the map's Sdq, the flat surface's Fresnel value, and
//! `--model auto` at several precisions (whatever model it chose, timed whole).
//!
//! `time_s` is what one answer costs once the levelled map is in memory: the trace (the median
//! over seeds and repetitions) or the model's evaluation. What a method prepares once per map (the
//! heightfield, the decimated map, the slopes) is `prepare_s`, apart. Errors are relative to the
//! reference: `gloss_error` = |gloss - reference| / reference (root mean square over seeds) and
//! `indicatrix_error` the relative L2 distance over the viewing angles.

use super::model_choice::{answer_gloss, ModelAnswer, ModelChoice, ModelRequest, MIN_PRECISION};
use super::StudyError;
use crate::optics::facet_indicatrix;
use crate::surface::HeightMap;
use crate::trace::{trace, Heightfield, LampSampling, TraceConfig, TraceResult};
use serde::Serialize;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// What [`speed_accuracy`] measures.
#[derive(Debug, Clone, PartialEq)]
pub struct AccuracyOptions {
    /// Rays of the reference trace.
    pub reference_rays: usize,
    /// Ray counts of the tracer points (at least one).
    pub ray_counts: Vec<usize>,
    /// Rays of the points that vary another setting.
    pub setting_rays: usize,
    /// Independent draws per randomised point (at least 1).
    pub seeds: usize,
    /// Timed repetitions per draw (the median is kept; at least 1).
    pub repeat: usize,
    /// Decimation factors of the map.
    pub decimations: Vec<usize>,
    /// Bounce limits below the full model's.
    pub bounce_limits: Vec<u32>,
    /// Receptor angular steps, degrees, coarser than the reference's.
    pub receptor_steps_deg: Vec<f64>,
    /// Precisions asked of `--model auto` (each one point: the model it chose, its rays and time).
    pub auto_precisions: Vec<f64>,
}

impl Default for AccuracyOptions {
    fn default() -> Self {
        AccuracyOptions {
            reference_rays: 4_000_000,
            ray_counts: vec![1_000, 3_000, 10_000, 30_000, 100_000, 300_000, 1_000_000],
            setting_rays: 100_000,
            seeds: 4,
            repeat: 3,
            decimations: vec![2, 4, 8],
            bounce_limits: vec![1, 2, 3],
            receptor_steps_deg: vec![2.0, 5.0],
            auto_precisions: vec![0.1, 0.03, 0.01],
        }
    }
}

impl AccuracyOptions {
    /// Refuses settings that cannot give a chart (nothing to measure, zero repetitions, absurd
    /// sizes).
    pub fn validate(&self) -> Result<(), StudyError> {
        let bad = |message: String| Err(StudyError::InvalidParameter(message));
        let max = crate::trace::MAX_RAYS;
        if self.ray_counts.is_empty() {
            return bad("at least one ray count is needed".into());
        }
        for &rays in self
            .ray_counts
            .iter()
            .chain([&self.reference_rays, &self.setting_rays])
        {
            if rays == 0 || rays > max {
                return bad(format!(
                    "ray counts must be between 1 and {max}, not {rays}"
                ));
            }
        }
        if !(1..=64).contains(&self.seeds) || !(1..=64).contains(&self.repeat) {
            return bad("seeds and repetitions must be between 1 and 64".into());
        }
        if self.decimations.iter().any(|&f| !(2..=64).contains(&f)) {
            return bad("decimation factors must be between 2 and 64".into());
        }
        if self.bounce_limits.contains(&0) {
            return bad("bounce limits must be at least 1".into());
        }
        if self
            .receptor_steps_deg
            .iter()
            .any(|s| !(s.is_finite() && (0.01..=45.0).contains(s)))
        {
            return bad("receptor steps must be between 0.01 and 45 degrees".into());
        }
        if self
            .auto_precisions
            .iter()
            .any(|p| !(p.is_finite() && (MIN_PRECISION..=1.0).contains(p)))
        {
            return bad(format!(
                "auto precisions must be between {MIN_PRECISION} and 1"
            ));
        }
        Ok(())
    }
}

/// One measured point of the chart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracyPoint {
    /// `trace`, `single_scatter`, `bounce_limited`, `decimated`, `receptor_step`,
    /// `lamp_sampling`, `threads`, `facet_model`, `fresnel` or `auto`.
    pub method: String,
    /// The setting, in words (`10000 rays`, `limit 2`, `x4`, ...).
    pub setting: String,
    /// Rays traced per answer (0 for the analytic models).
    pub rays: u64,
    /// Draws the errors are taken over.
    pub draws: usize,
    /// Seconds per answer (median).
    pub time_s: f64,
    /// Seconds prepared once per map (heightfield, decimated map, slopes).
    pub prepare_s: f64,
    /// Gloss I(theta) (the mean over draws).
    pub gloss: f64,
    pub gloss_error: f64,
    pub indicatrix_error: f64,
    /// On the Pareto front of (time_s, gloss_error): no other point is both as fast and as
    /// accurate, and better in one.
    pub pareto: bool,
}

/// The reference every point is compared with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracyReference {
    pub rays: u64,
    pub gloss: f64,
    /// The reference's own Monte-Carlo standard error over its gloss: errors below it are noise
    /// of the reference, not of the point.
    pub relative_standard_error: f64,
    pub time_s: f64,
    pub view_angles_deg: Vec<f64>,
    pub indicatrix: Vec<f64>,
}

/// Where it was measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Machine {
    pub cpu: String,
    pub threads: usize,
}

impl Machine {
    /// This machine: the CPU model (Linux's /proc/cpuinfo, else the architecture) and the worker
    /// threads.
    pub fn this() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|text| {
                text.lines()
                    .find(|line| line.starts_with("model name"))
                    .and_then(|line| line.split(':').nth(1))
                    .map(|name| name.trim().to_owned())
            })
            .unwrap_or_else(|| std::env::consts::ARCH.to_owned());
        Machine {
            cpu,
            threads: rayon::current_num_threads(),
        }
    }
}

/// The whole chart's data.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracyReport {
    pub reference: AccuracyReference,
    pub machine: Machine,
    pub points: Vec<AccuracyPoint>,
}

/// The number of traces [`speed_accuracy`] runs (for a progress bar).
pub fn planned_traces(options: &AccuracyOptions) -> usize {
    let per_draw = options.seeds * options.repeat;
    1 + per_draw
        * (options.ray_counts.len()
            + options.bounce_limits.len()
            + options.decimations.len()
            + options.receptor_steps_deg.len()
            + 1)
        + options.repeat * (3 + options.auto_precisions.len())
}

/// Measures every method on `map` (levelled) for `config` (the full model: its bounce limit, lamp
/// and receptor) and marks the Pareto front. `on_trace` is called after each trace, with the number
/// done so far (see [`planned_traces`]); when it returns false the study stops with
/// [`StudyError::Cancelled`]. Results depend on `config.seed` and not on the threads, timings aside.
pub fn speed_accuracy(
    map: &HeightMap,
    config: &TraceConfig,
    options: &AccuracyOptions,
    on_trace: &mut dyn FnMut(usize) -> bool,
) -> Result<AccuracyReport, StudyError> {
    options.validate()?;
    config.validate()?;
    let mut done = 0usize;
    let mut tick = |on_trace: &mut dyn FnMut(usize) -> bool| {
        done += 1;
        if on_trace(done) {
            Ok(())
        } else {
            Err(StudyError::Cancelled)
        }
    };
    let (field, build_s) = timed(|| Heightfield::new(map, config.edges))?;
    let reference_config = TraceConfig {
        rays: options.reference_rays,
        // A stream of its own: no point shares the reference's draws.
        seed: config.seed.wrapping_add(0x5EED_0000_0000),
        ..config.clone()
    };
    let (reference, reference_s) = timed(|| trace(&field, &reference_config))?;
    tick(on_trace)?;
    // Also refuses a NaN gloss.
    if reference.gloss.is_nan() || reference.gloss <= 0.0 {
        return Err(StudyError::InvalidParameter(
            "the reference trace sends no light into the gloss cone: its relative errors are \
             undefined (is the receptor at the specular angle, and does the lamp reach the map?)"
                .into(),
        ));
    }
    let comparison = Comparison {
        reference: &reference,
    };
    let mut points = Vec::new();
    let randomised = |rays: usize| TraceConfig {
        rays,
        lamp: crate::trace::Lamp {
            sampling: match config.lamp.sampling {
                LampSampling::Fibonacci => LampSampling::Jittered,
                other => other,
            },
            ..config.lamp
        },
        ..config.clone()
    };
    let on_all_threads = |field: &Heightfield, trial: &TraceConfig| timed(|| trace(field, trial));
    let mut measure = |trial: &Trial<'_>,
                       run: &TraceRunner<'_>,
                       on_trace: &mut dyn FnMut(usize) -> bool|
     -> Result<AccuracyPoint, StudyError> {
        let mut results = Vec::with_capacity(trial.draws);
        let mut times = Vec::with_capacity(trial.draws * options.repeat);
        for draw in 0..trial.draws {
            let seeded = TraceConfig {
                seed: config.seed.wrapping_add(draw as u64),
                ..trial.config.clone()
            };
            let mut result = None;
            for _ in 0..options.repeat {
                let (traced, seconds) = run(trial.field, &seeded)?;
                times.push(seconds);
                result = Some(traced);
                tick(on_trace)?;
            }
            results.extend(result);
        }
        Ok(comparison.point(
            trial.method,
            trial.setting.clone(),
            &results,
            median(&mut times),
            trial.prepare_s,
        ))
    };

    // The decimated maps' heightfields, made (and timed) first: the trials borrow them.
    let mut coarse_fields = Vec::new();
    for &factor in &options.decimations {
        if map.nx() / factor < 2 || map.ny() / factor < 2 {
            continue;
        }
        let (coarse_field, prepare_s) = timed(|| -> Result<Heightfield, StudyError> {
            let coarse = map.decimate(factor)?;
            Ok(Heightfield::new(&coarse, config.edges)?)
        })?;
        coarse_fields.push((factor, coarse_field, prepare_s));
    }
    let on_map = |method: &'static str, setting: String, config: TraceConfig, draws: usize| Trial {
        method,
        setting,
        field: &field,
        prepare_s: build_s,
        config,
        draws,
    };
    let mut trials: Vec<Trial<'_>> = options
        .ray_counts
        .iter()
        .map(|&rays| {
            on_map(
                "trace",
                format!("{rays} rays"),
                randomised(rays),
                options.seeds,
            )
        })
        .collect();
    let base = randomised(options.setting_rays);
    for &limit in options
        .bounce_limits
        .iter()
        .filter(|&&b| b < config.max_bounces)
    {
        let method = if limit == 1 {
            "single_scatter"
        } else {
            "bounce_limited"
        };
        let trial = TraceConfig {
            max_bounces: limit,
            ..base.clone()
        };
        trials.push(on_map(
            method,
            format!("limit {limit}"),
            trial,
            options.seeds,
        ));
    }
    for (factor, coarse_field, prepare_s) in &coarse_fields {
        trials.push(Trial {
            method: "decimated",
            setting: format!("x{factor}"),
            field: coarse_field,
            prepare_s: *prepare_s,
            config: base.clone(),
            draws: options.seeds,
        });
    }
    for &step in &options.receptor_steps_deg {
        let trial = TraceConfig {
            receptor: crate::trace::Receptor {
                view_step: step.to_radians(),
                ..config.receptor.clone()
            },
            ..base.clone()
        };
        trials.push(on_map(
            "receptor_step",
            format!("{step} deg"),
            trial,
            options.seeds,
        ));
    }
    let random = TraceConfig {
        lamp: crate::trace::Lamp {
            sampling: LampSampling::Random,
            ..config.lamp
        },
        ..base.clone()
    };
    let rays = options.setting_rays;
    trials.push(on_map(
        "lamp_sampling",
        format!("random, {rays} rays"),
        random,
        options.seeds,
    ));
    // The deterministic lattice is one draw: its error is what it is at this count.
    let lattice = TraceConfig {
        rays,
        lamp: crate::trace::Lamp {
            sampling: LampSampling::Fibonacci,
            ..config.lamp
        },
        ..config.clone()
    };
    trials.push(on_map(
        "lamp_sampling",
        format!("lattice, {rays} rays"),
        lattice.clone(),
        1,
    ));
    for trial in &trials {
        points.push(measure(trial, &on_all_threads, on_trace)?);
    }
    // One thread against all: the same draws, so the same numbers; only the time differs.
    let threads = rayon::current_num_threads();
    for count in [1, threads.max(2)] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(count)
            .build()
            .map_err(|e| StudyError::InvalidParameter(format!("no thread pool: {e}")))?;
        let on_the_pool = |field: &Heightfield, trial: &TraceConfig| {
            pool.install(|| timed(|| trace(field, trial)))
        };
        let setting = format!("{count} thread{}", if count == 1 { "" } else { "s" });
        let trial = on_map("threads", setting, lattice.clone(), 1);
        points.push(measure(&trial, &on_the_pool, on_trace)?);
    }

    // The analytic models, timed over the same repetitions.
    let view_angles = reference.view_angles_deg.clone();
    let (slopes, slopes_s) = timed(|| crate::roughness::slopes(map))?;
    let alpha = slopes.sdq;
    let mut times = Vec::new();
    let mut facet = Vec::new();
    for _ in 0..options.repeat {
        let (values, seconds) = timed(|| {
            // A map without slopes is the mirror the facet model tends to.
            Ok::<_, StudyError>(if alpha > 1e-9 {
                facet_indicatrix(
                    config.lamp.theta,
                    alpha,
                    &config.material,
                    config.receptor.aperture,
                    &view_angles,
                )
            } else {
                flat_indicatrix(config, &view_angles)
            })
        })?;
        times.push(seconds);
        facet = values;
    }
    points.push(comparison.analytic(
        "facet_model",
        format!("alpha = Sdq = {alpha:.4}"),
        &facet,
        config.lamp.theta.to_degrees(),
        median(&mut times),
        slopes_s,
    ));
    let mut times = Vec::new();
    let mut flat = Vec::new();
    for _ in 0..options.repeat {
        let (values, seconds) =
            timed(|| Ok::<_, StudyError>(flat_indicatrix(config, &view_angles)))?;
        times.push(seconds);
        flat = values;
    }
    points.push(comparison.analytic(
        "fresnel",
        "flat surface".into(),
        &flat,
        config.lamp.theta.to_degrees(),
        median(&mut times),
        0.0,
    ));
    // No more model than the scene needs, at each precision: whatever auto chose, timed whole
    // (its pilot, its batches or its analytic answer) on the map's heightfield.
    for &precision in &options.auto_precisions {
        let request = ModelRequest {
            choice: ModelChoice::Auto,
            precision,
            ..ModelRequest::default()
        };
        let mut times = Vec::new();
        let mut answer = None;
        for _ in 0..options.repeat {
            let (answered, seconds) = timed(|| {
                answer_gloss(
                    map,
                    Some(&field),
                    config,
                    &request,
                    &AtomicBool::new(false),
                    &mut |_| {},
                )
            })?;
            times.push(seconds);
            answer = Some(answered);
            tick(on_trace)?;
        }
        if let Some(answer) = answer {
            points.push(comparison.auto(&answer, precision, median(&mut times)));
        }
    }
    mark_pareto(&mut points);
    Ok(AccuracyReport {
        reference: AccuracyReference {
            rays: reference.rays,
            gloss: reference.gloss,
            relative_standard_error: reference.gloss_standard_error / reference.gloss,
            time_s: reference_s,
            view_angles_deg: reference.view_angles_deg.clone(),
            indicatrix: reference.indicatrix.clone(),
        },
        machine: Machine::this(),
        points,
    })
}

/// The indicatrix of a flat surface: all the reflected light (Fresnel, Eq. 1) leaves along the
/// specular direction, so the cone around V(t) holds it when |t - theta| is within the aperture.
pub fn flat_indicatrix(config: &TraceConfig, view_angles_deg: &[f64]) -> Vec<f64> {
    let theta = config.lamp.theta;
    let reflectance = config
        .material
        .reflectance(theta.cos(), config.polarisation);
    super::model_choice::specular_cones(
        theta,
        config.receptor.aperture,
        view_angles_deg,
        reflectance,
    )
}

/// Traces one configuration on one heightfield and times it (on all threads, or on a pool).
type TraceRunner<'a> =
    dyn Fn(&Heightfield, &TraceConfig) -> Result<(TraceResult, f64), StudyError> + 'a;

/// One traced point to measure: a method at one setting, on a heightfield.
struct Trial<'f> {
    method: &'static str,
    setting: String,
    field: &'f Heightfield,
    prepare_s: f64,
    config: TraceConfig,
    /// Independent draws (seeds).
    draws: usize,
}

/// Compares results with the reference.
struct Comparison<'a> {
    reference: &'a TraceResult,
}

impl Comparison<'_> {
    /// A traced point: the errors over its draws (root mean square), their mean gloss.
    fn point(
        &self,
        method: &str,
        setting: String,
        results: &[TraceResult],
        time_s: f64,
        prepare_s: f64,
    ) -> AccuracyPoint {
        let count = results.len().max(1) as f64;
        let reference = self.reference;
        let gloss_error = (results
            .iter()
            .map(|r| ((r.gloss - reference.gloss) / reference.gloss).powi(2))
            .sum::<f64>()
            / count)
            .sqrt();
        let indicatrix_error = (results
            .iter()
            .map(|r| {
                relative_l2(
                    &resampled(
                        &r.view_angles_deg,
                        &r.indicatrix,
                        &reference.view_angles_deg,
                    ),
                    &reference.indicatrix,
                )
                .powi(2)
            })
            .sum::<f64>()
            / count)
            .sqrt();
        AccuracyPoint {
            method: method.into(),
            setting,
            rays: results.first().map(|r| r.rays).unwrap_or(0),
            draws: results.len(),
            time_s,
            prepare_s,
            gloss: results.iter().map(|r| r.gloss).sum::<f64>() / count,
            gloss_error,
            indicatrix_error,
            pareto: false,
        }
    }

    /// An analytic point: its indicatrix at the reference's angles, its gloss at theta.
    /// A point of `--model auto` at `precision`: its answer against the reference. Where auto adds
    /// the coherent part of Eq. 3 the geometric reference lacks it, and the error says so.
    fn auto(&self, answer: &ModelAnswer, precision: f64, time_s: f64) -> AccuracyPoint {
        let reference = self.reference;
        let indicatrix = resampled(
            &answer.view_angles_deg,
            &answer.indicatrix,
            &reference.view_angles_deg,
        );
        AccuracyPoint {
            method: "auto".into(),
            setting: format!(
                "precision {} %: {}",
                precision * 100.0,
                answer.model_used.name()
            ),
            rays: answer.rays,
            draws: 1,
            time_s,
            prepare_s: 0.0,
            gloss: answer.gloss,
            gloss_error: ((answer.gloss - reference.gloss) / reference.gloss).abs(),
            indicatrix_error: relative_l2(&indicatrix, &reference.indicatrix),
            pareto: false,
        }
    }

    fn analytic(
        &self,
        method: &str,
        setting: String,
        indicatrix: &[f64],
        theta_deg: f64,
        time_s: f64,
        prepare_s: f64,
    ) -> AccuracyPoint {
        let reference = self.reference;
        let gloss = interpolate(&reference.view_angles_deg, indicatrix, theta_deg);
        AccuracyPoint {
            method: method.into(),
            setting,
            rays: 0,
            draws: 1,
            time_s,
            prepare_s,
            gloss,
            gloss_error: ((gloss - reference.gloss) / reference.gloss).abs(),
            indicatrix_error: relative_l2(indicatrix, &reference.indicatrix),
            pareto: false,
        }
    }
}

/// sqrt(sum (a - b)^2 / sum b^2); 0 when both vanish.
pub fn relative_l2(values: &[f64], reference: &[f64]) -> f64 {
    let difference: f64 = values
        .iter()
        .zip(reference)
        .map(|(a, b)| (a - b) * (a - b))
        .sum();
    let norm: f64 = reference.iter().map(|b| b * b).sum();
    if norm > 0.0 {
        (difference / norm).sqrt()
    } else if difference > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// `values` at `angles`, linearly interpolated onto `targets` (the same vector when the angles
/// agree).
fn resampled(angles: &[f64], values: &[f64], targets: &[f64]) -> Vec<f64> {
    if angles == targets {
        return values.to_vec();
    }
    targets
        .iter()
        .map(|&t| interpolate(angles, values, t))
        .collect()
}

/// Linear interpolation of (angles, values) at `t` (angles increasing); the end values outside.
fn interpolate(angles: &[f64], values: &[f64], t: f64) -> f64 {
    match angles.iter().position(|&a| a >= t) {
        None => values.last().copied().unwrap_or(0.0),
        Some(0) => values.first().copied().unwrap_or(0.0),
        Some(k) => {
            let (a0, a1) = (angles[k - 1], angles[k]);
            let w = (t - a0) / (a1 - a0);
            values[k - 1] * (1.0 - w) + values[k] * w
        }
    }
}

/// Marks the points no other point beats in both time and gloss error.
pub fn mark_pareto(points: &mut [AccuracyPoint]) {
    let keys: Vec<(f64, f64)> = points.iter().map(|p| (p.time_s, p.gloss_error)).collect();
    for (k, point) in points.iter_mut().enumerate() {
        let (time, error) = keys[k];
        point.pareto = !keys
            .iter()
            .enumerate()
            .any(|(j, &(t, e))| j != k && t <= time && e <= error && (t < time || e < error));
    }
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    match values.len() {
        0 => 0.0,
        n if n % 2 == 1 => values[n / 2],
        n => 0.5 * (values[n / 2 - 1] + values[n / 2]),
    }
}

fn timed<T, E>(work: impl FnOnce() -> Result<T, E>) -> Result<(T, f64), StudyError>
where
    StudyError: From<E>,
{
    let started = Instant::now();
    let value = work()?;
    Ok((value, started.elapsed().as_secs_f64()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(time_s: f64, gloss_error: f64) -> AccuracyPoint {
        AccuracyPoint {
            method: "trace".into(),
            setting: String::new(),
            rays: 1,
            draws: 1,
            time_s,
            prepare_s: 0.0,
            gloss: 1.0,
            gloss_error,
            indicatrix_error: 0.0,
            pareto: false,
        }
    }

    #[test]
    fn the_front_holds_the_points_nothing_beats() {
        let mut points = vec![
            point(1.0, 0.1),
            point(2.0, 0.05),
            point(2.0, 0.2), // beaten by (1.0, 0.1)
            point(0.5, 0.5),
            point(3.0, 0.05), // beaten by (2.0, 0.05)
            point(1.0, 0.1),  // equal to the first: neither beats the other
        ];
        mark_pareto(&mut points);
        let front: Vec<bool> = points.iter().map(|p| p.pareto).collect();
        assert_eq!(front, [true, true, false, true, false, true]);
    }

    #[test]
    fn relative_l2_and_interpolation() {
        assert_eq!(relative_l2(&[1.0, 2.0], &[1.0, 2.0]), 0.0);
        assert!((relative_l2(&[0.0, 0.0], &[3.0, 4.0]) - 1.0).abs() < 1e-15);
        assert!((relative_l2(&[3.0, 4.0 * 1.1], &[3.0, 4.0]) - 0.4 / 5.0).abs() < 1e-12);
        assert_eq!(relative_l2(&[0.0], &[0.0]), 0.0);
        let angles = [0.0, 2.0, 4.0];
        let values = [0.0, 1.0, 3.0];
        assert_eq!(interpolate(&angles, &values, 1.0), 0.5);
        assert_eq!(interpolate(&angles, &values, 3.0), 2.0);
        assert_eq!(interpolate(&angles, &values, 9.0), 3.0);
        assert_eq!(
            resampled(&angles, &values, &[0.0, 1.0, 2.0]),
            vec![0.0, 0.5, 1.0]
        );
    }

    #[test]
    fn absurd_options_are_refused() {
        let good = AccuracyOptions::default();
        assert!(good.validate().is_ok());
        for bad in [
            AccuracyOptions {
                ray_counts: vec![],
                ..good.clone()
            },
            AccuracyOptions {
                seeds: 0,
                ..good.clone()
            },
            AccuracyOptions {
                repeat: 0,
                ..good.clone()
            },
            AccuracyOptions {
                reference_rays: 0,
                ..good.clone()
            },
            AccuracyOptions {
                decimations: vec![1],
                ..good.clone()
            },
            AccuracyOptions {
                receptor_steps_deg: vec![f64::NAN],
                ..good.clone()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }
}
