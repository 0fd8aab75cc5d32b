//! The virtual goniometer's ray tracer (paper Section 4B).
//!
//! [`Heightfield`] turns a map into two facets per cell with a maximum-mipmap pyramid; [`Lamp`] emits
//! the rays; the bounce loop in [`trace`] weights each reflection by Fresnel; [`Receptor`] defines what
//! is collected into a [`TraceResult`].

mod brdf;
mod config;
mod error;
mod fast_math;
mod heightfield;
mod intersect;
mod lamp;
mod local_maximum;
mod masking;
mod paths;
mod pyramid;
mod receptor;
mod reflection;
mod result;
mod tally;
mod tracer;
pub mod warnings;

pub use brdf::{BrdfIncidence, BrdfSample};
pub use config::{TraceConfig, MAX_BOUNCES, MAX_RAYS};
pub use error::TraceError;
pub use heightfield::{EdgeMode, Heightfield, HeightfieldError};
pub use lamp::{direction, Lamp, LampSampling, LatticeShare};
pub use masking::measure_masking;
pub use paths::{trace_paths, RayPath, MAX_PATHS};
pub use receptor::{DiskReceptor, HemisphereBins, HemisphereMap, Receptor, MAX_APERTURE_DEG};
pub use reflection::{fresnel_amplitudes, material_amplitudes, reflect, Polarisation};
pub use result::{LobeStatistics, TraceResult};
pub use tracer::{trace, trace_progressive, PathEnd, CHUNK_RAYS, GROUP_RAYS};
