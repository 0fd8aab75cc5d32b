//! Per-chunk accumulators. Chunks are summed in chunk order, so a result does not depend on how many
//! threads traced it.

use super::fast_math::fast_floor;
use super::receptor::{HemisphereMap, ReceptorGeometry};
use glam::DVec3;

/// Energies and counts gathered over a set of rays (weights; divide by `rays` for fractions).
#[derive(Debug, Clone, Default)]
pub(crate) struct Tally {
    pub rays: u64,
    pub escaped: f64,
    pub lost_side: f64,
    pub trapped: f64,
    pub through_holes: f64,
    pub absorbed: f64,
    pub diffuse: f64,
    pub missed: u64,
    /// Of `missed`, the lamp rays that started below the mean plane.
    pub below_plane: u64,
    pub roulette_killed: u64,
    /// Escaped energy by bounce count (index = bounces - 1).
    pub escaped_by_bounces: Vec<f64>,
    /// Number of rays by bounce count when they ended (index = bounces).
    pub bounce_histogram: Vec<u64>,
    /// Sum over escaped energy of bounce count (for the energy-weighted mean).
    pub bounce_weighted: f64,
    /// Per viewing angle, the energy in its cone: [all rays, single-scattered rays only], followed
    /// by [`ReceptorGeometry::cone_slots`] slots that only ever get +0 (see
    /// [`ReceptorGeometry::cone_start`]). The pair is read and written as one.
    pub cones: Vec<[f64; 2]>,
    pub disk_indicatrix: Vec<f64>,
    pub gloss: f64,
    /// Sum of the squared weights of the rays in the gloss cone (for the gloss's standard error).
    pub gloss_squares: f64,
    pub disk_signal: f64,
    pub hemisphere: Vec<f64>,
    /// Weighted moments of the exit lobe: sum w, sum w dt, sum w dt^2, sum w psi, sum w psi^2.
    pub lobe: [f64; 5],
}

impl Tally {
    pub fn new(geometry: &ReceptorGeometry, max_bounces: u32) -> Self {
        let n = geometry.view_angles.len();
        Tally {
            escaped_by_bounces: vec![0.0; max_bounces as usize],
            bounce_histogram: vec![0; max_bounces as usize + 1],
            // The cone slots after the last viewing angle (see ReceptorGeometry::cone_start)
            // only ever get +0.
            cones: vec![[0.0; 2]; n + geometry.cone_slots],
            disk_indicatrix: if geometry.disk.is_some() {
                vec![0.0; n]
            } else {
                Vec::new()
            },
            hemisphere: geometry
                .hemisphere
                .map(|h| vec![0.0; h.polar_bins * h.azimuth_bins])
                .unwrap_or_default(),
            ..Tally::default()
        }
    }

