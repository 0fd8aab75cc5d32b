//! No more model than the scene needs: the gloss of one levelled map in one geometry from the
//! cheapest model that meets a requested relative precision (docs/physics.md, "Choosing the
//! model").
//!
//! [`answer_gloss`] with [`ModelChoice::Auto`] decides in this order, from facts of the map it
//! measures in one pass over its facets ([`SceneFacts`]):
//!
//! 1. **Fresnel** (no ray traced) when the map is optically flat at this incidence: flat to the
//!    wave (the Rayleigh exponent g = (4 pi Sq cos theta / lambda)^2 of Eq. 3 leaves an incoherent
//!    share 1 - exp(-g) no larger than the precision), or flat to the receptor (every facet sends
//!    the lamp's light into the cone, none shadows another, and the facets' Fresnel-weighted
//!    reflection differs from the flat value by less than half the precision).
//! 2. **The facet model** (no ray traced) only where its assumptions hold: the coherent part of
//!    Eq. 3 is negligible, the map's own facets confirm the Beckmann slope density where it matters
//!    (their unshadowed single-bounce gloss agrees with the model's within half the precision,
//!    from enough facets), Smith's masking changes the gloss by less than half the precision,
//!    multiple scattering (one minus the single-scattering albedo) misses less than a quarter of it,
//!    and the lamp's spot spans at least ten correlation lengths.
//! 3. Otherwise **the tracer**: a pilot batch with the full bounce limit, which sets the bounce
//!    limit of the later batches (no more bounces than the energy still escaping can matter:
//!    what escapes after more bounces is below a tenth of the precision), then independent batches
//!    (jittered lattice, a seed each) until three standard errors over the gloss (a 99.7 %
//!    interval) are at most the precision. Where the scene needs wave optics, the answer is the
//!    Kirchhoff split **coherent_plus_trace** ([`coherent_plus_trace`]): the coherent specular
//!    part of Eq. 3 plus the incoherent rest times the traced lobe.
//!
//! Every answer says which model it used and why ([`ModelAnswer::model_reason`]), how many rays it
//! traced, and the relative precision it reached: for a trace, three standard errors over its
//! gloss; for an analytic model, the bound its criteria guarantee.

use super::StudyError;
use crate::optics::{
    facet_indicatrix, facet_indicatrix_with_shadowing, rayleigh_exponent, single_scattering_albedo,
    Polarisation, Shadowing,
};
use crate::surface::HeightMap;
use crate::trace::{
    trace_progressive, Heightfield, LampSampling, TraceConfig, TraceError, TraceResult,
};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::sync::atomic::AtomicBool;

/// Which model answers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelChoice {
    /// The cheapest model that meets the precision (see the module documentation).
    Auto,
    /// The ray tracer with the requested rays (geometric optics, the paper's model).
    #[default]
    Trace,
    /// The single-bounce facet model at the map's rms facet slope.
    Facet,
    /// The flat surface's Fresnel reflectance.
    Fresnel,
}

impl ModelChoice {
    /// Every choice, in the order a menu lists them.
    pub const ALL: [ModelChoice; 4] = [
        ModelChoice::Trace,
        ModelChoice::Auto,
        ModelChoice::Facet,
        ModelChoice::Fresnel,
    ];

    /// The choice's name as the command line and the JSON spell it.
    pub fn name(self) -> &'static str {
        match self {
            ModelChoice::Auto => "auto",
            ModelChoice::Trace => "trace",
            ModelChoice::Facet => "facet",
            ModelChoice::Fresnel => "fresnel",
        }
    }
}

/// The model an answer came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelUsed {
    Trace,
    Facet,
    Fresnel,
    /// The coherent specular part of Eq. 3 plus the incoherent rest of the traced lobe.
    CoherentPlusTrace,
}

impl ModelUsed {
    /// The name the JSON uses.
    pub fn name(self) -> &'static str {
        match self {
            ModelUsed::Trace => "trace",
            ModelUsed::Facet => "facet",
            ModelUsed::Fresnel => "fresnel",
            ModelUsed::CoherentPlusTrace => "coherent_plus_trace",
        }
    }
}

/// What [`answer_gloss`] is asked for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ModelRequest {
    pub choice: ModelChoice,
    /// Relative precision of the gloss [`ModelChoice::Auto`] must reach.
    pub precision: f64,
    /// Wavelength of the light, metres (the paper's goniometer: 550 nm).
    pub wavelength_m: f64,
    /// The most rays [`ModelChoice::Auto`] traces before it answers with the precision it reached.
    pub max_rays: usize,
}

impl Default for ModelRequest {
    fn default() -> Self {
        ModelRequest {
            choice: ModelChoice::Trace,
            precision: 0.01,
            wavelength_m: 550e-9,
            max_rays: 16_000_000,
        }
    }
}

/// The finest precision [`ModelRequest::validate`] accepts (it would need some 10^9 rays).
pub const MIN_PRECISION: f64 = 1e-4;

impl ModelRequest {
    /// The request with this choice, everything else at its default.
    pub fn of(choice: ModelChoice) -> Self {
        ModelRequest {
            choice,
            ..ModelRequest::default()
        }
    }

