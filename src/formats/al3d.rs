//! Alicona Imaging AL3D reader (InfiniteFocus / MeasureSuite exports).
//!
//! Byte layout (Gwyddion `modules/file/alicona.c`, SurfaceTopography `IO/AL3D.py`, Bio-Formats
//! `AliconaReader.java`; checked against `tests/data/al3d/al3d-1.al3d`):
//!
//! 1. the 17-byte signature `AliconaImaging\0\r\n`;
//! 2. tags of 52 bytes each: a 20-byte NUL-padded key, a 30-byte NUL-padded value and CR LF. The
//!    first two are `Version` and `TagCount`; `TagCount` further tags follow (`Cols`, `Rows`,
//!    `PixelSizeXMeter`, `PixelSizeYMeter`, `InvalidPixelValue`, `DepthImageOffset`, ...);
//! 3. a 256-byte comment ending in CR LF;
//! 4. at `DepthImageOffset`, the depth image: `Rows` rows of `Cols` little-endian `f32` heights in
//!    metres, each row padded to a multiple of 8 bytes (row stride `ceil(4 Cols / 8) * 8`);
//! 5. texture planes at `TextureImageOffset` (not read).
//!
//! `Cols` is the number of points along x (nx), `Rows` along y (ny). Points equal to
//! `InvalidPixelValue` (compared in `f32`, as stored) or not finite are masked.

use super::{build_map, BinaryReader, FormatError, ReadOptions};
use crate::surface::{HeightMap, Metadata};

const FORMAT: &str = "AL3D";
const MAGIC: &[u8] = b"AliconaImaging\x00\r\n";
const KEY_SIZE: usize = 20;
const VALUE_SIZE: usize = 30;
const TAG_SIZE: usize = KEY_SIZE + VALUE_SIZE + 2;
const COMMENT_SIZE: usize = 256;
/// Instrument family that writes AL3D files.
const INSTRUMENT: &str = "Alicona InfiniteFocus";

/// Whether the bytes start with the AL3D signature.
pub(crate) fn detect(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

/// One key/value record of the header.
#[derive(Debug, Clone, PartialEq)]
struct Tag {
    key: String,
    value: String,
}

/// The parsed header: all tags and the comment, plus where the header ends.
#[derive(Debug, Clone, PartialEq)]
struct Header {
    tags: Vec<Tag>,
    comment: String,
    end: usize,
}

impl Header {
    fn get(&self, key: &str) -> Option<&str> {
        self.tags
            .iter()
            .find(|tag| tag.key == key)
            .map(|tag| tag.value.as_str())
    }

    fn require(&self, key: &str) -> Result<&str, FormatError> {
        self.get(key)
            .ok_or_else(|| FormatError::corrupt(FORMAT, format!("the header has no {key} tag")))
    }

    fn whole_number(&self, key: &str) -> Result<u64, FormatError> {
        let value = self.require(key)?;
        value.trim().parse::<u64>().map_err(|_| {
            FormatError::corrupt(
                FORMAT,
                format!("tag {key} holds '{value}', not a non-negative whole number"),
            )
        })
    }

    fn positive_length(&self, key: &str) -> Result<f64, FormatError> {
        let value = self.require(key)?;
        match value.trim().parse::<f64>() {
            Ok(length) if length.is_finite() && length > 0.0 => Ok(length),
            _ => Err(FormatError::corrupt(
                FORMAT,
                format!("tag {key} holds '{value}', not a positive length in metres"),
            )),
        }
    }
}

/// Text of a fixed NUL-padded field: cut at the first NUL, trimmed.
fn field_text(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(bytes.get(..end).unwrap_or_default())
        .trim()
        .to_string()
}

fn read_tag(reader: &mut BinaryReader<'_>) -> Result<Tag, FormatError> {
    let offset = reader.position();
    let raw = reader.take(TAG_SIZE)?;
    if raw.get(KEY_SIZE + VALUE_SIZE..) != Some(b"\r\n".as_slice()) {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the header tag at offset {offset} lacks its CR LF terminator"),
        ));
    }
    Ok(Tag {
        key: field_text(raw.get(..KEY_SIZE).unwrap_or_default()),
        value: field_text(raw.get(KEY_SIZE..KEY_SIZE + VALUE_SIZE).unwrap_or_default()),
    })
}

