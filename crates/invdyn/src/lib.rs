//! Inverse dynamics of a chain of segments (foot/hand to pelvis/thorax, from the ground or
//! wheel wrench up) by the four methods of R. Dumas' toolbox: vectors and Euler angles (VE),
//! homogeneous matrices (HM), wrenches and quaternions (WQ), generalized coordinates (GC);
//! Dumas, Nicol & Chèze 2007 (*J Biomech Eng* 129(5):786–90) compare them.
//!
//! ```
//! use kid3d_invdyn::{inverse_dynamics, Method, Options};
//! use kid3d_synth::chain::{ChainSpec, chain_trial};
//! // a trial with a known answer: a smooth 4-segment chain sampled at 1 kHz
//! let s = chain_trial(&ChainSpec::default(), 1000, 1000.0);
//! let options = Options::default().with_f(1000.0).with_fc(None);
//! let id = inverse_dynamics(&s.trial, Method::HM, &options).unwrap();
//! // the hip moment (joint 3) at mid-trial, against the exact Newton–Euler answer
//! let (got, exact) = (id.joints[3].moment[500], s.truth.joints[3].moment[500]);
//! assert!((got - exact).norm() < 1e-3 * exact.norm().max(1.0));
//! ```
//!
//! Segment and joint indices are 0-based: segment 0 = force plate / wheel, 1 = foot / hand,
//! ..., 4 = pelvis / thorax; joint 0 = the ground wrench at the centre of pressure, 1 =
//! ankle / wrist, 2 = knee / elbow, 3 = hip / shoulder. Units: m, kg, s, N, N m, rad.
//!
//! With the default [`Options`] the results are correct; with
//! `compat: Compat::Toolbox2016` they reproduce the July 2016 toolbox, defects included
//! (`REFERENCE.md`: 1, quaternions of WQ; 2, pseudo-inertia of GC; 3, Euler-angle rates of
//! VE; 9, the parallel-axis term of HM).
//!
//! * [`segment_kinematics`] — `Segment_Kinematics_*` ([`kinematics`]);
//! * [`dynamics()`] — the recursive `Dynamics_*` ([`mod@dynamics`]);
//! * [`inverse_dynamics`] — both, plus the JCS components ([`jcs`]);
//! * one module per method: [`ve`], [`hm`], [`wq`], [`gc`];
//! * trials with exact answers for tests: `kid3d_synth::chain` (a dev-dependency).
//!
//! The per-frame work runs four frames at a time: each kernel is written once on the lanes
//! of [`kid3d_simd`] and compiled three times, for AVX-512 (F and VL: the AVX operations
//! with 32 registers), for AVX (one 256-bit register a lane set) and for the baseline
//! target; [`Options::level`] says which may run (by default the best the processor has).
//! All use the same IEEE operations in the same order as the per-frame formulas the
//! modules document (no fused multiply-add), so the results are bitwise those of the
//! scalar definitions, whichever copy runs; the unit tests check each kernel against its
//! scalar definition on each level, and `tests/simd_levels.rs` the whole pipeline.
//!
//! The per-frame buffers of long trials are allocated once and reused by the `*_into`
//! functions; on Linux those of several MiB are backed by transparent huge pages where the
//! system allows it (`madvise`), which spares the address translations of the passes over
//! them.

mod common;
pub mod dynamics;
pub mod error;
pub mod gc;
pub mod hm;
pub mod jcs;
pub mod kinematics;
mod lanes;
pub mod options;
pub mod pipeline;
mod quat_series;
mod trig;
pub mod ve;
pub mod wq;

pub use dynamics::{JointWrench, check_inertial, dynamics, dynamics_into};
pub use error::InvDynError;
pub use jcs::Expression;
/// Which copies of the kernels may run ([`Options::level`]).
pub use kid3d_simd::Level;
pub use kinematics::{Kinematics, SegmentKinematics, segment_kinematics, segment_kinematics_into};
pub use options::{GcSolver, Method, Options};
pub use pipeline::{
    ForceMoment, InverseDynamics, RECYCLE_MAX_BYTES, inverse_dynamics, inverse_dynamics_into,
    release_recycled,
};
