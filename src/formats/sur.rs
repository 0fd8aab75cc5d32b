//! Digital Surf `.sur` reader (MountainsMap surfaces), plain and zlib-compressed.
//!
//! Byte layout of the 512-byte little-endian object header (Gwyddion `modules/file/surffile.c`,
//! SurfaceTopography `IO/SUR.py`, RosettaSciIO `digitalsurf/_api.py`; checked against
//! `tests/data/sur/sur-2.sur`):
//!
//! | offset | field |
//! |---|---|
//! | 0 | signature, 12 bytes: `DIGITAL SURF` (plain) or `DSCOMPRESSED` |
//! | 12, 14, 16, 18 | u16 format (0 = PC byte order, 257 = Macintosh), object count, version, object type |
//! | 20, 50 | object name, operator name (30 bytes each) |
//! | 80..90 | u16 material code, acquisition type, range type, special points, absolute |
//! | 98 | u16 point size in bits (16 or 32) |
//! | 100, 104 | i32 zmin, zmax |
//! | 108, 112, 116 | i32 points per line (nx), i32 lines (ny), u32 total points |
//! | 120, 124, 128 | f32 x spacing, y spacing, z spacing |
//! | 132..276 | nine 16-byte strings: axis names x, y, z; step units x, y, z; length units x, y, z |
//! | 276..288 | f32 unit ratios x, y, z |
//! | 290 | u16 inversion (0 none, 1 z inverted, 2 z inverted + mirrored in x, 3 z inverted + mirrored in y) |
//! | 334, 336 | u16 comment size, private zone size |
//! | 338 | client zone, 128 bytes |
//! | 466, 470, 474 | f32 x, y, z offsets (in the step units) |
//!
//! The comment and the private zone follow the header; then the points, row-major (each line holds
//! nx points along x), as i16 or i32. In a `DSCOMPRESSED` file the points are a directory
//! (u32 stream count, then u32 raw size and u32 compressed size per stream) followed by the zlib
//! streams, whose concatenation is the plain point array.
//!
//! Height = raw x z spacing + z offset, in the z step unit. When the special-points flag is 1,
//! non-measured points hold `zmin - 2` (RosettaSciIO; SurfaceTopography's test suite counts them,
//! e.g. 117 in sur-2.sur) and are masked.

use super::{build_map, BinaryReader, FormatError, ReadOptions};
use crate::surface::{HeightMap, Metadata};
use std::io::Read;

const FORMAT: &str = "SUR";
const HEADER_SIZE: usize = 512;
const PLAIN_SIGNATURE: &[u8; 12] = b"DIGITAL SURF";
const COMPRESSED_SIGNATURE: &[u8; 12] = b"DSCOMPRESSED";
/// `format` value of files written with Macintosh (big-endian) byte order.
const MACINTOSH_FORMAT: u16 = 257;

/// Whether the bytes start with a Digital Surf signature.
pub(crate) fn detect(bytes: &[u8]) -> bool {
    bytes.starts_with(PLAIN_SIGNATURE) || bytes.starts_with(COMPRESSED_SIGNATURE)
}

/// Digital Surf object types (MountainsMap SDK numbering, as in RosettaSciIO).
fn object_type_name(code: u16) -> &'static str {
    match code {
        1 => "a profile",
        2 => "a surface",
        3 => "a binary image",
        4 => "a series of profiles",
        5 => "a series of surfaces",
        6 => "a meridian disc",
        7 => "a multilayer profile",
        8 => "a multilayer surface",
        9 => "a parallel disc",
        10 => "an intensity image",
        11 => "an intensity surface",
        12 => "an RGB image",
        13 => "an RGB surface",
        14 => "a force curve",
        15 => "a series of force curves",
        16 => "an RGB intensity surface",
        17 => "a contour profile",
        18 => "a series of RGB images",
        20 => "a spectrum",
        21 => "a hyperspectral map",
        _ => "an unknown object",
    }
}

