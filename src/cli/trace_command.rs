//! `gonio trace FILE`: the virtual goniometer on a height map.

use super::goniometer_args::GoniometerArgs;
use super::input::{print_json, with_threads, InputOptions, LevelArg};
use super::measured_args::{MeasuredArgs, MeasuredReport};
use super::model_choice_args::ModelChoiceArgs;
use crate::optics::{gloss_units_at, Material, Polarisation};
use crate::study::model_choice::{
    answer_gloss, CoherentSplit, ModelAnswer, ModelChoice, ModelRequest,
};
use crate::surface::HeightMap;
use crate::trace::warnings::trace_warnings;
use crate::trace::{
    DiskReceptor, EdgeMode, Heightfield, Lamp, LampSampling, TraceConfig, TraceResult,
};
use serde::Serialize;
use std::path::PathBuf;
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

#[derive(Debug, Clone, clap::Args)]
pub struct TraceArgs {
    /// Height map file.
    pub file: PathBuf,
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
    pub file: String,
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

/// The trace configuration from the command line, for a map of the given size.
pub fn config_from_args(
    args: &TraceArgs,
    width_m: f64,
    height_m: f64,
) -> anyhow::Result<TraceConfig> {
    let um = 1e-6;
    let goniometer = &args.goniometer;
    let material = if args.mirror {
        Material::perfect_mirror()
    } else {
        goniometer.material()?
    };
    let mut config = goniometer.config(material);
    config.lamp.radius = args
        .lamp_radius_um
        .map(|r| r * um)
        .unwrap_or_else(|| Lamp::radius_fitting(width_m, height_m, config.lamp.theta));
    config.lamp.distance = args.lamp_distance_um * um;
    config.lamp.spread = args.lamp_spread_deg.to_radians();
    config.lamp.sampling = if args.jitter {
        LampSampling::Jittered
    } else {
        LampSampling::Fibonacci
    };
    config.receptor.disk = args.receptor_radius_um.map(|r| DiskReceptor {
        radius: r * um,
        distance: args.receptor_distance_um * um,
        position: None,
    });
    config.receptor.hemisphere = None;
    config.polarisation = match args.polarisation {
        PolarisationArg::Unpolarised => Polarisation::Unpolarised,
        PolarisationArg::S => Polarisation::S,
        PolarisationArg::P => Polarisation::P,
    };
    config.diffuse_albedo = args.diffuse_albedo;
    config.edges = match args.edges {
        EdgeArg::Clip => EdgeMode::Clip,
        EdgeArg::Periodic => EdgeMode::Periodic,
    };
    Ok(config)
}

fn report(
    file: String,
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

pub fn run(args: &TraceArgs) -> anyhow::Result<()> {
    let map = args
        .input
        .load(&args.file)?
        .apply_levelling(args.level.into())?;
    let config = config_from_args(args, map.width(), map.height())?;
    let request = args.model.request()?;
    let work = || -> anyhow::Result<TraceReport> {
        // The tracer asked for by name gets its heightfield here, timed; auto builds one only
        // when it traces.
        let (field, build_s) = if request.choice == ModelChoice::Trace {
            let started = Instant::now();
            let field = Heightfield::new(&map, config.edges)?;
            (Some(field), Some(started.elapsed().as_secs_f64()))
        } else {
            (None, None)
        };
        let answer = answer_gloss(
            &map,
            field.as_ref(),
            &config,
            &request,
            &AtomicBool::new(false),
            &mut |_| {},
        )?;
        Ok(report(
            args.file.display().to_string(),
            &map,
            &config,
            &request,
            &answer,
            build_s,
        ))
    };
    let mut report = with_threads(args.threads, work)?;
    report.measured = args
        .measured
        .compare(&report.indicatrix, report.theta_deg)?;
    if args.json {
        return print_json(&report);
    }
    println!(
        "{}{}",
        report.file,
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
    Ok(())
}
