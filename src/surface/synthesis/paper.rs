//! Synthetic paper-like surfaces: a physical, multiscale MODEL of the five grades of the paper
//! (Q-, Q+ office papers; C coated; JET-, JET+ inkjet), built to reproduce the trend of Fig. 2 (Sq
//! falling with the magnification) — not measured data.
//!
//! The surface is the sum of components specified in physical units, so the same surface statistics
//! are sampled whatever the objective; only the field (`nx * spacing`) and the step change:
//!
//! * formation: mm-scale undulation of the sheet, a von Kármán PSD
//!   `C(q) = σ² (a² H / π) (1 + a² q²)^-(1+H)`, `a = 2π ξ` (variance σ², flat below `1/(2π ξ)`);
//! * fibre network: random straight fibres (ridges, and grooves where pores open) of width 20–40 µm
//!   and length of hundreds of µm, random position and orientation ([`FibreNetwork`], a shot-noise
//!   field of known variance);
//! * fines: small-scale Gaussian roughness, ACF `σ² exp(-r²/L²)`, PSD `σ² π L² exp(-π² L² q²)`;
//! * coating (grades C, JET-, JET+): the coating levels the base sheet — its heights are low-pass
//!   filtered by `T(q) = (1 + (q λc)^(2n))^(-1/2)` (long wavelengths are followed, short ones filled) —
//!   and adds the coating's own pigment roughness (Gaussian ACF).
//!
//! The map is generated on a grid twice as large as the field in each direction (seeded PCG-64 for the
//! fibres and the white noise, FFT filtering over the whole padded grid), and the centre field is
//! kept: like a real measurement, the field is not periodic and wavelengths a little longer than the
//! field show up as a tilt and curvature (the tilt is removed by levelling). So the measured Sq falls
//! with the magnification as in the paper's Fig. 2: "reducing the field of measurement ... acts as a
//! filter. Only the smallest roughness wavelengths are maintained with the bigger objectives".
//!
//! Calibration: the component amplitudes were chosen so that the levelled Sq of JET+ matches the two
//! numbers the paper states (292 nm at x20, 44 nm at x100, Section 4A), the Sq of office paper Q- is a
//! few µm at x5 and some hundreds of nm at x100, and the ranking JET+ < C < Q+ < JET- < Q- (the
//! order of the PPS roughness of Table 1 and of the gloss of Table 2) holds at every magnification.
//! The other grades' values are order-of-magnitude guesses, not the paper's curves. The model's own
//! prediction ([`PaperModel::expected_sq`], root mean square over maps, 1280 x 1024 points) is, in nm:
//!
//! | grade | x5 | x10 | x20 | x50 | x100 |
//! |---|---|---|---|---|---|
//! | Q-   | 4674 | 3047 | 1978 | 1204 | 850 |
//! | JET- | 3453 | 2259 | 1477 | 915 | 658 |
//! | Q+   | 2935 | 1898 | 1211 | 709 | 486 |
//! | C    | 2200 | 1421 | 898 | 491 | 284 |
//! | JET+ | 998 | 595 | 302 | 88 | 44 |
//!
//! Single maps scatter around these values by 10–25 % (most at x5, where few formation wavelengths fit
//! in the field); the mean of 20 maps, as in the paper, is within a few per cent (for JET+ at x20 the
//! mean Sq of 20 maps came out between 269 and 297 nm over five sets of seeds).

use std::fmt;
use std::str::FromStr;

use rand::SeedableRng;
use rand_pcg::Pcg64;
use rayon::prelude::*;
use rustfft::num_complex::Complex;
use serde::{Deserialize, Serialize};

use super::fibres::FibreNetwork;
use super::metadata::synthetic_metadata;
use super::spectral::{
    check_grid, fft_2d, fft_friendly_size, frequencies, noise_spectrum, positive,
};
use crate::study::Magnification;
use crate::surface::{format_length_pair, HeightMap, SurfaceError};

/// The five paper grades of the study (Section 2C, Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum PaperGrade {
    /// Common office paper, the lower quality ("Q-").
    #[serde(rename = "Q-")]
    QMinus,
    /// Common office paper, the better quality ("Q+").
    #[serde(rename = "Q+")]
    QPlus,
    /// Coated paper ("C").
    #[serde(rename = "C")]
    Coated,
    /// Inkjet paper, the lower quality ("JET-").
    #[serde(rename = "JET-")]
    JetMinus,
    /// Inkjet paper of photographic quality ("JET+").
    #[serde(rename = "JET+")]
    JetPlus,
}

