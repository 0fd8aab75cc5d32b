//! Gwyddion native `.gwy` files (the `GWYP` serialisation, Gwyddion user guide, "Format of
//! Gwyddion Files").
//!
//! After the magic `GWYP` the file holds one serialised `GwyContainer`. An object is its type
//! name (NUL-terminated), a little-endian `u32` byte size and its components; a component is a
//! NUL-terminated name, a type character and a value: `b` bool (1 byte), `c` char, `i` i32,
//! `q` i64, `d` f64, `s` NUL-terminated string, `o` object, and the arrays `C I Q D S O` (a `u32`
//! item count, then the items). The container maps keys such as `/0/data` (a `GwyDataField`
//! with `xres`, `yres`, `xreal`, `yreal`, `si_unit_xy`, `si_unit_z` and the `data` array of
//! `xres * yres` doubles, row-major), `/0/mask` (a data field, > 0 where a point is masked) and
//! `/0/data/title`. Each `/N/data` is a channel, listed under its number N and its title.
//!
//! Every size and count is checked against the bytes left before anything is allocated, and
//! objects are skipped by their size, so nesting costs no recursion.

use super::ascii_matrix::length_unit::metres_per_unit;
use super::channel::select;
use super::{build_map, BinaryReader, ChannelInfo, FormatError, Limits, ReadOptions};
use crate::surface::HeightMap;

const FORMAT: &str = "GWY";

/// A serialised object: its type name and the bytes of its components.
#[derive(Debug, Clone)]
struct Object<'a> {
    type_name: String,
    body: &'a [u8],
}

/// A component value. Arrays other than doubles are skipped.
#[derive(Debug, Clone)]
enum Value<'a> {
    Int32(i32),
    Double(f64),
    String(String),
    Object(Object<'a>),
    /// Little-endian doubles, 8 bytes each.
    DoubleArray(&'a [u8]),
    Other,
}

/// Whether the bytes start with the magic of a Gwyddion file (`GWYP`, or the old `GWYO`).
pub(crate) fn detect(bytes: &[u8]) -> bool {
    bytes.starts_with(b"GWYP") || bytes.starts_with(b"GWYO")
}

fn read_object<'a>(reader: &mut BinaryReader<'a>) -> Result<Object<'a>, FormatError> {
    let type_name = reader.c_string()?;
    let size = reader.u32_le()? as usize;
    if size > reader.remaining() {
        return Err(FormatError::truncated(
            FORMAT,
            format!(
                "object {type_name} declares {size} bytes, only {} are left",
                reader.remaining()
            ),
        ));
    }
    let body = reader.take(size)?;
    Ok(Object { type_name, body })
}

/// Reads an array's item count and checks that `count * min_item_bytes` bytes are left.
fn array_count(
    reader: &mut BinaryReader<'_>,
    name: &str,
    min_item_bytes: usize,
) -> Result<usize, FormatError> {
    let count = reader.u32_le()? as usize;
    match count.checked_mul(min_item_bytes) {
        Some(bytes) if bytes <= reader.remaining() => Ok(count),
        _ => Err(FormatError::truncated(
            FORMAT,
            format!(
                "array \"{name}\" declares {count} items, more than the {} bytes left can hold",
                reader.remaining()
            ),
        )),
    }
}