    /// Refuses a precision outside [1e-4, 1], a wavelength outside 100 nm to 100 µm, and a ray
    /// budget outside 1 to [`crate::trace::MAX_RAYS`].
    pub fn validate(&self) -> Result<(), StudyError> {
        let bad = |message: String| Err(StudyError::InvalidParameter(message));
        if !(self.precision.is_finite() && (MIN_PRECISION..=1.0).contains(&self.precision)) {
            return bad(format!(
                "the precision must be a relative error between {MIN_PRECISION} and 1, not {}",
                self.precision
            ));
        }
        if !(self.wavelength_m.is_finite() && (100e-9..=100e-6).contains(&self.wavelength_m)) {
            return bad(format!(
                "the wavelength must be between 100 nm and 100 µm, not {} nm",
                self.wavelength_m * 1e9
            ));
        }
        if !(1..=crate::trace::MAX_RAYS).contains(&self.max_rays) {
            return bad(format!(
                "the ray budget must be between 1 and {}, not {}",
                crate::trace::MAX_RAYS,
                self.max_rays
            ));
        }
        Ok(())
    }
}

/// The Kirchhoff split of the gloss (docs/physics.md, "The coherent part and the traced lobe").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CoherentSplit {
    /// g = (4 pi Sq cos theta / lambda)^2.
    pub rayleigh_exponent: f64,
    /// exp(-g): the share of the reflected field that stays coherent (mirror-like).
    pub coherent_fraction: f64,
    /// R_F(theta) exp(-g) (times the share of the lamp's light landing on measured points): the
    /// coherent specular beam, all inside the receptor's cone.
    pub coherent_gloss: f64,
    /// (1 - exp(-g)) times the traced gloss: the incoherent rest.
    pub incoherent_gloss: f64,
    /// The geometric tracer's gloss the incoherent part scales.
    pub traced_gloss: f64,
    /// The sum of the two parts.
    pub gloss: f64,
}

/// The Kirchhoff split: a surface of Rayleigh exponent `rayleigh_exponent` reflects the coherent
/// part exp(-g) of the flat surface's `fresnel_reflectance` into the specular direction (Eq. 3)
/// and scatters the rest, 1 - exp(-g), into the lobe the geometric tracer computes
/// (`traced_gloss` of it inside the cone). It tends to the mirror as g -> 0 and to the tracer as
/// g grows. Assumes Gaussian heights (Eq. 3) and a lobe whose shape does not depend on g.
pub fn coherent_plus_trace(
    fresnel_reflectance: f64,
    rayleigh_exponent: f64,
    traced_gloss: f64,
) -> CoherentSplit {
    let coherent_fraction = (-rayleigh_exponent.max(0.0)).exp();
    let coherent_gloss = fresnel_reflectance * coherent_fraction;
    let incoherent_gloss = (1.0 - coherent_fraction) * traced_gloss;
    CoherentSplit {
        rayleigh_exponent,
        coherent_fraction,
        coherent_gloss,
        incoherent_gloss,
        traced_gloss,
        gloss: coherent_gloss + incoherent_gloss,
    }
}

/// What the map and geometry tell the choice, measured in one pass over the traced facets under
/// the lamp's spot (the ellipse on the mean plane; the whole map when the spot is larger and the
/// edges are periodic).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SceneFacts {
    /// Root-mean-square height of the valid points, metres.
    pub sq_m: f64,
    /// Rayleigh exponent g of Eq. 3 at the request's wavelength.
    pub rayleigh_exponent: f64,
    /// The flat surface's reflectance R_F(theta) for the set polarisation.
    pub fresnel_reflectance: f64,
    /// Root-mean-square slope of the facets (the Beckmann alpha the tracer sees).
    pub facet_rms_slope: f64,
    /// Steepest facet tilt, degrees.
    pub max_facet_tilt_deg: f64,
    /// Share of the facets that reflect the lamp's light into the receptor's cone.
    pub facets_in_cone: f64,
    /// Facets counted (two per cell with four valid corners).
    pub facets: u64,
    /// Single-bounce gloss of the map's own facets, no shadowing: each facet's lit area times its
    /// Fresnel reflectance, where it reflects into the cone.
    pub unshadowed_facet_gloss: f64,
    /// Whether some points are masked (the tracer's light falls through them).
    pub masked_points: bool,
    /// Whether the whole spot lies on the map, above its mean plane (else light misses the map, or
    /// starts below it, and only the tracer counts that).
    pub spot_on_map: bool,
}

/// Measures [`SceneFacts`] of `map` for `config`'s lamp, receptor and material.
pub fn scene_facts(map: &HeightMap, config: &TraceConfig, wavelength_m: f64) -> SceneFacts {
    facts_of(map, config, wavelength_m, true)
}

