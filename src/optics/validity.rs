//! Which model can be trusted for a given surface and geometry: a validity report built from the rules of
//! thumb of docs/physics.md ("Where methods fail").
//!
//! * Geometric optics (the ray tracer, and the facet model): Tang & Buckius need sigma/lambda >= 1 and
//!   tau/lambda >= 1 (the paper, sec. 3.C); the Kirchhoff-GO rules of thumb are (k sigma cos theta)^2 > 10,
//!   k tau > 6 and tau^2 > 2.76 sigma lambda, k = 2 pi / lambda. Both groups hold: valid; one: marginal;
//!   none: invalid.
//! * Eq. (3) (Beckmann-Davies) assumes sigma << lambda: valid while the Rayleigh exponent
//!   g = (4 pi sigma cos theta / lambda)^2 <= 1 (169 nm at 75 deg, 550 nm) and k tau > 6, marginal up to
//!   g = 4 (coherent part exp(-4) = 2 %), invalid beyond.
//! * Shadowing is significant when the per-axis rms slope Sdq / sqrt 2 exceeds cot(theta) / 2
//!   (0.13 at 75 deg). Multiple scattering is significant when Sdq >= 0.5 or when a single bounce misses at
//!   least 5 % of the energy of an ideal mirror (1 - single-scattering albedo >= 0.05). Either makes the
//!   single-bounce facet model marginal (at best).
//!
//! tau is the correlation length of a Gaussian autocorrelation sigma^2 exp(-r^2/tau^2) (the 1/e length);
//! for such a surface Sdq = 2 sigma / tau, reported as `gaussian_rms_slope` next to the measured Sdq.

use super::albedo::single_scattering_albedo;
use super::beckmann_davies::rayleigh_exponent;
use super::microfacet::smith_g1;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI, SQRT_2};
use std::fmt;

/// Tang & Buckius: sigma/lambda and tau/lambda at least this for geometric optics.
pub const TANG_BUCKIUS_MIN_RATIO: f64 = 1.0;
/// Kirchhoff-GO: (k sigma cos theta)^2 above this.
pub const KIRCHHOFF_MIN_K_SIGMA_COS_SQUARED: f64 = 10.0;
/// Kirchhoff-GO: k tau above this.
pub const KIRCHHOFF_MIN_K_TAU: f64 = 6.0;
/// Kirchhoff-GO: tau^2 / (sigma lambda) above this.
pub const KIRCHHOFF_MIN_TAU_SQUARED_OVER_SIGMA_LAMBDA: f64 = 2.76;
/// Eq. (3) is valid up to this Rayleigh exponent...
pub const RAYLEIGH_EXPONENT_VALID: f64 = 1.0;
/// ...and marginal up to this one.
pub const RAYLEIGH_EXPONENT_MARGINAL: f64 = 4.0;
/// Multiple scattering is significant from this total rms slope on...
pub const MULTIPLE_SCATTERING_MIN_SDQ: f64 = 0.5;
/// ...or when the single bounce misses this fraction of a mirror's energy.
pub const MULTIPLE_SCATTERING_MIN_FRACTION: f64 = 0.05;

/// How far a model can be trusted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ValidityLevel {
    /// All its assumptions hold.
    Valid,
    /// Some hold: expect errors of the order of the effects listed in the reason.
    Marginal,
    /// Its assumptions fail.
    Invalid,
}

impl ValidityLevel {
    /// The less favourable of two levels.
    pub fn worst(self, other: ValidityLevel) -> ValidityLevel {
        match (self, other) {
            (ValidityLevel::Invalid, _) | (_, ValidityLevel::Invalid) => ValidityLevel::Invalid,
            (ValidityLevel::Marginal, _) | (_, ValidityLevel::Marginal) => ValidityLevel::Marginal,
            _ => ValidityLevel::Valid,
        }
    }
}

/// A model's verdict: `valid` is true only for [`ValidityLevel::Valid`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    pub valid: bool,
    pub level: ValidityLevel,
    pub reason: String,
}

impl Verdict {
    fn new(level: ValidityLevel, reason: String) -> Self {
        Self {
            valid: level == ValidityLevel::Valid,
            level,
            reason,
        }
    }
}

/// The three Kirchhoff / geometric-optics rules of thumb.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KirchhoffCriteria {
    /// (k sigma cos theta)^2, must exceed 10.
    pub k_sigma_cos_squared: f64,
    pub k_sigma_cos_squared_ok: bool,
    /// k tau, must exceed 6.
    pub k_tau: f64,
    pub k_tau_ok: bool,
    /// tau^2 / (sigma lambda), must exceed 2.76.
    pub tau_squared_over_sigma_lambda: f64,
    pub tau_squared_ok: bool,
    /// All three hold.
    pub all_ok: bool,
}

