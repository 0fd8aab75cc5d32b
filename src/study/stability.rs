//! Where methods fail: six sweeps that push one parameter each past the limits of docs/physics.md
//! ("Where the methods fail") and record, at every point, what each method answers, how far it is
//! from the point's reference, what the validity report says of it, where the energy went and
//! whether every number is finite.
//!
//! This module is responsible for the sweeps' numbers ([`stability`]); the charts and the CSV are
//! drawn from its report by `study::stability_chart`, and the command line is `gonio stability`.
//!
//! The sweeps (their `name`s):
//!
//! * `incidence`: the lamp from 0 to 89.9 deg, dense near grazing, on Gaussian maps of Sq 1 um
//!   and Lc 10 um (Sdq 0.2, geometric optics valid at normal incidence, doubtful near grazing).
//!   Periodic edges, so the long grazing spot still lands on surface; the lamp is moved far
//!   enough that its disk clears the mean plane, and the trace's `below_plane_fraction` and
//!   warnings are reported.
//! * `rms_slope`: Sdq = 2 Sq / Lc from 0.01 to 2 at 75 deg, Gaussian fields of Lc 10 um scaled
//!   in height: the single-bounce facet model loses the light that reflects again, and its
//!   Smith shadowing is an approximation.
//! * `sigma_over_lambda`: Sq / lambda from 0.01 to 3 at 75 deg, the map scaled in all three
//!   directions (Sdq 0.1 throughout), across Eq. 3's Rayleigh limits (g = 1, g = 4) and the
//!   geometric-optics limits (Tang & Buckius sigma/lambda >= 1, Kirchhoff (k sigma cos)^2 > 10).
//!   Geometric optics has no length scale, so the tracer's answer is one trace of the map, the
//!   same at every point; what changes is the wave-optics answer.
//! * `spot_over_map`: the lamp spot's diameter along the plane of incidence over the map's side,
//!   0.1 to 10, with clipped edges (`clip`: light past the map is lost through the side) and
//!   periodic ones (`periodic`: the map tiles the plane).
//! * `masked_fraction`: 0 to 0.9 of the points masked (NaN), `scattered` single points or
//!   `clustered` blobs, and the same maps with the holes filled from their nearest valid
//!   neighbour (`scattered_filled`, `clustered_filled`; surface::fill).
//! * `map_size`: centred square crops of one map from 2 x 2 to 2048 x 2048 points (the quick
//!   preset stops at 128 x 128), each levelled, clipped edges and a lamp that fits the crop.
//!
//! The synthetic maps have 4 points per correlation length (the least that keeps the slopes,
//! docs/physics.md) and are periodic; a periodic map is lit by a spot as wide as the map, so
//! that every facet of it takes part (a collimated lamp sends each planar facet's light one way:
//! the gloss of a spot over few facets is lumpy whatever the ray count). Even so one map's gloss
//! in a 2 deg cone rests on its few facets near the specular slope, so `incidence`, `rms_slope`
//! and `sigma_over_lambda` average `maps` independent maps at each point (their standard
//! errors combined); the other sweeps study one map. A clipped map is lit by a spot that fits
//! it (a third of its side times cos theta, however long the spot grows near grazing).
//!
//! With a file, incidence, spot_over_map, masked_fraction and map_size run on the file's map
//! (clipped edges: a measured map does not tile), rms_slope scales its heights and
//! sigma_over_lambda scales it in all three directions; each sweep's `surface` says which.
//!
//! Methods at each point: the tracer's gloss I(theta) (the fraction of the incident energy inside
//! theta +- aperture) and its Monte-Carlo standard error; the single-bounce facet model at the
//! map's measured Sdq; Fresnel (a flat surface's gloss); Eq. 3, R_F exp(-g) with
//! g = (4 pi Sq cos theta / lambda)^2, only where its verdict is valid or marginal (g <= 4 and
//! k tau not far off: beyond it the coherent term is negligible and Eq. 3 says nothing); and the
//! Kirchhoff split R_F exp(-g) + (1 - exp(-g)) * tracer, the coherent part from Eq. 3 and the
//! incoherent part from the tracer.
//!
//! The reference of a point (`reference`, described per sweep): in geometric optics, the tracer
//! itself (the facet model's and Fresnel's errors are against it, the tracer's own error is its
//! relative standard error); for `sigma_over_lambda`, the Kirchhoff split (the wave-optics answer
//! that tends to Eq. 3 for g << 1 and to the tracer for g >> 1); for `spot_over_map`, the
//! periodic trace at the same spot (the surface continued); for `masked_fraction`, the map
//! without holes; for `map_size`, the largest map. Errors are |value - reference| / reference;
//! `errors.tracer` is the tracer's bias against a reference that is not itself.
//!
//! Values that do not exist are `None` (null in JSON), never NaN: a non-finite number is dropped
//! and the point's `all_finite` set to false. A point that cannot be computed (a map without a
//! surface) holds the error's message in `error`. Everything depends on the seed and the options,
//! not on the threads.

use super::speed_accuracy::Machine;
use super::StudyError;
use crate::optics::{
    facet_indicatrix, validity_report, Material, Polarisation, ValidityLevel, Verdict,
};
use crate::surface::synthesis::{gaussian, GaussianSpec};
use crate::surface::{FillMethod, HeightMap};
use crate::trace::warnings::trace_warnings;
use crate::trace::{trace, EdgeMode, Heightfield, Lamp, Receptor, TraceConfig, TraceResult};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::Serialize;
use std::time::Instant;

/// The sweeps, in the order they run.
pub const SWEEP_NAMES: [&str; 6] = [
    "incidence",
    "rms_slope",
    "sigma_over_lambda",
    "spot_over_map",
    "masked_fraction",
    "map_size",
];

/// Incidence angles of the `incidence` sweep, degrees: dense near grazing.
pub const INCIDENCE_DEG: [f64; 13] = [
    0.0, 15.0, 30.0, 45.0, 60.0, 70.0, 75.0, 80.0, 85.0, 88.0, 89.0, 89.5, 89.9,
];
/// Total rms slopes (Sdq) of the `rms_slope` sweep.
pub const RMS_SLOPES: [f64; 11] = [0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0];
/// Sq / lambda of the `sigma_over_lambda` sweep (no point sits on a limit, so that rounding
/// cannot move a verdict).
pub const SIGMA_OVER_LAMBDA: [f64; 13] = [
    0.01, 0.03, 0.1, 0.2, 0.3, 0.45, 0.6, 0.8, 1.2, 1.6, 2.0, 2.5, 3.0,
];
/// Spot diameter / map side of the `spot_over_map` sweep.
pub const SPOT_OVER_MAP: [f64; 12] = [0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 5.0, 7.0, 10.0];
/// Masked fractions of the `masked_fraction` sweep.
pub const MASKED_FRACTIONS: [f64; 8] = [0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9];
/// Map sides of the `map_size` sweep (points), up to the options' largest.
pub const MAP_SIZES: [usize; 13] = [2, 3, 4, 6, 8, 16, 32, 64, 128, 256, 512, 1024, 2048];

/// The synthetic maps' rms height (incidence, spot, masks, sizes), metres.
const SYNTHETIC_SQ_M: f64 = 1e-6;
/// The synthetic maps' correlation length, metres.
const SYNTHETIC_LC_M: f64 = 10e-6;
/// Points per correlation length of the synthetic maps.
const POINTS_PER_LC: f64 = 4.0;
/// Incidence of every sweep but `incidence`: TAPPI T480's 75 deg.
const SWEEP_THETA_DEG: f64 = 75.0;
/// Sdq of the `sigma_over_lambda` maps (tau = 2 Sq / Sdq).
const SIGMA_SWEEP_SDQ: f64 = 0.1;

