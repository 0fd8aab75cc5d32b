//! ISO 25178-2 hybrid parameters: the root-mean-square gradient Sdq and the developed interfacial
//! area ratio Sdr, with the finite-difference schemes of surfalize 0.19.2 (the reference tool of
//! tests/data/REFERENCE-VALUES.md).

use rayon::prelude::*;

use super::RoughnessError;
use crate::surface::HeightMap;

/// Hybrid (slope) parameters of a map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlopeParameters {
    /// Root-mean-square gradient `Sdq = sqrt(<(∂z/∂x)²> + <(∂z/∂y)²>)` (dimensionless).
    pub sdq: f64,
    /// Developed interfacial area ratio `Sdr = (A_surface / A_projected - 1) · 100`, in percent.
    pub sdr_percent: f64,
}

/// Sdq and Sdr of `map`.
///
/// - Sdq: forward differences `(z(i+1, j) - z(i, j)) / dx` and `(z(i, j+1) - z(i, j)) / dy`; each
///   direction's mean square is taken over its own valid pairs (both ends measured), and the two are
///   added: `Sdq = sqrt(mean(Δx²) + mean(Δy²))`. Forward differences underestimate a continuous
///   slope: for `A sin(2πx/λ)` sampled at `dx` they give `√2 A sin(π dx/λ) / dx` instead of
///   `√2 π A / λ`.
/// - Sdr: ISO 25178-2:2021 D.3 (D.15): each grid cell whose four corners are measured is split into
///   two triangles along both diagonals and the two triangulations are averaged (the mean of the four
///   corner triangles' areas, doubled); the projected area is `dx dy` per such cell.
///
/// Errors: a map narrower than 2 points in either direction, or without a valid pair/cell.
pub fn slopes(map: &HeightMap) -> Result<SlopeParameters, RoughnessError> {
    let (nx, ny) = (map.nx(), map.ny());
    if nx < 2 || ny < 2 {
        return Err(RoughnessError::MapTooSmall {
            nx,
            ny,
            min: 2,
            operation: "slope parameters",
        });
    }
    let (dx, dy) = (map.dx(), map.dy());
    let sums = (0..ny)
        .into_par_iter()
        .map(|j| {
            row_sums(
                map.row(j),
                map.heights().get((j + 1) * nx..(j + 2) * nx),
                dx,
                dy,
            )
        })
        .reduce(Sums::default, Sums::add);
    if sums.count_x == 0 || sums.count_y == 0 {
        return Err(RoughnessError::TooFewValidPoints {
            valid: map.valid_count(),
            required: 2,
            operation: "Sdq (a valid neighbour pair along x and along y)",
        });
    }
    let sdq = (sums.sum_x / sums.count_x as f64 + sums.sum_y / sums.count_y as f64).sqrt();
    if sums.cells == 0 {
        return Err(RoughnessError::TooFewValidPoints {
            valid: map.valid_count(),
            required: 4,
            operation: "Sdr (a grid cell with four measured corners)",
        });
    }
    Ok(SlopeParameters {
        sdq,
        sdr_percent: sums.excess_area / sums.cells as f64 * 100.0,
    })
}

/// Partial sums of one row (and the cells between it and the next row).
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    sum_x: f64,
    count_x: usize,
    sum_y: f64,
    count_y: usize,
    /// Σ over cells of (cell area / (dx dy) - 1).
    excess_area: f64,
    cells: usize,
}

impl Sums {
    fn add(self, other: Self) -> Self {
        Self {
            sum_x: self.sum_x + other.sum_x,
            count_x: self.count_x + other.count_x,
            sum_y: self.sum_y + other.sum_y,
            count_y: self.count_y + other.count_y,
            excess_area: self.excess_area + other.excess_area,
            cells: self.cells + other.cells,
        }
    }
}