/// [`scene_facts`], the pass over the facets only when `with_facets` (else their fields are NaN:
/// the tracer asked for by name needs only the heights' Sq for its Rayleigh exponent).
fn facts_of(
    map: &HeightMap,
    config: &TraceConfig,
    wavelength_m: f64,
    with_facets: bool,
) -> SceneFacts {
    let lamp = &config.lamp;
    let theta = lamp.theta;
    let towards_lamp = lamp.towards_lamp();
    let specular = lamp.specular();
    let cos_aperture = config.receptor.aperture.cos();
    let material = &config.material;
    let polarisation = config.polarisation;
    let (nx, ny) = (map.nx(), map.ny());
    let (dx, dy) = (map.dx(), map.dy());
    let heights = map.heights();
    let summary = map.summary();
    let sq_m = summary.variance().unwrap_or(0.0).sqrt();
    let fits = lamp.spot_fits(map.width(), map.height());
    // A disk of radius r at distance d reaches below the mean plane when r > d cot(theta).
    let above_plane = lamp.radius * theta.cos() < lamp.distance * theta.sin();
    let whole_map = !fits && config.edges == crate::trace::EdgeMode::Periodic;
    let (across, along) = lamp.spot_semi_axes();
    let (sin_phi, cos_phi) = lamp.phi.sin_cos();
    let in_spot = |x: f64, y: f64| {
        let u = x * cos_phi + y * sin_phi;
        let v = -x * sin_phi + y * cos_phi;
        whole_map || (u / along).powi(2) + (v / across).powi(2) <= 1.0
    };
    let mut facets = 0u64;
    let mut in_cone = 0u64;
    let mut slope_squares = 0.0;
    let mut max_slope_squared = 0.0f64;
    let mut gloss = 0.0;
    let cos_theta = theta.cos();
    let rows = if with_facets { ny.saturating_sub(1) } else { 0 };
    for j in 0..rows {
        for i in 0..nx.saturating_sub(1) {
            if !in_spot(map.x_of(i) + dx / 2.0, map.y_of(j) + dy / 2.0) {
                continue;
            }
            let z00 = heights[j * nx + i];
            let z10 = heights[j * nx + i + 1];
            let z01 = heights[(j + 1) * nx + i];
            let z11 = heights[(j + 1) * nx + i + 1];
            if !(z00.is_finite() && z10.is_finite() && z01.is_finite() && z11.is_finite()) {
                continue;
            }
            // The two facets of docs/conventions.md: lower (i,j)(i+1,j)(i+1,j+1), upper
            // (i,j)(i+1,j+1)(i,j+1).
            for (sx, sy) in [
                ((z10 - z00) / dx, (z11 - z10) / dy),
                ((z11 - z01) / dx, (z01 - z00) / dy),
            ] {
                facets += 1;
                let slope_squared = sx * sx + sy * sy;
                slope_squares += slope_squared;
                max_slope_squared = max_slope_squared.max(slope_squared);
                let normal = DVec3::new(-sx, -sy, 1.0).normalize();
                let cos_incidence = normal.dot(towards_lamp);
                if cos_incidence <= 0.0 {
                    continue;
                }
                let exit = 2.0 * cos_incidence * normal - towards_lamp;
                if exit.dot(specular) >= cos_aperture {
                    in_cone += 1;
                    // Lit area per horizontal area, over the flat surface's cos theta.
                    let lit = cos_incidence / (normal.z * cos_theta);
                    gloss += lit * material.reflectance(cos_incidence, polarisation);
                }
            }
        }
    }
    let count = if with_facets {
        facets.max(1) as f64
    } else {
        f64::NAN
    };
    SceneFacts {
        sq_m,
        rayleigh_exponent: rayleigh_exponent(theta, sq_m, wavelength_m),
        fresnel_reflectance: material.reflectance(cos_theta, polarisation),
        facet_rms_slope: (slope_squares / count).sqrt(),
        max_facet_tilt_deg: if with_facets {
            max_slope_squared.sqrt().atan().to_degrees()
        } else {
            f64::NAN
        },
        facets_in_cone: in_cone as f64 / count,
        facets,
        unshadowed_facet_gloss: gloss / count,
        masked_points: map.has_masked_points(),
        spot_on_map: (fits || whole_map) && above_plane,
    }
}

/// One gloss answer and how it was reached.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelAnswer {
    pub model_used: ModelUsed,
    /// Why this model, in a sentence or two.
    pub model_reason: String,
    /// Angular gloss I(theta): the fraction of the incident energy inside theta +- aperture.
    pub gloss: f64,
    /// Monte-Carlo standard error of `gloss` (0 for an analytic model).
    pub gloss_standard_error: f64,
    /// Rays actually traced (0 for an analytic model).
    pub rays: u64,
    /// The precision asked for.
    pub precision: f64,
    /// The relative precision reached: three standard errors over the gloss for a trace, the
    /// bound of its criteria for an analytic model that [`ModelChoice::Auto`] chose (None for an
    /// analytic model asked for by name: nothing bounds its error).
    pub precision_reached: Option<f64>,
    /// The bounce limit of the traced batches after the pilot (None when nothing was traced).
    pub max_bounces: Option<u32>,
    /// Both parts of the Kirchhoff split (for `coherent_plus_trace`).
    pub coherent: Option<CoherentSplit>,
    pub facts: SceneFacts,
    /// Viewing angles of `indicatrix`, degrees.
    pub view_angles_deg: Vec<f64>,
    /// I(t) of the model used (for the split, the traced lobe scaled by 1 - exp(-g) plus the
    /// coherent beam inside the cones that hold the specular direction).
    pub indicatrix: Vec<f64>,
    /// The traced result (all batches together), when the tracer ran.
    #[serde(skip)]
    pub trace: Option<TraceResult>,
}

/// Progress of [`answer_gloss`]: rays traced so far and the best estimate of the rays needed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelProgress {
    pub rays: u64,
    pub planned_rays: u64,
}

/// Standard errors in the precision of a traced answer: the gloss is within the precision with
/// 99.7 % confidence.
pub const CONFIDENCE: f64 = 3.0;

/// Rays of the pilot batch of [`ModelChoice::Auto`].
pub const PILOT_RAYS: usize = 32_768;