/// Whether a physical effect matters, with the number it was judged on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EffectAssessment {
    pub significant: bool,
    /// The quantity compared with `threshold` (see the reason).
    pub measure: f64,
    pub threshold: f64,
    pub reason: String,
}

/// Validity of the tracer and the analytic models for one surface, wavelength and incidence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValidityReport {
    pub sq_m: f64,
    pub correlation_length_m: f64,
    pub wavelength_m: f64,
    pub sigma_over_lambda: f64,
    pub tau_over_lambda: f64,
    /// Total rms slope (Sdq, the Beckmann alpha) as given.
    pub rms_slope: f64,
    /// Per-axis rms slope, Sdq / sqrt 2.
    pub rms_slope_per_axis: f64,
    /// 2 sigma / tau: the Sdq a Gaussian surface with these sigma and tau would have.
    pub gaussian_rms_slope: f64,
    pub incidence_deg: f64,
    /// Rayleigh exponent g = (4 pi sigma cos theta / lambda)^2 of Eq. (3).
    pub rayleigh_exponent: f64,
    /// exp(-g): the coherent (mirror-like) fraction of the Fresnel reflectance.
    pub coherent_specular_fraction: f64,
    /// sigma/lambda >= 1 and tau/lambda >= 1.
    pub tang_buckius_ok: bool,
    pub kirchhoff: KirchhoffCriteria,
    /// 1 - G1(theta, Sdq): the fraction of the lit facets hidden from the lamp (Smith).
    pub masking_loss: f64,
    pub shadowing: EffectAssessment,
    /// Single-scattering albedo (R = 1) at this incidence and Sdq.
    pub single_bounce_albedo: f64,
    pub multiple_scattering: EffectAssessment,
    /// The geometric-optics ray tracer (it handles shadowing and multiple scattering itself).
    pub geometric_optics_tracer: Verdict,
    /// Eq. (3), Beckmann-Davies coherent specular reflectance.
    pub beckmann_davies: Verdict,
    /// The single-bounce facet model (Beckmann, height-correlated Smith).
    pub facet_single_bounce: Verdict,
    /// Inputs that make no physical sense; when not empty every verdict is invalid.
    pub input_problems: Vec<String>,
}

