//! A random fibre network: the mid-scale texture of a paper sheet, drawn in physical coordinates.
//!
//! Each fibre is an elongated ridge (or groove, where the network leaves a pore) of Gaussian cross
//! profile `exp(-(u/s)²)`, `s` = half the fibre width, along a straight axis: a rectangle of length `ℓ`
//! smoothed by the same Gaussian (`½[erf((v + ℓ/2)/s) - erf((v - ℓ/2)/s)]` along the axis), at a
//! uniformly random position and orientation. The profile of one fibre of height `a` is then
//! `a (Gaussian ⊛ rectangle)`, whose Fourier transform is
//! `F(k) = a π^½ s ℓ sinc(ℓ k_v) exp(-π² s² |k|²)` with `k_v` along the fibre — the Gaussian parts
//! combine into an isotropic factor. The fibres add up (a shot-noise field), so the layer's PSD is
//! `C(q) = ρ E[a²] E[π s² ℓ² exp(-2π² s² q²) ⟨sinc²(ℓ q cos φ)⟩_φ]` with `ρ` the number of fibres per
//! unit area and `⟨⟩_φ` the average over orientations; its variance is
//! `ρ E[a²] √(π/2) E[s ℓ - √(2/π) s²]`.

use rand::Rng;
use rand_pcg::Pcg64;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::surface::SurfaceError;

/// Geometry and amplitude of a fibre layer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FibreNetwork {
    /// Mean number of fibres covering a point (`ρ E[ℓ] E[w]`); 0 disables the layer.
    pub coverage: f64,
    /// Mean ridge height (or groove depth) of one fibre, metres; each fibre draws `a ∈ [0.5, 1.5] × this`.
    pub amplitude_m: f64,
    /// Range of fibre widths (twice the 1/e half-width `s` of the cross profile), metres.
    pub width_min_m: f64,
    pub width_max_m: f64,
    /// Range of fibre lengths, metres.
    pub length_min_m: f64,
    pub length_max_m: f64,
    /// Fraction of fibres drawn as grooves (negative amplitude): pores between fibres.
    pub groove_fraction: f64,
}

/// Most fibres one map draws; beyond it (fibres much smaller than the grid) fewer, stronger fibres
/// with the same PSD are drawn.
const MAX_FIBRES: usize = 2_000_000;

/// Profile cut-off, in units of the half-width `s` (exp(-9) ≈ 1e-4).
const CUTOFF: f64 = 3.0;

