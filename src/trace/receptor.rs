//! Receptors: what the virtual goniometer measures of the light leaving the map.
//!
//! - Angular receptor (far field, docs/conventions.md): the indicatrix I(t) is the fraction of the incident
//!   energy leaving within a cone of half-angle `aperture` around V(t) = (-sin t cos phi, -sin t sin phi,
//!   cos t); angular gloss is I(theta), the paper's "fraction of the light scattered into Theta +- Delta theta".
//! - Disk receptor (the paper's virtual receptor): a disk of radius r_R at distance d_R from the map
//!   centre along V(t), facing it; a ray counts when its exit line crosses the disk.
//! - Hemisphere map: exit directions in equal-solid-angle bins (bands uniform in cos(polar) x azimuth).

use super::error::TraceError;
use super::fast_math::fast_ceil;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The paper's virtual receptor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DiskReceptor {
    /// Radius, metres.
    pub radius: f64,
    /// Distance from the map centre, metres.
    pub distance: f64,
    /// Signed angle along the plane of incidence where the disk sits (None: the specular angle).
    pub position: Option<f64>,
}

/// Binning of the hemisphere of exit directions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct HemisphereBins {
    /// Bands uniform in cos(polar angle), from the zenith (band 0) to the horizon.
    pub polar_bins: usize,
    /// Azimuth sectors from +x towards +y.
    pub azimuth_bins: usize,
}

impl Default for HemisphereBins {
    fn default() -> Self {
        HemisphereBins {
            polar_bins: 45,
            azimuth_bins: 90,
        }
    }
}

/// Largest half-angle of the angular receptor's cone, degrees (for the tracer and the facet model).
pub const MAX_APERTURE_DEG: f64 = 45.0;

/// What is measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Receptor {
    /// Half-angle of the angular receptor's acceptance cone, radians.
    pub aperture: f64,
    /// Viewing angles of the indicatrix: from `view_min` to `view_max` in steps of `view_step` (radians).
    pub view_min: f64,
    pub view_max: f64,
    pub view_step: f64,
    pub disk: Option<DiskReceptor>,
    pub hemisphere: Option<HemisphereBins>,
}

impl Default for Receptor {
    fn default() -> Self {
        Receptor {
            aperture: 2f64.to_radians(),
            view_min: (-89f64).to_radians(),
            view_max: 89f64.to_radians(),
            view_step: 1f64.to_radians(),
            disk: None,
            hemisphere: Some(HemisphereBins::default()),
        }
    }
}

impl Receptor {
    /// Viewing angles of the indicatrix, radians.
    pub fn view_angles(&self) -> Vec<f64> {
        let n = ((self.view_max - self.view_min) / self.view_step + 1e-9).floor() as usize + 1;
        (0..n)
            .map(|k| self.view_min + k as f64 * self.view_step)
            .collect()
    }

    pub(crate) fn validate(&self) -> Result<(), TraceError> {
        let bad = |s: String| Err(TraceError::InvalidParameter(s));
        if !(self.aperture.is_finite()
            && self.aperture > 0.0
            && self.aperture <= MAX_APERTURE_DEG.to_radians())
        {
            return bad(format!(
                "receptor aperture {:.3} deg must be in (0, {MAX_APERTURE_DEG}] deg",
                self.aperture.to_degrees()
            ));
        }
        let limit = 90f64.to_radians();
        if !(self.view_min.is_finite()
            && self.view_max.is_finite()
            && self.view_min >= -limit
            && self.view_max <= limit
            && self.view_min <= self.view_max)
        {
            return bad("viewing angles must lie in [-90, 90] deg, min <= max".into());
        }
        // With the range at most 180 deg, this bounds the indicatrix to 180 001 viewing angles.
        if !(self.view_step.is_finite() && self.view_step >= 0.001f64.to_radians()) {
            return bad("viewing-angle step must be at least 0.001 deg".into());
        }
        if let Some(disk) = &self.disk {
            if !(disk.radius.is_finite() && disk.radius > 0.0) {
                return bad(format!(
                    "receptor radius {} m must be positive",
                    disk.radius
                ));
            }
            if !(disk.distance.is_finite() && disk.distance > disk.radius) {
                return bad(format!(
                    "receptor distance {} m must exceed its radius {} m",
                    disk.distance, disk.radius
                ));
            }
            if let Some(p) = disk.position {
                if !(p.is_finite() && p.abs() < limit) {
                    return bad("receptor position must be in (-90, 90) deg".into());
                }
            }
        }
        if let Some(h) = &self.hemisphere {
            // A checked product: bin counts from a file can be large enough to wrap it.
            let bins = h.polar_bins.checked_mul(h.azimuth_bins);
            if h.polar_bins == 0 || h.azimuth_bins == 0 || bins.is_none_or(|n| n > 4_000_000) {
                return bad("hemisphere bins must be positive and at most 4 million".into());
            }
        }
        Ok(())
    }
}

