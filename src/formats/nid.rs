//! Nanosurf NID reader (Nanosurf AFMs: easyScan 2, FlexAFM, CoreAFM, DriveAFM).
//!
//! Structure (Gwyddion `modules/file/nanosurf.c`, the Nanosurf `nid_reader` of the `nanosurf`
//! Python package; checked against the public sample `nid-1.nid`):
//!
//! - an INI-style text header: `[Section]` lines and `key=value` lines, CR LF ended;
//! - `[DataSet]` lists the groups (`GroupCount`, `Gr0-Name=Scan forward`, `Gr0-Count`) and their
//!   channels (`Gr0-Ch1=DataSet-0:1`); each channel has its own section `[DataSet-0:1]` with
//!   `Points` (nx), `Lines` (ny), `Dim0Range` / `Dim1Range` (scan lengths, `Dim0Unit` m),
//!   `Dim2Name` (e.g. `Z-Axis`), `Dim2Unit`, `Dim2Min`, `Dim2Range`, `SaveMode=Binary`,
//!   `SaveBits` (16 or 32), `SaveSign` (Signed / Unsigned), `SaveOrder` (Intel / Motorola);
//! - `#!` after the header, then the channels' data one after the other, in the order of the
//!   groups and, within a group, of the channel numbers: ny lines of nx integers.
//!
//! A count c (of b bits) is the value Dim2Min + Dim2Range (c - cmin) / 2^b, with cmin the
//! smallest count of the type. A channel is named `Group (Dim2Name)`, e.g. `Scan forward
//! (Z-Axis)`; channels whose unit is a length hold heights.

use super::channel::{select, ChannelInfo};
use super::text_header::length_unit_factor;
use super::{build_map, FormatError, Limits, ReadOptions};
use crate::surface::{HeightMap, Metadata};
use std::collections::HashMap;

const FORMAT: &str = "NID";
const MARKER: &[u8] = b"#!";

pub(crate) fn detect(bytes: &[u8]) -> bool {
    bytes.starts_with(b"[DataSet]")
}

struct Header {
    sections: HashMap<String, HashMap<String, String>>,
    data_start: usize,
}

impl Header {
    fn get(&self, section: &str, key: &str) -> Option<&str> {
        self.sections
            .get(section)?
            .get(&key.to_ascii_lowercase())
            .map(String::as_str)
    }
}

fn header(bytes: &[u8]) -> Result<Header, FormatError> {
    if !detect(bytes) {
        return Err(FormatError::corrupt(
            FORMAT,
            "the file does not start with [DataSet]",
        ));
    }
    let marker = bytes
        .windows(MARKER.len())
        .position(|w| w == MARKER)
        .ok_or_else(|| {
            FormatError::truncated(FORMAT, "the header has no #! marker before the data")
        })?;
    let text: String = bytes[..marker].iter().map(|&b| b as char).collect();
    let mut sections: HashMap<String, HashMap<String, String>> = HashMap::new();
    let mut current = String::new();
    for line in text.lines() {
        let line = line.trim();
        if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            current = name.to_string();
            sections.entry(current.clone()).or_default();
        } else if let Some((key, value)) = line.split_once('=') {
            sections
                .entry(current.clone())
                .or_default()
                .insert(key.trim().to_ascii_lowercase(), value.trim().to_string());
        }
    }
    Ok(Header {
        sections,
        data_start: marker + MARKER.len(),
    })
}

struct Channel {
    info: ChannelInfo,
    nx: u64,
    ny: u64,
    bits: u64,
    signed: bool,
    big_endian: bool,
    offset: u64,
    range: (f64, f64),
    minimum: f64,
    value_factor: Option<f64>,
}

fn parse<T: std::str::FromStr>(
    header: &Header,
    section: &str,
    key: &str,
) -> Result<T, FormatError> {
    let value = header
        .get(section, key)
        .ok_or_else(|| FormatError::corrupt(FORMAT, format!("section [{section}] has no {key}")))?;
    value
        .split_whitespace()
        .next()
        .and_then(|v| v.parse::<T>().ok())
        .ok_or_else(|| {
            FormatError::corrupt(
                FORMAT,
                format!("{key} in [{section}] holds '{value}', not a number"),
            )
        })
}

