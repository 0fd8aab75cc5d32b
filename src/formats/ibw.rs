//! Igor Binary Wave reader (`.ibw`): images of Asylum Research / Oxford Instruments AFMs (MFP-3D,
//! Cypher, Jupiter) and other 2-D waves saved by Igor Pro.
//!
//! Structure (WaveMetrics Technical Note PTN003 "Igor Binary Wave format", Gwyddion
//! `modules/file/igorfile.c`, SurfaceTopography `IO/IBW.py`; checked against the public sample
//! `spot_1-1000nm.ibw`):
//!
//! - the byte order is the one in which the first `i16` (the version) reads 1, 2, 3 or 5;
//!   versions 1 to 3 hold one-dimensional waves only (not height maps), version 5 is read;
//! - `BinHeader5` (64 bytes): version, checksum, `i32` wfmSize, formulaSize, noteSize,
//!   dataEUnitsSize, dimEUnitsSize[4], dimLabelsSize[4], sIndicesSize, optionsSize1, optionsSize2.
//!   The `i16` words of BinHeader5 and WaveHeader5 sum to 0 (the checksum; detection uses it);
//! - `WaveHeader5` (320 bytes): at 12 `i32` npnts, 16 `i16` type (2 `f32`, 4 `f64`, 8 / 16 / 32
//!   `i8` / `i16` / `i32`, + 64 unsigned, + 1 complex), 28 the wave name, 68 `i32` nDim[4], 84
//!   `f64` sfA[4] (spacing per dimension), 148 data units (4 characters), 152 dimension units
//!   (4 x 4 characters);
//! - the data (column-major: the first dimension, x, runs fastest; a third dimension holds the
//!   channels), then the formula, the note (`key: value` lines; Asylum's hold `MicroscopeModel`,
//!   `Date`, `Time` and the channels' units), the extended data units, the extended dimension
//!   units and the dimension labels (32 bytes each: the dimension's own label first, then one per
//!   element: the channel names, e.g. `HeightTrace`).
//!
//! Asylum writes one data unit for all channels; as in SurfaceTopography a channel's unit comes
//! from a `<name>Unit` note entry, else from its name (Height, ZSensor, Deflection, Amplitude: m;
//! Phase: deg; others V). Channels whose unit is a length hold heights.

use super::channel::{select, ChannelInfo};
use super::text_header::length_unit_factor;
use super::{build_map, BinaryReader, FormatError, Limits, ReadOptions};
use crate::surface::{HeightMap, Metadata};

const FORMAT: &str = "IBW";
const BIN_HEADER: usize = 64;
const WAVE_HEADER: usize = 320;
const LABEL_SIZE: usize = 32;

/// Whether version 5 reads in this byte order and the checksum holds.
fn checksum_ok(bytes: &[u8], big_endian: bool, length: usize) -> bool {
    let Some(head) = bytes.get(..length) else {
        return false;
    };
    head.chunks_exact(2)
        .map(|c| {
            if big_endian {
                i16::from_be_bytes([c[0], c[1]])
            } else {
                i16::from_le_bytes([c[0], c[1]])
            }
        })
        .fold(0i16, |a, b| a.wrapping_add(b))
        == 0
}

/// The byte order (true: big-endian) and version, if the header checksum holds.
fn version(bytes: &[u8]) -> Option<(bool, i16)> {
    let first = bytes.get(..2)?;
    for big_endian in [false, true] {
        let v = if big_endian {
            i16::from_be_bytes([first[0], first[1]])
        } else {
            i16::from_le_bytes([first[0], first[1]])
        };
        let covered = match v {
            1 => 8 + 110,
            2 => 16 + 110,
            3 => 20 + 110,
            5 => BIN_HEADER + WAVE_HEADER,
            _ => continue,
        };
        if checksum_ok(bytes, big_endian, covered) {
            return Some((big_endian, v));
        }
    }
    None
}

pub(crate) fn detect(bytes: &[u8]) -> bool {
    version(bytes).is_some()
}

struct Wave<'a> {
    dims: [u64; 4],
    spacing: (f64, f64),
    element: Element,
    data: &'a [u8],
    big_endian: bool,
    data_unit: String,
    lateral_unit: String,
    note: Vec<(String, String)>,
    labels: Vec<String>,
    name: String,
}

#[derive(Clone, Copy)]
enum Element {
    F32,
    F64,
    I8,
    I16,
    I32,
    U8,
    U16,
    U32,
}

impl Element {
    fn size(self) -> usize {
        match self {
            Element::I8 | Element::U8 => 1,
            Element::I16 | Element::U16 => 2,
            Element::F32 | Element::I32 | Element::U32 => 4,
            Element::F64 => 8,
        }
    }
}

fn text(raw: &[u8]) -> String {
    let end = raw.iter().position(|&b| b == 0).unwrap_or(raw.len());
    raw[..end]
        .iter()
        .map(|&b| b as char)
        .collect::<String>()
        .trim()
        .to_string()
}

