//! The optimisation: per frame, Newton's method on the KKT system of
//!
//! ```text
//! min_Q ½ Σ_j w_j |r_j − N_j Q|²   subject to   Φᵏ(Q) = 0 (joints),  Φʳ(Q) = 0 (rigid bodies),
//! ```
//!
//! as the toolbox does (REFERENCE.md, defect 6: Newton, not Gauss–Newton). With
//! `X = [Q; λᵏ; λʳ]` (the toolbox's ordering: the segments distal to proximal, then the joint
//! multipliers joint by joint, then the six rigid-body multipliers of each segment),
//!
//! ```text
//! F(X) = [Kᵐᵀ W Φᵐ + Kᵀ λ; Φ],    ∂F/∂X = [[Kᵐᵀ W Kᵐ + Σ λ_k ∂²Φ_k, Kᵀ], [K, 0]],
//! X ← X − (∂F/∂X)⁻¹ F(X),
//! ```
//!
//! `K = [Kᵏ; Kʳ]`, `Φ = [Φᵏ; Φʳ]`, `Φᵐ = r − N Q`, `Kᵐ = −N`, starting from the input `Q` and
//! `λ = 0`. The marker term is quadratic, so this is the exact Newton step of the Lagrangian.
//!
//! The toolbox stops when `max_frames |F(X_{k−1})| ≤ 10e-12`, i.e. **after** the step taken
//! from the first iterate whose residual is below the tolerance, or after 20 steps
//! ([`StoppingRule::Toolbox`], the default). Frames are independent; each stops on its own
//! (frames that converged earlier would only move by rounding errors in the toolbox's
//! lock-step loop), and the toolbox's iteration count is the maximum over frames
//! ([`Report::iterations`](crate::Report::iterations)).
//!
//! The Newton step is the same whichever [`LinearSolver`] computes it: the default
//! ([`LinearSolver::Reduced`]) eliminates the rigid-body constraints exactly with their
//! rigid-motion null space and solves the small reduced system by block Cholesky (falling back
//! to a pivoted LU); [`LinearSolver::SparseLu`] factorises the full KKT matrix with faer's
//! sparse LU on its fixed pattern (column ordering computed once per model, reused for every
//! iteration and frame); [`LinearSolver::DenseLu`] is the plain dense LU of the full matrix.
//!
//! A frame that does not converge keeps its **initial `Q`** in the output and is flagged in
//! the report; no NaN is ever written.

use rayon::prelude::*;

use kid3d_natcoord::{NaturalCoordinates, Trial};

use crate::MboError;
use crate::full::{DenseWorkspace, SparseStructure, SparseWorkspace};
use crate::layout::{Layout, State, above};
use crate::model::{Model, validate_trial};
use crate::reduced::ReducedWorkspace;
use crate::report::{FrameReport, IterationRecord, Report, Termination};

/// When a frame's Newton iterations stop.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum StoppingRule {
    /// The toolbox's rule: the step from an iterate with `|F| ≤ tol` is still applied, then
    /// the iterations stop (one more factorisation, constraints satisfied to rounding error).
    #[default]
    Toolbox,
    /// Stop at the first iterate with `|F| ≤ tol` (one factorisation fewer; constraint
    /// violation ≤ `tol`).
    Residual,
}

/// How the Newton step is computed (the same step in exact arithmetic).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LinearSolver {
    /// Null-space elimination of the rigid-body constraints (basis: the rigid motions
    /// `(ω, t)` of each segment, a particular solution from `P⁻ᵀ`), then block Cholesky of the
    /// reduced Hessian and Cholesky of the Schur complement on the joint multipliers; a
    /// partially pivoted LU of the reduced KKT matrix when a block is not positive definite.
    #[default]
    Reduced,
    /// faer's sparse LU (simplicial, partial pivoting) of the full KKT matrix assembled on its
    /// fixed pattern; the COLAMD column ordering is computed once per solver.
    SparseLu,
    /// faer's dense LU with partial pivoting of the full KKT matrix.
    DenseLu,
}