/// What [`stability`] runs.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityOptions {
    /// Lamp rays per traced point.
    pub rays: usize,
    /// Seed of the maps, the masks and the traces.
    pub seed: u64,
    /// Points per side of the synthetic maps (every sweep but `map_size`).
    pub map_points: usize,
    /// Independent synthetic maps averaged at each point of `incidence`, `rms_slope` and
    /// `sigma_over_lambda`: one map's gloss in a narrow cone depends on its few facets near the
    /// specular slope (tens of per cent on 128 x 128 points), which averaging reduces.
    pub maps: usize,
    /// The largest side of the `map_size` sweep, points.
    pub max_map_size: usize,
    /// Wavelength of Eq. 3 and of the validity limits, metres.
    pub wavelength_m: f64,
    /// Half-angle of the receptor's cone, degrees.
    pub aperture_deg: f64,
    /// Refractive index of the surface (a dielectric).
    pub n: f64,
}

impl Default for StabilityOptions {
    fn default() -> Self {
        StabilityOptions {
            rays: 400_000,
            seed: 1,
            map_points: 256,
            maps: 4,
            max_map_size: 2048,
            wavelength_m: 550e-9,
            aperture_deg: 2.0,
            n: 1.5,
        }
    }
}

impl StabilityOptions {
    /// A preset for tests and a first look: 128 x 128 maps, 50 000 rays, sizes up to 128 x 128.
    pub fn quick() -> Self {
        StabilityOptions {
            rays: 50_000,
            map_points: 128,
            max_map_size: 128,
            ..StabilityOptions::default()
        }
    }

    /// Refuses settings that cannot give a sweep.
    pub fn validate(&self) -> Result<(), StudyError> {
        let bad = |message: String| Err(StudyError::InvalidParameter(message));
        if !(100..=100_000_000).contains(&self.rays) {
            return bad(format!(
                "rays per point must be between 100 and 100000000, not {}",
                self.rays
            ));
        }
        if !(16..=1024).contains(&self.map_points) {
            return bad(format!(
                "the synthetic maps' side must be between 16 and 1024 points, not {}",
                self.map_points
            ));
        }
        if !(1..=16).contains(&self.maps) {
            return bad(format!(
                "maps per point must be between 1 and 16, not {}",
                self.maps
            ));
        }
        if !(2..=4096).contains(&self.max_map_size) {
            return bad(format!(
                "the largest map size must be between 2 and 4096 points, not {}",
                self.max_map_size
            ));
        }
        if !(self.wavelength_m.is_finite() && (1e-9..=1e-3).contains(&self.wavelength_m)) {
            return bad(format!(
                "the wavelength must be between 1 nm and 1 mm, not {} m",
                self.wavelength_m
            ));
        }
        if !(self.aperture_deg.is_finite() && self.aperture_deg > 0.0 && self.aperture_deg <= 45.0)
        {
            return bad(format!(
                "the aperture must be in (0, 45] degrees, not {}",
                self.aperture_deg
            ));
        }
        if !(self.n.is_finite() && self.n > 1.0 && self.n <= 10.0) {
            return bad(format!(
                "the refractive index must be in (1, 10], not {}",
                self.n
            ));
        }
        Ok(())
    }
}

/// The surface a point was computed on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointSurface {
    pub nx: usize,
    pub ny: usize,
    pub spacing_m: f64,
    /// Rms height of the valid points (the nominal Sq for a synthetic map), metres.
    pub sq_m: f64,
    /// The correlation length the validity report is judged on, metres.
    pub correlation_length_m: f64,
    /// Measured total rms slope (None when no pair of neighbours is valid).
    pub sdq: Option<f64>,
    /// Share of masked points.
    pub masked_fraction: f64,
    pub sigma_over_lambda: f64,
    /// g = (4 pi Sq cos theta / lambda)^2.
    pub rayleigh_exponent: f64,
}

/// Each method's gloss I(theta), a fraction of the incident energy.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct MethodValues {
    pub tracer: Option<f64>,
    /// The tracer's Monte-Carlo standard error (absolute).
    pub tracer_standard_error: Option<f64>,
    pub facet_model: Option<f64>,
    /// Eq. 3, only where its verdict is valid or marginal.
    pub beckmann_davies: Option<f64>,
    pub fresnel: Option<f64>,
    /// R_F exp(-g) + (1 - exp(-g)) * tracer.
    pub coherent_plus_trace: Option<f64>,
}

/// Relative errors against the point's reference.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct MethodErrors {
    /// The tracer's bias against a reference that is not the tracer itself.
    pub tracer: Option<f64>,
    /// The tracer's standard error over its gloss.
    pub tracer_relative_standard_error: Option<f64>,
    pub facet_model: Option<f64>,
    pub beckmann_davies: Option<f64>,
    pub fresnel: Option<f64>,
    pub coherent_plus_trace: Option<f64>,
}

/// The validity report's verdicts (optics::validity).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointVerdicts {
    pub geometric_tracer: Verdict,
    pub beckmann_davies: Verdict,
    pub facet_model: Verdict,
}

/// Where the trace's energy went, as fractions of the incident energy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnergyAccounting {
    pub specular_reflectance: f64,
    pub diffuse: f64,
    pub lost_side: f64,
    pub trapped: f64,
    pub through_holes: f64,
    pub absorbed: f64,
    /// Their sum: 1 up to Russian-roulette noise.
    pub total: f64,
    /// Lamp rays that never touched the map.
    pub missed_fraction: f64,
    /// Of those, the ones that started below the mean plane.
    pub below_plane_fraction: f64,
    /// Share of the escaped energy that reflected more than once.
    pub multiple_scattering_share: f64,
    pub mean_bounces: f64,
}

/// One point of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityPoint {
    /// The swept parameter's value.
    pub x: f64,
    /// Which variant of the sweep (`gaussian`, `file`, `clip`, `periodic`, `scattered`, ...).
    pub series: String,
    pub theta_deg: f64,
    pub surface: Option<PointSurface>,
    pub methods: MethodValues,
    /// The value the errors are taken against (see the sweep's `reference`).
    pub reference: Option<f64>,
    pub errors: MethodErrors,
    pub verdicts: Option<PointVerdicts>,
    pub energy: Option<EnergyAccounting>,
    /// The trace's warnings (light below the plane, past the map).
    pub warnings: Vec<String>,
    /// Why the point could not be computed.
    pub error: Option<String>,
    /// Every number of the point was finite (none had to be dropped).
    pub all_finite: bool,
}

/// One sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sweep {
    pub name: String,
    /// What x is, in words.
    pub parameter: String,
    /// The map(s) it runs on, in words (synthetic, the file's, scaled...).
    pub surface: String,
    /// What the errors are taken against.
    pub reference: String,
    pub points: Vec<StabilityPoint>,
    /// What the sweep shows, in a sentence, from its own numbers.
    pub summary: String,
    pub elapsed_s: f64,
}

/// Every sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityReport {
    /// The file the sweeps ran on, when one was given.
    pub file: Option<String>,
    pub rays: usize,
    pub seed: u64,
    pub wavelength_m: f64,
    pub aperture_deg: f64,
    pub n: f64,
    pub sweeps: Vec<Sweep>,
    pub machine: Machine,
    pub elapsed_s: f64,
}

/// The number of points [`stability`] computes (for a progress bar).
pub fn planned_points(options: &StabilityOptions, file: Option<&HeightMap>) -> usize {
    INCIDENCE_DEG.len()
        + RMS_SLOPES.len()
        + SIGMA_OVER_LAMBDA.len()
        + 2 * SPOT_OVER_MAP.len()
        + 4 * MASKED_FRACTIONS.len()
        + map_sizes(options, file).len()
}