/// V(t) = `in_plane` sin t + z cos t: the viewing direction at in-plane angle t.
fn view_direction(in_plane: DVec3, t: f64) -> DVec3 {
    in_plane * t.sin() + DVec3::Z * t.cos()
}

/// Bins of [`ReceptorGeometry::cone_start`]'s table.
const CONE_TABLE_BINS: usize = 4096;

/// [`ReceptorGeometry::cone_start`]'s table for these viewing angles (ascending) and aperture, and
/// the number of slots from each bin's start that hold every cone a direction of the bin can be
/// in. A direction is in the cone of t only within one aperture of it (e . V(t) = rho cos(t -
/// t_e) with rho <= 1), so a bin whose directions lie between t_lo and t_hi starts at the first
/// viewing angle at or above t_lo - a and needs the slots up to the last at or below t_hi + a.
/// The bins' ends are widened by 1e-9 rad, far more than the rounding of u, of the cone test and
/// of a unit vector's length move them.
fn cone_table(view_angles: &[f64], aperture: f64) -> (Vec<u32>, usize) {
    let margin = 1e-9;
    // The in-plane angle of the directions with this u (e_h = u, e_z = 1 - |u|, up to a factor).
    let angle = |u: f64| u.atan2(1.0 - u.abs());
    // The u where bin b starts.
    let u = |b: usize| -1.0 + 2.0 * b as f64 / CONE_TABLE_BINS as f64;
    let mut slots = 1;
    let table = (0..CONE_TABLE_BINS)
        .map(|bin| {
            let (t_lo, t_hi) = (angle(u(bin)), angle(u(bin + 1)));
            let first = view_angles.partition_point(|&t| t < t_lo - aperture - margin);
            let end = view_angles.partition_point(|&t| t <= t_hi + aperture + margin);
            slots = slots.max(end.saturating_sub(first));
            first as u32
        })
        .collect();
    (table, slots)
}

/// Energy per equal-solid-angle bin of the exit hemisphere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HemisphereMap {
    pub bins: HemisphereBins,
    /// Fraction of the incident energy per bin, row-major (polar band, azimuth sector).
    pub energy: Vec<f64>,
}

impl HemisphereMap {
    /// Solid angle of one bin, steradians.
    pub fn bin_solid_angle(&self) -> f64 {
        2.0 * PI / (self.bins.polar_bins * self.bins.azimuth_bins) as f64
    }
    /// Bin index of a unit exit direction (upper hemisphere).
    pub fn bin_of(bins: &HemisphereBins, direction: DVec3) -> usize {
        // A horizontal exit (u = 1) falls in the last band.
        let u = (1.0 - direction.z).max(0.0);
        let band = ((u * bins.polar_bins as f64) as usize).min(bins.polar_bins - 1);
        let mut az = super::fast_math::atan2(direction.y, direction.x);
        if az < 0.0 {
            az += 2.0 * PI;
        }
        let sector =
            ((az / (2.0 * PI) * bins.azimuth_bins as f64) as usize).min(bins.azimuth_bins - 1);
        band * bins.azimuth_bins + sector
    }
    /// Centre direction of a bin.
    pub fn bin_direction(&self, index: usize) -> DVec3 {
        let band = index / self.bins.azimuth_bins;
        let sector = index % self.bins.azimuth_bins;
        let cos_polar = 1.0 - (band as f64 + 0.5) / self.bins.polar_bins as f64;
        let az = (sector as f64 + 0.5) / self.bins.azimuth_bins as f64 * 2.0 * PI;
        let s = (1.0 - cos_polar * cos_polar).max(0.0).sqrt();
        DVec3::new(s * az.cos(), s * az.sin(), cos_polar)
    }
}

