//! Zygo MetroPro DAT reader (Zygo interferometers: NewView, GPI, Verifire, ZeGage).
//!
//! Byte layout (MetroPro Reference Guide, section "Data file format"; Gwyddion
//! `modules/file/metropro.c`; SurfaceTopography `IO/MetroPro.py`; checked against the public
//! sample `metropro-1.dat`). The header is big-endian:
//!
//! | offset | field |
//! |---|---|
//! | 0 | magic `88 1B 03 6F` (header format 1), `88 1B 03 70` (2) or `88 1B 03 71` (3) |
//! | 4 | `u16` header format, `u32` header size (834 for formats 1 and 2, 4096 for 3) |
//! | 12 | software date (30 characters) |
//! | 52, 54, 56 | intensity width, height, buckets (`u16`); 60: `u32` intensity bytes |
//! | 68, 70 | phase (connected) width, height (`u16`); 72: `u32` phase bytes |
//! | 76 | `i32` time stamp (Unix time) |
//! | 80 | comment (82 characters) |
//! | 164, 168, 176 | `f32` interferometric scale factor S, wavelength W (m), obliquity factor O |
//! | 184 | `f32` lateral resolution (m per pixel) |
//! | 218 | `i16` phase resolution: 0 gives R = 4096, 1 gives 32768, 2 gives 131072 |
//! | 232 | `i16` sign: non-zero flips the heights |
//! | 242 | `u16` system serial number; 246: objective name (12 characters) |
//!
//! After the header come the intensity buckets (`u16`, intensity bytes in all), then the phase map:
//! height rows of width big-endian `i32` counts. A count of 2147483640 or more is invalid
//! (masked); a valid count c is a height of c S O W / R metres.

use super::text_header::unix_time_iso;
use super::{build_map, BinaryReader, FormatError, ReadOptions};
use crate::surface::{HeightMap, Metadata};

const FORMAT: &str = "MetroPro";
const MAGICS: [[u8; 4]; 3] = [
    [0x88, 0x1b, 0x03, 0x6f],
    [0x88, 0x1b, 0x03, 0x70],
    [0x88, 0x1b, 0x03, 0x71],
];
/// Phase counts from this value up mark invalid points.
const INVALID_PHASE: i32 = 2_147_483_640;

pub(crate) fn detect(bytes: &[u8]) -> bool {
    MAGICS.iter().any(|m| bytes.starts_with(m))
}

fn at(bytes: &[u8], offset: usize) -> Result<BinaryReader<'_>, FormatError> {
    let mut r = BinaryReader::new(bytes, FORMAT);
    r.seek(offset)?;
    Ok(r)
}

fn text(bytes: &[u8], offset: usize, size: usize) -> Result<String, FormatError> {
    let s = at(bytes, offset)?.fixed_string(size)?;
    Ok(s.chars()
        .filter(|c| !c.is_control())
        .collect::<String>()
        .trim()
        .to_string())
}

pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    if !detect(bytes) {
        return Err(FormatError::corrupt(
            FORMAT,
            "the file does not start with a MetroPro magic number",
        ));
    }
    let header_size = at(bytes, 6)?.u32_be()?;
    let intensity_bytes = at(bytes, 60)?.u32_be()?;
    let nx = at(bytes, 68)?.u16_be()?;
    let ny = at(bytes, 70)?.u16_be()?;
    let phase_bytes = at(bytes, 72)?.u32_be()?;
    let time_stamp = at(bytes, 76)?.i32_be()?;
    let scale_factor = at(bytes, 164)?.f32_be()?;
    let wavelength = at(bytes, 168)?.f32_be()?;
    let obliquity = at(bytes, 176)?.f32_be()?;
    let lateral = at(bytes, 184)?.f32_be()?;
    let phase_res = at(bytes, 218)?.i16_be()?;
    let sign = at(bytes, 232)?.i16_be()?;
    let serial = at(bytes, 242)?.u16_be()?;
    if nx == 0 || ny == 0 || phase_bytes == 0 {
        return Err(FormatError::not_areal(
            FORMAT,
            "the file holds no phase (height) map, only intensity",
        ));
    }
    let n = options
        .limits
        .check_grid(FORMAT, u64::from(nx), u64::from(ny))?;
    if u64::from(phase_bytes) < 4 * n as u64 {
        return Err(FormatError::corrupt(
            FORMAT,
            format!(
                "the phase map has {phase_bytes} bytes, {nx} x {ny} counts need {}",
                4 * n
            ),
        ));
    }
    let resolution = match phase_res {
        0 => 4096.0,
        1 => 32768.0,
        2 => 131072.0,
        other => {
            return Err(FormatError::corrupt(
                FORMAT,
                format!("phase resolution code {other} (0, 1 or 2 expected)"),
            ))
        }
    };
    let metres_per_count = f64::from(scale_factor) * f64::from(obliquity) * f64::from(wavelength)
        / resolution
        * if sign != 0 { -1.0 } else { 1.0 };
    if !(metres_per_count.is_finite() && metres_per_count != 0.0) {
        return Err(FormatError::MissingScale {
            format: FORMAT,
            what: format!(
                "usable phase-to-height conversion (scale factor {scale_factor}, obliquity {obliquity}, wavelength {wavelength} m)"
            ),
        });
    }
    let lateral = f64::from(lateral);
    if !(lateral.is_finite() && lateral > 0.0) {
        return Err(FormatError::MissingScale {
            format: FORMAT,
            what: format!("lateral resolution (the header gives {lateral} m per pixel)"),
        });
    }
    let start = u64::from(header_size) + u64::from(intensity_bytes);
    let start = usize::try_from(start)
        .map_err(|_| FormatError::truncated(FORMAT, "the phase map starts past the end"))?;
    let mut r = at(bytes, start)?;
    let data = r.take(4 * n)?;
    let heights: Vec<f64> = data
        .chunks_exact(4)
        .map(|c| {
            let count = i32::from_be_bytes([c[0], c[1], c[2], c[3]]);
            if count >= INVALID_PHASE {
                f64::NAN
            } else {
                f64::from(count) * metres_per_count
            }
        })
        .collect();
    let objective = text(bytes, 246, 12)?;
    let comment = text(bytes, 80, 82)?;
    let mut instrument = "Zygo MetroPro".to_string();
    if serial != 0 {
        instrument.push_str(&format!(" (serial {serial})"));
    }
    let metadata = Metadata {
        instrument: Some(instrument),
        magnification: objective
            .split_whitespace()
            .find_map(|t| {
                t.strip_suffix(['X', 'x'])
                    .and_then(|m| m.parse::<f64>().ok())
            })
            .filter(|m| m.is_finite() && *m > 0.0),
        title: (!comment.is_empty()).then_some(comment),
        acquired: unix_time_iso(i64::from(time_stamp)),
        ..Metadata::default()
    };
    Ok(build_map(
        FORMAT,
        usize::from(nx),
        usize::from(ny),
        lateral,
        lateral,
        heights,
    )?
    .with_metadata(metadata))
}
