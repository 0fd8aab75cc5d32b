//! Mirror reflection at a facet (Snell's first law) weighted by Fresnel's equations (paper Eq. 1),
//! with the complex index n + ik and polarisation tracked through the bounces.
//!
//! Unpolarised light follows the paper and docs/conventions.md: each reflection multiplies the weight by the
//! unpolarised reflectance (|r_s|^2 + |r_p|^2) / 2 at the local angle. For s or p light, the complex
//! electric field vector is carried along the ray and projected on each bounce's own s and p axes, so
//! polarisation mixing between bounces (when successive planes of incidence differ) is exact.

use crate::optics::Material;
pub use crate::optics::Polarisation;
use glam::DVec3;
use rustfft::num_complex::Complex64;

/// Complex Fresnel amplitude coefficients (r_s, r_p) at incidence cosine `cos_i` from air onto
/// index `n + ik`: r_s = (cos i - N cos t) / (cos i + N cos t), r_p = (N cos i - cos t) / (N cos i + cos t),
/// with N cos t = sqrt(N^2 - sin^2 i). Reflectances are |r|^2; their mean is Eq. (1).
pub fn fresnel_amplitudes(cos_i: f64, n: f64, k: f64) -> (Complex64, Complex64) {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2 = 1.0 - cos_i * cos_i;
    let index = Complex64::new(n, k);
    let index2 = index * index;
    let n_cos_t = (index2 - sin2).sqrt();
    let ci = Complex64::new(cos_i, 0.0);
    let r_s = (ci - n_cos_t) / (ci + n_cos_t);
    let r_p = (index2 * ci - n_cos_t) / (index2 * ci + n_cos_t);
    (r_s, r_p)
}

/// Amplitude coefficients (r_s, r_p) of a material (1, 1 for the perfect mirror).
#[inline]
pub fn material_amplitudes(material: &Material, cos_i: f64) -> (Complex64, Complex64) {
    match material.index() {
        None => (Complex64::new(1.0, 0.0), Complex64::new(1.0, 0.0)),
        Some(index) => fresnel_amplitudes(cos_i, index.n, index.k),
    }
}

/// Mirror reflection of `direction` about unit `normal` (Snell's first law).
#[inline]
pub fn reflect(direction: DVec3, normal: DVec3) -> DVec3 {
    direction - normal * (2.0 * direction.dot(normal))
}

/// Mirror reflection of `direction` about a normal of any length, `d - 2 (d . n) / (n . n) n`. The
/// tracer reflects about the facet's normal before normalisation: the next segment then waits for
/// one division instead of a square root and a division.
#[inline]
pub(crate) fn reflect_about(direction: DVec3, normal: DVec3) -> DVec3 {
    direction - normal * (2.0 * direction.dot(normal) / normal.length_squared())
}

/// The complex electric field carried by a polarised ray (perpendicular to its direction); its squared
/// norm is the ray's weight.
#[derive(Debug, Clone, Copy)]
pub struct Field {
    pub x: Complex64,
    pub y: Complex64,
    pub z: Complex64,
}

impl Field {
    /// A real field vector.
    pub fn real(v: DVec3) -> Self {
        Field {
            x: Complex64::new(v.x, 0.0),
            y: Complex64::new(v.y, 0.0),
            z: Complex64::new(v.z, 0.0),
        }
    }
    /// Squared norm (intensity).
    pub fn intensity(&self) -> f64 {
        self.x.norm_sqr() + self.y.norm_sqr() + self.z.norm_sqr()
    }
    fn dot_real(&self, v: DVec3) -> Complex64 {
        self.x * v.x + self.y * v.y + self.z * v.z
    }
    fn scaled_sum(a: Complex64, u: DVec3, b: Complex64, w: DVec3) -> Field {
        Field {
            x: a * u.x + b * w.x,
            y: a * u.y + b * w.y,
            z: a * u.z + b * w.z,
        }
    }
    /// Scales by a real factor (Russian roulette).
    pub fn scale(&mut self, factor: f64) {
        self.x *= factor;
        self.y *= factor;
        self.z *= factor;
    }