/// The sides of the `map_size` sweep: up to the options' largest, and the file's smaller side.
fn map_sizes(options: &StabilityOptions, file: Option<&HeightMap>) -> Vec<usize> {
    let limit = file
        .map(|map| map.nx().min(map.ny()))
        .unwrap_or(usize::MAX)
        .min(options.max_map_size);
    let mut sizes: Vec<usize> = MAP_SIZES.iter().copied().filter(|&n| n <= limit).collect();
    if sizes.last() != Some(&limit) && limit >= 2 {
        sizes.push(limit);
    }
    sizes
}

/// A map the sweeps can run on: a levelled file (`name`) or nothing (synthetic maps).
pub struct StabilityInput<'a> {
    pub map: &'a HeightMap,
    pub name: String,
}

/// Runs the six sweeps. `on_point` is called after each point with the number done (see
/// [`planned_points`]); when it returns false the run stops after the sweep under way with
/// [`StudyError::Cancelled`].
pub fn stability(
    input: Option<&StabilityInput<'_>>,
    options: &StabilityOptions,
    on_point: &mut dyn FnMut(usize) -> bool,
) -> Result<StabilityReport, StudyError> {
    options.validate()?;
    let started = Instant::now();
    let material = Material::dielectric(options.n)
        .map_err(|e| StudyError::InvalidParameter(format!("the material: {e}")))?;
    let mut runner = Runner {
        options,
        material,
        done: 0,
        cancelled: false,
        on_point,
    };
    let file = input.map(|i| i.map);
    if let Some(map) = file {
        if map.nx() < 2 || map.ny() < 2 || map.valid_count() < 4 {
            return Err(StudyError::InvalidParameter(format!(
                "the map has {} x {} points, {} of them valid: the sweeps need at least 2 x 2 \
                 points and 4 valid ones",
                map.nx(),
                map.ny(),
                map.valid_count()
            )));
        }
    }
    let mut sweeps = Vec::with_capacity(6);
    for index in 0..6 {
        let sweep = match index {
            0 => runner.incidence(input)?,
            1 => runner.rms_slope(input)?,
            2 => runner.sigma_over_lambda(input)?,
            3 => runner.spot_over_map(input)?,
            4 => runner.masked_fraction(input)?,
            _ => runner.map_size(input)?,
        };
        if runner.cancelled {
            return Err(StudyError::Cancelled);
        }
        sweeps.push(sweep);
    }
    Ok(StabilityReport {
        file: input.map(|i| i.name.clone()),
        rays: options.rays,
        seed: options.seed,
        wavelength_m: options.wavelength_m,
        aperture_deg: options.aperture_deg,
        n: options.n,
        sweeps,
        machine: Machine::this(),
        elapsed_s: started.elapsed().as_secs_f64(),
    })
}

/// A map with what the validity report is judged on.
struct Surface {
    map: HeightMap,
    /// Sq for the report: nominal for a synthetic map, measured for a file.
    sq_m: f64,
    /// The correlation length for the report.
    tau_m: f64,
}

/// One point to compute.
struct Case<'a> {
    x: f64,
    series: &'static str,
    /// The map, or several independent maps of the same statistics whose answers are averaged
    /// (all of one size).
    surfaces: &'a [Surface],
    theta_deg: f64,
    edges: EdgeMode,
    /// Lamp radius; None: one whose spot fits the map.
    lamp_radius_m: Option<f64>,
}

/// Runs the sweeps' points and counts them.
struct Runner<'o, 'c> {
    options: &'o StabilityOptions,
    material: Material,
    done: usize,
    /// Set once `on_point` has asked to stop.
    cancelled: bool,
    on_point: &'c mut dyn FnMut(usize) -> bool,
}

impl Runner<'_, '_> {
    fn tick(&mut self) {
        self.done += 1;
        if !(self.on_point)(self.done) {
            self.cancelled = true;
        }
    }

    /// The synthetic Gaussian map of `points` x `points` with correlation length `lc_m`, rms
    /// height `sq_m` and the spacing that puts [`POINTS_PER_LC`] points in a correlation length.
    fn gaussian_map(
        &self,
        points: usize,
        sq_m: f64,
        lc_m: f64,
        seed_offset: u64,
    ) -> Result<HeightMap, StudyError> {
        Ok(gaussian(&GaussianSpec {
            nx: points,
            ny: points,
            dx: lc_m / POINTS_PER_LC,
            sq_m,
            lc_x_m: lc_m,
            lc_y_m: lc_m,
            seed: self.options.seed.wrapping_add(seed_offset),
        })?)
    }

    /// The base map of the geometric sweeps: the file's (clipped edges, measured Sq and Lc) or
    /// the synthetic Gaussian (periodic edges, nominal Sq and Lc).
    fn base(
        &self,
        input: Option<&StabilityInput<'_>>,
        seed_offset: u64,
    ) -> Result<(Surface, EdgeMode, &'static str, String), StudyError> {
        match input {
            Some(input) => {
                let surface = measured_surface(input.map.clone())?;
                let words = format!(
                    "{} ({} x {} points, Sq {:.3} um, Lc {:.3} um), clipped edges",
                    input.name,
                    input.map.nx(),
                    input.map.ny(),
                    surface.sq_m * 1e6,
                    surface.tau_m * 1e6
                );
                Ok((surface, EdgeMode::Clip, "file", words))
            }
            None => {
                let points = self.options.map_points;
                let map = self.gaussian_map(points, SYNTHETIC_SQ_M, SYNTHETIC_LC_M, seed_offset)?;
                let words = format!(
                    "synthetic Gaussian, {points} x {points} points, Sq 1 um, Lc 10 um \
                     (Sdq 0.2), periodic edges"
                );
                Ok((
                    Surface {
                        map,
                        sq_m: SYNTHETIC_SQ_M,
                        tau_m: SYNTHETIC_LC_M,
                    },
                    EdgeMode::Periodic,
                    "gaussian",
                    words,
                ))
            }
        }
    }

    /// The maps a synthetic point averages over: `maps` independent Gaussian fields of Sq
    /// `sq_m` and correlation length `lc_m` (seeds `seed_offset`, + 1000, ...), or the file's map
    /// transformed by `transform`.
    fn ensemble(
        &self,
        input: Option<&StabilityInput<'_>>,
        seed_offset: u64,
        sq_m: f64,
        lc_m: f64,
        transform: &dyn Fn(Surface) -> Result<Surface, StudyError>,
    ) -> Result<Vec<Surface>, StudyError> {
        match input {
            Some(input) => Ok(vec![transform(measured_surface(input.map.clone())?)?]),
            None => (0..self.options.maps as u64)
                .map(|k| {
                    let map = self.gaussian_map(
                        self.options.map_points,
                        sq_m,
                        lc_m,
                        seed_offset + 1000 * k,
                    )?;
                    Ok(Surface {
                        map,
                        sq_m,
                        tau_m: lc_m,
                    })
                })
                .collect(),
        }
    }

    /// Words for the synthetic ensemble.
    fn ensemble_words(&self, what: &str) -> String {
        let (points, maps) = (self.options.map_points, self.options.maps);
        format!(
            "{maps} synthetic Gaussian map{} of {points} x {points} points ({what}), averaged at \
             each point, periodic edges",
            if maps == 1 { "" } else { "s" }
        )
    }

    fn incidence(&mut self, input: Option<&StabilityInput<'_>>) -> Result<Sweep, StudyError> {
        let started = Instant::now();
        let surfaces = self.ensemble(input, 0, SYNTHETIC_SQ_M, SYNTHETIC_LC_M, &Ok)?;
        let (edges, series, words) = match input {
            Some(input) => (
                EdgeMode::Clip,
                "file",
                format!(
                    "{} (Sq {:.3} um, Lc {:.3} um), clipped edges",
                    input.name,
                    surfaces[0].sq_m * 1e6,
                    surfaces[0].tau_m * 1e6
                ),
            ),
            None => (
                EdgeMode::Periodic,
                "gaussian",
                self.ensemble_words("Sq 1 um, Lc 10 um, Sdq 0.2"),
            ),
        };
        let mut points = Vec::new();
        for &theta_deg in &INCIDENCE_DEG {
            let case = Case {
                x: theta_deg,
                series,
                surfaces: &surfaces,
                theta_deg,
                edges,
                lamp_radius_m: None,
            };
            points.push(self.point(&case));
        }
        tracer_is_reference(&mut points);
        let summary = summary_incidence(&points);
        Ok(Sweep {
            name: "incidence".into(),
            parameter: "lamp polar angle theta, degrees".into(),
            surface: words,
            reference: "the tracer (its own error is its standard error)".into(),
            points,
            summary,
            elapsed_s: started.elapsed().as_secs_f64(),
        })
    }

