//! The fixed layout of the problem (the model's joints, rigid-body targets and markers as the
//! KKT system orders them), the state of one frame evaluated at its iterate, and what the
//! linear solvers share: their error and the pivot test. A leaf below [`crate::solver`]
//! (which drives the iterations) and the linear solvers (`full`, `reduced`), which all read
//! it and none of which it reads.

use std::sync::Arc;

use nalgebra::{Matrix3, Matrix4, Vector3};

use kid3d_natcoord::{NaturalCoordinates, Trial};

use crate::constraints::{
    Vector12, basis_matrix, kron_mul, rigid_jacobian_transpose_mul, rigid_residual, rigid_targets,
    to_vector,
};
use crate::joint_model::{JointConstraint, JointHessian, JointPattern, interpolation_weights};
use crate::model::Model;
use crate::report::IterationRecord;

/// One joint with equations, as laid out in the KKT system.
#[derive(Debug, Clone)]
pub(crate) struct Slot {
    /// Chain index of the distal segment (`p = d + 1`).
    pub d: usize,
    /// Chain index of the proximal segment.
    pub p: usize,
    /// First row among the joint equations.
    pub offset: usize,
    /// Number of equations.
    pub m: usize,
    pub constraint: Arc<dyn JointConstraint>,
    pub pattern: JointPattern,
    pub has_pp: bool,
    pub has_pd: bool,
    pub has_dd: bool,
}

impl Slot {
    pub fn linear(&self) -> bool {
        !(self.has_pp || self.has_pd || self.has_dd)
    }
}

/// The fixed structure of the problem, derived from the model.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub ns: usize,
    pub mk: usize,
    pub slots: Vec<Slot>,
    pub targets: Vec<[f64; 6]>,
    /// Interpolation weights `c(n)` of every marker, segment by segment.
    pub coeffs: Vec<[f64; 4]>,
    pub weights: Vec<f64>,
    /// First marker of each segment in `coeffs` (length `ns + 1`).
    pub marker_start: Vec<usize>,
    /// Markers needed per segment (counting condition, see `MboError::TooFewMarkers`).
    pub needed: Vec<usize>,
}

impl Layout {
    pub(crate) fn new(model: &Model) -> Self {
        let ns = model.segments().len();
        let mut slots = Vec::new();
        let mut offset = 0;
        for (k, j) in model.joints().iter().enumerate() {
            if let Some(c) = &j.constraint {
                let m = c.n_equations();
                if m == 0 {
                    continue;
                }
                let pattern = c.pattern();
                let any = |h: &[u16; 12]| h.iter().any(|&x| x != 0);
                slots.push(Slot {
                    d: k,
                    p: k + 1,
                    offset,
                    m,
                    has_pp: any(&pattern.hessian_pp),
                    has_pd: any(&pattern.hessian_pd),
                    has_dd: any(&pattern.hessian_dd),
                    constraint: c.clone(),
                    pattern,
                });
                offset += m;
            }
        }
        let mut coeffs = Vec::new();
        let mut weights = Vec::new();
        let mut marker_start = vec![0];
        for s in model.segments() {
            coeffs.extend(s.markers.iter().map(interpolation_weights));
            weights.extend_from_slice(&s.weights);
            marker_start.push(coeffs.len());
        }
        let needed = (0..ns)
            .map(|i| {
                let c: usize = slots
                    .iter()
                    .filter(|s| s.d == i || s.p == i)
                    .map(|s| s.m)
                    .sum();
                6usize.saturating_sub(c).div_ceil(3)
            })
            .collect();
        Self {
            ns,
            mk: offset,
            slots,
            targets: model
                .segments()
                .iter()
                .map(|s| rigid_targets(&s.parameters))
                .collect(),
            coeffs,
            weights,
            marker_start,
            needed,
        }
    }

    pub fn n_markers(&self) -> usize {
        self.coeffs.len()
    }
}

/// The state of one frame and the quantities evaluated at it (shared by the linear solvers).
#[derive(Debug, Clone)]
pub(crate) struct State {
    pub q: Vec<NaturalCoordinates>,
    pub lam_k: Vec<f64>,
    pub lam_r: Vec<[f64; 6]>,
    /// Measured markers of the frame (NaN = missing), segment by segment.
    pub markers: Vec<Vector3<f64>>,
    pub present: Vec<bool>,
    pub present_per_segment: Vec<usize>,
    /// `C` and `b` of the marker term (module `constraints`).
    pub cmat: Vec<Matrix4<f64>>,
    pub bvec: Vec<Vector12>,
    // Evaluated at `q`:
    pub p: Vec<Matrix3<f64>>,
    pub phir: Vec<[f64; 6]>,
    /// Gradient of the objective, `(C ⊗ E) Q − b`.
    pub g: Vec<Vector12>,
    /// Gradient of the Lagrangian, `g + Kᵀλ`.
    pub gl: Vec<Vector12>,
    pub phik: Vec<f64>,
    pub jp: Vec<[f64; 12]>,
    pub jd: Vec<[f64; 12]>,
    /// λ-weighted joint Hessians (per slot; filled by the linear solvers).
    pub hess: Vec<JointHessian>,
}