    /// Initial field of a ray travelling along `direction` from a lamp whose plane of incidence
    /// (the vertical plane at the lamp's azimuth phi) has the horizontal normal `across` =
    /// (-sin phi, cos phi, 0): s light is polarised across that plane, p light in it. The s axis
    /// is `across` made perpendicular to the ray: for a collimated lamp at theta > 0 that is the
    /// normal of the plane of the ray and +z, and at normal incidence, where that plane is not
    /// defined, it is still the lamp's (the limit of oblique incidence), as it is for rays the
    /// lamp's spread turns.
    pub fn incident(direction: DVec3, polarisation: Polarisation, across: DVec3) -> Option<Self> {
        if polarisation == Polarisation::Unpolarised {
            return None;
        }
        let s = (across - direction * across.dot(direction)).normalize_or(s_axis(
            direction,
            DVec3::Z,
            DVec3::X,
        ));
        Some(Field::real(if polarisation == Polarisation::S {
            s
        } else {
            s.cross(direction)
        }))
    }

    /// The field after reflection of a ray `incoming -> outgoing` at unit `normal`.
    pub fn reflected(
        &self,
        incoming: DVec3,
        outgoing: DVec3,
        normal: DVec3,
        amplitudes: (Complex64, Complex64),
    ) -> Field {
        let s = s_axis(incoming, normal, normal.any_orthonormal_vector());
        let p_in = s.cross(incoming);
        let p_out = s.cross(outgoing);
        let e_s = self.dot_real(s);
        let e_p = self.dot_real(p_in);
        Field::scaled_sum(amplitudes.0 * e_s, s, amplitudes.1 * e_p, p_out)
    }
}