impl FibreNetwork {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        let finite = [
            self.coverage,
            self.amplitude_m,
            self.width_min_m,
            self.width_max_m,
            self.length_min_m,
            self.length_max_m,
            self.groove_fraction,
        ]
        .iter()
        .all(|v| v.is_finite());
        let ok = finite
            && self.coverage >= 0.0
            && self.amplitude_m >= 0.0
            && self.width_min_m > 0.0
            && self.width_max_m >= self.width_min_m
            && self.length_min_m > 0.0
            && self.length_max_m >= self.length_min_m
            && (0.0..=1.0).contains(&self.groove_fraction);
        if ok {
            Ok(())
        } else {
            Err(SurfaceError::InvalidParameter(format!(
                "invalid fibre network parameters: {self:?}"
            )))
        }
    }

    /// Expected variance of the layer on an unbounded sheet, m² (see the module documentation).
    pub fn variance(&self) -> f64 {
        let mean_width = 0.5 * (self.width_min_m + self.width_max_m);
        let mean_length = 0.5 * (self.length_min_m + self.length_max_m);
        let density = self.coverage / (mean_width * mean_length);
        let root = (std::f64::consts::PI / 2.0).sqrt();
        let (w0, w1) = (self.width_min_m, self.width_max_m);
        let mean_square_half_width = (w0 * w0 + w0 * w1 + w1 * w1) / 12.0;
        density
            * self.mean_square_amplitude()
            * root
            * (0.5 * mean_width * mean_length - mean_square_half_width / root)
    }

    /// `E[a²]`: each fibre's height is `amplitude_m (0.5 + U)`, U uniform in [0, 1], so 13/12 amplitude².
    fn mean_square_amplitude(&self) -> f64 {
        self.amplitude_m * self.amplitude_m * 13.0 / 12.0
    }

    /// The layer's isotropic 2-D PSD at frequency `q` (cycles/m), m⁴ (see the module documentation;
    /// the width and length distributions are averaged by 6-point midpoint rules).
    pub fn psd(&self, q: f64) -> f64 {
        if self.coverage == 0.0 || self.amplitude_m == 0.0 {
            return 0.0;
        }
        let mean_width = 0.5 * (self.width_min_m + self.width_max_m);
        let mean_length = 0.5 * (self.length_min_m + self.length_max_m);
        let density = self.coverage / (mean_width * mean_length);
        const NODES: usize = 6;
        let mut average = 0.0;
        for a in 0..NODES {
            let t = (a as f64 + 0.5) / NODES as f64;
            let s = 0.5 * (self.width_min_m + (self.width_max_m - self.width_min_m) * t);
            let gaussian = std::f64::consts::PI
                * s
                * s
                * (-2.0 * (std::f64::consts::PI * s * q).powi(2)).exp();
            if gaussian == 0.0 {
                continue;
            }
            for b in 0..NODES {
                let t = (b as f64 + 0.5) / NODES as f64;
                let length = self.length_min_m + (self.length_max_m - self.length_min_m) * t;
                average += gaussian * length * length * orientation_average_sinc2(length * q);
            }
        }
        density * self.mean_square_amplitude() * average / (NODES * NODES) as f64
    }

    /// Draws the fibres over an `nx x ny` grid of spacing `d` (point (i, j) at (i d, j d)) and adds
    /// them to `heights` (row-major). Fibres whose centres lie up to half a maximum length outside the
    /// grid are drawn too, so the edges are covered like the centre.
    pub(crate) fn render(
        &self,
        heights: &mut [f64],
        nx: usize,
        ny: usize,
        d: f64,
        rng: &mut Pcg64,
    ) -> Result<(), SurfaceError> {
        self.validate()?;
        if self.coverage == 0.0 || self.amplitude_m == 0.0 || heights.len() != nx * ny {
            return Ok(());
        }
        let margin = 0.5 * self.length_max_m + CUTOFF * 0.5 * self.width_max_m;
        let (x_min, y_min) = (-margin, -margin);
        let span_x = nx as f64 * d + 2.0 * margin;
        let span_y = ny as f64 * d + 2.0 * margin;
        let mean_width = 0.5 * (self.width_min_m + self.width_max_m);
        let mean_length = 0.5 * (self.length_min_m + self.length_max_m);
        let expected = self.coverage * span_x * span_y / (mean_width * mean_length);
        if !expected.is_finite() {
            return Err(SurfaceError::InvalidParameter(
                "fibre network: the number of fibres is not finite".into(),
            ));
        }
        let wanted = expected.round().max(1.0);
        let count = wanted.min(MAX_FIBRES as f64) as usize;
        // Fewer fibres, each sqrt(wanted / count) stronger, keep the PSD (variance ∝ ρ a²).
        let boost = (wanted / count as f64).sqrt();
        let mut fibres = Vec::with_capacity(count);
        for _ in 0..count {
            let centre_x = x_min + span_x * rng.random::<f64>();
            let centre_y = y_min + span_y * rng.random::<f64>();
            let angle = std::f64::consts::PI * rng.random::<f64>();
            let width =
                self.width_min_m + (self.width_max_m - self.width_min_m) * rng.random::<f64>();
            let length =
                self.length_min_m + (self.length_max_m - self.length_min_m) * rng.random::<f64>();
            let magnitude = self.amplitude_m * (0.5 + rng.random::<f64>()) * boost;
            let sign = if rng.random::<f64>() < self.groove_fraction {
                -1.0
            } else {
                1.0
            };
            fibres.push(Fibre {
                centre_x,
                centre_y,
                cos: angle.cos(),
                sin: angle.sin(),
                half_length: 0.5 * length,
                half_width: 0.5 * width,
                amplitude: sign * magnitude,
            });
        }
        // Bands of rows in parallel; each band adds its fibres in drawing order, so each point's sum
        // (and the map) is the same whatever the number of threads.
        const BAND_ROWS: usize = 8;
        let band_count = ny.div_ceil(BAND_ROWS);
        let mut bands: Vec<Vec<usize>> = vec![Vec::new(); band_count];
        for (index, fibre) in fibres.iter().enumerate() {
            if let Some((first, last)) = fibre.row_range(ny, d) {
                for band in bands
                    .iter_mut()
                    .take(last / BAND_ROWS + 1)
                    .skip(first / BAND_ROWS)
                {
                    band.push(index);
                }
            }
        }
        heights
            .par_chunks_mut(nx * BAND_ROWS)
            .zip(bands.par_iter())
            .enumerate()
            .for_each(|(band, (rows, members))| {
                for &index in members {
                    fibres[index].add_rows(rows, band * BAND_ROWS, nx, d);
                }
            });
        Ok(())
    }
}