/// Builds the validity report for a surface of rms height `sq_m` (m), correlation length
/// `correlation_length_m` (m, the tau of sigma^2 exp(-r^2/tau^2)), total rms slope `sdq`, wavelength
/// `wavelength_m` (m) and incidence `theta_i` (radians).
pub fn validity_report(
    sq_m: f64,
    correlation_length_m: f64,
    sdq: f64,
    wavelength_m: f64,
    theta_i: f64,
) -> ValidityReport {
    let mut input_problems = Vec::new();
    if !(sq_m.is_finite() && sq_m >= 0.0) {
        input_problems.push(format!("Sq must be finite and non-negative, got {sq_m} m"));
    }
    if !(correlation_length_m.is_finite() && correlation_length_m > 0.0) {
        input_problems.push(format!(
            "correlation length must be finite and positive, got {correlation_length_m} m"
        ));
    }
    if !(sdq.is_finite() && sdq >= 0.0) {
        input_problems.push(format!("Sdq must be finite and non-negative, got {sdq}"));
    }
    if !(wavelength_m.is_finite() && wavelength_m > 0.0) {
        input_problems.push(format!(
            "wavelength must be finite and positive, got {wavelength_m} m"
        ));
    }
    if !(theta_i.is_finite() && theta_i.abs() < FRAC_PI_2) {
        input_problems.push(format!(
            "incidence must be above the horizon, got {} deg",
            theta_i.to_degrees()
        ));
    }
    let theta = theta_i.abs();
    let cos_theta = theta.cos();
    let sigma = sq_m;
    let tau = correlation_length_m;
    let lambda = wavelength_m;
    let wavenumber = 2.0 * PI / lambda;

    let sigma_over_lambda = sigma / lambda;
    let tau_over_lambda = tau / lambda;
    let tang_buckius_ok =
        sigma_over_lambda >= TANG_BUCKIUS_MIN_RATIO && tau_over_lambda >= TANG_BUCKIUS_MIN_RATIO;

    let k_sigma_cos = wavenumber * sigma * cos_theta;
    let k_sigma_cos_squared = k_sigma_cos * k_sigma_cos;
    let k_tau = wavenumber * tau;
    let tau_squared_over_sigma_lambda = if sigma > 0.0 {
        tau * tau / (sigma * lambda)
    } else {
        f64::INFINITY
    };
    let k_sigma_cos_squared_ok = k_sigma_cos_squared > KIRCHHOFF_MIN_K_SIGMA_COS_SQUARED;
    let k_tau_ok = k_tau > KIRCHHOFF_MIN_K_TAU;
    let tau_squared_ok =
        tau_squared_over_sigma_lambda > KIRCHHOFF_MIN_TAU_SQUARED_OVER_SIGMA_LAMBDA;
    let kirchhoff = KirchhoffCriteria {
        k_sigma_cos_squared,
        k_sigma_cos_squared_ok,
        k_tau,
        k_tau_ok,
        tau_squared_over_sigma_lambda,
        tau_squared_ok,
        all_ok: k_sigma_cos_squared_ok && k_tau_ok && tau_squared_ok,
    };

    let rayleigh = rayleigh_exponent(theta, sigma, lambda);
    let rms_slope_per_axis = sdq / SQRT_2;
    let shadowing_threshold = if theta > 0.0 {
        0.5 / theta.tan()
    } else {
        f64::INFINITY
    };
    let shadowing_significant = rms_slope_per_axis > shadowing_threshold;
    let masking_loss = 1.0 - smith_g1(theta, sdq);
    let shadowing = EffectAssessment {
        significant: shadowing_significant,
        measure: rms_slope_per_axis,
        threshold: shadowing_threshold,
        reason: format!(
            "per-axis rms slope {:.3} {} cot(theta)/2 = {:.3}; Smith masking hides {:.1} % of the lit facets",
            rms_slope_per_axis,
            if shadowing_significant { "exceeds" } else { "is below" },
            shadowing_threshold,
            100.0 * masking_loss
        ),
    };

    let single_bounce_albedo = if input_problems.is_empty() {
        single_scattering_albedo(theta, sdq)
    } else {
        f64::NAN
    };
    let deficit = 1.0 - single_bounce_albedo;
    let multiple_significant =
        sdq >= MULTIPLE_SCATTERING_MIN_SDQ || deficit >= MULTIPLE_SCATTERING_MIN_FRACTION;
    let multiple_scattering = EffectAssessment {
        significant: multiple_significant,
        measure: deficit,
        threshold: MULTIPLE_SCATTERING_MIN_FRACTION,
        reason: format!(
            "a single bounce leaves {:.1} % of a mirror's energy unaccounted for (threshold {:.0} %), Sdq = {:.3} (steep from {})",
            100.0 * deficit,
            100.0 * MULTIPLE_SCATTERING_MIN_FRACTION,
            sdq,
            MULTIPLE_SCATTERING_MIN_SDQ
        ),
    };

    // geometric optics: Tang & Buckius and the Kirchhoff rules
    let mut go_failures = Vec::new();
    if sigma_over_lambda < TANG_BUCKIUS_MIN_RATIO {
        go_failures.push(format!("sigma/lambda = {sigma_over_lambda:.3} < 1"));
    }
    if tau_over_lambda < TANG_BUCKIUS_MIN_RATIO {
        go_failures.push(format!("tau/lambda = {tau_over_lambda:.3} < 1"));
    }
    if !k_sigma_cos_squared_ok {
        go_failures.push(format!("(k sigma cos)^2 = {k_sigma_cos_squared:.3} <= 10"));
    }
    if !k_tau_ok {
        go_failures.push(format!("k tau = {k_tau:.3} <= 6"));
    }
    if !tau_squared_ok {
        go_failures.push(format!(
            "tau^2/(sigma lambda) = {tau_squared_over_sigma_lambda:.3} <= 2.76"
        ));
    }
    let go_level = match (tang_buckius_ok, kirchhoff.all_ok) {
        (true, true) => ValidityLevel::Valid,
        (false, false) => ValidityLevel::Invalid,
        _ => ValidityLevel::Marginal,
    };
    let go_summary = if go_failures.is_empty() {
        format!(
            "geometric optics applies: sigma/lambda = {sigma_over_lambda:.3}, tau/lambda = {tau_over_lambda:.3} (Tang & Buckius >= 1), \
             (k sigma cos)^2 = {k_sigma_cos_squared:.3} > 10, k tau = {k_tau:.3} > 6, tau^2/(sigma lambda) = {tau_squared_over_sigma_lambda:.3} > 2.76"
        )
    } else {
        format!(
            "geometric optics {}: {} (Tang & Buckius {}, Kirchhoff rules {})",
            if go_level == ValidityLevel::Invalid {
                "fails"
            } else {
                "is doubtful"
            },
            go_failures.join(", "),
            if tang_buckius_ok { "hold" } else { "fail" },
            if kirchhoff.all_ok { "hold" } else { "fail" }
        )
    };
    let geometric_optics_tracer = Verdict::new(
        go_level,
        format!("{go_summary}; the tracer itself handles shadowing and multiple scattering"),
    );

    // Eq. (3)
    let mut eq3_level = if rayleigh <= RAYLEIGH_EXPONENT_VALID {
        ValidityLevel::Valid
    } else if rayleigh <= RAYLEIGH_EXPONENT_MARGINAL {
        ValidityLevel::Marginal
    } else {
        ValidityLevel::Invalid
    };
    let mut eq3_reason = format!(
        "Rayleigh exponent (4 pi sigma cos / lambda)^2 = {rayleigh:.3} ({}; coherent fraction exp(-g) = {:.3e})",
        match eq3_level {
            ValidityLevel::Valid => "<= 1: sigma << lambda holds",
            ValidityLevel::Marginal => "between 1 and 4: sigma is not small against lambda",
            ValidityLevel::Invalid => "> 4: the surface is optically rough, the coherent term is negligible",
        },
        (-rayleigh).exp()
    );
    if !k_tau_ok {
        eq3_level = eq3_level.worst(ValidityLevel::Marginal);
        eq3_reason.push_str(&format!(
            "; k tau = {k_tau:.3} <= 6: the tangent-plane (Kirchhoff) assumption is doubtful"
        ));
    }
    let beckmann_davies = Verdict::new(eq3_level, eq3_reason);

    // facet model, single bounce
    let mut facet_notes = Vec::new();
    if shadowing_significant {
        facet_notes.push(format!(
            "shadowing is significant ({}): use the height-correlated Smith term",
            shadowing.reason
        ));
    }
    if multiple_significant {
        facet_notes.push(format!(
            "multiple scattering is significant ({})",
            multiple_scattering.reason
        ));
    }
    let effects_level = if facet_notes.is_empty() {
        ValidityLevel::Valid
    } else {
        ValidityLevel::Marginal
    };
    let facet_level = go_level.worst(effects_level);
    let facet_reason = if facet_notes.is_empty() {
        format!("{go_summary}; shadowing and multiple scattering are small")
    } else {
        format!("{go_summary}; {}", facet_notes.join("; "))
    };
    let facet_single_bounce = Verdict::new(facet_level, facet_reason);

    let mut report = ValidityReport {
        sq_m,
        correlation_length_m,
        wavelength_m,
        sigma_over_lambda,
        tau_over_lambda,
        rms_slope: sdq,
        rms_slope_per_axis,
        gaussian_rms_slope: 2.0 * sigma / tau,
        incidence_deg: theta_i.to_degrees(),
        rayleigh_exponent: rayleigh,
        coherent_specular_fraction: (-rayleigh).exp(),
        tang_buckius_ok,
        kirchhoff,
        masking_loss,
        shadowing,
        single_bounce_albedo,
        multiple_scattering,
        geometric_optics_tracer,
        beckmann_davies,
        facet_single_bounce,
        input_problems,
    };
    if !report.input_problems.is_empty() {
        let reason = format!("invalid input: {}", report.input_problems.join("; "));
        for verdict in [
            &mut report.geometric_optics_tracer,
            &mut report.beckmann_davies,
            &mut report.facet_single_bounce,
        ] {
            *verdict = Verdict::new(ValidityLevel::Invalid, reason.clone());
        }
    }
    report
}

