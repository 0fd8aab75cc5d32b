//! `gonio bench`: times the paper's workload on this machine (median of repeated runs).
//!
//! The criterion benchmark (`cargo bench`) measures the same steps with statistics; this command gives
//! a quick table, all figures from one run so they can be compared with each other.

use super::input::print_json;
use crate::roughness::roughness;
use crate::trace::{trace, EdgeMode, Heightfield, TraceConfig};
use serde::Serialize;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Repetitions of each step (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
    /// Rays of each throughput run (the median of --repeat runs is reported).
    #[arg(long, default_value_t = 2_000_000)]
    pub rays: usize,
    /// Also times the studies, once each: the demonstration (`gonio study --demo`), `gonio
    /// representative` on the paper-sized map, and a study at the paper's scale (5 grades x 5
    /// objectives x 20 maps of 1280 x 1024 points read from X3P files, 50 000 rays each).
    #[arg(long)]
    pub studies: bool,
    /// JSON on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Serialize)]
struct BenchReport {
    threads: usize,
    map: String,
    read_file_s: f64,
    load_x3p_s: f64,
    level_and_parameters_s: f64,
    load_level_parameters_s: f64,
    heightfield_build_s: f64,
    heightfield_bytes: usize,
    trace_50k_s: f64,
    throughput_rays: usize,
    throughput_rays_per_second: f64,
    /// With `--studies`, seconds of one run each.
    #[serde(skip_serializing_if = "Option::is_none")]
    studies: Option<StudyTimes>,
}

#[derive(Debug, Serialize)]
struct StudyTimes {
    demo_s: f64,
    demo_maps: usize,
    representative_s: f64,
    representative_windows: usize,
    paper_scale_study_s: f64,
    paper_scale_maps: usize,
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(|a, b| a.total_cmp(b));
    values[values.len() / 2]
}

fn time<T>(repeat: usize, mut f: impl FnMut() -> anyhow::Result<T>) -> anyhow::Result<(f64, T)> {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeat.max(1) {
        let start = Instant::now();
        last = Some(f()?);
        times.push(start.elapsed().as_secs_f64());
    }
    let value = last.ok_or_else(|| anyhow::anyhow!("no repetition ran"))?;
    Ok((median(times), value))
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        (1..=1000).contains(&args.repeat),
        "--repeat must be between 1 and 1000"
    );
    let map = crate::study::benchmark::paper_sized_gaussian()?;
    let dir = tempfile_dir()?;
    let path = dir.join("bench.x3p");
    crate::formats::write_x3p(&map, &path)?;
    let (read_file_s, _) = time(args.repeat, || Ok(std::fs::read(&path)?))?;
    let options = crate::formats::ReadOptions::default();
    let (load_x3p_s, loaded) = time(args.repeat, || Ok(crate::formats::load(&path, &options)?))?;
    let (level_and_parameters_s, _) = time(args.repeat, || Ok(roughness(&loaded.levelled()?)?))?;
    let (load_level_parameters_s, _) = time(args.repeat, || {
        let m = crate::formats::load(&path, &options)?;
        Ok(roughness(&m.levelled()?)?)
    })?;
    let (heightfield_build_s, field) =
        time(args.repeat, || Ok(Heightfield::new(&map, EdgeMode::Clip)?))?;
    let config = crate::study::benchmark::paper_trace_config();
    let (trace_50k_s, _) = time(args.repeat, || Ok(trace(&field, &config)?))?;
    let throughput = TraceConfig {
        rays: args.rays,
        ..config.clone()
    };
    // The median of the repetitions, like every other step: a single run on a shared machine is
    // not a measurement.
    let mut speeds = Vec::with_capacity(args.repeat);
    for _ in 0..args.repeat {
        speeds.push(trace(&field, &throughput)?.rays_per_second);
    }
    let throughput_rays_per_second = median(speeds);
    let studies = if args.studies {
        Some(time_studies(&map, &dir)?)
    } else {
        None
    };
    let _ = std::fs::remove_dir_all(&dir);
    let report = BenchReport {
        threads: rayon::current_num_threads(),
        map: format!(
            "synthetic Gaussian {} x {}, Sq 50 nm, Lc 1 um, dx 0.16 um",
            map.nx(),
            map.ny()
        ),
        read_file_s,
        load_x3p_s,
        level_and_parameters_s,
        load_level_parameters_s,
        heightfield_build_s,
        heightfield_bytes: field.memory_bytes(),
        trace_50k_s,
        throughput_rays: args.rays,
        throughput_rays_per_second,
        studies,
    };
    if args.json {
        return print_json(&report);
    }
    println!(
        "gonio bench: {} ({} threads, median of {})",
        report.map, report.threads, args.repeat
    );
    println!(
        "  read file (bytes only)          {:>9.1} ms",
        report.read_file_s * 1e3
    );
    println!(
        "  load X3P                        {:>9.1} ms",
        report.load_x3p_s * 1e3
    );
    println!(
        "  level + all parameters          {:>9.1} ms",
        report.level_and_parameters_s * 1e3
    );
    println!(
        "  load + level + all parameters   {:>9.1} ms",
        report.load_level_parameters_s * 1e3
    );
    println!(
        "  heightfield build               {:>9.1} ms ({:.1} MB)",
        report.heightfield_build_s * 1e3,
        report.heightfield_bytes as f64 / 1e6
    );
    println!(
        "  trace 50 000 rays at 75 deg     {:>9.1} ms",
        report.trace_50k_s * 1e3
    );
    println!(
        "  throughput ({} rays)       {:>9.2} M rays/s",
        report.throughput_rays,
        report.throughput_rays_per_second / 1e6
    );
    if let Some(t) = &report.studies {
        println!(
            "  study --demo ({} maps)          {:>9.2} s",
            t.demo_maps, t.demo_s
        );
        println!(
            "  representative ({} windows)    {:>9.2} s",
            t.representative_windows, t.representative_s
        );
        println!(
            "  paper-scale study ({} maps)     {:>9.2} s",
            t.paper_scale_maps, t.paper_scale_study_s
        );
    }
    Ok(())
}

