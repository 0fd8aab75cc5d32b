//! The virtual lamp (paper Section 4B, Eqs. 7-10): a disk of equally distributed points facing the map,
//! each sending one ray along -L.
//!
//! Geometry (docs/conventions.md): L = (sin theta cos phi, sin theta sin phi, cos theta) points towards the
//! lamp; the disk of radius r is centred at c + d L with c = (0, 0, mean height), and faces c. Its spot
//! on the map is an ellipse of semi-axes r and r / cos theta. The paper's Eqs. 8-9 swap the roles of
//! theta and phi in print; docs/conventions.md fixes the physical meaning used here.

use glam::DVec3;
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// How points are laid on the lamp disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LampSampling {
    /// Deterministic sunflower (Fibonacci) lattice: equal area per point, no randomness.
    #[default]
    Fibonacci,
    /// The same lattice with each point jittered inside its own stratum (needs the seed).
    Jittered,
    /// Independent uniform points on the disk (plain Monte Carlo: errors fall as N^-1/2).
    Random,
}

/// The lamp: a collimated disk source, optionally with an angular spread.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Lamp {
    /// Polar angle from +z, radians.
    pub theta: f64,
    /// Azimuth from +x towards +y, radians.
    pub phi: f64,
    /// Disk radius, metres.
    pub radius: f64,
    /// Distance of the disk centre from the map centre, metres.
    pub distance: f64,
    /// Half-angle of the cone of directions each point emits into (0: collimated), radians.
    /// Models a real goniometer's source aperture independently of the map size.
    pub spread: f64,
    /// Point layout.
    pub sampling: LampSampling,
}

impl Default for Lamp {
    /// The paper's TAPPI geometry at x50: 75 deg, radius 25 um at 1000 um.
    fn default() -> Self {
        Lamp {
            theta: 75f64.to_radians(),
            phi: 0.0,
            radius: 25e-6,
            distance: 1000e-6,
            spread: 0.0,
            sampling: LampSampling::Fibonacci,
        }
    }
}

/// The lamp's axes: L and the two disk axes.
#[derive(Debug, Clone, Copy)]
pub struct LampFrame {
    pub towards_lamp: DVec3,
    pub in_plane: DVec3,
    pub across: DVec3,
}

/// The golden angle, radians.
pub(crate) const GOLDEN_ANGLE: f64 = 2.399_963_229_728_653;

/// The Fibonacci lattice's points `0..n` in the order of their angles `k * GOLDEN_ANGLE` (mod 2
/// pi), so that each lies next to the one before on the lamp, without a sort: by the three-distance
/// theorem, from point k go to k + a when that is below n, otherwise to k - b when that is at least
/// 0, otherwise to k + a - b, starting from point 0. a and b are the largest Fibonacci numbers below
/// n whose multiples of the golden angle fall just past, and just short of, a whole number of turns;
/// for n < 3 the order is the lattice's (a = 1, b = 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct AngularOrder {
    points: usize,
    forward: usize,
    back: usize,
}

impl AngularOrder {
    pub fn new(points: usize) -> Self {
        // The golden angle in turns, 2 - phi.
        let turns = GOLDEN_ANGLE / (2.0 * PI);
        let (mut past, mut short) = (None, None);
        let (mut f, mut g) = (1usize, 2usize);
        while f < points {
            if (f as f64 * turns).fract() < 0.5 {
                past = Some(f);
            } else {
                short = Some(f);
            }
            (f, g) = (g, f + g);
        }
        let (forward, back) = past.zip(short).unwrap_or((1, 0));
        AngularOrder {
            points,
            forward,
            back,
        }
    }

    /// The three moves from a point to the next, in lattice points: +a, -b and a - b.
    pub fn moves(&self) -> [f64; 3] {
        let (a, b) = (self.forward as f64, self.back as f64);
        [a, -b, a - b]
    }

