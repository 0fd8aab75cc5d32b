//! ISO 25178-71 surface data file (`.sdf`) reader: ASCII and binary, revisions ISO-1.0, ISO-2.0
//! and the older BCR-1.0 (EUR 15178).
//!
//! Layout (ISO 25178-71; sdfio 2.0 `_ascii.py`/`_binary.py`/`datatypes.py`, Gwyddion
//! `modules/file/sdfile.c`, SurfaceTopography `IO/SDF.py`; checked against `tests/data/sdf/`):
//!
//! - record 1, the header. ASCII files (`aISO-1.0`, `aISO-2.0`, `aBCR-1.0` on the first line)
//!   hold `Key = Value` lines — ManufacID, CreateDate, ModDate, NumPoints, NumProfiles, Xscale,
//!   Yscale, Zscale, Zresolution, Compression, DataType, CheckType — ended by a line `*`.
//!   Binary files (`bISO-1.0`, `bISO-2.0`, `bBCR-1.0`) hold a fixed little-endian record:
//!   8-byte version, 10-byte ManufacID, two 12-byte dates, NumPoints and NumProfiles (u16 each in
//!   revision 1.0 and BCR, u32 each in ISO-2.0), Xscale, Yscale, Zscale, Zresolution (f64), and
//!   Compression, DataType, CheckType (one byte each): 81 bytes, or 85 in ISO-2.0.
//! - record 2, the data: NumProfiles profiles (rows, along y) of NumPoints points (along x). ASCII
//!   data are whitespace-separated numbers ended by a line `*`; binary data are little-endian.
//! - record 3, an optional ASCII trailer (ended by `*` in ASCII files).
//!
//! DataType codes: 0 u8, 1 u16, 2 u32, 3 f32, 4 i8, 5 i16, 6 i32, 7 f64 (ISO-2.0 defines 3-7;
//! BCR-1.0 also 0-2). Heights are raw x Zscale, in metres; Xscale, Yscale are the spacings in
//! metres. Non-measured points are masked: `BAD` in ASCII data, NaN, and the reserved value of
//! each type — the minimum of a signed type, the maximum of u16/u32, `-f32::MAX` / `-f64::MAX` for
//! floats (sdfio; Gwyddion) — in ASCII and binary data alike. The ManufacID is kept as the
//! instrument, a `PartName` in the trailer as the title.

use super::{build_map, BinaryReader, FormatError, ReadOptions};
use crate::surface::{HeightMap, Metadata};

const FORMAT: &str = "SDF";
const BYTE_ORDER_MARK: &[u8] = b"\xEF\xBB\xBF";

/// Revision of the format, from the 8-byte version field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Revision {
    Iso1,
    Iso2,
    Bcr1,
}

/// ASCII or binary representation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Binary,
}

const SIGNATURES: [(&[u8; 8], Encoding, Revision); 6] = [
    (b"aISO-1.0", Encoding::Ascii, Revision::Iso1),
    (b"aISO-2.0", Encoding::Ascii, Revision::Iso2),
    (b"aBCR-1.0", Encoding::Ascii, Revision::Bcr1),
    (b"bISO-1.0", Encoding::Binary, Revision::Iso1),
    (b"bISO-2.0", Encoding::Binary, Revision::Iso2),
    (b"bBCR-1.0", Encoding::Binary, Revision::Bcr1),
];

/// The signature of the file (after an optional UTF-8 byte-order mark for ASCII files).
fn signature(bytes: &[u8]) -> Option<(Encoding, Revision)> {
    let text = bytes.strip_prefix(BYTE_ORDER_MARK).unwrap_or(bytes);
    SIGNATURES.iter().find_map(|(magic, encoding, revision)| {
        let start = if *encoding == Encoding::Ascii {
            text
        } else {
            bytes
        };
        start.starts_with(*magic).then_some((*encoding, *revision))
    })
}

/// Whether the bytes start with an SDF version field.
pub(crate) fn detect(bytes: &[u8]) -> bool {
    signature(bytes).is_some()
}

/// Storage type of the heights (the DataType field).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DataType {
    U8,
    U16,
    U32,
    F32,
    I8,
    I16,
    I32,
    F64,
}

