//! Wyko / Bruker Vision OPD reader (Veeco / Bruker Wyko white-light interferometers: Vision,
//! Vision64, NT and ContourGT series).
//!
//! Byte layout (Gwyddion `modules/file/opdfile.c`, SurfaceTopography `IO/OPD.py`; checked against
//! the public sample `opd-1.opd`), all little-endian:
//!
//! 1. two bytes (a version), then a directory of 24-byte entries: a 16-byte NUL-padded name, `i16`
//!    type, `i32` size, `u16` flags. The first entry, `Directory`, gives the directory's own size
//!    (entries = size / 24);
//! 2. the blocks' contents, one after the other in directory order, right after the directory.
//!    Types: 3 array, 5 short, 6 long, 7 float, 8 double, 12 unsigned short, 2 text (others are
//!    skipped by their size). An array starts with `u16` xres, `u16` yres, `u16` element size
//!    (4: `f32`, 2: `i16`, 1: byte), then the elements column by column: for each x, yres values
//!    from the top row down;
//! 3. scale blocks: `Pixel_size` (float, mm), `Wavelength` (float, nm), optional `Mult` (the
//!    counts per wavelength, default 1) and `Aspect` (dy / dx, default 1).
//!
//! Heights are array value x Wavelength / Mult. Height arrays: `OPD`, `SAMPLE_DATA`, `RAW_DATA`,
//! `RAW DATA`, `Raw`; intensity arrays (`Image`, `Intensity`, `SecArr_0`...) are listed as
//! channels but hold no heights. Invalid points: floats beyond 1e32 in magnitude or not finite,
//! `i16` values of 32766 and above.

use super::channel::{select, ChannelInfo};
use super::{build_map, BinaryReader, FormatError, Limits, ReadOptions};
use crate::surface::{HeightMap, Metadata};

const FORMAT: &str = "OPD";
const ENTRY_SIZE: usize = 24;
const NAME_SIZE: usize = 16;
const TYPE_ARRAY: i16 = 3;
const TYPE_SHORT: i16 = 5;
const TYPE_FLOAT: i16 = 7;
const HEIGHT_ARRAYS: &[&str] = &["OPD", "SAMPLE_DATA", "RAW_DATA", "RAW DATA", "Raw"];
const BAD_FLOAT: f32 = 1e32;
const BAD_INT16: i16 = 32766;

pub(crate) fn detect(bytes: &[u8]) -> bool {
    bytes.get(2..11) == Some(b"Directory".as_slice())
        && bytes
            .get(11..18)
            .is_some_and(|pad| pad.iter().all(|&b| b == 0 || b == b' '))
}

struct Block<'a> {
    name: String,
    kind: i16,
    data: &'a [u8],
}

fn name_of(raw: &[u8]) -> String {
    let end = raw.iter().position(|&b| b == 0).unwrap_or(raw.len());
    String::from_utf8_lossy(&raw[..end]).trim().to_string()
}

fn blocks(bytes: &[u8]) -> Result<Vec<Block<'_>>, FormatError> {
    let mut r = BinaryReader::new(bytes, FORMAT);
    r.skip(2)?;
    let name = name_of(r.take(NAME_SIZE)?);
    if name != "Directory" {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the first block is '{name}', not Directory"),
        ));
    }
    let _kind = r.i16_le()?;
    let dir_size = r.i32_le()?;
    let _flags = r.u16_le()?;
    let dir_size = usize::try_from(dir_size)
        .ok()
        .filter(|s| s % ENTRY_SIZE == 0 && *s >= ENTRY_SIZE)
        .ok_or_else(|| {
            FormatError::corrupt(
                FORMAT,
                format!("the directory size {dir_size} is not a multiple of 24"),
            )
        })?;
    if dir_size > r.remaining() + ENTRY_SIZE {
        return Err(FormatError::truncated(
            FORMAT,
            format!("the directory of {dir_size} bytes runs past the end"),
        ));
    }
    let entries = dir_size / ENTRY_SIZE - 1;
    let mut offset = 2 + dir_size;
    let mut out = Vec::with_capacity(entries);
    for _ in 0..entries {
        let name = name_of(r.take(NAME_SIZE)?);
        let kind = r.i16_le()?;
        let size = r.i32_le()?;
        let _flags = r.u16_le()?;
        if size <= 0 {
            continue;
        }
        let size = size as usize;
        let end = offset
            .checked_add(size)
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| {
                FormatError::truncated(
                    FORMAT,
                    format!("block '{name}' ({size} bytes at offset {offset}) runs past the end"),
                )
            })?;
        out.push(Block {
            name,
            kind,
            data: &bytes[offset..end],
        });
        offset = end;
    }
    Ok(out)
}

