//! What a trace returns: the indicatrix, gloss and the energy accounting.

use super::config::TraceConfig;
use super::receptor::{HemisphereMap, ReceptorGeometry};
use super::tally::Tally;
use serde::{Deserialize, Serialize};

/// Width of the exit lobe, from the weighted moments of the escaped directions.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct LobeStatistics {
    /// Mean in-plane exit angle t_e (degrees; the specular angle for a smooth surface).
    pub in_plane_mean_deg: f64,
    /// Standard deviation of the in-plane exit angle (degrees).
    pub in_plane_std_deg: f64,
    /// Standard deviation of the out-of-plane exit angle (degrees).
    pub out_of_plane_std_deg: f64,
}

/// Result of a trace; energies are fractions of the incident energy (one unit per lamp ray).
///
/// Accounting: `specular_reflectance + diffuse + lost_side + trapped + through_holes + absorbed = 1`
/// up to the (unbiased) Russian-roulette noise; with a perfect mirror `absorbed = diffuse = 0`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TraceResult {
    /// Rays traced so far.
    pub rays: u64,
    /// Rays asked for.
    pub requested_rays: u64,
    /// False for a progress snapshot.
    pub complete: bool,
    /// Energy leaving the surface upwards (specular paths plus the diffuse bulk term).
    pub reflectance: f64,
    /// Energy leaving by surface reflection only.
    pub specular_reflectance: f64,
    /// Energy returned by the Lambertian bulk term.
    pub diffuse: f64,
    /// Energy leaving the footprint downwards (including lamp rays that missed the map).
    pub lost_side: f64,
    /// Energy that would have reflected once more than the bounce limit allows.
    pub trapped: f64,
    /// Energy fallen through masked points.
    pub through_holes: f64,
    /// Energy transmitted into the paper and not returned (1 - R at each hit, times 1 - albedo).
    pub absorbed: f64,
    /// Fraction of lamp rays that never touched the map (part of `lost_side`).
    pub missed_fraction: f64,
    /// Fraction of lamp rays that started below the map's mean plane and never touched it (part
    /// of `missed_fraction`): near grazing incidence a lamp disk of radius r at distance d
    /// reaches below the plane when r > d cot(theta).
    #[serde(default)]
    pub below_plane_fraction: f64,
    pub roulette_killed: u64,
    /// Mean number of bounces of the escaped light (energy-weighted).
    pub mean_bounces: f64,
    /// Escaped energy after exactly 1, 2, 3... bounces (index 0 = single scattering).
    pub bounce_fractions: Vec<f64>,
    /// Number of rays by the number of bounces they made (index = bounces).
    pub bounce_histogram: Vec<u64>,
    /// Viewing angles t of the indicatrix, degrees.
    pub view_angles_deg: Vec<f64>,
    /// I(t): fraction of the incident energy inside the receptor cone around V(t).
    pub indicatrix: Vec<f64>,
    /// The part of I(t) carried by rays that left after one bounce.
    pub single_scatter_indicatrix: Vec<f64>,
    /// The disk receptor's signal at each viewing angle (when a disk receptor is set).
    pub disk_indicatrix: Option<Vec<f64>>,
    /// Angular gloss I(theta): the fraction scattered into theta +- aperture.
    pub gloss: f64,
    /// Monte-Carlo standard error of `gloss`: sqrt((mean of w² - gloss²) / (N - 1)) over the N lamp
    /// rays, w the weight a ray brings into the gloss cone (0 for most). Exact for independent lamp
    /// points (random sampling); the Fibonacci lattice and stratified jitter spread the points more
    /// evenly, so their real error is at most this.
    pub gloss_standard_error: f64,
    /// Fraction collected by the disk receptor at its position (when set).
    pub receptor: Option<f64>,
    pub hemisphere: Option<HemisphereMap>,
    pub lobe: LobeStatistics,
    pub theta_deg: f64,
    pub aperture_deg: f64,
    /// Tracing time (excludes building the heightfield), seconds.
    pub elapsed_s: f64,
    pub rays_per_second: f64,
}

impl TraceResult {
    /// Pairs (t_deg, I(t)).
    pub fn indicatrix_points(&self) -> Vec<[f64; 2]> {
        self.view_angles_deg
            .iter()
            .zip(&self.indicatrix)
            .map(|(&t, &v)| [t, v])
            .collect()
    }
    /// Pairs (t_deg, single-scatter I(t)).
    pub fn single_scatter_points(&self) -> Vec<[f64; 2]> {
        self.view_angles_deg
            .iter()
            .zip(&self.single_scatter_indicatrix)
            .map(|(&t, &v)| [t, v])
            .collect()
    }
    /// Total of the energy accounting (1 up to roulette noise).
    pub fn energy_total(&self) -> f64 {
        self.specular_reflectance
            + self.diffuse
            + self.lost_side
            + self.trapped
            + self.through_holes
            + self.absorbed
    }
}

