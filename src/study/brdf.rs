//! The BRDF of a map at several lamp directions ([`trace_brdf`]): per incidence, K independent
//! jittered traces into the exit hemisphere, their mean BRDF and the standard error of that mean
//! from the spread of the K traces (docs/physics.md, "BRDF").

use crate::trace::{
    trace, BrdfIncidence, Heightfield, HemisphereBins, LampSampling, TraceConfig, TraceError,
};
use serde::Serialize;

/// Default number of independent traces per incidence.
pub const DEFAULT_BRDF_TRACES: usize = 8;

/// The BRDF at every lamp direction asked for.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BrdfTable {
    /// Lamp rays per incidence, over all its traces.
    pub rays_per_incidence: usize,
    /// Independent traces per incidence.
    pub traces: usize,
    pub bins: HemisphereBins,
    pub incidences: Vec<BrdfIncidence>,
}

/// The seed of trace `k` of an incidence traced with `seed`: far apart streams (the tracer mixes
/// the seed with each chunk's index through SplitMix64).
fn trace_seed(seed: u64, k: usize) -> u64 {
    seed.wrapping_add((k as u64).wrapping_mul(0x5851_F42D_4C95_7F2D))
}

/// An angle in degrees rounded to 1e-9 deg, so that 20 deg reads back as 20 after the trip
/// through radians.
fn degrees(radians: f64) -> f64 {
    (radians.to_degrees() * 1e9).round() / 1e9
}

/// Traces `field` once per configuration in `configs` (one per lamp direction; each config's
/// `rays` is the total for that incidence), each as `traces` (at least 2) independent traces of
/// `rays / traces` rays (rounded up) with jittered lamp points and seeds drawn from the config's
/// seed, into the config's hemisphere bins (the default bins when it has none).
/// `progress(done)` is called after each trace with the number done; returning false cancels
/// (`TraceError::Cancelled`).
pub fn trace_brdf(
    field: &Heightfield,
    configs: &[TraceConfig],
    traces: usize,
    progress: &mut dyn FnMut(usize) -> bool,
) -> Result<BrdfTable, TraceError> {
    if traces < 2 {
        return Err(TraceError::InvalidParameter(
            "a BRDF's standard error needs at least 2 traces per incidence".into(),
        ));
    }
    if configs.is_empty() {
        return Err(TraceError::InvalidParameter(
            "a BRDF needs at least one lamp direction".into(),
        ));
    }
    let bins = configs[0].receptor.hemisphere.unwrap_or_default();
    if configs
        .iter()
        .any(|c| c.receptor.hemisphere.unwrap_or_default() != bins)
    {
        return Err(TraceError::InvalidParameter(
            "every incidence of a BRDF must use the same hemisphere bins".into(),
        ));
    }
    let mut incidences = Vec::with_capacity(configs.len());
    let mut done = 0;
    let mut rays_per_incidence = 0;
    for config in configs {
        let mut one = config.clone();
        one.rays = config.rays.div_ceil(traces);
        one.lamp.sampling = LampSampling::Jittered;
        one.receptor.hemisphere = Some(bins);
        rays_per_incidence = one.rays * traces;
        let mut maps = Vec::with_capacity(traces);
        let mut reflectance = 0.0;
        for k in 0..traces {
            one.seed = trace_seed(config.seed, k);
            let result = trace(field, &one)?;
            reflectance += result.reflectance / traces as f64;
            maps.extend(result.hemisphere);
            done += 1;
            if !progress(done) {
                return Err(TraceError::Cancelled);
            }
        }
        let mut incidence = BrdfIncidence::from_independent_maps(
            &maps,
            degrees(config.lamp.theta),
            degrees(config.lamp.phi),
        )?;
        incidence.reflectance = reflectance;
        incidences.push(incidence);
    }
    Ok(BrdfTable {
        rays_per_incidence,
        traces,
        bins,
        incidences,
    })
}
