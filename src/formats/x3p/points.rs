//! Decoding the points of the first layer: from `data.bin` (little-endian, one record of the
//! absolute axes' values per point, x fastest) or from the `Datum` texts, and masking them with
//! `valid.bin` (one bit per point, least significant bit first, 0 = invalid).

use super::document::Document;
use super::header::{clip, Axis, AxisKind, DataType, Header};
use super::FORMAT;
use crate::formats::FormatError;

/// Coordinates of the first layer's points in metres, row-major (`k = j * nx + i`); NaN where a
/// point is missing. `x` and `y` exist only for absolute axes.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Columns {
    pub x: Option<Vec<f64>>,
    pub y: Option<Vec<f64>>,
    pub z: Vec<f64>,
}

impl Columns {
    fn new(header: &Header) -> Self {
        let column =
            |axis: &Axis| (axis.kind == AxisKind::Absolute).then(|| vec![f64::NAN; header.points]);
        Columns {
            x: column(&header.x),
            y: column(&header.y),
            z: vec![f64::NAN; header.points],
        }
    }
}

#[inline(always)]
fn raw_value(data_type: DataType, bytes: &[u8]) -> Option<f64> {
    Some(match data_type {
        DataType::Int16 => f64::from(i16::from_le_bytes(bytes.try_into().ok()?)),
        DataType::Int32 => f64::from(i32::from_le_bytes(bytes.try_into().ok()?)),
        DataType::Float32 => f64::from(f32::from_le_bytes(bytes.try_into().ok()?)),
        DataType::Float64 => f64::from_le_bytes(bytes.try_into().ok()?),
    })
}

fn set(column: &mut Option<Vec<f64>>, index: usize, value: f64) {
    if let Some(slot) = column.as_mut().and_then(|c| c.get_mut(index)) {
        *slot = value;
    }
}

/// Bytes per point record of `data.bin`: the sizes of the stored axes.
fn record_size(header: &Header) -> Result<usize, FormatError> {
    let record: usize = header
        .stored_axes()
        .iter()
        .filter_map(|a| a.stored().map(DataType::size))
        .sum();
    if record == 0 {
        return Err(FormatError::corrupt(
            FORMAT,
            "no axis stores values in the point data",
        ));
    }
    Ok(record)
}

/// Checks that `data.bin`'s `actual` length is what the header declares for all layers: shorter is
/// an error, longer a warning.
fn check_length(
    header: &Header,
    actual: u64,
    record: usize,
    warnings: &mut Vec<String>,
) -> Result<(), FormatError> {
    let expected = (header.points as u64)
        .checked_mul(header.layers)
        .and_then(|n| n.checked_mul(record as u64))
        .ok_or_else(|| {
            FormatError::corrupt(
                FORMAT,
                "the header declares more binary data than can be addressed",
            )
        })?;
    if actual < expected {
        return Err(FormatError::truncated(
            FORMAT,
            format!(
                "the point data holds {actual} bytes; {} x {} x {} points of {record} bytes need {expected}",
                header.nx, header.ny, header.layers
            ),
        ));
    }
    if actual > expected {
        warnings.push(format!(
            "the X3P point data holds {} bytes more than its {} x {} x {} points need; they were ignored",
            actual - expected,
            header.nx,
            header.ny,
            header.layers
        ));
    }
    Ok(())
}

/// The usual layout, heights only (x and y incremental, z stored): its axis and type.
fn heights_only(header: &Header) -> Option<(Axis, DataType)> {
    let incremental = |axis: &Axis| axis.kind == AxisKind::Incremental;
    if !(incremental(&header.x) && incremental(&header.y) && header.z.name == "CZ") {
        return None;
    }
    Some((header.z, header.z.stored()?))
}

/// Appends the heights of whole `records` (each `data_type.size()` bytes) to `z`, up to `points`.
fn push_heights(z: &mut Vec<f64>, points: usize, axis: &Axis, data_type: DataType, records: &[u8]) {
    let room = points - z.len();
    let records = records.chunks_exact(data_type.size()).take(room);
    // One loop per type (`raw_value` with a constant type), so that the conversion is not chosen
    // again for every point.
    let metres = |data_type| {
        move |b: &[u8]| raw_value(data_type, b).map_or(f64::NAN, |raw| axis.metres(raw))
    };
    match data_type {
        DataType::Float64 => z.extend(records.map(metres(DataType::Float64))),
        DataType::Float32 => z.extend(records.map(metres(DataType::Float32))),
        DataType::Int32 => z.extend(records.map(metres(DataType::Int32))),
        DataType::Int16 => z.extend(records.map(metres(DataType::Int16))),
    }
}

