//! `gonio trace FILE --measured CURVE.csv`: the options that read a measured curve
//! (formats::measured_curve) and the report of its agreement with the traced indicatrix
//! (study::curve_agreement).

use crate::formats::{
    read_measured_curves, AngleReference, AngleUnit, ColumnChoice, MeasuredCsvOptions,
};
use crate::study::curve_agreement::{curve_agreement, CurveAgreement};
use anyhow::Context;
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum AngleUnitArg {
    /// Radians when the angle column's header says `rad`, degrees otherwise.
    #[default]
    Auto,
    Deg,
    Rad,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum AngleFromArg {
    /// The surface normal (the tracer's viewing angle t).
    #[default]
    Normal,
    /// The specular direction (t = theta + angle).
    Specular,
}

/// The measured-curve options of `gonio trace`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct MeasuredArgs {
    /// A measured indicatrix (CSV or similar text: docs/conventions.md, "Measured curves") to
    /// compare with the traced one.
    #[arg(long, value_name = "CURVE.csv")]
    pub measured: Option<PathBuf>,
    /// Its value column: index from 0 or header name (default: the first that is not the angle
    /// or incidence column).
    #[arg(long, value_name = "N|NAME", requires = "measured")]
    pub measured_column: Option<String>,
    /// Its angle column: index from 0 or header name (default: the first column).
    #[arg(long, value_name = "N|NAME", requires = "measured")]
    pub measured_angle_column: Option<String>,
    /// A column of lamp angles (one curve per incidence; the one at --theta is compared).
    #[arg(long, value_name = "N|NAME", requires = "measured")]
    pub measured_incidence_column: Option<String>,
    /// Unit of its angles.
    #[arg(long, value_enum, default_value_t = AngleUnitArg::Auto, requires = "measured")]
    pub measured_angle_unit: AngleUnitArg,
    /// What its angles are measured from.
    #[arg(long, value_enum, default_value_t = AngleFromArg::Normal, requires = "measured")]
    pub measured_angle_from: AngleFromArg,
    /// Its angles are magnitudes: from the normal on the specular side, from the specular
    /// direction towards the normal.
    #[arg(long, requires = "measured")]
    pub measured_unsigned: bool,
}

/// The `measured` object of `gonio trace`'s JSON.
#[derive(Debug, Clone, Serialize)]
pub struct MeasuredReport {
    pub file: String,
    /// The value column compared (its header name, or `column N`).
    pub column: String,
    /// The comparison: peak ratio and offset, R², rms difference, width ratio, points used
    /// (absent when the curves could not be compared).
    #[serde(flatten)]
    pub agreement: Option<CurveAgreement>,
    /// Why the curves could not be compared (absent when they were).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub not_compared: Option<String>,
    /// Measured points in the curve.
    pub points: usize,
}

impl MeasuredArgs {
    fn options(&self, theta_deg: f64) -> MeasuredCsvOptions {
        let column = |c: &Option<String>| {
            c.as_deref().map(|s| match s.parse::<ColumnChoice>() {
                Ok(choice) => choice,
                Err(never) => match never {},
            })
        };
        MeasuredCsvOptions {
            angle_column: column(&self.measured_angle_column),
            value_columns: column(&self.measured_column).into_iter().collect(),
            incidence_column: column(&self.measured_incidence_column),
            angle_unit: match self.measured_angle_unit {
                AngleUnitArg::Auto => AngleUnit::Auto,
                AngleUnitArg::Deg => AngleUnit::Degrees,
                AngleUnitArg::Rad => AngleUnit::Radians,
            },
            angle_reference: match self.measured_angle_from {
                AngleFromArg::Normal => AngleReference::Normal,
                AngleFromArg::Specular => AngleReference::Specular,
            },
            unsigned: self.measured_unsigned,
            incidence_deg: Some(theta_deg),
        }
    }

    /// Reads the measured curve, when one is given, before anything is traced: its first value
    /// column unless one is chosen, and with an incidence column the curve at lamp angle
    /// `theta_deg`. A file that cannot be read, or has no curve at `theta_deg`, is an error.
    pub fn load(&self, theta_deg: f64) -> anyhow::Result<Option<MeasuredCurveInput>> {
        let Some(path) = &self.measured else {
            return Ok(None);
        };
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the measured curve {}", path.display()))?;
        let mut curves = read_measured_curves(&text, &self.options(theta_deg))
            .with_context(|| format!("cannot read the measured curve {}", path.display()))?;
        let index = if self.measured_incidence_column.is_some() {
            let found = curves.iter().position(|c| {
                c.incidence_deg
                    .is_some_and(|i| (i - theta_deg).abs() < 1e-6)
            });
            let Some(index) = found else {
                let mut incidences: Vec<String> = curves
                    .iter()
                    .filter_map(|c| c.incidence_deg.map(|i| format!("{i}")))
                    .collect();
                incidences.dedup();
                anyhow::bail!(
                    "{} has no curve at the lamp's {theta_deg} deg (its incidences: {}); trace \
                     with --theta at one of them",
                    path.display(),
                    incidences.join(", ")
                );
            };
            index
        } else {
            0
        };
        let curve = curves.swap_remove(index);
        Ok(Some(MeasuredCurveInput {
            file: path.display().to_string(),
            column: curve.name,
            points: curve.points,
        }))
    }
}

/// A measured curve read for `gonio trace`, waiting for the traced indicatrix.
#[derive(Debug, Clone)]
pub struct MeasuredCurveInput {
    file: String,
    column: String,
    points: Vec<[f64; 2]>,
}

impl MeasuredCurveInput {
    /// Its agreement with the traced `indicatrix` ([t_deg, value] pairs). When the two cannot
    /// be compared (a simulated curve with no positive peak, no measured angle inside the
    /// simulated ones) the report says why instead, and the trace is kept.
    pub fn compare(self, indicatrix: &[[f64; 2]]) -> MeasuredReport {
        let (agreement, not_compared) = match curve_agreement(indicatrix, &self.points) {
            Ok(agreement) => (Some(agreement), None),
            Err(error) => (None, Some(error.to_string())),
        };
        MeasuredReport {
            file: self.file,
            column: self.column,
            agreement,
            not_compared,
            points: self.points.len(),
        }
    }
}

impl MeasuredReport {
    /// The lines of `gonio trace`'s table.
    pub fn print(&self) {
        let Some(agreement) = &self.agreement else {
            println!(
                "  measured {} ({}): not compared: {}",
                self.file,
                self.column,
                self.not_compared.as_deref().unwrap_or("no agreement")
            );
            return;
        };
        let or_dash = |v: Option<f64>, digits: usize| {
            v.map_or_else(|| "-".to_string(), |v| format!("{v:.digits$}"))
        };
        println!(
            "  measured {} ({}): {} of {} points compared",
            self.file, self.column, agreement.points_used, self.points
        );
        println!(
            "    after peak normalisation: R² (y = x) {}  rms difference {:.4}  width ratio {}",
            or_dash(agreement.r2, 4),
            agreement.rms_difference,
            or_dash(agreement.width_ratio, 3)
        );
        println!(
            "    peak ratio {:.4e} (raw units: meaningful only if the measured values are energy fractions)  peak offset {:+.2} deg",
            agreement.peak_ratio, agreement.peak_offset_deg
        );
    }
}