impl PaperGrade {
    /// All grades, in the order of the paper's tables.
    pub const ALL: [PaperGrade; 5] = [
        PaperGrade::QMinus,
        PaperGrade::QPlus,
        PaperGrade::Coated,
        PaperGrade::JetMinus,
        PaperGrade::JetPlus,
    ];

    /// The paper's name of the grade: "Q-", "Q+", "C", "JET-", "JET+".
    pub fn name(self) -> &'static str {
        match self {
            PaperGrade::QMinus => "Q-",
            PaperGrade::QPlus => "Q+",
            PaperGrade::Coated => "C",
            PaperGrade::JetMinus => "JET-",
            PaperGrade::JetPlus => "JET+",
        }
    }

    /// A one-line description.
    pub fn description(self) -> &'static str {
        match self {
            PaperGrade::QMinus => "office paper, lower quality (uncoated)",
            PaperGrade::QPlus => "office paper, better quality (uncoated)",
            PaperGrade::Coated => "coated paper",
            PaperGrade::JetMinus => "inkjet paper, lower quality (matte coating)",
            PaperGrade::JetPlus => "inkjet paper of photographic quality (glossy coating)",
        }
    }

    /// The grades ordered from the smoothest to the roughest surface (the model's ranking).
    pub const SMOOTHEST_FIRST: [PaperGrade; 5] = [
        PaperGrade::JetPlus,
        PaperGrade::Coated,
        PaperGrade::QPlus,
        PaperGrade::JetMinus,
        PaperGrade::QMinus,
    ];

    /// The physical surface model of this grade (see the module documentation).
    pub fn model(self) -> PaperModel {
        const UM: f64 = 1e-6;
        const NM: f64 = 1e-9;
        let fibres = |amplitude_m: f64| FibreNetwork {
            coverage: 3.0,
            amplitude_m,
            width_min_m: 20.0 * UM,
            width_max_m: 40.0 * UM,
            length_min_m: 300.0 * UM,
            length_max_m: 900.0 * UM,
            groove_fraction: 0.55,
        };
        let formation = |sigma_m: f64, hurst: f64| VonKarman {
            sigma_m,
            correlation_m: 1000.0 * UM,
            hurst,
        };
        let fines = |sigma_m: f64| GaussianRoughness {
            sigma_m,
            correlation_m: 3.0 * UM,
        };
        match self {
            PaperGrade::QMinus => PaperModel {
                formation: formation(9.5 * UM, 0.75),
                fibres: fibres(0.65 * UM),
                fines: fines(300.0 * NM),
                coating: None,
            },
            PaperGrade::QPlus => PaperModel {
                formation: formation(6.0 * UM, 0.75),
                fibres: fibres(0.35 * UM),
                fines: fines(150.0 * NM),
                coating: None,
            },
            PaperGrade::JetMinus => PaperModel {
                formation: formation(7.0 * UM, 0.75),
                fibres: fibres(0.5 * UM),
                fines: fines(200.0 * NM),
                coating: Some(Coating {
                    levelling_wavelength_m: 10.0 * UM,
                    order: 1.0,
                    roughness: GaussianRoughness {
                        sigma_m: 250.0 * NM,
                        correlation_m: 2.5 * UM,
                    },
                }),
            },
            PaperGrade::Coated => PaperModel {
                formation: formation(4.5 * UM, 0.75),
                fibres: fibres(0.4 * UM),
                fines: fines(200.0 * NM),
                coating: Some(Coating {
                    levelling_wavelength_m: 100.0 * UM,
                    order: 1.5,
                    roughness: GaussianRoughness {
                        sigma_m: 80.0 * NM,
                        correlation_m: 1.5 * UM,
                    },
                }),
            },
            PaperGrade::JetPlus => PaperModel {
                formation: formation(2.15 * UM, 0.75),
                fibres: fibres(0.2 * UM),
                fines: fines(200.0 * NM),
                coating: Some(Coating {
                    levelling_wavelength_m: 400.0 * UM,
                    order: 2.0,
                    roughness: GaussianRoughness {
                        sigma_m: 40.0 * NM,
                        correlation_m: 2.0 * UM,
                    },
                }),
            },
        }
    }
}

impl fmt::Display for PaperGrade {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A grade name that is none of "Q-", "Q+", "C", "JET-", "JET+".
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown paper grade {0:?} (expected Q-, Q+, C, JET- or JET+)")]
pub struct ParseGradeError(pub String);

impl FromStr for PaperGrade {
    type Err = ParseGradeError;