impl DataType {
    fn from_code(code: i64) -> Result<Self, FormatError> {
        Ok(match code {
            0 => DataType::U8,
            1 => DataType::U16,
            2 => DataType::U32,
            3 => DataType::F32,
            4 => DataType::I8,
            5 => DataType::I16,
            6 => DataType::I32,
            7 => DataType::F64,
            other => {
                return Err(FormatError::unsupported(
                    FORMAT,
                    format!("DataType {other} (defined are 0 to 7)"),
                ))
            }
        })
    }

    /// Bytes per point in binary data.
    fn size(self) -> usize {
        match self {
            DataType::U8 | DataType::I8 => 1,
            DataType::U16 | DataType::I16 => 2,
            DataType::U32 | DataType::I32 | DataType::F32 => 4,
            DataType::F64 => 8,
        }
    }

    /// Whether a raw value is the type's non-measured marker (or not a number at all).
    fn is_non_measured(self, raw: f64) -> bool {
        if !raw.is_finite() {
            return true;
        }
        match self {
            DataType::U8 => false,
            DataType::U16 => raw == f64::from(u16::MAX),
            DataType::U32 => raw == f64::from(u32::MAX),
            DataType::I8 => raw == f64::from(i8::MIN),
            DataType::I16 => raw == f64::from(i16::MIN),
            DataType::I32 => raw == f64::from(i32::MIN),
            DataType::F32 => raw as f32 == -f32::MAX,
            DataType::F64 => raw == -f64::MAX,
        }
    }

    /// Decodes one little-endian binary value (`chunk` has `size()` bytes).
    fn decode(self, chunk: &[u8]) -> f64 {
        match (self, chunk) {
            (DataType::U8, [a]) => f64::from(*a),
            (DataType::I8, [a]) => f64::from(i8::from_le_bytes([*a])),
            (DataType::U16, [a, b]) => f64::from(u16::from_le_bytes([*a, *b])),
            (DataType::I16, [a, b]) => f64::from(i16::from_le_bytes([*a, *b])),
            (DataType::U32, [a, b, c, d]) => f64::from(u32::from_le_bytes([*a, *b, *c, *d])),
            (DataType::I32, [a, b, c, d]) => f64::from(i32::from_le_bytes([*a, *b, *c, *d])),
            (DataType::F32, [a, b, c, d]) => f64::from(f32::from_le_bytes([*a, *b, *c, *d])),
            (DataType::F64, [a, b, c, d, e, f, g, h]) => {
                f64::from_le_bytes([*a, *b, *c, *d, *e, *f, *g, *h])
            }
            _ => f64::NAN,
        }
    }
}

/// The header fields this reader uses.
#[derive(Debug, Clone, PartialEq)]
struct Header {
    manufacturer: String,
    num_points: u64,
    num_profiles: u64,
    x_scale: f64,
    y_scale: f64,
    z_scale: f64,
    compression: i64,
    data_type: DataType,
    check_type: i64,
}

/// Checks the header and the grid size; returns the point count and warnings.
fn validate(header: &Header, options: &ReadOptions) -> Result<(usize, Vec<String>), FormatError> {
    let count = options
        .limits
        .check_grid(FORMAT, header.num_points, header.num_profiles)?;
    if header.num_profiles == 1 || header.num_points == 1 {
        return Err(FormatError::not_areal(
            FORMAT,
            format!(
                "it holds a single profile ({} x {} points)",
                header.num_points, header.num_profiles
            ),
        ));
    }
    if header.compression != 0 {
        return Err(FormatError::unsupported(
            FORMAT,
            format!(
                "Compression {} (only 0, none, is defined)",
                header.compression
            ),
        ));
    }
    for (name, value) in [("Xscale", header.x_scale), ("Yscale", header.y_scale)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(FormatError::corrupt(
                FORMAT,
                format!("{name} is {value}, not a positive spacing in metres"),
            ));
        }
    }
    if !(header.z_scale.is_finite() && header.z_scale > 0.0) {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("Zscale is {}, not a positive scale factor", header.z_scale),
        ));
    }
    let mut warnings = Vec::new();
    if header.check_type != 0 {
        warnings.push(format!(
            "CheckType {}: the checksum was not verified",
            header.check_type
        ));
    }
    Ok((count, warnings))
}

