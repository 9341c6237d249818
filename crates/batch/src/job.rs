//! The seam between the batch and the work done on one trial: what a job is given
//! ([`TrialInput`]), what it gives back ([`TrialRows`] or a [`TrialFailure`]), and the
//! [`TrialJob`] trait. The batch knows nothing of biomechanics; the gait pipeline is one
//! job among others (tests use jobs of their own).

use std::fmt;
use std::path::PathBuf;

/// One motion trial to process, as the batch planned it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TrialInput {
    /// The C3D file.
    pub path: PathBuf,
    /// The static trial of the same subject and session, if one was found or given.
    pub static_path: Option<PathBuf>,
    /// The subject (manifest, else the file's `SUBJECTS:NAMES`, else the directory's name).
    pub subject: String,
    /// The session (manifest, else the name of the file's directory).
    pub session: String,
    /// The trial (the file's name without its extension).
    pub trial: String,
}

/// One quantity of one joint in one plane over one cycle, time-normalised: `values[i]` is
/// at `100 i / (n − 1)` % of the cycle, in the quantity's SI unit.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveRows {
    /// The joint (`"ankle"`, `"knee"`, `"hip"` …).
    pub joint: String,
    /// The quantity (`"angle"` rad, `"moment"` N m, `"force"` N, `"power"` W …).
    pub quantity: String,
    /// The plane (`"sagittal"`, `"frontal"`, `"transverse"`, or `"total"` for a power).
    pub plane: String,
    /// The normalised values (at least 2, all finite).
    pub values: Vec<f64>,
}

/// One gait cycle of one side, kept for the results.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleRows {
    /// `"right"` or `"left"`.
    pub side: String,
    /// The cycle's number within its side (0-based, the job's numbering, also for the cycles
    /// left out, so that numbers may skip).
    pub cycle: u32,
    /// The time (s) of the foot strike that starts it, from the trial's first frame.
    pub start: f64,
    /// Its duration (s).
    pub duration: f64,
    /// Its stance phase as a percentage of the cycle.
    pub stance_percent: f64,
    /// Walking speed over the cycle (m/s), where the job knows it.
    pub speed: Option<f64>,
    /// Whether the kinetic quantities (moments, forces, powers) are among the curves.
    pub kinetics: bool,
    /// Its curves.
    pub curves: Vec<CurveRows>,
}

/// A cycle (or a stretch between foot strikes) left out of the results, or out of the
/// kinetics only, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct LeftOutRow {
    /// `"right"` or `"left"`.
    pub side: String,
    /// The cycle's number when it is a cycle.
    pub cycle: Option<u32>,
    /// Whether only its kinetics are left out (its kinematics are among the results).
    pub kinetics_only: bool,
    /// Why, one sentence.
    pub reason: String,
}

/// What a job gives back for a trial that could be processed (parts of it may be left out).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrialRows {
    /// Frames of the trial.
    pub frames: usize,
    /// The cycles kept, with their curves.
    pub cycles: Vec<CycleRows>,
    /// What was left out, and why.
    pub left_out: Vec<LeftOutRow>,
    /// Anything else worth knowing, one sentence each.
    pub notes: Vec<String>,
}

/// Why a trial failed as a whole.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum FailureKind {
    /// The file cannot be read (missing, truncated, not a C3D file).
    Read,
    /// The static trial cannot be read or used.
    Static,
    /// Markers are missing or unusable (marker set, labels, body mass).
    Markers,
    /// The force plates cannot be used.
    Plates,
    /// No gait events or cycles.
    Events,
    /// A computation failed (optimisation, inverse dynamics).
    Computation,
    /// The job gave results the batch refuses (non-finite values, curves of unequal lengths).
    InvalidResult,
    /// The job panicked (caught; the batch went on).
    Panic,
    /// Anything else.
    Other,
}

impl FailureKind {
    /// Every kind.
    pub const ALL: [FailureKind; 9] = [
        FailureKind::Read,
        FailureKind::Static,
        FailureKind::Markers,
        FailureKind::Plates,
        FailureKind::Events,
        FailureKind::Computation,
        FailureKind::InvalidResult,
        FailureKind::Panic,
        FailureKind::Other,
    ];

    /// The name in the report table: `"read"`, `"static"`, `"markers"`, `"plates"`,
    /// `"events"`, `"computation"`, `"invalid result"`, `"panic"`, `"other"`.
    pub fn name(self) -> &'static str {
        match self {
            FailureKind::Read => "read",
            FailureKind::Static => "static",
            FailureKind::Markers => "markers",
            FailureKind::Plates => "plates",
            FailureKind::Events => "events",
            FailureKind::Computation => "computation",
            FailureKind::InvalidResult => "invalid result",
            FailureKind::Panic => "panic",
            FailureKind::Other => "other",
        }
    }

    /// The kind of a name given by [`FailureKind::name`].
    pub fn from_name(name: &str) -> Option<FailureKind> {
        FailureKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

impl fmt::Display for FailureKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A trial that failed as a whole: its kind and the error's text (naming what and where).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TrialFailure {
    /// The kind.
    pub kind: FailureKind,
    /// The error's text.
    pub message: String,
}

impl TrialFailure {
    /// A failure of `kind` with `message`.
    pub fn new(kind: FailureKind, message: impl Into<String>) -> Self {
        TrialFailure {
            kind,
            message: message.into(),
        }
    }
}

impl fmt::Display for TrialFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.kind, self.message)
    }
}

impl std::error::Error for TrialFailure {}

/// The work done on one trial. Called from several threads at once, one trial per call.
///
/// A closure `Fn(&TrialInput) -> Result<TrialRows, TrialFailure> + Sync` is a job (with an
/// empty [`TrialJob::config`]).
pub trait TrialJob: Sync {
    /// Processes one trial.
    ///
    /// # Errors
    /// A [`TrialFailure`] when the trial cannot be processed as a whole.
    fn run(&self, input: &TrialInput) -> Result<TrialRows, TrialFailure>;

    /// A text that changes whenever the job's settings change the results (e.g. its options
    /// printed): a rerun redoes the trials whose recorded config differs.
    fn config(&self) -> String {
        String::new()
    }
}

impl<F> TrialJob for F
where
    F: Fn(&TrialInput) -> Result<TrialRows, TrialFailure> + Sync,
{
    fn run(&self, input: &TrialInput) -> Result<TrialRows, TrialFailure> {
        self(input)
    }
}
