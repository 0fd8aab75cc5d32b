//! ISO 25178-72 X3P writer.
//!
//! The map is written as an areal surface (`FeatureType SUR`): incremental x and y axes with
//! `Increment` = dx, dy (metres, `Offset` 0), an absolute float64 z axis (`DataType D`, `Increment`
//! 1, `Offset` 0), the heights in `bindata/data.bin` (little-endian, x fastest), masked points both
//! as NaN and as 0 bits in `bindata/valid.bin`, the MD5 digests of both in Record3 and the digest
//! of `main.xml` in `md5checksum.hex` (`<hex> *main.xml`). Record2 holds the date, the creator
//! "gonio" and, for synthetic maps, a comment saying so.

use super::x3p::checksum::md5_hex;
use super::x3p::metadata::{CREATOR, SYNTHETIC_NOTE};
use super::FormatError;
use crate::surface::HeightMap;
use std::io::Write;
use std::path::Path;
use zip::write::SimpleFileOptions;
use zip::CompressionMethod;

const POINTS: &str = "bindata/data.bin";
const VALID: &str = "bindata/valid.bin";

/// Serialises a map as an ISO 25178-72 X3P archive (float64, valid.bin, MD5 checksums).
///
/// Errors: a map of a single row or column ([`FormatError::NotAnArealMap`]): the X3P reader takes
/// such a grid for a profile and refuses it, so it is not written either.
pub fn x3p_bytes(map: &HeightMap) -> Result<Vec<u8>, FormatError> {
    if map.nx() < 2 || map.ny() < 2 {
        return Err(super::x3p::single_line(map.nx(), map.ny()));
    }
    let mut points = Vec::with_capacity(map.heights().len().saturating_mul(8));
    let mut valid = vec![0u8; map.heights().len().div_ceil(8)];
    for (index, &height) in map.heights().iter().enumerate() {
        let stored = if height.is_finite() { height } else { f64::NAN };
        points.extend_from_slice(&stored.to_le_bytes());
        if height.is_finite() {
            if let Some(byte) = valid.get_mut(index / 8) {
                *byte |= 1 << (index % 8);
            }
        }
    }
    let xml = main_xml(map, &md5_hex(&points), &md5_hex(&valid), &utc_now());
    let checksum = format!("{} *main.xml\n", md5_hex(xml.as_bytes()));

    let in_memory = |error: zip::result::ZipError| FormatError::Io {
        path: "X3P archive being built".to_string(),
        reason: std::io::Error::other(error),
    };
    let write_error = |reason: std::io::Error| FormatError::Io {
        path: "X3P archive being built".to_string(),
        reason,
    };
    let large = points.len() as u64 >= u64::from(u32::MAX);
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .large_file(large);
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (name, content) in [
        ("main.xml", xml.as_bytes()),
        (POINTS, points.as_slice()),
        (VALID, valid.as_slice()),
        ("md5checksum.hex", checksum.as_bytes()),
    ] {
        zip.start_file(name, options).map_err(in_memory)?;
        zip.write_all(content).map_err(write_error)?;
    }
    Ok(zip.finish().map_err(in_memory)?.into_inner())
}

/// Writes a map to `path` atomically: the archive goes to a temporary file in the same folder,
/// is flushed to disk (`fsync`) and then renamed over `path`, so readers never see half a file.
pub fn write_x3p(map: &HeightMap, path: &Path) -> Result<(), FormatError> {
    let bytes = x3p_bytes(map)?;
    let io_error = |reason: std::io::Error| FormatError::Io {
        path: path.display().to_string(),
        reason,
    };
    super::atomic_write::write_atomically(path, &bytes).map_err(io_error)
}

/// Escapes the five XML special characters.
fn escape(text: &str) -> String {
    let mut escaped = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => escaped.push_str("&amp;"),
            '<' => escaped.push_str("&lt;"),
            '>' => escaped.push_str("&gt;"),
            '"' => escaped.push_str("&quot;"),
            '\'' => escaped.push_str("&apos;"),
            c if c.is_control() && c != '\n' && c != '\t' => escaped.push(' '),
            c => escaped.push(c),
        }
    }
    escaped
}

/// Record2/Comment: the title, plus the synthetic note for synthetic maps.
fn comment(map: &HeightMap) -> Option<String> {
    let title = map
        .metadata
        .title
        .as_deref()
        .map(str::trim)
        .filter(|t| !t.is_empty());
    match (title, map.metadata.synthetic) {
        (Some(title), true) => Some(format!("{title} [{SYNTHETIC_NOTE}]")),
        (None, true) => Some(SYNTHETIC_NOTE.to_string()),
        (Some(title), false) => Some(title.to_string()),
        (None, false) => None,
    }
}