    /// Parses the paper's names, case-insensitively ("jet+", "Jet+"), and the spelled-out forms
    /// "qminus", "qplus", "coated", "jetminus", "jetplus".
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let key: String = text
            .chars()
            .filter(|c| !c.is_whitespace() && *c != '_')
            .collect::<String>()
            .to_ascii_uppercase();
        match key.as_str() {
            "Q-" | "QMINUS" => Ok(PaperGrade::QMinus),
            "Q+" | "QPLUS" => Ok(PaperGrade::QPlus),
            "C" | "COATED" => Ok(PaperGrade::Coated),
            "JET-" | "JETMINUS" => Ok(PaperGrade::JetMinus),
            "JET+" | "JETPLUS" => Ok(PaperGrade::JetPlus),
            _ => Err(ParseGradeError(text.to_string())),
        }
    }
}

/// Self-affine undulation with a roll-off (von Kármán PSD), used for the sheet formation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VonKarman {
    /// Standard deviation on an unbounded sheet, metres.
    pub sigma_m: f64,
    /// Correlation scale ξ, metres: the PSD is flat for wavelengths longer than `2π ξ`.
    pub correlation_m: f64,
    /// Hurst exponent of the power-law part, in (0, 1].
    pub hurst: f64,
}

impl VonKarman {
    /// The 2-D PSD at frequency `q` (cycles/m), m⁴; it integrates to `σ²` over the plane.
    pub fn psd(&self, q: f64) -> f64 {
        self.psd_of_squared(q * q)
    }

    /// The PSD at the frequency whose square is `q2` (no square root needed on a grid).
    fn psd_of_squared(&self, q2: f64) -> f64 {
        let a = std::f64::consts::TAU * self.correlation_m;
        let a2 = a * a;
        self.sigma_m * self.sigma_m * a2 * self.hurst / std::f64::consts::PI
            * (1.0 + a2 * q2).powf(-(1.0 + self.hurst))
    }

    fn validate(&self, name: &str) -> Result<(), SurfaceError> {
        let ok = self.sigma_m.is_finite()
            && self.sigma_m >= 0.0
            && self.correlation_m.is_finite()
            && self.correlation_m > 0.0
            && self.hurst.is_finite()
            && self.hurst > 0.0
            && self.hurst <= 1.0;
        ok.then_some(()).ok_or_else(|| {
            SurfaceError::InvalidParameter(format!("invalid {name} component: {self:?}"))
        })
    }
}

/// Gaussian-correlated roughness, ACF `σ² exp(-r²/L²)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GaussianRoughness {
    /// Standard deviation, metres.
    pub sigma_m: f64,
    /// 1/e correlation length L, metres.
    pub correlation_m: f64,
}

impl GaussianRoughness {
    /// The 2-D PSD at frequency `q` (cycles/m): `σ² π L² exp(-π² L² q²)`.
    pub fn psd(&self, q: f64) -> f64 {
        let l = self.correlation_m;
        self.sigma_m
            * self.sigma_m
            * std::f64::consts::PI
            * l
            * l
            * (-(std::f64::consts::PI * l * q).powi(2)).exp()
    }

    /// The PSD is separable on a grid, `psd(|(fx, fy)|) = peak * factor(fx) * factor(fy)`: this
    /// returns `peak = σ² π L²` and `factor(f) = exp(-π² L² f²)` for each frequency.
    fn separable(&self, frequencies: &[f64]) -> (f64, Vec<f64>) {
        let l = self.correlation_m;
        let factors = frequencies
            .iter()
            .map(|&f| (-(std::f64::consts::PI * l * f).powi(2)).exp())
            .collect();
        (
            self.sigma_m * self.sigma_m * std::f64::consts::PI * l * l,
            factors,
        )
    }

    fn validate(&self, name: &str) -> Result<(), SurfaceError> {
        let ok = self.sigma_m.is_finite()
            && self.sigma_m >= 0.0
            && self.correlation_m.is_finite()
            && self.correlation_m > 0.0;
        ok.then_some(()).ok_or_else(|| {
            SurfaceError::InvalidParameter(format!("invalid {name} component: {self:?}"))
        })
    }
}