impl fmt::Display for ValidityLevel {
    fn fmt(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
        formatter.write_str(match self {
            ValidityLevel::Valid => "valid",
            ValidityLevel::Marginal => "marginal",
            ValidityLevel::Invalid => "invalid",
        })
    }
}

impl fmt::Display for ValidityReport {
    fn fmt(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            formatter,
            "Sq = {:.4} um, tau = {:.4} um, Sdq = {:.4}, lambda = {:.1} nm, incidence {:.2} deg",
            self.sq_m * 1e6,
            self.correlation_length_m * 1e6,
            self.rms_slope,
            self.wavelength_m * 1e9,
            self.incidence_deg
        )?;
        writeln!(
            formatter,
            "sigma/lambda = {:.3}, tau/lambda = {:.3}, Rayleigh exponent = {:.3}, 2 sigma/tau = {:.4}",
            self.sigma_over_lambda, self.tau_over_lambda, self.rayleigh_exponent, self.gaussian_rms_slope
        )?;
        writeln!(
            formatter,
            "shadowing: {} ({})",
            if self.shadowing.significant {
                "significant"
            } else {
                "small"
            },
            self.shadowing.reason
        )?;
        writeln!(
            formatter,
            "multiple scattering: {} ({})",
            if self.multiple_scattering.significant {
                "significant"
            } else {
                "small"
            },
            self.multiple_scattering.reason
        )?;
        writeln!(
            formatter,
            "ray tracer (geometric optics): {} - {}",
            self.geometric_optics_tracer.level, self.geometric_optics_tracer.reason
        )?;
        writeln!(
            formatter,
            "Beckmann-Davies Eq. (3): {} - {}",
            self.beckmann_davies.level, self.beckmann_davies.reason
        )?;
        write!(
            formatter,
            "facet model, single bounce: {} - {}",
            self.facet_single_bounce.level, self.facet_single_bounce.reason
        )
    }
}