/// One straight fibre.
struct Fibre {
    centre_x: f64,
    centre_y: f64,
    cos: f64,
    sin: f64,
    half_length: f64,
    /// 1/e half-width `s` of the Gaussian cross profile.
    half_width: f64,
    amplitude: f64,
}

impl Fibre {
    /// Adds the fibre's heights to the whole grid.
    #[cfg(test)]
    fn add_to(&self, heights: &mut [f64], nx: usize, _ny: usize, d: f64) {
        self.add_rows(heights, 0, nx, d);
    }

    /// Half-extent of the fibre's cut-off rectangle along y, metres.
    fn reach_y(&self) -> f64 {
        let along = self.half_length + CUTOFF * self.half_width;
        let across = CUTOFF * self.half_width;
        along * self.sin.abs() + across * self.cos.abs()
    }

    /// First and last grid rows (of `ny`) the fibre touches, or None.
    fn row_range(&self, ny: usize, d: f64) -> Option<(usize, usize)> {
        let reach_y = self.reach_y();
        let first = ((self.centre_y - reach_y) / d).ceil().max(0.0);
        let last = ((self.centre_y + reach_y) / d).floor().min(ny as f64 - 1.0);
        if first.is_nan() || last.is_nan() || first > last {
            None
        } else {
            Some((first as usize, last as usize))
        }
    }