/// The gloss of `map` (levelled) in `config`'s geometry from the model `request` asks for
/// (module documentation). `field` is the map's heightfield when the caller has one (built here
/// when a trace needs it). Cancelled (as [`StudyError::Cancelled`]) when `cancel` is set;
/// `on_progress` is called after each traced batch.
pub fn answer_gloss(
    map: &HeightMap,
    field: Option<&Heightfield>,
    config: &TraceConfig,
    request: &ModelRequest,
    cancel: &AtomicBool,
    on_progress: &mut dyn FnMut(ModelProgress),
) -> Result<ModelAnswer, StudyError> {
    request.validate()?;
    config.validate()?;
    let facts = facts_of(
        map,
        config,
        request.wavelength_m,
        request.choice != ModelChoice::Trace,
    );
    let view_angles_deg: Vec<f64> = config
        .receptor
        .view_angles()
        .iter()
        .map(|t| t.to_degrees())
        .collect();
    let analytic = Analytic {
        config,
        request,
        facts,
        view_angles_deg: &view_angles_deg,
    };
    let mut tracer = Tracer {
        map,
        given_field: field,
        built_field: None,
        facts,
        config,
        request,
        cancel,
        on_progress,
    };
    match request.choice {
        ModelChoice::Fresnel => Ok(analytic.fresnel(
            "asked for: the flat surface's Fresnel reflectance".into(),
            None,
        )),
        ModelChoice::Facet => Ok(analytic.facet(
            "asked for: the single-bounce facet model at the map's rms facet slope".into(),
            None,
        )),
        ModelChoice::Trace => tracer.fixed(),
        ModelChoice::Auto => {
            if let Some((reason, bound)) = analytic.optically_flat() {
                return Ok(analytic.fresnel(reason, Some(bound)));
            }
            match analytic.facet_holds(map) {
                Ok((reason, bound)) => Ok(analytic.facet(reason, Some(bound))),
                Err(why_not) => tracer.until_precise(&why_not),
            }
        }
    }
}

/// The analytic answers and the criteria for choosing them.
struct Analytic<'a> {
    config: &'a TraceConfig,
    request: &'a ModelRequest,
    facts: SceneFacts,
    view_angles_deg: &'a [f64],
}