/// Unit vector perpendicular to the plane of `direction` and `normal`. At normal incidence, where
/// every axis across the ray is an s axis (and r_p = -r_s, so the choice changes nothing), it is
/// `fallback`: a unit vector perpendicular to `normal`, and so to the ray within 1e-12.
fn s_axis(direction: DVec3, normal: DVec3, fallback: DVec3) -> DVec3 {
    let c = direction.cross(normal);
    let len = c.length();
    if len > 1e-12 {
        c / len
    } else {
        fallback
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn amplitudes_agree_with_the_closed_form_reflectances() {
        for (n, k) in [(1.5, 0.0), (1.2, 7.0), (0.2, 3.4), (2.0, 0.5)] {
            let material = Material::from_index(crate::optics::ComplexIndex::new(n, k)).unwrap();
            for deg in [0.0f64, 10.0, 45.0, 75.0, 89.0] {
                let c = deg.to_radians().cos();
                let (rs, rp) = fresnel_amplitudes(c, n, k);
                let (s, p) = material.reflectances_sp(c);
                assert!((rs.norm_sqr() - s).abs() < 1e-12, "s n={n} k={k} {deg} deg");
                assert!((rp.norm_sqr() - p).abs() < 1e-12, "p n={n} k={k} {deg} deg");
            }
        }
    }

    #[test]
    fn normal_incidence_absorbing_medium() {
        let (rs, rp) = fresnel_amplitudes(1.0, 1.2, 7.0);
        let expected = ((1.2f64 - 1.0).powi(2) + 49.0) / ((1.2f64 + 1.0).powi(2) + 49.0);
        assert!((rs.norm_sqr() - expected).abs() < 1e-14);
        assert!((rp.norm_sqr() - expected).abs() < 1e-14);
    }

    #[test]
    fn brewster_angle_kills_p() {
        let brewster = 1.5f64.atan();
        let (_, rp) = fresnel_amplitudes(brewster.cos(), 1.5, 0.0);
        assert!(rp.norm_sqr() < 1e-20);
    }

    /// At normal incidence s light is polarised across the lamp's plane of incidence (its azimuth
    /// phi), the limit of oblique incidence, not along a fixed axis.
    #[test]
    fn at_normal_incidence_s_follows_the_lamps_azimuth() {
        for phi in [0.0f64, 0.7, std::f64::consts::FRAC_PI_2, 3.0] {
            let across = DVec3::new(-phi.sin(), phi.cos(), 0.0);
            for theta in [0.0f64, 1e-3] {
                let d = -DVec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                let s = Field::incident(d, Polarisation::S, across).unwrap();
                let real = DVec3::new(s.x.re, s.y.re, s.z.re);
                assert!((real - across).length() < 1e-15, "phi {phi} theta {theta}");
                let p = Field::incident(d, Polarisation::P, across).unwrap();
                let real = DVec3::new(p.x.re, p.y.re, p.z.re);
                assert!(
                    (real - across.cross(d)).length() < 1e-15,
                    "phi {phi} theta {theta}"
                );
            }
        }
    }

    /// A ray the lamp's spread turns out of the plane of incidence still carries its field across
    /// itself: s is `across` with its part along the ray removed, p is s x d, both unit.
    #[test]
    fn a_turned_ray_keeps_s_across_itself() {
        let across = DVec3::new(-0.6f64.sin(), 0.6f64.cos(), 0.0);
        for d in [
            DVec3::new(0.3, 0.4, -0.8),
            DVec3::new(-0.5, 0.1, -0.2),
            DVec3::new(0.05, -0.02, -1.0),
        ] {
            let d = d.normalize();
            assert!(
                across.dot(d).abs() > 1e-3,
                "the ray has a part along across"
            );
            let expected = (across - d * across.dot(d)).normalize();
            let real = |f: Field| DVec3::new(f.x.re, f.y.re, f.z.re);
            let s = real(Field::incident(d, Polarisation::S, across).unwrap());
            let p = real(Field::incident(d, Polarisation::P, across).unwrap());
            assert!((s - expected).length() < 1e-15, "{d}: s {s} vs {expected}");
            assert!((p - expected.cross(d)).length() < 1e-15, "{d}: p {p}");
            assert!(s.dot(d).abs() < 1e-15 && p.dot(d).abs() < 1e-15);
        }
    }

    /// At normal incidence r_p = -r_s and p turns with the ray, so every field comes back as r_s
    /// times itself, whichever axis is taken for s; just off the normal the same, to 1e-12.
    #[test]
    fn at_normal_incidence_every_field_returns_scaled_by_r_s() {
        let amplitudes = fresnel_amplitudes(1.0, 1.5, 0.3);
        assert!((amplitudes.0 + amplitudes.1).norm() < 1e-15);
        for normal in [DVec3::Z, DVec3::new(0.3, -0.2, 1.0).normalize()] {
            for tilt in [0.0, 1e-13] {
                let off = normal.any_orthonormal_vector() * tilt;
                let incoming = -(normal + off).normalize();
                let outgoing = reflect(incoming, normal);
                let (u, w) = incoming.any_orthonormal_pair();
                for e in [u, w, (u + 2.0 * w).normalize()] {
                    let field = Field::real(e).reflected(incoming, outgoing, normal, amplitudes);
                    let expected = [e.x, e.y, e.z].map(|c| amplitudes.0 * c);
                    for (got, want) in [field.x, field.y, field.z].into_iter().zip(expected) {
                        assert!((got - want).norm() < 1e-12, "normal {normal}, tilt {tilt}");
                    }
                }
            }
        }
    }

    #[test]
    fn field_reflection_on_a_flat_surface_keeps_s_and_p() {
        let theta = 60f64.to_radians();
        let d = -DVec3::new(theta.sin(), 0.0, theta.cos());
        let out = reflect(d, DVec3::Z);
        let amp = fresnel_amplitudes(theta.cos(), 1.5, 0.0);
        for (pol, r) in [(Polarisation::S, amp.0), (Polarisation::P, amp.1)] {
            let f = Field::incident(d, pol, DVec3::Y).unwrap();
            let g = f.reflected(d, out, DVec3::Z, amp);
            assert!((g.intensity() - r.norm_sqr()).abs() < 1e-14);
        }
    }
}
