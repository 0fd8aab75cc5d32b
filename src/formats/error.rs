use thiserror::Error;

/// Why a topography file could not be read or written. Messages are written for users.
#[derive(Debug, Error)]
pub enum FormatError {
    /// The operating system refused to read or write the file. The message includes the system's
    /// reason (so it is not also given as the error's source, which would print it twice in a
    /// chain).
    #[error("could not access {path}: {reason}")]
    Io {
        path: String,
        reason: std::io::Error,
    },
    /// The content matched no supported format.
    #[error(
        "unrecognised file format{hint}: supported are {}",
        super::supported_formats_sentence()
    )]
    UnknownFormat { hint: String },
    /// The channel asked for (`--channel`) is not in the file.
    #[error("{format} file has no channel {asked}: it holds {available}")]
    NoSuchChannel {
        format: &'static str,
        asked: String,
        available: String,
    },
    /// The file ends before the data its header promises.
    #[error("{format} file is truncated: {what}")]
    Truncated { format: &'static str, what: String },
    /// The file is damaged or inconsistent.
    #[error("{format} file is corrupt: {what}")]
    Corrupt { format: &'static str, what: String },
    /// A valid file that uses a feature gonio does not read.
    #[error("{format} file uses an unsupported feature: {what}")]
    Unsupported { format: &'static str, what: String },
    /// The file holds a profile, a point cloud or something else that is not an areal height map.
    #[error("{format} file does not hold an areal height map: {what}")]
    NotAnArealMap { format: &'static str, what: String },
    /// Dimensions beyond the reader's limits (checked before anything is allocated).
    #[error("{format} file declares {nx} x {ny} points, more than the limit of {limit} points")]
    TooLarge {
        format: &'static str,
        nx: u64,
        ny: u64,
        limit: u64,
    },
    /// Compressed data that would expand beyond `Limits::max_decompressed_bytes` (a zip bomb, or a
    /// map too large for the limits); nothing beyond the limit is inflated.
    #[error("{format} file: {what} expands beyond the limit of {limit} bytes")]
    DecompressionLimit {
        format: &'static str,
        what: String,
        limit: u64,
    },
    /// The format stores no lateral spacing (or height scale) and none was given.
    #[error("{format} file has no {what}; give it explicitly")]
    MissingScale { format: &'static str, what: String },
    /// The map itself is unusable (no valid point, zero spacing...). The message includes the
    /// problem (not also given as the source, which would print it twice in a chain).
    #[error("{format} file: {problem}")]
    Surface {
        format: &'static str,
        problem: crate::surface::SurfaceError,
    },
}

impl FormatError {
    /// Shorthand for a `Truncated` error.
    pub fn truncated(format: &'static str, what: impl Into<String>) -> Self {
        FormatError::Truncated {
            format,
            what: what.into(),
        }
    }
    /// Shorthand for a `Corrupt` error.
    pub fn corrupt(format: &'static str, what: impl Into<String>) -> Self {
        FormatError::Corrupt {
            format,
            what: what.into(),
        }
    }
    /// Shorthand for an `Unsupported` error.
    pub fn unsupported(format: &'static str, what: impl Into<String>) -> Self {
        FormatError::Unsupported {
            format,
            what: what.into(),
        }
    }
    /// Shorthand for a `NotAnArealMap` error.
    pub fn not_areal(format: &'static str, what: impl Into<String>) -> Self {
        FormatError::NotAnArealMap {
            format,
            what: what.into(),
        }
    }
}
