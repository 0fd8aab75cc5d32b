//! Sensofar PLU reader (Sensofar confocal / interferometric profilers: PLu, PLu neox, S neox,
//! SensoSCAN; also `.apx`).
//!
//! Byte layout (Gwyddion `modules/file/sensofar.c`, SurfaceTopography `IO/PLU.py`; checked against
//! the public sample `plu-1.plu`), all little-endian. The format has no magic number:
//!
//! | offset | field |
//! |---|---|
//! | 0 | acquisition date, 128 characters NUL-padded (e.g. `Fri Mar 10 16:35:59 2023`) |
//! | 128 | `u32` acquisition time (Unix time) |
//! | 132 | comment, 256 characters |
//! | 388 | calibration: `u32` rows, `u32` columns, `u32` N_tall, `f32` dy multiplier, `f32` µm per pixel along x, along y, `f32` offsets x, y, `f32` µm per level, `f32` offset z |
//! | 428 | measurement: `u32` type (0 image, 1 profile, 2 multi-profile, 3 topography, 4 coordinates, 5 thickness), algorithm, method, objective, area type |
//! | 448 | 40 bytes of scan settings (field-of-view or point-scan variant) |
//! | 488 | `u8` restore, `u8` layer count, `u8` version, `u8` hardware, `u8` images, 3 reserved, `u32` decimation |
//! | 500 | the layers: each `u32` rows, `u32` columns, rows x columns `f32` heights in µm, then `f32` min and max |
//!
//! Topography (3) and thickness (5) measurements are read; points of 1000001 µm are not measured
//! (masked). A file is recognised by its self-consistent header: a printable date and the first
//! layer's size equal to the calibration's.

use super::channel::{select, ChannelInfo};
use super::{build_map, BinaryReader, FormatError, Limits, ReadOptions};
use crate::surface::{HeightMap, Metadata};

const FORMAT: &str = "PLU";
const DATE_SIZE: usize = 128;
const COMMENT_OFFSET: usize = 132;
const COMMENT_SIZE: usize = 256;
const CALIBRATION: usize = 388;
const MEASUREMENT: usize = 428;
const LAYER_COUNT: usize = 489;
const LAYERS: usize = 500;
const UNDEFINED_UM: f32 = 1_000_001.0;
const MICROMETRE: f64 = 1e-6;

fn date(bytes: &[u8]) -> Option<String> {
    let field = bytes.get(..DATE_SIZE)?;
    let end = field.iter().position(|&b| b == 0)?;
    let text = &field[..end];
    (text.len() >= 8
        && text.iter().all(|&b| (0x20..0x7f).contains(&b))
        && text.iter().any(u8::is_ascii_digit))
    .then(|| String::from_utf8_lossy(text).trim().to_string())
}

