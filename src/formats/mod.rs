//! Readers and writers for the file formats users' instruments write.
//!
//! Every reader takes the whole file as bytes, detects its format from the content (the extension is
//! only a tie-breaker), checks dimensions against [`Limits`] before allocating, and returns a
//! [`HeightMap`] in metres whose non-measured points are masked. Nothing here panics on bad input.

mod al3d;
mod ascii_matrix;
mod atomic_write;
mod binary_reader;
mod channel;
mod error;
mod frt;
mod gwy;
mod gwyddion_ascii;
mod height_image;
mod ibw;
mod limits;
mod measured_curve;
mod metropro;
mod mi;
mod nanoscope;
mod nid;
mod opd;
mod plu;
mod sdf;
mod sur;
mod text_header;
mod tmd;
mod x3p;
mod x3p_writer;
mod xyz;

pub use atomic_write::write_atomically;
pub use binary_reader::BinaryReader;
pub use channel::{ChannelChoice, ChannelInfo};
pub use error::FormatError;
pub use limits::Limits;
pub use measured_curve::{
    parse_measured_csv, read_measured_curves, AngleReference, AngleUnit, ColumnChoice,
    MeasuredCsvOptions, MeasuredCurve, MeasuredCurveError,
};
pub use x3p_writer::{write_x3p, x3p_bytes};

use crate::surface::HeightMap;
use std::path::Path;

/// The formats gonio reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Alicona InfiniteFocus `.al3d`.
    Al3d,
    /// ISO 25178-72 XML 3D surface profile `.x3p` (a zip archive).
    X3p,
    /// Digital Surf `.sur`.
    Sur,
    /// Gwyddion native `.gwy`.
    Gwy,
    /// ISO 25178-71 surface data file `.sdf` (ASCII or binary).
    Sdf,
    /// Zygo MetroPro `.dat`.
    MetroPro,
    /// Wyko / Bruker Vision `.opd`.
    Opd,
    /// FRT MicroProf `.frt`.
    Frt,
    /// TrueMap `.tmd`.
    Tmd,
    /// Bruker (Digital Instruments) Nanoscope, `.spm`, `.001`, ...
    Nanoscope,
    /// Nanosurf `.nid`.
    Nid,
    /// Molecular Imaging / Agilent PicoView `.mi`.
    Mi,
    /// Igor Binary Wave `.ibw` (Asylum Research AFMs).
    Ibw,
    /// Sensofar `.plu` (no magic number: recognised by its self-consistent header).
    Plu,
    /// 16-bit grey PNG height image.
    Png,
    /// TIFF height image.
    Tiff,
    /// Gwyddion "ASCII data matrix" export with its `# Width:` header.
    GwyddionAscii,
    /// `x y z` triplets on a regular grid.
    Xyz,
    /// Plain whitespace- or comma-separated matrix of heights.
    AsciiMatrix,
}

/// What gonio knows about one format: the single list that drives detection (in its order), the
/// "unrecognised format" message, the app's file dialog and the README's format table.
#[derive(Debug, Clone, Copy)]
pub struct FormatInfo {
    /// The format.
    pub format: Format,
    /// Short name shown to users and stored as `Metadata::source_format` (e.g. "AL3D").
    pub name: &'static str,
    /// Name with its maker, as the error message and the README list it.
    pub description: &'static str,
    /// File extensions (lower case, without the dot) the app's file dialog offers.
    pub extensions: &'static [&'static str],
    /// Instruments and software that write it.
    pub written_by: &'static str,
    /// Whether the content is this format; the extension (lower case) is only a tie-breaker.
    detect: fn(&[u8], Option<&str>) -> bool,
}