fn read_header(bytes: &[u8]) -> Result<Header, FormatError> {
    let mut reader = BinaryReader::new(bytes, FORMAT);
    if reader.take(MAGIC.len())? != MAGIC {
        return Err(FormatError::corrupt(
            FORMAT,
            "the file does not start with the AliconaImaging signature",
        ));
    }
    let version = read_tag(&mut reader)?;
    if version.key != "Version" {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the first tag is '{}', not Version", version.key),
        ));
    }
    let counter = read_tag(&mut reader)?;
    if counter.key != "TagCount" {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the second tag is '{}', not TagCount", counter.key),
        ));
    }
    let count: u64 = counter.value.trim().parse().map_err(|_| {
        FormatError::corrupt(
            FORMAT,
            format!("TagCount holds '{}', not a whole number", counter.value),
        )
    })?;
    let tag_bytes = count.checked_mul(TAG_SIZE as u64);
    if tag_bytes.is_none_or(|needed| needed > reader.remaining() as u64) {
        return Err(FormatError::truncated(
            FORMAT,
            format!(
                "the header declares {count} tags but only {} bytes follow",
                reader.remaining()
            ),
        ));
    }
    // `count` tags fit in the file, so the vector is bounded by the file size.
    let mut tags = Vec::with_capacity(count as usize + 2);
    tags.push(version);
    tags.push(counter);
    for _ in 0..count {
        tags.push(read_tag(&mut reader)?);
    }
    let comment = field_text(reader.take(COMMENT_SIZE)?);
    Ok(Header {
        tags,
        comment,
        end: reader.position(),
    })
}

/// Objective magnification from a tag value such as `50`, `50x`, `x50` or `IFM 50x objective`.
/// `plain_number_allowed` accepts a bare number (for the `Magnification` tag itself).
fn magnification_from(value: &str, plain_number_allowed: bool) -> Option<f64> {
    let positive = |text: &str| {
        text.parse::<f64>()
            .ok()
            .filter(|m| m.is_finite() && *m > 0.0)
    };
    if plain_number_allowed {
        if let Some(m) = positive(value.trim()) {
            return Some(m);
        }
    }
    value
        .split(|c: char| c.is_whitespace() || matches!(c, '_' | '-' | ',' | ';' | '(' | ')'))
        .filter(|token| token.len() > 1)
        .find_map(|token| {
            let number = token
                .strip_suffix(['x', 'X'])
                .or_else(|| token.strip_prefix(['x', 'X']))?;
            positive(number)
        })
}

/// Magnification from the `Magnification` tag (AL3D specification) or an objective-name tag.
fn magnification(header: &Header) -> Option<f64> {
    if let Some(m) = header
        .get("Magnification")
        .and_then(|value| magnification_from(value, true))
    {
        return Some(m);
    }
    header
        .tags
        .iter()
        .filter(|tag| {
            let key = tag.key.to_ascii_lowercase();
            key.contains("objective") || key.contains("magnification")
        })
        .find_map(|tag| magnification_from(&tag.value, false))
}