    fn rms_slope(&mut self, input: Option<&StabilityInput<'_>>) -> Result<Sweep, StudyError> {
        let started = Instant::now();
        // Fields of unit slope (Sdq = 2 Sq / Lc: Sq = Lc / 2), scaled in height: the points
        // differ in slope only. A file's heights are divided by its measured Sdq.
        let unit_sq = SYNTHETIC_LC_M / 2.0;
        let to_unit = |surface: Surface| -> Result<Surface, StudyError> {
            let sdq = crate::roughness::slopes(&surface.map)?.sdq;
            if !(sdq.is_finite() && sdq > 0.0) {
                return Err(StudyError::InvalidParameter(
                    "the map has no slope to scale (Sdq = 0)".into(),
                ));
            }
            Ok(Surface {
                map: surface.map.scaled_heights(1.0 / sdq),
                sq_m: surface.sq_m / sdq,
                tau_m: surface.tau_m,
            })
        };
        let units = self.ensemble(input, 1, unit_sq, SYNTHETIC_LC_M, &to_unit)?;
        let (series, edges, words) = match input {
            Some(input) => (
                "file",
                EdgeMode::Clip,
                format!(
                    "{}, heights scaled so that its measured Sdq is x, clipped edges",
                    input.name
                ),
            ),
            None => (
                "gaussian",
                EdgeMode::Periodic,
                self.ensemble_words("Lc 10 um, Sq = x Lc / 2"),
            ),
        };
        let mut points = Vec::new();
        for &slope in &RMS_SLOPES {
            let surfaces: Vec<Surface> = units
                .iter()
                .map(|unit| Surface {
                    map: unit.map.scaled_heights(slope),
                    sq_m: unit.sq_m * slope,
                    tau_m: unit.tau_m,
                })
                .collect();
            let case = Case {
                x: slope,
                series,
                surfaces: &surfaces,
                theta_deg: SWEEP_THETA_DEG,
                edges,
                lamp_radius_m: None,
            };
            points.push(self.point(&case));
        }
        tracer_is_reference(&mut points);
        let summary = summary_rms_slope(&points);
        Ok(Sweep {
            name: "rms_slope".into(),
            parameter: "total rms slope Sdq (nominal 2 Sq / Lc)".into(),
            surface: words,
            reference: "the tracer (its own error is its standard error)".into(),
            points,
            summary,
            elapsed_s: started.elapsed().as_secs_f64(),
        })
    }

    fn sigma_over_lambda(
        &mut self,
        input: Option<&StabilityInput<'_>>,
    ) -> Result<Sweep, StudyError> {
        let started = Instant::now();
        let lambda = self.options.wavelength_m;
        // Fields at Sq = 1 m; each point scales them in all three directions by x lambda. A
        // file is first scaled to Sq = 1 m.
        let tau = 2.0 / SIGMA_SWEEP_SDQ;
        let to_unit = |surface: Surface| -> Result<Surface, StudyError> {
            let scale = 1.0 / surface.sq_m;
            Ok(Surface {
                map: scaled_map(&surface.map, scale)?,
                sq_m: 1.0,
                tau_m: surface.tau_m * scale,
            })
        };
        let units = self.ensemble(input, 2, 1.0, tau, &to_unit)?;
        let (series, edges, words) = match input {
            Some(input) => (
                "file",
                EdgeMode::Clip,
                format!(
                    "{}, scaled in x, y and z so that Sq = x lambda (its slopes unchanged), \
                     clipped edges",
                    input.name
                ),
            ),
            None => (
                "gaussian",
                EdgeMode::Periodic,
                self.ensemble_words("Sq = x lambda, Lc = 20 Sq, Sdq 0.1"),
            ),
        };
        let scaled = |ratio: f64| -> Result<Vec<Surface>, StudyError> {
            let scale = ratio * lambda;
            units
                .iter()
                .map(|unit| {
                    Ok(Surface {
                        map: scaled_map(&unit.map, scale)?,
                        sq_m: unit.sq_m * scale,
                        tau_m: unit.tau_m * scale,
                    })
                })
                .collect()
        };
        // Geometric optics has no length scale: one trace of the maps at the first point's
        // scale is the tracer's answer at every point.
        let first = scaled(SIGMA_OVER_LAMBDA[0])?;
        let traced = self.traced(&Case {
            x: SIGMA_OVER_LAMBDA[0],
            series,
            surfaces: &first,
            theta_deg: SWEEP_THETA_DEG,
            edges,
            lamp_radius_m: None,
        });
        let mut points = Vec::new();
        for &ratio in &SIGMA_OVER_LAMBDA {
            let surfaces = scaled(ratio)?;
            let case = Case {
                x: ratio,
                series,
                surfaces: &surfaces,
                theta_deg: SWEEP_THETA_DEG,
                edges,
                lamp_radius_m: None,
            };
            let point = match &traced {
                Ok(traced) => self.assemble(&case, traced),
                Err(e) => failed(&case, e),
            };
            points.push(point);
            self.tick();
        }
        // The wave-optics answer is the reference: the split.
        for point in &mut points {
            let reference = point.methods.coherent_plus_trace;
            set_errors(point, reference, true);
        }
        let summary = summary_sigma(&points);
        Ok(Sweep {
            name: "sigma_over_lambda".into(),
            parameter: "rms height over wavelength, Sq / lambda".into(),
            surface: words,
            reference: "the Kirchhoff split R_F exp(-g) + (1 - exp(-g)) * tracer (coherent part \
                        from Eq. 3, incoherent part from the tracer)"
                .into(),
            points,
            summary,
            elapsed_s: started.elapsed().as_secs_f64(),
        })
    }

    fn spot_over_map(&mut self, input: Option<&StabilityInput<'_>>) -> Result<Sweep, StudyError> {
        let started = Instant::now();
        let (surface, _, _, words) = self.base(input, 3)?;
        let side = surface.map.width().min(surface.map.height());
        let theta = SWEEP_THETA_DEG.to_radians();
        let mut points = Vec::new();
        for (series, edges) in [("clip", EdgeMode::Clip), ("periodic", EdgeMode::Periodic)] {
            for &ratio in &SPOT_OVER_MAP {
                // The spot's long axis, along the plane of incidence, is 2 r / cos theta.
                let radius = ratio * side * theta.cos() / 2.0;
                let case = Case {
                    x: ratio,
                    series,
                    surfaces: std::slice::from_ref(&surface),
                    theta_deg: SWEEP_THETA_DEG,
                    edges,
                    lamp_radius_m: Some(radius),
                };
                points.push(self.point(&case));
            }
        }
        // The reference is the periodic trace at the same spot.
        let periodic: Vec<Option<f64>> = points
            .iter()
            .filter(|p| p.series == "periodic")
            .map(|p| p.methods.tracer)
            .collect();
        let count = SPOT_OVER_MAP.len();
        for (k, point) in points.iter_mut().enumerate() {
            let reference = periodic[k % count];
            let is_itself = point.series == "periodic";
            set_errors(point, reference, !is_itself);
        }
        let summary = summary_spot(&points);
        Ok(Sweep {
            name: "spot_over_map".into(),
            parameter: "lamp spot diameter along the plane of incidence / map side".into(),
            surface: words
                .replace(", periodic edges", "")
                .replace(", clipped edges", "")
                + ", clipped (clip) and periodic (periodic) edges",
            reference: "the periodic-edge trace at the same spot (the surface continued)".into(),
            points,
            summary,
            elapsed_s: started.elapsed().as_secs_f64(),
        })
    }

