//! FFT plumbing shared by the autocorrelation and PSD code: fast padded sizes, linear (zero-padded)
//! autocovariances of real data, and the two-real-signals-in-one-complex-FFT trick (rustfft has no
//! real transform).
//!
//! Every transform here is unnormalised in both directions (`X_k = Σ x_j e^{-2πi jk/N}`); callers
//! divide by the transform size where needed.

use std::sync::Arc;

use rayon::prelude::*;
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

/// Smallest size `>= n` whose only prime factors are 2, 3 and 5 (rustfft's fastest kernels).
pub(crate) fn fast_size(n: usize) -> usize {
    let mut m = n.max(1);
    loop {
        let mut r = m;
        for p in [2, 3, 5] {
            while r.is_multiple_of(p) {
                r /= p;
            }
        }
        if r == 1 {
            return m;
        }
        m += 1;
    }
}

/// A forward and an inverse plan of one size.
#[derive(Clone)]
pub(crate) struct FftPair {
    pub forward: Arc<dyn Fft<f64>>,
    pub inverse: Arc<dyn Fft<f64>>,
}

impl FftPair {
    pub fn new(planner: &mut FftPlanner<f64>, len: usize) -> Self {
        Self {
            forward: planner.plan_fft_forward(len),
            inverse: planner.plan_fft_inverse(len),
        }
    }

    /// Scratch length enough for in-place use of both plans.
    pub fn scratch_len(&self) -> usize {
        self.forward
            .get_inplace_scratch_len()
            .max(self.inverse.get_inplace_scratch_len())
    }
}

/// Splits the spectrum `z` of `a + i b` (two real signals packed into one complex FFT) into the
/// spectra of `a` and `b` at bin `k`: `A_k = (Z_k + conj Z_{-k}) / 2`, `B_k = (Z_k - conj Z_{-k}) / 2i`.
#[inline]
pub(crate) fn split_packed(z: &[Complex<f64>], k: usize) -> (Complex<f64>, Complex<f64>) {
    let n = z.len();
    let zk = z[k];
    let zm = z[(n - k) % n].conj();
    let a = (zk + zm) * 0.5;
    let d = (zk - zm) * 0.5;
    // d / i = -i d
    let b = Complex::new(d.im, -d.re);
    (a, b)
}

/// The mean over `count` profiles of the unbiased linear autocovariance of each profile about its own
/// mean, for lags `0..len` (Gwyddion's 1-D ACF, `gwy_data_field_acf`):
///
/// `G(τ) = (1/count) Σ_profiles 1/(len - τ) Σ_{i < len - τ} (z_i - z̄)(z_{i+τ} - z̄)`.
///
/// `profile(p)` returns profile `p` (length `len`). Profiles are zero-padded to a fast size of at
/// least `2 len - 1`, so no wrap-around enters; two profiles share one complex FFT, and since the
/// inverse transform is linear the power spectra are summed before a single inverse.
pub(crate) fn mean_profile_autocovariance<'a, F>(count: usize, len: usize, profile: F) -> Vec<f64>
where
    F: Fn(usize) -> &'a [f64] + Sync,
{
    if count == 0 || len == 0 {
        return vec![0.0; len];
    }
    let size = fast_size(2 * len - 1);
    let mut planner = FftPlanner::new();
    let plans = FftPair::new(&mut planner, size);
    let scratch_len = plans.scratch_len();
    let pairs = count.div_ceil(2);
    // Sum of |Z_k|^2 of the packed transforms; |A_k|^2 + |B_k|^2 = (|Z_k|^2 + |Z_{-k}|^2) / 2.
    let packed_power = (0..pairs)
        .into_par_iter()
        .fold(
            || {
                (
                    vec![0.0f64; size],
                    vec![Complex::new(0.0, 0.0); size],
                    vec![Complex::new(0.0, 0.0); scratch_len],
                )
            },
            |(mut power, mut buffer, mut scratch), pair| {
                let a = profile(2 * pair);
                let b = (2 * pair + 1 < count).then(|| profile(2 * pair + 1));
                let mean_a = mean(a);
                let mean_b = b.map(mean).unwrap_or(0.0);
                buffer.iter_mut().for_each(|c| *c = Complex::new(0.0, 0.0));
                for (i, slot) in buffer.iter_mut().take(len).enumerate() {
                    let re = a.get(i).map_or(0.0, |v| v - mean_a);
                    let im = b.and_then(|b| b.get(i)).map_or(0.0, |v| v - mean_b);
                    *slot = Complex::new(re, im);
                }
                plans
                    .forward
                    .process_with_scratch(&mut buffer, &mut scratch);
                for (p, z) in power.iter_mut().zip(buffer.iter()) {
                    *p += z.norm_sqr();
                }
                (power, buffer, scratch)
            },
        )
        .map(|(power, _, _)| power)
        .reduce(
            || vec![0.0f64; size],
            |mut a, b| {
                a.iter_mut().zip(b.iter()).for_each(|(x, y)| *x += y);
                a
            },
        );
    let mut spectrum: Vec<Complex<f64>> = (0..size)
        .map(|k| {
            let p = 0.5 * (packed_power[k] + packed_power[(size - k) % size]);
            Complex::new(p, 0.0)
        })
        .collect();
    let mut scratch = vec![Complex::new(0.0, 0.0); scratch_len];
    plans
        .inverse
        .process_with_scratch(&mut spectrum, &mut scratch);
    let norm = 1.0 / (size as f64 * count as f64);
    (0..len)
        .map(|lag| spectrum[lag].re * norm / (len - lag) as f64)
        .collect()
}