fn u32_at(bytes: &[u8], offset: usize) -> Option<u32> {
    bytes
        .get(offset..offset + 4)
        .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

pub(crate) fn detect(bytes: &[u8]) -> bool {
    if date(bytes).is_none() {
        return false;
    }
    let (Some(rows), Some(cols), Some(layer_rows), Some(layer_cols)) = (
        u32_at(bytes, CALIBRATION),
        u32_at(bytes, CALIBRATION + 4),
        u32_at(bytes, LAYERS),
        u32_at(bytes, LAYERS + 4),
    ) else {
        return false;
    };
    // The layer need not fit: a truncated file is still recognised (and reported as truncated).
    rows > 0 && cols > 0 && rows == layer_rows && cols == layer_cols
}

struct Layer {
    rows: u32,
    cols: u32,
    start: usize,
}

struct Header {
    date: String,
    comment: String,
    um_per_pixel_x: f32,
    um_per_pixel_y: f32,
    kind: u32,
    layers: Vec<Layer>,
}

fn header(bytes: &[u8]) -> Result<Header, FormatError> {
    let date = date(bytes).ok_or_else(|| {
        FormatError::corrupt(FORMAT, "the header does not start with a printable date")
    })?;
    let mut r = BinaryReader::new(bytes, FORMAT);
    r.seek(COMMENT_OFFSET)?;
    let comment = r.fixed_string(COMMENT_SIZE)?;
    r.seek(CALIBRATION + 16)?;
    let um_per_pixel_x = r.f32_le()?;
    let um_per_pixel_y = r.f32_le()?;
    r.seek(MEASUREMENT)?;
    let kind = r.u32_le()?;
    r.seek(LAYER_COUNT)?;
    let count = r.u8()?;
    r.seek(LAYERS)?;
    let mut layers = Vec::with_capacity(usize::from(count));
    for k in 0..count.max(1) {
        let rows = r.u32_le()?;
        let cols = r.u32_le()?;
        let start = r.position();
        let points = u64::from(rows) * u64::from(cols);
        let size = points.saturating_mul(4).saturating_add(8);
        if size > r.remaining() as u64 {
            if k == 0 {
                return Err(FormatError::truncated(
                    FORMAT,
                    format!(
                        "layer 0 declares {cols} x {rows} points, more than the {} bytes left",
                        r.remaining()
                    ),
                ));
            }
            // A later layer cut off: keep the complete ones.
            break;
        }
        r.skip(size as usize)?;
        layers.push(Layer { rows, cols, start });
    }
    Ok(Header {
        date,
        comment,
        um_per_pixel_x,
        um_per_pixel_y,
        kind,
        layers,
    })
}

fn layer_channels(header: &Header) -> Vec<ChannelInfo> {
    header
        .layers
        .iter()
        .enumerate()
        .map(|(index, _)| ChannelInfo {
            index,
            name: format!("layer{index}"),
            unit: Some("µm".to_string()),
            topography: matches!(header.kind, 3 | 5),
        })
        .collect()
}

pub(crate) fn channels(bytes: &[u8], _limits: &Limits) -> Result<Vec<ChannelInfo>, FormatError> {
    Ok(layer_channels(&header(bytes)?))
}

pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let header = header(bytes)?;
    match header.kind {
        3 | 5 => {}
        1 | 2 | 4 => {
            return Err(FormatError::not_areal(
                FORMAT,
                format!("measurement type {} (profiles or coordinates)", header.kind),
            ))
        }
        0 => {
            return Err(FormatError::not_areal(
                FORMAT,
                "an intensity image, not a topography",
            ))
        }
        other => {
            return Err(FormatError::unsupported(
                FORMAT,
                format!("measurement type {other}"),
            ))
        }
    }
    let channels = layer_channels(&header);
    let chosen = select(FORMAT, &channels, &options.channel)?;
    let layer = &header.layers[chosen];
    let n = options
        .limits
        .check_grid(FORMAT, u64::from(layer.cols), u64::from(layer.rows))?;
    for (axis, size) in [("x", header.um_per_pixel_x), ("y", header.um_per_pixel_y)] {
        if !(size.is_finite() && size > 0.0) {
            return Err(FormatError::corrupt(
                FORMAT,
                format!("the pixel size along {axis} is {size} µm"),
            ));
        }
    }
    let mut r = BinaryReader::new(bytes, FORMAT);
    r.seek(layer.start)?;
    let heights: Vec<f64> = r
        .take(4 * n)?
        .chunks_exact(4)
        .map(|c| {
            let v = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
            if v == UNDEFINED_UM {
                f64::NAN
            } else {
                f64::from(v) * MICROMETRE
            }
        })
        .collect();
    let metadata = Metadata {
        instrument: Some("Sensofar".to_string()),
        title: (!header.comment.is_empty()).then(|| header.comment.clone()),
        acquired: Some(header.date.clone()),
        channel: Some(channels[chosen].name.clone()),
        ..Metadata::default()
    };
    Ok(build_map(
        FORMAT,
        layer.cols as usize,
        layer.rows as usize,
        f64::from(header.um_per_pixel_x) * MICROMETRE,
        f64::from(header.um_per_pixel_y) * MICROMETRE,
        heights,
    )?
    .with_metadata(metadata))
}