/// Solver settings. The defaults are the toolbox's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Tolerance on the Euclidean norm of the KKT residual `F` (default `1e-11`, the
    /// toolbox's `10e-12`).
    pub tolerance: f64,
    /// Iteration cap (default 20).
    pub max_iterations: usize,
    /// Stopping rule (default [`StoppingRule::Toolbox`]).
    pub stopping: StoppingRule,
    /// Linear solver (default [`LinearSolver::Reduced`]).
    pub linear_solver: LinearSolver,
    /// Run frames in parallel with rayon (default `true`).
    pub parallel: bool,
    /// Start each frame from the previous frame's solution when it converged (default
    /// `false`: every frame starts from its input `Q`, as the toolbox). In parallel runs the
    /// frames are split into contiguous blocks and the first frame of a block starts cold.
    pub warm_start: bool,
    /// A pivot below `singular_tolerance · max |entry|` makes the KKT matrix singular
    /// (default `1e-12`).
    pub singular_tolerance: f64,
    /// The frame diverges when `|F|` exceeds `divergence_factor` times its initial value
    /// (default `1e8`).
    pub divergence_factor: f64,
    /// Keep the per-iteration values of every frame (default `false`).
    pub record_history: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            tolerance: 1e-11,
            max_iterations: 20,
            stopping: StoppingRule::Toolbox,
            linear_solver: LinearSolver::Reduced,
            parallel: true,
            warm_start: false,
            singular_tolerance: 1e-12,
            divergence_factor: 1e8,
            record_history: false,
        }
    }
}

impl Options {
    /// Sets [`Options::tolerance`].
    pub fn tolerance(mut self, t: f64) -> Self {
        self.tolerance = t;
        self
    }