/// Mean of a slice (0 for an empty one).
pub(crate) fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        0.0
    } else {
        values.iter().sum::<f64>() / values.len() as f64
    }
}

/// Complex values gathered together when spectra are transposed (4 x 16 bytes: one cache line).
const GATHER: usize = 4;

/// The unbiased linear 2-D autocovariance of a complete, mean-free `nx x ny` grid (row-major):
///
/// `C(τi, τj) = 1/((nx - |τi|)(ny - |τj|)) Σ z(i, j) z(i + τi, j + τj)` over the overlapping points,
///
/// returned in the centred layout: `(2 ny - 1)` rows of `(2 nx - 1)` values, lag `(τi, τj)` at index
/// `(τj + ny - 1) (2 nx - 1) + τi + nx - 1`. The grid is zero-padded to fast sizes of at least
/// `2n - 1` in each direction, so the FFT's periodicity never wraps the map onto itself.
pub(crate) fn linear_autocovariance_2d(heights: &[f64], nx: usize, ny: usize) -> Vec<f64> {
    let out_w = 2 * nx - 1;
    let out_h = 2 * ny - 1;
    let px = fast_size(out_w);
    let py = fast_size(out_h);
    let hx = px / 2 + 1;
    let mut planner = FftPlanner::new();
    let row_plans = FftPair::new(&mut planner, px);
    let col_plans = FftPair::new(&mut planner, py);
    let zero = Complex::new(0.0, 0.0);

    // Stage 1: half spectra of the data rows (two rows per complex FFT), row-major ny x hx.
    let row_spectra = half_spectra_of_rows(heights, nx, ny, &row_plans, px);

    // Stage 2: per column of the half spectrum (gathered a few columns at a time), forward FFT along
    // y, power, inverse along y. Column k occupies columns[k py .. (k + 1) py].
    let mut columns = vec![zero; hx * py];
    let col_scratch = col_plans.scratch_len();
    columns
        .par_chunks_mut(GATHER * py)
        .enumerate()
        .for_each_init(
            || vec![zero; col_scratch],
            |scratch, (block, out)| {
                let k0 = block * GATHER;
                let count = out.len() / py;
                for j in 0..ny {
                    let source = &row_spectra[j * hx + k0..j * hx + k0 + count];
                    for (b, &v) in source.iter().enumerate() {
                        out[b * py + j] = v;
                    }
                }
                for column in out.chunks_mut(py) {
                    col_plans.forward.process_with_scratch(column, scratch);
                    column
                        .iter_mut()
                        .for_each(|c| *c = Complex::new(c.norm_sqr(), 0.0));
                    col_plans.inverse.process_with_scratch(column, scratch);
                }
            },
        );
    drop(row_spectra);

    // Stage 3: inverse along x for the non-negative y lags, two lag rows per complex FFT (each row of
    // the column-inverted field is Hermitian in k because the power spectrum is real), 2 GATHER lag
    // rows per task; then the negative y lags by the point symmetry C(-τ) = C(τ).
    let mut out = vec![0.0f64; out_w * out_h];
    let norm = 1.0 / (px as f64 * py as f64);
    // Output column c holds lag τi = c - (nx - 1), found at index τi mod px of the inverse FFT.
    let source_index: Vec<usize> = (0..out_w)
        .map(|c| {
            if c + 1 >= nx {
                c + 1 - nx
            } else {
                px + c + 1 - nx
            }
        })
        .collect();
    let inverse_overlap_i: Vec<f64> = (0..out_w)
        .map(|c| 1.0 / (nx - (c as isize - (nx as isize - 1)).unsigned_abs()) as f64)
        .collect();
    let row_scratch = row_plans.scratch_len();
    let lags_per_task = 2 * GATHER;
    let (negative, non_negative) = out.split_at_mut((ny - 1) * out_w);
    non_negative
        .par_chunks_mut(lags_per_task * out_w)
        .enumerate()
        .for_each_init(
            || {
                (
                    vec![zero; GATHER * px],
                    vec![zero; row_scratch],
                    vec![zero; lags_per_task],
                )
            },
            |(buffers, scratch, gathered), (task, rows)| {
                let lag0 = task * lags_per_task;
                let lag_count = rows.len() / out_w;
                for k in 0..hx {
                    let start = k * py + lag0;
                    gathered.iter_mut().for_each(|g| *g = zero);
                    if let Some(source) = columns.get(start..start + lag_count) {
                        gathered[..lag_count].copy_from_slice(source);
                    }
                    for (p, buffer) in buffers.chunks_mut(px).enumerate() {
                        let (ga, gb) = (gathered[2 * p], gathered[2 * p + 1]);
                        // ga + i gb at k; conj(ga) + i conj(gb) at px - k.
                        buffer[k] = Complex::new(ga.re - gb.im, ga.im + gb.re);
                        if k >= 1 && px - k >= hx {
                            buffer[px - k] = Complex::new(ga.re + gb.im, gb.re - ga.im);
                        }
                    }
                }
                for (p, buffer) in buffers.chunks_mut(px).enumerate() {
                    if 2 * p >= lag_count {
                        break;
                    }
                    row_plans.inverse.process_with_scratch(buffer, scratch);
                    for half in 0..2 {
                        let local = 2 * p + half;
                        if local >= lag_count {
                            continue;
                        }
                        let lag_j = lag0 + local;
                        let scale = norm / (ny - lag_j) as f64;
                        let row = &mut rows[local * out_w..(local + 1) * out_w];
                        for ((slot, &index), &inverse_overlap) in
                            row.iter_mut().zip(&source_index).zip(&inverse_overlap_i)
                        {
                            let value = buffer[index];
                            let v = if half == 0 { value.re } else { value.im };
                            *slot = v * scale * inverse_overlap;
                        }
                    }
                }
            },
        );
    // Negative y lags: C(τi, -τj) = C(-τi, τj).
    negative
        .par_chunks_mut(out_w)
        .enumerate()
        .for_each(|(r, row)| {
            let lag_j = ny - 1 - r; // r = 0 is lag -(ny-1)
            let source = &non_negative[lag_j * out_w..(lag_j + 1) * out_w];
            for (slot, v) in row.iter_mut().zip(source.iter().rev()) {
                *slot = *v;
            }
        });
    out
}