/// The components of an object, in file order.
fn components<'a>(object: &Object<'a>) -> Result<Vec<(String, Value<'a>)>, FormatError> {
    let mut reader = BinaryReader::new(object.body, FORMAT);
    let mut out = Vec::new();
    while reader.remaining() > 0 {
        let name = reader.c_string()?;
        let kind = reader.u8()?;
        let value = match kind {
            b'b' | b'c' => {
                reader.u8()?;
                Value::Other
            }
            b'i' => Value::Int32(reader.i32_le()?),
            b'q' => {
                reader.i64_le()?;
                Value::Other
            }
            b'd' => Value::Double(reader.f64_le()?),
            b's' => Value::String(reader.c_string()?),
            b'o' => Value::Object(read_object(&mut reader)?),
            b'C' | b'I' | b'Q' | b'D' => {
                let item = match kind {
                    b'C' => 1,
                    b'I' => 4,
                    _ => 8,
                };
                let count = array_count(&mut reader, &name, item)?;
                let data = reader.take(count * item)?;
                if kind == b'D' {
                    Value::DoubleArray(data)
                } else {
                    Value::Other
                }
            }
            b'S' => {
                // Every string takes at least its NUL.
                let count = array_count(&mut reader, &name, 1)?;
                for _ in 0..count {
                    reader.c_string()?;
                }
                Value::Other
            }
            b'O' => {
                // Every object takes at least a NUL and its size.
                let count = array_count(&mut reader, &name, 5)?;
                for _ in 0..count {
                    read_object(&mut reader)?;
                }
                Value::Other
            }
            other => {
                return Err(FormatError::corrupt(
                    FORMAT,
                    format!(
                        "component \"{name}\" of {} has the unknown type {:?}",
                        object.type_name,
                        char::from(other)
                    ),
                ))
            }
        };
        out.push((name, value));
    }
    Ok(out)
}

/// A `GwySIUnit`'s unit string (empty when the object or its `unitstr` is missing).
fn unit_string(value: Option<&Value<'_>>) -> Result<String, FormatError> {
    let Some(Value::Object(object)) = value else {
        return Ok(String::new());
    };
    for (name, value) in components(object)? {
        if let ("unitstr", Value::String(unit)) = (name.as_str(), value) {
            return Ok(unit);
        }
    }
    Ok(String::new())
}

/// The parts of a `GwyDataField` gonio uses.
#[derive(Debug, Clone)]
struct DataField<'a> {
    nx: usize,
    ny: usize,
    xreal: f64,
    yreal: f64,
    unit_xy: String,
    unit_z: String,
    data: &'a [u8],
}

fn data_field<'a>(
    object: &Object<'a>,
    key: &str,
    options: &ReadOptions,
) -> Result<DataField<'a>, FormatError> {
    if object.type_name != "GwyDataField" {
        return Err(FormatError::unsupported(
            FORMAT,
            format!("{key} is a {}, not a GwyDataField", object.type_name),
        ));
    }
    let parts = components(object)?;
    let find = |wanted: &str| {
        parts
            .iter()
            .find(|(name, _)| name == wanted)
            .map(|(_, v)| v)
    };
    let int = |wanted: &str| match find(wanted) {
        Some(Value::Int32(v)) => Ok(*v),
        _ => Err(FormatError::corrupt(
            FORMAT,
            format!("{key} has no integer \"{wanted}\""),
        )),
    };
    let real = |wanted: &str| match find(wanted) {
        Some(Value::Double(v)) if v.is_finite() && *v > 0.0 => Ok(*v),
        Some(Value::Double(v)) => Err(FormatError::corrupt(
            FORMAT,
            format!("{key} has {wanted} = {v}, not a positive size"),
        )),
        _ => Err(FormatError::corrupt(
            FORMAT,
            format!("{key} has no real size \"{wanted}\""),
        )),
    };
    let (xres, yres) = (int("xres")?, int("yres")?);
    if xres <= 0 || yres <= 0 {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("{key} declares a {xres} x {yres} grid"),
        ));
    }
    let points = options
        .limits
        .check_grid(FORMAT, xres as u64, yres as u64)?;
    let Some(Value::DoubleArray(data)) = find("data") else {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("{key} has no data array"),
        ));
    };
    if data.len() / 8 != points {
        return Err(FormatError::corrupt(
            FORMAT,
            format!(
                "{key} holds {} values for a {xres} x {yres} grid",
                data.len() / 8
            ),
        ));
    }
    Ok(DataField {
        nx: xres as usize,
        ny: yres as usize,
        xreal: real("xreal")?,
        yreal: real("yreal")?,
        unit_xy: unit_string(find("si_unit_xy"))?,
        unit_z: unit_string(find("si_unit_z"))?,
        data,
    })
}

