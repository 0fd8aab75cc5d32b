//! The text chunks of a PNG file (`tEXt`, `zTXt`, `iTXt`; PNG specification, section 11.3.4),
//! where Gwyddion stores its scale keys (`Gwy::XReal`, ...).

use crate::formats::BinaryReader;
use std::io::Read;

/// Longest decompressed text gonio reads from one compressed chunk.
const MAX_TEXT_BYTES: u64 = 1 << 20;

/// The text of a tEXt or zTXt chunk. The specification says Latin-1, but writers such as
/// Gwyddion put UTF-8 there (`µm`): valid UTF-8 is read as UTF-8, anything else as Latin-1.
fn latin1(bytes: &[u8]) -> String {
    match std::str::from_utf8(bytes) {
        Ok(text) => text.to_string(),
        Err(_) => bytes.iter().map(|&b| char::from(b)).collect(),
    }
}

fn inflate(bytes: &[u8]) -> Option<Vec<u8>> {
    let mut out = Vec::new();
    flate2::read::ZlibDecoder::new(bytes)
        .take(MAX_TEXT_BYTES)
        .read_to_end(&mut out)
        .ok()?;
    Some(out)
}

/// Splits `keyword\0rest`.
fn keyword(data: &[u8]) -> Option<(String, &[u8])> {
    let nul = data.iter().position(|&b| b == 0)?;
    Some((latin1(data.get(..nul)?), data.get(nul + 1..)?))
}

fn decode_chunk(kind: &[u8], data: &[u8]) -> Option<(String, String)> {
    match kind {
        b"tEXt" => {
            let (key, text) = keyword(data)?;
            Some((key, latin1(text)))
        }
        b"zTXt" => {
            let (key, rest) = keyword(data)?;
            let (&method, compressed) = rest.split_first()?;
            (method == 0).then_some(())?;
            Some((key, latin1(&inflate(compressed)?)))
        }
        b"iTXt" => {
            let (key, rest) = keyword(data)?;
            let (&compressed, rest) = rest.split_first()?;
            let (_method, rest) = rest.split_first()?;
            let (_language, rest) = keyword(rest)?;
            let (_translated, text) = keyword(rest)?;
            let text = if compressed == 1 {
                inflate(text)?
            } else {
                text.to_vec()
            };
            Some((key, String::from_utf8_lossy(&text).into_owned()))
        }
        _ => None,
    }
}

/// All readable text chunks as (keyword, text), in file order. Damaged chunks are skipped; a
/// truncated file ends the list (the image decoder reports the damage).
pub(crate) fn text_chunks(bytes: &[u8]) -> Vec<(String, String)> {
    let mut reader = BinaryReader::new(bytes, "PNG");
    let mut out = Vec::new();
    if reader.skip(8).is_err() {
        return out;
    }
    while let Ok(length) = reader.u32_be() {
        let Ok(kind) = reader.take(4) else { break };
        let Ok(data) = reader.take(length as usize) else {
            break;
        };
        if reader.skip(4).is_err() || kind == b"IEND" {
            break;
        }
        if let Some(entry) = decode_chunk(kind, data) {
            out.push(entry);
        }
    }
    out
}

/// The PNG header: width, height, bit depth and colour type, when the IHDR chunk is complete.
pub(crate) fn header(bytes: &[u8]) -> Option<(u32, u32, u8, u8)> {
    let mut reader = BinaryReader::new(bytes, "PNG");
    reader.skip(8).ok()?;
    let _length = reader.u32_be().ok()?;
    (reader.take(4).ok()? == b"IHDR").then_some(())?;
    let width = reader.u32_be().ok()?;
    let height = reader.u32_be().ok()?;
    let depth = reader.u8().ok()?;
    let colour = reader.u8().ok()?;
    Some((width, height, depth, colour))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chunk(kind: &[u8], data: &[u8]) -> Vec<u8> {
        let mut out = (data.len() as u32).to_be_bytes().to_vec();
        out.extend_from_slice(kind);
        out.extend_from_slice(data);
        out.extend_from_slice(&[0; 4]); // CRC is not checked here
        out
    }

    #[test]
    fn reads_all_three_text_chunks_and_stops_at_truncation() {
        let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
        png.extend(chunk(b"tEXt", b"Gwy::XReal\x001e-05"));
        let mut compressed = Vec::new();
        {
            use std::io::Write;
            let mut encoder =
                flate2::write::ZlibEncoder::new(&mut compressed, flate2::Compression::default());
            encoder.write_all(b"nm").unwrap();
            encoder.finish().unwrap();
        }
        png.extend(chunk(
            b"zTXt",
            &[b"Gwy::ZUnit\0\0".as_slice(), &compressed].concat(),
        ));
        png.extend(chunk(b"iTXt", b"Gwy::Title\0\0\0\0\0H\xc3\xb6he"));
        png.extend(chunk(b"tEXt", b"no-nul"));
        png.extend_from_slice(&[0, 0, 0, 99, b't']);
        let chunks = text_chunks(&png);
        assert_eq!(
            chunks,
            vec![
                ("Gwy::XReal".to_string(), "1e-05".to_string()),
                ("Gwy::ZUnit".to_string(), "nm".to_string()),
                ("Gwy::Title".to_string(), "Höhe".to_string()),
            ]
        );
    }
}
