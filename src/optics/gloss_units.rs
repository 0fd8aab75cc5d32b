//! Gloss units (GU): the signal relative to a smooth black-glass standard measured in the same geometry
//! (docs/conventions.md): GU = 100 x signal / R_Fresnel(theta, n_std), with R from Eq. (1).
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

/// Gloss units of `signal` measured at incidence `theta_deg` (degrees), with the name of the standard
/// used: the standard that defines that angle (TAPPI T480 at 75 deg, ISO 2813 at 20/60/85 deg), and
/// otherwise the TAPPI reference glass (n = 1.540), named with the angle.
pub fn gloss_units_at(signal: f64, theta_deg: f64) -> (f64, String) {
    let (standard, name) = match GlossStandard::for_angle_deg(theta_deg) {
        Some(standard) => (standard, standard.name.to_string()),
        None => {
            let standard = GlossStandard::TAPPI_T480;
            let name = format!(
                "{} reference glass (n = {}) at {theta_deg} deg",
                standard.name, standard.reference_index
            );
            (standard, name)
        }
    };
    (standard.gloss_units(signal, theta_deg.to_radians()), name)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition of the unit, kept as a guard against a refactor: the standard's own
    /// reflectance reads 100 GU. The physical check is beside it
    /// (`the_standards_are_black_glass_of_their_index`) and in the engine's tests, which trace a
    /// perfect mirror and a smooth n = 1.5 surface against docs/physics.md V1 (384.4 and 97.3 GU
    /// at 75 deg, 2037.6 / 999.4 / 161.5 GU at 20 / 60 / 85 deg).
    #[test]
    fn black_glass_reads_100_gu_at_every_standard_angle() {
        for theta in [20.0, 60.0, 75.0, 85.0] {
            let standard = GlossStandard::for_angle_deg(theta).unwrap();
            let r = standard.reference_reflectance(f64::to_radians(theta));
            let (gu, name) = gloss_units_at(r, theta);
            assert!((gu - 100.0).abs() < 1e-9);
            assert_eq!(name, standard.name);
        }
        // An angle no standard defines uses the TAPPI glass and says so.
        let (gu, name) = gloss_units_at(0.1, 45.0);
        let tappi = GlossStandard::TAPPI_T480;
        assert!(
            (gu - 100.0 * 0.1 / tappi.reference_reflectance(f64::to_radians(45.0))).abs() < 1e-9
        );
        assert!(name.contains("45"), "{name}");
    }

    /// The standards' reflectances are Eq. 1 for polished glass of their documented index (TAPPI
    /// T480: n = 1.540; ISO 2813: n = 1.567), written out here: R = (rs^2 + rp^2) / 2 with
    /// rs = (c - w) / (c + w), rp = (n^2 c - w) / (n^2 c + w), w = sqrt(n^2 - sin^2).
    #[test]
    fn the_standards_are_black_glass_of_their_index() {
        let eq1 = |theta_deg: f64, n: f64| {
            let c = theta_deg.to_radians().cos();
            let w = (n * n - (1.0 - c * c)).sqrt();
            let rs = (c - w) / (c + w);
            let rp = (n * n * c - w) / (n * n * c + w);
            (rs * rs + rp * rp) / 2.0
        };
        for (theta, n) in [(75.0, 1.540), (20.0, 1.567), (60.0, 1.567), (85.0, 1.567)] {
            let standard = GlossStandard::for_angle_deg(theta).unwrap();
            let r = standard.reference_reflectance(f64::to_radians(theta));
            assert!((r - eq1(theta, n)).abs() < 1e-12, "{theta} deg: {r}");
        }
    }
}
