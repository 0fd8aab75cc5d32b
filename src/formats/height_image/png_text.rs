//! The text chunks of a PNG file (`tEXt`, `zTXt`, `iTXt`; PNG specification, section 11.3.4),
//! where Gwyddion stores its scale keys (`Gwy::XReal`, ...).

use crate::formats::BinaryReader;
use std::io::Cursor;

/// Longest decompressed text gonio reads from one compressed chunk.
const MAX_TEXT_BYTES: usize = 1 << 20;

/// Text the png crate decoded as Latin-1 (as the specification says tEXt and zTXt are), read again
/// as UTF-8 when its bytes are valid UTF-8: writers such as Gwyddion put UTF-8 there (`µm`).
fn utf8_if_valid(latin1: &str) -> String {
    let bytes: Option<Vec<u8>> = latin1.chars().map(|c| u8::try_from(c).ok()).collect();
    bytes
        .and_then(|bytes| String::from_utf8(bytes).ok())
        .unwrap_or_else(|| latin1.to_owned())
}

/// The text chunks of the file, before and after the image data (Gwyddion writes its keys before;
/// the specification allows both), as (keyword, text): tEXt, then zTXt, then iTXt, each in file
/// order, through the png crate. Compressed texts are inflated up to [`MAX_TEXT_BYTES`]; one that
/// fails is skipped. A file the png crate cannot read up to its image data gives none, and one cut
/// or damaged after it gives the chunks before the damage (the image decoder reports it).
pub(crate) fn text_chunks(bytes: &[u8]) -> Vec<(String, String)> {
    let mut decoder = png::Decoder::new(Cursor::new(bytes));
    // The image decoder checks the data; the keys are read as they are.
    decoder.ignore_checksums(true);
    let Ok(mut reader) = decoder.read_info() else {
        return Vec::new();
    };
    // Skips the image data (not decoded here) and reads the chunks up to IEND into the info; an
    // error leaves the chunks read before it.
    let _ = reader.finish();
    let info = reader.info();
    let mut out: Vec<(String, String)> = info
        .uncompressed_latin1_text
        .iter()
        .map(|chunk| (chunk.keyword.clone(), utf8_if_valid(&chunk.text)))
        .collect();
    for chunk in &info.compressed_latin1_text {
        let mut chunk = chunk.clone();
        if chunk.decompress_text_with_limit(MAX_TEXT_BYTES).is_ok() {
            if let Ok(text) = chunk.get_text() {
                out.push((chunk.keyword.clone(), utf8_if_valid(&text)));
            }
        }
    }
    for chunk in &info.utf8_text {
        let mut chunk = chunk.clone();
        if chunk.decompress_text_with_limit(MAX_TEXT_BYTES).is_ok() {
            if let Ok(text) = chunk.get_text() {
                out.push((chunk.keyword.clone(), text));
            }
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

    /// A 2 x 1 grey PNG with the text chunks `add` puts before its image data.
    fn png_with(add: impl FnOnce(&mut png::Encoder<'_, &mut Vec<u8>>)) -> Vec<u8> {
        png_with_text_after(add, |_| {})
    }

    /// A 2 x 1 grey PNG with the text chunks `before` puts before its image data and those `after`
    /// writes after it.
    fn png_with_text_after(
        before: impl FnOnce(&mut png::Encoder<'_, &mut Vec<u8>>),
        after: impl FnOnce(&mut png::Writer<&mut Vec<u8>>),
    ) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut out, 2, 1);
            encoder.set_color(png::ColorType::Grayscale);
            encoder.set_depth(png::BitDepth::Eight);
            before(&mut encoder);
            let mut writer = encoder.write_header().unwrap();
            writer.write_image_data(&[0, 255]).unwrap();
            after(&mut writer);
        }
        out
    }

    #[test]
    fn reads_all_three_text_chunks_and_utf8_in_latin1_ones() {
        let png = png_with(|encoder| {
            encoder
                .add_text_chunk("Gwy::XReal".into(), "1e-05".into())
                .unwrap();
            encoder
                .add_ztxt_chunk("Gwy::ZUnit".into(), "nm".into())
                .unwrap();
            encoder
                .add_itxt_chunk("Gwy::Title".into(), "Höhe".into())
                .unwrap();
        });
        let mut chunks = text_chunks(&png);
        chunks.sort();
        assert_eq!(
            chunks,
            vec![
                ("Gwy::Title".to_string(), "Höhe".to_string()),
                ("Gwy::XReal".to_string(), "1e-05".to_string()),
                ("Gwy::ZUnit".to_string(), "nm".to_string()),
            ]
        );
        // Gwyddion writes UTF-8 bytes into tEXt ("µm" as C2 B5 6D): read as UTF-8, while real
        // Latin-1 (a lone B5) stays Latin-1.
        assert_eq!(utf8_if_valid("\u{c2}\u{b5}m"), "µm");
        assert_eq!(utf8_if_valid("\u{b5}m"), "µm");
        // Not a PNG, or cut before its image data: no text, no panic. Cut inside the image data:
        // the keys before it.
        assert_eq!(text_chunks(&png[..png.len() - 20]).len(), 3);
        assert!(text_chunks(b"not a png").is_empty());
        assert!(text_chunks(&png[..40]).is_empty());
    }

    #[test]
    fn reads_text_chunks_after_the_image_data_too() {
        let png = png_with_text_after(
            |encoder| {
                encoder
                    .add_text_chunk("Gwy::XReal".into(), "1e-05".into())
                    .unwrap();
            },
            |writer| {
                writer
                    .write_text_chunk(&png::text_metadata::TEXtChunk::new("Gwy::YReal", "2e-05"))
                    .unwrap();
                writer
                    .write_text_chunk(&png::text_metadata::ITXtChunk::new("Gwy::ZUnit", "µm"))
                    .unwrap();
            },
        );
        let idat = png.windows(4).position(|w| w == b"IDAT").unwrap();
        let after = png.windows(10).position(|w| w == b"Gwy::YReal");
        assert!(
            after.is_some_and(|at| at > idat),
            "the key is written after IDAT"
        );
        let mut chunks = text_chunks(&png);
        chunks.sort();
        assert_eq!(
            chunks,
            vec![
                ("Gwy::XReal".to_string(), "1e-05".to_string()),
                ("Gwy::YReal".to_string(), "2e-05".to_string()),
                ("Gwy::ZUnit".to_string(), "µm".to_string()),
            ]
        );
    }
}
