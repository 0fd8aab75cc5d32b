//! Height maps stored as greyscale images: 16-bit (or 8-bit) PNG, and 8/16/32-bit integer or
//! 32/64-bit float TIFF.
//!
//! A PNG exported by Gwyddion carries its scales in text chunks (Gwyddion `image-keys.h`):
//! `Gwy::XReal`, `Gwy::YReal` (the field's real size, so `dx = XReal / nx`), `Gwy::XYUnit`,
//! `Gwy::ZMin` and `Gwy::ZMax` (the heights of grey level 0 and of the largest level, e.g.
//! 65535) and `Gwy::ZUnit`. Without them the spacing comes from [`ReadOptions::spacing`] and
//! the height of one grey level from [`ReadOptions::z_scale`]; a missing one is
//! [`FormatError::MissingScale`]. Float TIFFs without `z_scale` are taken as metres (warned).
//! A grey + alpha image masks the points whose alpha is 0. Colour images are refused.

mod png_text;

use super::ascii_matrix::length_unit::metres_per_unit;
use super::{build_map, FormatError, ReadOptions};
use crate::surface::HeightMap;
use std::io::Cursor;

const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";

/// Whether the bytes start with a PNG or TIFF signature. (The dispatcher checks the same
/// signatures itself and tells PNG from TIFF; this is kept for symmetry with the other readers.)
#[allow(dead_code)]
pub(crate) fn detect(bytes: &[u8]) -> bool {
    bytes.starts_with(PNG_SIGNATURE) || bytes.starts_with(b"II*\0") || bytes.starts_with(b"MM\0*")
}

/// Raw samples as decoded: grey levels with the largest level, or float values.
struct Samples {
    values: Vec<f64>,
    /// Largest grey level (255, 65535...); `None` for float data.
    max_level: Option<f64>,
}

/// Reads a PNG or TIFF height image.
pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    if bytes.starts_with(PNG_SIGNATURE) {
        read_png(bytes, options)
    } else if bytes.starts_with(b"II*\0") || bytes.starts_with(b"MM\0*") {
        read_tiff(bytes, options)
    } else {
        Err(FormatError::corrupt(
            "image",
            "the file starts with neither a PNG nor a TIFF signature",
        ))
    }
}

/// Gwyddion's scale keys of a PNG, when all four of XReal, YReal, ZMin, ZMax are present.
struct GwyddionKeys {
    xreal: f64,
    yreal: f64,
    zmin: f64,
    zmax: f64,
    warnings: Vec<String>,
}

fn gwyddion_keys(
    format: &'static str,
    chunks: &[(String, String)],
) -> Result<Option<GwyddionKeys>, FormatError> {
    let text = |key: &str| {
        chunks
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.trim().to_string())
    };
    let number = |key: &str| -> Result<Option<f64>, FormatError> {
        match text(key) {
            None => Ok(None),
            Some(value) => value.parse::<f64>().map(Some).map_err(|_| {
                FormatError::corrupt(format, format!("{key} = \"{value}\" is not a number"))
            }),
        }
    };
    let (Some(xreal), Some(yreal), Some(zmin), Some(zmax)) = (
        number("Gwy::XReal")?,
        number("Gwy::YReal")?,
        number("Gwy::ZMin")?,
        number("Gwy::ZMax")?,
    ) else {
        return Ok(None);
    };
    let mut warnings = Vec::new();
    let mut unit = |key: &str, what: &str| -> Result<f64, FormatError> {
        match text(key).filter(|u| !u.is_empty()) {
            None => {
                warnings.push(format!("the image states no {what} unit: taken as metres"));
                Ok(1.0)
            }
            Some(unit) => metres_per_unit(&unit).ok_or_else(|| {
                FormatError::not_areal(format, format!("{key} is \"{unit}\", not a length"))
            }),
        }
    };
    let xy = unit("Gwy::XYUnit", "lateral")?;
    let z = unit("Gwy::ZUnit", "height")?;
    let (xreal, yreal) = (xreal.abs() * xy, yreal.abs() * xy);
    if !(xreal > 0.0 && yreal > 0.0 && xreal.is_finite() && yreal.is_finite()) {
        return Err(FormatError::corrupt(
            format,
            format!("Gwy::XReal x Gwy::YReal = {xreal} x {yreal} m is no size"),
        ));
    }
    if !(zmin.is_finite() && zmax.is_finite()) {
        return Err(FormatError::corrupt(
            format,
            "Gwy::ZMin or Gwy::ZMax is not finite",
        ));
    }
    Ok(Some(GwyddionKeys {
        xreal,
        yreal,
        zmin: zmin * z,
        zmax: zmax * z,
        warnings,
    }))
}

