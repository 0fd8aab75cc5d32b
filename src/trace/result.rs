//! What a trace returns: the indicatrix, gloss and the energy accounting.

use super::receptor::HemisphereMap;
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceResult {
    /// Rays traced so far, and asked for.
    pub rays: u64,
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