/// Acquisition types (Gwyddion `surffile.c`), used as the instrument description.
fn acquisition_name(code: u16) -> Option<&'static str> {
    match code {
        1 => Some("contact stylus"),
        2 => Some("scanning optical gauge"),
        3 => Some("thermocouple"),
        5 => Some("contact stylus with skid"),
        6 => Some("AFM"),
        7 => Some("STM"),
        8 => Some("video"),
        9 => Some("interferometer"),
        10 => Some("structured light projection"),
        _ => None,
    }
}

/// Metres per unit for the unit strings Digital Surf writes (`m`, `mm`, `µm` in UTF-8, Latin-1 or
/// MS-DOS code page 437, `um`, `nm`, ...). `None` for anything else.
fn metres_per_unit(raw: &[u8]) -> Option<f64> {
    let end = raw.iter().position(|&b| b == 0).unwrap_or(raw.len());
    let unit = raw.get(..end)?.trim_ascii();
    let prefix = unit.strip_suffix(b"m")?;
    match prefix {
        b"" => Some(1.0),
        b"c" => Some(1e-2),
        b"m" => Some(1e-3),
        b"u" | [0xB5] | [0xE6] | [0xC2, 0xB5] | [0xCE, 0xBC] => Some(1e-6),
        b"n" => Some(1e-9),
        b"p" => Some(1e-12),
        _ => None,
    }
}

/// The fields of the object header this reader uses.
#[derive(Debug, Clone, PartialEq)]
struct Header {
    compressed: bool,
    byte_order_format: u16,
    object_count: u16,
    object_type: u16,
    object_name: String,
    acquisition: u16,
    special_points: u16,
    point_bits: u16,
    zmin: i32,
    nx: i32,
    ny: i32,
    total_points: u32,
    dx: f32,
    dy: f32,
    dz: f32,
    x_unit: [u8; 16],
    y_unit: [u8; 16],
    z_unit: [u8; 16],
    z_unit_ratio: f32,
    inversion: u16,
    comment_size: u16,
    private_size: u16,
    z_offset: f32,
}

fn unit_field(reader: &mut BinaryReader<'_>) -> Result<[u8; 16], FormatError> {
    let mut unit = [0u8; 16];
    unit.copy_from_slice(reader.take(16)?);
    Ok(unit)
}

fn read_header(bytes: &[u8]) -> Result<Header, FormatError> {
    let mut reader = BinaryReader::new(bytes, FORMAT);
    if bytes.len() < HEADER_SIZE {
        return Err(FormatError::truncated(
            FORMAT,
            format!(
                "the file has {} bytes, less than the {HEADER_SIZE}-byte header",
                bytes.len()
            ),
        ));
    }
    let signature = reader.take(12)?;
    let compressed = signature == COMPRESSED_SIGNATURE;
    if !compressed && signature != PLAIN_SIGNATURE {
        return Err(FormatError::corrupt(
            FORMAT,
            "the file does not start with DIGITAL SURF or DSCOMPRESSED",
        ));
    }
    let byte_order_format = reader.u16_le()?;
    let object_count = reader.u16_le()?;
    let _version = reader.u16_le()?;
    let object_type = reader.u16_le()?;
    let object_name = reader.fixed_string(30)?;
    let _operator_name = reader.fixed_string(30)?;
    let _material_code = reader.u16_le()?;
    let acquisition = reader.u16_le()?;
    let _range = reader.u16_le()?;
    let special_points = reader.u16_le()?;
    let _absolute = reader.u16_le()?;
    reader.skip(8)?; // gauge resolution, W size
    let point_bits = reader.u16_le()?;
    let zmin = reader.i32_le()?;
    let _zmax = reader.i32_le()?;
    let nx = reader.i32_le()?;
    let ny = reader.i32_le()?;
    let total_points = reader.u32_le()?;
    let dx = reader.f32_le()?;
    let dy = reader.f32_le()?;
    let dz = reader.f32_le()?;
    reader.skip(48)?; // axis names
    let x_unit = unit_field(&mut reader)?;
    let y_unit = unit_field(&mut reader)?;
    let z_unit = unit_field(&mut reader)?;
    reader.skip(48)?; // length units
    let _x_unit_ratio = reader.f32_le()?;
    let _y_unit_ratio = reader.f32_le()?;
    let z_unit_ratio = reader.f32_le()?;
    let _imprint = reader.u16_le()?;
    let inversion = reader.u16_le()?;
    reader.seek(334)?;
    let comment_size = reader.u16_le()?;
    let private_size = reader.u16_le()?;
    reader.seek(474)?;
    let z_offset = reader.f32_le()?;
    Ok(Header {
        compressed,
        byte_order_format,
        object_count,
        object_type,
        object_name,
        acquisition,
        special_points,
        point_bits,
        zmin,
        nx,
        ny,
        total_points,
        dx,
        dy,
        dz,
        x_unit,
        y_unit,
        z_unit,
        z_unit_ratio,
        inversion,
        comment_size,
        private_size,
        z_offset,
    })
}

