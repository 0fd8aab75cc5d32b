//! `x y z` triplets, one point per line, on a regular grid (any order; missing points allowed).
//!
//! The unique x and y values (equal within 1e-6 of the axis's range) must sit on grids of
//! constant step, again within 1e-6 of the range; a point cloud that is not on such a grid is
//! refused with [`FormatError::NotAnArealMap`] rather than interpolated. Grid points without a
//! line in the file are masked. The three columns share one unit: [`ReadOptions::z_scale`]
//! (metres per unit) scales x, y and z alike; without it all are taken as metres, with a warning.

use super::ascii_matrix::text_table;
use super::{build_map, FormatError, ReadOptions};
use crate::surface::HeightMap;

const FORMAT: &str = "XYZ";

/// A grid holding fewer points than 1 in this many cells is no grid but a sparse cloud.
const MIN_FILL_RATIO: usize = 100;

/// Whether the first kilobytes are lines of exactly three numbers.
pub(crate) fn detect(bytes: &[u8]) -> bool {
    let sniff = text_table::sniff(bytes);
    sniff.other_lines == 0
        && sniff.uniform_columns() == Some(3)
        && sniff.numeric_line_lengths.len() >= 2
}

/// One axis of the grid: position of index 0, step and number of points.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    origin: f64,
    step: f64,
    count: usize,
    tolerance: f64,
}

impl Axis {
    /// Grid index of a coordinate of this axis (the coordinate is one the axis was built from).
    fn index(&self, value: f64) -> usize {
        let k = ((value - self.origin) / self.step).round();
        if k <= 0.0 {
            0
        } else {
            (k as usize).min(self.count - 1)
        }
    }
}

fn off_grid(detail: String) -> FormatError {
    FormatError::not_areal(
        FORMAT,
        format!("points do not lie on a regular grid ({detail})"),
    )
}

/// Finds the regular grid the coordinates lie on.
fn axis(values: &[f64], name: &str, max_points: u64) -> Result<Axis, FormatError> {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let (Some(&min), Some(&max)) = (sorted.first(), sorted.last()) else {
        return Err(FormatError::corrupt(FORMAT, "the file holds no point"));
    };
    let range = max - min;
    if !range.is_finite() {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the {name} coordinates span {min} to {max}"),
        ));
    }
    if range <= 0.0 {
        return Err(FormatError::not_areal(
            FORMAT,
            format!("all points have {name} = {min}: the file holds a profile"),
        ));
    }
    let tolerance = 1e-6 * range;
    let mut unique = vec![min];
    let mut cluster_start = min;
    for &v in &sorted {
        if v - cluster_start > tolerance {
            unique.push(v);
            cluster_start = v;
        }
    }
    let min_gap = unique
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    // Index of every unique value, from the local gaps (robust to rounding over many steps).
    let mut indices = Vec::with_capacity(unique.len());
    let mut index = 0.0f64;
    indices.push(index);
    for w in unique.windows(2) {
        index += ((w[1] - w[0]) / min_gap).round();
        if index >= max_points as f64 {
            return Err(off_grid(format!(
                "{name} = {} is {index} smallest steps of {min_gap} from {min}",
                w[1]
            )));
        }
        indices.push(index);
    }
    let step = range / index;
    for (&u, &k) in unique.iter().zip(&indices) {
        let deviation = (u - (min + k * step)).abs();
        if deviation > tolerance {
            return Err(off_grid(format!(
                "{name} = {u} is {deviation:.3e} off the grid of step {step:.6e} starting at {min}"
            )));
        }
    }
    Ok(Axis {
        origin: min,
        step,
        count: index as usize + 1,
        tolerance,
    })
}

/// Reads the triplets onto their grid.
pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let max_points = options.limits.max_points;
    let table = text_table::parse_table(bytes, FORMAT, max_points.saturating_mul(3))?;
    match table.columns {
        3 => {}
        2 => {
            return Err(FormatError::not_areal(
                FORMAT,
                "two columns (x z): the file holds a profile",
            ))
        }
        n => {
            return Err(FormatError::corrupt(
                FORMAT,
                format!("{n} columns, x y z triplets have 3"),
            ))
        }
    }
    let mut warnings = Vec::new();
    let points: Vec<[f64; 3]> = table
        .values
        .chunks_exact(3)
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    let skipped = table.rows - points.len();
    if skipped > 0 {
        warnings.push(format!(
            "{skipped} lines without a finite x or y were skipped"
        ));
    }
    let xs: Vec<f64> = points.iter().map(|p| p[0]).collect();
    let ys: Vec<f64> = points.iter().map(|p| p[1]).collect();
    let x_axis = axis(&xs, "x", max_points)?;
    let y_axis = axis(&ys, "y", max_points)?;
    let (nx, ny) = (x_axis.count, y_axis.count);
    let cells = options.limits.check_grid(FORMAT, nx as u64, ny as u64)?;
    if cells > MIN_FILL_RATIO.saturating_mul(points.len()) {
        return Err(off_grid(format!(
            "{} points would fill only {:.2}% of the {nx} x {ny} grid they span",
            points.len(),
            100.0 * points.len() as f64 / cells as f64
        )));
    }
    let mut heights = vec![f64::NAN; cells];
    let mut filled = vec![false; cells];
    let mut duplicates = 0usize;
    for p in &points {
        let index = y_axis.index(p[1]) * nx + x_axis.index(p[0]);
        match (filled.get_mut(index), heights.get_mut(index)) {
            (Some(seen), Some(h)) if !*seen => {
                *seen = true;
                *h = p[2];
            }
            _ => duplicates += 1,
        }
    }
    if duplicates > 0 {
        warnings.push(format!(
            "{duplicates} points repeat a grid position (within {:.1e} x {:.1e}); the first was kept",
            x_axis.tolerance, y_axis.tolerance
        ));
    }
    let scale = match options.z_scale {
        Some(scale) => scale,
        None => {
            warnings.push(
                "the x y z file states no unit: coordinates and heights were taken as metres"
                    .to_string(),
            );
            1.0
        }
    };
    for h in &mut heights {
        *h *= scale;
    }
    let mut map = build_map(
        FORMAT,
        nx,
        ny,
        x_axis.step * scale,
        y_axis.step * scale,
        heights,
    )?;
    map.metadata.warnings = warnings;
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_with_missing_columns_and_print_rounding() {
        // 0..=1000 in steps of 0.1, printed with 6 significant digits, column 3 missing.
        let values: Vec<f64> = (0..=10000)
            .filter(|&k| k != 3)
            .map(|k| format!("{:.6e}", k as f64 * 0.1).parse().unwrap())
            .collect();
        let a = axis(&values, "x", 1 << 20).unwrap();
        assert_eq!(a.count, 10001);
        assert!((a.step - 0.1).abs() < 1e-9);
        assert_eq!(a.index(0.5), 5);
    }

    #[test]
    fn a_sparse_line_of_points_is_no_grid() {
        let text = b"0 0 1\n0.1 0 1\n1000 1 1\n0 1 2\n";
        let e = read(text, &ReadOptions::default()).unwrap_err();
        assert!(matches!(e, FormatError::NotAnArealMap { .. }), "{e}");
        assert!(detect(text));
        assert!(!detect(b"1 2 3 4\n5 6 7 8\n"));
    }
}