/// A coating layer: levels the base sheet (low-pass) and adds its own pigment roughness.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Coating {
    /// Wavelength λc at which the base sheet's amplitude is transmitted by 1/√2, metres.
    pub levelling_wavelength_m: f64,
    /// Order n of the low-pass `T(q) = (1 + (q λc)^(2n))^(-1/2)`: amplitudes of shorter wavelengths
    /// fall as `(λ/λc)^n`.
    pub order: f64,
    /// The coating's own roughness.
    pub roughness: GaussianRoughness,
}

impl Coating {
    /// Amplitude transmitted from the base sheet at frequency `q` (cycles/m).
    pub fn transfer(&self, q: f64) -> f64 {
        self.transfer_of_squared(q * q)
    }

    /// The transfer at the frequency whose square is `q2`: `(1 + (q² λc²)^n)^(-1/2)`.
    fn transfer_of_squared(&self, q2: f64) -> f64 {
        let lc = self.levelling_wavelength_m;
        1.0 / (1.0 + (q2 * lc * lc).powf(self.order)).sqrt()
    }
}

/// The physical model of a paper surface (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperModel {
    pub formation: VonKarman,
    pub fibres: FibreNetwork,
    pub fines: GaussianRoughness,
    pub coating: Option<Coating>,
}

/// The generation grid is this many times the field in each direction.
const PADDING: usize = 2;

