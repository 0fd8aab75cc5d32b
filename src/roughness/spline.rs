//! Cubic B-spline interpolation of a 2-D grid, as `scipy.ndimage.map_coordinates(order=3)` does it:
//! the grid is prefiltered into B-spline coefficients (recursive filter with the pole `√3 - 2`,
//! mirror boundary) and a point is the tensor product of the cubic B-spline weights with the 4 x 4
//! coefficients around it. surfalize interpolates the autocorrelation function this way for Sal/Str.

use rayon::prelude::*;

/// Pole of the cubic B-spline prefilter.
const POLE: f64 = -0.267_949_192_431_122_7; // √3 - 2

/// Columns gathered together when the row-filtered grid is transposed (one cache line of f64).
const COLUMN_BLOCK: usize = 8;

/// Lines filtered together (independent recursions interleaved for instruction-level parallelism).
const LINE_GROUP: usize = 8;

/// Cubic B-spline coefficients of a rectangular window of a grid, stored column-major.
#[derive(Debug, Clone)]
pub(crate) struct CubicSpline {
    /// First row and column of the window in the full grid.
    row0: usize,
    col0: usize,
    rows: usize,
    cols: usize,
    /// Coefficient of window row `r`, column `c` at `c * rows + r`.
    coefficients: Vec<f64>,
    /// Per tile of `TILE x TILE` base (floor) indices, the smallest and largest coefficient any
    /// point of the tile uses: the interpolated value lies between them (the weights are
    /// non-negative and sum to one). Row-major over tiles, `tile_cols` per row.
    tile_min: Vec<f64>,
    tile_max: Vec<f64>,
    tile_cols: usize,
}

/// Side of the tiles whose coefficient bounds are kept.
pub(crate) const TILE: usize = 4;

impl CubicSpline {
    /// Coefficients of the window `rows` x `cols` starting at `(row0, col0)` of the `width`-wide
    /// row-major grid `values`. The window's edges are treated as mirror boundaries, which is exact
    /// where they are the grid's own edges and, elsewhere, accurate to `0.268^m` at `m` samples from
    /// the window edge (callers keep a margin).
    pub fn of_window(
        values: &[f64],
        width: usize,
        row0: usize,
        col0: usize,
        rows: usize,
        cols: usize,
    ) -> Self {
        let (rows, cols) = (rows.max(1), cols.max(1));
        // Filter along x (rows, contiguous in the source layout).
        let mut row_major = vec![0.0; rows * cols];
        row_major
            .par_chunks_mut(cols * LINE_GROUP)
            .enumerate()
            .for_each(|(group, lines)| {
                for (local, line) in lines.chunks_mut(cols).enumerate() {
                    let start = (row0 + group * LINE_GROUP + local) * width + col0;
                    if let Some(source) = values.get(start..start + cols) {
                        line.copy_from_slice(source);
                    }
                }
                filter_lines(lines, cols);
            });
        // Transpose (a block of columns at a time) and filter along y.
        let mut coefficients = vec![0.0; rows * cols];
        coefficients
            .par_chunks_mut(rows * COLUMN_BLOCK)
            .enumerate()
            .for_each(|(block, out)| {
                let c0 = block * COLUMN_BLOCK;
                let count = out.len() / rows;
                for r in 0..rows {
                    let source = &row_major[r * cols + c0..r * cols + c0 + count];
                    for (k, &v) in source.iter().enumerate() {
                        out[k * rows + r] = v;
                    }
                }
                filter_lines(out, rows);
            });
        drop(row_major);
        let (tile_min, tile_max, tile_cols) = tile_bounds(&coefficients, rows, cols);
        Self {
            row0,
            col0,
            rows,
            cols,
            coefficients,
            tile_min,
            tile_max,
            tile_cols,
        }
    }

    /// Window-relative base indices of a point given in full-grid coordinates.
    #[inline]
    fn base(&self, row: f64, col: f64) -> (isize, isize, f64, f64) {
        let (r, c) = (row - self.row0 as f64, col - self.col0 as f64);
        let (fr, fc) = (floor(r), floor(c));
        (fr, fc, r - fr as f64, c - fc as f64)
    }

    /// The tile holding a point (full-grid coordinates inside the window), as one index.
    #[inline]
    pub fn tile_of(&self, row: f64, col: f64) -> usize {
        let (r, c, _, _) = self.base(row, col);
        let r = (r.max(0) as usize).min(self.rows - 1) / TILE;
        let c = (c.max(0) as usize).min(self.cols - 1) / TILE;
        r * self.tile_cols + c
    }

