//! How a grade study is described: a JSON manifest, or a folder laid out as `DIR/GRADE/OBJECTIVE/*`,
//! and the goniometer's measured values (a table, or measured curves). Each gives a
//! [`StudyPlan`]; docs/cli.md's `gonio study` section documents the format with an example.
//!
//! ```json
//! {
//!   "reference_grade": "JET+",
//!   "geometry": { "theta_deg": 75, "aperture_deg": 2, "rays": 50000, "lamp": "paper" },
//!   "grades": [
//!     { "name": "JET+", "maps": { "x50": "JET+/x50/*.x3p", "x100": ["JET+/x100/a.x3p"] },
//!       "measured": { "max_indicatrix": 1.0 } },
//!     { "name": "C", "maps": { "x50": "C/x50/*.x3p", "x100": "C/x100/*.x3p" },
//!       "measured": { "max_indicatrix": 0.26 } }
//!   ]
//! }
//! ```
//!
//! Paths and patterns are relative to the manifest's folder. Measured maxima are normalised to the
//! reference grade's measured maximum when it has one, and are taken as already normalised (the
//! reference reading 1, as Table 2 prints it) when it has none. Measured curves (`"curve":
//! "c.csv"`, angle and value columns) give their maximum, normalised by the reference grade's
//! curve's maximum, and each objective's mean traced curve is compared with them point by point.

use super::gloss::{GlossStudyOptions, LampRadius};
use super::grade_study::{CellPlan, GradePlan, MapSource, StudyPlan};
use super::magnification::Magnification;
use super::model_choice::{ModelChoice, ModelRequest};
use super::multiscale::StudyError;
use crate::optics::{ComplexIndex, Material};
use crate::trace::TraceConfig;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Most maps a study may name: a bound for untrusted manifests and patterns (the paper's study
/// has 500).
pub const MAX_STUDY_MAPS: usize = 100_000;

/// Most bytes of a manifest or a table of measured values.
const MAX_MANIFEST_BYTES: u64 = 16 << 20;

/// The manifest as written (see the module documentation).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub reference_grade: String,
    #[serde(default)]
    pub geometry: Geometry,
    pub grades: Vec<ManifestGrade>,
    /// Words on where the measured values come from (instrument, date), for the report.
    #[serde(default)]
    pub measured_source: Option<String>,
}

/// The trace of every map, as `gonio gloss` takes it; absent fields take its defaults.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Geometry {
    pub theta_deg: f64,
    pub phi_deg: f64,
    pub aperture_deg: f64,
    pub rays: usize,
    /// "paper" (the paper's radius per objective where the spot fits, else fitted) or "fitted".
    pub lamp: String,
    /// One lamp radius for every map, µm (overrides `lamp`).
    pub lamp_radius_um: Option<f64>,
    pub n: f64,
    pub k: f64,
    pub max_bounces: u32,
    pub seed: u64,
    /// "trace" (the default), "auto", "facet" or "fresnel" (see [`crate::study::model_choice`]).
    pub model: ModelChoice,
    /// The relative precision of each map's gloss for `"model": "auto"`.
    pub precision: f64,
    /// Wavelength, nm (the Rayleigh exponent and the coherent part of Eq. 3).
    pub wavelength_nm: f64,
}

impl Default for Geometry {
    fn default() -> Self {
        let config = GlossStudyOptions::default().config;
        Geometry {
            theta_deg: config.lamp.theta.to_degrees(),
            phi_deg: 0.0,
            aperture_deg: config.receptor.aperture.to_degrees(),
            rays: config.rays,
            lamp: "paper".into(),
            lamp_radius_um: None,
            n: 1.5,
            k: 0.0,
            max_bounces: config.max_bounces,
            seed: config.seed,
            model: ModelChoice::Trace,
            precision: ModelRequest::default().precision,
            wavelength_nm: ModelRequest::default().wavelength_m * 1e9,
        }
    }
}