/// Every format gonio reads, in the order detection tries them: unambiguous magic numbers first,
/// then headers checked for consistency, then images and text.
pub const FORMATS: &[FormatInfo] = &[
    FormatInfo {
        format: Format::Al3d,
        name: "AL3D",
        description: "Alicona AL3D",
        extensions: &["al3d"],
        written_by: "Alicona InfiniteFocus, MeasureSuite",
        detect: |b, _| al3d::detect(b),
    },
    FormatInfo {
        format: Format::X3p,
        name: "X3P",
        description: "ISO 25178-72 X3P",
        extensions: &["x3p"],
        written_by: "many (openGPS, MountainsMap, Sensofar, Alicona, Keyence...)",
        detect: |b, _| x3p::detect(b),
    },
    FormatInfo {
        format: Format::Sur,
        name: "SUR",
        description: "Digital Surf SUR",
        extensions: &["sur"],
        written_by: "Digital Surf MountainsMap and the instruments that embed it",
        detect: |b, _| sur::detect(b),
    },
    FormatInfo {
        format: Format::Gwy,
        name: "GWY",
        description: "Gwyddion GWY",
        extensions: &["gwy"],
        written_by: "Gwyddion",
        detect: |b, _| gwy::detect(b),
    },
    FormatInfo {
        format: Format::Sdf,
        name: "SDF",
        description: "ISO 25178-71 SDF",
        extensions: &["sdf"],
        written_by: "MountainsMap, SPIP, profilometers exporting ISO 25178-71",
        detect: |b, _| sdf::detect(b),
    },
    FormatInfo {
        format: Format::MetroPro,
        name: "MetroPro",
        description: "Zygo MetroPro DAT",
        extensions: &["dat"],
        written_by: "Zygo interferometers (MetroPro: NewView, GPI, Verifire)",
        detect: |b, _| metropro::detect(b),
    },
    FormatInfo {
        format: Format::Opd,
        name: "OPD",
        description: "Wyko / Bruker Vision OPD",
        extensions: &["opd"],
        written_by: "Veeco / Bruker Wyko white-light interferometers (Vision, Vision64)",
        detect: |b, _| opd::detect(b),
    },
    FormatInfo {
        format: Format::Frt,
        name: "FRT",
        description: "FRT MicroProf FRT",
        extensions: &["frt"],
        written_by: "FRT MicroProf profilometers (Mark III, FRT Acquire)",
        detect: |b, _| frt::detect(b),
    },
    FormatInfo {
        format: Format::Tmd,
        name: "TMD",
        description: "TrueMap TMD",
        extensions: &["tmd"],
        written_by: "TrueMap (GelSight Mobile, TrueMap software)",
        detect: |b, _| tmd::detect(b),
    },
    FormatInfo {
        format: Format::Nanoscope,
        name: "Nanoscope",
        description: "Bruker (Digital Instruments) Nanoscope",
        extensions: &["spm", "di", "000", "001", "002", "003", "004", "005"],
        written_by: "Digital Instruments / Veeco / Bruker AFMs (Nanoscope, Dimension, MultiMode)",
        detect: |b, _| nanoscope::detect(b),
    },
    FormatInfo {
        format: Format::Nid,
        name: "NID",
        description: "Nanosurf NID",
        extensions: &["nid"],
        written_by: "Nanosurf AFMs (easyScan, FlexAFM, DriveAFM)",
        detect: |b, _| nid::detect(b),
    },
    FormatInfo {
        format: Format::Mi,
        name: "MI",
        description: "Molecular Imaging / Agilent MI",
        extensions: &["mi"],
        written_by: "Molecular Imaging / Agilent / Keysight AFMs (PicoView, PicoScan)",
        detect: |b, _| mi::detect(b),
    },
    FormatInfo {
        format: Format::Ibw,
        name: "IBW",
        description: "Igor Binary Wave IBW",
        extensions: &["ibw"],
        written_by: "Asylum Research / Oxford Instruments AFMs (MFP-3D, Cypher), Igor Pro",
        detect: |b, _| ibw::detect(b),
    },
    FormatInfo {
        format: Format::Plu,
        name: "PLU",
        description: "Sensofar PLU",
        extensions: &["plu", "apx"],
        written_by: "Sensofar confocal / interferometric profilers (PLu, PLu neox, SensoSCAN)",
        detect: |b, _| plu::detect(b),
    },
    FormatInfo {
        format: Format::Png,
        name: "PNG",
        description: "16-bit PNG",
        extensions: &["png"],
        written_by: "height images from any software (Gwyddion keeps its scale in text chunks)",
        detect: |b, _| b.starts_with(b"\x89PNG\r\n\x1a\n"),
    },
    FormatInfo {
        format: Format::Tiff,
        name: "TIFF",
        description: "TIFF",
        extensions: &["tif", "tiff"],
        written_by: "height images from any software",
        detect: |b, _| b.starts_with(b"II*\0") || b.starts_with(b"MM\0*"),
    },
    FormatInfo {
        format: Format::GwyddionAscii,
        name: "Gwyddion ASCII",
        description: "Gwyddion ASCII export",
        extensions: &["txt"],
        written_by: "Gwyddion (Export as ASCII data matrix, with its header)",
        detect: |b, _| gwyddion_ascii::detect(b),
    },
    FormatInfo {
        format: Format::Xyz,
        name: "XYZ",
        description: "x y z triplets",
        extensions: &["xyz", "txt", "csv"],
        written_by: "any software exporting points on a regular grid",
        detect: |b, ext| xyz::detect(b) && ext != Some("asc"),
    },
    FormatInfo {
        format: Format::AsciiMatrix,
        name: "ASCII matrix",
        description: "ASCII matrix",
        extensions: &["txt", "asc", "csv"],
        written_by: "any software exporting a matrix of heights",
        detect: |b, _| ascii_matrix::detect(b),
    },
];

