//! Bruker (Digital Instruments / Veeco) Nanoscope reader: `.spm`, `.000`, `.001`... files of
//! Nanoscope III to V, Dimension, MultiMode and Icon AFMs (header versions 4.3 and later, and
//! the 4.x "Z scale" lines without a soft scale).
//!
//! Structure (the Nanoscope file format description of Digital Instruments, Gwyddion
//! `modules/file/nanoscope.c`, SurfaceTopography `IO/DI.py`; checked against the public samples
//! `di-1.di` and `di-3.di`):
//!
//! - a text header of lines `\key: value` in sections opened by `\*Section name` (`\*File list`
//!   first), ending with `\*File list end`;
//! - one `\*Ciao image list` (or `\*Image list`) section per channel: `Data offset`, `Data length`,
//!   `Bytes/pixel` (2 or 4), `Samps/line` (nx), `Number of lines` (ny), `Scan Size: 10 10 ~m`,
//!   `@2:Image Data: S [ZSensor] "Height Sensor"` (the channel) and `@2:Z scale: V [Sens. Zsens]
//!   (0.0067 V/LSB) 2.91 V` (the hard scale: full-scale value H in volts for the 16-bit range);
//! - the soft scale named in brackets, `@Sens. Zsens: V 20.8 nm/V`, in the scanner sections
//!   (`\*Scanner list`, `\*Ciao scan list`);
//! - the data: little-endian `i16` or `i32` counts at `Data offset`, rows from the bottom of
//!   the image up.
//!
//! The height of a count c is c x H / 65536 x soft scale, divided by another 65536 for 4-byte
//! data. A Z scale without brackets gives the height unit itself (`(0.1 nm/LSB) 6553.6 nm`).
//! Channels whose soft scale is not a length (phase in degrees, amplitude in mV) are listed but
//! hold no heights.

use super::channel::{select, ChannelInfo};
use super::text_header::{leading_number, length_unit_factor};
use super::{build_map, FormatError, Limits, ReadOptions};
use crate::surface::{HeightMap, Metadata};

const FORMAT: &str = "Nanoscope";
const END: &str = "\\*File list end";

pub(crate) fn detect(bytes: &[u8]) -> bool {
    bytes.starts_with(b"\\*File list") || bytes.starts_with(b"?*File list")
}

struct Section {
    name: String,
    entries: Vec<(String, String)>,
}

impl Section {
    fn get(&self, key: &str) -> Option<&str> {
        self.entries
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(key))
            .map(|(_, v)| v.as_str())
    }
}

fn sections(bytes: &[u8]) -> Result<Vec<Section>, FormatError> {
    if !detect(bytes) {
        return Err(FormatError::corrupt(
            FORMAT,
            "the file does not start with \\*File list",
        ));
    }
    let mut out: Vec<Section> = Vec::new();
    let mut ended = false;
    for raw in bytes.split(|&b| b == b'\n') {
        let line: String = raw.iter().map(|&b| b as char).collect();
        let line = line.trim_end_matches(['\r', '\u{1a}']).trim();
        if line.eq_ignore_ascii_case(END) {
            ended = true;
            break;
        }
        let line = line
            .strip_prefix('?')
            .map(|l| format!("\\{l}"))
            .unwrap_or_else(|| line.to_string());
        if let Some(name) = line.strip_prefix("\\*") {
            out.push(Section {
                name: name.trim().to_string(),
                entries: Vec::new(),
            });
        } else if let Some(entry) = line.strip_prefix('\\') {
            // "\@2:Z scale: V ..." : the key may hold a colon, the separator is ": ".
            let (key, value) = entry
                .split_once(": ")
                .or_else(|| entry.strip_suffix(':').map(|k| (k, "")))
                .unwrap_or((entry, ""));
            if let Some(section) = out.last_mut() {
                section
                    .entries
                    .push((key.trim().to_string(), value.trim().to_string()));
            }
        } else if line.is_empty() {
            continue;
        } else {
            return Err(FormatError::corrupt(
                FORMAT,
                "a header line does not start with a backslash (or the header has no \\*File list end)",
            ));
        }
    }
    if !ended {
        return Err(FormatError::truncated(
            FORMAT,
            "the header has no \\*File list end line",
        ));
    }
    Ok(out)
}

/// One image section, parsed.
struct Image {
    info: ChannelInfo,
    offset: u64,
    bytes_per_point: u64,
    nx: u64,
    ny: u64,
    size: Option<(f64, f64)>,
    /// Metres per count, for channels holding heights.
    metres_per_count: Option<f64>,
}