/// Spacing in metres from a stored step and its unit string.
fn spacing_metres(step: f32, unit: &[u8; 16], axis: &str) -> Result<f64, FormatError> {
    let scale = metres_per_unit(unit).ok_or_else(|| unknown_unit(unit, axis))?;
    let spacing = f64::from(step).abs() * scale;
    if spacing.is_finite() && spacing > 0.0 {
        Ok(spacing)
    } else {
        Err(FormatError::corrupt(
            FORMAT,
            format!("the {axis} spacing is {step}, not a positive length"),
        ))
    }
}

fn unknown_unit(unit: &[u8; 16], axis: &str) -> FormatError {
    let end = unit.iter().position(|&b| b == 0).unwrap_or(unit.len());
    let text = String::from_utf8_lossy(unit.get(..end).unwrap_or_default());
    FormatError::unsupported(
        FORMAT,
        format!("the {axis} unit '{}' is not a length unit", text.trim()),
    )
}

/// The plain point bytes of the first object: read in place, or inflated from the zlib streams
/// with at most `min(expected, limit)` bytes produced.
fn point_bytes<'a>(
    bytes: &'a [u8],
    start: usize,
    header: &Header,
    expected: usize,
    options: &ReadOptions,
) -> Result<std::borrow::Cow<'a, [u8]>, FormatError> {
    let mut reader = BinaryReader::new(bytes, FORMAT);
    reader.seek(start).map_err(|_| {
        FormatError::truncated(FORMAT, "the file ends inside its comment or private zone")
    })?;
    if !header.compressed {
        if reader.remaining() < expected {
            return Err(FormatError::truncated(
                FORMAT,
                format!(
                    "{} x {} points of {} bits need {expected} bytes, only {} follow the header",
                    header.nx,
                    header.ny,
                    header.point_bits,
                    reader.remaining()
                ),
            ));
        }
        return Ok(std::borrow::Cow::Borrowed(reader.take(expected)?));
    }

    let limit = options.limits.max_decompressed_bytes;
    if expected as u64 > limit {
        return Err(decompression_limit(limit));
    }
    let stream_count = reader.u32_le()?;
    if stream_count == 0 {
        return Err(FormatError::corrupt(
            FORMAT,
            "the compressed data has no stream",
        ));
    }
    if u64::from(stream_count) * 8 > reader.remaining() as u64 {
        return Err(FormatError::truncated(
            FORMAT,
            format!(
                "the directory of {stream_count} compressed streams runs past the end of the file"
            ),
        ));
    }
    let mut directory = Vec::with_capacity(stream_count as usize);
    let mut total_raw: u64 = 0;
    for _ in 0..stream_count {
        let raw_size = reader.u32_le()?;
        let zip_size = reader.u32_le()?;
        total_raw += u64::from(raw_size);
        directory.push((raw_size, zip_size));
    }
    if total_raw > limit {
        return Err(decompression_limit(limit));
    }
    if total_raw != expected as u64 {
        return Err(FormatError::corrupt(
            FORMAT,
            format!(
                "the compressed streams hold {total_raw} bytes, the {} x {} points need {expected}",
                header.nx, header.ny
            ),
        ));
    }
    // Grows with the data actually inflated, never past `expected` + 1 bytes per stream.
    let mut points = Vec::new();
    for (index, (raw_size, zip_size)) in directory.into_iter().enumerate() {
        let stream = reader.take(zip_size as usize).map_err(|_| {
            FormatError::truncated(
                FORMAT,
                format!(
                    "compressed stream {index} ({zip_size} bytes) runs past the end of the file"
                ),
            )
        })?;
        let before = points.len();
        flate2::read::ZlibDecoder::new(stream)
            .take(u64::from(raw_size) + 1)
            .read_to_end(&mut points)
            .map_err(|error| {
                FormatError::corrupt(
                    FORMAT,
                    format!("compressed stream {index} does not inflate: {error}"),
                )
            })?;
        let produced = points.len() - before;
        if produced as u64 != u64::from(raw_size) {
            return Err(FormatError::corrupt(
                FORMAT,
                format!("compressed stream {index} inflates to {produced} bytes, its directory says {raw_size}"),
            ));
        }
    }
    Ok(std::borrow::Cow::Owned(points))
}

