//! ISO 25178-2 spatial parameters: the autocorrelation length Sal and the texture aspect ratio Str,
//! at the threshold s = 0.2, replicating surfalize 0.19.2 (the tool behind
//! tests/data/REFERENCE-VALUES.md) on the unbiased areal autocorrelation function.

use std::collections::VecDeque;

use rayon::prelude::*;

use super::autocorrelation::Autocorrelation;
use super::spline::CubicSpline;
use super::RoughnessError;
use crate::surface::HeightMap;

/// ISO 25178-3's default threshold for Sal and Str.
pub const SAL_THRESHOLD: f64 = 0.2;

/// Samples along each centre-to-edge ray (surfalize's `n_points`).
const RAY_SAMPLES: usize = 1000;

/// Margin (in lag samples) kept around the rays when the spline coefficients are computed on a
/// window of the lag grid: the prefilter's influence decays as 0.268^m.
const SPLINE_MARGIN: usize = 32;

/// Sal and Str of a map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextureParameters {
    /// Autocorrelation length Sal: the shortest lag distance at which the AACF decays to s, metres.
    pub sal_m: f64,
    /// Texture aspect ratio Str = Sal / (longest decay distance to s), in (0, 1].
    pub str_ratio: f64,
    /// The longest decay distance to s, metres.
    pub longest_decay_m: f64,
    /// False when the region where the AACF exceeds s reaches the edge of the lag field: in some
    /// direction the AACF never decays to s within the map, so `longest_decay_m` is only a lower
    /// bound and `str_ratio` an upper bound (surfalize's `on_undefined='bound'`, which is what
    /// REFERENCE-VALUES.md lists). Sal is unaffected.
    pub decays_within_field: bool,
}

/// Sal and Str of `map` (as given; level it first) at threshold `s` (0 < s < 1, ISO default
/// [`SAL_THRESHOLD`]); masked points are filled with the nearest valid height.
pub fn texture(map: &HeightMap, s: f64) -> Result<TextureParameters, RoughnessError> {
    let acf = super::autocorrelation(map)?;
    texture_of(&acf, s)
}

/// Sal and Str from an areal autocorrelation function, surfalize 0.19.2's algorithm:
///
/// 1. the lags where the AACF exceeds `s` are labelled into 4-connected regions, and the region
///    holding lag (0, 0) is kept;
/// 2. its edge is the set of lags outside the region that touch it (a 4-neighbour dilation);
/// 3. for every edge lag, the AACF is interpolated (cubic B-spline, see `spline.rs`) at 1000
///    evenly spaced points of the straight line from lag (0, 0) to it, and the decay length of that
///    direction is the distance to the point whose value is closest to `s`;
/// 4. Sal is the smallest of these lengths, and Str = Sal / the largest.
///
/// Errors: `s` outside (0, 1); [`RoughnessError::NoDecay`] when the AACF exceeds `s` on the whole
/// lag field (no edge: the map is too small for its correlation length).
pub fn texture_of(acf: &Autocorrelation, s: f64) -> Result<TextureParameters, RoughnessError> {
    if !(s > 0.0 && s < 1.0) {
        return Err(RoughnessError::InvalidParameter(format!(
            "the Sal/Str threshold must lie in (0, 1), got {s}"
        )));
    }
    let (width, height) = (acf.width(), acf.height());
    let values = acf.values();
    let (centre_row, centre_col) = (acf.max_lag_j(), acf.max_lag_i());
    let threshold = s * acf.value_at(0, 0).unwrap_or(1.0);
    let above = |r: usize, c: usize| values.get(r * width + c).is_some_and(|&v| v > threshold);

    // 1. The 4-connected region above the threshold that holds the centre.
    let mut region = vec![false; width * height];
    let mut queue = VecDeque::new();
    if above(centre_row, centre_col) {
        region[centre_row * width + centre_col] = true;
        queue.push_back((centre_row, centre_col));
    }
    let mut touches_border = false;
    let (mut row_lo, mut row_hi, mut col_lo, mut col_hi) =
        (centre_row, centre_row, centre_col, centre_col);
    while let Some((r, c)) = queue.pop_front() {
        if r == 0 || c == 0 || r + 1 == height || c + 1 == width {
            touches_border = true;
        }
        row_lo = row_lo.min(r);
        row_hi = row_hi.max(r);
        col_lo = col_lo.min(c);
        col_hi = col_hi.max(c);
        for (nr, nc) in neighbours(r, c, height, width) {
            let k = nr * width + nc;
            if !region[k] && above(nr, nc) {
                region[k] = true;
                queue.push_back((nr, nc));
            }
        }
    }

    // 2. Its edge: lags outside the region with a 4-neighbour inside.
    let mut edges = Vec::new();
    let r_start = row_lo.saturating_sub(1);
    let r_end = (row_hi + 1).min(height - 1);
    let c_start = col_lo.saturating_sub(1);
    let c_end = (col_hi + 1).min(width - 1);
    for r in r_start..=r_end {
        for c in c_start..=c_end {
            if region[r * width + c] {
                continue;
            }
            if neighbours(r, c, height, width).any(|(nr, nc)| region[nr * width + nc]) {
                edges.push((r, c));
            }
        }
    }
    drop(region);
    if edges.is_empty() {
        return Err(RoughnessError::NoDecay {
            direction: "every direction (Sal)",
            threshold: s,
            largest_lag_m: (acf.max_lag_i() as f64 * acf.dx())
                .min(acf.max_lag_j() as f64 * acf.dy()),
        });
    }

    // 3. Decay length along every centre-to-edge ray.
    let w_row0 = r_start.saturating_sub(SPLINE_MARGIN);
    let w_col0 = c_start.saturating_sub(SPLINE_MARGIN);
    let w_row1 = (r_end + SPLINE_MARGIN).min(height - 1);
    let w_col1 = (c_end + SPLINE_MARGIN).min(width - 1);
    let spline = CubicSpline::of_window(
        values,
        width,
        w_row0,
        w_col0,
        w_row1 - w_row0 + 1,
        w_col1 - w_col0 + 1,
    );
    let (dx, dy) = (acf.dx(), acf.dy());
    let decay_lengths: Vec<f64> = edges
        .par_iter()
        .map(|&(r, c)| {
            let (dr, dc) = (r as f64 - centre_row as f64, c as f64 - centre_col as f64);
            let distance = (dr * dy).hypot(dc * dx);
            let k = closest_sample(
                &spline,
                centre_row as f64,
                centre_col as f64,
                dr,
                dc,
                threshold,
            );
            distance * sample_position(k)
        })
        .collect();

    // 4. Extremes.
    let sal = decay_lengths.iter().copied().fold(f64::INFINITY, f64::min);
    let longest = decay_lengths.iter().copied().fold(0.0, f64::max);
    Ok(TextureParameters {
        sal_m: sal,
        str_ratio: if longest > 0.0 { sal / longest } else { 1.0 },
        longest_decay_m: longest,
        decays_within_field: !touches_border,
    })
}

