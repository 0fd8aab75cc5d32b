//! Synthetic surfaces: closed-form references (flat, plane, sine), seeded Gaussian random fields
//! (Gaussian and exponential ACF, self-affine) and a physical multiscale model of the paper's five
//! grades, sampled as each objective would see it (Section 4A, Fig. 2).
//!
//! Every generator is deterministic: random ones take a `u64` seed for a PCG-64 generator
//! (`rand_pcg::Pcg64`), and the same seed gives a bit-identical map (on one platform: the maps go
//! through `f64` transcendental functions and rustfft, whose last bits may differ between CPUs and
//! libm implementations; parallel loops never change the result). Every map is marked
//! `metadata.synthetic = true` and its title contains the word "synthetic".
//!
//! The random generators ([`gaussian()`], [`exponential()`], [`fractal()`]) produce periodic maps on
//! their own grid, so their spectra and autocorrelations are exact; the paper model ([`paper()`]) is
//! cut from a larger grid, so it is not periodic and holds partial long wavelengths like a real
//! measurement.

mod exponential;
mod fibres;
mod fractal;
mod gaussian;
mod metadata;
mod paper;
mod simple;
mod spectral;

pub use crate::study::{Magnification, MAGNIFICATIONS};
pub use exponential::exponential;
pub use fibres::FibreNetwork;
pub use fractal::{fractal, fractal_psd_shape, FractalSpec};
pub use gaussian::{gaussian, GaussianSpec};
pub use paper::{
    paper, Coating, GaussianRoughness, PaperGrade, PaperModel, ParseGradeError, VonKarman,
};
pub use simple::{flat, plane, sine};