impl Analytic<'_> {
    fn answer(
        &self,
        model_used: ModelUsed,
        reason: String,
        bound: Option<f64>,
        gloss: f64,
    ) -> ModelAnswer {
        ModelAnswer {
            model_used,
            model_reason: reason,
            gloss,
            gloss_standard_error: 0.0,
            rays: 0,
            precision: self.request.precision,
            precision_reached: bound,
            max_bounces: None,
            coherent: None,
            facts: self.facts,
            view_angles_deg: self.view_angles_deg.to_vec(),
            indicatrix: Vec::new(),
            trace: None,
        }
    }

    /// The flat surface: R_F inside the cones that hold the specular direction.
    fn fresnel(&self, reason: String, bound: Option<f64>) -> ModelAnswer {
        let reflectance = self.facts.fresnel_reflectance;
        let mut answer = self.answer(ModelUsed::Fresnel, reason, bound, reflectance);
        answer.indicatrix = specular_cones(
            self.config.lamp.theta,
            self.config.receptor.aperture,
            self.view_angles_deg,
            reflectance,
        );
        answer
    }

    fn facet(&self, reason: String, bound: Option<f64>) -> ModelAnswer {
        let alpha = self.facts.facet_rms_slope;
        let config = self.config;
        if alpha <= 1e-12 {
            return self.fresnel(reason, bound);
        }
        // The gloss is the indicatrix at theta, which need not be one of the viewing angles: one
        // evaluation over the viewing angles and theta.
        let mut angles = self.view_angles_deg.to_vec();
        angles.push(config.lamp.theta.to_degrees());
        let mut indicatrix = facet_indicatrix(
            config.lamp.theta,
            alpha,
            &config.material,
            config.receptor.aperture,
            &angles,
        );
        let gloss = indicatrix.pop().unwrap_or(f64::NAN);
        let mut answer = self.answer(ModelUsed::Facet, reason, bound, gloss);
        answer.indicatrix = indicatrix;
        answer
    }

    /// Some((reason, error bound)) when the flat surface's value meets the precision.
    fn optically_flat(&self) -> Option<(String, f64)> {
        let facts = &self.facts;
        let precision = self.request.precision;
        if !self.geometry_is_plain() {
            return None;
        }
        if facts.facets > 0 && facts.max_facet_tilt_deg == 0.0 {
            return Some(("the map is flat: every facet is level".into(), 0.0));
        }
        let incoherent = 1.0 - (-facts.rayleigh_exponent).exp();
        if incoherent <= precision {
            return Some((
                format!(
                    "optically flat to the wave: Sq = {:.1} nm gives a Rayleigh exponent g = {:.2e} \
                     at {:.0} nm, so the coherent specular beam keeps exp(-g) = {:.4} of the \
                     reflected light and the rest can move the gloss by at most 1 - exp(-g) = \
                     {:.1e}, within the precision {}",
                    facts.sq_m * 1e9,
                    facts.rayleigh_exponent,
                    self.request.wavelength_m * 1e9,
                    1.0 - incoherent,
                    incoherent,
                    precision
                ),
                incoherent,
            ));
        }
        // Flat to the receptor: no facet throws light out of the cone or shadows another, so the
        // single bounce is the whole story and its Fresnel weights are the only difference.
        let config = self.config;
        let grazing_margin =
            90.0 - config.lamp.theta.to_degrees() - config.receptor.aperture.to_degrees();
        let deviation = (facts.unshadowed_facet_gloss / facts.fresnel_reflectance - 1.0).abs();
        if facts.facets_in_cone == 1.0
            && facts.max_facet_tilt_deg < grazing_margin
            && deviation <= precision / 2.0
        {
            return Some((
                format!(
                    "optically flat to the receptor: every facet (the steepest tilts {:.3} deg) \
                     reflects the lamp into the {:.2} deg cone and none shadows another, and their \
                     Fresnel-weighted reflection differs from the flat value by {:.1e}",
                    facts.max_facet_tilt_deg,
                    config.receptor.aperture.to_degrees(),
                    deviation
                ),
                deviation,
            ));
        }
        None
    }

    /// Whether the analytic models describe what the tracer would count: no bulk term, no hole to
    /// fall through, the whole spot on the map and above its mean plane.
    fn geometry_is_plain(&self) -> bool {
        self.config.diffuse_albedo == 0.0 && !self.facts.masked_points && self.facts.spot_on_map
    }

    /// Why [`Analytic::geometry_is_plain`] fails, in words.
    fn why_not_plain(&self) -> String {
        if self.config.diffuse_albedo != 0.0 {
            "the bulk (Lambertian) term needs the tracer".into()
        } else if self.facts.masked_points {
            "the map has masked points, and the light that falls through them needs the tracer"
                .into()
        } else {
            "part of the lamp's spot misses the map or starts below its mean plane, which only the \
             tracer counts"
                .into()
        }
    }

    /// Ok((reason, error bound)) when the facet model's assumptions hold, else Err(why not).
    fn facet_holds(&self, map: &HeightMap) -> Result<(String, f64), String> {
        let facts = &self.facts;
        let config = self.config;
        let precision = self.request.precision;
        let theta = config.lamp.theta;
        let aperture = config.receptor.aperture;
        if !self.geometry_is_plain() {
            return Err(self.why_not_plain());
        }
        if config.polarisation != Polarisation::Unpolarised {
            return Err("the facet model is unpolarised".into());
        }
        let coherent_share = (-facts.rayleigh_exponent).exp();
        if coherent_share > precision / 4.0 {
            return Err(format!(
                "the coherent specular part exp(-g) = {coherent_share:.3} of Eq. 3 is not \
                 negligible (Sq = {:.1} nm at {:.0} nm)",
                facts.sq_m * 1e9,
                self.request.wavelength_m * 1e9
            ));
        }
        let alpha = facts.facet_rms_slope;
        let single_bounce_miss = 1.0 - single_scattering_albedo(theta, alpha);
        if single_bounce_miss > precision / 4.0 {
            return Err(format!(
                "multiple scattering matters: a single bounce misses {:.1} % of a mirror's energy \
                 (rms facet slope {alpha:.3})",
                single_bounce_miss * 1e2
            ));
        }
        let at_theta = [theta.to_degrees()];
        let unshadowed = facet_indicatrix_with_shadowing(
            theta,
            alpha,
            &config.material,
            aperture,
            &at_theta,
            Shadowing::None,
        )[0];
        let shadowed = facet_indicatrix(theta, alpha, &config.material, aperture, &at_theta)[0];
        let masking = if shadowed > 0.0 {
            (unshadowed - shadowed) / shadowed
        } else {
            f64::INFINITY
        };
        if masking > precision / 2.0 {
            return Err(format!(
                "masking is beyond Smith's range for this precision: it changes the facet model's \
                 gloss by {:.1} %",
                masking * 1e2
            ));
        }
        // The Beckmann density where it matters: enough facets of the spot in the cone to tell,
        // and their own single-bounce gloss close to the model's.
        let facets_in_cone = facts.facets_in_cone * facts.facets as f64;
        let needed = 16.0 / (precision * precision);
        if facets_in_cone < needed {
            return Err(format!(
                "only {facets_in_cone:.0} facets of the spot reflect into the cone, too few to \
                 confirm the slope distribution to the precision (needs {needed:.0})"
            ));
        }
        let slope_mismatch = (facts.unshadowed_facet_gloss / unshadowed - 1.0).abs();
        if slope_mismatch > precision / 2.0 {
            return Err(format!(
                "the spot's slopes are not Beckmann-distributed where the gloss comes from: its \
                 own facets give {:.1} % {} than the facet model without masking",
                slope_mismatch * 1e2,
                if facts.unshadowed_facet_gloss > unshadowed {
                    "more"
                } else {
                    "less"
                }
            ));
        }
        let correlation = crate::roughness::correlation_length_x(map)
            .and_then(|x| Ok(x.max(crate::roughness::correlation_length_y(map)?)));
        let spot = 2.0 * config.lamp.spot_semi_axes().0;
        match correlation {
            Ok(lc) if spot >= 10.0 * lc => Ok((
                format!(
                    "the facet model holds here: the spot ({:.0} µm) spans {:.0} correlation \
                     lengths, the map's facets confirm the Beckmann slopes to {:.1e}, masking moves \
                     the gloss by {:.1e} and a single bounce misses {:.1e} of the energy",
                    spot * 1e6,
                    spot / lc,
                    slope_mismatch,
                    masking,
                    single_bounce_miss
                ),
                slope_mismatch + masking / 2.0 + single_bounce_miss,
            )),
            Ok(lc) => Err(format!(
                "the spot ({:.0} µm) spans only {:.1} correlation lengths ({:.1} µm): too few \
                 for the slope statistics the facet model assumes",
                spot * 1e6,
                spot / lc,
                lc * 1e6
            )),
            Err(e) => Err(format!("the correlation length is unknown ({e})")),
        }
    }
}