impl Geometry {
    /// The study options this geometry gives.
    pub fn options(&self) -> Result<GlossStudyOptions, String> {
        let material = Material::from_index(ComplexIndex::new(self.n, self.k))
            .map_err(|e| format!("geometry: {e}"))?;
        let lamp_radius = match (self.lamp_radius_um, self.lamp.as_str()) {
            (Some(radius), _) => LampRadius::Fixed(radius * 1e-6),
            (None, "paper") => LampRadius::Paper,
            (None, "fitted") => LampRadius::Fitted,
            (None, other) => {
                return Err(format!(
                "geometry: lamp {other:?} is not \"paper\" or \"fitted\" (or give lamp_radius_um)"
            ))
            }
        };
        let options = GlossStudyOptions {
            config: TraceConfig::goniometer(
                self.theta_deg,
                self.phi_deg,
                self.aperture_deg,
                self.rays,
                material,
                self.max_bounces,
                self.seed,
            ),
            lamp_radius,
            model: ModelRequest {
                choice: self.model,
                precision: self.precision,
                wavelength_m: self.wavelength_nm * 1e-9,
                ..ModelRequest::default()
            },
        };
        options.validate().map_err(|e| format!("geometry: {e}"))?;
        Ok(options)
    }
}

/// One grade of a manifest.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManifestGrade {
    pub name: String,
    /// Per objective label ("x50", or any label), one pattern or a list of files and patterns.
    pub maps: BTreeMap<String, OneOrMany>,
    #[serde(default)]
    pub measured: Option<MeasuredEntry>,
}

/// A single string or a list of them.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum OneOrMany {
    One(String),
    Many(Vec<String>),
}

impl OneOrMany {
    fn items(&self) -> &[String] {
        match self {
            OneOrMany::One(item) => std::slice::from_ref(item),
            OneOrMany::Many(items) => items,
        }
    }
}

/// A grade's measured value: the goniometer's maximum indicatrix, or a measured curve.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasuredEntry {
    #[serde(default)]
    pub max_indicatrix: Option<f64>,
    /// A CSV file of the measured indicatrix (angle_deg, value), relative to the manifest.
    #[serde(default)]
    pub curve: Option<String>,
}

/// Reads at most [`MAX_MANIFEST_BYTES`] of a text file.
fn read_text(path: &Path) -> Result<String, StudyError> {
    let failed = |message: String| StudyError::Manifest {
        path: path.display().to_string(),
        message,
    };
    let size = std::fs::metadata(path)
        .map_err(|e| failed(e.to_string()))?
        .len();
    if size > MAX_MANIFEST_BYTES {
        return Err(failed(format!(
            "{size} bytes is more than a study file may have ({MAX_MANIFEST_BYTES})"
        )));
    }
    std::fs::read_to_string(path).map_err(|e| failed(e.to_string()))
}