/// Half spectra (bins `0..=size/2`) of the `ny` rows of a real row-major `nx x ny` grid, each row
/// zero-padded to `size >= nx`; two rows per complex FFT. Row-major `ny x (size/2 + 1)`.
fn half_spectra_of_rows(
    heights: &[f64],
    nx: usize,
    ny: usize,
    plans: &FftPair,
    size: usize,
) -> Vec<Complex<f64>> {
    let zero = Complex::new(0.0, 0.0);
    let half = size / 2 + 1;
    let mut spectra = vec![zero; ny * half];
    let scratch_len = plans.scratch_len();
    spectra.par_chunks_mut(2 * half).enumerate().for_each_init(
        || (vec![zero; size], vec![zero; scratch_len]),
        |(buffer, scratch), (pair, out)| {
            let j = 2 * pair;
            let first = heights.get(j * nx..(j + 1) * nx).unwrap_or(&[]);
            let second = heights.get((j + 1) * nx..(j + 2) * nx).unwrap_or(&[]);
            buffer.iter_mut().for_each(|c| *c = zero);
            for (i, slot) in buffer.iter_mut().take(nx).enumerate() {
                let re = first.get(i).copied().unwrap_or(0.0);
                let im = second.get(i).copied().unwrap_or(0.0);
                *slot = Complex::new(re, im);
            }
            plans.forward.process_with_scratch(buffer, scratch);
            for k in 0..half {
                let (a, b) = split_packed(buffer, k);
                out[k] = a;
                if let Some(slot) = out.get_mut(half + k) {
                    *slot = b;
                }
            }
        },
    );
    spectra
}