    /// The point after `k`, and which of [`AngularOrder::moves`] leads there.
    #[inline(always)]
    pub fn after(&self, k: usize) -> (usize, usize) {
        if k + self.forward < self.points {
            (k + self.forward, 0)
        } else if k >= self.back {
            (k - self.back, 1)
        } else {
            (k + self.forward - self.back, 2)
        }
    }
}

impl Lamp {
    /// Unit vector towards the lamp, L.
    pub fn towards_lamp(&self) -> DVec3 {
        direction(self.theta, self.phi)
    }
    /// Specular direction S = (-sin theta cos phi, -sin theta sin phi, cos theta).
    pub fn specular(&self) -> DVec3 {
        let l = self.towards_lamp();
        DVec3::new(-l.x, -l.y, l.z)
    }
    /// Two unit vectors spanning the disk: `in_plane` lies in the plane of incidence, `across` is
    /// horizontal and perpendicular to it.
    pub fn disk_axes(&self) -> (DVec3, DVec3) {
        let (st, ct) = self.theta.sin_cos();
        let (sp, cp) = self.phi.sin_cos();
        (DVec3::new(ct * cp, ct * sp, -st), DVec3::new(-sp, cp, 0.0))
    }

    /// Semi-axes (across, along the plane of incidence) of the lamp's spot on the mean plane, metres.
    pub fn spot_semi_axes(&self) -> (f64, f64) {
        (self.radius, self.radius / self.theta.cos().max(1e-12))
    }

    /// Whether the spot (the ellipse of [`Lamp::spot_semi_axes`], its long axis along the plane of
    /// incidence at azimuth φ) lies inside a field of `field_x` x `field_y` metres centred on it.
    pub fn spot_fits(&self, field_x: f64, field_y: f64) -> bool {
        let (across, along) = self.spot_semi_axes();
        let (sin_phi, cos_phi) = self.phi.sin_cos();
        let half_x =
            (along * along * cos_phi * cos_phi + across * across * sin_phi * sin_phi).sqrt();
        let half_y =
            (along * along * sin_phi * sin_phi + across * across * cos_phi * cos_phi).sqrt();
        half_x <= field_x / 2.0 && half_y <= field_y / 2.0
    }

    /// A lamp radius whose spot fits a field of `field_x` x `field_y` metres at polar angle `theta`:
    /// a third of the smaller side times cos θ (cos θ floored at 0.05 near grazing incidence).
    pub fn radius_fitting(field_x: f64, field_y: f64, theta: f64) -> f64 {
        field_x.min(field_y) / 3.0 * theta.cos().max(0.05)
    }

    /// Ray `k` of a lattice of `count` points over the disk (origin relative to c, unit direction).
    /// `rng` is used for jitter and spread only.
    pub fn ray<R: Rng>(&self, k: usize, count: usize, rng: &mut R) -> (DVec3, DVec3) {
        self.ray_of_share(&self.frame(), &LatticeShare::whole(count), k, rng)
    }

    /// The lamp's axes, computed once for many rays.
    pub fn frame(&self) -> LampFrame {
        let (across_plane, across) = self.disk_axes();
        LampFrame {
            towards_lamp: self.towards_lamp(),
            in_plane: across_plane,
            across,
        }
    }

    /// Ray `k` of the lattice `share`, with precomputed axes.
    pub fn ray_of_share<R: Rng>(
        &self,
        frame: &LampFrame,
        share: &LatticeShare,
        k: usize,
        rng: &mut R,
    ) -> (DVec3, DVec3) {
        self.ray_at_angle(frame, share, k, None, rng)
    }

