//! `gonio stability [FILE]`: the six sweeps of where each method fails (study::stability), as a
//! table, as JSON (`--json`), and as one chart per sweep with a CSV of every point (`--out DIR`).

use super::input::{print_json, with_threads, InputOptions, LevelArg};
use super::progress::progress_bar;
use crate::study::stability::{
    planned_points, stability, StabilityInput, StabilityOptions, StabilityReport,
};
use crate::study::stability_chart::{stability_charts, stability_csv};
use anyhow::Context;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct StabilityArgs {
    /// A height map to run the sweeps on (incidence, spot, masks and sizes on the map itself,
    /// slope and Sq/lambda on scaled copies); without one, synthetic Gaussian maps.
    pub file: Option<PathBuf>,
    /// The quick preset: 50 000 rays a point, 128 x 128 maps, sizes up to 128 x 128.
    #[arg(long)]
    pub quick: bool,
    /// Lamp rays per point (default: 400 000, or the quick preset's).
    #[arg(long)]
    pub rays: Option<usize>,
    /// Seed of the maps, masks and traces.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Largest side of the map_size sweep, points (default 2048, quick 128).
    #[arg(long)]
    pub max_map_size: Option<usize>,
    /// Wavelength of Eq. 3 and of the validity limits, nm.
    #[arg(long, default_value_t = 550.0)]
    pub wavelength_nm: f64,
    /// Half-angle of the receptor's cone, degrees.
    #[arg(long, default_value_t = 2.0)]
    pub aperture_deg: f64,
    /// Refractive index n.
    #[arg(long, default_value_t = 1.5)]
    pub n: f64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Levelling of the file before the sweeps.
    #[arg(long, value_enum, default_value_t = LevelArg::Plane)]
    pub level: LevelArg,
    /// JSON on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Writes stability-<sweep>.png for each sweep and stability.csv into this folder (made if
    /// missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub input: InputOptions,
}

pub fn run(args: &StabilityArgs) -> anyhow::Result<()> {
    let preset = if args.quick {
        StabilityOptions::quick()
    } else {
        StabilityOptions::default()
    };
    let options = StabilityOptions {
        rays: args.rays.unwrap_or(preset.rays),
        seed: args.seed,
        max_map_size: args.max_map_size.unwrap_or(preset.max_map_size),
        wavelength_m: args.wavelength_nm * 1e-9,
        aperture_deg: args.aperture_deg,
        n: args.n,
        ..preset
    };
    options.validate()?;
    let map = match &args.file {
        Some(path) => Some(args.input.load(path)?.into_levelled(args.level.into())?),
        None => None,
    };
    let input = match (&map, &args.file) {
        (Some(map), Some(path)) => Some(StabilityInput {
            map,
            name: path.display().to_string(),
        }),
        _ => None,
    };
    let bar = progress_bar(
        planned_points(&options, map.as_ref()) as u64,
        "where methods fail",
    );
    let work = || {
        Ok(stability(input.as_ref(), &options, &mut |done| {
            bar.set_position(done as u64);
            true
        })?)
    };
    let report: StabilityReport = with_threads(args.threads, work)?;
    bar.finish_and_clear();
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot make the folder {}", dir.display()))?;
        let csv = stability_csv(&report)?;
        crate::formats::write_atomically(&dir.join("stability.csv"), &csv)
            .with_context(|| format!("cannot write into {}", dir.display()))?;
        stability_charts(&report, dir)?;
    }
    if args.json {
        return print_json(&report);
    }
    print_table(&report);
    Ok(())
}

/// A number or a dash.
fn cell(value: Option<f64>, width: usize) -> String {
    match value {
        Some(v) => format!("{v:>width$.4e}"),
        None => format!("{:>width$}", "-"),
    }
}

fn print_table(report: &StabilityReport) {
    println!(
        "{} rays a point, seed {}, lambda {:.0} nm, aperture {} deg, n = {}",
        report.rays,
        report.seed,
        report.wavelength_m * 1e9,
        report.aperture_deg,
        report.n
    );
    for sweep in &report.sweeps {
        println!();
        println!("{}: {}", sweep.name, sweep.parameter);
        println!("  on {}", sweep.surface);
        println!("  reference: {}", sweep.reference);
        println!(
            "  {:<17} {:>8} {:>11} {:>11} {:>11} {:>11} {:>11} {:>9} {:>9}  {:<8} {:<8} {:<8} {:>9}",
            "series",
            "x",
            "tracer",
            "facet",
            "eq. 3",
            "fresnel",
            "split",
            "facet err",
            "trace err",
            "tracer",
            "eq. 3",
            "facet",
            "energy"
        );
        for p in &sweep.points {
            if let Some(error) = &p.error {
                println!("  {:<17} {:>8} error: {error}", p.series, p.x);
                continue;
            }
            let level = |f: &dyn Fn(&crate::study::stability::PointVerdicts) -> String| {
                p.verdicts.as_ref().map(f).unwrap_or_else(|| "-".into())
            };
            let m = &p.methods;
            println!(
                "  {:<17} {:>8} {} {} {} {} {} {} {}  {:<8} {:<8} {:<8} {:>9}{}",
                p.series,
                p.x,
                cell(m.tracer, 11),
                cell(m.facet_model, 11),
                cell(m.beckmann_davies, 11),
                cell(m.fresnel, 11),
                cell(m.coherent_plus_trace, 11),
                cell(p.errors.facet_model, 9),
                cell(
                    p.errors.tracer.or(p.errors.tracer_relative_standard_error),
                    9
                ),
                level(&|v| v.geometric_tracer.level.to_string()),
                level(&|v| v.beckmann_davies.level.to_string()),
                level(&|v| v.facet_model.level.to_string()),
                p.energy
                    .as_ref()
                    .map(|e| format!("{:.6}", e.total))
                    .unwrap_or_else(|| "-".into()),
                if p.all_finite {
                    ""
                } else {
                    "  (non-finite dropped)"
                }
            );
        }
        println!("  {}", sweep.summary);
    }
    println!(
        "\n{:.1} s on {} ({} threads)",
        report.elapsed_s, report.machine.cpu, report.machine.threads
    );
}
