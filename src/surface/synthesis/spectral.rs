//! Spectral machinery shared by the random generators: 2-D FFTs, frequency grids, seeded Gaussian
//! white noise and the two ways a stationary Gaussian field is filtered out of it.
//!
//! Conventions: a grid of `nx x ny` points, row-major (`j * nx + i`), spacings `dx`, `dy` (metres).
//! Spatial frequencies `q` are in cycles per metre; a 2-D power spectral density `C(qx, qy)` is in m⁴
//! and normalised so that the height variance is `∫∫ C dqx dqy` (the discrete sum `Σ C Δqx Δqy`).
//! The forward FFT is unnormalised (`X_k = Σ x_j e^{-2πi jk/N}`), as is the inverse.

use rand::Rng;
use rand_pcg::Pcg64;
use rayon::prelude::*;
use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

use crate::surface::SurfaceError;

/// Largest number of grid points a generator will allocate (complex f64: 1 GiB at this size).
pub(crate) const MAX_GRID_POINTS: usize = 1 << 26;

/// Checks a generator grid and returns `nx * ny`.
pub(crate) fn check_grid(nx: usize, ny: usize, dx: f64, dy: f64) -> Result<usize, SurfaceError> {
    if nx == 0 || ny == 0 {
        return Err(SurfaceError::InvalidGrid(format!(
            "a synthetic map needs at least one point in each direction, got {nx} x {ny}"
        )));
    }
    if !(dx.is_finite() && dy.is_finite() && dx > 0.0 && dy > 0.0) {
        return Err(SurfaceError::InvalidSpacing { dx, dy });
    }
    match nx.checked_mul(ny) {
        Some(n) if n <= MAX_GRID_POINTS => Ok(n),
        _ => Err(SurfaceError::InvalidParameter(format!(
            "a {nx} x {ny} synthetic grid exceeds the limit of {MAX_GRID_POINTS} points"
        ))),
    }
}

/// Checks that a length parameter is finite and strictly positive.
pub(crate) fn positive(name: &str, value: f64) -> Result<f64, SurfaceError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SurfaceError::InvalidParameter(format!(
            "{name} must be finite and positive, got {value}"
        )))
    }
}

/// Checks that a parameter is finite and not negative.
pub(crate) fn non_negative(name: &str, value: f64) -> Result<f64, SurfaceError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(SurfaceError::InvalidParameter(format!(
            "{name} must be finite and not negative, got {value}"
        )))
    }
}

/// Signed index of DFT bin `k` of an `n`-point transform: `0, 1, …, n/2, -(n/2 - 1), …, -1`
/// (for even `n` the Nyquist bin counts as positive).
pub(crate) fn signed_index(k: usize, n: usize) -> f64 {
    if k <= n / 2 {
        k as f64
    } else {
        k as f64 - n as f64
    }
}

/// Frequencies (cycles per metre) of the `n` DFT bins of a grid with spacing `d`.
pub(crate) fn frequencies(n: usize, d: f64) -> Vec<f64> {
    let step = 1.0 / (n as f64 * d);
    (0..n).map(|k| signed_index(k, n) * step).collect()
}

