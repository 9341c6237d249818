//! Multibody kinematic optimisation in natural coordinates: the toolbox's
//! `Multibody_Optimisation_NNN/SSS/UHS/UUS` (Duprey, Chèze & Dumas 2010, J Biomech
//! 43:2858–2862).
//!
//! Per frame, the segments' natural coordinates `Q = [u, rP, rD, w]` minimise the sum of
//! squared distances between measured and model markers subject to the rigid-body
//! constraints of every segment and the kinematic constraints of the joints (spherical,
//! universal, hinge or none), by Newton's method on the KKT system, exactly as the toolbox
//! (tolerance `1e-11` on the KKT residual, at most 20 iterations, model geometry from the mean
//! over frames of the input `Q`).
//!
//! ```
//! use kid3d_mbo::{Chain, LinearSolver, Model, Options, Solver};
//! use kid3d_synth::sss::sss_trial;
//!
//! let trial = sss_trial(50, 0.003, 1).trial; // 50 frames, 3 mm of marker noise
//! let model = Model::toolbox(&trial, Chain::Sss).unwrap();
//! let solver = Solver::new(&model, Options::default()).unwrap();
//! let solution = solver.solve(&trial).unwrap();
//! assert!(solution.report.all_converged());
//! // the joints hold to rounding error in the optimised trial
//! let q = &solution.trial.segments;
//! approx::assert_relative_eq!(q[2].q[7].rd, q[1].q[7].rp, epsilon = 1e-12);
//!
//! // The same Newton iterates with faer's sparse LU on the full KKT matrix:
//! let sparse = Solver::new(&model, Options::default().linear_solver(LinearSolver::SparseLu)).unwrap();
//! let s2 = sparse.solve(&trial).unwrap();
//! assert_eq!(s2.report.iterations(), solution.report.iterations());
//! ```
//!
//! * [`model`]: the chain's constant geometry and joint constraints from a trial;
//! * [`joint_model`]: the joint models ([`JointConstraint`] is the extension point);
//! * [`constraints`]: rigid-body constraints, marker term, rigid-motion null space;
//! * [`solver`]: options, the Newton iterations, the parallel driver;
//! * [`report`]: per-frame outcome (a failed frame keeps its initial `Q`, never NaN);
//! * [`error`]: bad input.
//!
//! Trials for tests, examples and benchmarks: `kid3d_synth::sss` (a dev-dependency).
//!
//! # Differences from the toolbox, all opt-in or invisible on its data
//!
//! * Frames are solved independently (in parallel by default) and each stops on its own; the
//!   toolbox iterates all frames in lock step until the worst one converges. The returned `Q`
//!   agree to rounding error (≤ 4e-14 on the reference data) and
//!   [`Report::iterations`] is the toolbox's count.
//! * A frame that does not converge is reported and keeps its input `Q` (the toolbox returns
//!   whatever the last iterate is, NaN included: NNN on the wheelchair data).
//! * Missing (NaN) markers are left out of a frame's objective and of the model's mean
//!   marker coordinates; markers can be weighted ([`Model::set_marker_weights`]).
//!
//! # Linear solver
//!
//! The KKT matrix has `18 n_s + m_k` rows (81 for SSS). Its sparse LU (faer, ordering reused)
//! is about 10× slower than the default [`LinearSolver::Reduced`], which eliminates the
//! rigid-body constraints with their rigid-motion basis and factorises 6 × 6 blocks and the
//! Schur complement on the joint multipliers; the dense LU is about 15× slower. All three
//! give the same iterates (tested); `benches/mbo.rs` measures them.

pub mod constraints;
pub mod error;
mod full;
pub mod joint_model;
mod layout;
pub mod model;
mod reduced;
pub mod report;
pub mod solver;

pub use error::MboError;
pub use joint_model::{
    Axis, AxisPair, JointCentre, JointConstraint, JointHessian, JointModel, JointPattern,
};
pub use model::{Chain, Model, ModelJoint, SegmentModel};
pub use report::{FrameReport, IterationRecord, Report, Termination};
pub use solver::{
    LinearSolver, Options, Solution, Solver, StoppingRule, Workspace, multibody_optimisation,
};
