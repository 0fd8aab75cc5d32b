//! `gonio gloss FILE... [--reference FILE]...`: the virtual gloss per objective, with its dispersion
//! over the maps (paper Section 4C, Tables 2 and 3).

use super::goniometer_args::GoniometerArgs;
use super::input::{print_json, InputOptions, LevelArg};
use super::model_choice_args::ModelChoiceArgs;
use super::progress::progress_bar;
use crate::study::gloss::{
    gloss_study_loading, relative_to_reference, GlossRow, GlossStudyOptions, LampRadius,
};
use crate::study::{MapInfo, StudyError};
use crate::surface::{format_length, HeightMap};
use serde::Serialize;
use std::borrow::Cow;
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
    #[command(flatten)]
    pub goniometer: GoniometerArgs,
    #[command(flatten)]
    pub model: ModelChoiceArgs,
    /// One lamp radius for every map, µm (default: the paper's radius for each objective where the
    /// spot fits the map, else a third of the map's smaller side times cos θ).
    #[arg(long, conflicts_with = "fit_lamp")]
    pub lamp_radius_um: Option<f64>,
    /// Fit the lamp to each group's field (a third of the smaller side times cos θ).
    #[arg(long)]
    pub fit_lamp: bool,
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

/// Height data the study keeps in memory between grouping the maps and tracing them; maps beyond it
/// are read a second time when they are traced, so that a study of hundreds of maps still runs.
const KEPT_MAPS_BUDGET_BYTES: usize = 512 << 20;

/// The maps of a study, each read (and levelled) once to learn its grid; as many as fit in the
/// budget are kept for tracing, the others are read again when their turn comes.
struct MapStore<F> {
    read: F,
    kept: Vec<Option<HeightMap>>,
    /// Bytes of height data kept.
    kept_bytes: usize,
}

impl<F: FnMut(usize) -> anyhow::Result<HeightMap>> MapStore<F> {
    /// Reads maps `0..count` with `read`, keeping up to `budget_bytes` of height data.
    fn open(
        count: usize,
        budget_bytes: usize,
        mut read: F,
    ) -> anyhow::Result<(Self, Vec<MapInfo>)> {
        let (mut kept, mut infos, mut used) = (Vec::with_capacity(count), Vec::new(), 0usize);
        for k in 0..count {
            let map = read(k)?;
            infos.push(MapInfo::of(&map));
            let bytes = std::mem::size_of_val(map.heights());
            if used + bytes <= budget_bytes {
                used += bytes;
                kept.push(Some(map));
            } else {
                kept.push(None);
            }
        }
        let store = MapStore {
            read,
            kept,
            kept_bytes: used,
        };
        Ok((store, infos))
    }

    /// Map `k` for tracing (handed over: the store does not keep it).
    fn take(&mut self, k: usize) -> Result<Cow<'static, HeightMap>, StudyError> {
        match self.kept.get_mut(k).and_then(Option::take) {
            Some(map) => Ok(Cow::Owned(map)),
            None => (self.read)(k)
                .map(Cow::Owned)
                .map_err(|e| StudyError::Input(format!("{e:#}"))),
        }
    }
}

/// Loads and levels one map for tracing.
fn load(args: &GlossArgs, file: &Path) -> anyhow::Result<HeightMap> {
    Ok(args.input.load(file)?.into_levelled(args.level.into())?)
}

pub fn run(args: &GlossArgs) -> anyhow::Result<()> {
    // One budget for both sets: the reference maps get what the maps left.
    let (mut store, maps) = MapStore::open(args.files.len(), KEPT_MAPS_BUDGET_BYTES, |k| {
        load(args, &args.files[k])
    })?;
    let left = KEPT_MAPS_BUDGET_BYTES - store.kept_bytes;
    let (mut reference_store, reference_maps) = MapStore::open(args.reference.len(), left, |k| {
        load(args, &args.reference[k])
    })?;
    let options = GlossStudyOptions {
        config: args.goniometer.config(args.goniometer.material()?),
        lamp_radius: match (args.lamp_radius_um, args.fit_lamp) {
            (Some(radius), _) => LampRadius::Fixed(radius * 1e-6),
            (None, true) => LampRadius::Fitted,
            (None, false) => LampRadius::Paper,
        },
        model: args.model.request()?,
    };
    let total = maps.len() + reference_maps.len();
    // Progress on a terminal only (not into a log, a pipe or the JSON).
    let bar = progress_bar(total as u64, "tracing maps");
    let progress = |offset: usize| {
        let bar = bar.clone();
        move |done: usize, _: usize| bar.set_position((offset + done) as u64)
    };
    let mut objectives = gloss_study_loading(&maps, |k| store.take(k), &options, progress(0))?;
    let reference = if reference_maps.is_empty() {
        Vec::new()
    } else {
        gloss_study_loading(
            &reference_maps,
            |k| reference_store.take(k),
            &options,
            progress(maps.len()),
        )?
    };
    bar.finish_and_clear();
    if !reference.is_empty() {
        relative_to_reference(&mut objectives, &reference);
    }
    let names = |files: &[PathBuf]| files.iter().map(|f| f.display().to_string()).collect();
    let report = GlossReport {
        theta_deg: args.goniometer.theta,
        rays_per_map: args.goniometer.rays,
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    fn map(k: usize) -> HeightMap {
        HeightMap::new(4, 3, 1e-6, 1e-6, vec![k as f64; 12]).unwrap()
    }

    /// Maps within the budget are read once and handed over as read; the others are read again
    /// when traced; a second take of a kept map reads it again instead of failing.
    #[test]
    fn the_store_reads_each_kept_map_once() {
        let reads = Cell::new(0);
        let read = |k: usize| {
            reads.set(reads.get() + 1);
            Ok(map(k))
        };
        // Room for two of the three maps (12 heights of 8 bytes each).
        let (mut store, infos) = MapStore::open(3, 2 * 96, read).unwrap();
        assert_eq!(infos.len(), 3);
        assert_eq!((infos[2].nx, infos[2].ny), (4, 3));
        assert_eq!(reads.get(), 3);
        assert_eq!(store.kept_bytes, 2 * 96);
        for k in 0..3 {
            assert_eq!(store.take(k).unwrap().heights()[0], k as f64);
        }
        assert_eq!(
            reads.get(),
            4,
            "only the map beyond the budget is read again"
        );
        assert_eq!(store.take(0).unwrap().heights()[0], 0.0);
        assert_eq!(reads.get(), 5);

        let reads_without_budget = Cell::new(0);
        let (mut store, _) = MapStore::open(3, 0, |k| {
            reads_without_budget.set(reads_without_budget.get() + 1);
            Ok(map(k))
        })
        .unwrap();
        for k in 0..3 {
            store.take(k).unwrap();
        }
        assert_eq!(reads_without_budget.get(), 6);
    }

    /// A file that cannot be read again at tracing time is a study error naming the cause.
    #[test]
    fn a_failed_second_read_is_an_input_error() {
        let mut first = true;
        let (mut store, _) = MapStore::open(1, 0, |_| {
            if std::mem::take(&mut first) {
                Ok(map(0))
            } else {
                anyhow::bail!("the file went away")
            }
        })
        .unwrap();
        match store.take(0) {
            Err(StudyError::Input(message)) => assert!(message.contains("went away"), "{message}"),
            other => panic!("{other:?}"),
        }
    }
}