    fn masked_fraction(&mut self, input: Option<&StabilityInput<'_>>) -> Result<Sweep, StudyError> {
        let started = Instant::now();
        let (surface, edges, _, words) = self.base(input, 4)?;
        let mut points = Vec::new();
        for clustered in [false, true] {
            for filled in [false, true] {
                let series = match (clustered, filled) {
                    (false, false) => "scattered",
                    (false, true) => "scattered_filled",
                    (true, false) => "clustered",
                    (true, true) => "clustered_filled",
                };
                for (k, &fraction) in MASKED_FRACTIONS.iter().enumerate() {
                    let seed = self.options.seed.wrapping_add(100 + k as u64);
                    let masked = mask(&surface.map, fraction, clustered, seed);
                    let map = if filled {
                        masked.filled(FillMethod::Nearest)
                    } else {
                        Ok(masked)
                    };
                    let point = match map {
                        Ok(map) => {
                            let holed = Surface {
                                map,
                                sq_m: surface.sq_m,
                                tau_m: surface.tau_m,
                            };
                            let case = Case {
                                x: fraction,
                                series,
                                surfaces: std::slice::from_ref(&holed),
                                theta_deg: SWEEP_THETA_DEG,
                                edges,
                                lamp_radius_m: None,
                            };
                            self.point(&case)
                        }
                        Err(e) => {
                            self.tick();
                            let case = Case {
                                x: fraction,
                                series,
                                surfaces: std::slice::from_ref(&surface),
                                theta_deg: SWEEP_THETA_DEG,
                                edges,
                                lamp_radius_m: None,
                            };
                            failed(&case, &StudyError::from(e))
                        }
                    };
                    points.push(point);
                }
            }
        }
        // The reference is the map without holes (x = 0, each series' first point).
        let count = MASKED_FRACTIONS.len();
        let firsts: Vec<Option<f64>> = points
            .chunks(count)
            .map(|chunk| chunk[0].methods.tracer)
            .collect();
        for (k, point) in points.iter_mut().enumerate() {
            set_errors(point, firsts[k / count], k % count != 0);
        }
        let summary = summary_masked(&points);
        Ok(Sweep {
            name: "masked_fraction".into(),
            parameter: "share of the map's points masked (NaN)".into(),
            surface: words
                + "; holes as single points (scattered) or blobs (clustered), and filled from \
                   the nearest valid point (_filled)",
            reference: "the same map without holes (x = 0)".into(),
            points,
            summary,
            elapsed_s: started.elapsed().as_secs_f64(),
        })
    }

    fn map_size(&mut self, input: Option<&StabilityInput<'_>>) -> Result<Sweep, StudyError> {
        let started = Instant::now();
        let sizes = map_sizes(self.options, input.map(|i| i.map));
        let largest = sizes.last().copied().unwrap_or(2);
        let (base, series, words) = match input {
            Some(input) => {
                let lc = measured_surface(input.map.clone())?.tau_m;
                (
                    Surface {
                        map: input.map.clone(),
                        sq_m: 0.0,
                        tau_m: lc,
                    },
                    "file",
                    format!(
                        "centred square crops of {}, each levelled, clipped edges",
                        input.name
                    ),
                )
            }
            None => {
                let map = self.gaussian_map(largest, SYNTHETIC_SQ_M, SYNTHETIC_LC_M, 5)?;
                (
                    Surface {
                        map,
                        sq_m: SYNTHETIC_SQ_M,
                        tau_m: SYNTHETIC_LC_M,
                    },
                    "gaussian",
                    format!(
                        "centred square crops of a synthetic Gaussian of {largest} x {largest} \
                         points (Sq 1 um, Lc 10 um, {} um spacing), each levelled, clipped \
                         edges",
                        SYNTHETIC_LC_M / POINTS_PER_LC * 1e6
                    ),
                )
            }
        };
        let mut points = Vec::new();
        for &side in &sizes {
            let i0 = (base.map.nx() - side) / 2;
            let j0 = (base.map.ny() - side) / 2;
            let cropped = base
                .map
                .crop(i0, j0, side, side)
                .and_then(|crop| crop.levelled());
            let point = match cropped {
                Ok(map) => {
                    // A crop's own Sq (levelled); the correlation length stays the map's.
                    let sq = crate::roughness::amplitude(&map)
                        .map(|a| a.sq_m)
                        .unwrap_or(0.0);
                    let surface = Surface {
                        map,
                        sq_m: sq,
                        tau_m: base.tau_m,
                    };
                    let case = Case {
                        x: side as f64,
                        series,
                        surfaces: std::slice::from_ref(&surface),
                        theta_deg: SWEEP_THETA_DEG,
                        edges: EdgeMode::Clip,
                        lamp_radius_m: None,
                    };
                    self.point(&case)
                }
                Err(e) => {
                    self.tick();
                    let case = Case {
                        x: side as f64,
                        series,
                        surfaces: std::slice::from_ref(&base),
                        theta_deg: SWEEP_THETA_DEG,
                        edges: EdgeMode::Clip,
                        lamp_radius_m: None,
                    };
                    failed(&case, &StudyError::from(e))
                }
            };
            points.push(point);
        }
        // The reference is the largest map's trace.
        let reference = points.last().and_then(|p| p.methods.tracer);
        let last = points.len().saturating_sub(1);
        for (k, point) in points.iter_mut().enumerate() {
            set_errors(point, reference, k != last);
        }
        let summary = summary_size(&points);
        Ok(Sweep {
            name: "map_size".into(),
            parameter: "map side, points (square crops)".into(),
            surface: words,
            reference: "the largest map's trace".into(),
            points,
            summary,
            elapsed_s: started.elapsed().as_secs_f64(),
        })
    }

    /// Traces and evaluates one case; a failure becomes a point with its message.
    fn point(&mut self, case: &Case<'_>) -> StabilityPoint {
        let point = match self.traced(case) {
            Ok(traced) => self.assemble(case, &traced),
            Err(e) => failed(case, &e),
        };
        self.tick();
        point
    }

    /// The trace of a case, with its warnings.
    fn traced(&self, case: &Case<'_>) -> Result<Traced, StudyError> {
        let config = self.config(case)?;
        let mut results = Vec::with_capacity(case.surfaces.len());
        let mut warnings: Vec<String> = Vec::new();
        for surface in case.surfaces {
            let field = Heightfield::new(&surface.map, case.edges)?;
            let result = trace(&field, &config)?;
            for warning in trace_warnings(&result, &config.lamp, &surface.map) {
                if !warnings.contains(&warning) {
                    warnings.push(warning);
                }
            }
            results.push(result);
        }
        Ok(Traced { results, warnings })
    }

