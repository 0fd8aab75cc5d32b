//! Plain ASCII matrix of heights: one text line per row of the map (y), one value per column (x).
//!
//! Values are separated by blanks, commas or semicolons; `#`/`%` lines are comments; `NaN` and
//! empty fields are masked points. The file stores no scale: the lateral spacing must come from
//! [`ReadOptions::spacing`] (else [`FormatError::MissingScale`]) and heights are multiplied by
//! [`ReadOptions::z_scale`] (else taken as metres, with a warning in the metadata).

pub(super) mod length_unit;
pub(super) mod text_table;

use super::{build_map, FormatError, ReadOptions};
use crate::surface::HeightMap;

const FORMAT: &str = "ASCII matrix";

/// Whether the first kilobytes are lines of numbers, all of the same length.
pub(crate) fn detect(bytes: &[u8]) -> bool {
    let sniff = text_table::sniff(bytes);
    sniff.other_lines == 0 && sniff.uniform_columns().is_some()
}

/// Reads the matrix. Row `j` of the file is row `j` of the map.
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
    let (dx, dy) = options.spacing.ok_or_else(|| FormatError::MissingScale {
        format: FORMAT,
        what: "lateral spacing (the point spacing dx, dy)".to_string(),
    })?;
    let mut warnings = Vec::new();
    let z_scale = match options.z_scale {
        Some(scale) if scale.is_finite() && scale > 0.0 => scale,
        Some(scale) => {
            return Err(FormatError::MissingScale {
                format: FORMAT,
                what: format!("usable height scale ({scale} m per unit was given)"),
            })
        }
        None => {
            warnings.push(
                "the ASCII matrix states no height unit: heights were taken as metres".to_string(),
            );
            1.0
        }
    };
    let heights = table.values.into_iter().map(|v| v * z_scale).collect();
    let mut map = build_map(FORMAT, nx, ny, dx, dy, heights)?;
    map.metadata.warnings = warnings;
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn needs_a_spacing_and_scales_heights() {
        let bytes = b"1 2 3\n4 5 6\n";
        assert!(detect(bytes));
        assert!(matches!(
            read(bytes, &ReadOptions::default()),
            Err(FormatError::MissingScale { .. })
        ));
        let options = ReadOptions {
            spacing: Some((2e-6, 3e-6)),
            z_scale: Some(1e-9),
            ..Default::default()
        };
        let map = read(bytes, &options).unwrap();
        assert_eq!((map.nx(), map.ny()), (3, 2));
        assert_eq!((map.dx(), map.dy()), (2e-6, 3e-6));
        assert!((map.get(2, 1) - 6e-9).abs() < 1e-24);
        assert!(map.metadata.warnings.is_empty());
    }

    #[test]
    fn refuses_profiles_and_binary() {
        let options = ReadOptions {
            spacing: Some((1e-6, 1e-6)),
            ..Default::default()
        };
        assert!(matches!(
            read(b"1 2 3 4\n", &options),
            Err(FormatError::NotAnArealMap { .. })
        ));
        assert!(!detect(b"\x89PNG\r\n\x1a\n\0\0"));
        assert!(!detect(b"hello world\n"));
    }
}
