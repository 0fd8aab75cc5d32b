//! The options that choose the model answering for the gloss (`--model`, `--precision`,
//! `--wavelength-nm`), shared by `gonio trace`, `gloss`, `study` and `representative`.

use crate::study::model_choice::{ModelChoice, ModelRequest};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// The cheapest model that meets --precision (Fresnel, the facet model, the tracer, or the
    /// coherent part of Eq. 3 plus the traced lobe), with the reason.
    Auto,
    /// The geometric ray tracer with --rays rays.
    Trace,
    /// The single-bounce facet model at the map's rms facet slope.
    Facet,
    /// The flat surface's Fresnel reflectance.
    Fresnel,
}

#[derive(Debug, Clone, clap::Args)]
pub struct ModelChoiceArgs {
    /// Which model answers for the gloss.
    #[arg(long, value_enum, default_value_t = ModelArg::Trace)]
    pub model: ModelArg,
    /// Relative precision of the gloss that --model auto must reach (three standard errors over
    /// the gloss for a trace: 99.7 % confidence).
    #[arg(long, default_value_t = 0.01)]
    pub precision: f64,
    /// Wavelength of the light, nm (the Rayleigh exponent of Eq. 3 and the coherent part).
    #[arg(long, default_value_t = 550.0)]
    pub wavelength_nm: f64,
    /// The most rays --model auto traces before it answers with the precision it reached.
    #[arg(long, default_value_t = 16_000_000)]
    pub max_rays: usize,
}

impl ModelArg {
    /// The engine's choice.
    pub fn choice(self) -> ModelChoice {
        match self {
            ModelArg::Auto => ModelChoice::Auto,
            ModelArg::Trace => ModelChoice::Trace,
            ModelArg::Facet => ModelChoice::Facet,
            ModelArg::Fresnel => ModelChoice::Fresnel,
        }
    }
}

impl ModelChoiceArgs {
    /// The engine's request, checked.
    pub fn request(&self) -> anyhow::Result<ModelRequest> {
        let request = ModelRequest {
            choice: self.model.choice(),
            precision: self.precision,
            wavelength_m: self.wavelength_nm * 1e-9,
            max_rays: self.max_rays,
        };
        request.validate()?;
        Ok(request)
    }
}