fn decompression_limit(limit: u64) -> FormatError {
    FormatError::DecompressionLimit {
        format: FORMAT,
        what: "the compressed points".into(),
        limit,
    }
}

/// Reads the first object of a Digital Surf file as a height map in metres.
pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let header = read_header(bytes)?;
    if header.byte_order_format == MACINTOSH_FORMAT {
        return Err(FormatError::unsupported(
            FORMAT,
            "the file uses Macintosh (big-endian) byte order",
        ));
    }
    let mut warnings = Vec::new();
    match header.object_type {
        2 => {}
        5 | 8 => warnings.push(format!(
            "the file holds {}; only its first surface was read",
            object_type_name(header.object_type)
        )),
        1 | 3 | 4 | 7 | 10 | 12 | 14 | 15 | 17 | 18 | 20 | 21 => {
            return Err(FormatError::not_areal(
                FORMAT,
                format!(
                    "it holds {} (object type {})",
                    object_type_name(header.object_type),
                    header.object_type
                ),
            ))
        }
        other => {
            return Err(FormatError::unsupported(
                FORMAT,
                format!("object type {other} ({})", object_type_name(other)),
            ))
        }
    }
    if header.object_count > 1 && header.object_type == 2 {
        warnings.push(format!(
            "the file holds {} objects; only the first was read",
            header.object_count
        ));
    }
    let point_size = match header.point_bits {
        16 => 2,
        32 => 4,
        other => {
            return Err(FormatError::unsupported(
                FORMAT,
                format!("points of {other} bits (only 16 and 32 are defined)"),
            ))
        }
    };
    let nx = u64::try_from(header.nx).map_err(|_| {
        FormatError::corrupt(
            FORMAT,
            format!("the header declares {} points per line", header.nx),
        )
    })?;
    let ny = u64::try_from(header.ny).map_err(|_| {
        FormatError::corrupt(FORMAT, format!("the header declares {} lines", header.ny))
    })?;
    let count = options.limits.check_grid(FORMAT, nx, ny)?;
    if u64::from(header.total_points) != nx * ny {
        return Err(FormatError::corrupt(
            FORMAT,
            format!(
                "the header declares {} points in total for a {nx} x {ny} grid",
                header.total_points
            ),
        ));
    }
    let dx = spacing_metres(header.dx, &header.x_unit, "x")?;
    let dy = spacing_metres(header.dy, &header.y_unit, "y")?;
    let z_metres =
        metres_per_unit(&header.z_unit).ok_or_else(|| unknown_unit(&header.z_unit, "z"))?;
    let dz = f64::from(header.dz) * z_metres;
    if !dz.is_finite() || dz == 0.0 {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the z spacing is {}, not a usable scale", header.dz),
        ));
    }
    let z_offset = f64::from(header.z_offset) * z_metres;
    if !z_offset.is_finite() {
        return Err(FormatError::corrupt(FORMAT, "the z offset is not a number"));
    }
    if header.z_unit_ratio.is_finite() && header.z_unit_ratio != 0.0 && header.z_unit_ratio != 1.0 {
        warnings.push(format!(
            "the z unit ratio is {} (not applied)",
            header.z_unit_ratio
        ));
    }

    let start = HEADER_SIZE + usize::from(header.comment_size) + usize::from(header.private_size);
    let expected = count.checked_mul(point_size).ok_or(FormatError::TooLarge {
        format: FORMAT,
        nx,
        ny,
        limit: options.limits.max_points,
    })?;
    let points = point_bytes(bytes, start, &header, expected, options)?;
    // Non-measured points are marked with zmin - 2 when the special-points flag is set.
    let non_measured = (header.special_points == 1).then(|| i64::from(header.zmin) - 2);
    let mut heights = Vec::with_capacity(count);
    for chunk in points.chunks_exact(point_size) {
        let raw = match chunk {
            [a, b] => i64::from(i16::from_le_bytes([*a, *b])),
            [a, b, c, d] => i64::from(i32::from_le_bytes([*a, *b, *c, *d])),
            _ => continue,
        };
        heights.push(if Some(raw) == non_measured {
            f64::NAN
        } else {
            raw as f64 * dz + z_offset
        });
    }

    let (nx, ny) = (nx as usize, ny as usize);
    match header.inversion {
        0 => {}
        1 => heights.iter_mut().for_each(|h| *h = -*h),
        2 => {
            heights.iter_mut().for_each(|h| *h = -*h);
            heights.chunks_exact_mut(nx).for_each(|row| row.reverse());
        }
        3 => {
            heights.iter_mut().for_each(|h| *h = -*h);
            let rows: Vec<Vec<f64>> = heights
                .chunks_exact(nx)
                .rev()
                .map(<[f64]>::to_vec)
                .collect();
            heights = rows.concat();
        }
        other => warnings.push(format!("unknown inversion code {other} (ignored)")),
    }

    let metadata = Metadata {
        instrument: acquisition_name(header.acquisition).map(str::to_string),
        title: (!header.object_name.is_empty()).then(|| header.object_name.clone()),
        warnings,
        ..Metadata::default()
    };
    Ok(build_map(FORMAT, nx, ny, dx, dy, heights)?.with_metadata(metadata))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::Limits;
    use std::io::Write;

    /// Header fields a test may change.
    struct Spec {
        signature: &'static [u8; 12],
        object_type: u16,
        point_bits: u16,
        special_points: u16,
        zmin: i32,
        nx: i32,
        ny: i32,
        total: Option<u32>,
        xy_unit: &'static [u8],
        z_unit: &'static [u8],
        dz: f32,
        z_offset: f32,
        inversion: u16,
        comment: &'static [u8],
    }

    impl Default for Spec {
        fn default() -> Self {
            Spec {
                signature: PLAIN_SIGNATURE,
                object_type: 2,
                point_bits: 32,
                special_points: 0,
                zmin: 0,
                nx: 3,
                ny: 2,
                total: None,
                xy_unit: b"um",
                z_unit: b"nm",
                dz: 2.0,
                z_offset: 0.0,
                inversion: 0,
                comment: b"",
            }
        }
    }

    fn put(header: &mut [u8], at: usize, bytes: &[u8]) {
        header[at..at + bytes.len()].copy_from_slice(bytes);
    }

    fn header(spec: &Spec) -> Vec<u8> {
        let mut h = vec![0u8; HEADER_SIZE];
        put(&mut h, 0, spec.signature);
        put(&mut h, 14, &1u16.to_le_bytes());
        put(&mut h, 16, &1u16.to_le_bytes());
        put(&mut h, 18, &spec.object_type.to_le_bytes());
        put(&mut h, 20, b"sample");
        put(&mut h, 82, &2u16.to_le_bytes());
        put(&mut h, 86, &spec.special_points.to_le_bytes());
        put(&mut h, 98, &spec.point_bits.to_le_bytes());
        put(&mut h, 100, &spec.zmin.to_le_bytes());
        put(&mut h, 108, &spec.nx.to_le_bytes());
        put(&mut h, 112, &spec.ny.to_le_bytes());
        let total = spec
            .total
            .unwrap_or((spec.nx as u32).wrapping_mul(spec.ny as u32));
        put(&mut h, 116, &total.to_le_bytes());
        put(&mut h, 120, &0.5f32.to_le_bytes());
        put(&mut h, 124, &0.25f32.to_le_bytes());
        put(&mut h, 128, &spec.dz.to_le_bytes());
        put(&mut h, 180, spec.xy_unit);
        put(&mut h, 196, spec.xy_unit);
        put(&mut h, 212, spec.z_unit);
        put(&mut h, 276, &1f32.to_le_bytes());
        put(&mut h, 280, &1f32.to_le_bytes());
        put(&mut h, 284, &1f32.to_le_bytes());
        put(&mut h, 290, &spec.inversion.to_le_bytes());
        put(&mut h, 334, &(spec.comment.len() as u16).to_le_bytes());
        put(&mut h, 474, &spec.z_offset.to_le_bytes());
        h.extend_from_slice(spec.comment);
        h
    }

    fn points_i32(values: &[i32]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    fn compressed(raw: &[u8], streams: usize) -> Vec<u8> {
        let length = raw.len().div_ceil(streams);
        let parts: Vec<Vec<u8>> = raw
            .chunks(length)
            .map(|part| {
                let mut encoder =
                    flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
                encoder.write_all(part).unwrap();
                encoder.finish().unwrap()
            })
            .collect();
        let mut out = (parts.len() as u32).to_le_bytes().to_vec();
        for (part, zipped) in raw.chunks(length).zip(&parts) {
            out.extend((part.len() as u32).to_le_bytes());
            out.extend((zipped.len() as u32).to_le_bytes());
        }
        for zipped in &parts {
            out.extend(zipped);
        }
        out
    }

    const VALUES: [i32; 6] = [5, 15, 25, 35, 45, 55];

    fn plain_file(spec: &Spec) -> Vec<u8> {
        let mut file = header(spec);
        file.extend(points_i32(&VALUES));
        file
    }

    #[test]
    fn detects_both_signatures() {
        assert!(detect(b"DIGITAL SURF\0\0"));
        assert!(detect(b"DSCOMPRESSED\0\0"));
        assert!(!detect(b"DIGITAL SUR"));
        assert!(!detect(b"aISO-1.0"));
    }

    #[test]
    fn reads_row_major_points_with_units_and_offset() {
        let spec = Spec {
            z_offset: 100.0,
            comment: b"a comment to skip",
            ..Spec::default()
        };
        let map = read(&plain_file(&spec), &ReadOptions::default()).unwrap();
        assert_eq!((map.nx(), map.ny()), (3, 2));
        assert!((map.dx() - 0.5e-6).abs() < 1e-18);
        assert!((map.dy() - 0.25e-6).abs() < 1e-18);
        // height = raw x 2 nm + 100 nm; point (i, j) = VALUES[j * 3 + i].
        for j in 0..2 {
            for i in 0..3 {
                let expected = (f64::from(VALUES[j * 3 + i]) * 2.0 + 100.0) * 1e-9;
                assert!((map.get(i, j) - expected).abs() < 1e-18, "({i}, {j})");
            }
        }
        assert_eq!(map.metadata.title.as_deref(), Some("sample"));
        assert_eq!(
            map.metadata.instrument.as_deref(),
            Some("scanning optical gauge")
        );
    }

    #[test]
    fn masks_zmin_minus_two_only_with_the_special_points_flag() {
        let values = [10, 8, 12, 13, 14, 9];
        let spec = Spec {
            zmin: 10,
            special_points: 1,
            ..Spec::default()
        };
        let mut file = header(&spec);
        file.extend(points_i32(&values));
        let map = read(&file, &ReadOptions::default()).unwrap();
        assert!(map.get(1, 0).is_nan());
        assert_eq!(
            map.valid_count(),
            5,
            "only the value zmin - 2 = 8 is masked"
        );
        let spec = Spec {
            zmin: 10,
            ..Spec::default()
        };
        let mut file = header(&spec);
        file.extend(points_i32(&values));
        assert_eq!(
            read(&file, &ReadOptions::default()).unwrap().valid_count(),
            6
        );
    }

    #[test]
    fn reads_sixteen_bit_points() {
        let spec = Spec {
            point_bits: 16,
            ..Spec::default()
        };
        let mut file = header(&spec);
        for value in [-3i16, -2, -1, 0, 1, 32767] {
            file.extend(value.to_le_bytes());
        }
        let map = read(&file, &ReadOptions::default()).unwrap();
        assert!((map.get(0, 0) + 6e-9).abs() < 1e-20);
        assert!((map.get(2, 1) - 65534e-9).abs() < 1e-15);
    }

    #[test]
    fn applies_the_inversion_codes() {
        // Same expectations as SurfaceTopography's test_sur_inversion.
        for (code, expected) in [
            (1, [-5, -15, -25, -35, -45, -55]),
            (2, [-25, -15, -5, -55, -45, -35]),
            (3, [-35, -45, -55, -5, -15, -25]),
        ] {
            let spec = Spec {
                inversion: code,
                dz: 1.0,
                ..Spec::default()
            };
            let map = read(&plain_file(&spec), &ReadOptions::default()).unwrap();
            let got: Vec<f64> = map.heights().to_vec();
            let want: Vec<f64> = expected.iter().map(|&v| f64::from(v) * 1e-9).collect();
            assert_eq!(got, want, "inversion {code}");
        }
    }

    #[test]
    fn compressed_points_equal_plain_points() {
        let plain = read(&plain_file(&Spec::default()), &ReadOptions::default()).unwrap();
        for streams in [1, 2, 4] {
            let spec = Spec {
                signature: COMPRESSED_SIGNATURE,
                ..Spec::default()
            };
            let mut file = header(&spec);
            file.extend(compressed(&points_i32(&VALUES), streams));
            let map = read(&file, &ReadOptions::default()).unwrap();
            assert_eq!(map.heights(), plain.heights(), "{streams} streams");
        }
    }

    #[test]
    fn decompression_is_capped() {
        let spec = Spec {
            signature: COMPRESSED_SIGNATURE,
            ..Spec::default()
        };
        let mut file = header(&spec);
        file.extend(compressed(&points_i32(&VALUES), 1));
        let options = ReadOptions {
            limits: Limits {
                max_decompressed_bytes: 20,
                ..Limits::default()
            },
            ..ReadOptions::default()
        };
        let error = read(&file, &options).unwrap_err();
        assert!(
            matches!(error, FormatError::DecompressionLimit { limit: 20, .. }),
            "{error}"
        );
    }

    #[test]
    fn lying_compressed_directory_is_corrupt() {
        let spec = Spec {
            signature: COMPRESSED_SIGNATURE,
            ..Spec::default()
        };
        // A stream that inflates to more than its directory entry says (a zip bomb in miniature).
        let mut encoder = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
        encoder.write_all(&vec![0u8; 1 << 20]).unwrap();
        let zipped = encoder.finish().unwrap();
        let mut file = header(&spec);
        file.extend(1u32.to_le_bytes());
        file.extend(24u32.to_le_bytes());
        file.extend((zipped.len() as u32).to_le_bytes());
        file.extend(&zipped);
        let error = read(&file, &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Corrupt { .. }), "{error}");
        // Garbage instead of zlib data.
        let mut file = header(&spec);
        file.extend(1u32.to_le_bytes());
        file.extend(24u32.to_le_bytes());
        file.extend(8u32.to_le_bytes());
        file.extend([0xFFu8; 8]);
        let error = read(&file, &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Corrupt { .. }), "{error}");
        // A directory that claims a billion streams.
        let mut file = header(&spec);
        file.extend(1_000_000_000u32.to_le_bytes());
        let error = read(&file, &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Truncated { .. }), "{error}");
    }

    #[test]
    fn refuses_huge_grids_before_allocating() {
        let spec = Spec {
            nx: 1_000_000_000,
            ny: 1_000_000_000,
            ..Spec::default()
        };
        let error = read(&header(&spec), &ReadOptions::default()).unwrap_err();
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
    fn truncated_files_are_errors() {
        let file = plain_file(&Spec::default());
        for cut in [0, 100, HEADER_SIZE - 1, HEADER_SIZE + 5, file.len() - 1] {
            let error = read(&file[..cut], &ReadOptions::default()).unwrap_err();
            assert!(
                matches!(error, FormatError::Truncated { .. }),
                "cut {cut}: {error}"
            );
        }
        let spec = Spec {
            signature: COMPRESSED_SIGNATURE,
            ..Spec::default()
        };
        let mut file = header(&spec);
        file.extend(compressed(&points_i32(&VALUES), 2));
        file.truncate(file.len() - 3);
        let error = read(&file, &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Truncated { .. }), "{error}");
    }

    #[test]
    fn profiles_and_images_are_not_areal() {
        for object_type in [1, 4, 10, 20] {
            let spec = Spec {
                object_type,
                ..Spec::default()
            };
            let error = read(&plain_file(&spec), &ReadOptions::default()).unwrap_err();
            assert!(
                matches!(error, FormatError::NotAnArealMap { .. }),
                "{error}"
            );
        }
    }

    #[test]
    fn inconsistent_headers_are_reported() {
        let cases = [
            Spec {
                nx: -3,
                ..Spec::default()
            },
            Spec {
                total: Some(7),
                ..Spec::default()
            },
        ];
        for spec in cases {
            let error = read(&plain_file(&spec), &ReadOptions::default()).unwrap_err();
            assert!(matches!(error, FormatError::Corrupt { .. }), "{error}");
        }
        let spec = Spec {
            point_bits: 24,
            ..Spec::default()
        };
        let error = read(&plain_file(&spec), &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Unsupported { .. }), "{error}");
        let spec = Spec {
            xy_unit: b"furlong",
            ..Spec::default()
        };
        let error = read(&plain_file(&spec), &ReadOptions::default()).unwrap_err();
        assert!(error.to_string().contains("furlong"), "{error}");
    }

    #[test]
    fn understands_unit_spellings() {
        assert_eq!(metres_per_unit(b"mm\0\0"), Some(1e-3));
        assert_eq!(metres_per_unit(b"m               "), Some(1.0));
        assert_eq!(metres_per_unit("µm".as_bytes()), Some(1e-6));
        assert_eq!(metres_per_unit(&[0xB5, b'm']), Some(1e-6));
        assert_eq!(metres_per_unit(&[0xE6, b'm']), Some(1e-6));
        assert_eq!(metres_per_unit(b"um"), Some(1e-6));
        assert_eq!(metres_per_unit(b"nm"), Some(1e-9));
        assert_eq!(metres_per_unit(b""), None);
        assert_eq!(metres_per_unit(b"s"), None);
    }
}
