//! Readers and writers for the file formats users' instruments write.
//!
//! Every reader takes the whole file as bytes, detects its format from the content (the extension is
//! only a tie-breaker), checks dimensions against [`Limits`] before allocating, and returns a
//! [`HeightMap`] in metres whose non-measured points are masked. Nothing here panics on bad input.

mod al3d;
mod ascii_matrix;
mod atomic_write;
mod binary_reader;
mod error;
mod gwy;
mod gwyddion_ascii;
mod height_image;
mod limits;
mod measured_curve;
mod sdf;
mod sur;
mod x3p;
mod x3p_writer;
mod xyz;

pub use atomic_write::write_atomically;
pub use binary_reader::BinaryReader;
pub use error::FormatError;
pub use limits::Limits;
pub use measured_curve::{parse_measured_csv, MeasuredCurve, MeasuredCurveError};
pub use x3p_writer::{write_x3p, x3p_bytes};

use crate::surface::HeightMap;
use std::path::Path;

/// The formats gonio reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Alicona InfiniteFocus `.al3d`.
    Al3d,
    /// ISO 25178-72 XML 3D surface profile `.x3p` (a zip archive).
    X3p,
    /// Digital Surf `.sur`.
    Sur,
    /// ISO 25178-71 surface data file `.sdf` (ASCII or binary).
    Sdf,
    /// Gwyddion native `.gwy`.
    Gwy,
    /// Gwyddion "ASCII data matrix" export with its `# Width:` header.
    GwyddionAscii,
    /// Plain whitespace- or comma-separated matrix of heights.
    AsciiMatrix,
    /// `x y z` triplets on a regular grid.
    Xyz,
    /// 16-bit grey PNG height image.
    Png,
    /// TIFF height image.
    Tiff,
}

impl Format {
    /// Name shown to users.
    pub fn name(self) -> &'static str {
        match self {
            Format::Al3d => "AL3D",
            Format::X3p => "X3P",
            Format::Sur => "SUR",
            Format::Sdf => "SDF",
            Format::Gwy => "GWY",
            Format::GwyddionAscii => "Gwyddion ASCII",
            Format::AsciiMatrix => "ASCII matrix",
            Format::Xyz => "XYZ",
            Format::Png => "PNG",
            Format::Tiff => "TIFF",
        }
    }
}

/// What the caller knows that a file may not say.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadOptions {
    /// Lateral spacing (dx, dy) in metres for formats that store none (ASCII matrix, images).
    /// Formats that store a spacing ignore it.
    pub spacing: Option<(f64, f64)>,
    /// Metres per height unit for formats that store no height scale (ASCII matrix, images
    /// without Gwyddion scale keys). Default: heights are taken as metres for text, and an image is
    /// refused without it.
    pub z_scale: Option<f64>,
    /// Limits for untrusted input.
    pub limits: Limits,
}

/// Detects the format from the first bytes of the file and, as a tie-breaker, the extension.
pub fn detect_format(bytes: &[u8], extension: Option<&str>) -> Option<Format> {
    let ext = extension.map(|e| e.to_ascii_lowercase());
    // Binary magic numbers first: they are unambiguous.
    if al3d::detect(bytes) {
        return Some(Format::Al3d);
    }
    if x3p::detect(bytes) {
        return Some(Format::X3p);
    }
    if sur::detect(bytes) {
        return Some(Format::Sur);
    }
    if gwy::detect(bytes) {
        return Some(Format::Gwy);
    }
    if sdf::detect(bytes) {
        return Some(Format::Sdf);
    }
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        return Some(Format::Png);
    }
    if bytes.starts_with(b"II*\0") || bytes.starts_with(b"MM\0*") {
        return Some(Format::Tiff);
    }
    if gwyddion_ascii::detect(bytes) {
        return Some(Format::GwyddionAscii);
    }
    if xyz::detect(bytes) && ext.as_deref() != Some("asc") {
        return Some(Format::Xyz);
    }
    if ascii_matrix::detect(bytes) {
        return Some(Format::AsciiMatrix);
    }
    None
}

/// Reads a height map from bytes, detecting the format.
pub fn read_bytes(
    bytes: &[u8],
    extension: Option<&str>,
    options: &ReadOptions,
) -> Result<HeightMap, FormatError> {
    let format = detect_format(bytes, extension).ok_or_else(|| FormatError::UnknownFormat {
        hint: if bytes.is_empty() {
            " (the file is empty)".to_string()
        } else {
            String::new()
        },
    })?;
    read_format(format, bytes, options)
}

/// Reads a height map from bytes in a known format.
pub fn read_format(
    format: Format,
    bytes: &[u8],
    options: &ReadOptions,
) -> Result<HeightMap, FormatError> {
    let mut map = match format {
        Format::Al3d => al3d::read(bytes, options),
        Format::X3p => x3p::read(bytes, options),
        Format::Sur => sur::read(bytes, options),
        Format::Sdf => sdf::read(bytes, options),
        Format::Gwy => gwy::read(bytes, options),
        Format::GwyddionAscii => gwyddion_ascii::read(bytes, options),
        Format::AsciiMatrix => ascii_matrix::read(bytes, options),
        Format::Xyz => xyz::read(bytes, options),
        Format::Png | Format::Tiff => height_image::read(bytes, options),
    }?;
    if map.valid_count() == 0 {
        return Err(FormatError::Surface {
            format: format.name(),
            problem: crate::surface::SurfaceError::TooFewValidPoints {
                valid: 0,
                operation: "a height map",
            },
        });
    }
    map.metadata
        .source_format
        .get_or_insert_with(|| format.name().to_string());
    Ok(map)
}

/// Reads a height map from a file, detecting the format from its content.
pub fn load(path: impl AsRef<Path>, options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|reason| FormatError::Io {
        path: path.display().to_string(),
        reason,
    })?;
    let extension = path.extension().and_then(|e| e.to_str());
    read_bytes(&bytes, extension, options)
}

/// Helper for readers: builds the map, turning a surface error into a format error.
pub(crate) fn build_map(
    format: &'static str,
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    heights: Vec<f64>,
) -> Result<HeightMap, FormatError> {
    HeightMap::new(nx, ny, dx, dy, heights)
        .map_err(|problem| FormatError::Surface { format, problem })
}
