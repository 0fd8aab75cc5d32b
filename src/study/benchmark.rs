//! The reference workload of the speed targets: a map of the paper's size (1280 x 1024 points).

use super::magnification::{PAPER_NX, PAPER_NY};
use crate::surface::synthesis::{gaussian, GaussianSpec};
use crate::surface::{HeightMap, SurfaceError};

/// A synthetic Gaussian map of the paper's size at the x50 spacing (160 nm): Sq 50 nm, Lc 1 µm, so the
/// total rms slope is about 0.1, a coated-paper-like surface. Used by `gonio bench` and `cargo bench`.
pub fn paper_sized_gaussian() -> Result<HeightMap, SurfaceError> {
    gaussian(&GaussianSpec {
        nx: PAPER_NX,
        ny: PAPER_NY,
        dx: 0.16e-6,
        sq_m: 0.05e-6,
        lc_x_m: 1.0e-6,
        lc_y_m: 1.0e-6,
        seed: 1,
    })
}

/// The paper's trace (Section 4C): TAPPI 75 deg, the x50 lamp radius (25 µm at 1000 µm), 50 000 rays,
/// n = 1.5, multiple bounces, all receptors' histograms.
pub fn paper_trace_config() -> crate::trace::TraceConfig {
    crate::trace::TraceConfig {
        lamp: crate::trace::Lamp {
            radius: 25e-6,
            ..crate::trace::Lamp::default()
        },
        rays: 50_000,
        ..crate::trace::TraceConfig::default()
    }
}
