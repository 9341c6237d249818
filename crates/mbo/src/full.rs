//! The Newton step on the full KKT matrix `[[H, Kᵀ], [K, 0]]` (the toolbox's `dFdX`, unknowns
//! `[Q; λᵏ; λʳ]`), with faer: sparse LU on the fixed pattern, or dense LU.
//!
//! The matrix is assembled by one routine ([`emit`]) that pushes its entries in an order that
//! does not depend on the values; recording that order once gives the compressed-column
//! pattern and, for each pushed entry, its slot — the numeric assembly of every later
//! iteration and frame is then a scatter into a value array of fixed layout.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor as dense_factor, solve as dense_solve};
use faer::sparse::linalg::colamd;
use faer::sparse::linalg::lu::simplicial::{self, SimplicialLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{ColMut, Conj, MatMut, MatRef, Par};

use crate::constraints::{RIGID_JACOBIAN_BLOCKS, from_vector, rigid_hessian_kernel, to_vector};
use crate::layout::{Layout, State, StepError, above};

/// Receives the KKT matrix entry by entry (duplicates add up).
trait Sink {
    fn push(&mut self, r: usize, c: usize, v: f64);
}

struct Recorder(Vec<(usize, usize)>);

impl Sink for Recorder {
    #[inline]
    fn push(&mut self, r: usize, c: usize, _v: f64) {
        self.0.push((r, c));
    }
}

struct Scatter<'a> {
    values: &'a mut [f64],
    slots: &'a [usize],
    k: usize,
}

impl Sink for Scatter<'_> {
    #[inline]
    fn push(&mut self, _r: usize, _c: usize, v: f64) {
        self.values[self.slots[self.k]] += v;
        self.k += 1;
    }
}

struct Dense<'a> {
    a: &'a mut [f64],
    n: usize,
}

impl Sink for Dense<'_> {
    #[inline]
    fn push(&mut self, r: usize, c: usize, v: f64) {
        self.a[c * self.n + r] += v;
    }
}

/// Fills the joint Hessians of the nonlinear slots at the current state.
fn joint_hessians(l: &Layout, st: &mut State) {
    for (si, sl) in l.slots.iter().enumerate() {
        if sl.linear() {
            continue;
        }
        let hs = &mut st.hess[si];
        hs.clear();
        sl.constraint.add_hessian(
            &st.q[sl.p],
            &st.q[sl.d],
            &st.lam_k[sl.offset..sl.offset + sl.m],
            hs,
        );
    }
}

/// Pushes every structural entry of `[[H, Kᵀ], [K, 0]]` at the evaluated state.
fn emit<S: Sink>(l: &Layout, st: &State, sink: &mut S) {
    let ns = l.ns;
    let kr0 = 12 * ns + l.mk;
    // H: marker term and rigid-body Hessian, (C + Λ) ⊗ E₃.
    for i in 0..ns {
        let a = st.cmat[i] + rigid_hessian_kernel(&st.lam_r[i]);
        for r in 0..4 {
            for c in 0..4 {
                for t in 0..3 {
                    sink.push(12 * i + 3 * r + t, 12 * i + 3 * c + t, a[(r, c)]);
                }
            }
        }
    }
    // H: joint Hessians.
    for (si, sl) in l.slots.iter().enumerate() {
        let hs = &st.hess[si];
        let pt = &sl.pattern;
        for r in 0..12 {
            for c in 0..12 {
                if pt.hessian_pp[r] >> c & 1 == 1 {
                    sink.push(12 * sl.p + r, 12 * sl.p + c, hs.pp[(r, c)]);
                }
                if pt.hessian_dd[r] >> c & 1 == 1 {
                    sink.push(12 * sl.d + r, 12 * sl.d + c, hs.dd[(r, c)]);
                }
                if pt.hessian_pd[r] >> c & 1 == 1 {
                    sink.push(12 * sl.p + r, 12 * sl.d + c, hs.pd[(r, c)]);
                    sink.push(12 * sl.d + c, 12 * sl.p + r, hs.pd[(r, c)]);
                }
            }
        }
    }
    // K and Kᵀ: joints.
    for sl in &l.slots {
        for (j, k) in (sl.offset..sl.offset + sl.m).enumerate() {
            let row = 12 * ns + k;
            let [mp, md] = sl.pattern.jacobian[j];
            for c in 0..12 {
                if mp >> c & 1 == 1 {
                    sink.push(row, 12 * sl.p + c, st.jp[k][c]);
                    sink.push(12 * sl.p + c, row, st.jp[k][c]);
                }
                if md >> c & 1 == 1 {
                    sink.push(row, 12 * sl.d + c, st.jd[k][c]);
                    sink.push(12 * sl.d + c, row, st.jd[k][c]);
                }
            }
        }
    }
    // K and Kᵀ: rigid bodies.
    for i in 0..ns {
        let q = &st.q[i];
        let vecs = [q.u, q.v(), q.w];
        for &(r, b, kind, f) in &RIGID_JACOBIAN_BLOCKS {
            let row = kr0 + 6 * i + r;
            for (t, x) in vecs[kind].iter().enumerate() {
                let v = f * x;
                sink.push(row, 12 * i + 3 * b + t, v);
                sink.push(12 * i + 3 * b + t, row, v);
            }
        }
    }
}