impl PaperModel {
    /// Checks every component.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        self.formation.validate("formation")?;
        self.fibres.validate()?;
        self.fines.validate("fines")?;
        if let Some(coating) = &self.coating {
            positive(
                "coating levelling wavelength",
                coating.levelling_wavelength_m,
            )?;
            positive("coating order", coating.order)?;
            coating.roughness.validate("coating roughness")?;
        }
        Ok(())
    }

    /// The model's isotropic 2-D PSD at frequency `q` (cycles/m), m⁴:
    /// `T(q)² [C_formation + C_fibres + C_fines] + C_coating` (T = 1 without coating).
    pub fn psd(&self, q: f64) -> f64 {
        let base = self.formation.psd(q) + self.fibres.psd(q) + self.fines.psd(q);
        match &self.coating {
            Some(coating) => base * coating.transfer(q).powi(2) + coating.roughness.psd(q),
            None => base,
        }
    }

    /// The Sq that [`PaperModel::generate`] is expected to give for an `nx x ny` map at `spacing_m`
    /// once levelled (mean plane removed): the root of the ensemble mean of Sq², i.e. the model PSD
    /// summed over the frequencies of the generation grid, each weighted by the fraction of its
    /// variance that survives the removal of the mean plane over the field. This is the model's own
    /// prediction of Fig. 2; single maps scatter around it.
    pub fn expected_sq(&self, nx: usize, ny: usize, spacing_m: f64) -> Result<f64, SurfaceError> {
        self.validate()?;
        check_grid(nx, ny, spacing_m, spacing_m)?;
        let gx = fft_friendly_size(PADDING * nx);
        let gy = fft_friendly_size(PADDING * ny);
        check_grid(gx, gy, spacing_m, spacing_m)?;
        let qx = frequencies(gx, spacing_m);
        let qy = frequencies(gy, spacing_m);
        let (sx, tx) = plane_projection(&qx, nx, spacing_m);
        let (sy, ty) = plane_projection(&qy, ny, spacing_m);
        let q_min = 1.0 / (gx.max(gy) as f64 * spacing_m);
        let q_max = std::f64::consts::SQRT_2 / (2.0 * spacing_m);
        let table = LogTable::new(|q| self.psd(q), q_min * 0.5, q_max * 1.01, 600);
        let cell = 1.0 / (gx as f64 * spacing_m) / (gy as f64 * spacing_m);
        let mut variance = 0.0;
        for (j, &fy) in qy.iter().enumerate() {
            for (i, &fx) in qx.iter().enumerate() {
                if i == 0 && j == 0 {
                    continue;
                }
                let retained = 1.0
                    - (sx[i] * sx[i] * sy[j] * sy[j]
                        + tx[i] * tx[i] * sy[j] * sy[j]
                        + sx[i] * sx[i] * ty[j] * ty[j]);
                variance += table.at((fx * fx + fy * fy).sqrt()) * cell * retained.max(0.0);
            }
        }
        Ok(variance.sqrt())
    }

    /// Generates an `nx x ny` map at spacing `spacing_m` (both directions): a field of
    /// `nx * spacing_m x ny * spacing_m` cut from the centre of a generation grid twice as large.
    /// Heights have zero mean (not levelled). Same `seed`, same map, bit for bit.
    pub fn generate(
        &self,
        nx: usize,
        ny: usize,
        spacing_m: f64,
        seed: u64,
    ) -> Result<HeightMap, SurfaceError> {
        self.validate()?;
        check_grid(nx, ny, spacing_m, spacing_m)?;
        let gx = fft_friendly_size(PADDING * nx);
        let gy = fft_friendly_size(PADDING * ny);
        let total = check_grid(gx, gy, spacing_m, spacing_m)?;
        let mut rng = Pcg64::seed_from_u64(seed);

        // Fibre network in physical coordinates, then to the frequency domain.
        let mut fibres = vec![0.0; total];
        self.fibres
            .render(&mut fibres, gx, gy, spacing_m, &mut rng)?;
        let mut spectrum: Vec<Complex<f64>> =
            fibres.iter().map(|&h| Complex::new(h, 0.0)).collect();
        drop(fibres);
        fft_2d(&mut spectrum, gx, gy, false);

        // Base sheet (fibres + formation + fines), levelled by the coating, plus the coating's roughness.
        let base_noise = noise_spectrum(gx, gy, &mut rng);
        let coating_noise = self.coating.map(|_| noise_spectrum(gx, gy, &mut rng));
        let qx = frequencies(gx, spacing_m);
        let qy = frequencies(gy, spacing_m);
        let cell = 1.0 / (gx as f64 * spacing_m) / (gy as f64 * spacing_m);
        let inverse_total = 1.0 / total as f64;
        let coating = self.coating;
        let formation = self.formation;
        // The Gaussian components are separable on the grid: one exp per row and column, not per point.
        let (fines_peak, fines_x) = self.fines.separable(&qx);
        let (_, fines_y) = self.fines.separable(&qy);
        let coating_factors = coating.map(|c| {
            let (peak, x) = c.roughness.separable(&qx);
            let (_, y) = c.roughness.separable(&qy);
            (peak, x, y)
        });
        spectrum
            .par_chunks_mut(gx)
            .zip(base_noise.par_chunks(gx))
            .enumerate()
            .for_each(|(j, (row, base_row))| {
                let fy = qy[j];
                let coating_row = coating_noise
                    .as_ref()
                    .map(|noise| &noise[j * gx..(j + 1) * gx]);
                for (i, value) in row.iter_mut().enumerate() {
                    let fx = qx[i];
                    let q2 = fx * fx + fy * fy;
                    let base_power =
                        formation.psd_of_squared(q2) + fines_peak * fines_x[i] * fines_y[j];
                    let base = *value * inverse_total + base_row[i] * (base_power * cell).sqrt();
                    *value = match (&coating, coating_row, &coating_factors) {
                        (Some(coating), Some(noise), Some((peak, cx, cy))) => {
                            base * coating.transfer_of_squared(q2)
                                + noise[i] * (peak * cx[i] * cy[j] * cell).sqrt()
                        }
                        _ => base,
                    };
                }
            });
        spectrum[0] = Complex::new(0.0, 0.0);
        fft_2d(&mut spectrum, gx, gy, true);

        // Keep the centre field.
        let (i0, j0) = ((gx - nx) / 2, (gy - ny) / 2);
        let mut heights = Vec::with_capacity(nx * ny);
        for j in j0..j0 + ny {
            heights.extend(spectrum[j * gx + i0..j * gx + i0 + nx].iter().map(|c| c.re));
        }
        let mean = heights.iter().sum::<f64>() / heights.len() as f64;
        heights.iter_mut().for_each(|h| *h -= mean);
        HeightMap::new(nx, ny, spacing_m, spacing_m, heights)
    }
}

