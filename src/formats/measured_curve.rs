//! Measured indicatrices from goniometer exports (CSV and similar text): the reader
//! [`read_measured_curves`] and its [`MeasuredCsvOptions`], and the simple default
//! [`parse_measured_csv`] (the first curve of a file read with the default options).
//!
//! What it handles (docs/conventions.md, "Measured curves"):
//!
//! - delimiters `,` `;` tab, or runs of spaces, detected from the first lines; with `;`, tab or
//!   spaces as the delimiter a comma inside a number is a decimal comma (`1,5;0,23`);
//! - comment lines (`#`, `//`, `%`) and blank lines anywhere; free-text lines before the data
//!   (instrument, date...), the last of them with as many fields as the widest data line (else
//!   the last with several fields) being the header; a short data line has no value in the
//!   columns it lacks;
//! - the angle column and the value column(s) by index (from 0) or header name, several value
//!   columns (one curve each, named by the header), an incidence-angle column (one curve per
//!   incidence and value column);
//! - angles in degrees or radians, measured from the normal or from the specular direction,
//!   signed or unsigned, converted to the tracer's signed viewing angle t in degrees.

/// A measured curve.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredCurve {
    /// (t_deg, value) in file order: t the tracer's signed viewing angle (docs/conventions.md,
    /// "Viewing directions"), the value in the instrument's unit.
    pub points: Vec<[f64; 2]>,
    /// The header's column names, when the file has one.
    pub columns: Vec<String>,
    /// The value column's name (its header, or `column N` without one).
    pub name: String,
    /// The lamp's polar angle of this curve, degrees: from the incidence column, or the one the
    /// options gave (None when neither).
    pub incidence_deg: Option<f64>,
}

impl MeasuredCurve {
    /// Largest value (the normalisation of the paper's comparisons).
    pub fn max_value(&self) -> f64 {
        self.points
            .iter()
            .map(|p| p[1])
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Why a measured-curve file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeasuredCurveError {
    #[error("line {line}: expected numbers, found {found:?}")]
    BadLine { line: usize, found: String },
    #[error("line {line}: column {column} ({name}) holds {found:?}, not a number")]
    BadNumber {
        line: usize,
        column: usize,
        name: String,
        found: String,
    },
    #[error("line {line}: {found} fields, but column {column} is asked for")]
    MissingField {
        line: usize,
        found: usize,
        column: usize,
    },
    #[error("no data points (expected lines of angle and value)")]
    Empty,
    #[error(
        "line {line}: angle {angle} deg is outside [-90, 90] (as a viewing angle from the normal)"
    )]
    AngleOutOfRange { line: usize, angle: f64 },
    #[error("no column {wanted:?} (the columns: {available})")]
    NoSuchColumn { wanted: String, available: String },
    #[error("the file has one column only: it needs an angle and a value")]
    OneColumn,
    #[error(
        "angles measured from the specular direction need the lamp's angle: give it, or an \
         incidence column"
    )]
    NeedsIncidence,
}

/// Which column: by index from 0, or by its header name (case and surrounding spaces ignored).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ColumnChoice {
    Index(usize),
    Name(String),
}

impl std::str::FromStr for ColumnChoice {
    type Err = std::convert::Infallible;
    /// A number is an index, anything else a name.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.trim().parse::<usize>() {
            Ok(index) => ColumnChoice::Index(index),
            Err(_) => ColumnChoice::Name(s.trim().to_string()),
        })
    }
}

/// The unit of the file's angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AngleUnit {
    /// Radians when the angle column's header says `rad`, degrees otherwise.
    #[default]
    Auto,
    Degrees,
    Radians,
}

/// What the file's angles are measured from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AngleReference {
    /// The surface normal: the tracer's t itself.
    #[default]
    Normal,
    /// The specular direction: t = theta + angle.
    Specular,
}

