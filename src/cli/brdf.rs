//! `gonio brdf FILE --theta LIST [--phi LIST] --out FILE.csv`: the traced BRDF of a map at every
//! lamp direction of the lists (study::brdf), written as CSV or in the ASTM E1392 layout
//! (study::brdf_file), atomically.

use super::input::{with_threads, InputOptions, LevelArg};
use super::progress::progress_bar;
use super::trace_command::EdgeArg;
use crate::optics::{ComplexIndex, Material};
use crate::study::brdf::{trace_brdf, DEFAULT_BRDF_TRACES};
use crate::study::brdf_file::{brdf_bytes, BrdfFormat};
use crate::trace::{EdgeMode, Heightfield, HemisphereBins, Lamp, TraceConfig};
use anyhow::Context;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BrdfFormatArg {
    Csv,
    Astm,
}

#[derive(Debug, Clone, clap::Args)]
pub struct BrdfArgs {
    /// Height map file.
    pub file: PathBuf,
    /// Lamp polar angles from the normal, degrees, comma-separated (e.g. 20,45,60,75).
    #[arg(long, value_delimiter = ',', required = true, num_args = 1.., value_name = "LIST")]
    pub theta: Vec<f64>,
    /// Lamp azimuths from +x towards +y, degrees, comma-separated: every theta is traced at
    /// every phi.
    #[arg(long, value_delimiter = ',', default_value = "0", num_args = 1.., value_name = "LIST")]
    pub phi: Vec<f64>,
    /// Lamp rays per incidence, over all its independent traces.
    #[arg(long, default_value_t = 400_000)]
    pub rays: usize,
    /// Independent jittered traces per incidence; the standard error is the spread of their
    /// means (at least 2).
    #[arg(long, default_value_t = DEFAULT_BRDF_TRACES)]
    pub traces: usize,
    /// Output file.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Output layout: gonio's CSV (degrees, solid angle and standard error per bin) or the ASTM
    /// E1392 style (radians, BRDF only).
    #[arg(long, value_enum, default_value_t = BrdfFormatArg::Csv)]
    pub format: BrdfFormatArg,
    /// Bands of the exit hemisphere, uniform in cos(theta_o).
    #[arg(long, default_value_t = 45)]
    pub polar_bins: usize,
    /// Azimuth sectors of the exit hemisphere (odd: a sector is centred on the forward plane
    /// phi + 180 of a lamp at phi = 0).
    #[arg(long, default_value_t = 45)]
    pub azimuth_bins: usize,
    /// Refractive index n.
    #[arg(long, default_value_t = 1.5)]
    pub n: f64,
    /// Extinction coefficient k.
    #[arg(long, default_value_t = 0.0)]
    pub k: f64,
    /// Perfect mirror (R = 1) instead of Fresnel.
    #[arg(long)]
    pub mirror: bool,
    /// Albedo of the Lambertian bulk term for the light entering the paper.
    #[arg(long, default_value_t = 0.0)]
    pub diffuse_albedo: f64,
    /// Bounce limit.
    #[arg(long, default_value_t = 100)]
    pub max_bounces: u32,
    /// Seed of the traces (each incidence's traces draw their seeds from it).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Lamp disk radius, µm (default: per incidence, the largest whose spot fits the map).
    #[arg(long)]
    pub lamp_radius_um: Option<f64>,
    /// Lamp distance from the map centre, µm.
    #[arg(long, default_value_t = 1000.0)]
    pub lamp_distance_um: f64,
    /// Map edges: clip (the paper) or periodic.
    #[arg(long, value_enum, default_value_t = EdgeArg::Clip)]
    pub edges: EdgeArg,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Levelling before tracing.
    #[arg(long, value_enum, default_value_t = LevelArg::Plane)]
    pub level: LevelArg,
    #[command(flatten)]
    pub input: InputOptions,
}

/// One trace configuration per (theta, phi) of the lists, theta varying fastest within each phi.
fn configs(args: &BrdfArgs, width_m: f64, height_m: f64) -> anyhow::Result<Vec<TraceConfig>> {
    let material = if args.mirror {
        Material::perfect_mirror()
    } else {
        Material::from_index(ComplexIndex::new(args.n, args.k))?
    };
    let edges = match args.edges {
        EdgeArg::Clip => EdgeMode::Clip,
        EdgeArg::Periodic => EdgeMode::Periodic,
    };
    let mut configs = Vec::new();
    for &phi in &args.phi {
        for &theta in &args.theta {
            let mut config = TraceConfig::goniometer(
                theta,
                phi,
                2.0,
                args.rays,
                material,
                args.max_bounces,
                args.seed,
            );
            config.lamp.radius = args
                .lamp_radius_um
                .map(|r| r * 1e-6)
                .unwrap_or_else(|| Lamp::radius_fitting(width_m, height_m, config.lamp.theta));
            config.lamp.distance = args.lamp_distance_um * 1e-6;
            config.receptor.hemisphere = Some(HemisphereBins {
                polar_bins: args.polar_bins,
                azimuth_bins: args.azimuth_bins,
            });
            config.diffuse_albedo = args.diffuse_albedo;
            config.edges = edges;
            config
                .validate()
                .with_context(|| format!("incidence theta {theta} deg, phi {phi} deg"))?;
            configs.push(config);
        }
    }
    Ok(configs)
}

pub fn run(args: &BrdfArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.traces >= 2,
        "--traces must be at least 2 (the standard error is their spread)"
    );
    let map = args
        .input
        .load(&args.file)?
        .into_levelled(args.level.into())?;
    let configs = configs(args, map.width(), map.height())?;
    let bar = progress_bar((configs.len() * args.traces) as u64, "BRDF");
    let table = with_threads(args.threads, || {
        let edges = configs[0].edges;
        let field = Heightfield::new(&map, edges)?;
        Ok(trace_brdf(&field, &configs, args.traces, &mut |done| {
            bar.set_position(done as u64);
            true
        })?)
    })?;
    bar.finish_and_clear();
    let format = match args.format {
        BrdfFormatArg::Csv => BrdfFormat::Csv,
        BrdfFormatArg::Astm => BrdfFormat::Astm,
    };
    let bytes = brdf_bytes(&table.incidences, format, &args.file.display().to_string())?;
    crate::formats::write_atomically(&args.out, &bytes)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    println!(
        "wrote {}: {} incidences x {} bins ({} x {}), {} rays each in {} traces{}",
        args.out.display(),
        table.incidences.len(),
        table.bins.polar_bins * table.bins.azimuth_bins,
        table.bins.polar_bins,
        table.bins.azimuth_bins,
        table.rays_per_incidence,
        table.traces,
        if map.metadata.synthetic {
            "  (synthetic map)"
        } else {
            ""
        }
    );
    for incidence in &table.incidences {
        println!(
            "  theta {:>6.2} deg  phi {:>7.2} deg  reflectance {:.5}",
            incidence.theta_i_deg, incidence.phi_i_deg, incidence.reflectance
        );
    }
    Ok(())
}