    /// [`Lamp::ray_of_share`] where the caller may pass (cos, sin) of the lattice angle
    /// `share.rotation + k * GOLDEN_ANGLE` (used by Fibonacci sampling only), stepped by rotation
    /// from one ray of a chunk to the next instead of a sine and cosine per ray.
    #[inline(always)]
    pub(crate) fn ray_at_angle<R: Rng>(
        &self,
        frame: &LampFrame,
        share: &LatticeShare,
        k: usize,
        lattice_angle: Option<(f64, f64)>,
        rng: &mut R,
    ) -> (DVec3, DVec3) {
        let (l, a, b) = (frame.towards_lamp, frame.in_plane, frame.across);
        let (radial_offset, angle_offset) = match self.sampling {
            LampSampling::Fibonacci => (share.radial_offset, 0.0),
            LampSampling::Jittered => (
                rng.random::<f64>(),
                (rng.random::<f64>() - 0.5) * GOLDEN_ANGLE,
            ),
            LampSampling::Random => (0.0, 0.0),
        };
        let (rho, psi) = if self.sampling == LampSampling::Random {
            (
                self.radius * rng.random::<f64>().sqrt(),
                2.0 * PI * rng.random::<f64>(),
            )
        } else {
            (
                self.radius * ((k as f64 + radial_offset) / share.count.max(1) as f64).sqrt(),
                share.rotation + k as f64 * GOLDEN_ANGLE + angle_offset,
            )
        };
        let (cos_psi, sin_psi) = match (self.sampling, lattice_angle) {
            (LampSampling::Fibonacci, Some(angle)) => angle,
            _ => {
                let (s, c) = psi.sin_cos();
                (c, s)
            }
        };
        let origin = l * self.distance + (a * cos_psi + b * sin_psi) * rho;
        let mut dir = -l;
        if self.spread > 0.0 {
            // Uniform in solid angle inside the cone of half-angle `spread` around -L.
            let cos_max = self.spread.cos();
            let cos_t = 1.0 - rng.random::<f64>() * (1.0 - cos_max);
            let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
            let az = 2.0 * PI * rng.random::<f64>();
            dir = (-l * cos_t + (a * az.cos() + b * az.sin()) * sin_t).normalize();
        }
        (origin, dir)
    }
}

/// One group's lamp points: a whole lattice over the disk, so that any set of whole groups samples
/// the whole spot and a partial trace is an estimate of the full one, not of part of the spot.
/// The tracer deals a trace's rays into groups of [`crate::trace::GROUP_RAYS`] (the last one
/// smaller), and each group into chunks of consecutive points, which lie in a thin annulus.
///
/// Group g's `count` points k = 0..count lie at radius r sqrt((k + u_g) / count) and angle
/// psi_g + k * golden angle: the sunflower lattice, shifted by u_g = frac(1/2 + g (phi - 1)) along
/// its radial strata and turned by psi_g = 2 pi frac(g (sqrt 2 - 1)). Both shifts are additive
/// sequences of irrationals, so the groups' lattices interleave evenly for every number of
/// groups; group 0 is the plain lattice (u = 1/2, psi = 0). Jittered sampling draws u per point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeShare {
    pub count: usize,
    /// u_g, in [0, 1).
    pub radial_offset: f64,
    /// psi_g, radians.
    pub rotation: f64,
}

impl LatticeShare {
    /// The plain lattice of `count` points.
    pub fn whole(count: usize) -> Self {
        Self::of_group(0, count)
    }

    /// Group `group`'s lattice of `count` points.
    pub fn of_group(group: usize, count: usize) -> Self {
        const GOLDEN_FRACTION: f64 = 0.618_033_988_749_894_8;
        const SILVER_FRACTION: f64 = std::f64::consts::SQRT_2 - 1.0;
        let c = group as f64;
        LatticeShare {
            count,
            radial_offset: (0.5 + c * GOLDEN_FRACTION).fract(),
            rotation: 2.0 * PI * (c * SILVER_FRACTION).fract(),
        }
    }
}