/// Title from a trailer line such as `PartName = Sample` or `< PartName > Sample < /PartName >`.
fn part_name(trailer: &[u8]) -> Option<String> {
    let text = String::from_utf8_lossy(trailer);
    text.lines().find_map(|line| {
        let cleaned: String = line
            .chars()
            .map(|c| {
                if matches!(c, '<' | '>' | '/' | '=') {
                    ' '
                } else {
                    c
                }
            })
            .collect();
        let mut words = cleaned.split_whitespace();
        if !words.next()?.eq_ignore_ascii_case("PartName") {
            return None;
        }
        let words: Vec<&str> = words
            .filter(|word| !word.eq_ignore_ascii_case("PartName"))
            .collect();
        (!words.is_empty()).then(|| words.join(" "))
    })
}

/// Builds the map from decoded raw values.
fn finish(
    header: &Header,
    raw: Vec<f64>,
    trailer: &[u8],
    warnings: Vec<String>,
) -> Result<HeightMap, FormatError> {
    let heights = raw
        .into_iter()
        .map(|value| {
            if header.data_type.is_non_measured(value) {
                f64::NAN
            } else {
                value * header.z_scale
            }
        })
        .collect();
    let metadata = Metadata {
        instrument: (!header.manufacturer.is_empty()).then(|| header.manufacturer.clone()),
        title: part_name(trailer),
        warnings,
        ..Metadata::default()
    };
    // validate() bounded both dimensions by the point limit, so they fit in usize.
    Ok(build_map(
        FORMAT,
        header.num_points as usize,
        header.num_profiles as usize,
        header.x_scale,
        header.y_scale,
        heights,
    )?
    .with_metadata(metadata))
}

/// Reads an SDF file (ASCII or binary) as a height map in metres.
pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    match signature(bytes) {
        Some((Encoding::Ascii, _)) => read_ascii(
            bytes.strip_prefix(BYTE_ORDER_MARK).unwrap_or(bytes),
            options,
        ),
        Some((Encoding::Binary, revision)) => read_binary(bytes, revision, options),
        None => Err(FormatError::corrupt(
            FORMAT,
            "the file does not start with an SDF version such as aISO-1.0 or bISO-1.0",
        )),
    }
}

// ---------------------------------------------------------------- binary

fn read_binary(
    bytes: &[u8],
    revision: Revision,
    options: &ReadOptions,
) -> Result<HeightMap, FormatError> {
    let mut reader = BinaryReader::new(bytes, FORMAT);
    reader.skip(8)?;
    let manufacturer = reader.fixed_string(10)?;
    reader.skip(24)?; // creation and modification dates
    let (num_points, num_profiles) = match revision {
        Revision::Iso2 => (u64::from(reader.u32_le()?), u64::from(reader.u32_le()?)),
        Revision::Iso1 | Revision::Bcr1 => {
            (u64::from(reader.u16_le()?), u64::from(reader.u16_le()?))
        }
    };
    let x_scale = reader.f64_le()?;
    let y_scale = reader.f64_le()?;
    let z_scale = reader.f64_le()?;
    let _z_resolution = reader.f64_le()?;
    let compression = i64::from(reader.u8()?);
    let data_type = DataType::from_code(i64::from(reader.u8()?))?;
    let check_type = i64::from(reader.u8()?);
    let header = Header {
        manufacturer,
        num_points,
        num_profiles,
        x_scale,
        y_scale,
        z_scale,
        compression,
        data_type,
        check_type,
    };
    let (count, warnings) = validate(&header, options)?;
    let data_bytes = count
        .checked_mul(data_type.size())
        .ok_or(FormatError::TooLarge {
            format: FORMAT,
            nx: num_points,
            ny: num_profiles,
            limit: options.limits.max_points,
        })?;
    if reader.remaining() < data_bytes {
        return Err(FormatError::truncated(
            FORMAT,
            format!(
                "{num_points} x {num_profiles} points need {data_bytes} data bytes, only {} follow the header",
                reader.remaining()
            ),
        ));
    }
    let data = reader.take(data_bytes)?;
    let raw: Vec<f64> = data
        .chunks_exact(data_type.size())
        .map(|chunk| data_type.decode(chunk))
        .collect();
    let trailer = reader.take(reader.remaining())?;
    finish(&header, raw, trailer, warnings)
}

// ---------------------------------------------------------------- ASCII