/// Squared magnitudes `|Z(k, l)|^2` of the unpadded 2-D DFT of a real `nx x ny` grid, row-major
/// (`l * nx + k`, bins in FFT order).
pub(crate) fn power_spectrum_2d(heights: &[f64], nx: usize, ny: usize) -> Vec<f64> {
    let mut planner = FftPlanner::new();
    let row_plans = FftPair::new(&mut planner, nx);
    let col_plans = FftPair::new(&mut planner, ny);
    let zero = Complex::new(0.0, 0.0);
    let half = nx / 2 + 1;
    let rows = half_spectra_of_rows(heights, nx, ny, &row_plans, nx);
    // Column transforms of the half spectrum, gathered a few columns at a time; the power of the
    // other half follows from |Z(-k, -l)| = |Z(k, l)|.
    let mut half_power = vec![0.0; half * ny];
    let col_scratch = col_plans.scratch_len();
    half_power
        .par_chunks_mut(GATHER * ny)
        .enumerate()
        .for_each_init(
            || (vec![zero; GATHER * ny], vec![zero; col_scratch]),
            |(columns, scratch), (block, out)| {
                let k0 = block * GATHER;
                let count = out.len() / ny;
                for l in 0..ny {
                    let source = &rows[l * half + k0..l * half + k0 + count];
                    for (b, &v) in source.iter().enumerate() {
                        columns[b * ny + l] = v;
                    }
                }
                for (b, column) in columns.chunks_mut(ny).take(count).enumerate() {
                    col_plans.forward.process_with_scratch(column, scratch);
                    for (slot, c) in out[b * ny..(b + 1) * ny].iter_mut().zip(column.iter()) {
                        *slot = c.norm_sqr();
                    }
                }
            },
        );
    let mut power = vec![0.0; nx * ny];
    power.par_chunks_mut(nx).enumerate().for_each(|(l, row)| {
        let mirrored_l = (ny - l) % ny;
        for (k, slot) in row.iter_mut().enumerate() {
            *slot = if k < half {
                half_power[k * ny + l]
            } else {
                half_power[(nx - k) * ny + mirrored_l]
            };
        }
    });
    power
}

