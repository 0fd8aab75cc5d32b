//! Molecular Imaging / Agilent / Keysight MI reader (PicoView, PicoScan AFM images).
//!
//! Structure (Gwyddion `modules/file/mifile.c`, SurfaceTopography `IO/MI.py`; checked against the
//! public sample `mi-1.mi`):
//!
//! - a text header of lines with a 14-character key column and the value after it
//!   (`xPixels       256`); the first line is `fileType      Image` (spectroscopy files hold
//!   no image);
//! - file-wide keys: `xPixels`, `yPixels`, `xLength`, `yLength` (metres), `dateAcquired`;
//! - one section per channel ("buffer"), opened by `bufferLabel` (e.g. `Topography`), with
//!   `bufferRange` and `bufferUnit` (e.g. `um`);
//! - the line `data          BINARY` (16-bit) or `BINARY_32` (32-bit) ends the header
//!   (`ASCII` data is not read);
//! - the buffers' data one after the other: yPixels lines of xPixels little-endian `i16` or
//!   `i32` counts, the last line first (the image's top).
//!
//! A count c is c / 32768 x bufferRange (c / 2^31 for 32-bit data) in bufferUnit; channels whose
//! unit is a length hold heights.

use super::channel::{select, ChannelInfo};
use super::text_header::length_unit_factor;
use super::{build_map, FormatError, Limits, ReadOptions};
use crate::surface::{HeightMap, Metadata};

const FORMAT: &str = "MI";
const KEY_WIDTH: usize = 14;

pub(crate) fn detect(bytes: &[u8]) -> bool {
    bytes.starts_with(b"fileType")
}

struct Buffer {
    label: String,
    range: Option<f64>,
    unit: String,
}

struct Header {
    keys: Vec<(String, String)>,
    buffers: Vec<Buffer>,
    bytes_per_count: usize,
    data_start: usize,
}

