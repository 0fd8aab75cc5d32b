//! `gonio accuracy FILE`: every method's gloss error against its cost on one map and geometry, the
//! chart of one against the other (`--out DIR`) and its Pareto front.

use super::input::{print_json, with_threads};
use super::progress::progress_bar;
use super::trace_command::{config_from_args, TraceArgs};
use crate::study::chart::{speed_accuracy_chart, speed_accuracy_csv};
use crate::study::speed_accuracy::{
    planned_traces, speed_accuracy, AccuracyOptions, AccuracyReport,
};
use anyhow::Context;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct AccuracyArgs {
    /// The map and the geometry, as `gonio trace` takes them; `--rays` is the ray count of the
    /// points that vary another setting (bounces, decimation, receptor step, lamp sampling,
    /// threads).
    #[command(flatten)]
    pub trace: TraceArgs,
    /// Rays of the reference trace.
    #[arg(long, default_value_t = 4_000_000)]
    pub reference_rays: usize,
    /// Ray counts of the tracer's points, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1000,3000,10000,30000,100000,300000,1000000"
    )]
    pub ray_counts: Vec<usize>,
    /// Independent draws per randomised point.
    #[arg(long, default_value_t = 4)]
    pub seeds: usize,
    /// Timed repetitions per draw (the median is kept).
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Writes speed-accuracy.png and speed-accuracy.csv into this folder (made if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

pub fn run(args: &AccuracyArgs) -> anyhow::Result<()> {
    let trace_args = &args.trace;
    let file = trace_args
        .file
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("gonio accuracy needs a height map FILE"))?;
    let map = trace_args
        .input
        .load(file)?
        .into_levelled(trace_args.level.into())?;
    let config = config_from_args(trace_args, map.width(), map.height())?;
    let options = AccuracyOptions {
        reference_rays: args.reference_rays,
        ray_counts: args.ray_counts.clone(),
        setting_rays: trace_args.goniometer.rays,
        seeds: args.seeds,
        repeat: args.repeat,
        ..AccuracyOptions::default()
    };
    options.validate()?;
    let bar = progress_bar(planned_traces(&options) as u64, "speed against accuracy");
    let work = || {
        Ok(speed_accuracy(&map, &config, &options, &mut |done| {
            bar.set_position(done as u64);
            true
        })?)
    };
    let report: AccuracyReport = with_threads(trace_args.threads, work)?;
    bar.finish_and_clear();
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot make the folder {}", dir.display()))?;
        let csv = speed_accuracy_csv(&report)?;
        crate::formats::write_atomically(&dir.join("speed-accuracy.csv"), &csv)
            .with_context(|| format!("cannot write into {}", dir.display()))?;
        speed_accuracy_chart(&report, &dir.join("speed-accuracy.png"))?;
    }
    if trace_args.json {
        return print_json(&report);
    }
    println!(
        "{}: reference {} rays, gloss {:.5} (its own standard error {:.2e} relative), {:.2} s",
        file.display(),
        report.reference.rays,
        report.reference.gloss,
        report.reference.relative_standard_error,
        report.reference.time_s
    );
    println!(
        "{:<15} {:<22} {:>9} {:>11} {:>10} {:>11} {:>11}  pareto",
        "method", "setting", "rays", "time s", "gloss", "gloss err", "curve err"
    );
    for p in &report.points {
        println!(
            "{:<15} {:<22} {:>9} {:>11.3e} {:>10.5} {:>11.2e} {:>11.2e}  {}",
            p.method,
            p.setting,
            p.rays,
            p.time_s,
            p.gloss,
            p.gloss_error,
            p.indicatrix_error,
            if p.pareto { "*" } else { "" }
        );
    }
    println!(
        "on {} ({} threads)",
        report.machine.cpu, report.machine.threads
    );
    Ok(())
}
