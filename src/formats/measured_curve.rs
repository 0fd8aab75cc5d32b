//! Measured indicatrices from CSV: `angle_deg,value[,more columns]`, one point a line.
//!
//! A header line, blank lines and `#` comments are skipped; separators may be commas, semicolons,
//! tabs or spaces. Only the first two columns are used (the angle t in degrees on the same scale as
//! the tracer's viewing angle, and the signal in any unit: curves are normalised before plotting).

/// A measured curve.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredCurve {
    /// (angle_deg, value) in file order.
    pub points: Vec<[f64; 2]>,
    /// The header's column names, when the file has one.
    pub columns: Vec<String>,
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

/// Why a CSV could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeasuredCurveError {
    #[error("line {line}: expected two numbers (angle_deg, value), found {found:?}")]
    BadLine { line: usize, found: String },
    #[error("no data points (expected lines of angle_deg,value)")]
    Empty,
    #[error("line {line}: angle {angle} deg is outside [-90, 90]")]
    AngleOutOfRange { line: usize, angle: f64 },
}

fn fields(line: &str) -> Vec<&str> {
    line.split(|c: char| c == ',' || c == ';' || c == '\t' || c.is_whitespace())
        .filter(|f| !f.is_empty())
        .collect()
}

/// Parses a measured-curve CSV.
pub fn parse_measured_csv(text: &str) -> Result<MeasuredCurve, MeasuredCurveError> {
    let mut points = Vec::new();
    let mut columns = Vec::new();
    for (index, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let parts = fields(line);
        let numbers: Option<Vec<f64>> = parts
            .iter()
            .take(2)
            .map(|p| p.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect();
        match numbers {
            Some(values) if values.len() == 2 => {
                if values[0].abs() > 90.0 {
                    return Err(MeasuredCurveError::AngleOutOfRange {
                        line: index + 1,
                        angle: values[0],
                    });
                }
                points.push([values[0], values[1]]);
            }
            _ if points.is_empty() && columns.is_empty() => {
                // The header.
                columns = parts.iter().map(|p| p.to_string()).collect();
            }
            _ => {
                return Err(MeasuredCurveError::BadLine {
                    line: index + 1,
                    found: line.chars().take(60).collect(),
                })
            }
        }
    }
    if points.is_empty() {
        return Err(MeasuredCurveError::Empty);
    }
    Ok(MeasuredCurve { points, columns })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_comments_and_separators() {
        let curve = parse_measured_csv(
            "# goniometer run 3\nangle_deg,value,sd\n70,0.1,0.01\n75;0.5\n80\t0.2\n",
        )
        .unwrap();
        assert_eq!(curve.points, vec![[70.0, 0.1], [75.0, 0.5], [80.0, 0.2]]);
        assert_eq!(curve.columns, ["angle_deg", "value", "sd"]);
        assert_eq!(curve.max_value(), 0.5);
    }

    #[test]
    fn garbage_is_refused_with_the_line() {
        assert_eq!(
            parse_measured_csv("a,b\n1,2\nx,y\n"),
            Err(MeasuredCurveError::BadLine {
                line: 3,
                found: "x,y".into()
            })
        );
        assert_eq!(
            parse_measured_csv("angle,value\n"),
            Err(MeasuredCurveError::Empty)
        );
        assert!(parse_measured_csv("100,1\n").is_err());
    }
}
