//! `gonio gloss FILE... [--reference FILE]...`: the virtual gloss per objective, with its dispersion
//! over the maps (paper Section 4C, Tables 2 and 3).

use super::input::{print_json, InputOptions, LevelArg};
use crate::optics::{ComplexIndex, Material};
use crate::study::gloss::{
    gloss_study_loading, relative_to_reference, GlossRow, GlossStudyOptions, LampRadius,
};
use crate::study::{MapInfo, StudyError};
use crate::surface::{format_length, HeightMap};
use crate::trace::{Lamp, Receptor, TraceConfig};
use serde::Serialize;
use std::borrow::Cow;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct GlossArgs {
    /// Height maps (one or more per objective; grouped by magnification or spacing).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// A map of the reference grade (repeat for each; the paper's is JET+): each objective's mean
    /// indicatrix maximum is also given relative to the reference's at the same objective.
    #[arg(long, value_name = "FILE")]
    pub reference: Vec<PathBuf>,
    /// Lamp polar angle from the normal, degrees (TAPPI: 75).
    #[arg(long, default_value_t = 75.0)]
    pub theta: f64,
    /// Lamp azimuth, degrees.
    #[arg(long, default_value_t = 0.0)]
    pub phi: f64,
    /// Lamp rays per map (the paper: 50 000).
    #[arg(long, default_value_t = 50_000)]
    pub rays: usize,
    /// One lamp radius for every map, µm (default: the paper's radius for each objective where the
    /// spot fits the map, else a third of the map's smaller side times cos θ).
    #[arg(long, conflicts_with = "fit_lamp")]
    pub lamp_radius_um: Option<f64>,
    /// Fit the lamp to each group's field (a third of the smaller side times cos θ).
    #[arg(long)]
    pub fit_lamp: bool,
    /// Half-angle of the angular receptor's cone, degrees.
    #[arg(long, default_value_t = 2.0)]
    pub aperture_deg: f64,
    /// Refractive index n.
    #[arg(long, default_value_t = 1.5)]
    pub n: f64,
    /// Extinction coefficient k.
    #[arg(long, default_value_t = 0.0)]
    pub k: f64,
    /// Bounce limit.
    #[arg(long, default_value_t = 100)]
    pub max_bounces: u32,
    /// Seed of the random choices.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Levelling before tracing.
    #[arg(long, value_enum, default_value_t = LevelArg::Plane)]
    pub level: LevelArg,
    /// JSON on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub input: InputOptions,
}

/// The JSON document of `gonio gloss`.
#[derive(Debug, Serialize)]
struct GlossReport {
    theta_deg: f64,
    rays_per_map: usize,
    files: Vec<String>,
    objectives: Vec<GlossRow>,
    reference_files: Vec<String>,
    reference: Vec<GlossRow>,
}

/// The maps' grids, read once to group them (the heights are read again when each is traced).
fn infos(args: &GlossArgs, files: &[PathBuf]) -> anyhow::Result<Vec<MapInfo>> {
    files
        .iter()
        .map(|f| Ok(MapInfo::of(&args.input.load(f)?)))
        .collect()
}

/// Loads and levels one map for tracing.
fn load(args: &GlossArgs, file: &Path) -> Result<Cow<'static, HeightMap>, StudyError> {
    args.input
        .load(file)
        .and_then(|map| Ok(map.apply_levelling(args.level.into())?))
        .map(Cow::Owned)
        .map_err(|e| StudyError::Input(format!("{e:#}")))
}

pub fn run(args: &GlossArgs) -> anyhow::Result<()> {
    let maps = infos(args, &args.files)?;
    let reference_maps = infos(args, &args.reference)?;
    let options = GlossStudyOptions {
        config: TraceConfig {
            lamp: Lamp {
                theta: args.theta.to_radians(),
                phi: args.phi.to_radians(),
                ..Lamp::default()
            },
            receptor: Receptor {
                aperture: args.aperture_deg.to_radians(),
                ..Receptor::default()
            },
            rays: args.rays,
            material: Material::from_index(ComplexIndex::new(args.n, args.k))?,
            max_bounces: args.max_bounces,
            seed: args.seed,
            ..TraceConfig::default()
        },
        lamp_radius: match (args.lamp_radius_um, args.fit_lamp) {
            (Some(radius), _) => LampRadius::Fixed(radius * 1e-6),
            (None, true) => LampRadius::Fitted,
            (None, false) => LampRadius::Paper,
        },
    };
    let total = maps.len() + reference_maps.len();
    // Progress on a terminal only (not into a log or a pipe).
    let quiet = args.json || !std::io::stderr().is_terminal();
    let progress = |offset: usize| {
        move |done: usize, _: usize| {
            if !quiet {
                eprint!("\rtraced {} of {total} maps", offset + done);
            }
        }
    };
    let mut objectives =
        gloss_study_loading(&maps, |k| load(args, &args.files[k]), &options, progress(0))?;
    let reference = if reference_maps.is_empty() {
        Vec::new()
    } else {
        gloss_study_loading(
            &reference_maps,
            |k| load(args, &args.reference[k]),
            &options,
            progress(maps.len()),
        )?
    };
    if !quiet {
        eprintln!();
    }
    if !reference.is_empty() {
        relative_to_reference(&mut objectives, &reference);
    }
    let names = |files: &[PathBuf]| files.iter().map(|f| f.display().to_string()).collect();
    let report = GlossReport {
        theta_deg: args.theta,
        rays_per_map: args.rays,
        files: names(&args.files),
        objectives,
        reference_files: names(&args.reference),
        reference,
    };
    if args.json {
        return print_json(&report);
    }
    print_table("maps", &report.objectives);
    if !report.reference.is_empty() {
        print_table("reference", &report.reference);
    }
    Ok(())
}

fn print_table(title: &str, rows: &[GlossRow]) {
    println!(
        "{title}: {:<8} {:>5} {:>10} {:>9} {:>8} {:>10} {:>10} {:>9} {:>9} {:>9}",
        "group",
        "maps",
        "lamp",
        "gloss",
        "GU",
        "dispersion",
        "(MC part)",
        "peak",
        "relative",
        "lost side"
    );
    let indent = " ".repeat(title.len() + 2);
    for row in rows {
        println!(
            "{indent}{:<8} {:>5} {:>10} {:>9.5} {:>8.1} {:>10.3} {:>10.3} {:>9.5} {:>9} {:>9.4}",
            row.label,
            row.count,
            format_length(row.lamp_radius_m),
            row.gloss_mean,
            row.gloss_units_mean,
            row.gloss_dispersion,
            row.monte_carlo_dispersion,
            row.peak_mean,
            row.relative_peak
                .map(|r| format!("{r:.3}"))
                .unwrap_or_else(|| "-".into()),
            row.lost_side_mean
        );
    }
    for row in rows {
        println!("{indent}{}: lamp {}", row.label, row.lamp_radius_rule);
    }
}