/// Smallest size `>= n` whose prime factors are 2, 3, 5 and 7 (fast for rustfft).
pub(crate) fn fft_friendly_size(n: usize) -> usize {
    let mut m = n.max(1);
    loop {
        let mut r = m;
        for p in [2, 3, 5, 7] {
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

/// Fills `out` with independent standard normal numbers (Box–Muller on the PCG stream, two per pair
/// of uniforms). Deterministic for a given generator state, and identical to drawing the pairs one
/// after the other: every pair takes exactly two draws, so blocks of pairs are generated in parallel
/// from copies of the generator jumped ahead to their first draw (`advance`), and `rng` ends where the
/// sequential loop would leave it.
pub(crate) fn fill_standard_normal(rng: &mut Pcg64, out: &mut [f64]) {
    const BLOCK_PAIRS: usize = 1 << 14;
    let pairs = out.len() / 2;
    let (paired, rest) = out.split_at_mut(2 * pairs);
    let start = rng.clone();
    paired
        .par_chunks_mut(2 * BLOCK_PAIRS)
        .enumerate()
        .for_each(|(block, values)| {
            let mut local = start.clone();
            local.advance(2 * (block * BLOCK_PAIRS) as u128);
            for pair in values.chunks_exact_mut(2) {
                let (a, b) = box_muller(&mut local);
                pair[0] = a;
                pair[1] = b;
            }
        });
    rng.advance(2 * pairs as u128);
    for last in rest {
        *last = box_muller(rng).0;
    }
}

/// One pair of independent standard normal numbers.
pub(crate) fn box_muller(rng: &mut Pcg64) -> (f64, f64) {
    // 1 - U lies in (0, 1], so the logarithm is finite.
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    let radius = (-2.0 * u1.ln()).sqrt();
    let angle = std::f64::consts::TAU * u2;
    (radius * angle.cos(), radius * angle.sin())
}

/// In-place 2-D FFT of a row-major `nx x ny` complex grid (`inverse` selects the sign; neither
/// direction is normalised). Rows (then columns) are transformed in parallel; each 1-D transform is
/// independent, so the result does not depend on the number of threads.
pub(crate) fn fft_2d(data: &mut [Complex<f64>], nx: usize, ny: usize, inverse: bool) {
    if data.len() != nx * ny || nx == 0 || ny == 0 {
        return;
    }
    let mut planner = FftPlanner::<f64>::new();
    let plan = |planner: &mut FftPlanner<f64>, n: usize| {
        if inverse {
            planner.plan_fft_inverse(n)
        } else {
            planner.plan_fft_forward(n)
        }
    };
    let row_fft = plan(&mut planner, nx);
    let col_fft = plan(&mut planner, ny);
    transform_lines(data, nx, row_fft.as_ref());
    if ny > 1 {
        let mut transposed = vec![Complex::new(0.0, 0.0); nx * ny];
        for (j, row) in data.chunks_exact(nx).enumerate() {
            for (i, value) in row.iter().enumerate() {
                transposed[i * ny + j] = *value;
            }
        }
        transform_lines(&mut transposed, ny, col_fft.as_ref());
        for (i, column) in transposed.chunks_exact(ny).enumerate() {
            for (j, value) in column.iter().enumerate() {
                data[j * nx + i] = *value;
            }
        }
    }
}

/// Applies `fft` to every consecutive line of `len` values, in parallel blocks of lines.
fn transform_lines(data: &mut [Complex<f64>], len: usize, fft: &dyn rustfft::Fft<f64>) {
    let lines_per_block = (16_384 / len.max(1)).max(1);
    data.par_chunks_mut(len * lines_per_block)
        .for_each(|block| {
            let mut scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
            fft.process_with_scratch(block, &mut scratch);
        });
}

/// A stationary Gaussian field whose 2-D PSD is `psd(qx, qy)` (m⁴, q in cycles/m), sampled on the
/// `nx x ny` grid as a periodic field: each DFT bin gets an independent complex normal amplitude of
/// variance `2 C(q) Δqx Δqy` and the real part of the inverse transform is kept, so the height
/// variance is `Σ C Δqx Δqy`. The mean (q = 0) bin is left empty.
pub(crate) fn field_from_psd(
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    rng: &mut Pcg64,
    psd: impl Fn(f64, f64) -> f64,
) -> Vec<f64> {
    let mut spectrum = noise_spectrum(nx, ny, rng);
    let qx = frequencies(nx, dx);
    let qy = frequencies(ny, dy);
    let cell = 1.0 / (nx as f64 * dx) / (ny as f64 * dy);
    for (j, &fy) in qy.iter().enumerate() {
        for (i, &fx) in qx.iter().enumerate() {
            let power = psd(fx, fy);
            let amplitude = if power.is_finite() && power > 0.0 {
                (power * cell).sqrt()
            } else {
                0.0
            };
            spectrum[j * nx + i] *= amplitude;
        }
    }
    spectrum[0] = Complex::new(0.0, 0.0);
    fft_2d(&mut spectrum, nx, ny, true);
    spectrum.iter().map(|c| c.re).collect()
}

/// A periodic stationary Gaussian field of unit variance whose autocorrelation, sampled at the grid's
/// lags, is exactly `acf(τx, τy)` (circulant embedding: the DFT of the periodised ACF is the discrete
/// PSD; the rare negative bins of a periodised ACF are set to zero). `acf(0, 0)` must be 1.
pub(crate) fn field_from_acf(
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    rng: &mut Pcg64,
    acf: impl Fn(f64, f64) -> f64,
) -> Vec<f64> {
    let mut discrete_psd = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        let tau_y = signed_index(j, ny) * dy;
        for i in 0..nx {
            let tau_x = signed_index(i, nx) * dx;
            discrete_psd.push(Complex::new(acf(tau_x, tau_y), 0.0));
        }
    }
    fft_2d(&mut discrete_psd, nx, ny, false);
    let total = (nx * ny) as f64;
    let mut spectrum = noise_spectrum(nx, ny, rng);
    for (value, power) in spectrum.iter_mut().zip(discrete_psd.iter()) {
        let power = power.re.max(0.0);
        *value *= (power / total).sqrt();
    }
    spectrum[0] = Complex::new(0.0, 0.0);
    fft_2d(&mut spectrum, nx, ny, true);
    spectrum.iter().map(|c| c.re).collect()
}

/// Complex white noise: independent standard normal real and imaginary parts on every bin.
pub(crate) fn noise_spectrum(nx: usize, ny: usize, rng: &mut Pcg64) -> Vec<Complex<f64>> {
    let mut normals = vec![0.0; 2 * nx * ny];
    fill_standard_normal(rng, &mut normals);
    normals
        .chunks_exact(2)
        .map(|pair| Complex::new(pair[0], pair[1]))
        .collect()
}

/// Removes the mean and rescales the heights so that their root mean square is exactly `sq_m`
/// (ISO 25178 Sq about the mean plane of a periodic map, Eq. (4) of the paper). When the field has
/// no variance, `cause` may say why (it is added to the error).
pub(crate) fn rescale_to_sq(
    heights: &mut [f64],
    sq_m: f64,
    cause: impl FnOnce() -> Option<String>,
) -> Result<(), SurfaceError> {
    if heights.is_empty() {
        return Ok(());
    }
    let n = heights.len() as f64;
    let mean = heights.iter().sum::<f64>() / n;
    heights.iter_mut().for_each(|h| *h -= mean);
    let rms = (heights.iter().map(|h| h * h).sum::<f64>() / n).sqrt();
    if sq_m == 0.0 {
        heights.iter_mut().for_each(|h| *h = 0.0);
        return Ok(());
    }
    if !(rms.is_finite() && rms > 0.0) {
        let sq = crate::surface::format_length(sq_m);
        let why = match cause() {
            Some(cause) => format!("{cause}, so it cannot be scaled to Sq = {sq}"),
            None => format!("cannot scale it to Sq = {sq}"),
        };
        return Err(SurfaceError::InvalidParameter(format!(
            "the generated field has no variance on this grid ({} points): {why}",
            heights.len()
        )));
    }
    let factor = sq_m / rms;
    heights.iter_mut().for_each(|h| *h *= factor);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The parallel fill gives the numbers of the sequential Box-Muller loop, bit for bit, and leaves
    /// the generator in the same state (odd lengths and lengths spanning several blocks included).
    #[test]
    fn parallel_normals_equal_the_sequential_stream() {
        for len in [0usize, 1, 2, 7, 32_768, 2 * 16_384 * 3 + 5] {
            let mut sequential_rng = Pcg64::seed_from_u64(11);
            let mut expected = Vec::with_capacity(len);
            while expected.len() + 2 <= len {
                let (a, b) = box_muller(&mut sequential_rng);
                expected.extend([a, b]);
            }
            if expected.len() < len {
                expected.push(box_muller(&mut sequential_rng).0);
            }
            let mut rng = Pcg64::seed_from_u64(11);
            let mut values = vec![0.0; len];
            fill_standard_normal(&mut rng, &mut values);
            assert!(
                values
                    .iter()
                    .zip(&expected)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "length {len}"
            );
            assert_eq!(
                rng.random::<u64>(),
                sequential_rng.random::<u64>(),
                "length {len}"
            );
        }
    }

    #[test]
    fn fft_round_trip_and_known_transform() {
        let (nx, ny) = (6, 5);
        let original: Vec<Complex<f64>> = (0..nx * ny)
            .map(|k| Complex::new((k as f64 * 0.37).sin(), 0.0))
            .collect();
        let mut data = original.clone();
        fft_2d(&mut data, nx, ny, false);
        // The DC bin is the sum of the inputs.
        let sum: f64 = original.iter().map(|c| c.re).sum();
        assert!((data[0].re - sum).abs() < 1e-12);
        fft_2d(&mut data, nx, ny, true);
        for (a, b) in data.iter().zip(original.iter()) {
            assert!((a.re / (nx * ny) as f64 - b.re).abs() < 1e-12);
            assert!((a.im / (nx * ny) as f64).abs() < 1e-12);
        }
    }

    #[test]
    fn friendly_sizes_and_signed_bins() {
        assert_eq!(fft_friendly_size(11), 12);
        assert_eq!(fft_friendly_size(512), 512);
        assert_eq!(fft_friendly_size(1021), 1024);
        assert_eq!(signed_index(3, 6), 3.0);
        assert_eq!(signed_index(4, 6), -2.0);
        assert_eq!(signed_index(2, 5), 2.0);
        assert_eq!(signed_index(3, 5), -2.0);
    }

    #[test]
    fn white_psd_gives_its_variance() {
        // A flat PSD C over the whole band has variance C / (dx dy) (minus the empty mean bin).
        let mut rng = Pcg64::seed_from_u64(3);
        let (nx, ny, d) = (128, 128, 1e-6);
        let level = 2.5e-24;
        let field = field_from_psd(nx, ny, d, d, &mut rng, |_, _| level);
        let variance = field.iter().map(|h| h * h).sum::<f64>() / field.len() as f64;
        let expected = level / (d * d) * (1.0 - 1.0 / (nx * ny) as f64);
        assert!(
            (variance / expected - 1.0).abs() < 0.03,
            "{variance} vs {expected}"
        );
    }

    #[test]
    fn normals_have_unit_variance() {
        let mut rng = Pcg64::seed_from_u64(11);
        let mut values = vec![0.0; 20001];
        fill_standard_normal(&mut rng, &mut values);
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let variance = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        assert!(mean.abs() < 0.03);
        assert!((variance - 1.0).abs() < 0.03);
    }
}