impl Format {
    /// What gonio knows about the format (its entry of [`FORMATS`]).
    pub fn info(self) -> &'static FormatInfo {
        FORMATS
            .iter()
            .find(|info| info.format == self)
            .expect("every format has its entry in FORMATS")
    }
    /// Name shown to users.
    pub fn name(self) -> &'static str {
        self.info().name
    }
}

/// The formats as a sentence for messages: "Alicona AL3D, ISO 25178-72 X3P, ... and TIFF".
pub fn supported_formats_sentence() -> String {
    let names: Vec<&str> = FORMATS.iter().map(|info| info.description).collect();
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
        Some((last, _)) => last.to_string(),
        None => String::new(),
    }
}

/// Every extension of [`FORMATS`], without repeats, for file dialogs.
pub fn height_map_extensions() -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for extension in FORMATS.iter().flat_map(|info| info.extensions.iter()) {
        if !out.contains(extension) {
            out.push(extension);
        }
    }
    out
}

/// What the caller knows that a file may not say.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadOptions {
    /// Lateral spacing (dx, dy) in metres for formats that store none (ASCII matrix, images).
    /// Formats that store a spacing ignore it.
    pub spacing: Option<(f64, f64)>,
    /// Metres per height unit for formats that store no height scale (ASCII matrix, images
    /// without Gwyddion scale keys). Default: heights are taken as metres for text, and an image is
    /// refused without it.
    pub z_scale: Option<f64>,
    /// Limits for untrusted input.
    pub limits: Limits,
    /// Which channel of a multi-channel file to read (default: the first topography channel).
    pub channel: ChannelChoice,
}

/// Detects the format from the first bytes of the file and, as a tie-breaker, the extension.
pub fn detect_format(bytes: &[u8], extension: Option<&str>) -> Option<Format> {
    let ext = extension.map(|e| e.to_ascii_lowercase());
    FORMATS
        .iter()
        .find(|info| (info.detect)(bytes, ext.as_deref()))
        .map(|info| info.format)
}

fn detect_or_fail(bytes: &[u8], extension: Option<&str>) -> Result<Format, FormatError> {
    detect_format(bytes, extension).ok_or_else(|| FormatError::UnknownFormat {
        hint: if bytes.is_empty() {
            " (the file is empty)".to_string()
        } else {
            String::new()
        },
    })
}

/// Reads a height map from bytes, detecting the format.
pub fn read_bytes(
    bytes: &[u8],
    extension: Option<&str>,
    options: &ReadOptions,
) -> Result<HeightMap, FormatError> {
    let format = detect_or_fail(bytes, extension)?;
    read_format(format, bytes, options)
}

/// The channels a file holds (one, named after the format, for single-channel formats), detecting
/// the format.
pub fn list_channels(
    bytes: &[u8],
    extension: Option<&str>,
    options: &ReadOptions,
) -> Result<Vec<ChannelInfo>, FormatError> {
    let format = detect_or_fail(bytes, extension)?;
    format_channels(format, bytes, options)
}

/// The channels of a file in a known format; `topography` says whether a channel can be read as
/// heights (channel::holds_heights).
pub fn format_channels(
    format: Format,
    bytes: &[u8],
    options: &ReadOptions,
) -> Result<Vec<ChannelInfo>, FormatError> {
    let mut channels = format_channels_as_read(format, bytes, options)?;
    for channel in &mut channels {
        channel.topography = channel::holds_heights(channel);
    }
    Ok(channels)
}

/// The channels as the format's reader lists them (`topography`: a length unit).
fn format_channels_as_read(
    format: Format,
    bytes: &[u8],
    options: &ReadOptions,
) -> Result<Vec<ChannelInfo>, FormatError> {
    let limits = &options.limits;
    match format {
        Format::Nanoscope => nanoscope::channels(bytes, limits),
        Format::Nid => nid::channels(bytes, limits),
        Format::Mi => mi::channels(bytes, limits),
        Format::Ibw => ibw::channels(bytes, limits),
        Format::Opd => opd::channels(bytes, limits),
        Format::Plu => plu::channels(bytes, limits),
        Format::Gwy => gwy::channels(bytes, limits),
        _ => {
            // Single-channel formats: reading the map is the check that the file is readable.
            let map = read_format(
                format,
                bytes,
                &ReadOptions {
                    channel: ChannelChoice::Default,
                    ..options.clone()
                },
            )?;
            Ok(vec![ChannelInfo {
                index: 0,
                name: map
                    .metadata
                    .channel
                    .clone()
                    .unwrap_or_else(|| "Height".to_string()),
                unit: Some("m".to_string()),
                topography: true,
            }])
        }
    }
}

