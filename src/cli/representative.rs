//! `gonio representative FILE...`: the window size and the step at which the virtual gloss stops
//! depending on the measured field (the paper's representative surface, for gloss).

use super::goniometer_args::GoniometerArgs;
use super::input::{print_json, InputOptions};
use super::model_choice_args::ModelChoiceArgs;
use super::progress::progress_bar;
use crate::formats::write_atomically;
use crate::study::representative::{representative_study, RepresentativeOptions};
use crate::study::study_chart::representative_chart;
use crate::surface::format_length;
use anyhow::Context;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct RepresentativeArgs {
    /// Height maps of one surface (same grid), tiled together.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Relative tolerance on the mean gloss and bound on its dispersion.
    #[arg(long, default_value_t = 0.05)]
    pub tolerance: f64,
    /// Coarser steps to try, as multiples of the native step (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "1,2,4")]
    pub decimate: Vec<usize>,
    #[command(flatten)]
    pub goniometer: GoniometerArgs,
    #[command(flatten)]
    pub model: ModelChoiceArgs,
    /// JSON on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Writes representative.png and representative.csv to this folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub input: InputOptions,
}

pub fn run(args: &RepresentativeArgs) -> anyhow::Result<()> {
    let maps = args
        .files
        .iter()
        .map(|f| args.input.load(f))
        .collect::<anyhow::Result<Vec<_>>>()?;
    // --rays is per window.
    let config = args.goniometer.config(args.goniometer.material()?);
    let options = RepresentativeOptions {
        config,
        tolerance: args.tolerance,
        decimations: args.decimate.clone(),
        model: args.model.request()?,
        ..RepresentativeOptions::default()
    };
    let bar = progress_bar(1, "tracing windows");
    let report = representative_study(&maps, &options, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        true
    });
    bar.finish_and_clear();
    let report = report?;
    if let Some(dir) = &args.out {
        // Rendered before anything is written: a failure leaves no partial output.
        let chart = representative_chart(&report)?;
        let mut writer = csv::Writer::from_writer(Vec::new());
        for row in &report.windows {
            writer.serialize(row)?;
        }
        let table = writer.into_inner().map_err(|e| e.into_error())?;
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        for (name, bytes) in [
            ("representative.png", &chart),
            ("representative.csv", &table),
        ] {
            let path = dir.join(name);
            write_atomically(&path, bytes)
                .with_context(|| format!("cannot write {}", path.display()))?;
            eprintln!("wrote {}", path.display());
        }
    }
    if args.json {
        return print_json(&report);
    }
    println!(
        "{} map(s), {} rays per window at {}°, Lc {}, tolerance {:.0} %",
        report.maps,
        report.rays_per_window,
        report.theta_deg,
        format_length(report.lc_m),
        report.tolerance * 100.0
    );
    println!(
        "{:>10} {:>5} {:>9} {:>9} {:>6} {:>9} {:>9} {:>10} {:>9} {:>9} {:>9}",
        "window",
        "step",
        "spacing",
        "lamp",
        "count",
        "gloss",
        "std",
        "dispersion",
        "(MC)",
        "Sq",
        "Lc"
    );
    for r in &report.windows {
        println!(
            "{:>10} {:>5} {:>9} {:>9} {:>6} {:>9.5} {:>9.5} {:>10.3} {:>9.3} {:>9} {:>9}",
            format_length(r.window_size_m),
            format!("x{}", r.decimation),
            format_length(r.spacing_m),
            format_length(r.lamp_radius_m),
            r.count,
            r.gloss_mean,
            r.gloss_std,
            r.gloss_dispersion,
            r.monte_carlo_dispersion,
            r.sq_mean_m.map(format_length).unwrap_or_else(|| "-".into()),
            r.lc_mean_m.map(format_length).unwrap_or_else(|| "-".into()),
        );
    }
    println!("{}", report.answer());
    for line in &report.summary {
        println!("  {line}");
    }
    Ok(())
}