/// Lines of `bytes` from `start`, as (line without CR LF, offset after the line).
fn lines_from(bytes: &[u8], start: usize) -> impl Iterator<Item = (&[u8], usize)> {
    let mut position = start;
    std::iter::from_fn(move || {
        let rest = bytes.get(position..).filter(|rest| !rest.is_empty())?;
        let length = rest.iter().position(|&b| b == b'\n');
        let line = rest.get(..length.unwrap_or(rest.len()))?;
        position += length.map_or(rest.len(), |l| l + 1);
        Some((line.strip_suffix(b"\r").unwrap_or(line), position))
    })
}

/// The next whitespace-separated token at or after `position`: (start, end).
fn next_token(bytes: &[u8], position: usize) -> Option<(usize, usize)> {
    let rest = bytes.get(position..)?;
    let start = position + rest.iter().position(|b| !b.is_ascii_whitespace())?;
    let length = bytes
        .get(start..)?
        .iter()
        .position(|b| b.is_ascii_whitespace())
        .unwrap_or(bytes.len() - start);
    Some((start, start + length))
}

fn short_text(bytes: &[u8]) -> String {
    let text = String::from_utf8_lossy(bytes);
    if text.chars().count() > 24 {
        format!("{}...", text.chars().take(24).collect::<String>())
    } else {
        text.into_owned()
    }
}

/// Parsed `Key = Value` lines of the ASCII header, and the offset just after its `*` line.
fn ascii_fields(bytes: &[u8]) -> Result<(Vec<(String, String)>, usize), FormatError> {
    let mut fields = Vec::new();
    let mut lines = lines_from(bytes, 0);
    let (first, _) = lines
        .next()
        .ok_or_else(|| FormatError::truncated(FORMAT, "the file is empty"))?;
    if !first.get(8..).unwrap_or_default().trim_ascii().is_empty() {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the version line '{}' has extra text", short_text(first)),
        ));
    }
    // Find the closing '*' first, so that a file cut inside its header reads as truncated.
    let mut header_lines = Vec::new();
    let mut data_start = None;
    for (line, end) in lines {
        let line = line.trim_ascii();
        if line == b"*" {
            data_start = Some(end);
            break;
        }
        header_lines.push(line);
    }
    let data_start = data_start
        .ok_or_else(|| FormatError::truncated(FORMAT, "the header has no closing '*' line"))?;
    for line in header_lines {
        if line.is_empty() || line.starts_with(b";") {
            continue;
        }
        let text = String::from_utf8_lossy(line);
        let (key, value) = match text.split_once('=') {
            Some((key, value)) => (key.trim(), value.trim()),
            None => text
                .trim()
                .split_once(char::is_whitespace)
                .map(|(key, value)| (key.trim(), value.trim()))
                .ok_or_else(|| {
                    FormatError::corrupt(
                        FORMAT,
                        format!(
                            "the header line '{}' is not 'Key = Value'",
                            short_text(line)
                        ),
                    )
                })?,
        };
        fields.push((key.to_string(), value.to_string()));
    }
    Ok((fields, data_start))
}

fn field<'a>(fields: &'a [(String, String)], key: &str) -> Option<&'a str> {
    fields
        .iter()
        .find(|(name, _)| name.eq_ignore_ascii_case(key))
        .map(|(_, value)| value.as_str())
}

fn required<'a>(fields: &'a [(String, String)], key: &str) -> Result<&'a str, FormatError> {
    field(fields, key)
        .ok_or_else(|| FormatError::corrupt(FORMAT, format!("the header has no {key} field")))
}

fn integer_field(fields: &[(String, String)], key: &str) -> Result<i64, FormatError> {
    let value = required(fields, key)?;
    value.parse().map_err(|_| {
        FormatError::corrupt(
            FORMAT,
            format!(
                "{key} is '{}', not a whole number",
                short_text(value.as_bytes())
            ),
        )
    })
}

fn optional_integer_field(fields: &[(String, String)], key: &str) -> Result<i64, FormatError> {
    match field(fields, key) {
        Some(_) => integer_field(fields, key),
        None => Ok(0),
    }
}

fn count_field(fields: &[(String, String)], key: &str) -> Result<u64, FormatError> {
    let value = integer_field(fields, key)?;
    u64::try_from(value)
        .map_err(|_| FormatError::corrupt(FORMAT, format!("{key} is {value}, a negative count")))
}