fn image_error(format: &'static str, error: image::ImageError) -> FormatError {
    match error {
        image::ImageError::Unsupported(e) => FormatError::unsupported(format, e.to_string()),
        other => FormatError::corrupt(format, other.to_string()),
    }
}

fn read_png(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    const FORMAT: &str = "PNG";
    let (width, height, _depth, _colour) = png_text::header(bytes)
        .ok_or_else(|| FormatError::truncated(FORMAT, "the PNG header (IHDR) is incomplete"))?;
    options
        .limits
        .check_grid(FORMAT, u64::from(width), u64::from(height))?;
    let mut reader = image::ImageReader::with_format(Cursor::new(bytes), image::ImageFormat::Png);
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(options.limits.max_points.saturating_mul(8));
    reader.limits(limits);
    let image = reader.decode().map_err(|e| image_error(FORMAT, e))?;
    let (nx, ny) = (image.width() as usize, image.height() as usize);
    let samples = match image {
        image::DynamicImage::ImageLuma16(buffer) => Samples {
            values: buffer.into_raw().into_iter().map(f64::from).collect(),
            max_level: Some(f64::from(u16::MAX)),
        },
        image::DynamicImage::ImageLuma8(buffer) => Samples {
            values: buffer.into_raw().into_iter().map(f64::from).collect(),
            max_level: Some(f64::from(u8::MAX)),
        },
        image::DynamicImage::ImageLumaA16(buffer) => Samples {
            values: buffer
                .into_raw()
                .chunks_exact(2)
                .map(|p| if p[1] == 0 { f64::NAN } else { f64::from(p[0]) })
                .collect(),
            max_level: Some(f64::from(u16::MAX)),
        },
        image::DynamicImage::ImageLumaA8(buffer) => Samples {
            values: buffer
                .into_raw()
                .chunks_exact(2)
                .map(|p| if p[1] == 0 { f64::NAN } else { f64::from(p[0]) })
                .collect(),
            max_level: Some(f64::from(u8::MAX)),
        },
        other => {
            return Err(FormatError::unsupported(
                FORMAT,
                format!(
                    "a {:?} image: a height image must be greyscale",
                    other.color()
                ),
            ))
        }
    };
    let keys = gwyddion_keys(FORMAT, &png_text::text_chunks(bytes))?;
    let title = png_text::text_chunks(bytes)
        .into_iter()
        .find(|(k, _)| k == "Gwy::Title" || k == "Title")
        .map(|(_, v)| v);
    let mut map = scale(FORMAT, nx, ny, samples, keys, options)?;
    map.metadata.title = title;
    Ok(map)
}

fn tiff_error(error: tiff::TiffError) -> FormatError {
    match error {
        tiff::TiffError::UnsupportedError(e) => FormatError::unsupported("TIFF", e.to_string()),
        tiff::TiffError::LimitsExceeded => {
            FormatError::corrupt("TIFF", "a TIFF buffer is larger than the reading limits")
        }
        other => FormatError::corrupt("TIFF", other.to_string()),
    }
}

