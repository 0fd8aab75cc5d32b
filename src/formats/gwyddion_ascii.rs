//! Gwyddion "ASCII data matrix" export: a `#` header (`# Channel:`, `# Width: 12.34 µm`,
//! `# Height: 5678.9 nm`, `# Value units: m`; German exports write `# Kanal:`, `# Breite:`,
//! `# Höhe:` and possibly decimal commas) followed by one text line per row of the image.
//!
//! Gwyddion's `Width` and `Height` are the real sizes of the field, i.e. the number of points
//! times the spacing, so `dx = Width / nx` and `dy = Height / ny` (as SurfaceTopography reads it).

use super::ascii_matrix::{length_unit::metres_per_unit, text_table};
use super::{build_map, FormatError, ReadOptions};
use crate::surface::HeightMap;

const FORMAT: &str = "Gwyddion ASCII";

/// A header line's meaning.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum HeaderKey {
    Channel,
    Width,
    Height,
    ValueUnits,
}

fn header_key(key: &str) -> Option<HeaderKey> {
    match key.trim().to_lowercase().as_str() {
        "channel" | "kanal" => Some(HeaderKey::Channel),
        "width" | "breite" => Some(HeaderKey::Width),
        // "H\u{fffd}he" is "Höhe" written in Latin-1 and decoded as UTF-8.
        "height" | "höhe" | "hoehe" | "h\u{fffd}he" => Some(HeaderKey::Height),
        "value units" | "value unit" | "werteinheit" | "werteinheiten" | "werte-einheit" => {
            Some(HeaderKey::ValueUnits)
        }
        _ => None,
    }
}

/// Splits a header line `Key: value` into its key and value.
fn split_header(line: &str) -> Option<(HeaderKey, &str)> {
    let (key, value) = line.split_once(':')?;
    Some((header_key(key)?, value.trim()))
}

/// Whether the first kilobytes hold Gwyddion's `# Channel:` / `# Width:` / `# Breite:` header.
pub(crate) fn detect(bytes: &[u8]) -> bool {
    let sniff = text_table::sniff(bytes);
    sniff.comments.iter().any(|line| {
        matches!(
            split_header(line),
            Some((HeaderKey::Channel | HeaderKey::Width | HeaderKey::Height, _))
        )
    })
}

/// Parses `12.34 µm` (or `12,34 µm`) into metres. `Ok(None)` when the unit is not a length.
fn parse_length(text: &str) -> Result<(f64, Option<f64>), String> {
    let split = text
        .char_indices()
        .find(|&(_, c)| !(c.is_ascii_digit() || matches!(c, '+' | '-' | '.' | ',' | 'e' | 'E')))
        .map_or(text.len(), |(k, _)| k);
    let (number, unit) = text.split_at(split);
    let number = number.trim();
    let value = text_table::parse_number(number)
        .or_else(|| text_table::parse_number(&number.replace(',', ".")))
        .ok_or_else(|| format!("\"{text}\" does not start with a number"))?;
    let unit = unit.trim();
    if unit.is_empty() {
        return Ok((value, None));
    }
    match metres_per_unit(unit) {
        Some(scale) => Ok((value * scale, Some(scale))),
        None => Err(format!("\"{unit}\" is not a length unit")),
    }
}

/// Reads the export.
pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let table = text_table::parse_table(bytes, FORMAT, options.limits.max_points)?;
    let (nx, ny) = (table.columns, table.rows);
    if nx < 2 || ny < 2 {
        return Err(FormatError::not_areal(
            FORMAT,
            format!("{nx} x {ny} values: a single row or column is a profile"),
        ));
    }
    options.limits.check_grid(FORMAT, nx as u64, ny as u64)?;

    let mut warnings = Vec::new();
    let mut title = None;
    let mut width = None;
    let mut height = None;
    let mut value_units = None;
    for line in &table.header {
        let Some((key, value)) = split_header(line) else {
            continue;
        };
        match key {
            HeaderKey::Channel => title = Some(value.to_string()).filter(|t| !t.is_empty()),
            HeaderKey::Width => width = Some(value.to_string()),
            HeaderKey::Height => height = Some(value.to_string()),
            HeaderKey::ValueUnits => value_units = Some(value.to_string()),
        }
    }

    let lateral = |text: &Option<String>, name: &str, warnings: &mut Vec<String>| match text {
        None => Ok(None),
        Some(text) => match parse_length(text) {
            Ok((metres, Some(_))) => Ok(Some(metres)),
            Ok((metres, None)) => {
                warnings.push(format!(
                    "the {name} \"{text}\" has no unit: it was taken as metres"
                ));
                Ok(Some(metres))
            }
            Err(why) => Err(FormatError::corrupt(
                FORMAT,
                format!("cannot read the {name}: {why}"),
            )),
        },
    };
    let width = lateral(&width, "width", &mut warnings)?;
    let height = lateral(&height, "height", &mut warnings)?;
    let (dx, dy) = match (width, height, options.spacing) {
        (Some(w), Some(h), _) => (w / nx as f64, h / ny as f64),
        (Some(w), None, _) => {
            warnings.push("the header states no height: square pixels assumed".to_string());
            (w / nx as f64, w / nx as f64)
        }
        (None, Some(h), _) => {
            warnings.push("the header states no width: square pixels assumed".to_string());
            (h / ny as f64, h / ny as f64)
        }
        (None, None, Some(spacing)) => spacing,
        (None, None, None) => {
            return Err(FormatError::MissingScale {
                format: FORMAT,
                what: "# Width / # Height header (lateral spacing)".to_string(),
            })
        }
    };

    let z_scale = match value_units.as_deref().map(str::trim) {
        Some(unit) if !unit.is_empty() => metres_per_unit(unit).ok_or_else(|| {
            FormatError::not_areal(
                FORMAT,
                format!("the channel's values are in \"{unit}\", not a length"),
            )
        })?,
        _ => match options.z_scale {
            Some(scale) => scale,
            None => {
                warnings.push(
                    "the header states no value unit: heights were taken as metres".to_string(),
                );
                1.0
            }
        },
    };

    let heights = table.values.into_iter().map(|v| v * z_scale).collect();
    let mut map = build_map(FORMAT, nx, ny, dx, dy, heights)?;
    map.metadata.title = title;
    map.metadata.instrument = Some("Gwyddion (ASCII export)".to_string());
    map.metadata.warnings = warnings;
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_lengths_with_units_and_decimal_commas() {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        let (metres, scale) = parse_length("12.5 µm").unwrap();
        assert!(close(metres, 12.5e-6) && scale == Some(1e-6));
        assert!(close(parse_length("12,5 nm").unwrap().0, 12.5e-9));
        assert!(close(parse_length("1e-3m").unwrap().0, 1e-3));
        assert_eq!(parse_length("3").unwrap(), (3.0, None));
        assert!(parse_length("3 V").is_err());
        assert!(parse_length("µm").is_err());
    }

    #[test]
    fn value_units_that_are_no_length_are_refused() {
        let text =
            b"# Channel: Current\n# Width: 1 um\n# Height: 1 um\n# Value units: A\n1 2\n3 4\n";
        assert!(detect(text));
        assert!(matches!(
            read(text, &ReadOptions::default()),
            Err(FormatError::NotAnArealMap { .. })
        ));
    }

    #[test]
    fn detect_needs_the_header() {
        assert!(!detect(b"1 2 3\n4 5 6\n"));
        assert!(detect(b"# Breite: 1,5 mm\n1 2\n"));
    }
}