    /// The goniometer of a case: lamp at theta, a spot that fits the map unless a radius is
    /// given, far enough that its disk clears the mean plane.
    fn config(&self, case: &Case<'_>) -> Result<TraceConfig, StudyError> {
        let theta = case.theta_deg.to_radians();
        let map = &case.surfaces[0].map;
        let (width, height) = (map.width(), map.height());
        let radius = case.lamp_radius_m.unwrap_or_else(|| match case.edges {
            // The map tiles the plane: a spot as wide as the map lights every facet of it
            // (a collimated lamp sends each facet's light one way, so the gloss of a spot over
            // few facets is lumpy, whatever the ray count), and grows long near grazing.
            EdgeMode::Periodic => width.min(height) / 2.0,
            // On a clipped map the spot must fit, however long it grows near grazing.
            EdgeMode::Clip => width.min(height) / 3.0 * theta.cos(),
        });
        // The disk clears the plane when r tan(theta) < d; twice that, and never nearer than a
        // goniometer's 1 mm.
        let distance = (2.0 * radius * theta.tan() + width.max(height)).max(1e-3);
        let config = TraceConfig {
            lamp: Lamp {
                theta,
                radius,
                distance,
                ..Lamp::default()
            },
            receptor: Receptor {
                aperture: self.options.aperture_deg.to_radians(),
                // Only the gloss is used: a coarse indicatrix.
                view_step: 5f64.to_radians(),
                hemisphere: None,
                ..Receptor::default()
            },
            rays: self.options.rays,
            material: self.material,
            edges: case.edges,
            seed: self.options.seed,
            ..TraceConfig::default()
        };
        config.validate()?;
        Ok(config)
    }

    /// Every method's value at a traced case.
    fn assemble(&self, case: &Case<'_>, traced: &Traced) -> StabilityPoint {
        let mut finite = true;
        let theta = case.theta_deg.to_radians();
        let map = &case.surfaces[0].map;
        let lambda = self.options.wavelength_m;
        // Each map's own Sdq, and the facet model at it.
        let sdqs: Vec<Option<f64>> = case
            .surfaces
            .iter()
            .map(|s| crate::roughness::slopes(&s.map).ok().map(|s| s.sdq))
            .collect();
        let sdq = mean(&sdqs).and_then(|v| keep(v, &mut finite));
        let sq = case.surfaces[0].sq_m;
        let tau = case.surfaces[0].tau_m;
        let report = validity_report(sq, tau, sdq.unwrap_or(0.0), lambda, theta);
        let g = report.rayleigh_exponent;
        let fresnel = self
            .material
            .reflectance(theta.cos(), Polarisation::Unpolarised);
        let result = &average(&traced.results);
        let tracer = keep(result.gloss, &mut finite);
        let facets: Vec<Option<f64>> = sdqs
            .iter()
            .map(|sdq| match *sdq {
                Some(alpha) if alpha > 1e-9 => facet_indicatrix(
                    theta,
                    alpha,
                    &self.material,
                    self.options.aperture_deg.to_radians(),
                    &[case.theta_deg],
                )
                .first()
                .copied(),
                // A map without slopes is the mirror the facet model tends to.
                Some(_) => Some(fresnel),
                None => None,
            })
            .collect();
        let facet = mean(&facets);
        let coherent = (-g).exp();
        let eq3_applies = report.beckmann_davies.level != ValidityLevel::Invalid;
        let methods = MethodValues {
            tracer,
            tracer_standard_error: keep(result.gloss_standard_error, &mut finite),
            facet_model: facet.and_then(|v| keep(v, &mut finite)),
            beckmann_davies: if eq3_applies {
                keep(fresnel * coherent, &mut finite)
            } else {
                None
            },
            fresnel: keep(fresnel, &mut finite),
            coherent_plus_trace: tracer
                .and_then(|t| keep(coherent_plus_trace(fresnel, g, t), &mut finite)),
        };
        let escaped: f64 = result.bounce_fractions.iter().sum();
        let energy = EnergyAccounting {
            specular_reflectance: result.specular_reflectance,
            diffuse: result.diffuse,
            lost_side: result.lost_side,
            trapped: result.trapped,
            through_holes: result.through_holes,
            absorbed: result.absorbed,
            total: result.energy_total(),
            missed_fraction: result.missed_fraction,
            below_plane_fraction: result.below_plane_fraction,
            multiple_scattering_share: if escaped > 0.0 {
                1.0 - result.bounce_fractions.first().copied().unwrap_or(0.0) / escaped
            } else {
                0.0
            },
            mean_bounces: result.mean_bounces,
        };
        let energy_numbers = [
            energy.specular_reflectance,
            energy.diffuse,
            energy.lost_side,
            energy.trapped,
            energy.through_holes,
            energy.absorbed,
            energy.total,
            energy.missed_fraction,
            energy.below_plane_fraction,
            energy.multiple_scattering_share,
            energy.mean_bounces,
        ];
        finite &= energy_numbers.iter().all(|v| v.is_finite());
        let surface = PointSurface {
            nx: map.nx(),
            ny: map.ny(),
            spacing_m: map.dx(),
            sq_m: sq,
            correlation_length_m: tau,
            sdq,
            masked_fraction: 1.0 - map.valid_fraction(),
            sigma_over_lambda: report.sigma_over_lambda,
            rayleigh_exponent: g,
        };
        finite &= [
            surface.spacing_m,
            surface.sq_m,
            surface.correlation_length_m,
            surface.masked_fraction,
            surface.sigma_over_lambda,
            surface.rayleigh_exponent,
        ]
        .iter()
        .all(|v| v.is_finite());
        StabilityPoint {
            x: case.x,
            series: case.series.into(),
            theta_deg: case.theta_deg,
            surface: Some(surface),
            methods,
            reference: None,
            errors: MethodErrors::default(),
            verdicts: Some(PointVerdicts {
                geometric_tracer: report.geometric_optics_tracer,
                beckmann_davies: report.beckmann_davies,
                facet_model: report.facet_single_bounce,
            }),
            energy: Some(energy),
            warnings: traced.warnings.clone(),
            error: None,
            all_finite: finite,
        }
    }
}

/// A trace and its warnings.
struct Traced {
    /// One per map of the case.
    results: Vec<TraceResult>,
    warnings: Vec<String>,
}

/// The mean of the values that exist (None when none does).
fn mean(values: &[Option<f64>]) -> Option<f64> {
    let present: Vec<f64> = values.iter().flatten().copied().collect();
    (!present.is_empty()).then(|| present.iter().sum::<f64>() / present.len() as f64)
}

/// The traces of independent maps as one: the mean of each energy and of the gloss, whose
/// standard error is the root sum of squares over the count.
fn average(results: &[TraceResult]) -> TraceResult {
    let mut out = results[0].clone();
    let n = results.len() as f64;
    if results.len() == 1 {
        return out;
    }
    let mean_of = |f: fn(&TraceResult) -> f64| results.iter().map(f).sum::<f64>() / n;
    out.gloss = mean_of(|r| r.gloss);
    out.gloss_standard_error = (results
        .iter()
        .map(|r| r.gloss_standard_error.powi(2))
        .sum::<f64>())
    .sqrt()
        / n;
    out.reflectance = mean_of(|r| r.reflectance);
    out.specular_reflectance = mean_of(|r| r.specular_reflectance);
    out.diffuse = mean_of(|r| r.diffuse);
    out.lost_side = mean_of(|r| r.lost_side);
    out.trapped = mean_of(|r| r.trapped);
    out.through_holes = mean_of(|r| r.through_holes);
    out.absorbed = mean_of(|r| r.absorbed);
    out.missed_fraction = mean_of(|r| r.missed_fraction);
    out.below_plane_fraction = mean_of(|r| r.below_plane_fraction);
    out.mean_bounces = mean_of(|r| r.mean_bounces);
    let longest = results
        .iter()
        .map(|r| r.bounce_fractions.len())
        .max()
        .unwrap_or(0);
    out.bounce_fractions = (0..longest)
        .map(|k| {
            results
                .iter()
                .map(|r| r.bounce_fractions.get(k).copied().unwrap_or(0.0))
                .sum::<f64>()
                / n
        })
        .collect();
    out
}

/// The Kirchhoff split's gloss ([`super::model_choice::coherent_plus_trace`]).
fn coherent_plus_trace(fresnel: f64, rayleigh_exponent: f64, traced_gloss: f64) -> f64 {
    super::model_choice::coherent_plus_trace(fresnel, rayleigh_exponent, traced_gloss).gloss
}