fn number(section: &Section, key: &str) -> Result<u64, FormatError> {
    let value = section
        .get(key)
        .ok_or_else(|| FormatError::corrupt(FORMAT, format!("an image section has no '{key}'")))?;
    value
        .split_whitespace()
        .next()
        .and_then(|v| v.parse::<u64>().ok())
        .ok_or_else(|| {
            FormatError::corrupt(
                FORMAT,
                format!("'{key}' holds '{value}', not a whole number"),
            )
        })
}

/// `10 10 ~m` or `500 nm`: the scan lengths in metres (one number: a square scan).
fn scan_size(value: &str) -> Option<(f64, Option<f64>)> {
    let (x, rest) = leading_number(value)?;
    let (y, rest) = match leading_number(rest) {
        Some((y, rest)) => (Some(y), rest),
        None => (None, rest),
    };
    let factor = length_unit_factor(rest.trim())?;
    Some((x * factor, y.map(|y| y * factor)))
}

/// Volts per unit of a voltage unit.
fn volt_factor(unit: &str) -> Option<f64> {
    Some(match unit.trim() {
        "V" => 1.0,
        "mV" => 1e-3,
        "uV" | "µV" | "~V" => 1e-6,
        _ => return None,
    })
}

/// The soft scale `V 20.8 nm/V` of `quantity` in the scanner sections: (value, unit, per-unit).
fn soft_scale<'a>(sections: &'a [Section], quantity: &str) -> Option<(f64, &'a str, &'a str)> {
    let key = format!("@{quantity}");
    let value = sections
        .iter()
        .filter(|s| !s.name.to_ascii_lowercase().contains("image list"))
        .find_map(|s| s.get(&key))?;
    let value = value.trim().strip_prefix('V').unwrap_or(value);
    let (scale, unit) = leading_number(value)?;
    let (numerator, denominator) = unit.trim().split_once('/')?;
    Some((scale, numerator, denominator))
}

/// Metres per count and the unit of a channel from its `@2:Z scale` line.
fn z_scale(
    sections: &[Section],
    line: &str,
    bytes_per_point: u64,
) -> (Option<f64>, Option<String>) {
    let binary = if bytes_per_point == 4 { 65536.0 } else { 1.0 };
    let line = line.trim();
    let line = line.strip_prefix('V').unwrap_or(line).trim();
    let (quantity, rest) = match line.strip_prefix('[') {
        Some(rest) => match rest.split_once(']') {
            Some((q, rest)) => (Some(q.trim()), rest),
            None => return (None, None),
        },
        None => (None, line),
    };
    // Skip "(x unit/LSB)".
    let rest = match rest.trim().strip_prefix('(') {
        Some(inner) => match inner.split_once(')') {
            Some((_, after)) => after,
            None => return (None, None),
        },
        None => rest,
    };
    let Some((hard, hard_unit)) = leading_number(rest) else {
        return (None, None);
    };
    let hard_unit = hard_unit.trim();
    match quantity {
        None => {
            // The hard value is already in the height unit.
            let unit = hard_unit.to_string();
            let per_count = length_unit_factor(hard_unit).map(|f| hard / 65536.0 * f / binary);
            (per_count, Some(unit))
        }
        Some(quantity) => {
            let Some((soft, numerator, denominator)) = soft_scale(sections, quantity) else {
                return (None, Some(hard_unit.to_string()));
            };
            let unit = numerator.to_string();
            let hard_in_soft = match (volt_factor(hard_unit), volt_factor(denominator)) {
                (Some(h), Some(d)) => Some(h / d),
                _ if hard_unit == denominator => Some(1.0),
                _ => None,
            };
            let per_count = match (length_unit_factor(numerator), hard_in_soft) {
                (Some(length), Some(conversion)) => {
                    Some(hard / 65536.0 * conversion * soft * length / binary)
                }
                _ => None,
            };
            (per_count, Some(unit))
        }
    }
}