/// Reads a height map from bytes in a known format.
pub fn read_format(
    format: Format,
    bytes: &[u8],
    options: &ReadOptions,
) -> Result<HeightMap, FormatError> {
    check_channel_choice(format, options)?;
    let map = match format {
        Format::Al3d => al3d::read(bytes, options),
        Format::X3p => x3p::read(bytes, options),
        Format::Sur => sur::read(bytes, options),
        Format::Sdf => sdf::read(bytes, options),
        Format::Gwy => gwy::read(bytes, options),
        Format::MetroPro => metropro::read(bytes, options),
        Format::Opd => opd::read(bytes, options),
        Format::Frt => frt::read(bytes, options),
        Format::Tmd => tmd::read(bytes, options),
        Format::Nanoscope => nanoscope::read(bytes, options),
        Format::Nid => nid::read(bytes, options),
        Format::Mi => mi::read(bytes, options),
        Format::Ibw => ibw::read(bytes, options),
        Format::Plu => plu::read(bytes, options),
        Format::GwyddionAscii => gwyddion_ascii::read(bytes, options),
        Format::AsciiMatrix => ascii_matrix::read(bytes, options),
        Format::Xyz => xyz::read(bytes, options),
        Format::Png | Format::Tiff => height_image::read(bytes, options),
    }?;
    checked_map(format, map)
}

/// Refuses a channel choice that a single-channel format cannot honour.
fn check_channel_choice(format: Format, options: &ReadOptions) -> Result<(), FormatError> {
    let single_channel = !matches!(
        format,
        Format::Nanoscope
            | Format::Nid
            | Format::Mi
            | Format::Ibw
            | Format::Opd
            | Format::Plu
            | Format::Gwy
    );
    if single_channel {
        channel::check_single(format.name(), &options.channel)?;
    }
    Ok(())
}

/// The map a reader returned, refused when no point is valid, its source format recorded.
fn checked_map(format: Format, mut map: HeightMap) -> Result<HeightMap, FormatError> {
    if map.valid_count() == 0 {
        return Err(FormatError::Surface {
            format: format.name(),
            problem: crate::surface::SurfaceError::TooFewValidPoints {
                valid: 0,
                operation: "a height map",
            },
        });
    }
    map.metadata
        .source_format
        .get_or_insert_with(|| format.name().to_string());
    Ok(map)
}

fn read_file(path: &Path) -> Result<Vec<u8>, FormatError> {
    std::fs::read(path).map_err(|reason| FormatError::Io {
        path: path.display().to_string(),
        reason,
    })
}

/// The channels of a file (see [`list_channels`]).
pub fn load_channels(
    path: impl AsRef<Path>,
    options: &ReadOptions,
) -> Result<Vec<ChannelInfo>, FormatError> {
    let path = path.as_ref();
    let bytes = read_file(path)?;
    list_channels(&bytes, path.extension().and_then(|e| e.to_str()), options)
}

/// Reads a height map from a file, detecting the format from its content.
pub fn load(path: impl AsRef<Path>, options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let path = path.as_ref();
    let bytes = read_file(path)?;
    let extension = path.extension().and_then(|e| e.to_str());
    read_bytes(&bytes, extension, options)
}

/// Reads several files, one result per file: what [`load`] gives for each, faster for X3P files,
/// whose checksums are computed together (in SIMD lanes). Every file is held in memory
/// until all are read, so pass a few at a time: a study passes at most eight per thread.
pub fn load_together<P: AsRef<Path>>(
    paths: &[P],
    options: &ReadOptions,
) -> Vec<Result<HeightMap, FormatError>> {
    let mut maps: Vec<Option<Result<HeightMap, FormatError>>> = Vec::with_capacity(paths.len());
    let mut together: Vec<(usize, Vec<u8>)> = Vec::new();
    for (k, path) in paths.iter().enumerate() {
        let path = path.as_ref();
        let extension = path.extension().and_then(|e| e.to_str());
        let map = match read_file(path) {
            Err(error) => Some(Err(error)),
            Ok(bytes) => match detect_or_fail(&bytes, extension) {
                Ok(Format::X3p) if check_channel_choice(Format::X3p, options).is_ok() => {
                    together.push((k, bytes));
                    None
                }
                Ok(format) => Some(read_format(format, &bytes, options)),
                Err(error) => Some(Err(error)),
            },
        };
        maps.push(map);
    }
    let bytes: Vec<&[u8]> = together.iter().map(|(_, bytes)| bytes.as_slice()).collect();
    for ((k, _), map) in together.iter().zip(x3p::read_together(&bytes, options)) {
        maps[*k] = Some(map.and_then(|map| checked_map(Format::X3p, map)));
    }
    maps.into_iter()
        .map(|map| map.expect("every file has its result"))
        .collect()
}

/// Helper for readers: builds the map, turning a surface error into a format error.
pub(crate) fn build_map(
    format: &'static str,
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    heights: Vec<f64>,
) -> Result<HeightMap, FormatError> {
    HeightMap::new(nx, ny, dx, dy, heights)
        .map_err(|problem| FormatError::Surface { format, problem })
}