impl Header {
    fn get(&self, key: &str) -> Option<&str> {
        self.keys
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

fn header(bytes: &[u8]) -> Result<Header, FormatError> {
    if !detect(bytes) {
        return Err(FormatError::corrupt(
            FORMAT,
            "the file does not start with fileType",
        ));
    }
    let mut keys = Vec::new();
    let mut buffers: Vec<Buffer> = Vec::new();
    let mut position = 0usize;
    loop {
        let rest = &bytes[position..];
        let Some(end) = rest.iter().position(|&b| b == b'\n') else {
            return Err(FormatError::truncated(
                FORMAT,
                "the header ends before its data line",
            ));
        };
        let line: String = rest[..end].iter().map(|&b| b as char).collect();
        position += end + 1;
        let line = line.trim_end_matches('\r');
        if line.starts_with(' ') || line.is_empty() {
            continue;
        }
        let split = line
            .char_indices()
            .nth(KEY_WIDTH)
            .map_or(line.len(), |(k, _)| k);
        let key = line[..split].trim().to_string();
        let value = line[split..].trim().to_string();
        match key.as_str() {
            "bufferLabel" => buffers.push(Buffer {
                label: value,
                range: None,
                unit: String::new(),
            }),
            "bufferRange" | "bufferUnit" if !buffers.is_empty() => {
                let buffer = buffers.last_mut().expect("checked non-empty");
                if key == "bufferRange" {
                    buffer.range = value.parse::<f64>().ok().filter(|r| r.is_finite());
                } else {
                    buffer.unit = value;
                }
            }
            "data" => {
                let bytes_per_count = match value.as_str() {
                    "BINARY" | "" => 2,
                    "BINARY_32" => 4,
                    other => {
                        return Err(FormatError::unsupported(
                            FORMAT,
                            format!("data stored as '{other}' (BINARY and BINARY_32 are read)"),
                        ))
                    }
                };
                let header = Header {
                    keys,
                    buffers,
                    bytes_per_count,
                    data_start: position,
                };
                return match header.get("fileType") {
                    Some("Image") => Ok(header),
                    Some(other) => Err(FormatError::not_areal(
                        FORMAT,
                        format!("a '{other}' file, not an image"),
                    )),
                    None => Err(FormatError::corrupt(FORMAT, "the header has no fileType")),
                };
            }
            _ => keys.push((key, value)),
        }
    }
}

fn infos(header: &Header) -> Vec<ChannelInfo> {
    header
        .buffers
        .iter()
        .enumerate()
        .map(|(index, b)| ChannelInfo {
            index,
            name: b.label.clone(),
            unit: Some(b.unit.clone()),
            topography: length_unit_factor(&b.unit).is_some() && b.range.is_some(),
        })
        .collect()
}

pub(crate) fn channels(bytes: &[u8], _limits: &Limits) -> Result<Vec<ChannelInfo>, FormatError> {
    Ok(infos(&header(bytes)?))
}

fn number<T: std::str::FromStr>(header: &Header, key: &str) -> Result<T, FormatError> {
    let value = header
        .get(key)
        .ok_or_else(|| FormatError::corrupt(FORMAT, format!("the header has no {key}")))?;
    value
        .trim()
        .parse::<T>()
        .map_err(|_| FormatError::corrupt(FORMAT, format!("{key} holds '{value}', not a number")))
}

pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let header = header(bytes)?;
    let channels = infos(&header);
    let chosen = select(FORMAT, &channels, &options.channel)?;
    let buffer = &header.buffers[chosen];
    let nx: u64 = number(&header, "xPixels")?;
    let ny: u64 = number(&header, "yPixels")?;
    let n = options.limits.check_grid(FORMAT, nx, ny)?;
    let length_x: f64 = number(&header, "xLength")?;
    let length_y: f64 = number(&header, "yLength")?;
    for (axis, length) in [("x", length_x), ("y", length_y)] {
        if !(length.is_finite() && length > 0.0) {
            return Err(FormatError::corrupt(
                FORMAT,
                format!("{axis}Length is {length} m"),
            ));
        }
    }
    let width = header.bytes_per_count;
    let block = n * width;
    let start = chosen
        .checked_mul(block)
        .and_then(|o| o.checked_add(header.data_start))
        .unwrap_or(usize::MAX);
    let data = start
        .checked_add(block)
        .and_then(|end| bytes.get(start..end))
        .ok_or_else(|| {
            FormatError::truncated(
                FORMAT,
                format!(
                    "channel '{}' needs {block} bytes at offset {start}, the file has {}",
                    buffer.label,
                    bytes.len()
                ),
            )
        })?;
    let full_scale = if width == 4 { 2_147_483_648.0 } else { 32768.0 };
    let per_count = buffer.range.unwrap_or(f64::NAN)
        * length_unit_factor(&buffer.unit).unwrap_or(f64::NAN)
        / full_scale;
    let (nx, ny) = (nx as usize, ny as usize);
    let mut heights = vec![0.0; n];
    for (k, c) in data.chunks_exact(width).enumerate() {
        let count = if width == 2 {
            f64::from(i16::from_le_bytes([c[0], c[1]]))
        } else {
            f64::from(i32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        };
        let (row, column) = (k / nx, k % nx);
        heights[(ny - 1 - row) * nx + column] = count * per_count;
    }
    let metadata = Metadata {
        instrument: Some(match header.get("version") {
            Some(v) if !v.is_empty() => format!("Molecular Imaging / Agilent ({v})"),
            _ => "Molecular Imaging / Agilent".to_string(),
        }),
        acquired: header
            .get("dateAcquired")
            .map(str::to_string)
            .filter(|d| !d.is_empty()),
        title: header
            .get("comment")
            .map(str::to_string)
            .filter(|d| !d.is_empty()),
        channel: Some(buffer.label.clone()),
        ..Metadata::default()
    };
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
