//! Everything that defines one virtual-goniometer measurement.

use super::error::TraceError;
use super::heightfield::EdgeMode;
use super::lamp::Lamp;
use super::receptor::Receptor;
use crate::optics::{Material, Polarisation};
use serde::{Deserialize, Serialize};

/// A complete trace request. Angles in radians, lengths in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TraceConfig {
    pub lamp: Lamp,
    pub receptor: Receptor,
    /// Number of lamp rays (the paper: 50 000).
    pub rays: usize,
    pub material: Material,
    pub polarisation: Polarisation,
    /// Fraction of the light entering the paper (1 - R at each hit) that the bulk sends back out as a
    /// Lambertian term. 0: surface reflection only (the paper's model).
    pub diffuse_albedo: f64,
    pub edges: EdgeMode,
    /// The most reflections a ray makes: light escapes after up to this many, and what would reflect
    /// once more counts as trapped (1 is single scattering).
    pub max_bounces: u32,
    /// Weight below which Russian roulette decides (without bias) whether a ray goes on.
    pub roulette_threshold: f64,
    /// Seed of every random choice (jitter, spread, roulette). Results depend on it and on nothing else.
    pub seed: u64,
    /// Rays in the first progress report (a report comes after each batch; cancellation is checked
    /// between batches).
    pub batch_rays: usize,
    /// When positive, later batches are sized from the measured speed to take about this many
    /// seconds each (so progress and cancellation keep a steady pace on any machine). Batching never
    /// changes the result, only how often it is reported.
    pub batch_seconds: f64,
}

impl Default for TraceConfig {
    fn default() -> Self {
        TraceConfig {
            lamp: Lamp::default(),
            receptor: Receptor::default(),
            rays: 50_000,
            material: Material::dielectric(1.5).unwrap_or(Material::perfect_mirror()),
            polarisation: Polarisation::Unpolarised,
            diffuse_albedo: 0.0,
            edges: EdgeMode::Clip,
            max_bounces: 100,
            roulette_threshold: 1e-4,
            seed: 1,
            batch_rays: 1 << 16,
            batch_seconds: 0.0,
        }
    }
}

/// The most rays a request may ask for (absurd parameters are refused, not attempted).
pub const MAX_RAYS: usize = 2_000_000_000;
/// The highest bounce limit a request may set.
pub const MAX_BOUNCES: u32 = 100_000;

fn check(ok: bool, what: impl FnOnce() -> String) -> Result<(), TraceError> {
    if ok {
        Ok(())
    } else {
        Err(TraceError::InvalidParameter(what()))
    }
}

impl TraceConfig {
    /// The goniometer's set-up as `gonio trace`, `gonio gloss` and a study manifest give it: the
    /// lamp's direction, the receptor's cone, the ray count, the material, the bounce limit and
    /// the seed; everything else (lamp radius and distance, receptor bins, edges...) at its
    /// default for the caller to set.
    #[allow(clippy::too_many_arguments)]
    pub fn goniometer(
        theta_deg: f64,
        phi_deg: f64,
        aperture_deg: f64,
        rays: usize,
        material: Material,
        max_bounces: u32,
        seed: u64,
    ) -> TraceConfig {
        TraceConfig {
            lamp: Lamp {
                theta: theta_deg.to_radians(),
                phi: phi_deg.to_radians(),
                ..Lamp::default()
            },
            receptor: Receptor {
                aperture: aperture_deg.to_radians(),
                ..Receptor::default()
            },
            rays,
            material,
            max_bounces,
            seed,
            ..TraceConfig::default()
        }
    }

    /// Checks every parameter; the tracer refuses a config that fails.
    pub fn validate(&self) -> Result<(), TraceError> {
        let lamp = &self.lamp;
        let deg = |r: f64| r.to_degrees();
        check(
            lamp.theta.is_finite() && (0.0..89.999f64.to_radians()).contains(&lamp.theta),
            || {
                format!(
                    "lamp polar angle {:.3} deg must be in [0, 89.999) deg",
                    deg(lamp.theta)
                )
            },
        )?;
        check(lamp.phi.is_finite(), || {
            "lamp azimuth must be finite".into()
        })?;
        check(lamp.radius.is_finite() && lamp.radius > 0.0, || {
            format!("lamp radius {} m must be positive", lamp.radius)
        })?;
        check(lamp.distance.is_finite() && lamp.distance > 0.0, || {
            format!("lamp distance {} m must be positive", lamp.distance)
        })?;
        check(
            lamp.spread.is_finite() && (0.0..=30f64.to_radians()).contains(&lamp.spread),
            || {
                format!(
                    "lamp spread {:.3} deg must be in [0, 30] deg",
                    deg(lamp.spread)
                )
            },
        )?;
        check((1..=MAX_RAYS).contains(&self.rays), || {
            format!("ray count {} must be between 1 and {MAX_RAYS}", self.rays)
        })?;
        check((0.0..=1.0).contains(&self.diffuse_albedo), || {
            format!("diffuse albedo {} must be in [0, 1]", self.diffuse_albedo)
        })?;
        check((1..=MAX_BOUNCES).contains(&self.max_bounces), || {
            format!(
                "bounce limit {} must be between 1 and {MAX_BOUNCES}",
                self.max_bounces
            )
        })?;
        check(
            self.roulette_threshold.is_finite() && (0.0..1.0).contains(&self.roulette_threshold),
            || "roulette threshold must be in [0, 1)".into(),
        )?;
        check(self.batch_rays > 0, || "batch size must be positive".into())?;
        check(
            self.batch_seconds.is_finite() && (0.0..=3600.0).contains(&self.batch_seconds),
            || "batch duration must be between 0 and 3600 s".into(),
        )?;
        self.receptor.validate()
    }
}