    /// Bytes held (the vectors' contents; the rest is a few hundred).
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + 8 * (self.escaped_by_bounces.len()
                + self.bounce_histogram.len()
                + 2 * self.cones.len()
                + self.disk_indicatrix.len()
                + self.hemisphere.len())
    }

    /// Records an escaped ray: exit direction `e`, last hit point (physical, relative to c; only
    /// disk receptors use it).
    #[inline(always)]
    pub fn escape(
        &mut self,
        geometry: &ReceptorGeometry,
        e: DVec3,
        point: DVec3,
        weight: f64,
        bounces: u32,
    ) {
        self.escaped += weight;
        // An escaping ray has reflected 1 to max_bounces times: slot bounces - 1 (0 wraps off the end).
        if let Some(slot) = self
            .escaped_by_bounces
            .get_mut((bounces as usize).wrapping_sub(1))
        {
            *slot += weight;
        }
        self.bounce_weighted += weight * bounces as f64;
        let (t_e, e_h, across) = geometry.decompose(e);
        let single = bounces == 1;
        // Every candidate cone gets its weight or zero (adding +0 changes no value), so that no
        // branch depends on the exit direction.
        let start = geometry.cone_start(e_h, e.z);
        let slots = start..start + geometry.cone_slots;
        let single_weight = if single { weight } else { 0.0 };
        let weights = [weight, single_weight];
        let cones = self.cones[slots.clone()]
            .iter_mut()
            .zip(&geometry.view_sin[slots.clone()])
            .zip(&geometry.view_cos[slots]);
        for ((cone, &sin_t), &cos_t) in cones {
            let inside = geometry.in_cone((sin_t, cos_t), e_h, e.z);
            let added = if inside { weights } else { [0.0; 2] };
            *cone = [cone[0] + added[0], cone[1] + added[1]];
        }
        let in_gloss_cone = e.dot(geometry.specular) >= geometry.cos_aperture;
        self.gloss += if in_gloss_cone { weight } else { 0.0 };
        self.gloss_squares += if in_gloss_cone { weight * weight } else { 0.0 };
        if let Some(disk) = &geometry.disk {
            if geometry.disk_hit(disk, geometry.disk_view, point, e) {
                self.disk_signal += weight;
            }
            // Disks along the plane of incidence: only those within the angular reach of the exit line.
            // The margin of 1e-9 rad keeps the range a superset whatever the arc sine's last bit.
            let reach =
                super::fast_math::asin(((disk.radius + point.length()) / disk.distance).min(1.0))
                    + 1e-9;
            let lo = geometry.first_view_from(t_e - reach);
            let hi = fast_floor((t_e + reach - geometry.view_min) / geometry.view_step);
            if hi >= 0 {
                let hi = (hi as usize).min(geometry.view_angles.len().saturating_sub(1));
                for k in lo..=hi {
                    if geometry.disk_hit(disk, geometry.view_of(k), point, e) {
                        self.disk_indicatrix[k] += weight;
                    }
                }
            }
        }
        if let Some(bins) = &geometry.hemisphere {
            if e.z > 0.0 {
                self.hemisphere[HemisphereMap::bin_of(bins, e)] += weight;
            }
        }
        let dt = t_e - geometry.theta;
        let psi = super::fast_math::asin(across);
        self.lobe[0] += weight;
        self.lobe[1] += weight * dt;
        self.lobe[2] += weight * dt * dt;
        self.lobe[3] += weight * psi;
        self.lobe[4] += weight * psi * psi;
    }

    /// Adds another tally (fixed order keeps results bit-identical).
    pub fn merge(&mut self, other: &Tally) {
        self.rays += other.rays;
        self.escaped += other.escaped;
        self.lost_side += other.lost_side;
        self.trapped += other.trapped;
        self.through_holes += other.through_holes;
        self.absorbed += other.absorbed;
        self.diffuse += other.diffuse;
        self.missed += other.missed;
        self.below_plane += other.below_plane;
        self.roulette_killed += other.roulette_killed;
        self.bounce_weighted += other.bounce_weighted;
        self.gloss += other.gloss;
        self.gloss_squares += other.gloss_squares;
        self.disk_signal += other.disk_signal;
        add(&mut self.escaped_by_bounces, &other.escaped_by_bounces);
        for (a, b) in self
            .bounce_histogram
            .iter_mut()
            .zip(&other.bounce_histogram)
        {
            *a += b;
        }
        for (a, b) in self.cones.iter_mut().zip(&other.cones) {
            *a = [a[0] + b[0], a[1] + b[1]];
        }
        add(&mut self.disk_indicatrix, &other.disk_indicatrix);
        add(&mut self.hemisphere, &other.hemisphere);
        for (a, b) in self.lobe.iter_mut().zip(&other.lobe) {
            *a += b;
        }
    }
}

fn add(a: &mut [f64], b: &[f64]) {
    for (x, y) in a.iter_mut().zip(b) {
        *x += y;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::{DiskReceptor, HemisphereBins, Receptor};
    use std::mem::{size_of, size_of_val};

    /// The batch size of a trace rests on this count: every vector's contents, by their types.
    #[test]
    fn memory_bytes_counts_every_vector_by_its_element_size() {
        let receptor = Receptor {
            disk: Some(DiskReceptor {
                radius: 1e-3,
                distance: 0.1,
                position: None,
            }),
            hemisphere: Some(HemisphereBins {
                polar_bins: 7,
                azimuth_bins: 11,
            }),
            ..Receptor::default()
        };
        let geometry = ReceptorGeometry::new(&receptor, 75f64.to_radians(), 0.0);
        let tally = Tally::new(&geometry, 5);
        let contents = size_of_val(&tally.escaped_by_bounces[..])
            + size_of_val(&tally.bounce_histogram[..])
            + size_of_val(&tally.cones[..])
            + size_of_val(&tally.disk_indicatrix[..])
            + size_of_val(&tally.hemisphere[..]);
        let lengths = [
            tally.escaped_by_bounces.len(),
            tally.bounce_histogram.len(),
            tally.cones.len(),
            tally.disk_indicatrix.len(),
            tally.hemisphere.len(),
        ];
        assert_eq!(lengths[..2], [5, 6]);
        assert!(lengths.iter().all(|&n| n > 2), "{lengths:?}");
        assert_eq!(tally.memory_bytes(), size_of::<Tally>() + contents);
    }

    /// Energy escaping after 0 bounces or more than the slots hold has no bounce class; after 1
    /// to max_bounces it lands in its own.
    #[test]
    fn escaped_energy_lands_in_its_bounce_class() {
        let geometry = ReceptorGeometry::new(&Receptor::default(), 0.3, 0.0);
        let mut tally = Tally::new(&geometry, 3);
        let up = DVec3::Z;
        for (bounces, weight) in [(0, 1.0), (1, 2.0), (3, 4.0), (4, 8.0)] {
            tally.escape(&geometry, up, DVec3::ZERO, weight, bounces);
        }
        assert_eq!(tally.escaped_by_bounces, [2.0, 0.0, 4.0]);
        assert_eq!(tally.escaped, 15.0);
        assert_eq!(tally.bounce_weighted, 2.0 + 12.0 + 32.0);
    }
}