/// `−F = −[g + Kᵀλ; Φᵏ; Φʳ]` at the evaluated state.
fn minus_residual(l: &Layout, st: &State, out: &mut [f64]) {
    let ns = l.ns;
    for i in 0..ns {
        for c in 0..12 {
            out[12 * i + c] = -st.gl[i][c];
        }
    }
    for sl in &l.slots {
        for k in sl.offset..sl.offset + sl.m {
            out[12 * ns + k] = -st.phik[k];
        }
    }
    let kr0 = 12 * ns + l.mk;
    for i in 0..ns {
        for r in 0..6 {
            out[kr0 + 6 * i + r] = -st.phir[i][r];
        }
    }
}

/// `X ← X + dX`.
fn apply(l: &Layout, st: &mut State, dx: &[f64]) {
    let ns = l.ns;
    for i in 0..ns {
        let mut q = to_vector(&st.q[i]);
        for c in 0..12 {
            q[c] += dx[12 * i + c];
        }
        st.q[i] = from_vector(&q);
    }
    for k in 0..l.mk {
        st.lam_k[k] += dx[12 * ns + k];
    }
    let kr0 = 12 * ns + l.mk;
    for i in 0..ns {
        for r in 0..6 {
            st.lam_r[i][r] += dx[kr0 + 6 * i + r];
        }
    }
}

/// The pattern of the KKT matrix and its column ordering, computed once per solver.
#[derive(Debug, Clone)]
pub(crate) struct SparseStructure {
    n: usize,
    symbolic: SymbolicSparseColMat<usize>,
    /// Value slot of each pushed entry.
    slots: Vec<usize>,
    col_perm: Vec<usize>,
    col_perm_inv: Vec<usize>,
}

impl SparseStructure {
    pub fn new(l: &Layout) -> Self {
        let n = 18 * l.ns + l.mk;
        let mut st = State::for_pattern(l);
        joint_hessians(l, &mut st);
        let mut rec = Recorder(Vec::new());
        emit(l, &st, &mut rec);
        let mut entries: Vec<(usize, usize)> = rec.0.iter().map(|&(r, c)| (c, r)).collect();
        entries.sort_unstable();
        entries.dedup();
        let mut col_ptr = vec![0usize; n + 1];
        for &(c, _) in &entries {
            col_ptr[c + 1] += 1;
        }
        for c in 0..n {
            col_ptr[c + 1] += col_ptr[c];
        }
        let row_idx: Vec<usize> = entries.iter().map(|&(_, r)| r).collect();
        let slots = rec
            .0
            .iter()
            .map(|&(r, c)| entries.binary_search(&(c, r)).expect("recorded entry"))
            .collect();
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let mut col_perm = vec![0usize; n];
        let mut col_perm_inv = vec![0usize; n];
        let nnz = entries.len();
        let mut mem = MemBuffer::new(colamd::order_scratch::<usize>(n, n, nnz));
        colamd::order(
            &mut col_perm,
            &mut col_perm_inv,
            symbolic.as_ref(),
            colamd::Control::default(),
            MemStack::new(&mut mem),
        )
        .expect("COLAMD ordering");
        Self {
            n,
            symbolic,
            slots,
            col_perm,
            col_perm_inv,
        }
    }

    /// Structural non-zeros.
    pub fn nnz(&self) -> usize {
        self.symbolic.row_idx().len()
    }
}

/// Buffers of the sparse LU path.
pub(crate) struct SparseWorkspace {
    values: Vec<f64>,
    lu: SimplicialLu<usize, f64>,
    row_perm: Vec<usize>,
    row_perm_inv: Vec<usize>,
    mem: MemBuffer,
    rhs: Vec<f64>,
}

