//! `gonio scales FILE... [--windows N]`: the multiscale study (paper Section 4A, Fig. 2).

use super::input::{print_json, InputOptions};
use crate::study::multiscale::{magnification_table, window_study, WindowStudyOptions};
use crate::surface::format_length;
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct ScalesArgs {
    /// Height maps (one or more per magnification; grouped by their spacing).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Also tile each map into windows of decreasing size: N window sizes (full map, 1/2, 1/4 ...).
    #[arg(long)]
    pub windows: Option<usize>,
    /// Decimation factors for the window study (coarser steps), e.g. 1,2,4.
    #[arg(long, value_delimiter = ',', default_value = "1")]
    pub decimate: Vec<usize>,
    /// JSON on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub input: InputOptions,
}

#[derive(Debug, Serialize)]
struct ScalesReport {
    magnifications: Vec<crate::study::multiscale::MagnificationRow>,
    windows: Vec<WindowReport>,
}

#[derive(Debug, Serialize)]
struct WindowReport {
    file: String,
    rows: Vec<crate::study::multiscale::ScaleRow>,
}

pub fn run(args: &ScalesArgs) -> anyhow::Result<()> {
    let maps = args
        .files
        .iter()
        .map(|f| args.input.load(f))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let magnifications = magnification_table(&maps)?;
    let mut windows = Vec::new();
    if let Some(n) = args.windows {
        anyhow::ensure!((1..=16).contains(&n), "--windows must be between 1 and 16");
        for (file, map) in args.files.iter().zip(&maps) {
            let smaller = map.nx().min(map.ny());
            let options = WindowStudyOptions {
                min_points: (smaller >> (n - 1)).max(8),
                decimations: args.decimate.clone(),
            };
            windows.push(WindowReport {
                file: file.display().to_string(),
                rows: window_study(map, &options)?,
            });
        }
    }
    let report = ScalesReport {
        magnifications,
        windows,
    };
    if args.json {
        return print_json(&report);
    }
    println!(
        "{:<10} {:>5} {:>10} {:>22} {:>12} {:>12} {:>12} {:>12}",
        "group", "maps", "spacing", "field", "Sq mean", "Sq std", "Lc mean", "Lc std"
    );
    for row in &report.magnifications {
        println!(
            "{:<10} {:>5} {:>10} {:>22} {:>12} {:>12} {:>12} {:>12}",
            row.label,
            row.count,
            format_length(row.spacing_m),
            crate::surface::format_length_pair(row.field_x_m, row.field_y_m),
            format_length(row.sq_mean_m),
            format_length(row.sq_std_m),
            format_length(row.lc_mean_m),
            format_length(row.lc_std_m)
        );
    }
    for w in &report.windows {
        println!("\n{}: windows", w.file);
        println!(
            "{:>6} {:>8} {:>12} {:>10} {:>6} {:>12} {:>12} {:>12} {:>12}",
            "decim", "points", "size", "spacing", "count", "Sq mean", "Sq std", "Lc mean", "Lc std"
        );
        for r in &w.rows {
            println!(
                "{:>6} {:>8} {:>12} {:>10} {:>6} {:>12} {:>12} {:>12} {:>12}",
                r.decimation,
                r.window_points,
                format_length(r.window_size_m),
                format_length(r.spacing_m),
                r.count,
                format_length(r.sq_mean_m),
                format_length(r.sq_std_m),
                format_length(r.lc_mean_m),
                format_length(r.lc_std_m)
            );
        }
    }
    Ok(())
}