/// `data.bin` of the heights-only layout decoded as its bytes arrive, piece by piece (so that the
/// member is never held whole): the same values and checks as [`decode_binary`].
pub(super) struct HeightsStream {
    points: usize,
    axis: Axis,
    data_type: DataType,
    /// The heights decoded so far.
    z: Vec<f64>,
    /// The start of a record cut by the end of the last piece: `partial[..partial_length]`.
    partial: [u8; 8],
    partial_length: usize,
    /// Bytes received.
    received: u64,
}

impl HeightsStream {
    /// A decoder for `header`'s point data when they are laid out as heights only (`None`
    /// otherwise). `size_hint`, the member's declared size, bounds the first allocation.
    pub fn new(header: &Header, size_hint: u64) -> Option<Self> {
        let (axis, data_type) = heights_only(header)?;
        let hinted = usize::try_from(size_hint / data_type.size() as u64).unwrap_or(usize::MAX);
        Some(Self {
            points: header.points,
            axis,
            data_type,
            z: Vec::with_capacity(header.points.min(hinted)),
            partial: [0; 8],
            partial_length: 0,
            received: 0,
        })
    }

    /// Decodes the next piece of the member.
    pub fn push(&mut self, mut piece: &[u8]) {
        self.received += piece.len() as u64;
        let size = self.data_type.size();
        if self.partial_length > 0 {
            // Complete the record the last piece cut.
            let missing = (size - self.partial_length).min(piece.len());
            self.partial[self.partial_length..self.partial_length + missing]
                .copy_from_slice(&piece[..missing]);
            self.partial_length += missing;
            piece = &piece[missing..];
            if self.partial_length < size {
                return;
            }
            let record = &self.partial[..size];
            push_heights(&mut self.z, self.points, &self.axis, self.data_type, record);
            self.partial_length = 0;
        }
        let whole = piece.len() / size * size;
        push_heights(
            &mut self.z,
            self.points,
            &self.axis,
            self.data_type,
            &piece[..whole],
        );
        let rest = &piece[whole..];
        self.partial[..rest.len()].copy_from_slice(rest);
        self.partial_length = rest.len();
    }

    /// The heights, once the whole member was pushed; its length checked as [`decode_binary`]
    /// checks it.
    pub fn finish(
        self,
        header: &Header,
        warnings: &mut Vec<String>,
    ) -> Result<Columns, FormatError> {
        check_length(header, self.received, self.data_type.size(), warnings)?;
        Ok(Columns {
            x: None,
            y: None,
            z: self.z,
        })
    }
}

/// Decodes `data.bin`. Its length must be what the header declares for all layers.
pub(super) fn decode_binary(
    header: &Header,
    data: &[u8],
    warnings: &mut Vec<String>,
) -> Result<Columns, FormatError> {
    let record = record_size(header)?;
    check_length(header, data.len() as u64, record, warnings)?;
    if let Some((axis, data_type)) = heights_only(header) {
        // The usual layout, heights only: one pass over the records (the same values as below).
        let mut z = Vec::with_capacity(header.points.min(data.len() / record));
        push_heights(&mut z, header.points, &axis, data_type, data);
        return Ok(Columns {
            x: None,
            y: None,
            z,
        });
    }
    let axes = header.stored_axes();
    let mut columns = Columns::new(header);
    for (index, point) in data.chunks_exact(record).take(header.points).enumerate() {
        let mut start = 0;
        for axis in &axes {
            let Some(data_type) = axis.stored() else {
                continue;
            };
            let end = start + data_type.size();
            let value = point
                .get(start..end)
                .and_then(|bytes| raw_value(data_type, bytes))
                .map(|raw| axis.metres(raw))
                .unwrap_or(f64::NAN);
            start = end;
            match axis.name {
                "CX" => set(&mut columns.x, index, value),
                "CY" => set(&mut columns.y, index, value),
                _ => {
                    if let Some(slot) = columns.z.get_mut(index) {
                        *slot = value;
                    }
                }
            }
        }
    }
    Ok(columns)
}