impl TraceResult {
    /// The result of the rays in `tally`, traced for `config` into `geometry` in `elapsed_s`
    /// seconds: the tally's weights as fractions of its ray count, with the Lambertian bulk term
    /// added to the indicatrix, the gloss and the hemisphere map. `complete` is false for a
    /// progress snapshot.
    pub(crate) fn from_tally(
        tally: &Tally,
        config: &TraceConfig,
        geometry: &ReceptorGeometry,
        elapsed_s: f64,
        complete: bool,
    ) -> Self {
        let n = tally.rays.max(1) as f64;
        let scale = |v: &[f64]| v.iter().map(|x| x / n).collect::<Vec<f64>>();
        // Lambertian bulk term: the fraction of a cosine emitter inside a cone of half-angle a around
        // a direction at polar angle t is cos(t) sin^2(a) (cone above the horizon).
        let sin2_a = config.receptor.aperture.sin().powi(2);
        let diffuse = tally.diffuse / n;
        let lambert = |t: f64| diffuse * t.cos().max(0.0) * sin2_a;
        // The disk receptor sees it through the cone its rim makes at c: sin^2 = r^2 / (r^2 + d^2)
        // (the bulk term is emitted from c; docs/physics.md, "The Lambertian bulk term").
        let disk_lambert = |cos_t: f64| {
            geometry.disk.map_or(0.0, |d| {
                let r2 = d.radius * d.radius;
                diffuse * cos_t.max(0.0) * r2 / (r2 + d.distance * d.distance)
            })
        };
        // The tally's cone arrays end in padding slots (see ReceptorGeometry::cone_start).
        let views = geometry.view_angles.len();
        let (all, single): (Vec<f64>, Vec<f64>) =
            tally.cones[..views].iter().map(|c| (c[0], c[1])).unzip();
        let mut indicatrix = scale(&all);
        for (value, &t) in indicatrix.iter_mut().zip(&geometry.view_angles) {
            *value += lambert(t);
        }
        let mut bounce_fractions = scale(&tally.escaped_by_bounces);
        while bounce_fractions.len() > 1 && bounce_fractions.last() == Some(&0.0) {
            bounce_fractions.pop();
        }
        let mut bounce_histogram = tally.bounce_histogram.clone();
        while bounce_histogram.len() > 1 && bounce_histogram.last() == Some(&0) {
            bounce_histogram.pop();
        }
        let lobe = if tally.lobe[0] > 0.0 {
            let w = tally.lobe[0];
            let mean_t = tally.lobe[1] / w;
            let mean_psi = tally.lobe[3] / w;
            LobeStatistics {
                in_plane_mean_deg: (geometry.theta + mean_t).to_degrees(),
                in_plane_std_deg: (tally.lobe[2] / w - mean_t * mean_t)
                    .max(0.0)
                    .sqrt()
                    .to_degrees(),
                out_of_plane_std_deg: (tally.lobe[4] / w - mean_psi * mean_psi)
                    .max(0.0)
                    .sqrt()
                    .to_degrees(),
            }
        } else {
            LobeStatistics::default()
        };
        let hemisphere = geometry.hemisphere.map(|bins| {
            let mut energy = scale(&tally.hemisphere);
            if diffuse > 0.0 {
                for band in 0..bins.polar_bins {
                    let mu_hi = 1.0 - band as f64 / bins.polar_bins as f64;
                    let mu_lo = 1.0 - (band + 1) as f64 / bins.polar_bins as f64;
                    let share = (mu_hi * mu_hi - mu_lo * mu_lo) / bins.azimuth_bins as f64;
                    for s in 0..bins.azimuth_bins {
                        energy[band * bins.azimuth_bins + s] += diffuse * share;
                    }
                }
            }
            HemisphereMap { bins, energy }
        });
        let disk = geometry.disk.is_some();
        TraceResult {
            rays: tally.rays,
            requested_rays: config.rays as u64,
            complete,
            reflectance: tally.escaped / n + diffuse,
            specular_reflectance: tally.escaped / n,
            diffuse,
            lost_side: tally.lost_side / n,
            trapped: tally.trapped / n,
            through_holes: tally.through_holes / n,
            absorbed: tally.absorbed / n,
            missed_fraction: tally.missed as f64 / n,
            below_plane_fraction: tally.below_plane as f64 / n,
            roulette_killed: tally.roulette_killed,
            mean_bounces: if tally.escaped > 0.0 {
                tally.bounce_weighted / tally.escaped
            } else {
                0.0
            },
            bounce_fractions,
            bounce_histogram,
            view_angles_deg: geometry
                .view_angles
                .iter()
                .map(|t| t.to_degrees())
                .collect(),
            indicatrix,
            single_scatter_indicatrix: scale(&single),
            disk_indicatrix: disk.then(|| {
                let mut values = scale(&tally.disk_indicatrix);
                for (value, &t) in values.iter_mut().zip(&geometry.view_angles) {
                    *value += disk_lambert(t.cos());
                }
                values
            }),
            gloss: tally.gloss / n + lambert(geometry.theta),
            gloss_standard_error: if tally.rays > 1 {
                let mean = tally.gloss / n;
                ((tally.gloss_squares / n - mean * mean).max(0.0) / (n - 1.0)).sqrt()
            } else {
                f64::NAN
            },
            receptor: disk.then(|| tally.disk_signal / n + disk_lambert(geometry.disk_view.z)),
            hemisphere,
            lobe,
            theta_deg: config.lamp.theta.to_degrees(),
            aperture_deg: config.receptor.aperture.to_degrees(),
            elapsed_s,
            rays_per_second: if elapsed_s > 0.0 {
                tally.rays as f64 / elapsed_s
            } else {
                0.0
            },
        }
    }
}