/// Sums of row `row` and, when there is one, the row `next` after it.
fn row_sums(row: &[f64], next: Option<&[f64]>, dx: f64, dy: f64) -> Sums {
    let (inv_dx, inv_dy) = (1.0 / dx, 1.0 / dy);
    let mut sums = Sums::default();
    for pair in row.windows(2) {
        let d = (pair[1] - pair[0]) * inv_dx;
        if d.is_finite() {
            sums.sum_x += d * d;
            sums.count_x += 1;
        }
    }
    let Some(next) = next else {
        return sums;
    };
    for (a, b) in row.iter().zip(next) {
        let d = (b - a) * inv_dy;
        if d.is_finite() {
            sums.sum_y += d * d;
            sums.count_y += 1;
        }
    }
    // Sdr: the corner triangle spanned by an x edge (dx, 0, Δz_x) and a y edge (0, dy, Δz_y) has
    // area |(-dy Δz_x, -dx Δz_y, dx dy)| / 2 = (dx dy / 2) sqrt(1 + (Δz_x/dx)² + (Δz_y/dy)²); a
    // cell is the mean of its four corner triangles, doubled. The excess over dx dy is summed in
    // the cancellation-free form sqrt(1 + q) - 1 = q / (sqrt(1 + q) + 1).
    let excess = |q: f64| q / ((1.0 + q).sqrt() + 1.0);
    for (top, bottom) in row.windows(2).zip(next.windows(2)) {
        let (z00, z10, z01, z11) = (top[0], top[1], bottom[0], bottom[1]);
        if !(z00.is_finite() && z10.is_finite() && z01.is_finite() && z11.is_finite()) {
            continue;
        }
        let x_low = ((z10 - z00) * inv_dx).powi(2);
        let x_high = ((z11 - z01) * inv_dx).powi(2);
        let y_left = ((z01 - z00) * inv_dy).powi(2);
        let y_right = ((z11 - z10) * inv_dy).powi(2);
        sums.excess_area += 0.25
            * (excess(x_low + y_left)
                + excess(x_low + y_right)
                + excess(x_high + y_right)
                + excess(x_high + y_left));
        sums.cells += 1;
    }
    sums
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn a_tilted_plane_has_exact_sdq_and_sdr() {
        let (a, b) = (0.3, -0.2);
        let map = HeightMap::from_fn(9, 7, 2e-6, 3e-6, |x, y| a * x + b * y).unwrap();
        let p = slopes(&map).unwrap();
        assert!((p.sdq - (a * a + b * b).sqrt()).abs() < 1e-12);
        let expected = ((1.0 + a * a + b * b).sqrt() - 1.0) * 100.0;
        assert!(
            (p.sdr_percent - expected).abs() < 1e-10,
            "{} vs {expected}",
            p.sdr_percent
        );
    }

    #[test]
    fn sinusoid_sdq_follows_the_forward_difference_closed_form() {
        // z = A sin(2π x/λ): continuous Sdq = 2πA/(λ√2); forward differences give √2 A sin(π dx/λ)/dx.
        let (a, lambda, dx) = (1e-6, 32e-6, 1e-6);
        let nx = 32 * 8 + 1; // whole periods of differences
        let map = HeightMap::new(nx, 4, dx, dx, {
            let mut h = Vec::new();
            for _ in 0..4 {
                for i in 0..nx {
                    h.push(a * (2.0 * PI * i as f64 * dx / lambda).sin());
                }
            }
            h
        })
        .unwrap();
        let p = slopes(&map).unwrap();
        let discrete = 2f64.sqrt() * a * (PI * dx / lambda).sin() / dx;
        assert!(
            (p.sdq / discrete - 1.0).abs() < 1e-10,
            "{} vs {discrete}",
            p.sdq
        );
        let continuous = 2.0 * PI * a / (lambda * 2f64.sqrt());
        // The discretisation error is (π dx/λ)²/6 ≈ 0.16 % at 32 samples per period.
        assert!((p.sdq / continuous - 1.0).abs() < 2e-3);
        assert!(p.sdq < continuous);
    }

    #[test]
    fn masked_points_are_left_out() {
        let nan = f64::NAN;
        // A plane z = x with one masked point: still exactly slope 1 in x, 0 in y.
        let mut heights: Vec<f64> = (0..12).map(|k| (k % 4) as f64).collect();
        heights[5] = nan;
        let map = HeightMap::new(4, 3, 1.0, 1.0, heights).unwrap();
        let p = slopes(&map).unwrap();
        assert!((p.sdq - 1.0).abs() < 1e-12);
        assert!((p.sdr_percent - (2f64.sqrt() - 1.0) * 100.0).abs() < 1e-10);
        let thin = HeightMap::new(5, 1, 1.0, 1.0, vec![0.0; 5]).unwrap();
        assert!(matches!(
            slopes(&thin),
            Err(RoughnessError::MapTooSmall { .. })
        ));
    }
}
