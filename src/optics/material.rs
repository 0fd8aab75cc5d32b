//! The reflecting material the tracer and the facet model use: a dielectric, an absorbing medium
//! (complex index) or an ideal mirror (R = 1, used to test energy conservation).
//!
//! The struct is enum-free and `Copy`: evaluating it in the hot loop is one branch and the Eq. (1)
//! (or Born & Wolf) closed form.

use super::error::OpticsError;
use super::fresnel::{complex_sp, real_sp, ComplexIndex};
use serde::{Deserialize, Serialize};

/// Largest refractive index n and extinction coefficient k a material may have. Real media stay far
/// below it (metals in the infrared reach k of a few hundred); beyond about 1e154 the squared index
/// overflows and the Fresnel formulas give NaN. An ideal reflector is [`Material::perfect_mirror`].
pub const MAX_INDEX: f64 = 1e6;

/// Polarisation state of the incident light.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Polarisation {
    /// Natural light: the mean of the s and p reflectances.
    #[default]
    Unpolarised,
    /// Electric field perpendicular to the plane of incidence (TE).
    S,
    /// Electric field in the plane of incidence (TM).
    P,
}

/// A reflecting medium. Build it with [`Material::dielectric`], [`Material::from_index`] or
/// [`Material::perfect_mirror`]. Serialised as `{"n": 1.5, "k": 0.0}` or `{"perfect_mirror": true}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "MaterialSpec", into = "MaterialSpec")]
pub struct Material {
    n: f64,
    k: f64,
    /// Real part of the permittivity (n^2 - k^2).
    eps_re: f64,
    /// Imaginary part of the permittivity (2 n k); zero selects the real-index fast path.
    eps_im: f64,
    perfect_mirror: bool,
}

impl Material {
    /// An ideal mirror: R = 1 at every angle and polarisation.
    pub const fn perfect_mirror() -> Self {
        Self {
            n: f64::INFINITY,
            k: 0.0,
            eps_re: f64::INFINITY,
            eps_im: 0.0,
            perfect_mirror: true,
        }
    }

    /// A non-absorbing dielectric of real index `n` (paper coatings ~1.5 to 1.6). Errors unless
    /// 0 < n <= [`MAX_INDEX`].
    pub fn dielectric(n: f64) -> Result<Self, OpticsError> {
        Self::from_index(ComplexIndex::real(n))
    }

    /// A medium of complex index n + i k (k >= 0). Errors unless 0 < n <= [`MAX_INDEX`] and
    /// 0 <= k <= [`MAX_INDEX`].
    pub fn from_index(index: ComplexIndex) -> Result<Self, OpticsError> {
        if !(index.n > 0.0 && index.n <= MAX_INDEX) {
            return Err(OpticsError::InvalidRefractiveIndex { n: index.n });
        }
        if !(index.k >= 0.0 && index.k <= MAX_INDEX) {
            return Err(OpticsError::InvalidExtinction { k: index.k });
        }
        Ok(Self {
            n: index.n,
            k: index.k,
            eps_re: index.n * index.n - index.k * index.k,
            eps_im: 2.0 * index.n * index.k,
            perfect_mirror: false,
        })
    }

    /// Whether this is the ideal mirror.
    pub fn is_perfect_mirror(&self) -> bool {
        self.perfect_mirror
    }

    /// The complex index, or `None` for the ideal mirror.
    pub fn index(&self) -> Option<ComplexIndex> {
        if self.perfect_mirror {
            None
        } else {
            Some(ComplexIndex::new(self.n, self.k))
        }
    }

    /// (R_s, R_p) at the local incidence whose cosine is `cos_incidence` (clamped to [0, 1]).
    #[inline]
    pub fn reflectances_sp(&self, cos_incidence: f64) -> (f64, f64) {
        if self.perfect_mirror {
            (1.0, 1.0)
        } else if self.eps_im == 0.0 {
            real_sp(cos_incidence, self.n)
        } else {
            complex_sp(cos_incidence, self.eps_re, self.eps_im)
        }
    }

    /// Reflectance for the given polarisation (Eq. (1) when unpolarised and k = 0).
    #[inline]
    pub fn reflectance(&self, cos_incidence: f64, polarisation: Polarisation) -> f64 {
        let (s, p) = self.reflectances_sp(cos_incidence);
        match polarisation {
            Polarisation::Unpolarised => 0.5 * (s + p),
            Polarisation::S => s,
            Polarisation::P => p,
        }
    }
}

/// Serialised form of [`Material`].
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct MaterialSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    n: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    k: Option<f64>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    perfect_mirror: bool,
}

impl TryFrom<MaterialSpec> for Material {
    type Error = OpticsError;

