//! Errors of the inverse-dynamics crate.

use thiserror::Error;

use kid3d_natcoord::NatCoordError;

/// What went wrong, and where: segment and frame indices are 0-based (segment 0 = force
/// plate / wheel, 1 = foot / hand, ..., 4 = pelvis / thorax; MATLAB index = index + 1).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum InvDynError {
    /// An option is out of range (see [`crate::Options::validate`]).
    #[error("invalid option {name} = {value}: {reason}")]
    InvalidOption {
        /// The option (`"f"`, `"fc"`, `"gravity"`).
        name: &'static str,
        /// The value given (for `gravity`, the first non-finite component).
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// The trial has fewer frames than the computation needs.
    #[error("{got} frames are too few: at least {needed} are needed ({why})")]
    TooFewFrames {
        /// Frames given.
        got: usize,
        /// Frames needed.
        needed: usize,
        /// Why.
        why: &'static str,
    },
    /// The trial does not have the five segments (plate, and four body segments).
    #[error("expected at least {expected} segments, got {got}")]
    SegmentCount {
        /// Segments required.
        expected: usize,
        /// Segments present.
        got: usize,
    },
    /// A series does not have the trial's number of frames.
    #[error("{field}: expected {expected} frames, got {got}")]
    FrameCount {
        /// The offending series.
        field: String,
        /// The trial's frame count.
        expected: usize,
        /// The series' length.
        got: usize,
    },
    /// The natural coordinates of a body segment fail natcoord's check (NaN or infinity in
    /// `Q`, a degenerate basis): that error, whole (its [`source`](std::error::Error::source)),
    /// with its message.
    #[error("{source}")]
    Coordinates {
        /// natcoord's error, naming segment, frame and field or reason.
        #[from]
        source: NatCoordError,
    },
    /// A value the method reads besides a body segment's `Q` (the centre of pressure, `rP`
    /// of segment 0) is NaN or infinite.
    #[error("segment {segment}, frame {frame}: non-finite value in {field}")]
    NonFinite {
        /// Segment index.
        segment: usize,
        /// Frame index.
        frame: usize,
        /// The field (`"rP"`).
        field: &'static str,
    },
    /// The ground (or wheel) wrench is NaN or infinite at a frame. (A zero wrench, as in
    /// frames without contact, is valid.)
    #[error("frame {frame}: non-finite ground {field}")]
    NonFiniteWrench {
        /// Frame index.
        frame: usize,
        /// `"force"` or `"moment"`.
        field: &'static str,
    },
    /// The basis `(u, rP − rD, w)` of a segment is degenerate at a frame in a way natcoord's
    /// per-frame check accepts (the mean geometry of the GC model, a frame no orthonormal
    /// basis comes from).
    #[error("segment {segment}, frame {frame}: degenerate basis ({reason})")]
    DegenerateBasis {
        /// Segment index.
        segment: usize,
        /// Frame index.
        frame: usize,
        /// Which degeneracy.
        reason: &'static str,
    },
    /// A segment whose dynamics is computed has no inertial parameters.
    #[error("segment {segment}: no inertial parameters (mass, centre of mass, inertia)")]
    MissingInertia {
        /// Segment index.
        segment: usize,
    },
    /// A segment mass is not positive and finite.
    #[error("segment {segment}: mass {mass} kg is not positive and finite")]
    InvalidMass {
        /// Segment index.
        segment: usize,
        /// The mass given (kg).
        mass: f64,
    },
    /// A centre of mass or an inertia tensor is invalid: non-finite, not symmetric, or not
    /// positive definite.
    #[error("segment {segment}: invalid {field} ({reason})")]
    InvalidInertia {
        /// Segment index.
        segment: usize,
        /// `"centre of mass"` or `"inertia tensor"`.
        field: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// A per-frame linear system of the generalized-coordinates method is singular.
    #[error("segment {segment}, frame {frame}: singular {what}")]
    Singular {
        /// Segment index.
        segment: usize,
        /// Frame index.
        frame: usize,
        /// Which system.
        what: &'static str,
    },
    /// The JCS axes of a joint are degenerate at a frame (`e1` parallel to `e3`: the
    /// floating axis is undefined, gimbal lock of the joint angles).
    #[error("joint {joint}, frame {frame}: degenerate JCS axes (e1 parallel to e3)")]
    DegenerateJcs {
        /// Joint index (1 = ankle/wrist, 2 = knee/elbow, 3 = hip/shoulder).
        joint: usize,
        /// Frame index.
        frame: usize,
    },
    /// A derived series became non-finite (a degenerate input that passed the checks).
    #[error("segment {segment}: non-finite {what} at frame {frame}")]
    NonFiniteResult {
        /// Segment index.
        segment: usize,
        /// Frame index.
        frame: usize,
        /// Which quantity.
        what: &'static str,
    },
}