/// A map scaled by `factor` in x, y and z (its slopes unchanged).
fn scaled_map(map: &HeightMap, factor: f64) -> Result<HeightMap, StudyError> {
    let heights = map.heights().iter().map(|h| h * factor).collect();
    Ok(HeightMap::new(
        map.nx(),
        map.ny(),
        map.dx() * factor,
        map.dy() * factor,
        heights,
    )?)
}

/// A file's map with its measured Sq and correlation length (the shortest over directions).
fn measured_surface(map: HeightMap) -> Result<Surface, StudyError> {
    let sq = crate::roughness::amplitude(&map)?.sq_m;
    let tau = crate::roughness::directional_correlation(&map)
        .map(|c| c.lc_min_m)
        .ok()
        .filter(|l| l.is_finite() && *l > 0.0)
        .unwrap_or_else(|| map.width().min(map.height()));
    Ok(Surface {
        map,
        sq_m: sq,
        tau_m: tau,
    })
}

/// `map` with `fraction` of its valid points masked, chosen from `seed`: single points
/// (`clustered` false: a seeded shuffle, exactly that many) or disks of radius 3 points around
/// seeded centres until that many are masked.
pub fn mask(map: &HeightMap, fraction: f64, clustered: bool, seed: u64) -> HeightMap {
    let mut out = map.clone();
    let (nx, ny) = (map.nx(), map.ny());
    let valid: Vec<usize> = (0..nx * ny)
        .filter(|&k| map.heights()[k].is_finite())
        .collect();
    let target =
        ((fraction.clamp(0.0, 1.0) * valid.len() as f64).round() as usize).min(valid.len());
    if target == 0 {
        return out;
    }
    let mut rng = Pcg64::seed_from_u64(seed);
    let heights = out.heights_mut();
    if clustered {
        let radius: i64 = 3;
        let mut masked = 0usize;
        // Enough disks to cover any target; each stops as soon as the target is reached.
        'disks: for _ in 0..valid.len() * 4 {
            let (ci, cj) = (
                rng.random_range(0..nx) as i64,
                rng.random_range(0..ny) as i64,
            );
            for dj in -radius..=radius {
                for di in -radius..=radius {
                    if di * di + dj * dj > radius * radius {
                        continue;
                    }
                    let (i, j) = (ci + di, cj + dj);
                    if i < 0 || j < 0 || i >= nx as i64 || j >= ny as i64 {
                        continue;
                    }
                    let k = j as usize * nx + i as usize;
                    if heights[k].is_finite() {
                        heights[k] = f64::NAN;
                        masked += 1;
                        if masked >= target {
                            break 'disks;
                        }
                    }
                }
            }
        }
    } else {
        let mut order = valid;
        order.shuffle(&mut rng);
        for &k in &order[..target] {
            heights[k] = f64::NAN;
        }
    }
    out
}

/// `value` when finite; otherwise None, and `finite` set to false.
fn keep(value: f64, finite: &mut bool) -> Option<f64> {
    if value.is_finite() {
        Some(value)
    } else {
        *finite = false;
        None
    }
}

/// |value - reference| / reference, when both exist and the reference is positive.
fn relative(value: Option<f64>, reference: Option<f64>) -> Option<f64> {
    match (value, reference) {
        (Some(v), Some(r)) if r > 0.0 => Some((v - r).abs() / r).filter(|e| e.is_finite()),
        _ => None,
    }
}

/// Sets a point's reference and its errors against it; `tracer_bias`: the reference is not the
/// tracer itself, so the tracer has an error against it.
fn set_errors(point: &mut StabilityPoint, reference: Option<f64>, tracer_bias: bool) {
    let m = &point.methods;
    point.reference = reference;
    point.errors = MethodErrors {
        tracer: if tracer_bias {
            relative(m.tracer, reference)
        } else {
            None
        },
        tracer_relative_standard_error: match (m.tracer_standard_error, m.tracer) {
            (Some(e), Some(t)) if t > 0.0 => Some(e / t),
            _ => None,
        },
        facet_model: relative(m.facet_model, reference),
        beckmann_davies: relative(m.beckmann_davies, reference),
        fresnel: relative(m.fresnel, reference),
        coherent_plus_trace: if tracer_bias {
            relative(m.coherent_plus_trace, reference)
        } else {
            None
        },
    };
}

/// In geometric optics the tracer is the reference: the facet model's and Fresnel's errors are
/// against it. Eq. 3 is a coherent wave quantity, never compared with the tracer as if it were
/// the same number (docs/physics.md): no error for it here.
fn tracer_is_reference(points: &mut [StabilityPoint]) {
    for point in points {
        let reference = point.methods.tracer;
        set_errors(point, reference, false);
        point.errors.beckmann_davies = None;
    }
}

/// The point of a case that failed, with the error's message.
fn failed(case: &Case<'_>, error: &StudyError) -> StabilityPoint {
    StabilityPoint {
        x: case.x,
        series: case.series.into(),
        theta_deg: case.theta_deg,
        surface: None,
        methods: MethodValues::default(),
        reference: None,
        errors: MethodErrors::default(),
        verdicts: None,
        energy: None,
        warnings: Vec::new(),
        error: Some(error.to_string()),
        all_finite: true,
    }
}

fn percent(value: Option<f64>) -> String {
    value
        .map(|v| format!("{:.1} %", 100.0 * v))
        .unwrap_or_else(|| "n/a".into())
}

/// The first x at which a verdict leaves `valid`, in words.
fn first_not_valid(
    points: &[StabilityPoint],
    verdict: impl Fn(&PointVerdicts) -> &Verdict,
) -> String {
    points
        .iter()
        .find(|p| p.verdicts.as_ref().is_some_and(|v| !verdict(v).valid))
        .map(|p| format!("{}", p.x))
        .unwrap_or_else(|| "nowhere".into())
}

fn summary_incidence(points: &[StabilityPoint]) -> String {
    let mean_error = |range: std::ops::RangeInclusive<f64>| {
        let errors: Vec<f64> = points
            .iter()
            .filter(|p| range.contains(&p.x))
            .filter_map(|p| p.errors.facet_model)
            .collect();
        (!errors.is_empty()).then(|| errors.iter().sum::<f64>() / errors.len() as f64)
    };
    let below = points
        .iter()
        .filter_map(|p| p.energy.as_ref().map(|e| e.below_plane_fraction))
        .fold(0.0f64, f64::max);
    format!(
        "The facet model is {} off the tracer on average from 0 to 45 deg and {} from 88 to \
         89.9 deg, where masking and light leaving near the horizon dominate; {}, while Eq. 3 \
         becomes valid again near grazing (g -> 0); at most {:.2} % of the lamp's rays start \
         below the mean plane.",
        percent(mean_error(0.0..=45.0)),
        percent(mean_error(88.0..=90.0)),
        if points
            .first()
            .and_then(|p| p.verdicts.as_ref())
            .is_some_and(|v| v.geometric_tracer.valid)
        {
            format!(
                "geometric optics stops being valid at {} deg",
                first_not_valid(points, |v| &v.geometric_tracer)
            )
        } else {
            "geometric optics is not valid at any incidence on this surface".into()
        },
        100.0 * below
    )
}

fn summary_rms_slope(points: &[StabilityPoint]) -> String {
    let first = points.first();
    let last = points.last();
    let share = |p: Option<&StabilityPoint>| {
        p.and_then(|p| p.energy.as_ref().map(|e| e.multiple_scattering_share))
    };
    format!(
        "The facet model's error against the tracer is {} at Sdq {} and {} at Sdq {} (where \
         the tracer's own standard error is {}), while the light reflected more than once grows \
         from {} to {} of the escaped energy; the facet verdict is marginal at Sdq {}.",
        percent(first.and_then(|p| p.errors.facet_model)),
        first.map(|p| p.x).unwrap_or(0.0),
        percent(last.and_then(|p| p.errors.facet_model)),
        last.map(|p| p.x).unwrap_or(0.0),
        percent(last.and_then(|p| p.errors.tracer_relative_standard_error)),
        percent(share(first)),
        percent(share(last)),
        levels_at(points, ValidityLevel::Marginal, |v| &v.facet_model),
    )
}

