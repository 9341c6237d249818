//! Rigid-body tools for kid3d: skew matrices, non-orthogonal projection, homogeneous
//! matrices, quaternions, Euler angles, time-series filtering and differentiation, the
//! functional methods SCoRE and SARA, and rigid-body kinematics from landmarks (after
//! Sommer's `lm2kin3d`).
//!
//! Every function works on one frame with fixed-size nalgebra types; series are slices of
//! them. This crate depends on nothing else of kid3d.

pub mod euler;
pub mod functional;
pub mod homogeneous;
pub mod landmarks;
pub mod quaternion;
pub mod signal;
pub mod vector;

mod error;
pub use error::RigidError;

/// Which numbers to produce: the correct ones, or the July 2016 toolbox's, defects included
/// (see `REFERENCE.md` of the reference data), so that a migration can be checked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Compat {
    /// Correct results (the default).
    #[default]
    Correct,
    /// Reproduce the toolbox release of July 2016, defects included.
    Toolbox2016,
}
