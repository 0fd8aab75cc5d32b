//! TrueMap TMD reader (TrueMap software, GelSight Mobile exports).
//!
//! Byte layout (SurfaceTopography `IO/TMD.py`; checked against the public sample `tmd-1.tmd`):
//!
//! 1. the 32-byte signature field `Binary TrueMap Data File v2.0\r\n\0`;
//! 2. a comment (e.g. `Created by TrueMap v6\r\n`) ending with a NUL: 24 bytes in the files seen,
//!    so both a NUL-terminated and a 24-byte comment are accepted, whichever makes the header and
//!    the data fill the file;
//! 3. little-endian `u32` nx, `u32` ny, `f32` length x, `f32` length y, `f32` offset x, `f32`
//!    offset y (lengths in millimetres);
//! 4. ny rows of nx little-endian `f32` heights in millimetres. Non-finite heights are masked.

use super::{build_map, BinaryReader, FormatError, ReadOptions};
use crate::surface::{HeightMap, Metadata};

const FORMAT: &str = "TMD";
const MAGIC: &[u8] = b"Binary TrueMap Data File v2.0";
const SIGNATURE_SIZE: usize = 32;
const FIXED_COMMENT: usize = 24;
const MILLIMETRE: f64 = 1e-3;

pub(crate) fn detect(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

struct Header {
    comment: String,
    nx: u32,
    ny: u32,
    length_x: f32,
    length_y: f32,
    data_start: usize,
}

fn header_at(bytes: &[u8], comment_end: usize) -> Result<Header, FormatError> {
    let mut r = BinaryReader::new(bytes, FORMAT);
    r.seek(SIGNATURE_SIZE)?;
    let comment = r.fixed_string(comment_end - SIGNATURE_SIZE)?;
    let nx = r.u32_le()?;
    let ny = r.u32_le()?;
    let length_x = r.f32_le()?;
    let length_y = r.f32_le()?;
    let _offset_x = r.f32_le()?;
    let _offset_y = r.f32_le()?;
    Ok(Header {
        comment,
        nx,
        ny,
        length_x,
        length_y,
        data_start: r.position(),
    })
}

fn header(bytes: &[u8]) -> Result<Header, FormatError> {
    if bytes.len() < SIGNATURE_SIZE {
        return Err(FormatError::truncated(
            FORMAT,
            "the file ends inside its signature",
        ));
    }
    let nul_end = bytes
        .get(SIGNATURE_SIZE..)
        .and_then(|rest| rest.iter().position(|&b| b == 0))
        .map(|k| SIGNATURE_SIZE + k + 1);
    let mut candidates = vec![SIGNATURE_SIZE + FIXED_COMMENT];
    if let Some(end) = nul_end.filter(|&e| e != SIGNATURE_SIZE + FIXED_COMMENT) {
        candidates.insert(0, end);
    }
    let mut first_error = None;
    let mut first_header = None;
    for end in candidates {
        match header_at(bytes, end) {
            Ok(h) => {
                let needed = (u64::from(h.nx) * u64::from(h.ny))
                    .saturating_mul(4)
                    .saturating_add(h.data_start as u64);
                if needed == bytes.len() as u64 {
                    return Ok(h);
                }
                first_header.get_or_insert(h);
            }
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    match (first_header, first_error) {
        (Some(h), _) => Ok(h),
        (None, Some(e)) => Err(e),
        (None, None) => Err(FormatError::corrupt(FORMAT, "no header")),
    }
}

pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    if !detect(bytes) {
        return Err(FormatError::corrupt(
            FORMAT,
            "the file does not start with the TrueMap signature",
        ));
    }
    let h = header(bytes)?;
    let n = options
        .limits
        .check_grid(FORMAT, u64::from(h.nx), u64::from(h.ny))?;
    for (name, length) in [("x", h.length_x), ("y", h.length_y)] {
        if !(length.is_finite() && length > 0.0) {
            return Err(FormatError::corrupt(
                FORMAT,
                format!("the header gives a length along {name} of {length} mm"),
            ));
        }
    }
    let mut r = BinaryReader::new(bytes, FORMAT);
    r.seek(h.data_start)?;
    let data = r.take(
        n.checked_mul(4)
            .ok_or_else(|| FormatError::corrupt(FORMAT, "the grid is too large to address"))?,
    )?;
    let heights: Vec<f64> = data
        .chunks_exact(4)
        .map(|c| f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]])) * MILLIMETRE)
        .collect();
    let nx = h.nx as usize;
    let ny = h.ny as usize;
    let dx = f64::from(h.length_x) * MILLIMETRE / nx as f64;
    let dy = f64::from(h.length_y) * MILLIMETRE / ny as f64;
    let metadata = Metadata {
        instrument: Some("TrueMap".to_string()),
        title: (!h.comment.is_empty()).then(|| h.comment.clone()),
        ..Metadata::default()
    };
    Ok(build_map(FORMAT, nx, ny, dx, dy, heights)?.with_metadata(metadata))
}