impl SparseWorkspace {
    pub fn new(s: &SparseStructure) -> Self {
        let n = s.n;
        let req = StackReq::any_of(&[
            simplicial::factorize_simplicial_numeric_lu_scratch::<usize, f64>(n, n),
            simplicial::solve_in_place_scratch::<usize, f64>(n, 1, Par::Seq),
        ]);
        Self {
            values: vec![0.0; s.nnz()],
            lu: SimplicialLu::new(),
            row_perm: vec![0; n],
            row_perm_inv: vec![0; n],
            mem: MemBuffer::new(req),
            rhs: vec![0.0; n],
        }
    }

    pub fn step(
        &mut self,
        l: &Layout,
        s: &SparseStructure,
        st: &mut State,
        tol: f64,
    ) -> Result<(), StepError> {
        joint_hessians(l, st);
        self.values.fill(0.0);
        emit(
            l,
            st,
            &mut Scatter {
                values: &mut self.values,
                slots: &s.slots,
                k: 0,
            },
        );
        let amax = self.values.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if !(amax.is_finite() && amax > 0.0) {
            return Err(StepError::Singular);
        }
        let a = SparseColMatRef::new(s.symbolic.as_ref(), &self.values);
        let col_perm = faer::perm::PermRef::new_checked(&s.col_perm, &s.col_perm_inv, s.n);
        simplicial::factorize_simplicial_numeric_lu(
            &mut self.row_perm,
            &mut self.row_perm_inv,
            &mut self.lu,
            a,
            col_perm,
            MemStack::new(&mut self.mem),
        )
        .map_err(|_| StepError::Singular)?;
        let u = self.lu.u_factor_unsorted();
        for j in 0..s.n {
            // The pivot is the last entry written in each column of U.
            let d = u.val_of_col(j).last().copied().unwrap_or(0.0);
            if !above(d.abs(), tol * amax) {
                return Err(StepError::Singular);
            }
        }
        minus_residual(l, st, &mut self.rhs);
        let row_perm = faer::perm::PermRef::new_checked(&self.row_perm, &self.row_perm_inv, s.n);
        self.lu.solve_in_place_with_conj(
            row_perm,
            col_perm,
            Conj::No,
            ColMut::from_slice_mut(&mut self.rhs).as_mat_mut(),
            Par::Seq,
            MemStack::new(&mut self.mem),
        );
        if self.rhs.iter().any(|x| !x.is_finite()) {
            return Err(StepError::Singular);
        }
        apply(l, st, &self.rhs);
        Ok(())
    }
}

/// Buffers of the dense LU path.
pub(crate) struct DenseWorkspace {
    n: usize,
    a: Vec<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    mem: MemBuffer,
    rhs: Vec<f64>,
}

impl DenseWorkspace {
    pub fn new(l: &Layout) -> Self {
        let n = 18 * l.ns + l.mk;
        let req = StackReq::any_of(&[
            dense_factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default()),
            dense_solve::solve_in_place_scratch::<usize, f64>(n, 1, Par::Seq),
        ]);
        Self {
            n,
            a: vec![0.0; n * n],
            perm: vec![0; n],
            perm_inv: vec![0; n],
            mem: MemBuffer::new(req),
            rhs: vec![0.0; n],
        }
    }

    pub fn step(&mut self, l: &Layout, st: &mut State, tol: f64) -> Result<(), StepError> {
        let n = self.n;
        joint_hessians(l, st);
        self.a.fill(0.0);
        emit(l, st, &mut Dense { a: &mut self.a, n });
        let amax = self.a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if !(amax.is_finite() && amax > 0.0) {
            return Err(StepError::Singular);
        }
        let (_, perm) = dense_factor::lu_in_place(
            MatMut::from_column_major_slice_mut(&mut self.a, n, n),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        for j in 0..n {
            if !above(self.a[j * n + j].abs(), tol * amax) {
                return Err(StepError::Singular);
            }
        }
        minus_residual(l, st, &mut self.rhs);
        let lu = MatRef::from_column_major_slice(&self.a, n, n);
        dense_solve::solve_in_place(
            lu,
            lu,
            perm,
            ColMut::from_slice_mut(&mut self.rhs).as_mat_mut(),
            Par::Seq,
            MemStack::new(&mut self.mem),
        );
        if self.rhs.iter().any(|x| !x.is_finite()) {
            return Err(StepError::Singular);
        }
        apply(l, st, &self.rhs);
        Ok(())
    }
}