/// The flat surface's indicatrix for a lamp at `theta` and cones of half-angle `aperture`
/// (radians): `reflectance` in each cone around V(t), t in `view_angles_deg`, that holds the
/// specular direction, 0 elsewhere.
pub(crate) fn specular_cones(
    theta: f64,
    aperture: f64,
    view_angles_deg: &[f64],
    reflectance: f64,
) -> Vec<f64> {
    let cos_aperture = aperture.cos();
    view_angles_deg
        .iter()
        .map(|t| {
            // The tracer's test: S . V(t) = cos(t - theta) >= cos(aperture).
            if (t.to_radians() - theta).cos() >= cos_aperture {
                reflectance
            } else {
                0.0
            }
        })
        .collect()
}

/// The traced answers.
struct Tracer<'a, 'p> {
    map: &'a HeightMap,
    /// The caller's heightfield, or the one built here.
    given_field: Option<&'a Heightfield>,
    built_field: Option<Heightfield>,
    facts: SceneFacts,
    config: &'a TraceConfig,
    request: &'a ModelRequest,
    cancel: &'a AtomicBool,
    on_progress: &'p mut dyn FnMut(ModelProgress),
}

impl Tracer<'_, '_> {
    fn run(
        &mut self,
        config: &TraceConfig,
        done: u64,
        planned: u64,
    ) -> Result<TraceResult, StudyError> {
        if self.given_field.is_none() && self.built_field.is_none() {
            self.built_field = Some(Heightfield::new(self.map, self.config.edges)?);
        }
        let field = match (self.given_field, &self.built_field) {
            (Some(field), _) => field,
            (None, Some(field)) => field,
            (None, None) => unreachable!("built above"),
        };
        let cancel = self.cancel;
        let result = trace_progressive(field, config, cancel, |_| {}).map_err(|e| match e {
            TraceError::Cancelled => StudyError::Cancelled,
            other => StudyError::Trace(other),
        })?;
        (self.on_progress)(ModelProgress {
            rays: done + result.rays,
            planned_rays: planned.max(done + result.rays),
        });
        Ok(result)
    }

    /// The tracer with the requested rays, as [`crate::trace::trace`] would.
    fn fixed(&mut self) -> Result<ModelAnswer, StudyError> {
        let config = self.config.clone();
        let result = self.run(&config, 0, config.rays as u64)?;
        let facts = self.facts;
        Ok(traced_answer(
            ModelUsed::Trace,
            "asked for: the geometric ray tracer with the requested rays".into(),
            result,
            None,
            None,
            self.request,
            facts,
        ))
    }

    /// Batches until the precision is reached (module documentation).
    fn until_precise(&mut self, why_not_analytic: &str) -> Result<ModelAnswer, StudyError> {
        let request = *self.request;
        let precision = request.precision;
        let facts = self.facts;
        let batch = |rays: usize, seed_index: u64, max_bounces: u32| TraceConfig {
            rays,
            max_bounces,
            seed: self
                .config
                .seed
                .wrapping_add(seed_index.wrapping_mul(0x9E37_79B9_7F4A_7C15)),
            lamp: crate::trace::Lamp {
                sampling: match self.config.lamp.sampling {
                    LampSampling::Fibonacci => LampSampling::Jittered,
                    other => other,
                },
                ..self.config.lamp
            },
            ..self.config.clone()
        };
        let pilot_rays = PILOT_RAYS.min(request.max_rays);
        let pilot = batch(pilot_rays, 0, self.config.max_bounces);
        let first = self.run(&pilot, 0, pilot_rays as u64)?;
        let max_bounces = bounce_limit(&first, precision, self.config.max_bounces);
        let mut batches = vec![first];
        loop {
            let combined = combine(&batches);
            // The coherent beam reflects from the measured part of the map that the lamp reaches.
            let landed = (1.0 - combined.missed_fraction - combined.through_holes).max(0.0);
            let split = coherent_plus_trace(
                facts.fresnel_reflectance * landed,
                facts.rayleigh_exponent,
                combined.gloss,
            );
            let coherent_effect = (split.gloss - combined.gloss).abs();
            let wave = coherent_effect > precision / 4.0 * split.gloss.max(combined.gloss);
            let (gloss, standard_error) = if wave {
                (
                    split.gloss,
                    (1.0 - split.coherent_fraction) * combined.gloss_standard_error,
                )
            } else {
                (combined.gloss, combined.gloss_standard_error)
            };
            let reached = if gloss > 0.0 {
                CONFIDENCE * standard_error / gloss
            } else {
                f64::INFINITY
            };
            let traced = combined.rays;
            let budget_left = (request.max_rays as u64).saturating_sub(traced);
            if gloss <= 0.0 {
                // More rays cannot make a relative precision of nothing.
                let mut answer = traced_answer(
                    ModelUsed::Trace,
                    format!(
                        "traced: {why_not_analytic}; no light reached the gloss cone in {traced} \
                         rays, so no relative precision exists"
                    ),
                    combined,
                    None,
                    Some(max_bounces),
                    self.request,
                    facts,
                );
                answer.precision_reached = None;
                return Ok(answer);
            }
            if reached <= precision || budget_left == 0 {
                let model = if wave {
                    ModelUsed::CoherentPlusTrace
                } else {
                    ModelUsed::Trace
                };
                let mut reason = if wave {
                    format!(
                        "the scene needs wave optics: Sq = {:.1} nm gives g = {:.3} at {:.0} nm, so \
                         the coherent specular part exp(-g) = {:.3} of Eq. 3 moves the gloss by \
                         {:.1} %; the incoherent rest is traced",
                        facts.sq_m * 1e9,
                        facts.rayleigh_exponent,
                        request.wavelength_m * 1e9,
                        split.coherent_fraction,
                        coherent_effect / gloss.max(f64::MIN_POSITIVE) * 1e2
                    )
                } else {
                    format!("traced: {why_not_analytic}")
                };
                reason.push_str(&format!(
                    "; {traced} rays in {} batch{}, bounce limit {max_bounces}",
                    batches.len(),
                    if batches.len() == 1 { "" } else { "es" }
                ));
                if reached > precision {
                    reason.push_str(&format!(
                        "; the ray budget ({}) ran out at a precision of {reached:.2e}",
                        request.max_rays
                    ));
                }
                return Ok(traced_answer(
                    model,
                    reason,
                    combined,
                    wave.then_some(split),
                    Some(max_bounces),
                    self.request,
                    facts,
                ));
            }
            // The standard error falls as 1/sqrt(N): the rays still needed, with a margin, in
            // batches of at least the pilot's size.
            let needed = (traced as f64 * (reached / precision).powi(2) * 1.1).ceil() as u64;
            let next = needed
                .saturating_sub(traced)
                .max(pilot_rays as u64)
                .min(budget_left) as usize;
            let config = batch(next, batches.len() as u64, max_bounces);
            batches.push(self.run(&config, traced, needed)?);
        }
    }
}

