//! ISO 25178-2 hybrid parameters: the root-mean-square gradient Sdq and the developed interfacial
//! area ratio Sdr, with the finite-difference schemes of surfalize 0.19.2 (the reference tool of
//! tests/data/REFERENCE-VALUES.md).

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
    let z = map.heights();
    let at = |i: usize, j: usize| z.get(j * nx + i).copied().unwrap_or(f64::NAN);

    let (mut sum_x, mut count_x) = (0.0f64, 0usize);
    let (mut sum_y, mut count_y) = (0.0f64, 0usize);
    for j in 0..ny {
        for i in 0..nx {
            let h = at(i, j);
            if i + 1 < nx {
                let d = (at(i + 1, j) - h) / dx;
                if d.is_finite() {
                    sum_x += d * d;
                    count_x += 1;
                }
            }
            if j + 1 < ny {
                let d = (at(i, j + 1) - h) / dy;
                if d.is_finite() {
                    sum_y += d * d;
                    count_y += 1;
                }
            }
        }
    }
    if count_x == 0 || count_y == 0 {
        return Err(RoughnessError::TooFewValidPoints {
            valid: map.valid_count(),
            required: 2,
            operation: "Sdq (a valid neighbour pair along x and along y)",
        });
    }
    let sdq = (sum_x / count_x as f64 + sum_y / count_y as f64).sqrt();

    // Sdr: a corner triangle spanned by an x edge (dx, 0, Δz_x) and a y edge (0, dy, Δz_y) has area
    // |(-dy Δz_x, -dx Δz_y, dx dy)| / 2.
    let cz = (dx * dy) * (dx * dy);
    let (mut area, mut cells) = (0.0f64, 0usize);
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let (z00, z10, z01, z11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            if !(z00.is_finite() && z10.is_finite() && z01.is_finite() && z11.is_finite()) {
                continue;
            }
            let bottom = (dy * (z10 - z00)).powi(2);
            let top = (dy * (z11 - z01)).powi(2);
            let left = (dx * (z01 - z00)).powi(2);
            let right = (dx * (z11 - z10)).powi(2);
            area += 0.25
                * ((bottom + left + cz).sqrt()
                    + (bottom + right + cz).sqrt()
                    + (top + right + cz).sqrt()
                    + (top + left + cz).sqrt());
            cells += 1;
        }
    }
    if cells == 0 {
        return Err(RoughnessError::TooFewValidPoints {
            valid: map.valid_count(),
            required: 4,
            operation: "Sdr (a grid cell with four measured corners)",
        });
    }
    let projected = cells as f64 * dx * dy;
    Ok(SlopeParameters {
        sdq,
        sdr_percent: (area / projected - 1.0) * 100.0,
    })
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