/// Precomputed receptor geometry for the hot loop.
#[derive(Debug, Clone)]
pub(crate) struct ReceptorGeometry {
    /// Horizontal in-plane axis along which t grows (V(90 deg)).
    pub in_plane: DVec3,
    /// Horizontal axis perpendicular to the plane of incidence.
    pub across: DVec3,
    pub cos_aperture: f64,
    pub view_angles: Vec<f64>,
    /// sin t and cos t of the viewing angles, followed by [`ReceptorGeometry::cone_slots`] NaNs (a
    /// cone that contains nothing), so that the slots after the last viewing angle can be tested.
    pub view_sin: Vec<f64>,
    pub view_cos: Vec<f64>,
    /// How many viewing angles, one after the other, an exit direction is tested against (see
    /// [`ReceptorGeometry::cone_start`]): more than the cones within one aperture of any direction.
    pub cone_slots: usize,
    /// Per bin of u = e_h / (|e_h| + e_z) ([`CONE_TABLE_BINS`] over [-1, 1]), the first viewing
    /// angle whose cone may hold a direction of that bin (see [`ReceptorGeometry::cone_start`]).
    cone_table: Vec<u32>,
    pub view_min: f64,
    pub view_step: f64,
    pub theta: f64,
    /// V(theta), the specular direction, where angular gloss is read.
    pub specular: DVec3,
    pub disk: Option<DiskReceptor>,
    /// V(t) at the disk receptor's position (the specular angle unless it is given): the
    /// direction of its centre.
    pub disk_view: DVec3,
    pub hemisphere: Option<HemisphereBins>,
}

impl ReceptorGeometry {
    pub fn new(receptor: &Receptor, theta: f64, phi: f64) -> Self {
        let (sp, cp) = phi.sin_cos();
        let in_plane = DVec3::new(-cp, -sp, 0.0);
        let view_angles = receptor.view_angles();
        let (cone_table, cone_slots) = cone_table(&view_angles, receptor.aperture);
        let padded = |f: fn(f64) -> f64| {
            let values = view_angles.iter().map(|&t| f(t));
            values
                .chain(std::iter::repeat_n(f64::NAN, cone_slots))
                .collect()
        };
        let disk_position = receptor.disk.and_then(|d| d.position).unwrap_or(theta);
        ReceptorGeometry {
            specular: view_direction(in_plane, theta),
            in_plane,
            across: DVec3::new(-sp, cp, 0.0),
            cos_aperture: receptor.aperture.cos(),
            view_sin: padded(f64::sin),
            view_cos: padded(f64::cos),
            cone_slots,
            cone_table,
            view_angles,
            view_min: receptor.view_min,
            view_step: receptor.view_step,
            theta,
            disk: receptor.disk,
            disk_view: view_direction(in_plane, disk_position),
            hemisphere: receptor.hemisphere,
        }
    }

    /// V(t) for this plane of incidence.
    #[cfg(test)]
    pub fn view(&self, t: f64) -> DVec3 {
        view_direction(self.in_plane, t)
    }

    /// V(t) of viewing angle `k`, from the tabulated sin t and cos t: the same bits as
    /// `in_plane sin t + z cos t` of that angle.
    #[inline(always)]
    pub fn view_of(&self, k: usize) -> DVec3 {
        self.in_plane * self.view_sin[k] + DVec3::Z * self.view_cos[k]
    }

    /// In-plane angle t_e of an exit direction, its in-plane component e_h and its out-of-plane
    /// component.
    #[inline]
    pub fn decompose(&self, e: DVec3) -> (f64, f64, f64) {
        let eh = e.dot(self.in_plane);
        (super::fast_math::atan2(eh, e.z), eh, e.dot(self.across))
    }