fn doubles(data: &[u8]) -> impl Iterator<Item = f64> + '_ {
    data.chunks_exact(8).map(|chunk| {
        let mut bytes = [0u8; 8];
        bytes.copy_from_slice(chunk);
        f64::from_le_bytes(bytes)
    })
}

/// Metres per unit of a GwySIUnit string: `""` (no unit) counts as metres.
fn unit_scale(unit: &str) -> Option<f64> {
    if unit.trim().is_empty() {
        Some(1.0)
    } else {
        metres_per_unit(unit)
    }
}

/// The top container's items, checked from the magic on.
fn container_items(bytes: &[u8]) -> Result<Vec<(String, Value<'_>)>, FormatError> {
    let mut reader = BinaryReader::new(bytes, FORMAT);
    let magic = reader.take(4)?;
    if magic == b"GWYO" {
        return Err(FormatError::unsupported(
            FORMAT,
            "the old GWYO serialisation (Gwyddion 1): re-save the file with Gwyddion 2",
        ));
    }
    if magic != b"GWYP" {
        return Err(FormatError::corrupt(
            FORMAT,
            "the file does not start with GWYP",
        ));
    }
    let container = read_object(&mut reader)?;
    if container.type_name != "GwyContainer" {
        return Err(FormatError::corrupt(
            FORMAT,
            format!(
                "the top object is a {}, not a GwyContainer",
                container.type_name
            ),
        ));
    }
    components(&container)
}

