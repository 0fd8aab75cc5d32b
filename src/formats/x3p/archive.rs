//! The zip container of an X3P file: finding `main.xml`, resolving the links it holds, and
//! decompressing members within [`Limits::max_decompressed_bytes`].

use super::FORMAT;
use crate::formats::{FormatError, Limits};
use std::io::{Cursor, Read};
use zip::ZipArchive;

/// The opened archive with its member names (backslashes turned into slashes).
pub(super) struct Archive<'a> {
    zip: ZipArchive<Cursor<&'a [u8]>>,
    names: Vec<String>,
    max_member_bytes: u64,
}

/// Where `main.xml` sits: its member index and the folder prefix (`""` or `"folder/"`) that the
/// relative links inside it are resolved against.
pub(super) struct MainXml {
    pub index: usize,
    pub folder: String,
}

/// Names of macOS resource forks and similar debris that are never the X3P document.
fn is_debris(name: &str) -> bool {
    name.starts_with("__MACOSX/") || name.contains("/._") || name.starts_with("._")
}

/// `link` with backslashes as slashes, without a leading `./` or `/`.
fn normalise_link(link: &str) -> String {
    let mut link = link.trim().replace('\\', "/");
    while let Some(rest) = link.strip_prefix("./") {
        link = rest.to_string();
    }
    link.trim_start_matches('/').to_string()
}

impl<'a> Archive<'a> {
    /// Opens the zip archive. A zip without a readable central directory is reported as truncated,
    /// the usual reason for it.
    pub fn open(bytes: &'a [u8], limits: &Limits) -> Result<Self, FormatError> {
        if !bytes.starts_with(b"PK") {
            return Err(FormatError::corrupt(
                FORMAT,
                "the file is not a zip archive (an X3P file is one)",
            ));
        }
        let zip = ZipArchive::new(Cursor::new(bytes)).map_err(|error| {
            FormatError::truncated(
                FORMAT,
                format!(
                    "the zip archive cannot be opened ({error}); the file is probably cut short"
                ),
            )
        })?;
        let names = (0..zip.len())
            .map(|index| {
                zip.name_for_index(index)
                    .map(|name| name.replace('\\', "/"))
                    .unwrap_or_default()
            })
            .collect();
        Ok(Self {
            zip,
            names,
            max_member_bytes: limits.max_decompressed_bytes,
        })
    }

    /// Finds `main.xml`: at the root, or else in the shallowest sub-folder (some writers zip the
    /// folder that holds the X3P members).
    pub fn main_xml(&self) -> Result<MainXml, FormatError> {
        let best = self
            .names
            .iter()
            .enumerate()
            .filter(|(_, name)| {
                (name.as_str() == "main.xml" || name.ends_with("/main.xml")) && !is_debris(name)
            })
            .min_by_key(|(_, name)| name.matches('/').count());
        match best {
            Some((index, name)) => Ok(MainXml {
                index,
                folder: name
                    .strip_suffix("main.xml")
                    .unwrap_or_default()
                    .to_string(),
            }),
            None => Err(FormatError::corrupt(
                FORMAT,
                "the zip archive holds no main.xml, so it is not an X3P file",
            )),
        }
    }

    /// The member a link in `main.xml` names, relative to `folder`; tried as written, then from
    /// the archive root, then ignoring case.
    pub fn find(&self, folder: &str, link: &str) -> Option<usize> {
        let link = normalise_link(link);
        if link.is_empty() {
            return None;
        }
        let in_folder = format!("{folder}{link}");
        let exact = |wanted: &str| self.names.iter().position(|name| name == wanted);
        let folded = |wanted: &str| {
            self.names
                .iter()
                .position(|name| name.eq_ignore_ascii_case(wanted))
        };
        exact(&in_folder)
            .or_else(|| exact(&link))
            .or_else(|| folded(&in_folder))
            .or_else(|| folded(&link))
    }

    /// Name of member `index`, for messages.
    pub fn name(&self, index: usize) -> &str {
        self.names.get(index).map(String::as_str).unwrap_or("?")
    }

