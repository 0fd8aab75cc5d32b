//! `gonio study DIR|MANIFEST.json` and `gonio study --demo`: several grades at several objectives
//! as one study, their Tables 2 and 3, and how the simulation agrees with the goniometer (R²,
//! ranking).

use super::input::{print_json, InputOptions};
use super::model_choice_args::ModelArg;
use super::progress::progress_bar;
use crate::formats::write_atomically;
use crate::study::demo::{demo_plan, DEMO_MAPS, DEMO_ROWS};
use crate::study::gloss::{GlossStudyOptions, LampRadius};
use crate::study::grade_study::{run_study, StudyPlan, StudyReport};
use crate::study::manifest::{
    plan_from_folder, plan_from_manifest, read_measured_table, set_measured,
};
use crate::study::study_chart::{study_charts, study_tables_csv};
use crate::surface::format_length;
use anyhow::Context;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct StudyArgs {
    /// A manifest (.json) or a folder laid out as DIR/GRADE/OBJECTIVE/files.
    #[arg(required_unless_present = "demo", conflicts_with = "demo")]
    pub study: Option<PathBuf>,
    /// The synthetic demonstration: the model's five grades at every objective, against the
    /// paper's published goniometer values.
    #[arg(long)]
    pub demo: bool,
    /// Maps per grade and objective in the demonstration.
    #[arg(long, default_value_t = DEMO_MAPS, requires = "demo")]
    pub demo_maps: usize,
    /// The reference grade of a folder study (default: JET+ when there is such a folder).
    #[arg(long)]
    pub reference: Option<String>,
    /// Measured maxima: a CSV with columns grade,max_indicatrix (replaces the study's own).
    #[arg(long, value_name = "CSV")]
    pub measured: Option<PathBuf>,
    /// Skip maps that cannot be read (listed as warnings) instead of stopping.
    #[arg(long)]
    pub skip_unreadable: bool,
    /// JSON on stdout instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Writes Tables 2 and 3 in the paper's layout to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Writes the charts (PNG), the tables (study.csv) and the report (study.json) to this folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Lamp polar angle, degrees (overrides the manifest's; default 75).
    #[arg(long)]
    pub theta: Option<f64>,
    /// Rays per map (overrides the manifest's; default 50 000).
    #[arg(long)]
    pub rays: Option<usize>,
    /// Half-angle of the receptor's cone, degrees (overrides the manifest's; default 2).
    #[arg(long)]
    pub aperture_deg: Option<f64>,
    /// One lamp radius for every map, µm (default: the paper's per objective where it fits).
    #[arg(long, conflicts_with = "fit_lamp")]
    pub lamp_radius_um: Option<f64>,
    /// Fit the lamp to each cell's field instead of the paper's radius.
    #[arg(long)]
    pub fit_lamp: bool,
    /// Seed of the random choices (overrides the manifest's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Which model answers for each map's gloss (overrides the manifest's): trace, auto, facet or
    /// fresnel.
    #[arg(long, value_enum)]
    pub model: Option<ModelArg>,
    /// Relative precision of each map's gloss for --model auto (overrides the manifest's).
    #[arg(long)]
    pub precision: Option<f64>,
    #[command(flatten)]
    pub input: InputOptions,
}

impl StudyArgs {
    /// The command line's geometry over `options`.
    fn override_options(&self, options: &mut GlossStudyOptions) {
        if let Some(theta) = self.theta {
            options.config.lamp.theta = theta.to_radians();
        }
        if let Some(rays) = self.rays {
            options.config.rays = rays;
        }
        if let Some(aperture) = self.aperture_deg {
            options.config.receptor.aperture = aperture.to_radians();
        }
        if let Some(seed) = self.seed {
            options.config.seed = seed;
        }
        if let Some(model) = self.model {
            options.model.choice = model.choice();
        }
        if let Some(precision) = self.precision {
            options.model.precision = precision;
        }
        if let Some(radius) = self.lamp_radius_um {
            options.lamp_radius = LampRadius::Fixed(radius * 1e-6);
        } else if self.fit_lamp {
            options.lamp_radius = LampRadius::Fitted;
        }
    }

    /// The study to run.
    fn plan(&self) -> anyhow::Result<StudyPlan> {
        let mut plan = match &self.study {
            None => {
                anyhow::ensure!(
                    (1..=100).contains(&self.demo_maps),
                    "--demo-maps {} must be between 1 and 100",
                    self.demo_maps
                );
                demo_plan(self.demo_maps, DEMO_ROWS, GlossStudyOptions::default())
            }
            Some(path) if path.is_dir() => plan_from_folder(
                path,
                self.reference.as_deref(),
                GlossStudyOptions::default(),
            )?,
            Some(path) => {
                anyhow::ensure!(
                    self.reference.is_none(),
                    "--reference is for folder studies: a manifest names its reference_grade"
                );
                plan_from_manifest(path)?
            }
        };
        self.override_options(&mut plan.options);
        if let Some(table) = &self.measured {
            let values = read_measured_table(table)?;
            for grade in &mut plan.grades {
                grade.measured = None;
            }
            set_measured(&mut plan, &values)
                .map_err(|message| anyhow::anyhow!("{}: {message}", table.display()))?;
            plan.measured_source = Some(table.display().to_string());
        }
        plan.skip_unreadable = self.skip_unreadable;
        plan.validate()?;
        Ok(plan)
    }
}

