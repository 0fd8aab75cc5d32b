//! Masking measured on the map itself: the fraction of the microsurface, weighted by its area projected
//! onto a direction, that is visible from that direction. This is the quantity Smith's G1 (docs/physics.md V4)
//! predicts and the one light transport needs (a facet intercepts light in proportion to its projected
//! area). It is measured by tracing a ray from random surface points facing the direction towards it.
//!
//! Weighting matters on real maps: facets turned away from the direction are masked more often than
//! facets turned towards it, so an unweighted (microsurface-area) average comes out a few per cent below
//! Smith at grazing angles, while the projected-area average obeys the exact balance
//! `G1 * mean(<omega . m> / m_z) = cos(theta)` (every line from the direction meets the surface once).

use super::heightfield::Heightfield;
use super::intersect::{FacetId, GridRay, Traversal};
use super::lamp::direction;
use glam::DVec3;
use rand::{Rng, SeedableRng};

/// Fraction of the microsurface facing direction (theta, phi) that sees it unobstructed, weighted by
/// projected area onto that direction, from `samples` random surface points (seeded). The visibility
/// rays use the field's own edge mode (use periodic edges: with clip edges rays leaving through the
/// side count as visible).
pub fn measure_masking(
    field: &Heightfield,
    theta: f64,
    phi: f64,
    samples: usize,
    seed: u64,
) -> f64 {
    let omega = direction(theta, phi);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let (mut visible, mut total) = (0.0f64, 0.0f64);
    let mut attempts = 0usize;
    let mut taken = 0usize;
    while taken < samples && attempts < samples.saturating_mul(20) {
        attempts += 1;
        let x = rng.random::<f64>() * field.cells_x as f64;
        let y = rng.random::<f64>() * field.cells_y as f64;
        let (ci, cj) = (
            (x as usize).min(field.cells_x - 1),
            (y as usize).min(field.cells_y - 1),
        );
        let corners = field.cell_corners(ci, cj);
        if corners.iter().any(|c| !c.is_finite()) {
            continue;
        }
        let (u, v) = (x - ci as f64, y - cj as f64);
        let upper = u < v;
        let (sx, sy) = field.facet_slopes(&corners, upper);
        let normal = DVec3::new(-sx, -sy, 1.0).normalize();
        if normal.dot(omega) <= 0.0 {
            continue;
        }
        taken += 1;
        let [z00, ..] = corners;
        let z = z00 + sx * field.dx * u + sy * field.dy * v;
        // Uniform in the plane gives points weighted by their area projected on the plane (m_z);
        // <omega . m> / m_z turns that into the area projected onto omega.
        let weight = normal.dot(omega) / normal.z;
        let ray = GridRay {
            origin: DVec3::new(x, y, z),
            direction: omega,
        };
        let facet = FacetId {
            cell_x: ci as u32,
            cell_y: cj as u32,
            upper,
        };
        total += weight;
        if !matches!(field.intersect(&ray, Some(facet)), Traversal::Hit(_)) {
            visible += weight;
        }
    }
    if total > 0.0 {
        visible / total
    } else {
        0.0
    }
}
