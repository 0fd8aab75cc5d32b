//! Lateral spacing: the increment of an incremental axis, or the step of an absolute axis whose
//! stored coordinates lie on a regular grid. Irregular grids are refused (resampling them is a
//! separate decision the user should make).

use super::header::{Axis, AxisKind};
use super::FORMAT;
use crate::formats::FormatError;

/// Largest deviation from the fitted regular grid, as a fraction of its step, still taken as
/// regular (rounding of stored coordinates stays far below this).
const REGULAR_TOLERANCE: f64 = 0.01;

/// Which matrix index an axis should follow: columns for x, rows for y.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Along {
    Columns,
    Rows,
}

/// Spacing of `axis` in metres. `values` are the absolute coordinates of every point (row-major,
/// NaN where unknown), `None` for an incremental axis.
pub(super) fn spacing(
    axis: &Axis,
    values: Option<&[f64]>,
    nx: usize,
    along: Along,
) -> Result<f64, FormatError> {
    match (axis.kind, values) {
        (AxisKind::Incremental, _) | (AxisKind::Absolute, None) => Ok(axis.increment.abs()),
        (AxisKind::Absolute, Some(values)) => regular_step(axis.name, values, nx, along),
    }
}

fn index_of(k: usize, nx: usize, along: Along) -> f64 {
    match along {
        Along::Columns => (k % nx) as f64,
        Along::Rows => (k / nx) as f64,
    }
}

/// Fits `value = origin + step * index` by least squares over the known points and checks that
/// every known point lies within [`REGULAR_TOLERANCE`] steps of it.
fn regular_step(name: &str, values: &[f64], nx: usize, along: Along) -> Result<f64, FormatError> {
    let nx = nx.max(1);
    let known = || {
        values
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .map(|(k, &v)| (index_of(k, nx, along), v))
    };
    let (mut count, mut sum_i, mut sum_v) = (0.0, 0.0, 0.0);
    for (i, v) in known() {
        count += 1.0;
        sum_i += i;
        sum_v += v;
    }
    if count < 2.0 {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the absolute {name} axis stores fewer than two known coordinates"),
        ));
    }
    let (mean_i, mean_v) = (sum_i / count, sum_v / count);
    let (mut covariance, mut variance) = (0.0, 0.0);
    for (i, v) in known() {
        covariance += (i - mean_i) * (v - mean_v);
        variance += (i - mean_i) * (i - mean_i);
    }
    if variance == 0.0 {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the known {name} coordinates all sit in one line of the grid"),
        ));
    }
    let step = covariance / variance;
    let origin = mean_v - step * mean_i;
    let worst = known()
        .map(|(i, v)| (v - origin - step * i).abs())
        .fold(0.0, f64::max);
    let direction = match along {
        Along::Columns => "column",
        Along::Rows => "row",
    };
    if !(step.is_finite() && step.abs() > 0.0) || worst > REGULAR_TOLERANCE * step.abs() {
        return Err(FormatError::unsupported(
            FORMAT,
            format!(
                "irregular grid: the absolute {name} coordinates are not a regular function of the \
                 {direction} index (deviation up to {worst:.3e} m for a mean step of {step:.3e} m); \
                 resample it to a regular grid first"
            ),
        ));
    }
    if step < 0.0 {
        return Err(FormatError::unsupported(
            FORMAT,
            format!("the absolute {name} coordinates decrease with the {direction} index (a mirrored grid)"),
        ));
    }
    Ok(step)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn absolute(name: &'static str) -> Axis {
        Axis {
            name,
            kind: AxisKind::Absolute,
            data_type: Some(super::super::header::DataType::Float64),
            increment: 1.0,
            offset: 0.0,
        }
    }

    #[test]
    fn regular_absolute_coordinates_give_their_step() {
        let (nx, ny) = (4, 3);
        let x: Vec<f64> = (0..nx * ny)
            .map(|k| 5e-3 + (k % nx) as f64 * 2e-6)
            .collect();
        let y: Vec<f64> = (0..nx * ny).map(|k| (k / nx) as f64 * 3e-6).collect();
        let dx = spacing(&absolute("CX"), Some(&x), nx, Along::Columns).unwrap();
        let dy = spacing(&absolute("CY"), Some(&y), nx, Along::Rows).unwrap();
        assert!((dx - 2e-6).abs() < 1e-18 && (dy - 3e-6).abs() < 1e-18);
    }

    #[test]
    fn unknown_points_are_skipped() {
        let mut x: Vec<f64> = (0..12).map(|k| (k % 4) as f64).collect();
        x[5] = f64::NAN;
        assert_eq!(
            spacing(&absolute("CX"), Some(&x), 4, Along::Columns).unwrap(),
            1.0
        );
    }

    #[test]
    fn irregular_and_mirrored_grids_are_refused() {
        // Rows shifted by a third of a step from one another.
        let wavy: Vec<f64> = (0..12)
            .map(|k| (k % 4) as f64 + if (k / 4) % 2 == 1 { 0.33 } else { 0.0 })
            .collect();
        assert!(matches!(
            spacing(&absolute("CX"), Some(&wavy), 4, Along::Columns),
            Err(FormatError::Unsupported { .. })
        ));
        let mirrored: Vec<f64> = (0..12).map(|k| -((k % 4) as f64)).collect();
        assert!(matches!(
            spacing(&absolute("CX"), Some(&mirrored), 4, Along::Columns),
            Err(FormatError::Unsupported { .. })
        ));
    }
}