    /// The full-grid coordinate ranges `[row_lo, row_hi) x [col_lo, col_hi)` whose points belong to
    /// a tile (by their floor indices).
    #[inline]
    pub fn tile_extent(&self, tile: usize) -> (f64, f64, f64, f64) {
        let (a, b) = (tile / self.tile_cols.max(1), tile % self.tile_cols.max(1));
        let row_lo = (self.row0 + a * TILE) as f64;
        let col_lo = (self.col0 + b * TILE) as f64;
        (row_lo, row_lo + TILE as f64, col_lo, col_lo + TILE as f64)
    }

    /// Bounds of the interpolated value anywhere in a tile (see [`Self::tile_of`]).
    #[inline]
    pub fn tile_bounds(&self, tile: usize) -> (f64, f64) {
        (
            self.tile_min
                .get(tile)
                .copied()
                .unwrap_or(f64::NEG_INFINITY),
            self.tile_max.get(tile).copied().unwrap_or(f64::INFINITY),
        )
    }

    /// The spline's value at a point (full-grid coordinates inside the window).
    #[inline]
    pub fn value(&self, row: f64, col: f64) -> f64 {
        let (r, c, tr, tc) = self.base(row, col);
        let wr = weights(tr);
        let wc = weights(tc);
        let interior =
            r >= 1 && c >= 1 && (r + 2) < self.rows as isize && (c + 2) < self.cols as isize;
        let mut total = 0.0;
        if interior {
            let (r, c) = (r as usize, c as usize);
            for (b, w_col) in wc.iter().enumerate() {
                let start = (c - 1 + b) * self.rows + r - 1;
                if let Some(taps) = self.coefficients.get(start..start + 4) {
                    let acc = wr[0] * taps[0] + wr[1] * taps[1] + wr[2] * taps[2] + wr[3] * taps[3];
                    total += w_col * acc;
                }
            }
            return total;
        }
        for (b, w_col) in wc.iter().enumerate() {
            let cc = mirror(c - 1 + b as isize, self.cols);
            let mut acc = 0.0;
            for (a, w_row) in wr.iter().enumerate() {
                let rr = mirror(r - 1 + a as isize, self.rows);
                acc += w_row
                    * self
                        .coefficients
                        .get(cc * self.rows + rr)
                        .copied()
                        .unwrap_or(0.0);
            }
            total += w_col * acc;
        }
        total
    }
}

/// Per tile of base indices, the min and max of every coefficient its points use (taps -1..=2 of
/// each base index, mirror-extended) in a column-major `rows x cols` grid; also the tiles per row.
fn tile_bounds(coefficients: &[f64], rows: usize, cols: usize) -> (Vec<f64>, Vec<f64>, usize) {
    let (tile_rows, tile_cols) = (rows.div_ceil(TILE), cols.div_ceil(TILE));
    // Per column and tile row: min/max over the tile's row taps.
    let column_bounds: Vec<(Vec<f64>, Vec<f64>)> = (0..cols)
        .into_par_iter()
        .map(|c| {
            let column = &coefficients[c * rows..(c + 1) * rows];
            let mut lo = vec![f64::INFINITY; tile_rows];
            let mut hi = vec![f64::NEG_INFINITY; tile_rows];
            for a in 0..tile_rows {
                let first = (a * TILE) as isize - 1;
                let last = ((a * TILE + TILE).min(rows) - 1) as isize + 2;
                for tap in first..=last {
                    let v = column[clamp_mirror(tap, rows)];
                    lo[a] = lo[a].min(v);
                    hi[a] = hi[a].max(v);
                }
            }
            (lo, hi)
        })
        .collect();
    let mut tile_min = vec![f64::INFINITY; tile_rows * tile_cols];
    let mut tile_max = vec![f64::NEG_INFINITY; tile_rows * tile_cols];
    for b in 0..tile_cols {
        let first = (b * TILE) as isize - 1;
        let last = ((b * TILE + TILE).min(cols) - 1) as isize + 2;
        for tap in first..=last {
            let (lo, hi) = &column_bounds[clamp_mirror(tap, cols)];
            for a in 0..tile_rows {
                let k = a * tile_cols + b;
                tile_min[k] = tile_min[k].min(lo[a]);
                tile_max[k] = tile_max[k].max(hi[a]);
            }
        }
    }
    (tile_min, tile_max, tile_cols)
}

/// `index` if it lies in `0..n`, else its mirror image.
#[inline]
fn clamp_mirror(index: isize, n: usize) -> usize {
    if index >= 0 && (index as usize) < n {
        index as usize
    } else {
        mirror(index, n)
    }
}

/// Cubic B-spline weights of the taps `-1, 0, 1, 2` around a point at fraction `t` in [0, 1).
#[inline]
fn weights(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    let t2 = t * t;
    let t3 = t2 * t;
    [
        s * s * s / 6.0,
        (4.0 - 6.0 * t2 + 3.0 * t3) / 6.0,
        (1.0 + 3.0 * t + 3.0 * t2 - 3.0 * t3) / 6.0,
        t3 / 6.0,
    ]
}