fn channel_list(header: &Header) -> Result<Vec<Channel>, FormatError> {
    let groups: u64 = parse(header, "DataSet", "GroupCount")?;
    let mut out = Vec::new();
    let mut offset = header.data_start as u64;
    for g in 0..groups.min(1024) {
        let group_name = header
            .get("DataSet", &format!("Gr{g}-Name"))
            .unwrap_or("")
            .to_string();
        let count: u64 = parse(header, "DataSet", &format!("Gr{g}-Count")).unwrap_or(0);
        for c in 0..count.min(1024) {
            let Some(section) = header.get("DataSet", &format!("Gr{g}-Ch{c}")) else {
                continue;
            };
            let section = section.to_string();
            let nx: u64 = parse(header, &section, "Points")?;
            let ny: u64 = parse(header, &section, "Lines")?;
            let bits: u64 = parse(header, &section, "SaveBits")?;
            if header
                .get(&section, "SaveMode")
                .is_some_and(|m| !m.eq_ignore_ascii_case("binary"))
            {
                return Err(FormatError::unsupported(
                    FORMAT,
                    format!("[{section}] is not saved in binary"),
                ));
            }
            if !matches!(bits, 8 | 16 | 32) {
                return Err(FormatError::unsupported(
                    FORMAT,
                    format!("[{section}] has {bits}-bit values (8, 16 and 32 are read)"),
                ));
            }
            let signed = header
                .get(&section, "SaveSign")
                .is_none_or(|s| s.eq_ignore_ascii_case("signed"));
            let big_endian = header
                .get(&section, "SaveOrder")
                .is_some_and(|s| s.eq_ignore_ascii_case("motorola"));
            let unit = header.get(&section, "Dim2Unit").unwrap_or("").to_string();
            let value_name = header.get(&section, "Dim2Name").unwrap_or("").to_string();
            let lateral = |axis: u8| -> Result<f64, FormatError> {
                let range: f64 = parse(header, &section, &format!("Dim{axis}Range"))?;
                let unit = header
                    .get(&section, &format!("Dim{axis}Unit"))
                    .unwrap_or("m");
                let factor = length_unit_factor(unit).ok_or_else(|| {
                    FormatError::unsupported(
                        FORMAT,
                        format!("Dim{axis}Unit '{unit}' in [{section}] is not a length"),
                    )
                })?;
                Ok(range * factor)
            };
            let range = (lateral(0)?, lateral(1)?);
            let minimum: f64 = parse(header, &section, "Dim2Min")?;
            let value_range: f64 = parse(header, &section, "Dim2Range")?;
            let value_factor = length_unit_factor(&unit);
            let name = if group_name.is_empty() {
                value_name.clone()
            } else {
                format!("{group_name} ({value_name})")
            };
            let points = nx
                .checked_mul(ny)
                .and_then(|p| p.checked_mul(bits / 8))
                .ok_or_else(|| {
                    FormatError::corrupt(FORMAT, format!("[{section}] declares {nx} x {ny} points"))
                })?;
            out.push(Channel {
                info: ChannelInfo {
                    index: out.len(),
                    name,
                    unit: Some(unit.clone()),
                    topography: value_factor.is_some(),
                },
                nx,
                ny,
                bits,
                signed,
                big_endian,
                offset,
                range,
                minimum: minimum * length_unit_factor(&unit).unwrap_or(1.0),
                value_factor: value_factor.map(|f| f * value_range),
            });
            offset = offset.saturating_add(points);
        }
    }
    Ok(out)
}

pub(crate) fn channels(bytes: &[u8], _limits: &Limits) -> Result<Vec<ChannelInfo>, FormatError> {
    Ok(channel_list(&header(bytes)?)?
        .into_iter()
        .map(|c| c.info)
        .collect())
}

pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let header = header(bytes)?;
    let list = channel_list(&header)?;
    let infos: Vec<ChannelInfo> = list.iter().map(|c| c.info.clone()).collect();
    let channel = &list[select(FORMAT, &infos, &options.channel)?];
    let n = options.limits.check_grid(FORMAT, channel.nx, channel.ny)?;
    let width = (channel.bits / 8) as usize;
    let start = usize::try_from(channel.offset).unwrap_or(usize::MAX);
    let data = start
        .checked_add(n * width)
        .and_then(|end| bytes.get(start..end))
        .ok_or_else(|| {
            FormatError::truncated(
                FORMAT,
                format!(
                    "channel '{}' needs {} bytes at offset {start}, the file has {}",
                    channel.info.name,
                    n * width,
                    bytes.len()
                ),
            )
        })?;
    let span = channel.value_factor.unwrap_or(f64::NAN) / 2f64.powi(channel.bits as i32);
    let lowest = if channel.signed {
        -(2f64.powi(channel.bits as i32 - 1))
    } else {
        0.0
    };
    let heights: Vec<f64> = data
        .chunks_exact(width)
        .map(|c| {
            let mut b = [0u8; 4];
            b[..width].copy_from_slice(c);
            if channel.big_endian {
                b[..width].reverse();
            }
            let unsigned = u32::from_le_bytes(b);
            let count = if channel.signed {
                let shift = 32 - channel.bits as u32;
                f64::from(((unsigned << shift) as i32) >> shift)
            } else {
                f64::from(unsigned)
            };
            channel.minimum + (count - lowest) * span
        })
        .collect();
    let (nx, ny) = (channel.nx as usize, channel.ny as usize);
    let info = "DataSet-Info";
    let acquired = match (header.get(info, "Date"), header.get(info, "Time")) {
        (Some(d), Some(t)) => Some(format!("{d} {t}")),
        (Some(d), None) => Some(d.to_string()),
        _ => None,
    };
    let metadata = Metadata {
        instrument: Some(match header.get(info, "Head type") {
            Some(head) if !head.is_empty() => format!("Nanosurf {head}"),
            _ => "Nanosurf".to_string(),
        }),
        acquired,
        channel: Some(channel.info.name.clone()),
        ..Metadata::default()
    };
    Ok(build_map(
        FORMAT,
        nx,
        ny,
        channel.range.0 / nx as f64,
        channel.range.1 / ny as f64,
        heights,
    )?
    .with_metadata(metadata))
}
