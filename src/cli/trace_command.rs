//! `gonio trace FILE`: the virtual goniometer on a height map.

use super::goniometer_args::GoniometerArgs;
use super::input::{print_json, with_threads, InputOptions, LevelArg};
use super::measured_args::{MeasuredArgs, MeasuredReport};
use super::model_choice_args::ModelChoiceArgs;
use super::progress::progress_bar;
use crate::optics::{gloss_units_at, Polarisation};
use crate::study::model_choice::{
    answer_gloss, CoherentSplit, ModelAnswer, ModelChoice, ModelRequest,
};
use crate::study::run_config::{DiskReceptorConfig, InputConfig, RunConfig};
use crate::study::scene::Scene;
use crate::surface::HeightMap;
use crate::trace::warnings::trace_warnings;
use crate::trace::{EdgeMode, Heightfield, LampSampling, TraceConfig, TraceResult};
use anyhow::Context;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EdgeArg {
    Clip,
    Periodic,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PolarisationArg {
    Unpolarised,
    S,
    P,
}

/// `gonio trace`: the run's own arguments, and a run replayed or a scene traced.
#[derive(Debug, Clone, clap::Args)]
pub struct TraceCommandArgs {
    #[command(flatten)]
    pub run: TraceArgs,
    /// Replays a run: the JSON of an earlier `gonio trace --json` (its "config") or a bare
    /// configuration object. Flags given on the command line override its values.
    #[arg(long, value_name = "RUN.json", conflicts_with = "scene")]
    pub config: Option<PathBuf>,
    /// Traces every surface of a scene file saved by the app, with the scene's settings (flags
    /// given on the command line override them). No FILE then.
    #[arg(long, value_name = "SCENE.json")]
    pub scene: Option<PathBuf>,
    /// The ids of the arguments given on the command line (set after parsing), which override a
    /// replayed configuration or a scene.
    #[arg(skip)]
    pub given: Vec<String>,
}

#[derive(Debug, Clone, clap::Args)]
pub struct TraceArgs {
    /// Height map file.
    pub file: Option<PathBuf>,
    #[command(flatten)]
    pub goniometer: GoniometerArgs,
    #[command(flatten)]
    pub model: ModelChoiceArgs,
    /// Lamp disk radius, µm (default: a third of the map's smaller side, so the spot fits).
    #[arg(long)]
    pub lamp_radius_um: Option<f64>,
    /// Lamp distance from the map centre, µm.
    #[arg(long, default_value_t = 1000.0)]
    pub lamp_distance_um: f64,
    /// Half-angle of the lamp's angular spread, degrees (0: collimated).
    #[arg(long, default_value_t = 0.0)]
    pub lamp_spread_deg: f64,
    /// Disk receptor radius, µm (enables the paper's virtual receptor).
    #[arg(long)]
    pub receptor_radius_um: Option<f64>,
    /// Disk receptor distance, µm.
    #[arg(long, default_value_t = 1000.0)]
    pub receptor_distance_um: f64,
    /// Polarisation of the incident light.
    #[arg(long, value_enum, default_value_t = PolarisationArg::Unpolarised)]
    pub polarisation: PolarisationArg,
    /// Perfect mirror (R = 1) instead of Fresnel.
    #[arg(long)]
    pub mirror: bool,
    /// Albedo of the Lambertian bulk term for the light entering the paper.
    #[arg(long, default_value_t = 0.0)]
    pub diffuse_albedo: f64,
    /// Map edges: clip (the paper) or periodic.
    #[arg(long, value_enum, default_value_t = EdgeArg::Clip)]
    pub edges: EdgeArg,
    /// Stratified jitter of the lamp points (instead of the deterministic lattice).
    #[arg(long)]
    pub jitter: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Levelling before tracing.
    #[arg(long, value_enum, default_value_t = LevelArg::Plane)]
    pub level: LevelArg,
    /// JSON on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub input: InputOptions,
    #[command(flatten)]
    pub measured: MeasuredArgs,
}

/// The JSON document of `gonio trace`. The energy accounting and the lobe come from a trace:
/// they are null when an analytic model answered.
#[derive(Debug, Clone, Serialize)]
pub struct TraceReport {
    /// The file traced, or the surface's name (null for heights given as an array, in Python).
    pub file: Option<String>,
    /// The version of gonio that made the report.
    pub gonio_version: &'static str,
    /// SHA-256 of the file's bytes (null for a synthetic surface of a scene).
    pub input_sha256: Option<String>,
    /// Every input of the run (`gonio trace FILE --config` replays it).
    pub config: RunConfig,
    pub synthetic: bool,
    pub theta_deg: f64,
    pub phi_deg: f64,
    pub lamp_radius_m: f64,
    /// `trace`, `facet`, `fresnel` or `coherent_plus_trace`.
    pub model_used: &'static str,
    /// Why that model, in words.
    pub model_reason: String,
    /// The relative precision asked of `--model auto` (null for a model asked for by name).
    pub precision: Option<f64>,
    /// The relative precision reached: three standard errors over the gloss for a trace, the
    /// bound of its criteria for an analytic model auto chose (null when nothing bounds it).
    pub precision_reached: Option<f64>,
    /// Rays actually traced (0 for an analytic model).
    pub rays: u64,
    /// The bounce limit of auto's batches after the pilot.
    pub max_bounces_used: Option<u32>,
    pub wavelength_nm: f64,
    /// Rayleigh exponent g = (4 pi Sq cos theta / lambda)^2 of Eq. 3 for the levelled map.
    pub rayleigh_exponent: f64,
    /// Both parts of the Kirchhoff split (for `coherent_plus_trace`).
    pub coherent: Option<CoherentSplit>,
    pub reflectance: Option<f64>,
    pub lost_side: Option<f64>,
    pub trapped: Option<f64>,
    pub through_holes: Option<f64>,
    pub absorbed: Option<f64>,
    pub diffuse: Option<f64>,
    pub missed_fraction: Option<f64>,
    /// Of `missed_fraction`, the lamp rays that started below the map's mean plane.
    pub below_plane_fraction: Option<f64>,
    pub mean_bounces: Option<f64>,
    pub bounce_fractions: Vec<f64>,
    pub bounce_histogram: Vec<u64>,
    /// Angular gloss I(theta) at the aperture.
    pub gloss: f64,
    /// Monte-Carlo standard error of `gloss` (0 for an analytic model).
    pub gloss_standard_error: f64,
    pub gloss_units: f64,
    pub gloss_standard: String,
    /// Fraction collected by the disk receptor at the specular position (when one is given and
    /// the tracer ran).
    pub receptor: Option<f64>,
    pub indicatrix: Vec<[f64; 2]>,
    pub single_scatter_indicatrix: Vec<[f64; 2]>,
    pub lobe_in_plane_std_deg: Option<f64>,
    pub lobe_out_of_plane_std_deg: Option<f64>,
    /// Building the heightfield, seconds (null when the model needs none, or auto built it).
    pub build_s: Option<f64>,
    /// Tracing (all batches), seconds; 0 for an analytic model.
    pub elapsed_s: f64,
    pub rays_per_second: Option<f64>,
    /// What did not go as a goniometer would (light below the plane, past the map), with what to
    /// change: sentences.
    pub warnings: Vec<String>,
    /// The agreement with `--measured` (absent without it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub measured: Option<MeasuredReport>,
}

/// The run the command line asks for (before any replayed configuration).
pub fn run_config_from_args(args: &TraceArgs) -> RunConfig {
    let um = 1e-6;
    let goniometer = &args.goniometer;
    let model = &args.model;
    RunConfig {
        theta_deg: goniometer.theta,
        phi_deg: goniometer.phi,
        rays: goniometer.rays,
        lamp_radius_m: args.lamp_radius_um.map(|r| r * um),
        lamp_distance_m: args.lamp_distance_um * um,
        lamp_spread_deg: args.lamp_spread_deg,
        lamp_sampling: if args.jitter {
            LampSampling::Jittered
        } else {
            LampSampling::Fibonacci
        },
        jitter: args.jitter,
        aperture_deg: goniometer.aperture_deg,
        receptor: args.receptor_radius_um.map(|r| DiskReceptorConfig {
            radius_m: r * um,
            distance_m: args.receptor_distance_um * um,
        }),
        n: goniometer.n,
        k: goniometer.k,
        polarisation: match args.polarisation {
            PolarisationArg::Unpolarised => Polarisation::Unpolarised,
            PolarisationArg::S => Polarisation::S,
            PolarisationArg::P => Polarisation::P,
        },
        mirror: args.mirror,
        diffuse_albedo: args.diffuse_albedo,
        edges: match args.edges {
            EdgeArg::Clip => EdgeMode::Clip,
            EdgeArg::Periodic => EdgeMode::Periodic,
        },
        max_bounces: goniometer.max_bounces,
        roulette_threshold: TraceConfig::default().roulette_threshold,
        seed: goniometer.seed,
        level: args.level.into(),
        threads: args.threads,
        model: model.model.choice(),
        precision: model.precision,
        wavelength_nm: model.wavelength_nm,
        max_rays: model.max_rays,
        input: InputConfig {
            spacing_um: args.input.spacing_um.clone(),
            z_scale: args.input.z_scale,
            channel: args.input.channel.clone(),
        },
    }
}

/// The trace configuration from the command line, for a map of the given size.
pub fn config_from_args(
    args: &TraceArgs,
    width_m: f64,
    height_m: f64,
) -> anyhow::Result<TraceConfig> {
    Ok(run_config_from_args(args).trace_config(width_m, height_m)?)
}

/// The arguments of `gonio trace` that set a value of [`RunConfig`] and override a replayed
/// configuration or a scene when given (clap's ids: the field names). [`overridden`] handles each;
/// a test checks that the list is every argument of the command.
#[cfg(test)]
const OVERRIDING_ARGUMENTS: [&str; 36] = [
    "theta",
    "phi",
    "rays",
    "aperture_deg",
    "n",
    "k",
    "max_bounces",
    "seed",
    "model",
    "precision",
    "wavelength_nm",
    "max_rays",
    "lamp_radius_um",
    "lamp_distance_um",
    "lamp_spread_deg",
    "receptor_radius_um",
    "receptor_distance_um",
    "polarisation",
    "mirror",
    "diffuse_albedo",
    "edges",
    "jitter",
    "threads",
    "level",
    "spacing_um",
    "z_scale",
    "channel",
    // Not part of a run: how its result is shown, what is run, and what it is compared with.
    "json",
    "file",
    "measured",
    "measured_column",
    "measured_angle_column",
    "measured_incidence_column",
    "measured_angle_unit",
    "measured_angle_from",
    "measured_unsigned",
];

/// `base` (a replayed configuration or a scene's) with the values of the arguments `given` on the
/// command line taken from `command_line`.
fn overridden(
    base: RunConfig,
    command_line: &RunConfig,
    args: &TraceArgs,
    given: &[String],
) -> RunConfig {
    let given = |id: &str| given.iter().any(|g| g == id);
    let mut run = base;
    macro_rules! take {
        ($id:literal => $($field:ident).+) => {
            if given($id) {
                run.$($field).+ = command_line.$($field).+.clone();
            }
        };
    }
    take!("theta" => theta_deg);
    take!("phi" => phi_deg);
    take!("rays" => rays);
    take!("aperture_deg" => aperture_deg);
    take!("n" => n);
    take!("k" => k);
    take!("max_bounces" => max_bounces);
    take!("seed" => seed);
    take!("model" => model);
    take!("precision" => precision);
    take!("wavelength_nm" => wavelength_nm);
    take!("max_rays" => max_rays);
    take!("lamp_radius_um" => lamp_radius_m);
    take!("lamp_distance_um" => lamp_distance_m);
    take!("lamp_spread_deg" => lamp_spread_deg);
    take!("receptor_radius_um" => receptor);
    take!("polarisation" => polarisation);
    take!("mirror" => mirror);
    take!("diffuse_albedo" => diffuse_albedo);
    take!("edges" => edges);
    take!("level" => level);
    take!("threads" => threads);
    take!("spacing_um" => input.spacing_um);
    take!("z_scale" => input.z_scale);
    take!("channel" => input.channel);
    if given("jitter") {
        run.jitter = true;
        run.lamp_sampling = LampSampling::Jittered;
    }
    if given("receptor_distance_um") {
        if let Some(disk) = run.receptor.as_mut() {
            disk.distance_m = args.receptor_distance_um * 1e-6;
        }
    }
    run
}

/// SHA-256 of a file's bytes, lower-case hex.
pub fn file_sha256(path: &Path) -> anyhow::Result<String> {
    use sha2::{Digest, Sha256};
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    Ok(Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

#[allow(clippy::too_many_arguments)]
fn report(
    file: Option<String>,
    input_sha256: Option<String>,
    run: &RunConfig,
    map: &HeightMap,
    config: &TraceConfig,
    request: &ModelRequest,
    answer: &ModelAnswer,
    build_s: Option<f64>,
) -> TraceReport {
    let (gu, standard) = gloss_units_at(answer.gloss, config.lamp.theta.to_degrees());
    let traced = answer.trace.as_ref();
    let of_trace = |value: fn(&TraceResult) -> f64| traced.map(value);
    let pairs = |values: &[f64]| -> Vec<[f64; 2]> {
        answer
            .view_angles_deg
            .iter()
            .zip(values)
            .map(|(&t, &v)| [t, v])
            .collect()
    };
    TraceReport {
        file,
        gonio_version: env!("CARGO_PKG_VERSION"),
        input_sha256,
        config: RunConfig {
            lamp_radius_m: Some(config.lamp.radius),
            ..run.clone()
        },
        synthetic: map.metadata.synthetic,
        theta_deg: config.lamp.theta.to_degrees(),
        phi_deg: config.lamp.phi.to_degrees(),
        lamp_radius_m: config.lamp.radius,
        model_used: answer.model_used.name(),
        model_reason: answer.model_reason.clone(),
        precision: (request.choice == ModelChoice::Auto).then_some(request.precision),
        precision_reached: answer.precision_reached,
        rays: answer.rays,
        max_bounces_used: answer.max_bounces,
        wavelength_nm: request.wavelength_m * 1e9,
        rayleigh_exponent: answer.facts.rayleigh_exponent,
        coherent: answer.coherent,
        reflectance: of_trace(|t| t.reflectance),
        lost_side: of_trace(|t| t.lost_side),
        trapped: of_trace(|t| t.trapped),
        through_holes: of_trace(|t| t.through_holes),
        absorbed: of_trace(|t| t.absorbed),
        diffuse: of_trace(|t| t.diffuse),
        missed_fraction: of_trace(|t| t.missed_fraction),
        below_plane_fraction: of_trace(|t| t.below_plane_fraction),
        mean_bounces: of_trace(|t| t.mean_bounces),
        bounce_fractions: traced
            .map(|t| t.bounce_fractions.clone())
            .unwrap_or_default(),
        bounce_histogram: traced
            .map(|t| t.bounce_histogram.clone())
            .unwrap_or_default(),
        gloss: answer.gloss,
        gloss_standard_error: answer.gloss_standard_error,
        gloss_units: gu,
        gloss_standard: standard,
        receptor: traced.and_then(|t| t.receptor),
        indicatrix: pairs(&answer.indicatrix),
        single_scatter_indicatrix: traced
            .map(|t| t.single_scatter_points())
            .unwrap_or_default(),
        lobe_in_plane_std_deg: of_trace(|t| t.lobe.in_plane_std_deg),
        lobe_out_of_plane_std_deg: of_trace(|t| t.lobe.out_of_plane_std_deg),
        build_s,
        elapsed_s: traced.map_or(0.0, |t| t.elapsed_s),
        rays_per_second: of_trace(|t| t.rays_per_second),
        warnings: traced
            .map(|t| trace_warnings(t, &config.lamp, map))
            .unwrap_or_default(),
        measured: None,
    }
}

/// Traces a levelled map as `run` asks and reports it as `gonio trace --json` does; with
/// `show_progress`, a bar on stderr when it is a terminal.
pub fn trace_report(
    file: Option<String>,
    input_sha256: Option<String>,
    map: &HeightMap,
    run: &RunConfig,
    show_progress: bool,
) -> anyhow::Result<TraceReport> {
    let config = run.trace_config(map.width(), map.height())?;
    let request = run.model_request()?;
    let bar = progress_bar(
        run.rays as u64,
        &format!("tracing {}", file.as_deref().unwrap_or("heights")),
    );
    if !show_progress {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let work = || -> anyhow::Result<TraceReport> {
        // The tracer asked for by name gets its heightfield here, timed; auto builds one only
        // when it traces.
        let (field, build_s) = if request.choice == ModelChoice::Trace {
            let started = Instant::now();
            let field = Heightfield::new(map, config.edges)?;
            (Some(field), Some(started.elapsed().as_secs_f64()))
        } else {
            (None, None)
        };
        let answer = answer_gloss(
            map,
            field.as_ref(),
            &config,
            &request,
            &AtomicBool::new(false),
            &mut |progress| {
                bar.set_length(progress.planned_rays.max(progress.rays));
                bar.set_position(progress.rays);
            },
        )?;
        Ok(report(
            file.clone(),
            input_sha256.clone(),
            run,
            map,
            &config,
            &request,
            &answer,
            build_s,
        ))
    };
    let report = with_threads(run.threads, work);
    bar.finish_and_clear();
    report
}

/// The input options of a run, for the reader.
fn input_options(run: &RunConfig) -> InputOptions {
    InputOptions {
        spacing_um: run.input.spacing_um.clone(),
        z_scale: run.input.z_scale,
        channel: run.input.channel.clone(),
    }
}

pub fn run(args: &TraceCommandArgs) -> anyhow::Result<()> {
    if let Some(scene) = &args.scene {
        if args.run.file.is_some() {
            anyhow::bail!("--scene traces the scene's own surfaces: give no FILE with it");
        }
        if args.run.measured.measured.is_some() {
            anyhow::bail!(
                "--measured compares the trace of one map: give it with FILE, not --scene"
            );
        }
        return run_scene(args, scene);
    }
    let file = args
        .run
        .file
        .as_ref()
        .context("gonio trace needs a height map FILE (or --scene SCENE.json)")?;
    let command_line = run_config_from_args(&args.run);
    let mut replayed_sha256 = None;
    let run = match &args.config {
        None => command_line,
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            let base = RunConfig::from_json(&text)
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            replayed_sha256 = serde_json::from_str::<serde_json::Value>(&text)
                .ok()
                .and_then(|v| v.get("input_sha256")?.as_str().map(str::to_owned));
            overridden(base, &command_line, &args.run, &args.given)
        }
    };
    let measured = args.run.measured.load(run.theta_deg)?;
    let sha256 = file_sha256(file)?;
    let map = input_options(&run).load(file)?.into_levelled(run.level)?;
    let mut report = trace_report(
        Some(file.display().to_string()),
        Some(sha256.clone()),
        &map,
        &run,
        true,
    )?;
    if let Some(expected) = replayed_sha256.filter(|expected| *expected != sha256) {
        report.warnings.push(format!(
            "the file's SHA-256 ({sha256}) is not the replayed run's ({expected}): the heights \
             are not the ones that run traced"
        ));
    }
    report.measured = measured.map(|curve| curve.compare(&report.indicatrix));
    if let Some(reason) = report
        .measured
        .as_ref()
        .and_then(|m| m.not_compared.as_ref())
    {
        report
            .warnings
            .push(format!("the measured curve was not compared: {reason}"));
    }
    if args.run.json {
        return print_json(&report);
    }
    print_report(&report);
    Ok(())
}

/// `--scene`: every surface of an app scene, each traced with the scene's settings; a surface
/// that cannot be read is reported and the others go on.
fn run_scene(args: &TraceCommandArgs, path: &Path) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let scene: Scene = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a gonio scene", path.display()))?;
    if scene.surfaces.is_empty() {
        anyhow::bail!("{} has no surfaces", path.display());
    }
    let command_line = run_config_from_args(&args.run);
    let run = overridden(
        RunConfig::from_scene(&scene),
        &command_line,
        &args.run,
        &args.given,
    );
    let folder = path.parent().unwrap_or(Path::new("."));
    let mut reports = Vec::new();
    let mut failed = 0;
    for entry in &scene.surfaces {
        let source = entry.source.resolved_against(folder);
        let label = match source.path() {
            Some(file) => file.display().to_string(),
            None => source.label(),
        };
        let traced = (|| -> anyhow::Result<TraceReport> {
            let sha256 = source.path().map(file_sha256).transpose()?;
            let map = source
                .load_map()
                .map_err(anyhow::Error::msg)?
                .into_levelled(run.level)?;
            trace_report(Some(label.clone()), sha256, &map, &run, true)
        })();
        match traced {
            Ok(report) => reports.push(report),
            Err(error) => {
                failed += 1;
                eprintln!("gonio: {label}: {error:#}");
            }
        }
    }
    if args.run.json {
        print_json(&reports)?;
    } else {
        for report in &reports {
            print_report(report);
        }
    }
    if failed > 0 {
        anyhow::bail!(
            "{failed} of {} surfaces could not be traced",
            scene.surfaces.len()
        );
    }
    Ok(())
}

/// The human table of a trace.
fn print_report(report: &TraceReport) {
    println!(
        "{}{}",
        report.file.as_deref().unwrap_or("heights"),
        if report.synthetic {
            "  (synthetic)"
        } else {
            ""
        }
    );
    println!(
        "  lamp {:.1} deg / {:.1} deg, radius {}",
        report.theta_deg,
        report.phi_deg,
        crate::surface::format_length(report.lamp_radius_m),
    );
    println!("  model {}: {}", report.model_used, report.model_reason);
    println!(
        "  gloss I(theta) {:.5} ± {:.5}  = {:.1} GU ({})",
        report.gloss, report.gloss_standard_error, report.gloss_units, report.gloss_standard
    );
    if let Some(split) = &report.coherent {
        println!(
            "  coherent part R_F exp(-g) {:.5} (exp(-g) = {:.4}) + incoherent rest {:.5}",
            split.coherent_gloss, split.coherent_fraction, split.incoherent_gloss
        );
    }
    if let Some(r) = report.receptor {
        println!("  disk receptor   {r:.5}");
    }
    if let (Some(reflectance), Some(side), Some(trapped), Some(holes), Some(absorbed)) = (
        report.reflectance,
        report.lost_side,
        report.trapped,
        report.through_holes,
        report.absorbed,
    ) {
        println!(
            "  reflectance {reflectance:.5}  lost through side {side:.5}  trapped {trapped:.5}  through holes {holes:.5}  absorbed {absorbed:.5}"
        );
        let fractions: Vec<String> = report
            .bounce_fractions
            .iter()
            .take(5)
            .map(|f| format!("{f:.4}"))
            .collect();
        println!(
            "  mean bounces {:.3}; escaped after 1, 2, 3...: {}",
            report.mean_bounces.unwrap_or(0.0),
            fractions.join(" ")
        );
        println!(
            "  lobe width: {:.3} deg in plane, {:.3} deg out of plane",
            report.lobe_in_plane_std_deg.unwrap_or(0.0),
            report.lobe_out_of_plane_std_deg.unwrap_or(0.0)
        );
        println!(
            "  traced {} rays in {:.3} s ({:.2} M rays/s){}",
            report.rays,
            report.elapsed_s,
            report.rays_per_second.unwrap_or(0.0) / 1e6,
            report
                .build_s
                .map(|s| format!(", heightfield built in {:.1} ms", s * 1e3))
                .unwrap_or_default()
        );
    }
    if let Some(measured) = &report.measured {
        measured.print();
    }
    for warning in &report.warnings {
        println!("  warning: {warning}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{Args, CommandFactory};

    #[test]
    fn every_argument_of_a_run_overrides_a_replayed_configuration() {
        let command = TraceCommandArgs::augment_args(clap::Command::new("trace"));
        let ids: Vec<String> = command
            .get_arguments()
            .map(|a| a.get_id().to_string())
            .filter(|id| !["config", "scene", "help"].contains(&id.as_str()))
            .collect();
        for id in &ids {
            assert!(
                OVERRIDING_ARGUMENTS.contains(&id.as_str()),
                "--{id} is neither an input of RunConfig nor listed as outside it"
            );
        }
        for id in OVERRIDING_ARGUMENTS {
            assert!(
                ids.iter().any(|i| i == id),
                "{id} is no argument of gonio trace"
            );
        }
    }

    #[test]
    fn given_flags_replace_the_replayed_values_and_nothing_else() {
        let parse = |words: &[&str]| {
            let cli = crate::cli::parse_from(words.iter().copied()).unwrap();
            match cli.command {
                Some(crate::cli::Command::Trace(args)) => args,
                _ => panic!("not a trace"),
            }
        };
        let base = RunConfig {
            theta_deg: 60.0,
            rays: 1234,
            seed: 9,
            receptor: Some(DiskReceptorConfig {
                radius_m: 2e-5,
                distance_m: 1e-3,
            }),
            ..RunConfig::default()
        };
        let args = parse(&[
            "gonio",
            "trace",
            "m.x3p",
            "--rays",
            "500",
            "--receptor-distance-um",
            "800",
            "--jitter",
        ]);
        assert!(args.given.contains(&"rays".to_owned()), "{:?}", args.given);
        assert!(
            !args.given.contains(&"theta".to_owned()),
            "defaults are not given"
        );
        let command_line = run_config_from_args(&args.run);
        let run = overridden(base.clone(), &command_line, &args.run, &args.given);
        assert_eq!(run.rays, 500);
        assert_eq!(
            run.theta_deg, 60.0,
            "a default does not override the replayed value"
        );
        assert_eq!(run.seed, 9);
        assert_eq!(run.receptor.unwrap().distance_m, 800.0 * 1e-6);
        assert_eq!(run.receptor.unwrap().radius_m, 2e-5);
        assert_eq!(run.sampling(), LampSampling::Jittered);
        // With nothing given, the replayed configuration stands as it is.
        let args = parse(&["gonio", "trace", "m.x3p"]);
        let run = overridden(
            base.clone(),
            &run_config_from_args(&args.run),
            &args.run,
            &args.given,
        );
        assert_eq!(run, base);
        let _ = crate::cli::Cli::command();
    }

    #[test]
    fn a_runs_command_line_gives_back_the_run() {
        let run = RunConfig {
            theta_deg: 61.25,
            phi_deg: 10.0,
            rays: 77_777,
            lamp_radius_m: Some(12.5 * 1e-6),
            lamp_spread_deg: 0.5,
            receptor: Some(DiskReceptorConfig {
                // Lengths as the app and the command line make them, from µm.
                radius_m: 25.0 * 1e-6,
                distance_m: 1e-3,
            }),
            polarisation: Polarisation::P,
            edges: EdgeMode::Periodic,
            level: crate::surface::Levelling::None,
            model: crate::study::model_choice::ModelChoice::Auto,
            precision: 0.03,
            max_bounces: 7,
            seed: 5,
            jitter: true,
            lamp_sampling: LampSampling::Jittered,
            ..RunConfig::default()
        };
        let mut words = vec!["gonio".to_owned(), "trace".to_owned(), "m.x3p".to_owned()];
        words.extend(run.command_line_arguments());
        let cli = crate::cli::parse_from(words.iter().map(String::as_str)).unwrap();
        let Some(crate::cli::Command::Trace(args)) = cli.command else {
            panic!("not a trace");
        };
        assert_eq!(run_config_from_args(&args.run), run);
    }

    /// Splits a command as a POSIX shell would for the words [`shell_quote`] writes.
    fn shell_words(line: &str) -> Vec<String> {
        let mut words = Vec::new();
        let mut word = String::new();
        let mut quoted = false;
        let mut in_word = false;
        let mut chars = line.chars();
        while let Some(c) = chars.next() {
            match c {
                '\\' if !quoted => {
                    word.extend(chars.next());
                    in_word = true;
                }
                '\'' => {
                    quoted = !quoted;
                    in_word = true;
                }
                ' ' if !quoted => {
                    if in_word {
                        words.push(std::mem::take(&mut word));
                    }
                    in_word = false;
                }
                _ => {
                    word.push(c);
                    in_word = true;
                }
            }
        }
        if in_word {
            words.push(word);
        }
        words
    }

    #[test]
    fn the_apps_command_lines_run_the_scenes_settings() {
        use crate::study::scene::{Scene, SurfaceEntry, SurfaceSource, PALETTE};
        let mut scene = Scene {
            lamp_theta_deg: 62.5,
            lamp_radius_um: 12.3,
            receptor_radius_um: 7.0,
            aperture_deg: 0.9,
            rays: 123_456,
            index_n: 1.567,
            model: crate::study::model_choice::ModelChoice::Auto,
            precision: 0.02,
            polarisation: Polarisation::S,
            ..Scene::default()
        };
        scene.surfaces.push(SurfaceEntry::new(
            SurfaceSource::File("my maps/it's a map.x3p".into()),
            PALETTE[1],
        ));
        scene.surfaces.push(SurfaceEntry::new(
            SurfaceSource::FileChannel {
                path: "afm.nid".into(),
                channel: 2,
            },
            PALETTE[2],
        ));
        let lines = scene.command_lines();
        assert_eq!(lines.len(), 3);
        let expected = RunConfig::from_scene(&scene);
        for (line, expected_file) in
            lines
                .iter()
                .zip([None, Some("my maps/it's a map.x3p"), Some("afm.nid")])
        {
            let trace = line.rsplit(" && ").next().unwrap();
            let words = shell_words(trace);
            let cli = crate::cli::parse_from(&words).unwrap_or_else(|e| panic!("{line}: {e}"));
            let Some(crate::cli::Command::Trace(args)) = cli.command else {
                panic!("not a trace: {line}");
            };
            if let Some(file) = expected_file {
                assert_eq!(args.run.file.as_deref(), Some(Path::new(file)));
            }
            let mut run = run_config_from_args(&args.run);
            if expected_file == Some("afm.nid") {
                assert_eq!(run.input.channel.as_deref(), Some("2"));
                run.input.channel = None;
            }
            assert_eq!(run, expected, "{line}");
        }
        // The synthetic grade is written first, by gonio synth.
        let synth = shell_words(lines[0].split(" && ").next().unwrap());
        let cli = crate::cli::parse_from(&synth).unwrap();
        assert!(
            matches!(cli.command, Some(crate::cli::Command::Synth(_))),
            "{}",
            lines[0]
        );
    }
}