/// Reads the depth image of an AL3D file as a height map in metres.
pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let header = read_header(bytes)?;
    let nx = header.whole_number("Cols")?;
    let ny = header.whole_number("Rows")?;
    let count = options.limits.check_grid(FORMAT, nx, ny)?;
    let dx = header.positive_length("PixelSizeXMeter")?;
    let dy = header.positive_length("PixelSizeYMeter")?;

    let offset = match header.get("DepthImageOffset") {
        Some(value) => value.trim().parse::<u64>().map_err(|_| {
            FormatError::corrupt(
                FORMAT,
                format!("DepthImageOffset holds '{value}', not a byte offset"),
            )
        })?,
        None => {
            return Err(FormatError::not_areal(
                FORMAT,
                "the file has no depth image (no DepthImageOffset tag)",
            ))
        }
    };
    if offset < header.end as u64 {
        return Err(FormatError::corrupt(
            FORMAT,
            format!(
                "DepthImageOffset {offset} points into the {}-byte header",
                header.end
            ),
        ));
    }
    // Row length, row stride (padded to 8 bytes) and the end of the image, all checked.
    let layout = nx.checked_mul(4).and_then(|row_bytes| {
        let stride = row_bytes.div_ceil(8).checked_mul(8)?;
        let end = (ny - 1)
            .checked_mul(stride)?
            .checked_add(row_bytes)?
            .checked_add(offset)?;
        Some((row_bytes, stride, end))
    });
    let (row_bytes, stride) = match layout {
        Some((row_bytes, stride, end)) if end <= bytes.len() as u64 => {
            (row_bytes as usize, stride as usize)
        }
        _ => {
            return Err(FormatError::truncated(
                FORMAT,
                format!(
                    "the {nx} x {ny} depth image at offset {offset} runs past the end of the {}-byte file",
                    bytes.len()
                ),
            ))
        }
    };

    let invalid = header
        .get("InvalidPixelValue")
        .and_then(|value| value.trim().parse::<f64>().ok())
        .map(|value| value as f32);
    // All three are below the file length or the point limit, so they fit in usize.
    let (nx, ny, offset) = (nx as usize, ny as usize, offset as usize);
    let mut heights = Vec::with_capacity(count);
    for j in 0..ny {
        let start = offset + j * stride;
        let row = bytes.get(start..start + row_bytes).ok_or_else(|| {
            FormatError::truncated(FORMAT, format!("depth image row {j} is cut off"))
        })?;
        for chunk in row.chunks_exact(4) {
            let mut raw = [0u8; 4];
            raw.copy_from_slice(chunk);
            let value = f32::from_le_bytes(raw);
            let masked = !value.is_finite() || Some(value) == invalid;
            heights.push(if masked { f64::NAN } else { f64::from(value) });
        }
    }

    let metadata = Metadata {
        instrument: Some(INSTRUMENT.to_string()),
        magnification: magnification(&header),
        title: (!header.comment.is_empty()).then(|| header.comment.clone()),
        ..Metadata::default()
    };
    Ok(build_map(FORMAT, nx, ny, dx, dy, heights)?.with_metadata(metadata))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::Limits;

    fn tag(key: &str, value: &str) -> Vec<u8> {
        let mut out = vec![0u8; TAG_SIZE];
        out[..key.len()].copy_from_slice(key.as_bytes());
        out[KEY_SIZE..KEY_SIZE + value.len()].copy_from_slice(value.as_bytes());
        out[KEY_SIZE + VALUE_SIZE] = b'\r';
        out[KEY_SIZE + VALUE_SIZE + 1] = b'\n';
        out
    }

    /// A file with the given tags (after Version and TagCount), a comment and `data` after it.
    fn file(tags: &[(&str, &str)], data: &[u8]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.extend(tag("Version", "1"));
        out.extend(tag("TagCount", &tags.len().to_string()));
        for (key, value) in tags {
            out.extend(tag(key, value));
        }
        let mut comment = vec![0u8; COMMENT_SIZE];
        comment[..4].copy_from_slice(b"test");
        comment[COMMENT_SIZE - 2] = b'\r';
        comment[COMMENT_SIZE - 1] = b'\n';
        out.extend(comment);
        out.extend_from_slice(data);
        out
    }

    fn header_length(tag_count: usize) -> usize {
        MAGIC.len() + (tag_count + 2) * TAG_SIZE + COMMENT_SIZE
    }

    /// A 3 x 2 map: rows of 12 bytes padded to 16.
    fn small_map(invalid: &str) -> Vec<u8> {
        let offset = header_length(7).to_string();
        let tags = [
            ("Cols", "3"),
            ("Rows", "2"),
            ("PixelSizeXMeter", "1e-6"),
            ("PixelSizeYMeter", "2e-6"),
            ("InvalidPixelValue", invalid),
            ("DepthImageOffset", offset.as_str()),
            ("ObjectiveName", "IFM 20x"),
        ];
        let mut data = Vec::new();
        for row in [[1.0f32, 2.0, 3.0e15], [4.0, f32::NAN, 6.0]] {
            for value in row {
                data.extend(value.to_le_bytes());
            }
            data.extend([0xAB; 4]); // padding to 16 bytes
        }
        file(&tags, &data)
    }

    #[test]
    fn detects_signature_only() {
        assert!(detect(&small_map("3e15")));
        assert!(!detect(b"AliconaImagin"));
        assert!(!detect(b"DIGITAL SURF"));
    }

    #[test]
    fn reads_padded_rows_and_masks_invalid_points() {
        // 3.000000028082e+15 is the value al3d-1.al3d uses; it equals 3e15 once stored as f32.
        let map = read(&small_map("3.000000028082e+15"), &ReadOptions::default()).unwrap();
        assert_eq!((map.nx(), map.ny()), (3, 2));
        assert_eq!((map.dx(), map.dy()), (1e-6, 2e-6));
        assert_eq!(map.get(0, 0), 1.0);
        assert_eq!(map.get(1, 0), 2.0);
        assert!(map.get(2, 0).is_nan(), "InvalidPixelValue is masked");
        assert_eq!(
            map.get(0, 1),
            4.0,
            "the second row starts after the padding"
        );
        assert!(map.get(1, 1).is_nan(), "NaN is masked");
        assert_eq!(map.get(2, 1), 6.0);
        assert_eq!(map.valid_count(), 4);
        assert_eq!(map.metadata.magnification, Some(20.0));
        assert_eq!(map.metadata.title.as_deref(), Some("test"));
    }

    #[test]
    fn refuses_huge_grids_before_allocating() {
        let tags = [
            ("Cols", "1000000000"),
            ("Rows", "1000000000"),
            ("PixelSizeXMeter", "1e-6"),
            ("PixelSizeYMeter", "1e-6"),
            ("DepthImageOffset", "1000"),
        ];
        let error = read(&file(&tags, &[]), &ReadOptions::default()).unwrap_err();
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
    }

    #[test]
    fn truncated_depth_image_is_an_error() {
        let mut bytes = small_map("3e15");
        bytes.truncate(bytes.len() - 9);
        let error = read(&bytes, &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Truncated { .. }), "{error}");
        // The last row's padding may be missing: 4 bytes less still reads.
        let mut bytes = small_map("3e15");
        bytes.truncate(bytes.len() - 4);
        assert!(read(&bytes, &ReadOptions::default()).is_ok());
    }

    #[test]
    fn truncated_or_damaged_header_is_an_error() {
        let bytes = small_map("3e15");
        for cut in [10, MAGIC.len() + 30, MAGIC.len() + TAG_SIZE + 10, 200, 500] {
            let error = read(&bytes[..cut], &ReadOptions::default()).unwrap_err();
            assert!(
                matches!(error, FormatError::Truncated { .. }),
                "cut {cut}: {error}"
            );
        }
        let mut bytes = small_map("3e15");
        bytes[MAGIC.len() + TAG_SIZE - 1] = b' ';
        let error = read(&bytes, &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Corrupt { .. }), "{error}");
    }

    #[test]
    fn absurd_tag_count_is_truncated_not_allocated() {
        let mut out = MAGIC.to_vec();
        out.extend(tag("Version", "1"));
        out.extend(tag("TagCount", "18446744073709551615"));
        let error = read(&out, &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Truncated { .. }), "{error}");
    }

    #[test]
    fn missing_tags_and_bad_values_are_reported() {
        let tags = [("Cols", "3"), ("Rows", "2"), ("PixelSizeXMeter", "1e-6")];
        let error = read(&file(&tags, &[]), &ReadOptions::default()).unwrap_err();
        assert!(error.to_string().contains("PixelSizeYMeter"), "{error}");
        let tags = [
            ("Cols", "3"),
            ("Rows", "2"),
            ("PixelSizeXMeter", "1e-6"),
            ("PixelSizeYMeter", "1e-6"),
        ];
        let error = read(&file(&tags, &[]), &ReadOptions::default()).unwrap_err();
        assert!(
            matches!(error, FormatError::NotAnArealMap { .. }),
            "{error}"
        );
        let tags = [
            ("Cols", "-3"),
            ("Rows", "2"),
            ("PixelSizeXMeter", "1e-6"),
            ("PixelSizeYMeter", "1e-6"),
        ];
        let error = read(&file(&tags, &[]), &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Corrupt { .. }), "{error}");
        let tags = [
            ("Cols", "3"),
            ("Rows", "2"),
            ("PixelSizeXMeter", "0"),
            ("PixelSizeYMeter", "1e-6"),
            ("DepthImageOffset", "2000"),
        ];
        let error = read(&file(&tags, &[]), &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Corrupt { .. }), "{error}");
        let tags = [
            ("Cols", "3"),
            ("Rows", "2"),
            ("PixelSizeXMeter", "1e-6"),
            ("PixelSizeYMeter", "1e-6"),
            ("DepthImageOffset", "20"),
        ];
        let error = read(&file(&tags, &[0; 64]), &ReadOptions::default()).unwrap_err();
        assert!(error.to_string().contains("header"), "{error}");
    }

    #[test]
    fn grid_limit_is_honoured() {
        let options = ReadOptions {
            limits: Limits {
                max_points: 5,
                ..Limits::default()
            },
            ..ReadOptions::default()
        };
        let error = read(&small_map("3e15"), &options).unwrap_err();
        assert!(
            matches!(error, FormatError::TooLarge { limit: 5, .. }),
            "{error}"
        );
    }

    #[test]
    fn parses_magnification_spellings() {
        assert_eq!(magnification_from("50", true), Some(50.0));
        assert_eq!(magnification_from("50", false), None);
        assert_eq!(magnification_from("IFM-Objective 50x", false), Some(50.0));
        assert_eq!(magnification_from("x10", false), Some(10.0));
        assert_eq!(magnification_from("2.5X", false), Some(2.5));
        assert_eq!(magnification_from("MeasureSuite 5.3.6", false), None);
        assert_eq!(magnification_from("x", false), None);
        assert_eq!(magnification_from("0x", false), None);
    }
}
