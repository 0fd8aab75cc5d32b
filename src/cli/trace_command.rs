//! `gonio trace FILE`: the virtual goniometer on a height map.

use super::goniometer_args::GoniometerArgs;
use super::input::{print_json, with_threads, InputOptions, LevelArg};
use crate::optics::{gloss_units_at, Material, Polarisation};
use crate::trace::warnings::trace_warnings;
use crate::trace::{
    trace, DiskReceptor, EdgeMode, Heightfield, Lamp, LampSampling, TraceConfig, TraceResult,
};
use serde::Serialize;
use std::path::PathBuf;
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
}

/// The JSON document of `gonio trace`.
#[derive(Debug, Clone, Serialize)]
pub struct TraceReport {
    pub file: String,
    pub synthetic: bool,
    pub theta_deg: f64,
    pub phi_deg: f64,
    pub lamp_radius_m: f64,
    pub rays: u64,
    pub reflectance: f64,
    pub lost_side: f64,
    pub trapped: f64,
    pub through_holes: f64,
    pub absorbed: f64,
    pub diffuse: f64,
    pub missed_fraction: f64,
    /// Of `missed_fraction`, the lamp rays that started below the map's mean plane.
    pub below_plane_fraction: f64,
    pub mean_bounces: f64,
    pub bounce_fractions: Vec<f64>,
    pub bounce_histogram: Vec<u64>,
    /// Angular gloss I(theta) at the aperture.
    pub gloss: f64,
    /// Monte-Carlo standard error of `gloss`.
    pub gloss_standard_error: f64,
    pub gloss_units: f64,
    pub gloss_standard: String,
    /// Fraction collected by the disk receptor at the specular position (when one is given).
    pub receptor: Option<f64>,
    pub indicatrix: Vec<[f64; 2]>,
    pub single_scatter_indicatrix: Vec<[f64; 2]>,
    pub lobe_in_plane_std_deg: f64,
    pub lobe_out_of_plane_std_deg: f64,
    pub build_s: f64,
    pub elapsed_s: f64,
    pub rays_per_second: f64,
    /// What did not go as a goniometer would (light below the plane, past the map), with what to
    /// change: sentences.
    pub warnings: Vec<String>,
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
    synthetic: bool,
    config: &TraceConfig,
    result: &TraceResult,
    build_s: f64,
    warnings: Vec<String>,
) -> TraceReport {
    let (gu, standard) = gloss_units_at(result.gloss, config.lamp.theta.to_degrees());
    TraceReport {
        file,
        synthetic,
        theta_deg: config.lamp.theta.to_degrees(),
        phi_deg: config.lamp.phi.to_degrees(),
        lamp_radius_m: config.lamp.radius,
        rays: result.rays,
        reflectance: result.reflectance,
        lost_side: result.lost_side,
        trapped: result.trapped,
        through_holes: result.through_holes,
        absorbed: result.absorbed,
        diffuse: result.diffuse,
        missed_fraction: result.missed_fraction,
        below_plane_fraction: result.below_plane_fraction,
        mean_bounces: result.mean_bounces,
        bounce_fractions: result.bounce_fractions.clone(),
        bounce_histogram: result.bounce_histogram.clone(),
        gloss: result.gloss,
        gloss_standard_error: result.gloss_standard_error,
        gloss_units: gu,
        gloss_standard: standard,
        receptor: result.receptor,
        indicatrix: result.indicatrix_points(),
        single_scatter_indicatrix: result.single_scatter_points(),
        lobe_in_plane_std_deg: result.lobe.in_plane_std_deg,
        lobe_out_of_plane_std_deg: result.lobe.out_of_plane_std_deg,
        build_s,
        elapsed_s: result.elapsed_s,
        rays_per_second: result.rays_per_second,
        warnings,
    }
}

pub fn run(args: &TraceArgs) -> anyhow::Result<()> {
    let map = args
        .input
        .load(&args.file)?
        .apply_levelling(args.level.into())?;
    let config = config_from_args(args, map.width(), map.height())?;
    let work = || -> anyhow::Result<TraceReport> {
        let started = Instant::now();
        let field = Heightfield::new(&map, config.edges)?;
        let build_s = started.elapsed().as_secs_f64();
        let result = trace(&field, &config)?;
        Ok(report(
            args.file.display().to_string(),
            map.metadata.synthetic,
            &config,
            &result,
            build_s,
            trace_warnings(&result, &config.lamp, &map),
        ))
    };
    let report = with_threads(args.threads, work)?;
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
        "  lamp {:.1} deg / {:.1} deg, radius {}, {} rays",
        report.theta_deg,
        report.phi_deg,
        crate::surface::format_length(report.lamp_radius_m),
        report.rays
    );
    println!(
        "  gloss I(theta) {:.5} ± {:.5}  = {:.1} GU ({})",
        report.gloss, report.gloss_standard_error, report.gloss_units, report.gloss_standard
    );
    if let Some(r) = report.receptor {
        println!("  disk receptor   {r:.5}");
    }
    println!(
        "  reflectance {:.5}  lost through side {:.5}  trapped {:.5}  through holes {:.5}  absorbed {:.5}",
        report.reflectance, report.lost_side, report.trapped, report.through_holes, report.absorbed
    );
    let fractions: Vec<String> = report
        .bounce_fractions
        .iter()
        .take(5)
        .map(|f| format!("{f:.4}"))
        .collect();
    println!(
        "  mean bounces {:.3}; escaped after 1, 2, 3...: {}",
        report.mean_bounces,
        fractions.join(" ")
    );
    println!(
        "  lobe width: {:.3} deg in plane, {:.3} deg out of plane",
        report.lobe_in_plane_std_deg, report.lobe_out_of_plane_std_deg
    );
    println!(
        "  traced in {:.3} s ({:.2} M rays/s), heightfield built in {:.1} ms",
        report.elapsed_s,
        report.rays_per_second / 1e6,
        report.build_s * 1e3
    );
    for warning in &report.warnings {
        println!("  warning: {warning}");
    }
    Ok(())
}