fn wave(bytes: &[u8]) -> Result<Wave<'_>, FormatError> {
    let (big_endian, version) = version(bytes).ok_or_else(|| {
        FormatError::corrupt(
            FORMAT,
            "the header checksum does not hold (or the version is not 1, 2, 3 or 5)",
        )
    })?;
    if version != 5 {
        return Err(FormatError::not_areal(
            FORMAT,
            format!("a version {version} wave (one-dimensional)"),
        ));
    }
    let mut r = BinaryReader::new(bytes, FORMAT);
    let i32_at = |r: &mut BinaryReader<'_>| if big_endian { r.i32_be() } else { r.i32_le() };
    r.seek(4)?;
    let mut sizes = [0i32; 14];
    for s in &mut sizes {
        *s = i32_at(&mut r)?;
    }
    let [wfm_size, formula_size, note_size, data_e_units_size, de0, de1, de2, de3, dl0, dl1, dl2, dl3, _s_indices, _o1] =
        sizes;
    let size = |v: i32, what: &str| {
        usize::try_from(v)
            .map_err(|_| FormatError::corrupt(FORMAT, format!("the {what} size is {v}")))
    };
    let wave_start = BIN_HEADER;
    r.seek(wave_start + 12)?;
    let npnts = i32_at(&mut r)?;
    let kind = if big_endian { r.i16_be()? } else { r.i16_le()? };
    r.seek(wave_start + 28)?;
    let name = text(r.take(32)?);
    r.seek(wave_start + 68)?;
    let mut dims = [0u64; 4];
    for d in &mut dims {
        let v = i32_at(&mut r)?;
        *d = u64::try_from(v)
            .map_err(|_| FormatError::corrupt(FORMAT, format!("a dimension of {v} points")))?;
    }
    let mut sf = [0f64; 2];
    for s in &mut sf {
        *s = if big_endian { r.f64_be()? } else { r.f64_le()? };
    }
    r.seek(wave_start + 148)?;
    let data_unit = text(r.take(4)?);
    let lateral_unit = text(r.take(4)?);
    let element = match kind {
        2 => Element::F32,
        4 => Element::F64,
        8 => Element::I8,
        16 => Element::I16,
        32 => Element::I32,
        72 => Element::U8,
        80 => Element::U16,
        96 => Element::U32,
        k if k & 1 == 1 => return Err(FormatError::unsupported(FORMAT, "complex waves")),
        0 => return Err(FormatError::not_areal(FORMAT, "a text wave")),
        other => {
            return Err(FormatError::unsupported(
                FORMAT,
                format!("wave type {other}"),
            ))
        }
    };
    let npnts = u64::try_from(npnts)
        .map_err(|_| FormatError::corrupt(FORMAT, format!("{npnts} points")))?;
    let product = dims
        .iter()
        .filter(|&&d| d > 0)
        .try_fold(1u64, |a, &d| a.checked_mul(d));
    if product != Some(npnts) {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the dimensions {dims:?} do not multiply to the {npnts} points"),
        ));
    }
    let data_bytes = npnts
        .checked_mul(element.size() as u64)
        .and_then(|b| usize::try_from(b).ok())
        .ok_or_else(|| FormatError::corrupt(FORMAT, "the wave is too large to address"))?;
    let data_start = BIN_HEADER + WAVE_HEADER;
    r.seek(data_start)?;
    let data = r.take(data_bytes)?;
    // wfmSize covers the wave header and the data (and padding); what follows starts after it.
    let after = (BIN_HEADER + size(wfm_size, "wave")?).max(data_start + data_bytes);
    let mut tail = BinaryReader::new(bytes, FORMAT);
    // The note and labels are optional extras: a file cut inside them still gives the data.
    let mut note = Vec::new();
    let mut labels = Vec::new();
    let mut data_unit = data_unit;
    let mut lateral_unit = lateral_unit;
    let extras = (|| -> Result<(), FormatError> {
        tail.seek(after)?;
        tail.skip(size(formula_size, "formula")?)?;
        let note_text = text(tail.take(size(note_size, "note")?)?);
        for line in note_text.split(['\r', '\n']) {
            if let Some((k, v)) = line.split_once(':') {
                note.push((k.trim().to_string(), v.trim().to_string()));
            }
        }
        let long_data_unit = text(tail.take(size(data_e_units_size, "data units")?)?);
        if !long_data_unit.is_empty() {
            data_unit = long_data_unit;
        }
        let dim_units = [de0, de1, de2, de3];
        for (d, s) in dim_units.iter().enumerate() {
            let unit = text(tail.take(size(*s, "dimension units")?)?);
            if d == 0 && !unit.is_empty() {
                lateral_unit = unit;
            }
        }
        let label_sizes = [dl0, dl1, dl2, dl3];
        for (d, s) in label_sizes.iter().enumerate() {
            let raw = tail.take(size(*s, "dimension labels")?)?;
            if d == 2 {
                labels = raw.chunks(LABEL_SIZE).skip(1).map(text).collect();
            }
        }
        Ok(())
    })();
    let _ = extras;
    Ok(Wave {
        dims,
        spacing: (sf[0], sf[1]),
        element,
        data,
        big_endian,
        data_unit,
        lateral_unit,
        note,
        labels,
        name,
    })
}