/// Lag steps at the end of a ray evaluated first to seed the pruning bound.
const SEED_STEPS: f64 = 3.0;

/// `t_k` of numpy's `linspace(0, 1, RAY_SAMPLES)`.
#[inline]
fn sample_position(k: usize) -> f64 {
    if k + 1 >= RAY_SAMPLES {
        1.0
    } else {
        k as f64 * (1.0 / (RAY_SAMPLES - 1) as f64)
    }
}

/// Index of the first sample of the ray `centre + t (dr, dc)` whose interpolated value is closest
/// to `threshold` (numpy's `argmin(|v - threshold|)`).
///
/// Exact shortcut: a sample's value lies within the coefficient bounds of its tile, so a sample whose
/// bounds are farther from the threshold than a value already seen on the ray cannot be the minimum
/// and is not evaluated. The ray's last samples (the last few lag steps before the edge lag, where
/// the crossing usually is) are evaluated first to seed that bound.
fn closest_sample(
    spline: &CubicSpline,
    centre_row: f64,
    centre_col: f64,
    dr: f64,
    dc: f64,
    threshold: f64,
) -> usize {
    let last = RAY_SAMPLES - 1;
    let end_distance = (spline.value(centre_row + dr, centre_col + dc) - threshold).abs();
    // Rounding of the spline sums is far below this.
    const SLACK: f64 = 1e-12;
    // Seed the bound with the samples of the last few lag steps, where the crossing usually is.
    let samples_per_step = last as f64 / dr.hypot(dc).max(1.0);
    let seed = ((SEED_STEPS * samples_per_step).ceil() as usize).clamp(1, last);
    let mut bound = end_distance;
    for k in last - seed..last {
        let t = sample_position(k);
        bound =
            bound.min((spline.value(centre_row + dr * t, centre_col + dc * t) - threshold).abs());
    }
    let mut best = f64::INFINITY;
    let mut best_k = last;
    let mut k = 0;
    while k < last {
        let t = sample_position(k);
        let (row, col) = (centre_row + dr * t, centre_col + dc * t);
        let tile = spline.tile_of(row, col);
        let (lo, hi) = spline.tile_bounds(tile);
        let lower = (lo - threshold).max(threshold - hi).max(0.0);
        if lower > bound + SLACK {
            // Skip the samples that lie (with a margin far above rounding) inside this tile.
            let (row_lo, row_hi, col_lo, col_hi) = spline.tile_extent(tile);
            let exit = |start: f64, step: f64, lo: f64, hi: f64| {
                if step > 0.0 {
                    (hi - start) / step
                } else if step < 0.0 {
                    (lo - start) / step
                } else {
                    f64::INFINITY
                }
            };
            let t_exit =
                exit(centre_row, dr, row_lo, row_hi).min(exit(centre_col, dc, col_lo, col_hi));
            let jump = (t_exit * last as f64 - 1e-6).floor();
            k = if jump > k as f64 {
                (jump as usize).min(last)
            } else {
                k + 1
            };
            continue;
        }
        let distance = (spline.value(row, col) - threshold).abs();
        if distance < best {
            best = distance;
            best_k = k;
        }
        bound = bound.min(distance);
        k += 1;
    }
    if end_distance < best {
        best_k = last;
    }
    best_k
}

