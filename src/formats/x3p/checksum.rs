//! MD5 checksums of the X3P members (ISO 25178-72 Record3 and Record4). A mismatch is reported as a
//! warning, never as an error: the data may still be what the user wants to see.

use super::md5::Md5;

/// Lower-case hexadecimal MD5 digest of `bytes`.
pub(crate) fn md5_hex(bytes: &[u8]) -> String {
    hex(&Md5::digest(bytes))
}

fn hex(digest: &[u8]) -> String {
    digest.iter().map(|byte| format!("{byte:02x}")).collect()
}

/// The digest a `md5checksum.hex` file holds: its first word (`<hex> *main.xml` or just `<hex>`).
pub(super) fn digest_in_checksum_file(content: &[u8]) -> Option<String> {
    let text = String::from_utf8_lossy(content);
    let word = text.split_whitespace().next()?;
    is_digest(word).then(|| word.to_ascii_lowercase())
}

fn is_digest(text: &str) -> bool {
    text.len() == 32 && text.bytes().all(|b| b.is_ascii_hexdigit())
}

/// Compares the declared digest of `what` with the one of `bytes`, pushing a warning on mismatch
/// or when the declaration is not a digest. No declaration: nothing to check.
pub(super) fn verify(what: &str, declared: Option<&str>, bytes: &[u8], warnings: &mut Vec<String>) {
    let mut digest = StreamedDigest::new(what, declared, warnings);
    digest.update(bytes);
    digest.finish(warnings);
}

/// The check of [`verify`] on content that arrives in pieces: `new`, `update` with each piece in
/// order, then `finish`. Nothing is hashed when there is nothing to compare with.
pub(super) struct StreamedDigest<'a> {
    what: &'a str,
    /// The declared digest and the hash of the content so far, when there is a digest to check.
    check: Option<(&'a str, Md5)>,
}

impl<'a> StreamedDigest<'a> {
    /// Starts the check of `what` against `declared`; a declaration that is not a digest is
    /// reported at once.
    pub fn new(what: &'a str, declared: Option<&'a str>, warnings: &mut Vec<String>) -> Self {
        let declared = declared.map(str::trim).filter(|d| !d.is_empty());
        let check = match declared {
            None => None,
            Some(declared) if is_digest(declared) => Some((declared, Md5::new())),
            Some(declared) => {
                warnings.push(format!(
                    "the MD5 checksum declared for {what} ('{}') is not a 32-digit hexadecimal \
                     digest; not checked",
                    super::header::clip(declared)
                ));
                None
            }
        };
        Self { what, check }
    }

    /// Hashes the next piece of the content.
    pub fn update(&mut self, piece: &[u8]) {
        if let Some((_, hash)) = &mut self.check {
            hash.update(piece);
        }
    }

    /// The running hash, for hashing several streams together ([`Md5::update_together`]); `None`
    /// when nothing is checked.
    pub fn hash(&mut self) -> Option<&mut Md5> {
        self.check.as_mut().map(|(_, hash)| hash)
    }

    /// Compares the content's digest with the declared one, pushing a warning on mismatch.
    pub fn finish(self, warnings: &mut Vec<String>) {
        let Some((declared, hash)) = self.check else {
            return;
        };
        let actual = hex(&hash.finalize());
        if !declared.eq_ignore_ascii_case(&actual) {
            warnings.push(format!(
                "MD5 checksum mismatch for {}: the file declares {}, the content has {actual} \
                 (the file may be damaged or edited)",
                self.what,
                declared.to_ascii_lowercase()
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digest_of_known_strings() {
        // RFC 1321, appendix A.5.
        assert_eq!(md5_hex(b""), "d41d8cd98f00b204e9800998ecf8427e");
        assert_eq!(md5_hex(b"abc"), "900150983cd24fb0d6963f7d28e17f72");
    }

    #[test]
    fn checksum_file_forms() {
        let digest = "900150983cd24fb0d6963f7d28e17f72";
        assert_eq!(
            digest_in_checksum_file(format!("{digest} *main.xml\n").as_bytes()).as_deref(),
            Some(digest)
        );
        assert_eq!(
            digest_in_checksum_file(digest.to_uppercase().as_bytes()).as_deref(),
            Some(digest)
        );
        assert_eq!(digest_in_checksum_file(b"not a digest"), None);
    }

    #[test]
    fn mismatch_and_junk_warn_match_does_not() {
        let mut warnings = Vec::new();
        verify(
            "x",
            Some("900150983CD24FB0D6963F7D28E17F72"),
            b"abc",
            &mut warnings,
        );
        assert!(warnings.is_empty());
        verify(
            "x",
            Some("d41d8cd98f00b204e9800998ecf8427e"),
            b"abc",
            &mut warnings,
        );
        assert_eq!(warnings.len(), 1);
        verify("x", Some("xyz"), b"abc", &mut warnings);
        assert_eq!(warnings.len(), 2);
        verify("x", None, b"abc", &mut warnings);
        assert_eq!(warnings.len(), 2);
    }

    #[test]
    fn a_digest_fed_in_pieces_is_the_digest_of_the_whole() {
        let content: Vec<u8> = (0..200_000u32).map(|k| (k * 7 + k / 3) as u8).collect();
        let declared = md5_hex(&content);
        for piece in [1, 63, 64, 4096, 200_000] {
            let mut warnings = Vec::new();
            let mut digest = StreamedDigest::new("data", Some(&declared), &mut warnings);
            content.chunks(piece).for_each(|p| digest.update(p));
            digest.finish(&mut warnings);
            assert!(warnings.is_empty(), "pieces of {piece}: {warnings:?}");
        }
        let mut warnings = Vec::new();
        let mut digest = StreamedDigest::new("data", Some(&declared), &mut warnings);
        digest.update(&content[1..]);
        digest.finish(&mut warnings);
        assert_eq!(warnings.len(), 1, "one byte short is a mismatch");
    }
}
