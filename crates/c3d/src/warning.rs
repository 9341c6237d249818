//! Warnings: what a reader found questionable in a file it could still read.

use std::fmt;

/// The kind of a [`Warning`]; stable codes that programs can match on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum WarningCode {
    /// `POINT:UNITS` is absent; millimetres are assumed.
    MissingUnits,
    /// `POINT:UNITS` (or another unit parameter) is not recognised; the assumption is named.
    UnknownUnits,
    /// A rate (`POINT:RATE`, `ANALOG:RATE`) is absent or disagrees with the header or the
    /// data layout; the value used is named.
    Rate,
    /// The frame counts of the header and the parameters disagree.
    FrameCount,
    /// The data section ends before the declared frames: only the complete frames are read.
    TruncatedData,
    /// The file holds at least a whole frame more than the frames declared.
    TrailingData,
    /// The parameter chain ends without its terminator, or runs past the declared section.
    ParameterChain,
    /// A parameter could not be decoded (its data or description runs past the next item);
    /// it is skipped or shortened.
    MalformedParameter,
    /// Two groups with the same name (their parameters are merged) or two parameters with
    /// the same name in a group (the first is kept).
    Duplicate,
    /// Parameters refer to a group that is not defined; they are ignored.
    OrphanParameter,
    /// Fewer labels than points or channels; the missing labels are empty strings.
    Labels,
    /// The analog format, offsets or scales are inconsistent or absent; the reading chosen
    /// is named.
    Analog,
    /// The header and the parameters disagree (point count, scale, data start ...); the
    /// value used is named.
    HeaderMismatch,
    /// A force platform cannot be processed (unknown type, channels out of range, missing
    /// parameters); it is left out of the force plates.
    ForcePlate,
    /// A force platform's `ORIGIN` follows the older convention (positive z) and is read
    /// reversed.
    PlateOrigin,
    /// The force platforms' `ZERO` range is outside the trial; no baseline is removed.
    ZeroBaseline,
    /// Events are malformed (times, labels or contexts missing).
    Events,
}

impl WarningCode {
    /// The code's name, e.g. `"missing_units"`.
    pub fn as_str(self) -> &'static str {
        match self {
            WarningCode::MissingUnits => "missing_units",
            WarningCode::UnknownUnits => "unknown_units",
            WarningCode::Rate => "rate",
            WarningCode::FrameCount => "frame_count",
            WarningCode::TruncatedData => "truncated_data",
            WarningCode::TrailingData => "trailing_data",
            WarningCode::ParameterChain => "parameter_chain",
            WarningCode::MalformedParameter => "malformed_parameter",
            WarningCode::Duplicate => "duplicate",
            WarningCode::OrphanParameter => "orphan_parameter",
            WarningCode::Labels => "labels",
            WarningCode::Analog => "analog",
            WarningCode::HeaderMismatch => "header_mismatch",
            WarningCode::ForcePlate => "force_plate",
            WarningCode::PlateOrigin => "plate_origin",
            WarningCode::ZeroBaseline => "zero_baseline",
            WarningCode::Events => "events",
        }
    }
}

impl fmt::Display for WarningCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Something questionable in a file that was read anyway: a code and a message naming the
/// parameter, offset or plate and what was assumed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    /// The kind.
    pub code: WarningCode,
    /// What was found and what the reader did about it.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}] {}", self.code, self.message)
    }
}

/// Collects warnings.
#[derive(Debug, Default)]
pub(crate) struct Warnings(pub Vec<Warning>);

impl Warnings {
    pub fn push(&mut self, code: WarningCode, message: impl Into<String>) {
        self.0.push(Warning {
            code,
            message: message.into(),
        });
    }
}
