//! Errors of the gait crate: each names the file, plate, event, cycle, side or option at
//! fault.
//!
//! Only what stops a whole trial is an error (the file cannot be read, no marker set fits,
//! no body mass, an option out of range). What concerns part of a trial (a plate without
//! contact, an event outside the trial, a cycle with missing markers, frames the
//! optimisation did not converge on) is reported in the result's summary, and the rest of
//! the trial is processed.

use thiserror::Error;

use kid3d_model::Side;

/// What stopped a trial, and where.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum GaitError {
    /// The C3D file cannot be read.
    #[error("{path}: {source}")]
    C3d {
        /// The file.
        path: String,
        /// The reader's error (naming the offset or parameter).
        source: kid3d_c3d::C3dError,
    },
    /// The marker model cannot build a side (a label missing, no body mass, degenerate
    /// markers …).
    #[error("{side} side: {source}")]
    Model {
        /// The side.
        side: Side,
        /// The model's error.
        source: kid3d_model::ModelError,
    },
    /// The marker set could not be found or guessed.
    #[error("marker set: {reason}")]
    MarkerSet {
        /// Why.
        reason: String,
    },
    /// An option is out of its range.
    #[error("invalid option {name} = {value}: {reason}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Why.
        reason: &'static str,
    },
    /// Series whose lengths disagree (e.g. a plate's load and the trial's frames).
    #[error("{what}: expected {expected} values, got {got}")]
    Shape {
        /// Which series.
        what: String,
        /// Expected length.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A cycle's start, end or foot off lies outside the series it is applied to, or the
    /// cycle is empty or reversed.
    #[error("cycle {start}..{end} (foot off {foot_off}): {reason}")]
    BadCycle {
        /// Start (frame index, may be fractional).
        start: f64,
        /// End.
        end: f64,
        /// Foot off.
        foot_off: f64,
        /// Why.
        reason: &'static str,
    },
    /// Nothing of the trial could be processed for this side (every frame lacks a
    /// segment, or the inverse dynamics failed on every run of frames).
    #[error("{side} side: {reason}")]
    Side {
        /// The side.
        side: Side,
        /// Why.
        reason: String,
    },
}

/// Results of the gait crate.
pub type Result<T> = std::result::Result<T, GaitError>;