/// Mirror-boundary index (`… 2 1 | 0 1 2 … n-1 | n-2 …`), always inside `0..n` for `n >= 1`.
#[inline]
fn mirror(index: isize, n: usize) -> usize {
    if n <= 1 {
        return 0;
    }
    let period = 2 * (n as isize - 1);
    let mut k = index.rem_euclid(period);
    if k >= n as isize {
        k = period - k;
    }
    k as usize
}

/// Terms of the causal initialisation sum beyond which `|z|^i` is below 1e-17 (relative rounding
/// of the result); scipy sums the whole line, which differs only in those negligible terms.
const INIT_TERMS: usize = 30;

/// `floor` as an integer without a libm call (x86-64's baseline has no rounding instruction).
#[inline]
fn floor(x: f64) -> isize {
    let t = x as isize;
    if (t as f64) > x {
        t - 1
    } else {
        t
    }
}

/// In-place cubic B-spline prefilter with mirror boundaries (scipy's `spline_filter1d`) of the
/// lines of length `n` stored one after the other in `lines`.
fn filter_lines(lines: &mut [f64], n: usize) {
    if n < 2 {
        return;
    }
    let count = lines.len() / n;
    let z = POLE;
    let gain = (1.0 - z) * (1.0 - 1.0 / z);
    lines.iter_mut().for_each(|v| *v *= gain);
    // Causal initialisation for a mirror-symmetric extension.
    let z_n_1 = z.powi((n - 1).min(i32::MAX as usize) as i32);
    for line in lines.chunks_mut(n) {
        let mut c0 = line[0] + z_n_1 * line[n - 1];
        let mut z_i = z;
        for i in 1..(n - 1).min(INIT_TERMS) {
            c0 += z_i * (line[i] + z_n_1 * line[n - 1 - i]);
            z_i *= z;
        }
        line[0] = c0 / (1.0 - z_n_1 * z_n_1);
    }
    for i in 1..n {
        for j in 0..count {
            let k = j * n + i;
            lines[k] += z * lines[k - 1];
        }
    }
    // Anti-causal initialisation and pass.
    for line in lines.chunks_mut(n) {
        line[n - 1] = (z * line[n - 2] + line[n - 1]) * z / (z * z - 1.0);
    }
    for i in (0..n - 1).rev() {
        for j in 0..count {
            let k = j * n + i;
            lines[k] = z * (lines[k + 1] - lines[k]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spline_interpolates_the_grid_and_reproduces_cubics() {
        // A cubic B-spline interpolant reproduces polynomials up to degree 3 away from the
        // boundaries, and passes through the samples everywhere.
        let (w, h) = (40usize, 30usize);
        let f = |r: f64, c: f64| 0.5 + 0.1 * c - 0.02 * r * c + 0.001 * c * c * c - 0.003 * r * r;
        let values: Vec<f64> = (0..w * h)
            .map(|k| f((k / w) as f64, (k % w) as f64))
            .collect();
        let spline = CubicSpline::of_window(&values, w, 0, 0, h, w);
        for &(r, c) in &[(3.0, 4.0), (10.0, 20.0), (29.0, 39.0), (0.0, 0.0)] {
            assert!(
                (spline.value(r, c) - f(r, c)).abs() < 1e-9,
                "node ({r},{c})"
            );
        }
        for &(r, c) in &[(12.25, 17.5), (15.7, 20.1), (14.0, 19.99)] {
            assert!((spline.value(r, c) - f(r, c)).abs() < 1e-6, "({r},{c})");
            let (lo, hi) = spline.tile_bounds(spline.tile_of(r, c));
            let v = spline.value(r, c);
            assert!(lo <= v + 1e-12 && v <= hi + 1e-12);
        }
    }

    #[test]
    fn a_window_matches_the_full_grid_away_from_its_edges() {
        let (w, h) = (64usize, 48usize);
        let values: Vec<f64> = (0..w * h)
            .map(|k| ((k % w) as f64 * 0.37).sin() * ((k / w) as f64 * 0.21).cos())
            .collect();
        let full = CubicSpline::of_window(&values, w, 0, 0, h, w);
        let window = CubicSpline::of_window(&values, w, 2, 3, 44, 58);
        let (r, c) = (24.3, 31.6);
        assert!((full.value(r, c) - window.value(r, c)).abs() < 1e-9);
    }

    #[test]
    fn mirror_indices() {
        assert_eq!(mirror(-1, 5), 1);
        assert_eq!(mirror(-2, 5), 2);
        assert_eq!(mirror(5, 5), 3);
        assert_eq!(mirror(6, 5), 2);
        assert_eq!(mirror(3, 1), 0);
    }
}
