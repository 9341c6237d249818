//! Errors of the model crate: each names the marker, landmark, segment, parameter or frame
//! at fault.

use thiserror::Error;

use crate::side::Side;

/// What went wrong while building segments from markers, and where.
///
/// Frames are 0-based indices into the trial given; segments are named (`"foot"`, `"thigh"`,
/// `"thorax"`, …).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// A marker set names a label that the trial does not have (none of its spellings).
    #[error("marker set {set:?}: the trial has no marker {label:?} ({point}, {side} side)")]
    MissingLabel {
        /// The marker set's name.
        set: String,
        /// The label looked for (the first spelling when there are several).
        label: String,
        /// The anatomical point or segment it stands for.
        point: String,
        /// The side being built.
        side: Side,
    },
    /// A label matches several of the trial's labels once subject prefixes are ignored
    /// (a file of several subjects): choose the subject.
    #[error(
        "marker set {set:?}: the label {label:?} matches several markers ({candidates}): choose a subject"
    )]
    AmbiguousLabel {
        /// The marker set's name.
        set: String,
        /// The label looked for.
        label: String,
        /// The trial's labels it matches, comma separated.
        candidates: String,
    },
    /// None of the labels of one side exist in the trial.
    #[error("marker set {set:?}: the trial has no marker of the {side} side")]
    NoMarkersForSide {
        /// The marker set's name.
        set: String,
        /// The side asked for.
        side: Side,
    },
    /// A marker-set file is not valid TOML or does not match the schema.
    #[error("marker set {source_name}: {message}")]
    MarkerSetParse {
        /// File path or bundled name.
        source_name: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A marker set parses but cannot build the limb it declares.
    #[error("marker set {set:?}: {reason}")]
    MarkerSetInvalid {
        /// The marker set's name.
        set: String,
        /// What is wrong.
        reason: String,
    },
    /// No bundled marker set has this name.
    #[error("no bundled marker set {name:?} (bundled: {available})")]
    UnknownMarkerSet {
        /// The name asked for.
        name: String,
        /// The bundled names, comma separated.
        available: String,
    },
    /// A marker-set file cannot be read.
    #[error("marker set file {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The system's message.
        message: String,
    },
    /// The markers of a segment are collinear or coincide (finite, but no frame can be built).
    #[error("{segment}, frame {frame}: degenerate geometry ({reason})")]
    Degenerate {
        /// The segment being built.
        segment: &'static str,
        /// The frame.
        frame: usize,
        /// Which vectors (`"calcaneus and metatarsal heads coincide"`, …).
        reason: &'static str,
    },
    /// A subject parameter the chosen method needs is missing (neither given nor in the file).
    #[error("missing subject parameter {parameter} (needed by {needed_by})")]
    MissingParameter {
        /// The parameter (`"body mass"`, `"right knee width"`, …).
        parameter: String,
        /// The method or segment that needs it.
        needed_by: String,
    },
    /// A subject parameter or option is out of its range.
    #[error("invalid {parameter} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter or option.
        parameter: String,
        /// Its value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// Arrays whose sizes disagree.
    #[error("{what}: expected {expected}, got {got}")]
    Shape {
        /// Which array.
        what: String,
        /// The expected size.
        expected: usize,
        /// The size found.
        got: usize,
    },
    /// A quantity computed over the trial has no frame to be computed from (e.g. the pelvis
    /// width when the two ASIS markers are never seen together).
    #[error("{what}: no frame has the markers it needs ({markers})")]
    NoUsableFrame {
        /// The quantity.
        what: String,
        /// The markers it needs.
        markers: String,
    },
    /// The laboratory-to-ICS rotation cannot be found.
    #[error("orientation: {reason}")]
    Orientation {
        /// Why.
        reason: String,
    },
    /// Static calibration failed for a segment.
    #[error("static calibration of the {segment}: {reason}")]
    Calibration {
        /// The segment.
        segment: &'static str,
        /// Why.
        reason: String,
    },
    /// The functional (SCoRE) joint centre could not be found.
    #[error("functional {joint} centre: {source}")]
    Functional {
        /// The joint (`"hip"`).
        joint: &'static str,
        /// The functional method's error.
        source: kid3d_rigid::functional::FunctionalError,
    },
    /// A C3D file could not be read.
    #[error("C3D file {path}: {message}")]
    C3d {
        /// The file.
        path: String,
        /// The reader's message (it names the offset or the parameter).
        message: String,
    },
    /// No bundled marker set has all its labels in the trial (the guess from the labels).
    #[error(
        "no bundled marker set matches the trial's labels: the closest, {closest:?}, has {found} \
         of its {needed} labels (missing: {missing}); give a marker set"
    )]
    NoMarkerSetMatches {
        /// The bundled set with the largest share of its labels present.
        closest: String,
        /// Its labels the trial has (both sides).
        found: usize,
        /// Its labels (both sides).
        needed: usize,
        /// Some of the labels missing, comma separated.
        missing: String,
    },
    /// The `Trial` could not be assembled.
    #[error("trial: {0}")]
    Trial(#[from] kid3d_natcoord::NatCoordError),
}