/// Parses one stored value of `data_type`: integers exactly, float32 through `f32` so that a text
/// list and its binary twin give the same heights.
fn parse_value(data_type: DataType, text: &str, index: usize) -> Result<f64, FormatError> {
    let bad = || {
        FormatError::corrupt(
            FORMAT,
            format!(
                "point {index} of the DataList holds '{}', not a number",
                clip(text)
            ),
        )
    };
    match data_type {
        DataType::Int16 | DataType::Int32 => match text.parse::<i64>() {
            Ok(value) => Ok(value as f64),
            Err(_) => text.parse::<f64>().map_err(|_| bad()),
        },
        DataType::Float32 => text.parse::<f32>().map(f64::from).map_err(|_| bad()),
        DataType::Float64 => text.parse::<f64>().map_err(|_| bad()),
    }
}

/// Decodes the `Datum` texts. A `Datum` holds the values of the absolute axes separated by `;`
/// (`x;y;z`, `y;z` or just `z`); an empty `Datum` or an empty z is a missing point. A three-value
/// `Datum` with incremental x and y carries their indices, which are ignored.
pub(super) fn decode_text(
    header: &Header,
    document: &Document,
    warnings: &mut Vec<String>,
) -> Result<Columns, FormatError> {
    let mut columns = Columns::new(header);
    let z_type = header.z.stored().unwrap_or(DataType::Float64);
    let lateral_absolute = [header.x, header.y]
        .into_iter()
        .filter(|a| a.kind == AxisKind::Absolute)
        .count();
    let count = document.for_each_datum(header.points, |index, text| {
        if text.is_empty() {
            return Ok(());
        }
        let fields: Vec<&str> = text.split(';').map(str::trim).collect();
        let (x_text, y_text, z_text) = match fields.as_slice() {
            [z] => (None, None, *z),
            [lateral, z] if lateral_absolute == 1 => {
                if header.x.kind == AxisKind::Absolute {
                    (Some(*lateral), None, *z)
                } else {
                    (None, Some(*lateral), *z)
                }
            }
            [x, y, z] => (Some(*x), Some(*y), *z),
            _ => {
                return Err(FormatError::corrupt(
                    FORMAT,
                    format!(
                        "point {index} of the DataList holds {} values ('{}') for {} stored axes",
                        fields.len(),
                        clip(text),
                        lateral_absolute + 1
                    ),
                ))
            }
        };
        for (axis, value_text, column) in [
            (&header.x, x_text, &mut columns.x),
            (&header.y, y_text, &mut columns.y),
        ] {
            if let (Some(data_type), Some(value_text)) = (axis.stored(), value_text) {
                if !value_text.is_empty() {
                    let value = axis.metres(parse_value(data_type, value_text, index)?);
                    set(column, index, value);
                }
            }
        }
        if !z_text.is_empty() {
            let value = header.z.metres(parse_value(z_type, z_text, index)?);
            if let Some(slot) = columns.z.get_mut(index) {
                *slot = value;
            }
        }
        Ok(())
    })?;
    let expected = (header.points as u64).saturating_mul(header.layers);
    if count < expected {
        return Err(FormatError::truncated(
            FORMAT,
            format!(
                "the DataList holds {count} points; {} x {} x {} need {expected}",
                header.nx, header.ny, header.layers
            ),
        ));
    }
    if count > expected {
        warnings.push(format!(
            "the X3P DataList holds {} points more than its {} x {} x {} grid; they were ignored",
            count - expected,
            header.nx,
            header.ny,
            header.layers
        ));
    }
    Ok(columns)
}

