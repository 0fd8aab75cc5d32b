//! Gloss units (GU): the signal relative to a smooth black-glass standard measured in the same geometry
//! (conventions.md): GU = 100 x signal / R_Fresnel(theta, n_std), with R from Eq. (1).
//!
//! TAPPI T480 / ISO 8254-1 (75 deg): n_std = 1.540. ISO 2813 / ASTM D523 (20, 60, 85 deg): n_std = 1.567
//! (at 587.6 nm). A perfect mirror therefore reads 384.4 GU at TAPPI 75 deg and 2037.6 / 999.4 / 161.5 GU at
//! ISO 20 / 60 / 85 deg.

use super::fresnel::fresnel_unpolarised;
use serde::Serialize;

/// A specular-gloss standard: the black-glass reference index and the angles it defines.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GlossStandard {
    /// Human-readable name.
    pub name: &'static str,
    /// Refractive index of the polished black-glass standard that defines 100 GU.
    pub reference_index: f64,
    /// Incidence angles of the standard, degrees.
    pub angles_deg: &'static [f64],
}

impl GlossStandard {
    /// TAPPI T480 / ISO 8254-1, paper gloss at 75 deg; 100 GU = black glass of n = 1.540.
    pub const TAPPI_T480: GlossStandard = GlossStandard {
        name: "TAPPI T480 / ISO 8254-1",
        reference_index: 1.540,
        angles_deg: &[75.0],
    };
    /// ISO 2813 / ASTM D523 at 20, 60 and 85 deg; 100 GU = black glass of n = 1.567.
    pub const ISO_2813: GlossStandard = GlossStandard {
        name: "ISO 2813 / ASTM D523",
        reference_index: 1.567,
        angles_deg: &[20.0, 60.0, 85.0],
    };

    /// The standard that defines `angle_deg` (75 -> TAPPI T480; 20, 60, 85 -> ISO 2813), if any.
    pub fn for_angle_deg(angle_deg: f64) -> Option<GlossStandard> {
        [Self::TAPPI_T480, Self::ISO_2813]
            .into_iter()
            .find(|standard| {
                standard
                    .angles_deg
                    .iter()
                    .any(|&angle| (angle - angle_deg).abs() < 1e-9)
            })
    }

    /// Fresnel reflectance (Eq. 1) of the reference glass at incidence `theta` (radians).
    pub fn reference_reflectance(&self, theta: f64) -> f64 {
        fresnel_unpolarised(theta.cos(), self.reference_index)
    }

    /// Gloss units of `signal` (a fraction of the incident energy in the receptor) measured at incidence
    /// `theta` (radians): 100 x signal / R_Fresnel(theta, n_std).
    pub fn gloss_units(&self, signal: f64, theta: f64) -> f64 {
        100.0 * signal / self.reference_reflectance(theta)
    }
}