fn summary_sigma(points: &[StabilityPoint]) -> String {
    let eq3 = |level| levels_at(points, level, |v| &v.beckmann_davies);
    let go = |level| levels_at(points, level, |v| &v.geometric_tracer);
    format!(
        "Eq. 3 alone is valid at Sq/lambda {} (g <= 1), marginal at {} and invalid at {}; the \
         tracer's geometric optics is invalid at {}, marginal at {} and valid at {}; the \
         Kirchhoff split joins them, tending to Eq. 3 for g << 1 and to the tracer for g >> 1.",
        eq3(ValidityLevel::Valid),
        eq3(ValidityLevel::Marginal),
        eq3(ValidityLevel::Invalid),
        go(ValidityLevel::Invalid),
        go(ValidityLevel::Marginal),
        go(ValidityLevel::Valid),
    )
}

/// The x values where a verdict has `level`, as a list ("none" when nowhere).
fn levels_at(
    points: &[StabilityPoint],
    level: ValidityLevel,
    verdict: impl Fn(&PointVerdicts) -> &Verdict,
) -> String {
    let xs: Vec<String> = points
        .iter()
        .filter(|p| {
            p.verdicts
                .as_ref()
                .is_some_and(|v| verdict(v).level == level)
        })
        .map(|p| format!("{}", p.x))
        .collect();
    if xs.is_empty() {
        "none".into()
    } else {
        xs.join(", ")
    }
}

fn summary_spot(points: &[StabilityPoint]) -> String {
    let lost = |series: &str, x: f64| {
        points
            .iter()
            .find(|p| p.series == series && p.x == x)
            .and_then(|p| p.energy.as_ref().map(|e| e.lost_side))
    };
    let periodic: Vec<f64> = points
        .iter()
        .filter(|p| p.series == "periodic" && p.x >= 1.0)
        .filter_map(|p| p.methods.tracer)
        .collect();
    let spread = spread(&periodic);
    format!(
        "With clipped edges the light lost through the side grows from {} (spot 0.1 of the map) \
         to {} (1) and {} (10); periodic edges lose {} and keep the gloss within {} for spots of \
         the map's size and larger.",
        percent(lost("clip", 0.1)),
        percent(lost("clip", 1.0)),
        percent(lost("clip", 10.0)),
        percent(lost("periodic", 10.0)),
        percent(spread)
    )
}

/// (max - min) / mean of positive values.
fn spread(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    let (lo, hi) = values
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    (mean > 0.0).then(|| (hi - lo) / mean)
}

fn summary_masked(points: &[StabilityPoint]) -> String {
    let at = |series: &str, x: f64| points.iter().find(|p| p.series == series && p.x == x);
    let holes =
        |series: &str| at(series, 0.5).and_then(|p| p.energy.as_ref().map(|e| e.through_holes));
    format!(
        "At half the points masked {} (scattered) and {} (clustered) of the light falls through \
         the holes and the gloss is {} and {} off the map without holes; filled from the nearest \
         point it is {} and {} off.",
        percent(holes("scattered")),
        percent(holes("clustered")),
        percent(at("scattered", 0.5).and_then(|p| p.errors.tracer)),
        percent(at("clustered", 0.5).and_then(|p| p.errors.tracer)),
        percent(at("scattered_filled", 0.5).and_then(|p| p.errors.tracer)),
        percent(at("clustered_filled", 0.5).and_then(|p| p.errors.tracer)),
    )
}

fn summary_size(points: &[StabilityPoint]) -> String {
    let failed = points.iter().filter(|p| p.error.is_some()).count();
    // The smallest side from which every larger map is within 10 % of the largest.
    let within = points
        .iter()
        .rposition(|p| {
            p.error.is_some() || p.errors.tracer.is_some_and(|e| e >= 0.1) || {
                p.errors.tracer.is_none() && p.methods.tracer.is_none()
            }
        })
        .map_or(0, |k| k + 1);
    let within = points
        .get(within)
        .map(|p| format!("{}", p.x))
        .unwrap_or_else(|| "nowhere".into());
    format!(
        "Every map from {} to {} points a side gives finite numbers ({} with a clear error \
         instead); the gloss stays within 10 % of the largest map's from {} points a side on.",
        points.first().map(|p| p.x).unwrap_or(0.0),
        points.last().map(|p| p.x).unwrap_or(0.0),
        failed,
        within
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_split_is_fresnel_for_a_mirror_and_the_trace_for_a_rough_surface() {
        assert_eq!(coherent_plus_trace(0.25, 0.0, 0.1), 0.25);
        assert!((coherent_plus_trace(0.25, 50.0, 0.1) - 0.1).abs() < 1e-15);
        let g: f64 = 1.0;
        let expected = 0.25 * (-g).exp() + (1.0 - (-g).exp()) * 0.1;
        assert!((coherent_plus_trace(0.25, g, 0.1) - expected).abs() < 1e-15);
    }

    #[test]
    fn masks_hide_the_asked_share_reproducibly() {
        let map = HeightMap::new(40, 30, 1e-6, 1e-6, vec![0.0; 1200]).unwrap();
        for clustered in [false, true] {
            for fraction in [0.0, 0.1, 0.5, 0.9] {
                let masked = mask(&map, fraction, clustered, 7);
                let share = 1.0 - masked.valid_fraction();
                assert!((share - fraction).abs() < 1e-3, "{clustered} {fraction}");
                let again = mask(&map, fraction, clustered, 7);
                assert_eq!(masked.mask(), again.mask());
            }
        }
        // Clustered holes touch each other: most masked points have a masked neighbour.
        let masked = mask(&map, 0.1, true, 3);
        let hidden = |i: usize, j: usize| !masked.is_valid(i, j);
        let (mut holes, mut with_neighbour) = (0, 0);
        for j in 1..29 {
            for i in 1..39 {
                if hidden(i, j) {
                    holes += 1;
                    if hidden(i + 1, j) || hidden(i - 1, j) || hidden(i, j + 1) || hidden(i, j - 1)
                    {
                        with_neighbour += 1;
                    }
                }
            }
        }
        assert!(with_neighbour as f64 > 0.8 * holes as f64);
    }

    #[test]
    fn absurd_options_are_refused() {
        assert!(StabilityOptions::default().validate().is_ok());
        assert!(StabilityOptions::quick().validate().is_ok());
        let good = StabilityOptions::quick();
        for bad in [
            StabilityOptions {
                rays: 0,
                ..good.clone()
            },
            StabilityOptions {
                map_points: 4,
                ..good.clone()
            },
            StabilityOptions {
                max_map_size: 1,
                ..good.clone()
            },
            StabilityOptions {
                wavelength_m: f64::NAN,
                ..good.clone()
            },
            StabilityOptions {
                aperture_deg: 0.0,
                ..good.clone()
            },
            StabilityOptions {
                n: 1.0,
                ..good.clone()
            },
        ] {
            assert!(
                matches!(bad.validate(), Err(StudyError::InvalidParameter(_))),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn map_sizes_stop_at_the_largest_and_at_the_file() {
        let quick = StabilityOptions::quick();
        assert_eq!(
            map_sizes(&quick, None),
            vec![2, 3, 4, 6, 8, 16, 32, 64, 128]
        );
        let map = HeightMap::new(100, 50, 1e-6, 1e-6, vec![0.0; 5000]).unwrap();
        assert_eq!(
            map_sizes(&quick, Some(&map)),
            vec![2, 3, 4, 6, 8, 16, 32, 50]
        );
    }
}
