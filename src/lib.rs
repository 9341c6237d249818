//! kid3d — kinematics and inverse dynamics in 3D for human limbs.
//!
//! The facade: re-exports of the crates (C3D files in [`c3d`]), MAT-file input/output of the
//! toolbox's data format, and the `kid3d` command-line program.

/// Many trials at once (the `kid3d-batch` crate): discovery, static trials, parallel jobs,
/// long tables of cycles.
pub use kid3d_batch as batch;
/// C3D motion-capture files (the `kid3d-c3d` crate): reader, writer, force platforms.
pub use kid3d_c3d as c3d;
pub use kid3d_gait as gait;
pub use kid3d_invdyn as invdyn;
pub use kid3d_mbo as mbo;
pub use kid3d_model as model;
pub use kid3d_natcoord as natcoord;
pub use kid3d_rigid as rigid;

pub use kid3d_natcoord::{InertialParameters, Markers, NaturalCoordinates, Segment, Trial};

pub mod gait_batch;
pub mod mat;
pub mod synth;

/// The README's Rust example, run as a doctest (on the embedded trial).
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeExamples;
