//! The options `gonio trace` and `gonio gloss` share: the lamp's direction, the ray count, the
//! angular receptor's cone, the material and the bounce loop.

use crate::optics::{ComplexIndex, Material};
use crate::trace::TraceConfig;

#[derive(Debug, Clone, clap::Args)]
pub struct GoniometerArgs {
    /// Lamp polar angle from the normal, degrees (TAPPI: 75).
    #[arg(long, default_value_t = 75.0)]
    pub theta: f64,
    /// Lamp azimuth, degrees.
    #[arg(long, default_value_t = 0.0)]
    pub phi: f64,
    /// Number of lamp rays per trace (the paper: 50 000).
    #[arg(long, default_value_t = 50_000)]
    pub rays: usize,
    /// Half-angle of the angular receptor's cone, degrees.
    #[arg(long, default_value_t = 2.0)]
    pub aperture_deg: f64,
    /// Refractive index n.
    #[arg(long, default_value_t = 1.5)]
    pub n: f64,
    /// Extinction coefficient k.
    #[arg(long, default_value_t = 0.0)]
    pub k: f64,
    /// Bounce limit: light escapes after up to this many reflections, and what would reflect once
    /// more counts as trapped (1: single scattering).
    #[arg(long, default_value_t = 100)]
    pub max_bounces: u32,
    /// Seed of the random choices.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

impl GoniometerArgs {
    /// The material of index n + ik.
    pub fn material(&self) -> anyhow::Result<Material> {
        Ok(Material::from_index(ComplexIndex::new(self.n, self.k))?)
    }

    /// The trace set-up these options give, with `material`; everything else (lamp radius and
    /// distance, receptor bins, edges, ...) at its default for the caller to set.
    pub fn config(&self, material: Material) -> TraceConfig {
        TraceConfig::goniometer(
            self.theta,
            self.phi,
            self.aperture_deg,
            self.rays,
            material,
            self.max_bounces,
            self.seed,
        )
    }
}