fn images(sections: &[Section]) -> Result<Vec<Image>, FormatError> {
    let fallback_size = sections
        .iter()
        .filter(|s| {
            s.name.eq_ignore_ascii_case("Ciao scan list")
                || s.name.eq_ignore_ascii_case("Scan list")
        })
        .find_map(|s| s.get("Scan Size"))
        .and_then(scan_size);
    let mut out = Vec::new();
    for section in sections.iter().filter(|s| {
        s.name.eq_ignore_ascii_case("Ciao image list") || s.name.eq_ignore_ascii_case("Image list")
    }) {
        let index = out.len();
        let bytes_per_point = number(section, "Bytes/pixel")?;
        let nx = number(section, "Samps/line")?;
        let ny = number(section, "Number of lines")?;
        let offset = number(section, "Data offset")?;
        let name_line = section
            .get("@2:Image Data")
            .or_else(|| section.get("Image Data"))
            .unwrap_or("");
        let name = name_line
            .split_once('[')
            .and_then(|(_, rest)| rest.split_once(']'))
            .map(|(n, _)| n.trim().to_string())
            .or_else(|| name_line.split('"').nth(1).map(|n| n.trim().to_string()))
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| format!("image {index}"));
        let (metres_per_count, unit) =
            match section.get("@2:Z scale").or_else(|| section.get("Z scale")) {
                Some(line) => z_scale(sections, line, bytes_per_point),
                None => (None, None),
            };
        let metres_per_count = metres_per_count.filter(|m| m.is_finite() && *m != 0.0);
        let size = section
            .get("Scan Size")
            .and_then(scan_size)
            .or(fallback_size)
            .map(|(x, y)| (x, y.unwrap_or(x * ny as f64 / nx.max(1) as f64)));
        out.push(Image {
            info: ChannelInfo {
                index,
                name,
                unit,
                topography: metres_per_count.is_some(),
            },
            offset,
            bytes_per_point,
            nx,
            ny,
            size,
            metres_per_count,
        });
    }
    Ok(out)
}

pub(crate) fn channels(bytes: &[u8], _limits: &Limits) -> Result<Vec<ChannelInfo>, FormatError> {
    Ok(images(&sections(bytes)?)?
        .into_iter()
        .map(|i| i.info)
        .collect())
}

pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let sections = sections(bytes)?;
    let images = images(&sections)?;
    if images.is_empty() {
        return Err(FormatError::not_areal(
            FORMAT,
            "the header describes no image",
        ));
    }
    let infos: Vec<ChannelInfo> = images.iter().map(|i| i.info.clone()).collect();
    let image = &images[select(FORMAT, &infos, &options.channel)?];
    let n = options.limits.check_grid(FORMAT, image.nx, image.ny)?;
    let width = match image.bytes_per_point {
        2 => 2usize,
        4 => 4,
        other => {
            return Err(FormatError::unsupported(
                FORMAT,
                format!("{other} bytes per point (2 and 4 are read)"),
            ))
        }
    };
    let (sx, sy) = image.size.ok_or_else(|| FormatError::MissingScale {
        format: FORMAT,
        what: "scan size in a length unit".to_string(),
    })?;
    if !(sx.is_finite() && sx > 0.0 && sy.is_finite() && sy > 0.0) {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the scan size is {sx} x {sy} m"),
        ));
    }
    let per_count = image.metres_per_count.unwrap_or(f64::NAN);
    let start = usize::try_from(image.offset).unwrap_or(usize::MAX);
    let data = start
        .checked_add(n * width)
        .and_then(|end| bytes.get(start..end))
        .ok_or_else(|| {
            FormatError::truncated(
                FORMAT,
                format!(
                    "channel '{}' needs {} bytes at offset {}, the file has {}",
                    image.info.name,
                    n * width,
                    image.offset,
                    bytes.len()
                ),
            )
        })?;
    let (nx, ny) = (image.nx as usize, image.ny as usize);
    let mut heights = vec![0.0; n];
    for (k, c) in data.chunks_exact(width).enumerate() {
        let count = if width == 2 {
            f64::from(i16::from_le_bytes([c[0], c[1]]))
        } else {
            f64::from(i32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        };
        // Rows are stored from the bottom up.
        let (row, column) = (k / nx, k % nx);
        heights[(ny - 1 - row) * nx + column] = count * per_count;
    }
    let find = |section: &str, key: &str| {
        sections
            .iter()
            .filter(|s| s.name.eq_ignore_ascii_case(section))
            .find_map(|s| s.get(key))
            .map(str::to_string)
            .filter(|v| !v.is_empty())
    };
    let equipment =
        find("Equipment list", "Microscope").or_else(|| find("Equipment list", "Description"));
    let metadata = Metadata {
        instrument: Some(match equipment {
            Some(model) => format!("Bruker {model}"),
            None => "Bruker Nanoscope".to_string(),
        }),
        acquired: find("File list", "Date"),
        channel: Some(image.info.name.clone()),
        ..Metadata::default()
    };
    Ok(build_map(FORMAT, nx, ny, sx / nx as f64, sy / ny as f64, heights)?.with_metadata(metadata))
}