pub fn run(args: &StudyArgs) -> anyhow::Result<()> {
    let plan = args.plan()?;
    let read = args.input.read_options()?;
    let bar = progress_bar(plan.map_count() as u64, "tracing the study's maps");
    let report = run_study(&plan, &read, &|progress| {
        bar.set_position(progress.maps_done as u64);
        true
    });
    bar.finish_and_clear();
    let report = report?;
    for skipped in &report.skipped {
        eprintln!(
            "gonio: warning: skipped {} (grade {}, {}): {}",
            skipped.file, skipped.grade, skipped.label, skipped.reason
        );
    }
    // Everything is rendered before anything is written: a failure leaves no partial output.
    let tables = study_tables_csv(&report).context("cannot write the tables")?;
    let outputs = match &args.out {
        Some(dir) => Some((
            dir,
            study_charts(&report)?,
            serde_json::to_vec_pretty(&report)?,
        )),
        None => None,
    };
    if let Some(path) = &args.csv {
        write_atomically(path, &tables)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some((dir, charts, json)) = outputs {
        write_outputs(dir, &charts, &tables, &json)?;
    }
    if args.json {
        return print_json(&report);
    }
    print_report(&report);
    Ok(())
}

/// Writes the charts, `study.csv` and `study.json` into `dir` (created if needed), each atomically.
fn write_outputs(
    dir: &Path,
    charts: &[(&str, Vec<u8>)],
    tables: &[u8],
    json: &[u8],
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut files: Vec<(&str, &[u8])> = charts.iter().map(|(n, b)| (*n, b.as_slice())).collect();
    files.push(("study.csv", tables));
    files.push(("study.json", json));
    for (name, bytes) in files {
        let path = dir.join(name);
        write_atomically(&path, bytes)
            .with_context(|| format!("cannot write {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

fn optional(value: Option<f64>, digits: usize) -> String {
    match value {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        _ => "-".into(),
    }
}

fn print_report(report: &StudyReport) {
    println!(
        "{}study: {} grades, reference {}, {} maps traced at {}° with {} rays each",
        if report.synthetic { "synthetic " } else { "" },
        report.grades.len(),
        report.reference_grade,
        report.maps_traced,
        report.theta_deg,
        report.rays_per_map
    );
    if let Some(source) = &report.measured_source {
        println!("measured: {source}");
    }
    for m in &report.magnifications {
        println!();
        println!(
            "{}: R² {}, ranking {}, rank correlation {} ({} measured grades)",
            m.label,
            optional(m.r2, 3),
            match m.ranking_matches {
                Some(true) => "matches",
                Some(false) => "differs",
                None => "-",
            },
            optional(m.rank_correlation, 3),
            m.measured_grades
        );
        println!(
            "  {:<18} {:>4} {:>9} {:>21} {:>10} {:>8} {:>10} {:>9} {:>9}",
            "grade",
            "maps",
            "gloss",
            "95% interval",
            "dispersion",
            "MC share",
            "max norm.",
            "measured",
            "lamp"
        );
        for (grade, c) in &m.grades {
            let interval = c
                .gloss_mean_ci95
                .map(|[a, b]| format!("{a:.5} .. {b:.5}"))
                .unwrap_or_else(|| "-".into());
            println!(
                "  {:<18} {:>4} {:>9.5} {:>21} {:>10.3} {:>8} {:>10.3} {:>9} {:>9}",
                grade,
                c.count,
                c.gloss_mean,
                interval,
                c.dispersion,
                optional(Some(c.monte_carlo_share), 2),
                c.max_indicatrix_normalised,
                optional(c.measured_max_indicatrix_normalised, 3),
                format_length(c.lamp_radius_m)
            );
        }
        let compared: Vec<String> = m
            .grades
            .iter()
            .filter_map(|(grade, c)| {
                let a = c.measured_curve_agreement?;
                Some(format!(
                    "{grade} R² {} (peak offset {:+.1}°)",
                    optional(a.r2, 3),
                    a.peak_offset_deg
                ))
            })
            .collect();
        if !compared.is_empty() {
            println!("  measured curves: {}", compared.join(", "));
        }
        for (grade, c) in &m.grades {
            if let Some(reason) = &c.measured_curve_not_compared {
                println!("  measured curve of {grade} not compared: {reason}");
            }
        }
    }
}