/// Distinct maps written for the paper-scale study; its 500 maps read them in turn (from the page
/// cache, as a study run twice would), so the bench writes 20 files, not 500.
const PAPER_SCALE_FILES: usize = 20;

/// One run each of the demonstration, the representative study of `map` and a study of the
/// paper's scale whose maps are X3P files in `dir`.
fn time_studies(
    map: &crate::surface::HeightMap,
    dir: &std::path::Path,
) -> anyhow::Result<StudyTimes> {
    use crate::study::demo::{demo_plan, DEMO_MAPS, DEMO_ROWS};
    use crate::study::gloss::GlossStudyOptions;
    use crate::study::grade_study::{run_study, CellPlan, GradePlan, MapSource, StudyPlan};
    use crate::study::representative::{representative_study, RepresentativeOptions};
    use crate::study::MAGNIFICATIONS;
    let read = crate::formats::ReadOptions::default();
    let demo = demo_plan(DEMO_MAPS, DEMO_ROWS, GlossStudyOptions::default());
    let start = Instant::now();
    run_study(&demo, &read, &|_| true)?;
    let demo_s = start.elapsed().as_secs_f64();

    let options = RepresentativeOptions {
        config: TraceConfig {
            rays: 50_000,
            ..TraceConfig::default()
        },
        ..RepresentativeOptions::default()
    };
    let start = Instant::now();
    let representative = representative_study(std::slice::from_ref(map), &options, &|_, _| true)?;
    let representative_s = start.elapsed().as_secs_f64();

    let mut files = Vec::with_capacity(PAPER_SCALE_FILES);
    for k in 0..PAPER_SCALE_FILES {
        let spec = crate::surface::synthesis::GaussianSpec {
            seed: k as u64 + 1,
            nx: map.nx(),
            ny: map.ny(),
            dx: map.dx(),
            sq_m: 0.05e-6,
            lc_x_m: 1e-6,
            lc_y_m: 1e-6,
        };
        let path = dir.join(format!("study-{k}.x3p"));
        crate::formats::write_x3p(&crate::surface::synthesis::gaussian(&spec)?, &path)?;
        files.push(path);
    }
    let grades = (0..5)
        .map(|g| GradePlan {
            name: format!("grade {g}"),
            cells: MAGNIFICATIONS
                .iter()
                .map(|m| CellPlan {
                    label: m.label.to_string(),
                    magnification: None,
                    maps: files.iter().cloned().map(MapSource::File).collect(),
                })
                .collect(),
            measured: None,
            measured_curve: None,
        })
        .collect();
    let paper_scale = StudyPlan {
        grades,
        reference_grade: "grade 0".into(),
        options: GlossStudyOptions::default(),
        measured_source: None,
        synthetic: true,
        skip_unreadable: false,
    };
    let start = Instant::now();
    run_study(&paper_scale, &read, &|_| true)?;
    let paper_scale_study_s = start.elapsed().as_secs_f64();
    Ok(StudyTimes {
        demo_s,
        demo_maps: demo.map_count(),
        representative_s,
        representative_windows: representative.windows.iter().map(|r| r.count).sum(),
        paper_scale_study_s,
        paper_scale_maps: paper_scale.map_count(),
    })
}

fn tempfile_dir() -> anyhow::Result<std::path::PathBuf> {
    let dir = std::env::temp_dir().join(format!("gonio-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}