/// Unit vector with polar angle `theta` from +z and azimuth `phi` from +x.
pub fn direction(theta: f64, phi: f64) -> DVec3 {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    DVec3::new(st * cp, st * sp, ct)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The steps visit every lattice point once, each at a larger angle than the one before, for
    /// every number of points up to 3 000 (brute force: sorting the angles).
    #[test]
    fn angular_order_visits_the_lattice_by_increasing_angle() {
        let turn = |k: usize| (k as f64 * GOLDEN_ANGLE / (2.0 * PI)).fract();
        for n in 1..3000 {
            let mut sorted: Vec<usize> = (0..n).collect();
            sorted.sort_by(|&i, &j| turn(i).total_cmp(&turn(j)));
            let order = AngularOrder::new(n);
            let walked: Vec<usize> =
                std::iter::successors(Some(0usize), |&k| Some(order.after(k).0))
                    .take(n)
                    .collect();
            assert_eq!(walked, sorted, "{n} points");
        }
        let order = AngularOrder::new(2048);
        assert_eq!((order.forward, order.back), (987, 1597));
    }
    use rand::SeedableRng;

    #[test]
    fn disk_points_fill_the_disk_evenly() {
        let lamp = Lamp {
            theta: 0.6,
            phi: 1.1,
            radius: 2.0,
            distance: 10.0,
            ..Lamp::default()
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let n = 20_000;
        let l = lamp.towards_lamp();
        let mut inner = 0;
        let mut centroid = DVec3::ZERO;
        for k in 0..n {
            let (o, d) = lamp.ray(k, n, &mut rng);
            assert!((d + l).length() < 1e-12);
            let r = o - l * 10.0;
            assert!(r.dot(l).abs() < 1e-9, "point off the disk plane");
            assert!(r.length() <= 2.0 + 1e-12);
            if r.length() < 1.0 {
                inner += 1;
            }
            centroid += r;
        }
        // Equal area per point: a quarter of the points lie within half the radius.
        assert!((inner as f64 / n as f64 - 0.25).abs() < 1e-3);
        assert!((centroid / n as f64).length() < 1e-3);
    }

    #[test]
    fn spread_stays_inside_its_cone() {
        let lamp = Lamp {
            spread: 2f64.to_radians(),
            ..Lamp::default()
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let mut max_angle: f64 = 0.0;
        for k in 0..5000 {
            let (_, d) = lamp.ray(k, 5000, &mut rng);
            max_angle = max_angle.max(d.dot(-lamp.towards_lamp()).clamp(-1.0, 1.0).acos());
        }
        assert!(max_angle <= 2f64.to_radians() + 1e-12);
        assert!(max_angle > 1.9f64.to_radians());
    }

    #[test]
    fn the_spot_fits_a_field_when_its_turned_ellipse_does() {
        // The paper's x50 lamp at 75 deg lights 193 x 50 µm: it fits 205 x 164 µm along x, not
        // when the plane of incidence turns to y.
        let lamp = Lamp {
            theta: 75f64.to_radians(),
            radius: 25e-6,
            ..Lamp::default()
        };
        assert!(lamp.spot_fits(205e-6, 164e-6));
        let turned = Lamp {
            phi: 90f64.to_radians(),
            ..lamp
        };
        assert!(!turned.spot_fits(205e-6, 164e-6));
        let fitted = Lamp {
            radius: Lamp::radius_fitting(205e-6, 164e-6, lamp.theta),
            ..turned
        };
        assert!(fitted.spot_fits(205e-6, 164e-6));
    }

    #[test]
    fn spot_is_the_projected_ellipse() {
        let lamp = Lamp {
            theta: 60f64.to_radians(),
            radius: 1.0,
            ..Lamp::default()
        };
        assert_eq!(lamp.spot_semi_axes(), (1.0, 1.0 / 60f64.to_radians().cos()));
        let s = lamp.specular();
        assert!((s - DVec3::new(-(60f64.to_radians().sin()), 0.0, 0.5)).length() < 1e-12);
    }
}