/// The image channels "/N/data" of the container, lowest N first.
fn image_channels<'i, 'a>(items: &'i [(String, Value<'a>)]) -> Vec<(u64, &'i Object<'a>)> {
    let mut channels: Vec<(u64, &Object<'_>)> = items
        .iter()
        .filter_map(|(name, value)| {
            let id = name.strip_prefix('/')?.strip_suffix("/data")?;
            let id: u64 = id.parse().ok()?;
            match value {
                Value::Object(object) if object.type_name == "GwyDataField" => Some((id, object)),
                _ => None,
            }
        })
        .collect();
    channels.sort_by_key(|(id, _)| *id);
    channels
}

/// Each channel as [`super::list_channels`] lists it: its Gwyddion number as index, its title (or
/// "Channel N") as name, its value unit, and whether both its units are lengths.
fn channel_infos(
    items: &[(String, Value<'_>)],
    options: &ReadOptions,
) -> Result<Vec<ChannelInfo>, FormatError> {
    let channels = image_channels(items);
    if channels.is_empty() {
        return Err(FormatError::not_areal(
            FORMAT,
            "the file holds no image channel (GwyDataField)",
        ));
    }
    channels
        .iter()
        .map(|(id, object)| {
            let field = data_field(object, &format!("/{id}/data"), options)?;
            let title_key = format!("/{id}/data/title");
            let title = items.iter().find_map(|(name, value)| match value {
                Value::String(title) if *name == title_key => Some(title.clone()),
                _ => None,
            });
            Ok(ChannelInfo {
                index: *id as usize,
                name: title.unwrap_or_else(|| format!("Channel {id}")),
                unit: Some(field.unit_z.trim().to_string()).filter(|u| !u.is_empty()),
                topography: unit_scale(&field.unit_xy).is_some()
                    && unit_scale(&field.unit_z).is_some(),
            })
        })
        .collect()
}

/// The channels of a GWY file.
pub(crate) fn channels(bytes: &[u8], limits: &Limits) -> Result<Vec<ChannelInfo>, FormatError> {
    let options = ReadOptions {
        limits: *limits,
        ..ReadOptions::default()
    };
    channel_infos(&container_items(bytes)?, &options)
}

/// Reads the channel `options.channel` chooses (by default the first whose values are lengths,
/// preferring one titled like a height channel), masked by its `/N/mask` when present.
pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let items = container_items(bytes)?;
    let infos = channel_infos(&items, options)?;
    let chosen = &infos[select(FORMAT, &infos, &options.channel)?];
    let id = chosen.index as u64;
    let object = image_channels(&items)
        .into_iter()
        .find(|(n, _)| *n == id)
        .map(|(_, object)| object)
        .ok_or_else(|| FormatError::corrupt(FORMAT, format!("channel /{id}/data vanished")))?;
    let field = data_field(object, &format!("/{id}/data"), options)?;
    let (Some(xy_scale), Some(z_scale)) = (unit_scale(&field.unit_xy), unit_scale(&field.unit_z))
    else {
        return Err(FormatError::not_areal(
            FORMAT,
            format!(
                "channel /{id}/data has lateral unit \"{}\" and value unit \"{}\", not lengths",
                field.unit_xy, field.unit_z
            ),
        ));
    };

    let mut warnings = Vec::new();
    if field.unit_xy.trim().is_empty() && field.unit_z.trim().is_empty() {
        warnings.push(
            "the GWY file states no units: lateral sizes and heights were taken as metres"
                .to_string(),
        );
    } else if field.unit_xy.trim().is_empty() {
        warnings
            .push("the GWY file states no lateral unit: sizes were taken as metres".to_string());
    } else if field.unit_z.trim().is_empty() {
        warnings
            .push("the GWY file states no height unit: heights were taken as metres".to_string());
    }

    let mut heights: Vec<f64> = doubles(field.data).map(|z| z * z_scale).collect();

    // The mask: same grid, > 0 where masked.
    let mask_key = format!("/{id}/mask");
    let mask = items.iter().find_map(|(name, value)| match value {
        Value::Object(object) if *name == mask_key => Some(object),
        _ => None,
    });
    if let Some(mask) = mask {
        match data_field(mask, &mask_key, options) {
            Ok(mask) if mask.nx == field.nx && mask.ny == field.ny => {
                for (h, m) in heights.iter_mut().zip(doubles(mask.data)) {
                    if m > 0.0 {
                        *h = f64::NAN;
                    }
                }
            }
            Ok(mask) => warnings.push(format!(
                "the mask {mask_key} is {} x {}, the data {} x {}: the mask was ignored",
                mask.nx, mask.ny, field.nx, field.ny
            )),
            Err(why) => warnings.push(format!("the mask {mask_key} was ignored: {why}")),
        }
    }

    let dx = field.xreal * xy_scale / field.nx as f64;
    let dy = field.yreal * xy_scale / field.ny as f64;
    let mut map = build_map(FORMAT, field.nx, field.ny, dx, dy, heights)?;
    let title_key = format!("/{id}/data/title");
    map.metadata.title = items.iter().find_map(|(name, value)| match value {
        Value::String(title) if *name == title_key => Some(title.clone()),
        _ => None,
    });
    if infos.len() > 1 {
        map.metadata.channel = Some(chosen.name.clone());
    }
    map.metadata.instrument = Some("Gwyddion".to_string());
    map.metadata.warnings = warnings;
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(type_name: &str, body: &[u8]) -> Vec<u8> {
        let mut out = type_name.as_bytes().to_vec();
        out.push(0);
        out.extend_from_slice(&(body.len() as u32).to_le_bytes());
        out.extend_from_slice(body);
        out
    }

    #[test]
    fn a_huge_array_count_fails_fast() {
        let mut body = b"data\0D".to_vec();
        body.extend_from_slice(&u32::MAX.to_le_bytes());
        body.extend_from_slice(&[0; 16]);
        let field = object("GwyDataField", &body);
        let mut container_body = b"/0/data\0o".to_vec();
        container_body.extend_from_slice(&field);
        let mut file = b"GWYP".to_vec();
        file.extend_from_slice(&object("GwyContainer", &container_body));
        let error = read(&file, &ReadOptions::default()).unwrap_err();
        assert!(matches!(error, FormatError::Truncated { .. }), "{error}");
    }

    #[test]
    fn refuses_unknown_types_and_old_files() {
        let file = [b"GWYP".as_slice(), &object("GwyContainer", b"x\0z")].concat();
        assert!(matches!(
            read(&file, &ReadOptions::default()),
            Err(FormatError::Corrupt { .. })
        ));
        assert!(matches!(
            read(b"GWYO\0\0\0\0", &ReadOptions::default()),
            Err(FormatError::Unsupported { .. })
        ));
    }
}