    /// The first viewing angle whose cone may contain an exit direction of in-plane component
    /// `e_h` and vertical component `e_z > 0`: every such cone is among the
    /// [`ReceptorGeometry::cone_slots`] from there on, each still to be tested with
    /// [`ReceptorGeometry::in_cone`]. Their number is the same for every direction, so no branch
    /// waits for the exit direction. Looked up by u = e_h / (|e_h| + e_z), which grows with the
    /// exit's in-plane angle t_e (u = tan t_e / (1 + |tan t_e|)) and takes one division, where
    /// t_e itself (an arc tangent: two divisions and two polynomials in a row) would keep the
    /// cones waiting; the table's bins are less than 0.001 rad wide in t_e.
    #[inline(always)]
    pub fn cone_start(&self, e_h: f64, e_z: f64) -> usize {
        let u = e_h / (e_h.abs() + e_z);
        let bin = ((u + 1.0) * (CONE_TABLE_BINS as f64 / 2.0)) as usize;
        // (Also where u is NaN, which `as` turns into bin 0: a direction with e_h = e_z = 0 is in
        // no cone.)
        self.cone_table[bin.min(CONE_TABLE_BINS - 1)] as usize
    }

    /// The first viewing angle at or above `t` (radians), or the number of angles when none is.
    #[inline]
    pub fn first_view_from(&self, t: f64) -> usize {
        let first = fast_ceil((t - self.view_min) / self.view_step).max(0) as usize;
        first.min(self.view_angles.len())
    }

    /// Whether the cone of the viewing angle t (given by its tabulated sin t and cos t) contains an
    /// exit direction of in-plane component `e_h` (along `in_plane`) and vertical component `e_z`:
    /// e . V(t) >= cos a.
    #[inline(always)]
    pub fn in_cone(&self, (sin_t, cos_t): (f64, f64), e_h: f64, e_z: f64) -> bool {
        e_h * sin_t + e_z * cos_t >= self.cos_aperture
    }