    /// Decompresses member `index`, refusing members larger than the limit (whatever size the
    /// archive declares, at most `limit + 1` bytes are ever inflated).
    pub fn read(&mut self, index: usize) -> Result<Vec<u8>, FormatError> {
        // The declared size may lie: it only sizes the first allocation, capped at 64 MiB.
        let capacity = self.declared_size(index).min(64 << 20) as usize;
        let mut bytes = Vec::with_capacity(capacity);
        let mut member = self.member(index)?;
        let mut piece = vec![0u8; PIECE_BYTES];
        loop {
            let length = member.fill(&mut piece)?;
            bytes.extend_from_slice(&piece[..length]);
            if length < piece.len() {
                return Ok(bytes);
            }
        }
    }

    /// The uncompressed size the archive declares for member `index` (0 when it cannot say). It
    /// may lie: use it for allocation hints only.
    pub fn declared_size(&mut self, index: usize) -> u64 {
        self.zip
            .by_index_raw(index)
            .map_or(0, |member| member.size())
    }

    /// Member `index` opened for decompression, within the limit of [`Archive::read`]: a large
    /// member need not be held whole, its pieces stay in the CPU's cache while the checksum and
    /// the decoder read them.
    pub fn member(&mut self, index: usize) -> Result<Member<'_, 'a>, FormatError> {
        let limit = self.max_member_bytes;
        let name = self.name(index).to_string();
        let member = self.zip.by_index(index).map_err(|error| {
            FormatError::corrupt(FORMAT, format!("member {name} cannot be read: {error}"))
        })?;
        if member.encrypted() {
            return Err(FormatError::unsupported(
                FORMAT,
                format!("member {name} is encrypted"),
            ));
        }
        let declared = member.size();
        let member = Member {
            reader: member.take(limit.saturating_add(1)),
            name,
            limit,
            total: 0,
        };
        if declared > limit {
            return Err(member.too_large(declared));
        }
        Ok(member)
    }
}

/// A member being decompressed: [`Member::fill`] hands out its content in order.
pub(super) struct Member<'m, 'a> {
    /// The inflating reader, cut at one byte past the limit so that a member over it is seen
    /// without inflating more.
    reader: std::io::Take<zip::read::ZipFile<'m, Cursor<&'a [u8]>>>,
    name: String,
    limit: u64,
    /// Bytes handed out so far.
    total: u64,
}

impl Member<'_, '_> {
    /// Fills `piece` with the next bytes of the member; fewer than its length only at the end.
    pub fn fill(&mut self, piece: &mut [u8]) -> Result<usize, FormatError> {
        let mut filled = 0;
        while filled < piece.len() {
            match self.reader.read(&mut piece[filled..]) {
                Ok(0) => break,
                Ok(length) => filled += length,
                Err(error) if error.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(error) if error.kind() == std::io::ErrorKind::UnexpectedEof => {
                    return Err(FormatError::truncated(
                        FORMAT,
                        format!("member {} ends before its compressed data does", self.name),
                    ))
                }
                Err(error) => {
                    return Err(FormatError::corrupt(
                        FORMAT,
                        format!("member {} is damaged: {error}", self.name),
                    ))
                }
            }
        }
        self.total += filled as u64;
        if self.total > self.limit {
            return Err(self.too_large(self.total));
        }
        Ok(filled)
    }

    fn too_large(&self, size: u64) -> FormatError {
        FormatError::DecompressionLimit {
            format: FORMAT,
            what: format!("member {} ({size} bytes or more)", self.name),
            limit: self.limit,
        }
    }
}

/// Bytes inflated at a time by [`Archive::read`] and the point data's stream: well inside a core's L2 cache, beside the
/// inflater's 32 KiB window.
pub(super) const PIECE_BYTES: usize = 64 << 10;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn links_are_normalised() {
        assert_eq!(normalise_link(" ./bindata\\data.bin "), "bindata/data.bin");
        assert_eq!(normalise_link("/bindata/data.bin"), "bindata/data.bin");
    }

    #[test]
    fn resource_forks_are_debris() {
        assert!(is_debris("__MACOSX/x/main.xml"));
        assert!(is_debris("folder/._main.xml"));
        assert!(!is_debris("folder/main.xml"));
    }
}
