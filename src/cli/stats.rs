//! `gonio stats FILE`: ISO 25178 parameters of a map.

use super::input::{print_json, InputOptions, LevelArg};
use crate::roughness::{roughness, Roughness};
use crate::surface::{format_length, format_length_pair, HeightMap, Levelling};
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct StatsArgs {
    /// Height map file.
    pub file: PathBuf,
    /// Levelling before the parameters are computed.
    #[arg(long, value_enum, default_value_t = LevelArg::Plane)]
    pub level: LevelArg,
    /// JSON on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    /// List the file's channels (index, name, unit, whether it holds heights) instead.
    #[arg(long)]
    pub list_channels: bool,
    #[command(flatten)]
    pub input: InputOptions,
}

/// The JSON document of `gonio stats`.
#[derive(Debug, Clone, Serialize)]
pub struct StatsReport {
    pub file: String,
    pub format: Option<String>,
    pub synthetic: bool,
    pub nx: usize,
    pub ny: usize,
    pub dx_m: f64,
    pub dy_m: f64,
    pub valid_fraction: f64,
    pub instrument: Option<String>,
    pub channel: Option<String>,
    pub acquired: Option<String>,
    pub levelling: Levelling,
    #[serde(flatten)]
    pub roughness: Roughness,
    pub warnings: Vec<String>,
}

/// Parameters of a map after levelling.
pub fn report(file: &str, map: &HeightMap, levelling: Levelling) -> anyhow::Result<StatsReport> {
    let levelled = map.apply_levelling(levelling)?;
    let roughness = roughness(&levelled)?;
    Ok(StatsReport {
        file: file.to_string(),
        format: map.metadata.source_format.clone(),
        synthetic: map.metadata.synthetic,
        nx: map.nx(),
        ny: map.ny(),
        dx_m: map.dx(),
        dy_m: map.dy(),
        valid_fraction: map.valid_fraction(),
        instrument: map.metadata.instrument.clone(),
        channel: map.metadata.channel.clone(),
        acquired: map.metadata.acquired.clone(),
        levelling,
        roughness,
        warnings: map.metadata.warnings.clone(),
    })
}

/// `--list-channels`: the channels of the file, as JSON or one line each.
fn list_channels(args: &StatsArgs) -> anyhow::Result<()> {
    use anyhow::Context;
    let channels = crate::formats::load_channels(&args.file, &args.input.read_options()?)
        .with_context(|| format!("cannot read {}", args.file.display()))?;
    if args.json {
        return print_json(&channels);
    }
    for c in &channels {
        println!(
            "{:3}  {:32} {:10} {}",
            c.index,
            c.name,
            c.unit.as_deref().unwrap_or("-"),
            if c.topography {
                "heights"
            } else {
                "not heights"
            }
        );
    }
    Ok(())
}

pub fn run(args: &StatsArgs) -> anyhow::Result<()> {
    if args.list_channels {
        return list_channels(args);
    }
    let map = args.input.load(&args.file)?;
    let report = report(&args.file.display().to_string(), &map, args.level.into())?;
    if args.json {
        return print_json(&report);
    }
    let r = &report.roughness;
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
        "  {} x {} points, spacing {}, field {}, {:.1} % valid, levelling {:?}",
        report.nx,
        report.ny,
        format_length_pair(report.dx_m, report.dy_m),
        format_length_pair(map.width(), map.height()),
        100.0 * report.valid_fraction,
        report.levelling
    );
    let rows: [(&str, String); 15] = [
        ("Sa", format_length(r.sa_m)),
        ("Sq", format_length(r.sq_m)),
        ("Ssk", format!("{:.4}", r.ssk)),
        ("Sku", format!("{:.4}", r.sku)),
        ("Sp", format_length(r.sp_m)),
        ("Sv", format_length(r.sv_m)),
        ("Sz", format_length(r.sz_m)),
        ("Sdq", format!("{:.4}", r.sdq)),
        ("Sdr", format!("{:.3} %", r.sdr_percent)),
        ("Lc x (1/e)", format_length(r.lc_x_m)),
        ("Lc y (1/e)", format_length(r.lc_y_m)),
        ("Lc min", format_length(r.lc_min_m)),
        ("Lc max", format_length(r.lc_max_m)),
        ("Sal (s=0.2)", format_length(r.sal_m)),
        ("Str (s=0.2)", format!("{:.4}", r.str_ratio)),
    ];
    for (name, value) in rows {
        println!("  {name:<12} {value}");
    }
    for w in &report.warnings {
        println!("  warning: {w}");
    }
    Ok(())
}