/// The `main.xml` document. Numbers use Rust's shortest round-trip notation, so dx and dy are read
/// back exactly.
fn main_xml(map: &HeightMap, points_md5: &str, valid_md5: &str, date: &str) -> String {
    let manufacturer = map
        .metadata
        .instrument
        .as_deref()
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(escape)
        .unwrap_or_else(|| "N/A".to_string());
    let identification = map
        .metadata
        .magnification
        .filter(|m| m.is_finite() && *m > 0.0)
        .map(|m| format!("{m}x objective"))
        .unwrap_or_else(|| "N/A".to_string());
    let probing = if map.metadata.synthetic {
        "Software"
    } else {
        "NonContacting"
    };
    let comment = comment(map)
        .map(|c| format!("\n    <Comment>{}</Comment>", escape(&c)))
        .unwrap_or_default();
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<p:ISO5436_2 xmlns:p="http://www.opengps.eu/2008/ISO5436_2" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:schemaLocation="http://www.opengps.eu/2008/ISO5436_2 http://www.opengps.eu/2008/ISO5436_2/ISO5436_2.xsd">
  <Record1>
    <Revision>ISO5436 - 2000</Revision>
    <FeatureType>SUR</FeatureType>
    <Axes>
      <CX>
        <AxisType>I</AxisType>
        <DataType>D</DataType>
        <Increment>{dx:e}</Increment>
        <Offset>0</Offset>
      </CX>
      <CY>
        <AxisType>I</AxisType>
        <DataType>D</DataType>
        <Increment>{dy:e}</Increment>
        <Offset>0</Offset>
      </CY>
      <CZ>
        <AxisType>A</AxisType>
        <DataType>D</DataType>
        <Increment>1</Increment>
        <Offset>0</Offset>
      </CZ>
    </Axes>
  </Record1>
  <Record2>
    <Date>{date}</Date>
    <Creator>{CREATOR}</Creator>
    <Instrument>
      <Manufacturer>{manufacturer}</Manufacturer>
      <Model>N/A</Model>
      <Serial>N/A</Serial>
      <Version>gonio {version}</Version>
    </Instrument>
    <!-- The calibration date is not known to gonio: this is the date the file was written. -->
    <CalibrationDate>{date}</CalibrationDate>
    <ProbingSystem>
      <Type>{probing}</Type>
      <Identification>{identification}</Identification>
    </ProbingSystem>{comment}
  </Record2>
  <Record3>
    <MatrixDimension>
      <SizeX>{nx}</SizeX>
      <SizeY>{ny}</SizeY>
      <SizeZ>1</SizeZ>
    </MatrixDimension>
    <DataLink>
      <PointDataLink>{POINTS}</PointDataLink>
      <MD5ChecksumPointData>{points_md5}</MD5ChecksumPointData>
      <ValidPointsLink>{VALID}</ValidPointsLink>
      <MD5ChecksumValidPoints>{valid_md5}</MD5ChecksumValidPoints>
    </DataLink>
  </Record3>
  <Record4>
    <ChecksumFile>md5checksum.hex</ChecksumFile>
  </Record4>
</p:ISO5436_2>
"#,
        dx = map.dx(),
        dy = map.dy(),
        nx = map.nx(),
        ny = map.ny(),
        version = env!("CARGO_PKG_VERSION"),
    )
}

/// The current time as an xsd:dateTime in UTC, `YYYY-MM-DDThh:mm:ss+00:00`.
fn utc_now() -> String {
    let seconds = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    date_time(seconds)
}

/// `seconds` since 1970-01-01T00:00:00Z as an xsd:dateTime (proleptic Gregorian calendar,
/// H. Hinnant's `civil_from_days`).
fn date_time(seconds: u64) -> String {
    let days = (seconds / 86_400) as i64;
    let second_of_day = seconds % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let day_of_era = z.rem_euclid(146_097);
    let year_of_era =
        (day_of_era - day_of_era / 1460 + day_of_era / 36_524 - day_of_era / 146_096) / 365;
    let day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    let month_index = (5 * day_of_year + 2) / 153;
    let day = day_of_year - (153 * month_index + 2) / 5 + 1;
    let month = if month_index < 10 {
        month_index + 3
    } else {
        month_index - 9
    };
    let year = year_of_era + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}+00:00",
        second_of_day / 3600,
        second_of_day / 60 % 60,
        second_of_day % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_are_civil() {
        assert_eq!(date_time(0), "1970-01-01T00:00:00+00:00");
        // 2000-02-29 is a leap day; 951782400 s is its midnight.
        assert_eq!(date_time(951_782_400 + 3661), "2000-02-29T01:01:01+00:00");
        assert_eq!(date_time(1_700_000_000), "2023-11-14T22:13:20+00:00");
    }

    #[test]
    fn text_is_escaped() {
        assert_eq!(escape("a<b & 'c'>"), "a&lt;b &amp; &apos;c&apos;&gt;");
    }

    #[test]
    fn synthetic_maps_say_so() {
        let mut map = HeightMap::new(2, 2, 1e-6, 1e-6, vec![0.0; 4]).unwrap();
        map.metadata.synthetic = true;
        let xml = main_xml(&map, "a", "b", "2020-01-01T00:00:00+00:00");
        assert!(xml.contains(SYNTHETIC_NOTE) && xml.contains("<Creator>gonio</Creator>"));
        assert!(xml.contains("<Increment>1e-6</Increment>"));
    }
}
