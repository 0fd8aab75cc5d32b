//! `gonio stats FILE...`: ISO 25178 parameters of one map (a table or a JSON object), or of many
//! (a CSV table with a row per file, or a JSON array).

use super::input::{print_json, InputOptions, LevelArg};
use super::progress::progress_bar;
use crate::roughness::{roughness, Roughness};
use crate::surface::{format_length, format_length_pair, HeightMap, Levelling};
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct StatsArgs {
    /// Height map files (one or more).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Levelling before the parameters are computed.
    #[arg(long, value_enum, default_value_t = LevelArg::Plane)]
    pub level: LevelArg,
    /// JSON on stdout instead of a table: an object for one file, an array for several.
    #[arg(long, conflicts_with = "csv")]
    pub json: bool,
    /// A CSV table on stdout: a row per file (file, format, nx, ny, spacing, every parameter,
    /// warnings).
    #[arg(long)]
    pub csv: bool,
    /// List the file's channels (index, name, unit, whether it holds heights) instead.
    #[arg(long, conflicts_with = "csv")]
    pub list_channels: bool,
    #[command(flatten)]
    pub input: InputOptions,
}

/// The JSON document of `gonio stats`.
#[derive(Debug, Clone, Serialize)]
pub struct StatsReport {
    /// The file read (null for heights given as an array, in Python).
    pub file: Option<String>,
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
pub fn report(
    file: Option<&str>,
    map: &HeightMap,
    levelling: Levelling,
) -> anyhow::Result<StatsReport> {
    let levelled = map.apply_levelling(levelling)?;
    let roughness = roughness(&levelled)?;
    Ok(StatsReport {
        file: file.map(str::to_owned),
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
fn list_channels(args: &StatsArgs, file: &std::path::Path) -> anyhow::Result<()> {
    use anyhow::Context;
    let channels = crate::formats::load_channels(file, &args.input.read_options()?)
        .with_context(|| format!("cannot read {}", file.display()))?;
    if args.json {
        return print_json(&channels);
    }
    if args.files.len() > 1 {
        println!("{}", file.display());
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

/// The parameters of one file.
fn file_report(args: &StatsArgs, file: &std::path::Path) -> anyhow::Result<StatsReport> {
    let map = args.input.load(file)?;
    report(Some(&file.display().to_string()), &map, args.level.into())
}

pub fn run(args: &StatsArgs) -> anyhow::Result<()> {
    if args.list_channels {
        for file in &args.files {
            list_channels(args, file)?;
        }
        return Ok(());
    }
    if let [file] = args.files.as_slice() {
        if !args.csv {
            let report = file_report(args, file)?;
            if args.json {
                return print_json(&report);
            }
            print_table(&report);
            return Ok(());
        }
    }
    run_batch(args)
}

/// Several files (or `--csv`): every file is read; one that fails is reported on stderr and the
/// others go on; the exit code says whether any failed.
fn run_batch(args: &StatsArgs) -> anyhow::Result<()> {
    let bar = progress_bar(args.files.len() as u64, "reading maps");
    let mut reports = Vec::with_capacity(args.files.len());
    let mut failed = 0usize;
    for file in &args.files {
        match file_report(args, file) {
            Ok(report) => reports.push(report),
            Err(error) => {
                failed += 1;
                bar.suspend(|| eprintln!("gonio: {}: {error:#}", file.display()));
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if args.json {
        print_json(&reports)?;
    } else if args.csv {
        use std::io::Write;
        let mut out = std::io::stdout().lock();
        out.write_all(&stats_csv(&reports)?)?;
        out.flush()?;
    } else {
        for report in &reports {
            print_table(report);
        }
    }
    if failed > 0 {
        anyhow::bail!("{failed} of {} files could not be read", args.files.len());
    }
    Ok(())
}

/// The columns of `gonio stats --csv` before the parameters.
const CSV_LEADING_COLUMNS: [&str; 11] = [
    "file",
    "format",
    "synthetic",
    "nx",
    "ny",
    "dx_m",
    "dy_m",
    "valid_fraction",
    "instrument",
    "channel",
    "levelling",
];

/// The roughness parameters as the CSV's columns, named as in the JSON.
const PARAMETER_COLUMNS: [&str; 15] = [
    "sa_m",
    "sq_m",
    "ssk",
    "sku",
    "sp_m",
    "sv_m",
    "sz_m",
    "sdq",
    "sdr_percent",
    "lc_x_m",
    "lc_y_m",
    "lc_min_m",
    "lc_max_m",
    "sal_m",
    "str",
];

/// The parameters in the order of [`PARAMETER_COLUMNS`].
fn parameter_values(r: &Roughness) -> [f64; 15] {
    [
        r.sa_m,
        r.sq_m,
        r.ssk,
        r.sku,
        r.sp_m,
        r.sv_m,
        r.sz_m,
        r.sdq,
        r.sdr_percent,
        r.lc_x_m,
        r.lc_y_m,
        r.lc_min_m,
        r.lc_max_m,
        r.sal_m,
        r.str_ratio,
    ]
}

/// A CSV table, a row per report: the map's description, every parameter (SI units, shortest
/// exact decimal form), then the warnings joined by "; ". Quoting by the csv crate.
pub fn stats_csv(reports: &[StatsReport]) -> anyhow::Result<Vec<u8>> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<&str> = CSV_LEADING_COLUMNS.to_vec();
    header.extend(PARAMETER_COLUMNS);
    header.push("warnings");
    writer.write_record(&header)?;
    for report in reports {
        let mut row: Vec<String> = vec![
            report.file.clone().unwrap_or_default(),
            report.format.clone().unwrap_or_default(),
            report.synthetic.to_string(),
            report.nx.to_string(),
            report.ny.to_string(),
            report.dx_m.to_string(),
            report.dy_m.to_string(),
            report.valid_fraction.to_string(),
            report.instrument.clone().unwrap_or_default(),
            report.channel.clone().unwrap_or_default(),
            match report.levelling {
                Levelling::Plane => "plane".to_owned(),
                Levelling::None => "none".to_owned(),
            },
        ];
        row.extend(
            parameter_values(&report.roughness)
                .iter()
                .map(|value| value.to_string()),
        );
        row.push(report.warnings.join("; "));
        writer.write_record(&row)?;
    }
    Ok(writer.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?)
}

/// The human table of one report.
fn print_table(report: &StatsReport) {
    let r = &report.roughness;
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
        "  {} x {} points, spacing {}, field {}, {:.1} % valid, levelling {:?}",
        report.nx,
        report.ny,
        format_length_pair(report.dx_m, report.dy_m),
        format_length_pair(
            report.dx_m * report.nx.saturating_sub(1) as f64,
            report.dy_m * report.ny.saturating_sub(1) as f64,
        ),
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_csv_has_a_column_for_every_parameter_of_the_json_with_its_value() {
        use crate::surface::synthesis::{gaussian, GaussianSpec};
        let map = gaussian(&GaussianSpec {
            nx: 64,
            ny: 48,
            dx: 1e-6,
            sq_m: 0.2e-6,
            lc_x_m: 5e-6,
            lc_y_m: 5e-6,
            seed: 3,
        })
        .expect("synthetic map");
        let report = report(Some("a, \"quoted\" name.x3p"), &map, Levelling::Plane).unwrap();
        let json = serde_json::to_value(report.roughness).unwrap();
        let keys: Vec<&String> = json.as_object().unwrap().keys().collect();
        assert_eq!(keys.len(), PARAMETER_COLUMNS.len());
        let bytes = stats_csv(&[report.clone(), report.clone()]).unwrap();
        let mut reader = csv::Reader::from_reader(bytes.as_slice());
        let header = reader.headers().unwrap().clone();
        let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
        assert_eq!(rows.len(), 2);
        assert_eq!(
            &rows[0][0],
            report.file.as_deref().unwrap(),
            "the csv crate quotes commas and quotes"
        );
        for key in keys {
            let column = header.iter().position(|h| h == key).unwrap_or_else(|| {
                panic!("no CSV column for the JSON parameter {key}");
            });
            let value: f64 = rows[1][column].parse().unwrap();
            assert_eq!(value, json[key].as_f64().unwrap(), "{key}");
        }
        let nx = header.iter().position(|h| h == "nx").unwrap();
        assert_eq!(&rows[0][nx], "64");
    }
}
