//! FRT MicroProf reader (FRT GmbH profilometers: MicroProf, FRT Acquire / Mark III).
//!
//! Byte layout (Gwyddion `modules/file/microprof.c`, SurfaceTopography `IO/FRT.py`; checked
//! against the public sample `frt-2.frt`), all little-endian:
//!
//! 1. the 12-byte signature `FRTM_GLIDERV`, a 4-character version (`1.00` or `1.01`) and a `u16`
//!    block count;
//! 2. that many blocks, each a `u16` tag, a size (`u32` in version 1.00, `u64` in 1.01) and the
//!    payload. The blocks read here:
//!    - `0x0066`: `u32` nx, `u32` ny, `u32` bits per point (16: `u16` points, 32: `i32` points);
//!    - `0x0067`: `f64` length x and length y in metres (then offsets, a y factor, the direction);
//!    - `0x006C`: `u32` measuring range, `f64` metres per count;
//!    - `0x0072`: `u32` start of the measurement (Unix time), end, duration;
//!    - `0x0077`: the measurement's name (text);
//!    - `0x000B`: the heights, ny rows of nx points;
//!
//!    other blocks (scan speeds, sensor settings, drift correction...) are skipped by their size.
//!
//! Points whose raw value is 1 are not measured (masked); heights are raw x metres per count.

use super::text_header::unix_time_iso;
use super::{build_map, BinaryReader, FormatError, ReadOptions};
use crate::surface::{HeightMap, Metadata};

const FORMAT: &str = "FRT";
const MAGIC: &[u8] = b"FRTM_GLIDERV";
const TAG_DATA: u16 = 0x000B;
const TAG_GRID: u16 = 0x0066;
const TAG_SIZE: u16 = 0x0067;
const TAG_SCALE: u16 = 0x006C;
const TAG_TIME: u16 = 0x0072;
const TAG_NAME: u16 = 0x0077;
/// Raw value of a point that was not measured.
const UNDEFINED: i64 = 1;

pub(crate) fn detect(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

struct Block<'a> {
    tag: u16,
    payload: &'a [u8],
}

fn blocks(bytes: &[u8]) -> Result<Vec<Block<'_>>, FormatError> {
    let mut r = BinaryReader::new(bytes, FORMAT);
    if r.take(MAGIC.len())? != MAGIC {
        return Err(FormatError::corrupt(
            FORMAT,
            "the file does not start with FRTM_GLIDERV",
        ));
    }
    let version = r.take(4)?;
    let wide_sizes = match version {
        b"1.00" => false,
        b"1.01" => true,
        other => {
            return Err(FormatError::unsupported(
                FORMAT,
                format!(
                    "version '{}' (1.00 and 1.01 are read)",
                    String::from_utf8_lossy(other)
                ),
            ))
        }
    };
    let count = r.u16_le()?;
    // Each block needs at least 6 bytes, so `count` is bounded by the file size.
    let mut out = Vec::with_capacity(usize::from(count).min(r.remaining() / 6));
    for k in 0..count {
        let tag = r.u16_le()?;
        let size = if wide_sizes {
            r.u64_le()?
        } else {
            u64::from(r.u32_le()?)
        };
        let size = usize::try_from(size)
            .ok()
            .filter(|&s| s <= r.remaining())
            .ok_or_else(|| {
                FormatError::truncated(
                    FORMAT,
                    format!(
                        "block {k} (tag 0x{tag:04X}) declares {size} bytes, only {} left",
                        r.remaining()
                    ),
                )
            })?;
        out.push(Block {
            tag,
            payload: r.take(size)?,
        });
    }
    Ok(out)
}

fn find<'a>(blocks: &'a [Block<'a>], tag: u16, what: &str) -> Result<&'a [u8], FormatError> {
    blocks
        .iter()
        .find(|b| b.tag == tag)
        .map(|b| b.payload)
        .ok_or_else(|| {
            FormatError::corrupt(
                FORMAT,
                format!("the file has no {what} block (0x{tag:04X})"),
            )
        })
}

pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let blocks = blocks(bytes)?;
    let mut grid = BinaryReader::new(find(&blocks, TAG_GRID, "grid")?, FORMAT);
    let nx = grid.u32_le()?;
    let ny = grid.u32_le()?;
    let bits = grid.u32_le()?;
    let n = options
        .limits
        .check_grid(FORMAT, u64::from(nx), u64::from(ny))?;
    let point_size = match bits {
        16 => 2,
        32 => 4,
        other => {
            return Err(FormatError::unsupported(
                FORMAT,
                format!("{other} bits per point (16 and 32 are read)"),
            ))
        }
    };
    let mut size = BinaryReader::new(find(&blocks, TAG_SIZE, "scan size")?, FORMAT);
    let length_x = size.f64_le()?;
    let length_y = size.f64_le()?;
    for (axis, length) in [("x", length_x), ("y", length_y)] {
        if !(length.is_finite() && length > 0.0) {
            return Err(FormatError::corrupt(
                FORMAT,
                format!("the scan length along {axis} is {length} m"),
            ));
        }
    }
    let scale_block =
        blocks
            .iter()
            .find(|b| b.tag == TAG_SCALE)
            .ok_or_else(|| FormatError::MissingScale {
                format: FORMAT,
                what: "height scale (block 0x006C)".to_string(),
            })?;
    let mut scale = BinaryReader::new(scale_block.payload, FORMAT);
    let _range = scale.u32_le()?;
    let z_scale = scale.f64_le()?;
    if !(z_scale.is_finite() && z_scale != 0.0) {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the height scale is {z_scale} m per count"),
        ));
    }
    let data = find(&blocks, TAG_DATA, "height data")?;
    let needed = n * point_size;
    let data = data.get(..needed).ok_or_else(|| {
        FormatError::truncated(
            FORMAT,
            format!(
                "the height block holds {} bytes, {nx} x {ny} points need {needed}",
                data.len()
            ),
        )
    })?;
    let heights: Vec<f64> = data
        .chunks_exact(point_size)
        .map(|c| {
            let raw = if point_size == 2 {
                i64::from(u16::from_le_bytes([c[0], c[1]]))
            } else {
                i64::from(i32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            };
            if raw == UNDEFINED {
                f64::NAN
            } else {
                raw as f64 * z_scale
            }
        })
        .collect();
    let title = blocks
        .iter()
        .find(|b| b.tag == TAG_NAME)
        .map(|b| {
            let end = b
                .payload
                .iter()
                .position(|&c| c == 0)
                .unwrap_or(b.payload.len());
            String::from_utf8_lossy(&b.payload[..end])
                .trim()
                .to_string()
        })
        .filter(|t| !t.is_empty());
    let acquired = blocks
        .iter()
        .find(|b| b.tag == TAG_TIME)
        .and_then(|b| b.payload.get(..4))
        .and_then(|s| unix_time_iso(i64::from(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))));
    let metadata = Metadata {
        instrument: Some("FRT MicroProf".to_string()),
        title,
        acquired,
        ..Metadata::default()
    };
    let (nx, ny) = (nx as usize, ny as usize);
    Ok(build_map(
        FORMAT,
        nx,
        ny,
        length_x / nx as f64,
        length_y / ny as f64,
        heights,
    )?
    .with_metadata(metadata))
}