/// The 4-neighbours of `(r, c)` inside a `height x width` grid.
fn neighbours(
    r: usize,
    c: usize,
    height: usize,
    width: usize,
) -> impl Iterator<Item = (usize, usize)> {
    let up = (r > 0).then(|| (r - 1, c));
    let down = (r + 1 < height).then_some((r + 1, c));
    let left = (c > 0).then(|| (r, c - 1));
    let right = (c + 1 < width).then_some((r, c + 1));
    [up, down, left, right].into_iter().flatten()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separable_exponential_bump_gives_the_threshold_radius() {
        // A bump whose AACF is close to Gaussian: exp(-(x/a)²) has ACF exp(-τ²/(2a²)), which
        // reaches 0.2 at τ = a √(2 ln 5). Elongated along y by b/a: Str ≈ a/b.
        let (a, b) = (3.0, 6.0);
        let map = HeightMap::from_fn(201, 201, 1.0, 1.0, |x, y| {
            (-(x / a).powi(2) - (y / b).powi(2)).exp()
        })
        .unwrap();
        let t = texture(&map, SAL_THRESHOLD).unwrap();
        let expected_sal = a * (2.0 * 5f64.ln()).sqrt();
        assert!(
            (t.sal_m / expected_sal - 1.0).abs() < 0.05,
            "Sal {}",
            t.sal_m
        );
        assert!(
            (t.str_ratio / (a / b) - 1.0).abs() < 0.05,
            "Str {}",
            t.str_ratio
        );
        assert!(t.decays_within_field);
        assert!(t.str_ratio <= 1.0);
    }

    #[test]
    fn pruned_ray_search_equals_the_full_argmin() {
        // An irregular AACF (sum of incommensurate waves plus a bump): compare the pruned search
        // with numpy's argmin over all 1000 samples for rays to every lag on a ring.
        let map = HeightMap::from_fn(70, 55, 1.0, 1.0, |x, y| {
            (0.31 * x + 0.17 * y).sin()
                + 0.7 * (0.23 * x - 0.41 * y + 1.0).cos()
                + 0.4 * (0.05 * x * y).sin()
                + 2.0 * (-(x * x + y * y) / 40.0).exp()
        })
        .unwrap();
        let acf = crate::roughness::autocorrelation(&map).unwrap();
        let spline =
            CubicSpline::of_window(acf.values(), acf.width(), 0, 0, acf.height(), acf.width());
        let (cr, cc) = (acf.max_lag_j() as f64, acf.max_lag_i() as f64);
        let mut rays = 0;
        for threshold in [0.2, 0.5, -0.1] {
            for r in 0..acf.height() {
                for c in 0..acf.width() {
                    let (dr, dc) = (r as f64 - cr, c as f64 - cc);
                    let ring = dr.hypot(dc);
                    if !(ring > 17.0 && ring <= 18.0) {
                        continue;
                    }
                    let mut brute = 0;
                    let mut best = f64::INFINITY;
                    for k in 0..RAY_SAMPLES {
                        let t = sample_position(k);
                        let d = (spline.value(cr + dr * t, cc + dc * t) - threshold).abs();
                        if d < best {
                            best = d;
                            brute = k;
                        }
                    }
                    assert_eq!(
                        closest_sample(&spline, cr, cc, dr, dc, threshold),
                        brute,
                        "ray to ({r}, {c}), threshold {threshold}"
                    );
                    rays += 1;
                }
            }
        }
        assert!(rays > 100);
    }

    #[test]
    fn a_ridge_never_decays_along_its_length() {
        // z = f(x) only: the AACF is constant along y, the region spans the whole lag field in y.
        let map = HeightMap::from_fn(64, 40, 1.0, 1.0, |x, _| (-(x / 3.0).powi(2)).exp()).unwrap();
        let t = texture(&map, SAL_THRESHOLD).unwrap();
        assert!(!t.decays_within_field);
        assert!(t.sal_m > 0.0 && t.sal_m < 10.0);
        assert!(texture(&map, 1.5).is_err());
    }
}