    /// Sets [`Options::max_iterations`].
    pub fn max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }

    /// Sets [`Options::stopping`].
    pub fn stopping(mut self, s: StoppingRule) -> Self {
        self.stopping = s;
        self
    }

    /// Sets [`Options::linear_solver`].
    pub fn linear_solver(mut self, s: LinearSolver) -> Self {
        self.linear_solver = s;
        self
    }

    /// Sets [`Options::parallel`].
    pub fn parallel(mut self, p: bool) -> Self {
        self.parallel = p;
        self
    }

    /// Sets [`Options::warm_start`].
    pub fn warm_start(mut self, w: bool) -> Self {
        self.warm_start = w;
        self
    }

    /// Sets [`Options::record_history`].
    pub fn record_history(mut self, r: bool) -> Self {
        self.record_history = r;
        self
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`MboError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), MboError> {
        let bad = |name, reason: &str| {
            Err(MboError::InvalidParameter {
                name,
                reason: reason.to_string(),
            })
        };
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return bad("tolerance", "must be finite and > 0");
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be ≥ 1");
        }
        if !(self.singular_tolerance.is_finite() && self.singular_tolerance >= 0.0) {
            return bad("singular_tolerance", "must be finite and ≥ 0");
        }
        if !above(self.divergence_factor, 1.0) {
            return bad("divergence_factor", "must be > 1");
        }
        Ok(())
    }
}

enum LinearWorkspace {
    Reduced(Box<ReducedWorkspace>),
    Sparse(Box<SparseWorkspace>),
    Dense(Box<DenseWorkspace>),
}

/// Per-thread buffers: every allocation of the hot loop is made here, once.
pub struct Workspace {
    state: State,
    linear: LinearWorkspace,
}

impl Workspace {
    /// Buffers for `solver`.
    pub fn new(solver: &Solver) -> Self {
        let l = &solver.layout;
        let linear = match solver.options.linear_solver {
            LinearSolver::Reduced => LinearWorkspace::Reduced(Box::new(ReducedWorkspace::new(l))),
            LinearSolver::SparseLu => LinearWorkspace::Sparse(Box::new(SparseWorkspace::new(
                solver.sparse.as_ref().expect("sparse structure"),
            ))),
            LinearSolver::DenseLu => LinearWorkspace::Dense(Box::new(DenseWorkspace::new(l))),
        };
        Self {
            state: State::new(l),
            linear,
        }
    }
}

/// A model, solver settings, and the analysis done once for them (the KKT pattern and its
/// column ordering for [`LinearSolver::SparseLu`]).
#[derive(Debug, Clone)]
pub struct Solver {
    model: Model,
    options: Options,
    layout: Layout,
    sparse: Option<SparseStructure>,
}

/// The optimised trial and what happened.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The input trial with the chain's `Q` replaced by the optimum (the initial `Q` in the
    /// frames that did not converge).
    pub trial: Trial,
    /// Per-frame outcome.
    pub report: Report,
}

impl Solver {
    /// Prepares the solver.
    ///
    /// # Errors
    /// [`MboError::InvalidParameter`] for bad options.
    pub fn new(model: &Model, options: Options) -> Result<Self, MboError> {
        options.validate()?;
        let layout = Layout::new(model);
        let sparse = (options.linear_solver == LinearSolver::SparseLu)
            .then(|| SparseStructure::new(&layout));
        Ok(Self {
            model: model.clone(),
            options,
            layout,
            sparse,
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The options.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// Size of the full KKT system, `12 n_s + m_k + 6 n_s`.
    pub fn kkt_dimension(&self) -> usize {
        18 * self.layout.ns + self.layout.mk
    }

    /// Checks that `trial` fits the model.
    fn check_trial(&self, trial: &Trial) -> Result<usize, MboError> {
        let ns = self.layout.ns;
        if trial.segments.len() != ns + 1 {
            return Err(MboError::SegmentCount {
                expected: ns + 1,
                got: trial.segments.len(),
            });
        }
        for (i, s) in self.model.segments().iter().enumerate() {
            let got = trial.segments[i + 1].markers.n_markers;
            if got != s.markers.len() {
                return Err(MboError::MarkerCount {
                    segment: i + 1,
                    expected: s.markers.len(),
                    got,
                });
            }
        }
        validate_trial(trial, ns)
    }

    /// Optimises every frame of `trial` (which must have the model's segments and markers).
    ///
    /// # Errors
    /// [`MboError::SegmentCount`], [`MboError::MarkerCount`], [`MboError::ShapeMismatch`],
    /// [`MboError::NoFrames`]; [`MboError::NonFinite`] / [`MboError::DegenerateBasis`] for a
    /// bad initial `Q`, naming segment and frame. Non-convergence is not an error: see the
    /// [`Report`].
    pub fn solve(&self, trial: &Trial) -> Result<Solution, MboError> {
        let n = self.check_trial(trial)?;
        let ns = self.layout.ns;
        let blocks: Vec<(usize, usize)> = if self.options.parallel && n > 1 {
            let k = (rayon::current_num_threads() * 4).clamp(1, n);
            (0..k).map(|b| (b * n / k, (b + 1) * n / k)).collect()
        } else {
            vec![(0, n)]
        };
        let run = |&(a, b): &(usize, usize)| {
            let mut ws = Workspace::new(self);
            let mut q = Vec::with_capacity((b - a) * ns);
            let mut reports = Vec::with_capacity(b - a);
            let mut prev: Option<usize> = None;
            for f in a..b {
                let start = if self.options.warm_start { prev } else { None };
                let report = self.solve_frame_into(
                    &mut ws,
                    trial,
                    f,
                    start.map(|p| &q[p * ns..(p + 1) * ns]),
                );
                let converged = report.converged();
                if converged {
                    q.extend_from_slice(&ws.state.q);
                } else {
                    q.extend((1..=ns).map(|i| trial.segments[i].q[f]));
                }
                prev = if converged { Some(f - a) } else { None };
                reports.push(report);
            }
            (q, reports)
        };
        type Part = (Vec<NaturalCoordinates>, Vec<FrameReport>);
        let (mut out, parts): (Trial, Vec<Part>) = if blocks.len() > 1 {
            // The copy of the trial for the output overlaps with the optimisation.
            rayon::join(|| trial.clone(), || blocks.par_iter().map(run).collect())
        } else {
            (trial.clone(), blocks.iter().map(run).collect())
        };
        let mut frames = Vec::with_capacity(n);
        let mut f = 0;
        for (q, reports) in parts {
            for (k, r) in reports.into_iter().enumerate() {
                for i in 0..ns {
                    out.segments[i + 1].q[f] = q[k * ns + i];
                }
                frames.push(r);
                f += 1;
            }
        }
        Ok(Solution {
            trial: out,
            report: Report {
                model: self.model.name(),
                frames,
            },
        })
    }

    /// Optimises frame `frame` of `trial` with the buffers `ws`, starting from `start` (the
    /// chain's `Q`, distal to proximal, one per chain segment) or from the trial's `Q`; writes
    /// the optimum into `out` (the initial `Q` if the frame did not converge) and returns the
    /// report. No heap allocation (unless [`Options::record_history`] is set). `trial` must
    /// fit the model, as [`Solver::solve`] checks.
    ///
    /// # Panics
    /// If `trial` does not have the model's segments and markers, `frame` is out of range, or
    /// `start` / `out` do not have one entry per chain segment.
    pub fn solve_frame(
        &self,
        ws: &mut Workspace,
        trial: &Trial,
        frame: usize,
        start: Option<&[NaturalCoordinates]>,
        out: &mut [NaturalCoordinates],
    ) -> FrameReport {
        let r = self.solve_frame_into(ws, trial, frame, start);
        if r.converged() {
            out.copy_from_slice(&ws.state.q);
        } else {
            for (i, o) in out.iter_mut().enumerate() {
                *o = trial.segments[i + 1].q[frame];
            }
        }
        r
    }

    fn solve_frame_into(
        &self,
        ws: &mut Workspace,
        trial: &Trial,
        frame: usize,
        start: Option<&[NaturalCoordinates]>,
    ) -> FrameReport {
        let l = &self.layout;
        let o = &self.options;
        let st = &mut ws.state;
        st.load_markers(l, trial, frame);
        let missing = st.missing();
        let reset = |st: &mut State| {
            for i in 0..l.ns {
                st.q[i] = trial.segments[i + 1].q[frame];
            }
            st.lam_k.fill(0.0);
            st.lam_r.fill([0.0; 6]);
        };
        reset(st);
        if let Some(s) = start {
            st.q.copy_from_slice(s);
        }
        let mut history = Vec::new();
        let mut iterations = 0;
        let underdetermined = (0..l.ns).any(|i| st.present_per_segment[i] < l.needed[i]);
        let mut f0 = f64::NAN;
        let mut last_kkt;
        let mut stepped_last = false;
        let termination = if underdetermined {
            last_kkt = f64::NAN;
            Termination::Underdetermined
        } else {
            loop {
                let (rec, _) = st.evaluate(l);
                if o.record_history {
                    history.push(rec);
                }
                last_kkt = rec.kkt_norm;
                stepped_last = false;
                if !rec.kkt_norm.is_finite() {
                    break Termination::Diverged;
                }
                if iterations == 0 {
                    f0 = rec.kkt_norm;
                } else if rec.kkt_norm > o.divergence_factor * f0.max(f64::MIN_POSITIVE) {
                    break Termination::Diverged;
                }
                let converged = rec.kkt_norm <= o.tolerance;
                if converged && o.stopping == StoppingRule::Residual {
                    break Termination::Converged;
                }
                if iterations == o.max_iterations {
                    break if converged {
                        Termination::Converged
                    } else {
                        Termination::MaxIterations
                    };
                }
                let step = match &mut ws.linear {
                    LinearWorkspace::Reduced(r) => r.step(l, st, o.singular_tolerance),
                    LinearWorkspace::Sparse(s) => s.step(
                        l,
                        self.sparse.as_ref().expect("sparse structure"),
                        st,
                        o.singular_tolerance,
                    ),
                    LinearWorkspace::Dense(d) => d.step(l, st, o.singular_tolerance),
                };
                if step.is_err() {
                    break if missing > 0 {
                        Termination::Underdetermined
                    } else {
                        Termination::Singular
                    };
                }
                iterations += 1;
                stepped_last = true;
                if converged {
                    break Termination::Converged;
                }
            }
        };
        let mut termination = termination;
        let mut maxv;
        let mut rec;
        if termination == Termination::Converged {
            if stepped_last {
                let (r, m) = st.evaluate(l);
                if o.record_history {
                    history.push(r);
                }
                if !r.kkt_norm.is_finite() {
                    termination = Termination::Diverged;
                }
                last_kkt = r.kkt_norm;
                (rec, maxv) = (r, m);
            } else {
                (rec, maxv) = st.evaluate(l);
            }
        } else {
            (rec, maxv) = (IterationRecord::default(), 0.0);
        }
        if termination != Termination::Converged {
            reset(st);
            (rec, maxv) = st.evaluate(l);
            if !last_kkt.is_finite() && termination == Termination::Underdetermined {
                last_kkt = rec.kkt_norm;
            }
        }
        let used = l.n_markers() - missing;
        FrameReport {
            iterations,
            termination,
            marker_rms: (rec.phim2 / used.max(1) as f64).sqrt(),
            marker_sq_sum: rec.phim2,
            max_constraint_violation: maxv,
            kkt_residual: last_kkt,
            markers_used: used,
            markers_missing: missing,
            history,
        }
    }
}

/// Builds the model of `chain` from `trial` and optimises `trial` with the toolbox's
/// settings: `Multibody_Optimisation_NNN/SSS/UHS/UUS(Segment)`.
///
/// ```
/// use kid3d_mbo::{Chain, multibody_optimisation};
/// let trial = kid3d_synth::sss::sss_trial(20, 0.002, 7).trial;
/// let sol = multibody_optimisation(&trial, Chain::Sss).unwrap();
/// assert!(sol.report.all_converged());
/// assert!(sol.report.max_constraint_violation() < 1e-12);
/// ```
///
/// # Errors
/// As [`Model::from_trial`] and [`Solver::solve`].
pub fn multibody_optimisation(trial: &Trial, chain: crate::Chain) -> Result<Solution, MboError> {
    let model = Model::toolbox(trial, chain)?;
    Solver::new(&model, Options::default())?.solve(trial)
}
