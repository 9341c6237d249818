//! The error type of the C3D crate.

use std::path::PathBuf;

use thiserror::Error;

/// What went wrong reading or writing a C3D file.
///
/// Every variant names where: the byte offset in the file, the parameter (`GROUP:NAME`) or
/// the plate concerned. Offsets are 0-based byte offsets from the start of the file.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum C3dError {
    /// The file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// An error inside a named file (the other variants say what and where).
    #[error("{}: {source}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong in it.
        #[source]
        source: Box<C3dError>,
    },
    /// The input is empty.
    #[error("empty file: a C3D file has at least a 512-byte header block")]
    Empty,
    /// The input is not a C3D file (the header's second byte is not the key 0x50).
    #[error("not a C3D file: byte 1 of the header is {found:#04x}, the C3D key is 0x50")]
    NotC3d {
        /// The byte found at offset 1.
        found: u8,
    },
    /// The file ends before something it declares.
    #[error("truncated file: {what} needs bytes {offset}..{end} but the file has {len} bytes")]
    Truncated {
        /// What was being read.
        what: String,
        /// Where it starts.
        offset: u64,
        /// Where it would end.
        end: u64,
        /// The file's length.
        len: u64,
    },
    /// The processor type byte of the parameter section is not 84 (Intel), 85 (DEC) or 86
    /// (MIPS) (C3D user guide, "The parameter section header").
    #[error("unknown processor type {code} at offset {offset} (84 Intel, 85 DEC, 86 MIPS)")]
    UnknownProcessor {
        /// The byte found.
        code: u8,
        /// Its offset.
        offset: u64,
    },
    /// A header field is out of its range.
    #[error("invalid header field {field} at offset {offset}: {reason}")]
    Header {
        /// The field (e.g. "parameter start block").
        field: &'static str,
        /// Its offset.
        offset: u64,
        /// Why it is invalid.
        reason: String,
    },
    /// The parameter section's chain of groups and parameters is malformed.
    #[error("parameter section: item at offset {offset}: {reason}")]
    ParameterChain {
        /// Offset of the item.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// A parameter needed to read the data is missing.
    #[error("missing parameter {group}:{name} ({why})")]
    MissingParameter {
        /// Its group.
        group: String,
        /// Its name.
        name: String,
        /// What it is needed for.
        why: &'static str,
    },
    /// A parameter (or the header field standing for it) has a value the data cannot be
    /// read with: a NaN or zero scale or rate, a negative count, the wrong type or size.
    #[error("invalid parameter {group}:{name}: {reason}")]
    InvalidParameter {
        /// Its group.
        group: String,
        /// Its name.
        name: String,
        /// Why.
        reason: String,
    },
    /// The data section claims more than the file holds (no complete frame).
    #[error(
        "data section at offset {offset}: {claimed} frames of {frame_bytes} bytes declared, the file holds none (it has {len} bytes)"
    )]
    NoFrames {
        /// Offset of the data section.
        offset: u64,
        /// Frames declared.
        claimed: u64,
        /// Bytes a frame takes.
        frame_bytes: u64,
        /// The file's length.
        len: u64,
    },
    /// A value given to the writer or to a constructor is not acceptable.
    #[error("invalid {what}: {reason}")]
    InvalidInput {
        /// What was given.
        what: String,
        /// Why it is not acceptable.
        reason: String,
    },
}

impl C3dError {
    /// The error with the file's path attached (unless it already names one).
    pub fn in_file(self, path: impl Into<PathBuf>) -> Self {
        match self {
            e @ (C3dError::Io { .. } | C3dError::File { .. }) => e,
            e => C3dError::File {
                path: path.into(),
                source: Box::new(e),
            },
        }
    }

    /// The error without the path wrapper of [`C3dError::File`].
    pub fn root(&self) -> &C3dError {
        match self {
            C3dError::File { source, .. } => source.root(),
            e => e,
        }
    }

    /// `true` when the file does not exist.
    pub fn is_not_found(&self) -> bool {
        matches!(self, C3dError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound)
    }
}

/// Shorthand for `Result<T, C3dError>`.
pub type Result<T> = std::result::Result<T, C3dError>;