    /// Adds the fibre's heights to `rows`, the consecutive grid rows from `first_row` on, visiting only
    /// the points inside its cut-off rectangle.
    fn add_rows(&self, rows: &mut [f64], first_row: usize, nx: usize, d: f64) {
        let row_count = rows.len() / nx.max(1);
        if row_count == 0 {
            return;
        }
        let along = self.half_length + CUTOFF * self.half_width;
        let across = CUTOFF * self.half_width;
        let reach_y = self.reach_y();
        let j_lo = ((self.centre_y - reach_y) / d).ceil().max(first_row as f64);
        let j_hi = ((self.centre_y + reach_y) / d)
            .floor()
            .min((first_row + row_count - 1) as f64);
        if j_lo.is_nan() || j_hi.is_nan() || j_lo > j_hi {
            return;
        }
        let inverse_width = 1.0 / self.half_width;
        for j in j_lo as usize..=j_hi as usize {
            let y = j as f64 * d - self.centre_y;
            // |cos X + sin y| <= along and |-sin X + cos y| <= across, for X = x - centre_x.
            let Some((a_lo, a_hi)) = interval(self.cos, self.sin * y, along) else {
                continue;
            };
            let Some((b_lo, b_hi)) = interval(-self.sin, self.cos * y, across) else {
                continue;
            };
            let x_lo = a_lo.max(b_lo) + self.centre_x;
            let x_hi = a_hi.min(b_hi) + self.centre_x;
            let i_lo = (x_lo / d).ceil().max(0.0);
            let i_hi = (x_hi / d).floor().min(nx as f64 - 1.0);
            if i_lo.is_nan() || i_hi.is_nan() || i_lo > i_hi {
                continue;
            }
            let local = j - first_row;
            let row = &mut rows[local * nx..(local + 1) * nx];
            let (first, last) = (i_lo as usize, i_hi as usize);
            // Across the fibre u moves by a fixed step per point, so exp(-u²) follows a two-term
            // product recurrence (two multiplications a point instead of an exp), restarted from
            // an exact exp every RESTART points to keep rounding at a few ulp.
            const RESTART: usize = 128;
            let u_step = -self.sin * d * inverse_width;
            let ratio_step = (-2.0 * u_step * u_step).exp();
            let inner = self.half_length - CUTOFF * self.half_width;
            let (mut profile, mut ratio) = (0.0, 0.0);
            for (k, h) in row[first..=last].iter_mut().enumerate() {
                let i = first + k;
                let x = i as f64 * d - self.centre_x;
                if k % RESTART == 0 {
                    let u = (-self.sin * x + self.cos * y) * inverse_width;
                    profile = (-(u * u)).exp();
                    ratio = (-(2.0 * u * u_step + u_step * u_step)).exp();
                }
                let v = self.cos * x + self.sin * y;
                let along_profile = if v.abs() < inner {
                    1.0
                } else {
                    0.5 * (erf((v + self.half_length) * inverse_width)
                        - erf((v - self.half_length) * inverse_width))
                };
                *h += self.amplitude * along_profile * profile;
                profile *= ratio;
                ratio *= ratio_step;
            }
        }
    }
}

/// `⟨sinc²(x cos φ)⟩` over φ uniform in [0, π), `sinc(t) = sin(πt)/(πt)`: midpoint rule with enough
/// points to follow the oscillations, and the asymptote `1/(π x)` (plus the next term) for large `x`.
fn orientation_average_sinc2(x: f64) -> f64 {
    let x = x.abs();
    if x < 1e-9 {
        return 1.0;
    }
    if x > 200.0 {
        // ∫ sinc²(x cos φ) dφ / π ≈ (1/π) ∫ sinc²(x t) dt / √(1 - t²) → 1/(π x) + O(1/x²)... the
        // oscillating remainder averages out; the leading term is accurate to < 0.5 % here.
        return 1.0 / (std::f64::consts::PI * x);
    }
    let points = 64 + (16.0 * x) as usize;
    let mut sum = 0.0;
    for k in 0..points {
        let phi = std::f64::consts::PI * (k as f64 + 0.5) / points as f64;
        let t = std::f64::consts::PI * x * phi.cos();
        let sinc = if t.abs() < 1e-12 { 1.0 } else { t.sin() / t };
        sum += sinc * sinc;
    }
    sum / points as f64
}

/// The error function, |error| < 1.2e-7 (Numerical Recipes' erfc Chebyshev fit).
fn erf(x: f64) -> f64 {
    let z = x.abs();
    // 1 - erf(6) < 3e-17: below the fit's error, and exp would underflow further out.
    if z > 6.0 {
        return x.signum();
    }
    let t = 1.0 / (1.0 + 0.5 * z);
    let tail = t
        * (-z * z - 1.265_512_23
            + t * (1.000_023_68
                + t * (0.374_091_96
                    + t * (0.096_784_18
                        + t * (-0.186_288_06
                            + t * (0.278_868_07
                                + t * (-1.135_203_98
                                    + t * (1.488_515_87
                                        + t * (-0.822_152_23 + t * 0.170_872_77)))))))))
            .exp();
    if x >= 0.0 {
        1.0 - tail
    } else {
        tail - 1.0
    }
}