fn read_tiff(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    const FORMAT: &str = "TIFF";
    let mut limits = tiff::decoder::Limits::default();
    let max_bytes =
        usize::try_from(options.limits.max_points.saturating_mul(8)).unwrap_or(usize::MAX);
    limits.decoding_buffer_size = max_bytes;
    limits.intermediate_buffer_size = max_bytes.min(limits.intermediate_buffer_size);
    let mut decoder = tiff::decoder::Decoder::new(Cursor::new(bytes))
        .map_err(tiff_error)?
        .with_limits(limits);
    let (width, height) = decoder.dimensions().map_err(tiff_error)?;
    let points = options
        .limits
        .check_grid(FORMAT, u64::from(width), u64::from(height))?;
    match decoder.colortype().map_err(tiff_error)? {
        tiff::ColorType::Gray(_) => {}
        other => {
            return Err(FormatError::unsupported(
                FORMAT,
                format!("a {other:?} image: a height image must be greyscale"),
            ))
        }
    }
    use tiff::decoder::DecodingResult as D;
    fn levels<T: Copy + Into<f64>>(v: Vec<T>, max: f64) -> Samples {
        Samples {
            values: v.into_iter().map(Into::into).collect(),
            max_level: Some(max),
        }
    }
    let samples = match decoder.read_image().map_err(tiff_error)? {
        D::U8(v) => levels(v, f64::from(u8::MAX)),
        D::U16(v) => levels(v, f64::from(u16::MAX)),
        D::U32(v) => levels(v, f64::from(u32::MAX)),
        D::I8(v) => levels(v, f64::from(i8::MAX)),
        D::I16(v) => levels(v, f64::from(i16::MAX)),
        D::I32(v) => levels(v, f64::from(i32::MAX)),
        D::F32(v) => Samples {
            values: v.into_iter().map(f64::from).collect(),
            max_level: None,
        },
        D::F64(v) => Samples {
            values: v,
            max_level: None,
        },
        D::F16(v) => Samples {
            values: v.into_iter().map(f64::from).collect(),
            max_level: None,
        },
        D::U64(_) | D::I64(_) => {
            return Err(FormatError::unsupported(FORMAT, "64-bit integer samples"))
        }
    };
    if samples.values.len() != points {
        return Err(FormatError::corrupt(
            FORMAT,
            format!(
                "{} samples decoded for a {width} x {height} image",
                samples.values.len()
            ),
        ));
    }
    scale(
        FORMAT,
        width as usize,
        height as usize,
        samples,
        None,
        options,
    )
}

/// Turns grey levels into metres with the file's keys, else the caller's options.
fn scale(
    format: &'static str,
    nx: usize,
    ny: usize,
    samples: Samples,
    keys: Option<GwyddionKeys>,
    options: &ReadOptions,
) -> Result<HeightMap, FormatError> {
    let mut warnings = Vec::new();
    let (dx, dy, heights) = if let Some(keys) = keys {
        warnings.extend(keys.warnings);
        let step = match samples.max_level {
            Some(max) => (keys.zmax - keys.zmin) / max,
            None => 1.0,
        };
        let heights = samples
            .values
            .into_iter()
            .map(|v| keys.zmin + step * v)
            .collect();
        (keys.xreal / nx as f64, keys.yreal / ny as f64, heights)
    } else {
        let (dx, dy) = options.spacing.ok_or_else(|| FormatError::MissingScale {
            format,
            what: "lateral spacing (no Gwyddion scale keys)".to_string(),
        })?;
        let z_scale = match (options.z_scale, samples.max_level) {
            (Some(z), _) => z,
            (None, None) => {
                warnings.push("the float image states no height unit: taken as metres".to_string());
                1.0
            }
            (None, Some(_)) => {
                return Err(FormatError::MissingScale {
                    format,
                    what: "height scale (metres per grey level)".to_string(),
                })
            }
        };
        let heights = samples.values.into_iter().map(|v| v * z_scale).collect();
        (dx, dy, heights)
    };
    let mut map = build_map(format, nx, ny, dx, dy, heights)?;
    map.metadata.warnings = warnings;
    Ok(map)
}