/// The smallest bounce limit whose cut (the energy the pilot saw escape after more bounces) stays
/// below a tenth of the precision times its gloss, plus one bounce of margin, at most `full`.
fn bounce_limit(pilot: &TraceResult, precision: f64, full: u32) -> u32 {
    let allowed = precision / 10.0 * pilot.gloss.max(0.0);
    let fractions = &pilot.bounce_fractions;
    let mut tail: f64 = fractions.iter().sum();
    let mut limit = 0u32;
    for fraction in fractions {
        if tail <= allowed {
            break;
        }
        tail -= fraction;
        limit += 1;
    }
    (limit.max(1) + 1).min(full)
}

/// The rays of several independent batches as one result: every energy and the indicatrix are
/// ray-weighted means, the standard error that of the weighted mean.
fn combine(batches: &[TraceResult]) -> TraceResult {
    let total: u64 = batches.iter().map(|b| b.rays).sum();
    let mut combined = batches
        .iter()
        .max_by_key(|b| b.rays)
        .expect("at least one batch")
        .clone();
    if batches.len() == 1 {
        return combined;
    }
    let n = total.max(1) as f64;
    let mean = |value: fn(&TraceResult) -> f64| {
        batches
            .iter()
            .map(|b| b.rays as f64 * value(b))
            .sum::<f64>()
            / n
    };
    let mean_vector = |values: fn(&TraceResult) -> &Vec<f64>| {
        let length = batches.iter().map(|b| values(b).len()).max().unwrap_or(0);
        let mut sum = vec![0.0; length];
        for b in batches {
            for (s, v) in sum.iter_mut().zip(values(b)) {
                *s += b.rays as f64 * v;
            }
        }
        sum.iter().map(|s| s / n).collect::<Vec<f64>>()
    };
    combined.rays = total;
    combined.requested_rays = total;
    combined.reflectance = mean(|b| b.reflectance);
    combined.specular_reflectance = mean(|b| b.specular_reflectance);
    combined.diffuse = mean(|b| b.diffuse);
    combined.lost_side = mean(|b| b.lost_side);
    combined.trapped = mean(|b| b.trapped);
    combined.through_holes = mean(|b| b.through_holes);
    combined.absorbed = mean(|b| b.absorbed);
    combined.missed_fraction = mean(|b| b.missed_fraction);
    combined.below_plane_fraction = mean(|b| b.below_plane_fraction);
    combined.gloss = mean(|b| b.gloss);
    combined.gloss_standard_error = (batches
        .iter()
        .map(|b| (b.rays as f64 * b.gloss_standard_error).powi(2))
        .sum::<f64>())
    .sqrt()
        / n;
    let escaped = mean(|b| b.specular_reflectance);
    combined.mean_bounces = if escaped > 0.0 {
        mean(|b| b.specular_reflectance * b.mean_bounces) / escaped
    } else {
        0.0
    };
    combined.bounce_fractions = mean_vector(|b| &b.bounce_fractions);
    let bins = batches
        .iter()
        .map(|b| b.bounce_histogram.len())
        .max()
        .unwrap_or(0);
    combined.bounce_histogram = (0..bins)
        .map(|k| {
            batches
                .iter()
                .map(|b| b.bounce_histogram.get(k).copied().unwrap_or(0))
                .sum()
        })
        .collect();
    combined.indicatrix = mean_vector(|b| &b.indicatrix);
    combined.single_scatter_indicatrix = mean_vector(|b| &b.single_scatter_indicatrix);
    combined.roulette_killed = batches.iter().map(|b| b.roulette_killed).sum();
    combined.elapsed_s = batches.iter().map(|b| b.elapsed_s).sum();
    combined.rays_per_second = if combined.elapsed_s > 0.0 {
        n / combined.elapsed_s
    } else {
        0.0
    };
    let have_disk = batches.iter().all(|b| b.receptor.is_some());
    combined.receptor = have_disk.then(|| mean(|b| b.receptor.unwrap_or(0.0)));
    combined.disk_indicatrix = None;
    combined
}

