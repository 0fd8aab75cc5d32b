//! Masking measured on the map itself: the probability that a point of the surface is visible from a
//! direction. Smith's G1 (physics.md V4) predicts it for a Gaussian surface; this measures it by tracing
//! a ray from random surface points (uniform by microsurface area, facing the direction) towards it.

use super::heightfield::Heightfield;
use super::intersect::{FacetId, GridRay, Traversal};
use super::lamp::direction;
use glam::DVec3;
use rand::{Rng, SeedableRng};

/// Fraction of the microsurface facing direction (theta, phi) that sees it unobstructed, from
/// `samples` random surface points (seeded). The visibility rays use the field's own edge mode.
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
        // Uniform in the plane gives points weighted by projected area: 1 / cos(normal) restores
        // uniform microsurface area.
        let weight = 1.0 / normal.z;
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