/// Unit of an Asylum channel from its name (see the module doc).
fn asylum_unit(name: &str, note: &[(String, String)]) -> String {
    let mut base = name.to_string();
    if let Some(k) = base.rfind("Mod") {
        if base[k + 3..].chars().all(|c| c.is_ascii_digit()) {
            base.truncate(k);
        }
    }
    for suffix in ["Retrace", "Trace"] {
        if let Some(stripped) = base.strip_suffix(suffix) {
            base = stripped.to_string();
            break;
        }
    }
    if let Some((_, unit)) = note.iter().find(|(k, _)| *k == format!("{base}Unit")) {
        return unit.clone();
    }
    let base = base
        .strip_prefix("DAC")
        .or_else(|| base.strip_prefix("Nap"))
        .unwrap_or(&base);
    for (prefix, unit) in [
        ("Height", "m"),
        ("ZSensor", "m"),
        ("Deflection", "m"),
        ("Amplitude", "m"),
        ("Phase", "deg"),
        ("Current", "A"),
        ("Frequency", "Hz"),
        ("Capacitance", "F"),
        ("Potential", "V"),
    ] {
        if base.starts_with(prefix) {
            return unit.to_string();
        }
    }
    "V".to_string()
}

fn infos(wave: &Wave<'_>) -> Result<Vec<ChannelInfo>, FormatError> {
    if wave.dims[1] == 0 {
        return Err(FormatError::not_areal(
            FORMAT,
            "a one-dimensional wave (a profile or a curve)",
        ));
    }
    if wave.dims[3] != 0 {
        return Err(FormatError::unsupported(FORMAT, "four-dimensional waves"));
    }
    let count = wave.dims[2].max(1) as usize;
    let asylum = !wave.note.is_empty() && !wave.labels.is_empty();
    Ok((0..count)
        .map(|index| {
            let name = wave
                .labels
                .get(index)
                .filter(|l| !l.is_empty())
                .cloned()
                .unwrap_or_else(|| {
                    if count == 1 && !wave.name.is_empty() {
                        wave.name.clone()
                    } else {
                        format!("layer {index}")
                    }
                });
            let unit = if asylum && index < wave.labels.len() {
                asylum_unit(&name, &wave.note)
            } else {
                wave.data_unit.clone()
            };
            ChannelInfo {
                index,
                name,
                topography: length_unit_factor(&unit).is_some(),
                unit: Some(unit),
            }
        })
        .collect())
}

pub(crate) fn channels(bytes: &[u8], _limits: &Limits) -> Result<Vec<ChannelInfo>, FormatError> {
    infos(&wave(bytes)?)
}

pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let wave = wave(bytes)?;
    let channels = infos(&wave)?;
    let chosen = select(FORMAT, &channels, &options.channel)?;
    let (nx, ny) = (wave.dims[0], wave.dims[1]);
    let n = options.limits.check_grid(FORMAT, nx, ny)?;
    let unit = channels[chosen].unit.clone().unwrap_or_default();
    let z = length_unit_factor(&unit).ok_or_else(|| {
        FormatError::not_areal(FORMAT, format!("the channel holds {unit}, not heights"))
    })?;
    let lateral = match length_unit_factor(&wave.lateral_unit) {
        Some(f) => (wave.spacing.0.abs() * f, wave.spacing.1.abs() * f),
        None => options.spacing.ok_or_else(|| FormatError::MissingScale {
            format: FORMAT,
            what: format!("lateral unit (the wave's is '{}')", wave.lateral_unit),
        })?,
    };
    let size = wave.element.size();
    let start = chosen * n * size;
    let data = wave.data.get(start..start + n * size).ok_or_else(|| {
        FormatError::truncated(FORMAT, "the wave data is shorter than its dimensions")
    })?;
    let be = wave.big_endian;
    let heights: Vec<f64> = data
        .chunks_exact(size)
        .map(|c| {
            let mut b = [0u8; 8];
            b[..size].copy_from_slice(c);
            if be {
                b[..size].reverse();
            }
            let v = match wave.element {
                Element::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                Element::F64 => f64::from_le_bytes(b),
                Element::I8 => f64::from(b[0] as i8),
                Element::U8 => f64::from(b[0]),
                Element::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
                Element::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
                Element::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                Element::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            };
            v * z
        })
        .collect();
    let note = |key: &str| {
        wave.note
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.clone())
            .filter(|v| !v.is_empty())
    };
    let acquired = match (note("Date"), note("Time")) {
        (Some(d), Some(t)) => Some(format!("{d} {t}")),
        (d, _) => d,
    };
    let metadata = Metadata {
        instrument: Some(match note("MicroscopeModel") {
            Some(model) => format!("Asylum Research {model}"),
            None if wave.note.is_empty() => "Igor Pro".to_string(),
            None => "Asylum Research".to_string(),
        }),
        acquired,
        title: (!wave.name.is_empty()).then(|| wave.name.clone()),
        channel: Some(channels[chosen].name.clone()),
        ..Metadata::default()
    };
    Ok(build_map(
        FORMAT,
        nx as usize,
        ny as usize,
        lateral.0,
        lateral.1,
        heights,
    )?
    .with_metadata(metadata))
}