fn traced_answer(
    model_used: ModelUsed,
    model_reason: String,
    result: TraceResult,
    split: Option<CoherentSplit>,
    max_bounces: Option<u32>,
    request: &ModelRequest,
    facts: SceneFacts,
) -> ModelAnswer {
    let (gloss, standard_error, indicatrix) = match &split {
        Some(split) => {
            let incoherent = 1.0 - split.coherent_fraction;
            let coherent = specular_cones(
                result.theta_deg.to_radians(),
                result.aperture_deg.to_radians(),
                &result.view_angles_deg,
                split.coherent_gloss,
            );
            let indicatrix = result
                .indicatrix
                .iter()
                .zip(coherent)
                .map(|(&traced, beam)| incoherent * traced + beam)
                .collect();
            (
                split.gloss,
                incoherent * result.gloss_standard_error,
                indicatrix,
            )
        }
        None => (
            result.gloss,
            result.gloss_standard_error,
            result.indicatrix.clone(),
        ),
    };
    ModelAnswer {
        model_used,
        model_reason,
        gloss,
        gloss_standard_error: standard_error,
        rays: result.rays,
        precision: request.precision,
        precision_reached: Some(if gloss > 0.0 {
            CONFIDENCE * standard_error / gloss
        } else {
            f64::INFINITY
        }),
        max_bounces,
        coherent: split,
        facts,
        view_angles_deg: result.view_angles_deg.clone(),
        indicatrix,
        trace: Some(result),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::Material;

    /// Auto on `map` with the default set-up (n = 1.5) and a lamp whose spot fits the map.
    fn auto_with_a_fitting_lamp(map: &HeightMap) -> (TraceConfig, ModelAnswer) {
        let mut config = TraceConfig {
            material: Material::dielectric(1.5).unwrap(),
            ..TraceConfig::default()
        };
        config.lamp.radius =
            crate::trace::Lamp::radius_fitting(map.width(), map.height(), config.lamp.theta);
        let answer = answer_gloss(
            map,
            None,
            &config,
            &ModelRequest::of(ModelChoice::Auto),
            &AtomicBool::new(false),
            &mut |_| {},
        )
        .unwrap();
        (config, answer)
    }

    #[test]
    fn the_split_tends_to_the_mirror_and_to_the_tracer() {
        let mirror = coherent_plus_trace(0.2, 0.0, 0.05);
        assert_eq!(mirror.gloss, 0.2);
        let rough = coherent_plus_trace(0.2, 50.0, 0.05);
        assert!((rough.gloss - 0.05).abs() < 1e-12);
        let between = coherent_plus_trace(0.2, 0.5, 0.05);
        let share = (-0.5f64).exp();
        assert!((between.coherent_gloss - 0.2 * share).abs() < 1e-15);
        assert!((between.incoherent_gloss - 0.05 * (1.0 - share)).abs() < 1e-15);
    }

    #[test]
    fn the_bounce_limit_keeps_what_can_matter() {
        let pilot = TraceResult {
            gloss: 0.1,
            bounce_fractions: vec![0.15, 0.01, 1e-4, 1e-6],
            ..TraceResult::default()
        };
        // A precision of 1 % allows 1e-4 of cut: escape after more than 2 bounces is 1.01e-4 > 1e-4
        // at a limit of 2, 1e-6 at 3, so the limit is 3 plus one of margin.
        assert_eq!(bounce_limit(&pilot, 0.01, 100), 4);
        // At 50 % the cut may reach 0.005: the limit is 2 plus one of margin.
        assert_eq!(bounce_limit(&pilot, 0.5, 100), 3);
        assert_eq!(bounce_limit(&pilot, 0.01, 2), 2);
    }

    #[test]
    fn a_map_that_sends_nothing_into_the_cone_stops_after_the_pilot() {
        // A plane tilted by 27 deg, not levelled: the mirror beam leaves 53 deg from the
        // specular direction, and nothing enters the cone.
        let map = HeightMap::from_fn(64, 64, 1e-6, 1e-6, |x, _| 0.5 * x).unwrap();
        let (_, answer) = auto_with_a_fitting_lamp(&map);
        assert_eq!(
            answer.model_used,
            ModelUsed::Trace,
            "{}",
            answer.model_reason
        );
        assert_eq!(answer.rays, PILOT_RAYS as u64);
        assert_eq!(answer.gloss, 0.0);
        assert_eq!(answer.precision_reached, None);
        assert!(
            answer.model_reason.contains("no light"),
            "{}",
            answer.model_reason
        );
    }

    #[test]
    fn a_flat_map_is_fresnel_exactly() {
        let map = HeightMap::new(32, 32, 1e-6, 1e-6, vec![0.0; 1024]).unwrap();
        let (config, answer) = auto_with_a_fitting_lamp(&map);
        assert_eq!(answer.model_used, ModelUsed::Fresnel);
        assert_eq!(answer.rays, 0);
        let expected = config
            .material
            .reflectance(config.lamp.theta.cos(), Polarisation::Unpolarised);
        assert_eq!(answer.gloss, expected);
    }
}