/// How [`read_measured_curves`] reads a file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeasuredCsvOptions {
    /// The angle column (default: the first).
    pub angle_column: Option<ColumnChoice>,
    /// The value columns (default: every column but the angle and incidence ones).
    pub value_columns: Vec<ColumnChoice>,
    /// A column holding the lamp's polar angle (degrees, or the angle unit): one curve per value.
    pub incidence_column: Option<ColumnChoice>,
    pub angle_unit: AngleUnit,
    pub angle_reference: AngleReference,
    /// Unsigned angles are magnitudes: from the normal, on the specular side (t = |a|); from the
    /// specular direction, towards the normal (t = theta - |a|), where a goniometer at an
    /// oblique incidence has room to scan.
    pub unsigned: bool,
    /// The lamp's polar angle, degrees, for files without an incidence column (needed for angles
    /// from the specular direction).
    pub incidence_deg: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Delimiter {
    Char(char),
    Spaces,
}

fn is_comment(line: &str) -> bool {
    line.starts_with('#') || line.starts_with("//") || line.starts_with('%')
}

/// The delimiter of the first content lines: tab, then `;`, then `,`, else spaces.
fn detect_delimiter<'a>(lines: impl Iterator<Item = &'a str>) -> Delimiter {
    let sample: Vec<&str> = lines.take(20).collect();
    for c in ['\t', ';', ','] {
        if sample.iter().any(|l| l.contains(c)) {
            return Delimiter::Char(c);
        }
    }
    Delimiter::Spaces
}

fn split(line: &str, delimiter: Delimiter) -> Vec<String> {
    let fields: Vec<&str> = match delimiter {
        Delimiter::Char(c) => line.split(c).collect(),
        Delimiter::Spaces => line.split_whitespace().collect(),
    };
    let mut fields: Vec<String> = fields
        .iter()
        .map(|f| f.trim().trim_matches('"').trim().to_string())
        .collect();
    // A trailing delimiter adds no column.
    while fields.len() > 1 && fields.last().is_some_and(|f| f.is_empty()) {
        fields.pop();
    }
    fields
}

/// A field as a number: empty is None (no value), a decimal comma is read where the delimiter is
/// not a comma.
fn number(field: &str, delimiter: Delimiter) -> Option<Option<f64>> {
    if field.is_empty() {
        return Some(None);
    }
    let text = if delimiter != Delimiter::Char(',') && field.contains(',') && !field.contains('.') {
        field.replace(',', ".")
    } else {
        field.to_string()
    };
    text.parse::<f64>().ok().filter(|v| v.is_finite()).map(Some)
}