/// Solutions X of `|slope X + offset| <= reach`, or None when there are none.
fn interval(slope: f64, offset: f64, reach: f64) -> Option<(f64, f64)> {
    if slope.abs() < 1e-12 {
        return (offset.abs() <= reach).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let a = (-reach - offset) / slope;
    let b = (reach - offset) / slope;
    Some((a.min(b), a.max(b)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn network() -> FibreNetwork {
        FibreNetwork {
            coverage: 3.0,
            amplitude_m: 1e-6,
            width_min_m: 20e-6,
            width_max_m: 40e-6,
            length_min_m: 200e-6,
            length_max_m: 600e-6,
            groove_fraction: 0.5,
        }
    }

    #[test]
    fn a_single_horizontal_fibre_has_its_profile() {
        let fibre = Fibre {
            centre_x: 50e-6,
            centre_y: 20e-6,
            cos: 1.0,
            sin: 0.0,
            half_length: 20e-6,
            half_width: 5e-6,
            amplitude: 2e-6,
        };
        let (nx, ny, d) = (101, 41, 1e-6);
        let mut heights = vec![0.0; nx * ny];
        fibre.add_to(&mut heights, nx, ny, d);
        // Centre: full amplitude; 5 um off the axis: 1/e.
        assert!((heights[20 * nx + 50] - 2e-6).abs() < 1e-12);
        assert!((heights[25 * nx + 50] - 2e-6 / std::f64::consts::E).abs() < 1e-12);
        // At the end of the rectangle the smoothed profile is one half (erf(8)/2 + erf(0)/2).
        assert!((heights[20 * nx + 70] - 1e-6).abs() < 1e-12);
        // Beyond the cut-off: nothing.
        assert_eq!(heights[20 * nx + 95], 0.0);
        assert_eq!(heights[38 * nx + 50], 0.0);
    }

    #[test]
    fn erf_and_orientation_average() {
        assert!((erf(0.5) - 0.520_499_877_8).abs() < 2e-7);
        assert!((erf(-1.5) + 0.966_105_146_5).abs() < 2e-7);
        assert_eq!(orientation_average_sinc2(0.0), 1.0);
        // The two branches agree where they meet.
        let below = orientation_average_sinc2(199.9);
        let above = orientation_average_sinc2(200.1);
        assert!((below / above - 1.0).abs() < 0.01, "{below} {above}");
    }

    #[test]
    fn psd_integrates_to_the_variance() {
        let net = network();
        let (mut integral, mut previous) = (0.0, None::<(f64, f64)>);
        for k in 0..=8000 {
            let q = 1e1 * 10f64.powf(k as f64 * 5e-4);
            let value = net.psd(q) * std::f64::consts::TAU * q;
            if let Some((q0, v0)) = previous {
                integral += 0.5 * (value + v0) * (q - q0);
            }
            previous = Some((q, value));
        }
        let expected = net.variance();
        assert!(
            (integral / expected - 1.0).abs() < 0.01,
            "{integral:e} vs {expected:e}"
        );
    }

    #[test]
    fn layer_variance_matches_the_shot_noise_formula() {
        let net = network();
        let (nx, ny, d) = (400, 400, 4e-6);
        let mut total = 0.0;
        let runs = 3;
        for seed in 0..runs {
            let mut rng = Pcg64::seed_from_u64(seed);
            let mut heights = vec![0.0; nx * ny];
            net.render(&mut heights, nx, ny, d, &mut rng).unwrap();
            let n = heights.len() as f64;
            let mean = heights.iter().sum::<f64>() / n;
            total += heights.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / n;
        }
        let measured = total / runs as f64;
        let expected = net.variance();
        assert!(
            (measured / expected - 1.0).abs() < 0.15,
            "{measured:e} vs {expected:e}"
        );
    }
}