fn real_field(fields: &[(String, String)], key: &str) -> Result<f64, FormatError> {
    let value = required(fields, key)?;
    value.parse().map_err(|_| {
        FormatError::corrupt(
            FORMAT,
            format!("{key} is '{}', not a number", short_text(value.as_bytes())),
        )
    })
}

fn read_ascii(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let (fields, data_start) = ascii_fields(bytes)?;
    let header = Header {
        manufacturer: field(&fields, "ManufacID").unwrap_or_default().to_string(),
        num_points: count_field(&fields, "NumPoints")?,
        num_profiles: count_field(&fields, "NumProfiles")?,
        x_scale: real_field(&fields, "Xscale")?,
        y_scale: real_field(&fields, "Yscale")?,
        z_scale: real_field(&fields, "Zscale")?,
        compression: optional_integer_field(&fields, "Compression")?,
        data_type: DataType::from_code(integer_field(&fields, "DataType")?)?,
        check_type: optional_integer_field(&fields, "CheckType")?,
    };
    let (count, warnings) = validate(&header, options)?;

    // Every value takes at least two bytes (a digit and a separator): do not reserve more than
    // the file can hold.
    let room = bytes.len().saturating_sub(data_start) / 2 + 1;
    let mut raw = Vec::with_capacity(count.min(room));
    let mut position = data_start;
    let mut terminated = false;
    while let Some((start, end)) = next_token(bytes, position) {
        position = end;
        let token = bytes.get(start..end).unwrap_or_default();
        if token == b"*" {
            terminated = true;
            break;
        }
        if raw.len() == count {
            return Err(FormatError::corrupt(
                FORMAT,
                format!(
                    "the data hold more than NumPoints x NumProfiles = {count} values (found '{}')",
                    short_text(token)
                ),
            ));
        }
        let value = if token.eq_ignore_ascii_case(b"BAD") {
            f64::NAN
        } else {
            std::str::from_utf8(token)
                .ok()
                .and_then(|text| text.parse::<f64>().ok())
                .ok_or_else(|| {
                    FormatError::corrupt(
                        FORMAT,
                        format!(
                            "data value {} ('{}') is not a number",
                            raw.len() + 1,
                            short_text(token)
                        ),
                    )
                })?
        };
        raw.push(value);
    }
    if raw.len() < count {
        return Err(FormatError::truncated(
            FORMAT,
            format!(
                "the data hold {} values, NumPoints x NumProfiles = {count}",
                raw.len()
            ),
        ));
    }
    if !terminated {
        // Without the closing '*' a cut inside the last value would go unnoticed.
        return Err(FormatError::truncated(
            FORMAT,
            "the data record has no closing '*' line",
        ));
    }
    // The trailer runs from after the data's '*' to its own closing '*' line (or the end).
    let rest = bytes.get(position..).unwrap_or_default();
    let mut line_start = 0;
    let mut end = rest.len();
    for (line, after) in lines_from(rest, 0) {
        if line.trim_ascii() == b"*" {
            end = line_start;
            break;
        }
        line_start = after;
    }
    let trailer = rest.get(..end).unwrap_or_default();
    finish(&header, raw, trailer, warnings)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::Limits;

    fn ascii(version: &str, points: &str, profiles: &str, data_type: u8, data: &str) -> Vec<u8> {
        format!(
            "{version}\r\nManufacID = Maker\r\nCreateDate = 010120000000\r\nModDate = 010120000000\r\n\
             NumPoints = {points}\r\nNumProfiles = {profiles}\r\nXscale = 1.0E-6\r\nYscale = 2.0E-6\r\n\
             Zscale = 1.0E-9\r\nZresolution = -1\r\nCompression = 0\r\nDataType = {data_type}\r\n\
             CheckType = 0\r\n*\r\n{data}\r\n*\r\nPartName = Hand made\r\n*\r\n"
        )
        .into_bytes()
    }

    /// A binary header; ISO-2.0 stores the counts as u32, the others as u16.
    fn binary_header(version: &[u8; 8], points: u32, profiles: u32, data_type: u8) -> Vec<u8> {
        let mut out = version.to_vec();
        out.extend(b"Maker\0\0\0\0\0");
        out.extend(b"010120000000010120000000");
        if version == b"bISO-2.0" {
            out.extend(points.to_le_bytes());
            out.extend(profiles.to_le_bytes());
        } else {
            out.extend((points as u16).to_le_bytes());
            out.extend((profiles as u16).to_le_bytes());
        }
        for scale in [1e-6f64, 2e-6, 1e-9, -1.0] {
            out.extend(scale.to_le_bytes());
        }
        out.extend([0, data_type, 0]);
        out
    }

    #[test]
    fn detects_every_revision() {
        for (magic, _, _) in SIGNATURES {
            assert!(detect(magic), "{}", String::from_utf8_lossy(magic));
        }
        assert!(detect(b"\xEF\xBB\xBFaISO-1.0\r\n"));
        assert!(!detect(b"cISO-1.0"));
        assert!(!detect(b"aISO-3.0"));
        assert!(!detect(b"aISO"));
    }

    #[test]
    fn binary_header_sizes_match_the_standard() {
        assert_eq!(binary_header(b"bISO-1.0", 2, 2, 7).len(), 81);
        assert_eq!(binary_header(b"bBCR-1.0", 2, 2, 7).len(), 81);
        assert_eq!(binary_header(b"bISO-2.0", 2, 2, 7).len(), 85);
    }

    #[test]
    fn reads_ascii_with_bad_points_and_trailer() {
        let bytes = ascii("aISO-1.0", "3", "2", 5, "1 2 3\r\n4 BAD -32768");
        let map = read(&bytes, &ReadOptions::default()).unwrap();
        assert_eq!((map.nx(), map.ny(), map.dx(), map.dy()), (3, 2, 1e-6, 2e-6));
        assert_eq!(map.get(2, 0), 3.0 * 1e-9);
        assert_eq!(map.get(0, 1), 4.0 * 1e-9);
        assert!(map.get(1, 1).is_nan(), "BAD is masked");
        assert!(map.get(2, 1).is_nan(), "the int16 marker is masked");
        assert_eq!(map.metadata.title.as_deref(), Some("Hand made"));
        assert_eq!(map.metadata.instrument.as_deref(), Some("Maker"));
    }

    #[test]
    fn reads_binary_types_and_markers_of_every_revision() {
        let cases: [(u8, Vec<u8>, f64); 5] = [
            (
                1,
                [7u16, u16::MAX]
                    .iter()
                    .flat_map(|v| v.to_le_bytes())
                    .collect(),
                7.0,
            ),
            (4, vec![(-7i8) as u8, 0x80], -7.0),
            (
                6,
                [-7i32, i32::MIN]
                    .iter()
                    .flat_map(|v| v.to_le_bytes())
                    .collect(),
                -7.0,
            ),
            (
                3,
                [7.5f32, -f32::MAX]
                    .iter()
                    .flat_map(|v| v.to_le_bytes())
                    .collect(),
                7.5,
            ),
            (
                7,
                [-7.25f64, -f64::MAX]
                    .iter()
                    .flat_map(|v| v.to_le_bytes())
                    .collect(),
                -7.25,
            ),
        ];
        for version in [b"bISO-1.0", b"bISO-2.0", b"bBCR-1.0"] {
            for (code, pair, first) in &cases {
                let mut bytes = binary_header(version, 2, 2, *code);
                bytes.extend(pair);
                bytes.extend(pair);
                bytes.extend(b"PartName = X");
                let map = read(&bytes, &ReadOptions::default()).unwrap();
                assert_eq!(map.get(0, 0), first * 1e-9, "type {code}");
                assert_eq!(map.get(0, 1), first * 1e-9, "type {code}");
                assert!(map.get(1, 0).is_nan(), "type {code}: marker masked");
                assert_eq!(map.valid_count(), 2);
                assert_eq!(map.metadata.title.as_deref(), Some("X"));
            }
        }
    }

    #[test]
    fn refuses_huge_grids_before_allocating() {
        let bytes = binary_header(b"bISO-2.0", 1_000_000_000, 1_000_000_000, 7);
        let error = read(&bytes, &ReadOptions::default()).unwrap_err();
        assert!(
            matches!(
                error,
                FormatError::TooLarge {
                    nx: 1_000_000_000,
                    ny: 1_000_000_000,
                    ..
                }
            ),
            "{error}"
        );
        let bytes = ascii("aISO-2.0", "1000000000", "1000000000", 7, "1 2");
        let error = read(&bytes, &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::TooLarge { .. }), "{error}");
        // Even the 16-bit counts of revision 1.0 exceed a small limit.
        let options = ReadOptions {
            limits: Limits {
                max_points: 1000,
                ..Limits::default()
            },
            ..ReadOptions::default()
        };
        let error = read(&binary_header(b"bISO-1.0", 65535, 65535, 7), &options).unwrap_err();
        assert!(matches!(error, FormatError::TooLarge { .. }), "{error}");
    }

    #[test]
    fn truncated_files_are_errors() {
        let mut bytes = binary_header(b"bISO-1.0", 4, 3, 6);
        bytes.extend([0u8; 4 * 11]);
        let error = read(&bytes, &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Truncated { .. }), "{error}");
        for cut in [8, 20, 50, 80] {
            let error = read(&bytes[..cut], &ReadOptions::default()).unwrap_err();
            assert!(
                matches!(error, FormatError::Truncated { .. }),
                "cut {cut}: {error}"
            );
        }
        let bytes = ascii("aISO-1.0", "3", "2", 7, "1 2 3 4 5");
        let error = read(&bytes, &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Truncated { .. }), "{error}");
        let error = read(b"aISO-1.0\r\nNumPoints = 3\r\n", &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Truncated { .. }), "{error}");
        // Cut inside the last value: every value is there but the closing '*' is not.
        let bytes = ascii("aISO-1.0", "3", "2", 7, "1 2 3 4 5 61");
        let end = bytes.windows(2).position(|w| w == b"61").unwrap() + 1;
        let error = read(&bytes[..end], &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Truncated { .. }), "{error}");
        assert!(read(&bytes, &ReadOptions::default()).is_ok());
    }

    #[test]
    fn malformed_ascii_is_reported() {
        let too_many = ascii("aISO-1.0", "3", "2", 7, "1 2 3 4 5 6 7");
        let not_a_number = ascii("aISO-1.0", "3", "2", 7, "1 2 3 4 five 6");
        let negative = ascii("aISO-1.0", "-3", "2", 7, "1 2 3 4 5 6");
        let zero_scale = String::from_utf8(ascii("aISO-1.0", "3", "2", 7, "1 2 3 4 5 6"))
            .unwrap()
            .replace("Xscale = 1.0E-6", "Xscale = 0")
            .into_bytes();
        let no_zscale = String::from_utf8(ascii("aISO-1.0", "3", "2", 7, "1 2 3 4 5 6"))
            .unwrap()
            .replace("Zscale = 1.0E-9\r\n", "")
            .into_bytes();
        for bytes in [too_many, not_a_number, negative, zero_scale, no_zscale] {
            let error = read(&bytes, &ReadOptions::default()).unwrap_err();
            assert!(matches!(error, FormatError::Corrupt { .. }), "{error}");
        }
        let bytes = ascii("aISO-1.0", "3", "2", 9, "1 2 3 4 5 6");
        let error = read(&bytes, &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Unsupported { .. }), "{error}");
        let bytes = ascii("aISO-1.0", "6", "1", 7, "1 2 3 4 5 6");
        let error = read(&bytes, &ReadOptions::default()).unwrap_err();
        assert!(
            matches!(error, FormatError::NotAnArealMap { .. }),
            "{error}"
        );
    }

    #[test]
    fn compressed_data_are_unsupported() {
        let mut bytes = binary_header(b"bISO-1.0", 2, 2, 7);
        let flags = bytes.len() - 3;
        bytes[flags] = 1;
        bytes.extend([0u8; 32]);
        let error = read(&bytes, &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Unsupported { .. }), "{error}");
    }

    #[test]
    fn extracts_part_names() {
        assert_eq!(
            part_name(
                b"< OperatorName > Tom < / OperatorName >\r\n< PartName > S2 Example < /PartName >"
            ),
            Some("S2 Example".to_string())
        );
        assert_eq!(
            part_name(b"PartName = Sample\r\n"),
            Some("Sample".to_string())
        );
        assert_eq!(part_name(b"OperatorName = Tester"), None);
        assert_eq!(part_name(b"PartName ="), None);
    }
}