/// The plan a manifest file describes.
pub fn plan_from_manifest(path: &Path) -> Result<StudyPlan, StudyError> {
    let failed = |message: String| StudyError::Manifest {
        path: path.display().to_string(),
        message,
    };
    let manifest: Manifest =
        serde_json::from_str(&read_text(path)?).map_err(|e| failed(e.to_string()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let options = manifest.geometry.options().map_err(failed)?;
    let mut grades = Vec::with_capacity(manifest.grades.len());
    let mut curves = Vec::new();
    let mut values = Vec::new();
    let mut count = 0usize;
    for grade in &manifest.grades {
        let mut cells = Vec::with_capacity(grade.maps.len());
        for (label, items) in &grade.maps {
            let mut maps = Vec::new();
            for item in items.items() {
                let found = expand(base, item).map_err(|message| {
                    failed(format!("grade {:?} at {label}: {message}", grade.name))
                })?;
                count += found.len();
                if count > MAX_STUDY_MAPS {
                    return Err(failed(format!(
                        "more than {MAX_STUDY_MAPS} maps: split the study"
                    )));
                }
                maps.extend(found.into_iter().map(MapSource::File));
            }
            cells.push(cell(label, maps));
        }
        match &grade.measured {
            Some(MeasuredEntry {
                max_indicatrix: Some(_),
                curve: Some(_),
            }) => {
                return Err(failed(format!(
                    "grade {:?}: give max_indicatrix or curve, not both",
                    grade.name
                )))
            }
            Some(MeasuredEntry {
                max_indicatrix: Some(value),
                ..
            }) => values.push((grade.name.clone(), *value)),
            Some(MeasuredEntry {
                curve: Some(curve), ..
            }) => curves.push((grade.name.clone(), base.join(curve))),
            _ => {}
        }
        grades.push(GradePlan {
            name: grade.name.clone(),
            cells,
            measured: None,
            measured_curve: None,
        });
    }
    let mut plan = StudyPlan {
        grades,
        reference_grade: manifest.reference_grade.clone(),
        options,
        measured_source: manifest.measured_source.clone(),
        synthetic: false,
        skip_unreadable: false,
    };
    if !values.is_empty() && !curves.is_empty() {
        return Err(failed(
            "measured values are maxima for some grades and curves for others: use one kind, \
             so that they are normalised alike"
                .into(),
        ));
    }
    if !curves.is_empty() {
        if !curves
            .iter()
            .any(|(grade, _)| *grade == manifest.reference_grade)
        {
            return Err(failed(format!(
                "the grades' measured curves are in the instrument's unit: the reference grade \
                 {:?} needs a curve too, to normalise them by",
                manifest.reference_grade
            )));
        }
        let read = read_curves(&curves)?;
        values = read
            .iter()
            .map(|(grade, curve)| (grade.clone(), curve.max_value()))
            .collect();
        for (name, curve) in read {
            if let Some(grade) = plan.grades.iter_mut().find(|g| g.name == name) {
                grade.measured_curve = Some(curve.points);
            }
        }
    }
    if !values.is_empty() {
        set_measured(&mut plan, &values).map_err(failed)?;
        if plan.measured_source.is_none() {
            plan.measured_source = Some(format!("the manifest {}", path.display()));
        }
    }
    plan.validate().map_err(|e| match e {
        StudyError::InvalidParameter(message) => failed(message),
        other => other,
    })?;
    Ok(plan)
}

/// A cell for `label`: the paper's objective when the label names one.
fn cell(label: &str, maps: Vec<MapSource>) -> CellPlan {
    CellPlan {
        label: label.to_string(),
        magnification: Magnification::from_label(label).map(|m| f64::from(m.factor)),
        maps,
    }
}

/// The files `item` names relative to `base`: a path that must exist, or a pattern (`*`, `?`,
/// `[...]`) that must match at least one file; matches are sorted.
fn expand(base: &Path, item: &str) -> Result<Vec<PathBuf>, String> {
    let joined = base.join(item);
    if !item.contains(['*', '?', '[']) {
        return if joined.is_file() {
            Ok(vec![joined])
        } else {
            Err(format!("{} is not a file", joined.display()))
        };
    }
    let pattern = joined.to_string_lossy().to_string();
    let entries = glob::glob(&pattern).map_err(|e| format!("pattern {item:?}: {e}"))?;
    let mut files = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| format!("pattern {item:?}: {e}"))?;
        if path.is_file() {
            files.push(path);
        }
        if files.len() > MAX_STUDY_MAPS {
            return Err(format!(
                "pattern {item:?} matches more than {MAX_STUDY_MAPS} files"
            ));
        }
    }
    if files.is_empty() {
        return Err(format!(
            "pattern {item:?} matches no file (in {})",
            base.display()
        ));
    }
    files.sort();
    Ok(files)
}

/// The plan of a folder laid out as `dir/GRADE/OBJECTIVE/*` (every file of every objective folder,
/// sorted; hidden entries skipped), with `reference` as the reference grade (default: JET+ when
/// there is such a folder). A `measured.csv` beside the grade folders (columns `grade` and
/// `max_indicatrix`) gives the measured values.
pub fn plan_from_folder(
    dir: &Path,
    reference: Option<&str>,
    options: GlossStudyOptions,
) -> Result<StudyPlan, StudyError> {
    let failed = |message: String| StudyError::Manifest {
        path: dir.display().to_string(),
        message,
    };
    let mut grades = Vec::new();
    let mut count = 0usize;
    for grade_dir in sorted_entries(dir).map_err(&failed)? {
        if !grade_dir.is_dir() {
            continue;
        }
        let name = file_name(&grade_dir);
        let mut cells = Vec::new();
        for objective_dir in sorted_entries(&grade_dir).map_err(&failed)? {
            if !objective_dir.is_dir() {
                continue;
            }
            let files: Vec<PathBuf> = sorted_entries(&objective_dir)
                .map_err(&failed)?
                .into_iter()
                .filter(|p| p.is_file())
                .collect();
            let label = file_name(&objective_dir);
            if files.is_empty() {
                return Err(failed(format!(
                    "grade {name:?} at {label}: the folder has no file"
                )));
            }
            count += files.len();
            if count > MAX_STUDY_MAPS {
                return Err(failed(format!(
                    "more than {MAX_STUDY_MAPS} maps: split the study"
                )));
            }
            cells.push(cell(
                &label,
                files.into_iter().map(MapSource::File).collect(),
            ));
        }
        if cells.is_empty() {
            return Err(failed(format!(
                "grade {name:?} has no objective folder ({}/{name}/OBJECTIVE/files)",
                dir.display()
            )));
        }
        grades.push(GradePlan {
            name,
            cells,
            measured: None,
            measured_curve: None,
        });
    }
    if grades.is_empty() {
        return Err(failed(
            "no grade folder: lay the maps out as DIR/GRADE/OBJECTIVE/files, or give a manifest"
                .into(),
        ));
    }
    let reference_grade = match reference {
        Some(name) => name.to_string(),
        None if grades.iter().any(|g| g.name == "JET+") => "JET+".to_string(),
        None => {
            return Err(failed(format!(
                "name the reference grade with --reference (one of {})",
                grades
                    .iter()
                    .map(|g| g.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )))
        }
    };
    let mut plan = StudyPlan {
        grades,
        reference_grade,
        options,
        measured_source: None,
        synthetic: false,
        skip_unreadable: false,
    };
    let table = dir.join("measured.csv");
    if table.is_file() {
        let values = read_measured_table(&table)?;
        set_measured(&mut plan, &values).map_err(|message| StudyError::Manifest {
            path: table.display().to_string(),
            message,
        })?;
        plan.measured_source = Some(table.display().to_string());
    }
    plan.validate().map_err(|e| match e {
        StudyError::InvalidParameter(message) => failed(message),
        other => other,
    })?;
    Ok(plan)
}

fn sorted_entries(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| !file_name(p).starts_with('.'))
        .collect();
    entries.sort();
    Ok(entries)
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default()
}