    /// Indices of the viewing angles whose cone contains an exit direction (see
    /// [`ReceptorGeometry::cone_start`] and [`ReceptorGeometry::in_cone`]).
    #[cfg(test)]
    pub fn cone_indices(&self, e_h: f64, e_z: f64) -> impl Iterator<Item = usize> + '_ {
        let start = self.cone_start(e_h, e_z);
        (start..start + self.cone_slots)
            .filter(move |&k| self.in_cone((self.view_sin[k], self.view_cos[k]), e_h, e_z))
    }

    /// Whether the exit line from `point` (physical, relative to c) along `e` crosses the disk at
    /// angle t, given by its direction `v` = V(t) (the tracer passes the tabulated directions of
    /// [`ReceptorGeometry::view_of`], so that no sine and cosine are taken per ray).
    #[inline]
    pub fn disk_hit(&self, disk: &DiskReceptor, v: DVec3, point: DVec3, e: DVec3) -> bool {
        let ev = e.dot(v);
        if ev <= 0.0 {
            return false;
        }
        let centre = v * disk.distance;
        let s = (centre - point).dot(v) / ev;
        if s <= 0.0 {
            return false;
        }
        let q = point + e * s;
        (q - centre).length_squared() < disk.radius * disk.radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each field refused alone (the others valid), at and just past its bounds.
    #[test]
    fn validation_refuses_each_bad_field_alone_and_accepts_its_bounds() {
        let valid = Receptor {
            disk: Some(DiskReceptor {
                radius: 25e-6,
                distance: 1e-3,
                position: None,
            }),
            ..Receptor::default()
        };
        assert!(valid.validate().is_ok());
        let with = |change: &dyn Fn(&mut Receptor)| {
            let mut receptor = valid.clone();
            change(&mut receptor);
            receptor.validate()
        };
        let disk = |change: &dyn Fn(&mut DiskReceptor)| with(&|r| change(r.disk.as_mut().unwrap()));
        let right = 90f64.to_radians();
        // Viewing angles: each bound alone, a NaN on either side, min above max.
        assert!(with(&|r| (r.view_min, r.view_max) = (-right, right)).is_ok());
        assert!(with(&|r| r.view_min = f64::NAN).is_err());
        assert!(with(&|r| r.view_max = f64::NAN).is_err());
        assert!(with(&|r| r.view_min = f64::NEG_INFINITY).is_err());
        assert!(with(&|r| r.view_max = f64::INFINITY).is_err());
        assert!(with(&|r| r.view_min = -right * 1.001).is_err());
        assert!(with(&|r| r.view_max = right * 1.001).is_err());
        assert!(with(&|r| (r.view_min, r.view_max) = (0.2, 0.1)).is_err());
        assert!(with(&|r| (r.view_min, r.view_max) = (0.1, 0.1)).is_ok());
        // The finest step, 0.001 deg, over the whole range: 180 001 angles.
        let finest = 0.001f64.to_radians();
        assert!(with(&|r| (r.view_min, r.view_max, r.view_step) = (-right, right, finest)).is_ok());
        assert!(with(&|r| r.view_step = finest * 0.999).is_err());
        assert!(with(&|r| r.view_step = f64::NAN).is_err());
        // The disk: a positive finite radius, a distance beyond it.
        assert!(disk(&|d| d.radius = f64::NAN).is_err());
        assert!(disk(&|d| d.radius = f64::INFINITY).is_err());
        assert!(disk(&|d| d.radius = 0.0).is_err());
        assert!(disk(&|d| d.distance = f64::NAN).is_err());
        assert!(disk(&|d| d.distance = d.radius).is_err());
        assert!(disk(&|d| d.distance = d.radius * 1.001).is_ok());
        assert!(disk(&|d| d.position = Some(right)).is_err());
        assert!(disk(&|d| d.position = Some(right * 0.999)).is_ok());
        assert!(disk(&|d| d.position = Some(f64::NAN)).is_err());
        // The hemisphere map: each count positive, at most 4 million bins, a product that
        // overflows refused rather than wrapped.
        let bins = |polar_bins, azimuth_bins| {
            with(&|r| {
                r.hemisphere = Some(HemisphereBins {
                    polar_bins,
                    azimuth_bins,
                })
            })
        };
        assert!(bins(0, 90).is_err());
        assert!(bins(45, 0).is_err());
        assert!(bins(2000, 2000).is_ok());
        assert!(bins(2000, 2001).is_err());
        assert!(bins(1 << 40, 1 << 40).is_err());
        assert!(bins(1, 1).is_ok());
    }

    #[test]
    fn view_directions_follow_the_conventions() {
        let phi = 0.7f64;
        let theta = 1.1f64;
        let g = ReceptorGeometry::new(&Receptor::default(), theta, phi);
        let l = super::super::lamp::direction(theta, phi);
        let s = DVec3::new(-l.x, -l.y, l.z);
        assert!((g.view(theta) - s).length() < 1e-12, "V(theta) = S");
        assert!((g.view(-theta) - l).length() < 1e-12, "V(-theta) = L");
        let (t_e, e_h, across) = g.decompose(s);
        assert!(
            (t_e - theta).abs() < 1e-12
                && (e_h - theta.sin()).abs() < 1e-12
                && across.abs() < 1e-12
        );
    }

    /// The disk receptor's loop starts at `first_view_from(t)`: it must be the first viewing angle
    /// at or above t (a later one would drop disks, an earlier one only costs time), the number
    /// of angles above the last, and 0 below the first.
    #[test]
    fn first_view_from_is_the_first_angle_at_or_above() {
        let receptor = Receptor {
            view_min: (-30f64).to_radians(),
            view_max: 60f64.to_radians(),
            view_step: 0.5f64.to_radians(),
            ..Receptor::default()
        };
        let g = ReceptorGeometry::new(&receptor, 1.0, 0.3);
        let angles = receptor.view_angles();
        let step = receptor.view_step;
        // Points between the angles (a share of a step past each), and beyond both ends.
        for k in -20..(angles.len() as i64 + 20) {
            for share in [0.01, 0.37, 0.99] {
                let t = receptor.view_min + (k as f64 + share) * step;
                let first = angles.partition_point(|&a| a < t);
                assert_eq!(g.first_view_from(t), first, "t = {t}");
            }
        }
        assert_eq!(g.first_view_from(-3.0), 0);
        assert_eq!(g.first_view_from(3.0), angles.len());
    }

    #[test]
    fn cone_indices_match_brute_force() {
        let r = Receptor {
            aperture: 3f64.to_radians(),
            ..Receptor::default()
        };
        let g = ReceptorGeometry::new(&r, 0.5, 0.0);
        for (t_e, psi) in [
            (0.3f64, 0.0f64),
            (0.3, 0.04),
            (-1.5, 0.01),
            (1.54, 0.0),
            (0.2, 0.06),
        ] {
            let e =
                (g.in_plane * t_e.sin() + DVec3::Z * t_e.cos()) * psi.cos() + g.across * psi.sin();
            let (te, e_h, _) = g.decompose(e);
            let brute: Vec<usize> = (0..g.view_angles.len())
                .filter(|&k| e.dot(g.view(g.view_angles[k])) >= g.cos_aperture - 1e-15)
                .collect();
            assert_eq!(
                brute,
                g.cone_indices(e_h, e.z).collect::<Vec<_>>(),
                "t_e {t_e} psi {psi} ({te})"
            );
        }
    }

    /// The fixed number of cone slots from `cone_start` on holds every cone that contains the exit
    /// direction, for apertures that are whole multiples of the step (where an interval's both ends
    /// can be viewing angles) and for others, and for directions in and out of the plane.
    #[test]
    fn cone_slots_hold_every_cone_that_contains_the_direction() {
        for (aperture_deg, step_deg) in [(2.0, 1.0), (0.5, 1.0), (1.0, 1.0), (3.0, 0.5), (7.3, 0.7)]
        {
            let r = Receptor {
                aperture: f64::to_radians(aperture_deg),
                view_step: f64::to_radians(step_deg),
                ..Receptor::default()
            };
            let g = ReceptorGeometry::new(&r, 1.3, 0.4);
            let slots = g.cone_slots;
            assert_eq!(
                slots,
                (2.0 * aperture_deg / step_deg + 1e-6).floor() as usize + 1
            );
            let mut largest = 0;
            for i in 0..4000 {
                // Exit angles on a fine grid that hits the viewing angles and the cone borders.
                let t_e = -1.58 + 3.16 * i as f64 / 3999.0;
                for psi in [0.0f64, 0.01, 0.03] {
                    let e = (g.in_plane * t_e.sin() + DVec3::Z * t_e.cos()) * psi.cos()
                        + g.across * psi.sin();
                    let (_, e_h, _) = g.decompose(e);
                    let start = g.cone_start(e_h, e.z);
                    let inside: Vec<usize> = (0..g.view_angles.len())
                        .filter(|&k| g.in_cone((g.view_sin[k], g.view_cos[k]), e_h, e.z))
                        .collect();
                    largest = largest.max(inside.len());
                    assert!(
                        inside.iter().all(|&k| k >= start && k < start + slots),
                        "aperture {aperture_deg} step {step_deg} t_e {t_e}: {inside:?} from {start}"
                    );
                }
            }
            // The slots are not more than the cones a direction can be in, plus one.
            assert!(
                largest + 1 >= slots,
                "{largest} cones at most, {slots} slots"
            );
        }
    }

    /// The tabulated viewing directions the disk receptor uses are V(t) to the last bit, and
    /// the disk's own direction is V at its position.
    #[test]
    fn tabulated_view_directions_are_those_of_the_angles() {
        let r = Receptor {
            disk: Some(DiskReceptor {
                radius: 30e-6,
                distance: 1e-3,
                position: Some(0.4),
            }),
            ..Receptor::default()
        };
        let g = ReceptorGeometry::new(&r, 1.2, 2.1);
        for (k, &t) in g.view_angles.iter().enumerate() {
            assert_eq!(g.view_of(k), g.view(t), "viewing angle {k}");
        }
        assert_eq!(g.disk_view, g.view(0.4));
        let specular = ReceptorGeometry::new(
            &Receptor {
                disk: r.disk.map(|d| DiskReceptor {
                    position: None,
                    ..d
                }),
                ..r.clone()
            },
            1.2,
            2.1,
        );
        assert_eq!(specular.disk_view, specular.view(1.2));
    }

    /// A disk of radius r at distance d subtends the half-angle atan(r / d) from the map's
    /// centre: an exit line from there crosses it within that angle of its axis and misses it
    /// beyond (asin(r / d), the cone of a sphere of radius r, would be 30 deg here). From any
    /// other point the line crosses the disk's plane at point + e (d - v . point) / (v . e), and
    /// hits where that lies within r of the centre; lines leaving away from the disk, or from
    /// beyond its plane, miss.
    #[test]
    fn the_disk_is_hit_where_the_exit_line_crosses_it() {
        let disk = DiskReceptor {
            radius: 0.5,
            distance: 1.0,
            position: Some(0.3),
        };
        let receptor = Receptor {
            disk: Some(disk),
            ..Receptor::default()
        };
        let g = ReceptorGeometry::new(&receptor, 1.0, 0.4);
        let v = g.disk_view;
        let side = v.cross(DVec3::Z).normalize();
        let up = side.cross(v);
        let half_angle = (disk.radius / disk.distance).atan().to_degrees();
        for (degrees, hit) in [
            (0.0, true),
            (15.0, true),
            (half_angle - 0.1, true),
            (half_angle + 0.1, false),
            (29.0, false),
            (60.0, false),
        ] {
            let angle = f64::to_radians(degrees);
            for across in [side, up, -side] {
                let e = v * angle.cos() + across * angle.sin();
                assert_eq!(
                    g.disk_hit(&disk, v, DVec3::ZERO, e),
                    hit,
                    "{degrees} deg from the axis"
                );
            }
        }
        // From an off-centre point, aimed at points of the disk's plane inside and outside it.
        let centre = v * disk.distance;
        for point in [
            side * 0.2 + DVec3::X * 0.05,
            -up * 0.3,
            DVec3::new(0.1, -0.2, 0.0),
        ] {
            for (offset, hit) in [(0.0, true), (0.45, true), (0.55, false), (0.9, false)] {
                for direction in [side, up, (side + up).normalize()] {
                    let target = centre + direction * offset;
                    let e = (target - point).normalize();
                    assert_eq!(
                        g.disk_hit(&disk, v, point, e),
                        hit,
                        "from {point} to {offset} m off the centre"
                    );
                }
            }
            assert!(
                !g.disk_hit(&disk, v, point, -v),
                "leaving away from the disk"
            );
        }
        let beyond = centre + v * 0.1;
        assert!(
            !g.disk_hit(&disk, v, beyond, v),
            "from beyond the disk's plane"
        );
    }

    #[test]
    fn hemisphere_bins_have_equal_solid_angle_and_round_trip() {
        let bins = HemisphereBins::default();
        let map = HemisphereMap {
            bins,
            energy: vec![0.0; bins.polar_bins * bins.azimuth_bins],
        };
        for index in [0, 17, 1000, bins.polar_bins * bins.azimuth_bins - 1] {
            assert_eq!(
                HemisphereMap::bin_of(&bins, map.bin_direction(index)),
                index
            );
        }
        assert!(
            (map.bin_solid_angle() * (bins.polar_bins * bins.azimuth_bins) as f64 - 2.0 * PI).abs()
                < 1e-12
        );
        // The zenith is in the first band, a horizontal exit (or one a rounding below the
        // horizon) in the last, at its azimuth's sector.
        assert_eq!(HemisphereMap::bin_of(&bins, DVec3::Z), 0);
        let last_band = (bins.polar_bins - 1) * bins.azimuth_bins;
        for z in [0.0, -1e-17] {
            let direction = DVec3::new(0.0, 1.0, z);
            let sector = bins.azimuth_bins / 4;
            assert_eq!(HemisphereMap::bin_of(&bins, direction), last_band + sector);
        }
    }
}