/// For each frequency `q`, the projections of `exp(2πi q x)` over `n` points of spacing `d` centred
/// on 0 onto the normalised constant (`S`, the Dirichlet kernel) and onto the normalised `x` (`|T|`).
fn plane_projection(frequencies: &[f64], n: usize, d: f64) -> (Vec<f64>, Vec<f64>) {
    let centre = (n as f64 - 1.0) / 2.0;
    let positions: Vec<f64> = (0..n).map(|i| (i as f64 - centre) * d).collect();
    let rms = (positions.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt();
    let mut constant = Vec::with_capacity(frequencies.len());
    let mut linear = Vec::with_capacity(frequencies.len());
    for &q in frequencies {
        let omega = std::f64::consts::TAU * q;
        let (mut c, mut l) = (0.0, 0.0);
        for &x in &positions {
            let (sin, cos) = (omega * x).sin_cos();
            c += cos;
            l += x * sin;
        }
        constant.push(c / n as f64);
        linear.push(if rms > 0.0 { l / n as f64 / rms } else { 0.0 });
    }
    (constant, linear)
}

/// A function tabulated on a logarithmic grid, interpolated linearly in log-log (0 stays 0).
struct LogTable {
    log_q0: f64,
    step: f64,
    values: Vec<f64>,
}

impl LogTable {
    fn new(f: impl Fn(f64) -> f64, q0: f64, q1: f64, points: usize) -> Self {
        let log_q0 = q0.ln();
        let step = (q1.ln() - log_q0) / (points - 1) as f64;
        let values = (0..points)
            .map(|k| f((log_q0 + step * k as f64).exp()))
            .collect();
        Self {
            log_q0,
            step,
            values,
        }
    }

    fn at(&self, q: f64) -> f64 {
        let position = ((q.ln() - self.log_q0) / self.step).max(0.0);
        let k = (position.floor() as usize).min(self.values.len() - 2);
        let t = (position - k as f64).min(1.0);
        let (a, b) = (self.values[k], self.values[k + 1]);
        if a > 0.0 && b > 0.0 {
            (a.ln() * (1.0 - t) + b.ln() * t).exp()
        } else {
            a * (1.0 - t) + b * t
        }
    }
}

/// A synthetic map of paper grade `grade` as the objective `magnification` would see it: `nx x ny`
/// points at `magnification.spacing_m` (the paper's images are 1280 x 1024; smaller grids with a
/// proportionally larger spacing, [`Magnification::with_points_across`], cover the same field).
/// The title says "synthetic" and `metadata.magnification` is the objective's factor.
pub fn paper(
    grade: PaperGrade,
    magnification: &Magnification,
    nx: usize,
    ny: usize,
    seed: u64,
) -> Result<HeightMap, SurfaceError> {
    positive("magnification spacing", magnification.spacing_m)?;
    let map = grade
        .model()
        .generate(nx, ny, magnification.spacing_m, seed)?;
    let mut metadata = synthetic_metadata(format!(
        "synthetic paper {} (model) at {}, field {}, seed {seed}",
        grade.name(),
        magnification.label,
        format_length_pair(
            nx as f64 * magnification.spacing_m,
            ny as f64 * magnification.spacing_m
        )
    ));
    metadata.magnification = Some(f64::from(magnification.factor));
    Ok(map.with_metadata(metadata))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for grade in PaperGrade::ALL {
            assert_eq!(grade.name().parse::<PaperGrade>().unwrap(), grade);
            assert_eq!(grade.to_string(), grade.name());
            let json = serde_json::to_string(&grade).unwrap();
            assert_eq!(json, format!("\"{}\"", grade.name()));
            assert_eq!(serde_json::from_str::<PaperGrade>(&json).unwrap(), grade);
        }
        assert_eq!("jet+".parse::<PaperGrade>().unwrap(), PaperGrade::JetPlus);
        assert_eq!("coated".parse::<PaperGrade>().unwrap(), PaperGrade::Coated);
        assert!("Q".parse::<PaperGrade>().is_err());
    }

    #[test]
    fn component_psds_integrate_to_their_variance() {
        // ∫ C(q) 2π q dq = σ² (trapezoid on a log grid).
        let formation = VonKarman {
            sigma_m: 2e-6,
            correlation_m: 1e-3,
            hurst: 0.8,
        };
        let fines = GaussianRoughness {
            sigma_m: 3e-7,
            correlation_m: 3e-6,
        };
        for (psd, variance) in [
            (
                Box::new(move |q: f64| formation.psd(q)) as Box<dyn Fn(f64) -> f64>,
                4e-12,
            ),
            (Box::new(move |q: f64| fines.psd(q)), 9e-14),
        ] {
            let (mut integral, mut previous) = (0.0, None::<(f64, f64)>);
            for k in 0..=90_000 {
                let q = 1e-2 * 10f64.powf(k as f64 * 1e-4);
                let value = psd(q) * std::f64::consts::TAU * q;
                if let Some((q0, v0)) = previous {
                    integral += 0.5 * (value + v0) * (q - q0);
                }
                previous = Some((q, value));
            }
            assert!(
                (integral / variance - 1.0).abs() < 2e-3,
                "{integral:e} {variance:e}"
            );
        }
    }
}