/// A table of measured maxima: a CSV with a header naming the columns `grade` and
/// `max_indicatrix` (others are ignored), one grade a row.
pub fn read_measured_table(path: &Path) -> Result<Vec<(String, f64)>, StudyError> {
    let failed = |message: String| StudyError::Manifest {
        path: path.display().to_string(),
        message,
    };
    let text = read_text(path)?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let headers = reader.headers().map_err(|e| failed(e.to_string()))?.clone();
    let column = |name: &str| {
        headers
            .iter()
            .position(|h| h.eq_ignore_ascii_case(name))
            .ok_or_else(|| {
                failed(format!(
                    "no column {name:?} (the header has: {})",
                    headers.iter().collect::<Vec<_>>().join(", ")
                ))
            })
    };
    let (grade_column, value_column) = (column("grade")?, column("max_indicatrix")?);
    let mut values = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let record = record.map_err(|e| failed(e.to_string()))?;
        let line = k + 2;
        let grade = record.get(grade_column).unwrap_or("").to_string();
        let text = record.get(value_column).unwrap_or("");
        let value: f64 = text.parse().map_err(|_| {
            failed(format!(
                "line {line}: max_indicatrix {text:?} is not a number"
            ))
        })?;
        values.push((grade, value));
    }
    if values.is_empty() {
        return Err(failed("no measured value".into()));
    }
    Ok(values)
}

/// Each grade's measured curve.
fn read_curves(
    curves: &[(String, PathBuf)],
) -> Result<Vec<(String, crate::formats::MeasuredCurve)>, StudyError> {
    curves
        .iter()
        .map(|(grade, path)| {
            let curve = crate::formats::parse_measured_csv(&read_text(path)?).map_err(|e| {
                StudyError::Manifest {
                    path: path.display().to_string(),
                    message: format!("measured curve of grade {grade:?}: {e}"),
                }
            })?;
            Ok((grade.clone(), curve))
        })
        .collect()
}

/// Sets each grade's measured normalised maximum from `values` (grade, maximum): divided by the
/// reference grade's value when it has one; taken as normalised already (the reference reading 1)
/// when it has none.
pub fn set_measured(plan: &mut StudyPlan, values: &[(String, f64)]) -> Result<(), String> {
    for (grade, value) in values {
        if !plan.grades.iter().any(|g| g.name == *grade) {
            return Err(format!("measured grade {grade:?} is not in the study"));
        }
        if !(value.is_finite() && *value > 0.0) {
            return Err(format!(
                "grade {grade:?}: the measured maximum {value} must be positive"
            ));
        }
    }
    let reference = values
        .iter()
        .find(|(g, _)| *g == plan.reference_grade)
        .map(|(_, v)| *v)
        .unwrap_or(1.0);
    let reference_grade = plan.reference_grade.clone();
    for grade in &mut plan.grades {
        grade.measured = values
            .iter()
            .find(|(g, _)| *g == grade.name)
            .map(|(_, v)| v / reference)
            .or((grade.name == reference_grade).then_some(1.0));
    }
    Ok(())
}
