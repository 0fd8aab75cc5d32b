//! gonio: a virtual goniometer for paper and print gloss.
//!
//! The engine reads as the pipeline of Vernhes et al. (Applied Optics 2008):
//! [`surface`] (height maps) → [`formats`] (readers/writers) → [`roughness`] (ISO 25178 parameters)
//! → [`optics`] (Fresnel and analytic models) → [`trace`] (the ray tracer) → [`study`] (grades,
//! magnifications). `app` (the desktop window, behind the default `app` feature) and [`cli`] sit
//! on top; the engine has no GUI dependency and builds without the feature.
#[cfg(feature = "app")]
pub mod app;
pub mod cli;
pub mod formats;
pub mod optics;
pub mod roughness;
pub mod study;
pub mod surface;
pub mod trace;