    fn try_from(spec: MaterialSpec) -> Result<Self, Self::Error> {
        if spec.perfect_mirror {
            return Ok(Material::perfect_mirror());
        }
        Material::from_index(ComplexIndex::new(
            spec.n.unwrap_or(f64::NAN),
            spec.k.unwrap_or(0.0),
        ))
    }
}

impl From<Material> for MaterialSpec {
    fn from(material: Material) -> Self {
        if material.perfect_mirror {
            MaterialSpec {
                n: None,
                k: None,
                perfect_mirror: true,
            }
        } else {
            MaterialSpec {
                n: Some(material.n),
                k: Some(material.k),
                perfect_mirror: false,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::fresnel::{fresnel_complex, fresnel_unpolarised};

    #[test]
    fn constructors_reject_unphysical_indices() {
        assert!(Material::dielectric(0.0).is_err());
        assert!(Material::dielectric(f64::NAN).is_err());
        assert!(Material::from_index(ComplexIndex::new(1.5, -0.1)).is_err());
        assert!(Material::from_index(ComplexIndex::new(1.5, f64::INFINITY)).is_err());
        // Absurdly large indices (their squares overflow) are refused with a clear error.
        for (n, k) in [
            (1e300, 0.0),
            (1.5, 1e300),
            (2.0 * MAX_INDEX, 0.0),
            (1.5, 2.0 * MAX_INDEX),
        ] {
            let error = Material::from_index(ComplexIndex::new(n, k)).unwrap_err();
            assert!(error.to_string().contains("perfect mirror"), "{error}");
        }
    }

    /// At the largest index allowed the reflectance is still the closed form, close to 1.
    #[test]
    fn the_largest_indices_reflect_almost_everything() -> Result<(), OpticsError> {
        for (n, k) in [(MAX_INDEX, 0.0), (1.5, MAX_INDEX), (MAX_INDEX, MAX_INDEX)] {
            let material = Material::from_index(ComplexIndex::new(n, k))?;
            let normal = ((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k);
            let r = material.reflectance(1.0, Polarisation::Unpolarised);
            assert!((r - normal).abs() < 1e-12, "n {n} k {k}: {r} vs {normal}");
            for cos in [0.9, 0.5, 0.1, 1e-3] {
                for polarisation in [Polarisation::S, Polarisation::P, Polarisation::Unpolarised] {
                    let r = material.reflectance(cos, polarisation);
                    assert!(
                        r.is_finite() && r > 0.99 && r <= 1.0,
                        "n {n} k {k} cos {cos}: {r}"
                    );
                }
            }
        }
        Ok(())
    }

    #[test]
    fn material_agrees_with_the_free_functions() -> Result<(), OpticsError> {
        let glass = Material::dielectric(1.5)?;
        let ink = Material::from_index(ComplexIndex::new(1.5, 0.2))?;
        for degrees in [0.0f64, 30.0, 60.0, 75.0, 89.0] {
            let c = degrees.to_radians().cos();
            assert_eq!(
                glass.reflectance(c, Polarisation::Unpolarised),
                fresnel_unpolarised(c, 1.5)
            );
            let expected = fresnel_complex(c, ComplexIndex::new(1.5, 0.2));
            let (s, p) = ink.reflectances_sp(c);
            assert_eq!((s, p), (expected.s, expected.p));
            assert_eq!(ink.reflectance(c, Polarisation::P), expected.p);
            assert_eq!(
                Material::perfect_mirror().reflectance(c, Polarisation::S),
                1.0
            );
        }
        Ok(())
    }

    #[test]
    fn serde_round_trip_and_validation() -> Result<(), serde_json::Error> {
        let metal =
            Material::from_index(ComplexIndex::new(1.2, 7.0)).map_err(serde::de::Error::custom)?;
        let text = serde_json::to_string(&metal)?;
        assert_eq!(serde_json::from_str::<Material>(&text)?, metal);
        let mirror: Material = serde_json::from_str(r#"{"perfect_mirror": true}"#)?;
        assert!(mirror.is_perfect_mirror());
        let glass: Material = serde_json::from_str(r#"{"n": 1.5}"#)?;
        assert_eq!(glass.index(), Some(ComplexIndex::real(1.5)));
        assert!(serde_json::from_str::<Material>(r#"{"n": -1.0}"#).is_err());
        assert!(serde_json::from_str::<Material>("{}").is_err());
        assert_eq!(
            serde_json::to_string(&Polarisation::Unpolarised)?,
            "\"unpolarised\""
        );
        assert_eq!(
            serde_json::from_str::<Polarisation>("\"p\"")?,
            Polarisation::P
        );
        Ok(())
    }
}