fn float_block(blocks: &[Block<'_>], name: &str) -> Result<Option<f64>, FormatError> {
    match blocks.iter().find(|b| b.name == name) {
        None => Ok(None),
        Some(b) if b.kind == TYPE_FLOAT && b.data.len() >= 4 => {
            Ok(Some(f64::from(f32::from_le_bytes([
                b.data[0], b.data[1], b.data[2], b.data[3],
            ]))))
        }
        Some(b) if b.kind == TYPE_SHORT && b.data.len() >= 2 => {
            Ok(Some(f64::from(i16::from_le_bytes([b.data[0], b.data[1]]))))
        }
        Some(b) if b.kind == 12 && b.data.len() >= 2 => {
            Ok(Some(f64::from(u16::from_le_bytes([b.data[0], b.data[1]]))))
        }
        Some(b) => Err(FormatError::corrupt(
            FORMAT,
            format!("block '{}' is of type {}, not a number", b.name, b.kind),
        )),
    }
}

/// The array blocks, as channels.
fn array_channels(blocks: &[Block<'_>]) -> Vec<(ChannelInfo, usize)> {
    blocks
        .iter()
        .enumerate()
        .filter(|(_, b)| b.kind == TYPE_ARRAY)
        .enumerate()
        .map(|(index, (position, b))| {
            let height = HEIGHT_ARRAYS.contains(&b.name.as_str());
            (
                ChannelInfo {
                    index,
                    name: b.name.clone(),
                    unit: Some(if height { "m" } else { "intensity" }.to_string()),
                    topography: height,
                },
                position,
            )
        })
        .collect()
}

pub(crate) fn channels(bytes: &[u8], _limits: &Limits) -> Result<Vec<ChannelInfo>, FormatError> {
    Ok(array_channels(&blocks(bytes)?)
        .into_iter()
        .map(|(c, _)| c)
        .collect())
}

pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let blocks = blocks(bytes)?;
    let arrays = array_channels(&blocks);
    let infos: Vec<ChannelInfo> = arrays.iter().map(|(c, _)| c.clone()).collect();
    let chosen = select(FORMAT, &infos, &options.channel)?;
    let block = &blocks[arrays[chosen].1];
    let pixel_mm =
        float_block(&blocks, "Pixel_size")?.ok_or_else(|| FormatError::MissingScale {
            format: FORMAT,
            what: "pixel size (block Pixel_size)".to_string(),
        })?;
    let wavelength_nm =
        float_block(&blocks, "Wavelength")?.ok_or_else(|| FormatError::MissingScale {
            format: FORMAT,
            what: "wavelength (block Wavelength)".to_string(),
        })?;
    let mult = float_block(&blocks, "Mult")?.unwrap_or(1.0);
    let aspect = float_block(&blocks, "Aspect")?.unwrap_or(1.0);
    let dx = pixel_mm.abs() * 1e-3;
    let dy = dx * aspect;
    let z = wavelength_nm * 1e-9 / mult;
    if !(z.is_finite() && z != 0.0) {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("wavelength {wavelength_nm} nm and Mult {mult} give no height scale"),
        ));
    }
    let mut r = BinaryReader::new(block.data, FORMAT);
    let nx = r.u16_le()?;
    let ny = r.u16_le()?;
    let element = r.u16_le()?;
    let n = options
        .limits
        .check_grid(FORMAT, u64::from(nx), u64::from(ny))?;
    let (nx, ny) = (usize::from(nx), usize::from(ny));
    let size = match element {
        1 | 2 | 4 => usize::from(element),
        other => {
            return Err(FormatError::unsupported(
                FORMAT,
                format!("array elements of {other} bytes"),
            ))
        }
    };
    let data = r.take(n * size)?;
    let mut heights = vec![f64::NAN; n];
    for (k, c) in data.chunks_exact(size).enumerate() {
        let (i, from_top) = (k / ny, k % ny);
        let j = ny - 1 - from_top;
        let value = match size {
            4 => {
                let v = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
                (v.is_finite() && v.abs() < BAD_FLOAT).then(|| f64::from(v))
            }
            2 => {
                let v = i16::from_le_bytes([c[0], c[1]]);
                (v < BAD_INT16).then(|| f64::from(v))
            }
            _ => Some(f64::from(c[0])),
        };
        if let Some(v) = value {
            heights[j * nx + i] = v * z;
        }
    }
    let text = |name: &str| {
        blocks
            .iter()
            .find(|b| b.name == name && b.kind == 2)
            .map(|b| name_of(b.data))
            .filter(|t| !t.is_empty())
    };
    let metadata = Metadata {
        instrument: Some("Wyko / Bruker Vision".to_string()),
        magnification: float_block(&blocks, "Magnification")
            .ok()
            .flatten()
            .filter(|m| m.is_finite() && *m > 0.0),
        title: text("Title"),
        channel: Some(block.name.clone()),
        ..Metadata::default()
    };
    Ok(build_map(FORMAT, nx, ny, dx, dy, heights)?.with_metadata(metadata))
}