/// Marks as missing every point whose bit in `valid.bin` is 0 (bit `k % 8` of byte `k / 8`).
pub(super) fn apply_valid_bits(z: &mut [f64], bits: &[u8]) -> Result<usize, FormatError> {
    let needed = z.len().div_ceil(8);
    if bits.len() < needed {
        return Err(FormatError::truncated(
            FORMAT,
            format!(
                "the valid-point mask holds {} bytes; {} points need {needed}",
                bits.len(),
                z.len()
            ),
        ));
    }
    let mut masked = 0;
    for (chunk, &byte) in z.chunks_mut(8).zip(bits) {
        for (bit, height) in chunk.iter_mut().enumerate() {
            if byte >> bit & 1 == 0 {
                *height = f64::NAN;
                masked += 1;
            }
        }
    }
    Ok(masked)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::Limits;

    fn header(axes: &str, nx: usize, ny: usize, layers: usize, record3: &str) -> (String, Header) {
        let xml = format!(
            "<ISO5436_2><Record1><FeatureType>SUR</FeatureType><Axes>{axes}</Axes></Record1>\
             <Record3><MatrixDimension><SizeX>{nx}</SizeX><SizeY>{ny}</SizeY><SizeZ>{layers}</SizeZ>\
             </MatrixDimension>{record3}</Record3></ISO5436_2>"
        );
        let document = Document::parse(&xml).unwrap();
        let header = Header::read(&document, &Limits::default()).unwrap();
        (xml, header)
    }

    const INCREMENTAL: &str = "<CX><AxisType>I</AxisType><Increment>1</Increment></CX>\
        <CY><AxisType>I</AxisType><Increment>1</Increment></CY>";

    #[test]
    fn valid_bits_are_least_significant_first() {
        // sample1_bin's mask 0x7F 0xFF: point 7 (the eighth) is the only invalid one.
        let mut z = vec![1.0; 16];
        assert_eq!(apply_valid_bits(&mut z, &[0x7F, 0xFF]).unwrap(), 1);
        assert!(z[7].is_nan());
        assert_eq!(z.iter().filter(|h| h.is_nan()).count(), 1);
        assert!(apply_valid_bits(&mut z, &[0xFF]).is_err());
    }

    #[test]
    fn binary_int16_is_scaled_and_length_checked() {
        let axes = format!(
            "{INCREMENTAL}<CZ><AxisType>A</AxisType><DataType>I</DataType>\
             <Increment>0.001</Increment><Offset>-0.5</Offset></CZ>"
        );
        let (_, h) = header(
            &axes,
            2,
            2,
            1,
            "<DataLink><PointDataLink>d.bin</PointDataLink></DataLink>",
        );
        let raw: Vec<u8> = [986i16, -308, 0, 1548]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let mut warnings = Vec::new();
        let columns = decode_binary(&h, &raw, &mut warnings).unwrap();
        assert!((columns.z[0] - 0.486).abs() < 1e-12);
        assert!((columns.z[1] - (-0.808)).abs() < 1e-12);
        assert!(columns.x.is_none() && warnings.is_empty());
        assert!(matches!(
            decode_binary(&h, &raw[..7], &mut warnings),
            Err(FormatError::Truncated { .. })
        ));
    }

    const LINK: &str = "<DataLink><PointDataLink>d.bin</PointDataLink></DataLink>";

    #[test]
    fn heights_streamed_in_any_pieces_equal_the_whole_member_decoded() {
        // Every type, pieces cutting records at every offset, a spare layer and trailing bytes.
        for (code, size) in [("I", 2), ("L", 4), ("F", 4), ("D", 8)] {
            let axes = format!(
                "{INCREMENTAL}<CZ><AxisType>A</AxisType><DataType>{code}</DataType>\
                 <Increment>0.5</Increment><Offset>-1</Offset></CZ>"
            );
            let (_, h) = header(&axes, 3, 2, 2, LINK);
            let raw: Vec<u8> = (0..2 * 6 * size + 3)
                .map(|k| (k * 37 % 251) as u8)
                .collect();
            let mut whole_warnings = Vec::new();
            let whole = decode_binary(&h, &raw, &mut whole_warnings).unwrap();
            assert_eq!(whole.z.len(), 6);
            assert_eq!(whole_warnings.len(), 1, "{code}: the 3 trailing bytes");
            for piece in 1..=raw.len() {
                let mut stream = HeightsStream::new(&h, raw.len() as u64).unwrap();
                raw.chunks(piece).for_each(|p| stream.push(p));
                let mut warnings = Vec::new();
                let columns = stream.finish(&h, &mut warnings).unwrap();
                let bits = |z: &[f64]| z.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(&columns.z),
                    bits(&whole.z),
                    "{code}, pieces of {piece}"
                );
                assert_eq!(warnings, whole_warnings);
            }
            let mut short = HeightsStream::new(&h, 0).unwrap();
            short.push(&raw[..2 * 6 * size - 1]);
            assert!(matches!(
                short.finish(&h, &mut Vec::new()),
                Err(FormatError::Truncated { .. })
            ));
        }
        let absolute_x = "<CX><AxisType>A</AxisType><DataType>F</DataType></CX>\
            <CY><AxisType>I</AxisType><Increment>1</Increment></CY>\
            <CZ><AxisType>A</AxisType><DataType>F</DataType></CZ>";
        let (_, h) = header(absolute_x, 2, 2, 1, LINK);
        assert!(
            HeightsStream::new(&h, 16).is_none(),
            "x stored too: not heights only"
        );
    }

    #[test]
    fn binary_records_interleave_absolute_axes_and_layers_follow() {
        let axes = "<CX><AxisType>A</AxisType><DataType>F</DataType></CX>\
            <CY><AxisType>I</AxisType><Increment>1</Increment></CY>\
            <CZ><AxisType>A</AxisType><DataType>D</DataType></CZ>";
        let (_, h) = header(
            axes,
            2,
            2,
            2,
            "<DataLink><PointDataLink>d.bin</PointDataLink></DataLink>",
        );
        let mut raw = Vec::new();
        for k in 0..8 {
            raw.extend_from_slice(&(k as f32 * 0.5).to_le_bytes());
            raw.extend_from_slice(&(100.0 + k as f64).to_le_bytes());
        }
        let columns = decode_binary(&h, &raw, &mut Vec::new()).unwrap();
        assert_eq!(columns.x.as_deref(), Some(&[0.0, 0.5, 1.0, 1.5][..]));
        assert_eq!(columns.z, vec![100.0, 101.0, 102.0, 103.0]);
        assert!(columns.y.is_none());
    }

    #[test]
    fn text_points_take_every_documented_form() {
        let axes = "<CX><AxisType>I</AxisType><Increment>1</Increment></CX>\
            <CY><AxisType>A</AxisType><DataType>I</DataType><Increment>2</Increment><Offset>1</Offset></CY>\
            <CZ><AxisType>A</AxisType><DataType>D</DataType><Offset>2</Offset></CZ>";
        let (xml, h) = header(
            axes,
            2,
            2,
            1,
            "<DataList><Datum>1;0.5</Datum><Datum/><Datum>2;</Datum><Datum>0;2;-1.5</Datum></DataList>",
        );
        let document = Document::parse(&xml).unwrap();
        let columns = decode_text(&h, &document, &mut Vec::new()).unwrap();
        assert_eq!(columns.z[0], 2.5);
        assert!(columns.z[1].is_nan() && columns.z[2].is_nan());
        assert_eq!(columns.z[3], 0.5);
        let y = columns.y.unwrap();
        assert_eq!((y[0], y[2], y[3]), (3.0, 5.0, 5.0));
    }

    #[test]
    fn text_list_too_short_or_not_numbers_is_refused() {
        let axes = format!("{INCREMENTAL}<CZ><AxisType>A</AxisType><DataType>D</DataType></CZ>");
        let (xml, h) = header(
            &axes,
            2,
            2,
            1,
            "<DataList><Datum>1</Datum><Datum>2</Datum></DataList>",
        );
        let document = Document::parse(&xml).unwrap();
        assert!(matches!(
            decode_text(&h, &document, &mut Vec::new()),
            Err(FormatError::Truncated { .. })
        ));
        let (xml, h) = header(
            &axes,
            2,
            2,
            1,
            "<DataList><Datum>1</Datum><Datum>x</Datum><Datum>1</Datum><Datum>1</Datum></DataList>",
        );
        let document = Document::parse(&xml).unwrap();
        assert!(matches!(
            decode_text(&h, &document, &mut Vec::new()),
            Err(FormatError::Corrupt { .. })
        ));
    }

    #[test]
    fn float32_text_matches_float32_binary() {
        let text = "0.1";
        let from_text = parse_value(DataType::Float32, text, 0).unwrap();
        let from_binary = raw_value(DataType::Float32, &0.1f32.to_le_bytes()).unwrap();
        assert_eq!(from_text, from_binary);
    }
}