/// Transpose of a row-major `rows x cols` grid (blocked for the cache).
pub(crate) fn transpose(values: &[f64], rows: usize, cols: usize) -> Vec<f64> {
    const BLOCK: usize = 16;
    let mut out = vec![0.0; rows * cols];
    out.par_chunks_mut(BLOCK * rows)
        .enumerate()
        .for_each(|(block, chunk)| {
            let c0 = block * BLOCK;
            let count = chunk.len() / rows.max(1);
            for r in 0..rows {
                let source = values
                    .get(r * cols + c0..r * cols + c0 + count)
                    .unwrap_or(&[]);
                for (b, &v) in source.iter().enumerate() {
                    chunk[b * rows + r] = v;
                }
            }
        });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pseudo_random(n: usize, seed: u64) -> Vec<f64> {
        // A small LCG: deterministic test data without pulling the rand API into the test.
        let mut state = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (0..n)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
            })
            .collect()
    }

    #[test]
    fn fast_sizes_have_small_factors() {
        assert_eq!(fast_size(1), 1);
        assert_eq!(fast_size(7), 8);
        assert_eq!(fast_size(2559), 2560);
        assert_eq!(fast_size(2047), 2048);
        assert_eq!(fast_size(593), 600);
        assert_eq!(fast_size(399), 400);
    }

    #[test]
    fn autocovariance_2d_matches_the_direct_sum() {
        for (nx, ny) in [(7usize, 5usize), (4, 6), (1, 3), (3, 1), (2, 2)] {
            let mut z = pseudo_random(nx * ny, (nx * 31 + ny) as u64);
            let m = mean(&z);
            z.iter_mut().for_each(|v| *v -= m);
            let acv = linear_autocovariance_2d(&z, nx, ny);
            let w = 2 * nx - 1;
            for tj in -(ny as isize - 1)..=(ny as isize - 1) {
                for ti in -(nx as isize - 1)..=(nx as isize - 1) {
                    let mut sum = 0.0;
                    let mut count = 0usize;
                    for j in 0..ny as isize {
                        for i in 0..nx as isize {
                            let (i2, j2) = (i + ti, j + tj);
                            if i2 >= 0 && j2 >= 0 && i2 < nx as isize && j2 < ny as isize {
                                sum += z[(j * nx as isize + i) as usize]
                                    * z[(j2 * nx as isize + i2) as usize];
                                count += 1;
                            }
                        }
                    }
                    let expected = sum / count as f64;
                    let got = acv
                        [((tj + ny as isize - 1) as usize) * w + (ti + nx as isize - 1) as usize];
                    assert!(
                        (got - expected).abs() < 1e-12,
                        "{nx}x{ny} lag ({ti},{tj}): {got} vs {expected}"
                    );
                }
            }
        }
    }

    #[test]
    fn profile_autocovariance_matches_the_direct_sum() {
        let (len, count) = (9usize, 5usize);
        let z = pseudo_random(len * count, 7);
        let acv = mean_profile_autocovariance(count, len, |p| &z[p * len..(p + 1) * len]);
        for lag in 0..len {
            let mut total = 0.0;
            for p in 0..count {
                let row = &z[p * len..(p + 1) * len];
                let m = mean(row);
                let s: f64 = (0..len - lag)
                    .map(|i| (row[i] - m) * (row[i + lag] - m))
                    .sum();
                total += s / (len - lag) as f64;
            }
            let expected = total / count as f64;
            assert!(
                (acv[lag] - expected).abs() < 1e-12,
                "lag {lag}: {} vs {expected}",
                acv[lag]
            );
        }
    }

    #[test]
    fn power_spectrum_obeys_parseval_and_matches_a_direct_dft() {
        let (nx, ny) = (6usize, 5usize);
        let z = pseudo_random(nx * ny, 3);
        let power = power_spectrum_2d(&z, nx, ny);
        let energy: f64 = z.iter().map(|v| v * v).sum();
        let total: f64 = power.iter().sum();
        assert!((total / (nx * ny) as f64 - energy).abs() < 1e-12);
        // One bin against the direct DFT.
        let (k, l) = (2usize, 3usize);
        let mut acc = Complex::new(0.0, 0.0);
        for j in 0..ny {
            for i in 0..nx {
                let phase = -2.0
                    * std::f64::consts::PI
                    * (k as f64 * i as f64 / nx as f64 + l as f64 * j as f64 / ny as f64);
                acc += Complex::new(phase.cos(), phase.sin()) * z[j * nx + i];
            }
        }
        assert!((power[l * nx + k] - acc.norm_sqr()).abs() < 1e-12);
    }
}
