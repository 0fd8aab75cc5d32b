//! Height maps: the measured (or synthesised) topography every later stage works on.
//!
//! Conventions (docs/conventions.md): x runs along columns (index `i`, spacing `dx`),
//! y along rows (index `j`, spacing `dy`), z up; all lengths in metres. Masked (non-measured) points are
//! stored as NaN and are never used as numbers.

mod error;
mod fill;
mod height_map;
mod levelling;
mod resample;
pub mod synthesis;
mod units;
pub(crate) mod valid_sums;
mod window;

pub use error::SurfaceError;
pub use fill::FillMethod;
pub use height_map::{HeightMap, Metadata, MAX_LENGTH_M, MIN_SPACING_M};
pub use levelling::{Levelling, Plane};
pub use units::{format_length, format_length_pair, LengthUnit};
