//! Optics: Fresnel reflectance and the analytic scattering models the ray tracer is compared with
//! (Vernhes et al., Applied Optics 2008, Eqs. 1-3), plus the single-bounce facet model, its albedo and
//! predicted indicatrix, gloss units and a validity report.
//!
//! One model per file: [`fresnel`](fresnel_unpolarised) (Eq. 1, complex index), [`Material`] (what the
//! tracer evaluates per hit), [`chinmayanadam()`] (Eq. 2), [`beckmann_davies_specular`] (Eq. 3), the
//! microfacet BRDF ([`microfacet_brdf`]), [`single_scattering_albedo`], [`facet_indicatrix()`],
//! [`GlossStandard`] and [`validity_report`]. Angles are radians unless a name says `_deg`; lengths metres;
//! roughness `alpha` is the total rms slope Sdq = 2 sigma / tau (docs/conventions.md).

mod albedo;
mod beckmann_davies;
mod chinmayanadam;
mod error;
mod facet_indicatrix;
mod fresnel;
mod gloss_units;
mod material;
mod microfacet;
mod quadrature;
mod special;
mod validity;

pub use albedo::{directional_albedo, single_scattering_albedo};
pub use beckmann_davies::{beckmann_davies_specular, rayleigh_exponent, rayleigh_sigma};
pub use chinmayanadam::{chinmayanadam, chinmayanadam_alpha_from_sq};
pub use error::OpticsError;
pub use facet_indicatrix::{energy_in_cone, facet_indicatrix, facet_indicatrix_with_shadowing};
pub use fresnel::{
    fresnel_complex, fresnel_p, fresnel_s, fresnel_unpolarised, ComplexIndex, FresnelReflectance,
};
pub use gloss_units::{gloss_units_at, GlossStandard};
pub use material::{Material, Polarisation, MAX_INDEX};
pub use microfacet::{
    beckmann_distribution, microfacet_brdf, smith_g1, smith_g2_height_correlated, smith_lambda,
    smith_lambda_cos, Shadowing,
};
pub use special::{erf, erfc};
pub use validity::{
    validity_report, EffectAssessment, KirchhoffCriteria, ValidityLevel, ValidityReport, Verdict,
    KIRCHHOFF_MIN_K_SIGMA_COS_SQUARED, KIRCHHOFF_MIN_K_TAU,
    KIRCHHOFF_MIN_TAU_SQUARED_OVER_SIGMA_LAMBDA, MULTIPLE_SCATTERING_MIN_FRACTION,
    MULTIPLE_SCATTERING_MIN_SDQ, RAYLEIGH_EXPONENT_MARGINAL, RAYLEIGH_EXPONENT_VALID,
    TANG_BUCKIUS_MIN_RATIO,
};