fn find_column(
    choice: &ColumnChoice,
    header: &[String],
    width: usize,
) -> Result<usize, MeasuredCurveError> {
    let available = || {
        if header.is_empty() {
            format!("{width} unnamed, by index 0 to {}", width.saturating_sub(1))
        } else {
            header
                .iter()
                .enumerate()
                .map(|(k, h)| format!("{k}: {h}"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    match choice {
        ColumnChoice::Index(k) if *k < width => Ok(*k),
        ColumnChoice::Name(name) => header
            .iter()
            .position(|h| h.trim().eq_ignore_ascii_case(name.trim()))
            .ok_or_else(|| MeasuredCurveError::NoSuchColumn {
                wanted: name.clone(),
                available: available(),
            }),
        ColumnChoice::Index(k) => Err(MeasuredCurveError::NoSuchColumn {
            wanted: k.to_string(),
            available: available(),
        }),
    }
}

/// Reads every curve of a measured-curve file: one per value column (and per incidence, with an
/// incidence column), in column order (then in order of first appearance of the incidence).
pub fn read_measured_curves(
    text: &str,
    options: &MeasuredCsvOptions,
) -> Result<Vec<MeasuredCurve>, MeasuredCurveError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let content = text
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !is_comment(l));
    let delimiter = detect_delimiter(content.clone().map(|(_, l)| l));
    // Lines before the first all-numeric line are free text; the header is the last of them
    // with as many fields as that line.
    let mut preamble: Vec<Vec<String>> = Vec::new();
    let mut rows: Vec<(usize, Vec<Option<f64>>, String)> = Vec::new();
    let mut width = 0;
    for (line, raw) in content {
        let fields = split(raw, delimiter);
        let numbers: Option<Vec<Option<f64>>> =
            fields.iter().map(|f| number(f, delimiter)).collect();
        match numbers {
            Some(values) if values.iter().any(Option::is_some) => {
                width = width.max(values.len());
                rows.push((line, values, raw.chars().take(60).collect()));
            }
            _ if rows.is_empty() => preamble.push(fields),
            _ => {
                // A text field in a data line: say which column when it is one of ours.
                return Err(bad_data_line(
                    line, raw, &fields, delimiter, &preamble, width,
                ));
            }
        }
    }
    if rows.is_empty() {
        return Err(MeasuredCurveError::Empty);
    }
    let header = header_of(&preamble, width);
    if width < 2 {
        return Err(MeasuredCurveError::OneColumn);
    }
    let angle = match &options.angle_column {
        Some(choice) => find_column(choice, &header, width)?,
        None => 0,
    };
    let incidence = match &options.incidence_column {
        Some(choice) => Some(find_column(choice, &header, width)?),
        None => None,
    };
    let values: Vec<usize> = if options.value_columns.is_empty() {
        (0..width)
            .filter(|&k| k != angle && Some(k) != incidence)
            .collect()
    } else {
        options
            .value_columns
            .iter()
            .map(|c| find_column(c, &header, width))
            .collect::<Result<_, _>>()?
    };
    let radians = match options.angle_unit {
        AngleUnit::Radians => true,
        AngleUnit::Degrees => false,
        AngleUnit::Auto => header
            .get(angle)
            .is_some_and(|h| h.to_ascii_lowercase().contains("rad")),
    };
    let to_degrees = |a: f64| if radians { a.to_degrees() } else { a };
    let name_of = |k: usize| {
        header
            .get(k)
            .filter(|h| !h.is_empty())
            .cloned()
            .unwrap_or_else(|| format!("column {k}"))
    };
    // (incidence, value column) -> curve, in order of appearance.
    let mut curves: Vec<MeasuredCurve> = Vec::new();
    // The angle and incidence fields must be there; a short line has no value in the value
    // columns it lacks.
    let needed = incidence.map_or(angle, |k| k.max(angle));
    for (line, row, _) in &rows {
        if row.len() <= needed {
            return Err(MeasuredCurveError::MissingField {
                line: *line,
                found: row.len(),
                column: needed,
            });
        }
        let Some(raw_angle) = row[angle] else {
            continue;
        };
        let theta = match incidence {
            Some(k) => match row[k] {
                Some(v) => Some(to_degrees(v)),
                None => continue,
            },
            None => options.incidence_deg,
        };
        let a = to_degrees(raw_angle);
        let t = match (options.angle_reference, options.unsigned) {
            (AngleReference::Normal, false) => a,
            (AngleReference::Normal, true) => a.abs(),
            (AngleReference::Specular, unsigned) => {
                let theta = theta.ok_or(MeasuredCurveError::NeedsIncidence)?;
                if unsigned {
                    theta - a.abs()
                } else {
                    theta + a
                }
            }
        };
        if !(-90.0..=90.0).contains(&t) {
            return Err(MeasuredCurveError::AngleOutOfRange {
                line: *line,
                angle: t,
            });
        }
        for &k in &values {
            let Some(value) = row.get(k).copied().flatten() else {
                continue;
            };
            let name = name_of(k);
            let position = curves
                .iter()
                .position(|c| c.name == name && c.incidence_deg == theta);
            let curve = match position {
                Some(p) => &mut curves[p],
                None => {
                    curves.push(MeasuredCurve {
                        points: Vec::new(),
                        columns: header.clone(),
                        name,
                        incidence_deg: theta,
                    });
                    curves.last_mut().expect("just pushed")
                }
            };
            curve.points.push([t, value]);
        }
    }
    if curves.is_empty() {
        return Err(MeasuredCurveError::Empty);
    }
    Ok(curves)
}

/// The header among the free-text lines before the data: the last with as many fields as the
/// widest data line, else the last with more than one field.
fn header_of(preamble: &[Vec<String>], width: usize) -> Vec<String> {
    preamble
        .iter()
        .rev()
        .find(|f| f.len() == width)
        .or_else(|| preamble.iter().rev().find(|f| f.len() > 1))
        .cloned()
        .unwrap_or_default()
}

fn bad_data_line(
    line: usize,
    raw: &str,
    fields: &[String],
    delimiter: Delimiter,
    preamble: &[Vec<String>],
    width: usize,
) -> MeasuredCurveError {
    let header = header_of(preamble, width);
    match fields.iter().position(|f| number(f, delimiter).is_none()) {
        Some(column) => MeasuredCurveError::BadNumber {
            line,
            column,
            name: header
                .get(column)
                .cloned()
                .unwrap_or_else(|| format!("column {column}")),
            found: fields[column].chars().take(40).collect(),
        },
        None => MeasuredCurveError::BadLine {
            line,
            found: raw.chars().take(60).collect(),
        },
    }
}

/// Parses a measured-curve file with the default options and returns its first curve: the
/// first column as the angle t in degrees from the normal, the second as the value.
pub fn parse_measured_csv(text: &str) -> Result<MeasuredCurve, MeasuredCurveError> {
    let mut curves = read_measured_curves(text, &MeasuredCsvOptions::default())?;
    Ok(curves.swap_remove(0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_comments_and_separators() {
        let curve = parse_measured_csv(
            "# goniometer run 3\nangle_deg,value,sd\n70,0.1,0.01\n75,0.5\n80,0.2,0.02\n",
        )
        .unwrap();
        assert_eq!(curve.points, vec![[70.0, 0.1], [75.0, 0.5], [80.0, 0.2]]);
        assert_eq!(curve.columns, ["angle_deg", "value", "sd"]);
        assert_eq!(curve.name, "value");
        assert_eq!(curve.max_value(), 0.5);
        let spaces = parse_measured_csv("70 0.1\n  75   0.5\n").unwrap();
        assert_eq!(spaces.points, vec![[70.0, 0.1], [75.0, 0.5]]);
        assert_eq!(spaces.name, "column 1");
    }

    #[test]
    fn garbage_is_refused_with_the_line() {
        assert_eq!(
            parse_measured_csv("a,b\n1,2\nx,y\n"),
            Err(MeasuredCurveError::BadNumber {
                line: 3,
                column: 0,
                name: "a".into(),
                found: "x".into()
            })
        );
        assert_eq!(
            parse_measured_csv("angle,value\n"),
            Err(MeasuredCurveError::Empty)
        );
        assert!(matches!(
            parse_measured_csv("100,1\n"),
            Err(MeasuredCurveError::AngleOutOfRange { line: 1, .. })
        ));
        assert_eq!(
            parse_measured_csv("1\n2\n"),
            Err(MeasuredCurveError::OneColumn)
        );
    }

    #[test]
    fn decimal_commas_need_another_delimiter() {
        let curve = parse_measured_csv("Winkel;Wert\n70,5;0,25\n71;1,5e-1\n").unwrap();
        assert_eq!(curve.points, vec![[70.5, 0.25], [71.0, 0.15]]);
        // With commas as the delimiter, "1,5" is two fields.
        let curve = parse_measured_csv("1,5\n2,6\n").unwrap();
        assert_eq!(curve.points, vec![[1.0, 5.0], [2.0, 6.0]]);
    }

    #[test]
    fn columns_by_name_or_index_and_clear_errors() {
        let text = "t;a;b\n1;2;3\n4;5;6\n";
        let options = MeasuredCsvOptions {
            angle_column: Some("T".parse().unwrap()),
            value_columns: vec!["2".parse().unwrap()],
            ..MeasuredCsvOptions::default()
        };
        let curves = read_measured_curves(text, &options).unwrap();
        assert_eq!(curves.len(), 1);
        assert_eq!(curves[0].name, "b");
        assert_eq!(curves[0].points, vec![[1.0, 3.0], [4.0, 6.0]]);
        let missing = MeasuredCsvOptions {
            value_columns: vec![ColumnChoice::Name("c".into())],
            ..MeasuredCsvOptions::default()
        };
        let error = read_measured_curves(text, &missing)
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("\"c\"") && error.contains("0: t, 1: a, 2: b"),
            "{error}"
        );
        let specular = MeasuredCsvOptions {
            angle_reference: AngleReference::Specular,
            ..MeasuredCsvOptions::default()
        };
        assert_eq!(
            read_measured_curves(text, &specular),
            Err(MeasuredCurveError::NeedsIncidence)
        );
        let angle_last = MeasuredCsvOptions {
            angle_column: Some(ColumnChoice::Index(1)),
            ..MeasuredCsvOptions::default()
        };
        assert!(matches!(
            read_measured_curves("a;t\n1;2\n3\n", &angle_last),
            Err(MeasuredCurveError::MissingField { line: 3, .. })
        ));
    }
}