impl State {
    /// A state with the layout's sizes (zero values: enough to record the KKT pattern).
    pub fn for_pattern(l: &Layout) -> Self {
        Self::new(l)
    }

    pub(crate) fn new(l: &Layout) -> Self {
        let ns = l.ns;
        Self {
            q: vec![NaturalCoordinates::from_array([0.0; 12]); ns],
            lam_k: vec![0.0; l.mk],
            lam_r: vec![[0.0; 6]; ns],
            markers: vec![Vector3::zeros(); l.n_markers()],
            present: vec![false; l.n_markers()],
            present_per_segment: vec![0; ns],
            cmat: vec![Matrix4::zeros(); ns],
            bvec: vec![Vector12::zeros(); ns],
            p: vec![Matrix3::zeros(); ns],
            phir: vec![[0.0; 6]; ns],
            g: vec![Vector12::zeros(); ns],
            gl: vec![Vector12::zeros(); ns],
            phik: vec![0.0; l.mk],
            jp: vec![[0.0; 12]; l.mk],
            jd: vec![[0.0; 12]; l.mk],
            hess: l.slots.iter().map(|_| JointHessian::zeros()).collect(),
        }
    }

    /// Loads the frame's markers and the marker term `C`, `b`.
    pub(crate) fn load_markers(&mut self, l: &Layout, trial: &Trial, frame: usize) {
        for i in 0..l.ns {
            let s = &trial.segments[i + 1].markers;
            let (a, b) = (l.marker_start[i], l.marker_start[i + 1]);
            let mut c = Matrix4::zeros();
            let mut bv = Vector12::zeros();
            let mut count = 0;
            for (j, r) in s.frame(frame).iter().enumerate() {
                let k = a + j;
                let ok = r.iter().all(|x| x.is_finite()) && l.weights[k] > 0.0;
                self.markers[k] = *r;
                self.present[k] = ok;
                if !ok {
                    continue;
                }
                count += 1;
                let (cw, w) = (&l.coeffs[k], l.weights[k]);
                for x in 0..4 {
                    for y in 0..4 {
                        c[(x, y)] += w * cw[x] * cw[y];
                    }
                    for t in 0..3 {
                        bv[3 * x + t] += w * cw[x] * r[t];
                    }
                }
            }
            debug_assert_eq!(b - a, s.n_markers);
            self.cmat[i] = c;
            self.bvec[i] = bv;
            self.present_per_segment[i] = count;
        }
    }

    pub fn missing(&self) -> usize {
        self.present.iter().filter(|p| !**p).count()
    }

    /// Evaluates the constraints, the marker residuals and the KKT residual at the current
    /// state, caching `P`, `Φʳ`, `g`, `Φᵏ` and the joint Jacobian.
    pub fn evaluate(&mut self, l: &Layout) -> (IterationRecord, f64) {
        let mut kkt2 = 0.0;
        let (mut phir2, mut phim2, mut maxv) = (0.0, 0.0, 0.0f64);
        for sl in &l.slots {
            let (qp, qd) = (&self.q[sl.p], &self.q[sl.d]);
            let r = sl.offset..sl.offset + sl.m;
            sl.constraint.residual(qp, qd, &mut self.phik[r.clone()]);
            sl.constraint
                .jacobian(qp, qd, &mut self.jp[r.clone()], &mut self.jd[r]);
        }
        let phik2: f64 = self.phik.iter().map(|x| x * x).sum();
        for x in &self.phik {
            maxv = maxv.max(x.abs());
        }
        kkt2 += phik2;
        for i in 0..l.ns {
            let q = &self.q[i];
            self.p[i] = basis_matrix(q);
            let phir = rigid_residual(q, &l.targets[i]);
            for x in &phir {
                phir2 += x * x;
                maxv = maxv.max(x.abs());
            }
            self.phir[i] = phir;
            let qv = to_vector(q);
            self.g[i] = kron_mul(&self.cmat[i], &qv) - self.bvec[i];
            for k in l.marker_start[i]..l.marker_start[i + 1] {
                if self.present[k] {
                    let c = &l.coeffs[k];
                    let model = q.u * c[0] + q.rp * c[1] + q.rd * c[2] + q.w * c[3];
                    phim2 += (self.markers[k] - model).norm_squared();
                }
            }
        }
        kkt2 += phir2;
        // Gradient of the Lagrangian.
        for i in 0..l.ns {
            self.gl[i] = self.g[i] + rigid_jacobian_transpose_mul(&self.p[i], &self.lam_r[i]);
        }
        for sl in &l.slots {
            for k in sl.offset..sl.offset + sl.m {
                let lam = self.lam_k[k];
                self.gl[sl.p] += Vector12::from(self.jp[k]) * lam;
                self.gl[sl.d] += Vector12::from(self.jd[k]) * lam;
            }
        }
        kkt2 += self.gl.iter().map(|g| g.norm_squared()).sum::<f64>();
        (
            IterationRecord {
                phik2,
                phir2,
                phim2,
                kkt_norm: kkt2.sqrt(),
            },
            maxv,
        )
    }
}

/// Why a Newton step could not be computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum StepError {
    Singular,
}

/// `x > t`, false for NaN (spelled out so that `!above(x, t)` reads "not safely above").
#[inline]
pub(crate) fn above(x: f64, t: f64) -> bool {
    x > t
}
