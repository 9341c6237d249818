//! The Newton step by null-space elimination of the rigid-body constraints.
//!
//! The Newton step `(dQ, λ⁺)` solves the equality-constrained QP
//! `min ½ dQᵀ H dQ + gᵀ dQ` s.t. `Kʳ dQ = −Φʳ`, `Kᵏ dQ = −Φᵏ` (`g = Kᵐᵀ W Φᵐ`, `H` the Hessian
//! of the Lagrangian). Per segment, `dQ_i = dQᵖ_i + Z_i y_i` with
//!
//! * `dQᵖ_i`: `δP = −½ P⁻ᵀ (PᵀP − G₀)` (then `Kʳ dQᵖ = −Φʳ` exactly), `drP = 0`;
//! * `Z_i`: the rigid motions `y = (ω, t)` ([`crate::constraints::nullspace`]),
//!
//! leaving the reduced KKT system `[[Zᵀ H Z, Jᵀ], [J, 0]] [y; λᵏ⁺] = [−Zᵀ(g + H dQᵖ); −Φᵏ − Kᵏ dQᵖ]`,
//! `J = Kᵏ Z`, of size `6 n_s + m_k`. `ZᵀHZ` is block tridiagonal (block diagonal when the
//! joint equations are linear): it is factorised by block Cholesky, the joint multipliers
//! come from the Cholesky factor of the Schur complement `J (ZᵀHZ)⁻¹ Jᵀ`; when a pivot is
//! not safely positive (a segment with 2 markers, an indefinite Lagrangian Hessian) the
//! reduced KKT matrix is solved by LU with partial pivoting instead. The rigid-body
//! multipliers follow from `Kʳᵀ λʳ⁺ = −g − H dQ − Kᵏᵀ λᵏ⁺`
//! ([`crate::constraints::rigid_multipliers`]). The step equals the toolbox's full KKT step in
//! exact arithmetic.

use nalgebra::{Matrix3, Matrix4, Matrix6, Vector6};

use crate::constraints::{
    Vector12, from_vector, kron_mul, nullspace_mul, nullspace_tmul, reduced_kron,
    rigid_hessian_kernel, rigid_multipliers, to_vector,
};
use crate::layout::{Layout, State, StepError, above};

/// Cholesky pivots below this fraction of the block's largest diagonal entry send the step
/// to the pivoted LU.
const CHOLESKY_REL_TOL: f64 = 1e-8;

/// Largest number of joint equations handled by the Schur-complement path (more: pivoted LU).
const MAX_SCHUR: usize = 16;

/// Buffers of the reduced solver.
#[derive(Debug, Clone)]
pub(crate) struct ReducedWorkspace {
    pinv: Vec<Matrix3<f64>>,
    dqp: Vec<Vector12>,
    a: Vec<Matrix4<f64>>,
    h: Vec<Vector12>,
    hr: Vec<Matrix6<f64>>,
    /// Block `(d + 1, d)` of `ZᵀHZ` for joint slots with a `pd` Hessian.
    hoff: Vec<Matrix6<f64>>,
    coupled: Vec<bool>,
    gr: Vec<Vector6<f64>>,
    jr_p: Vec<Vector6<f64>>,
    jr_d: Vec<Vector6<f64>>,
    ck: Vec<f64>,
    /// Inverses of the diagonal blocks of the block Cholesky factor.
    l: Vec<Matrix6<f64>>,
    lsub: Vec<Matrix6<f64>>,
    /// `W = L⁻¹ Jᵀ`, column `k` block `i` at `k * ns + i`.
    w: Vec<Vector6<f64>>,
    wrange: Vec<(usize, usize)>,
    z: Vec<Vector6<f64>>,
    y: Vec<Vector6<f64>>,
    s: Box<[f64; MAX_SCHUR * MAX_SCHUR]>,
    /// Joint equations whose `W` column is non-zero on each segment block.
    cover: Vec<Vec<usize>>,
    srhs: Vec<f64>,
    lam: Vec<f64>,
    dense: Vec<f64>,
    drhs: Vec<f64>,
    perm: Vec<usize>,
    dq: Vec<Vector12>,
    hdq: Vec<Vector12>,
}

impl ReducedWorkspace {
    pub fn new(l: &Layout) -> Self {
        let (ns, mk) = (l.ns, l.mk);
        let nr = 6 * ns + mk;
        // Joints with a `pd` Hessian couple their two segments in ZᵀHZ; W columns then fill in
        // towards the proximal end of the chain.
        let mut coupled = vec![false; ns.saturating_sub(1)];
        for sl in &l.slots {
            if sl.has_pd {
                coupled[sl.d] = true;
            }
        }
        let mut wrange = vec![(0, 0); mk];
        let mut cover = vec![Vec::new(); ns];
        for sl in &l.slots {
            let mut end = sl.p + 1;
            while end < ns && coupled[end - 1] {
                end += 1;
            }
            wrange[sl.offset..sl.offset + sl.m].fill((sl.d, end));
            for c in &mut cover[sl.d..end] {
                c.extend(sl.offset..sl.offset + sl.m);
            }
        }
        Self {
            pinv: vec![Matrix3::zeros(); ns],
            dqp: vec![Vector12::zeros(); ns],
            a: vec![Matrix4::zeros(); ns],
            h: vec![Vector12::zeros(); ns],
            hr: vec![Matrix6::zeros(); ns],
            hoff: vec![Matrix6::zeros(); ns.saturating_sub(1)],
            coupled,
            gr: vec![Vector6::zeros(); ns],
            jr_p: vec![Vector6::zeros(); mk],
            jr_d: vec![Vector6::zeros(); mk],
            ck: vec![0.0; mk],
            l: vec![Matrix6::zeros(); ns],
            lsub: vec![Matrix6::zeros(); ns.saturating_sub(1)],
            w: vec![Vector6::zeros(); mk * ns],
            wrange,
            z: vec![Vector6::zeros(); ns],
            y: vec![Vector6::zeros(); ns],
            s: Box::new([0.0; MAX_SCHUR * MAX_SCHUR]),
            cover,
            srhs: vec![0.0; mk],
            lam: vec![0.0; mk],
            dense: vec![0.0; nr * nr],
            drhs: vec![0.0; nr],
            perm: vec![0; nr],
            dq: vec![Vector12::zeros(); ns],
            hdq: vec![Vector12::zeros(); ns],
        }
    }

    /// Computes the Newton step at the evaluated state `st` and applies it (`Q`, `λᵏ`, `λʳ`).
    pub fn step(&mut self, l: &Layout, st: &mut State, singular_tol: f64) -> Result<(), StepError> {
        let ns = l.ns;
        // Segments: P⁻¹, particular solution, reduced Hessian and gradient terms.
        for i in 0..ns {
            let p = &st.p[i];
            self.pinv[i] = inverse3(p).ok_or(StepError::Singular)?;
            let f = &st.phir[i];
            let e = Matrix3::new(f[0], f[1], f[2], f[1], f[3], f[4], f[2], f[4], f[5]);
            let dp = self.pinv[i].transpose() * e * -0.5;
            let mut x = Vector12::zeros();
            for t in 0..3 {
                x[t] = dp[(t, 0)];
                x[6 + t] = -dp[(t, 1)];
                x[9 + t] = dp[(t, 2)];
            }
            self.dqp[i] = x;
            self.a[i] = st.cmat[i] + rigid_hessian_kernel(&st.lam_r[i]);
            self.h[i] = kron_mul(&self.a[i], &x) + st.g[i];
            let q = &st.q[i];
            self.hr[i] = reduced_kron(&q.u, &q.v(), &q.w, &self.a[i]);
        }
        // Joints: reduced Jacobian rows, right-hand sides, Hessian terms.
        for sl in &l.slots {
            let (qp, qd) = (&st.q[sl.p], &st.q[sl.d]);
            let (up, vp, wp) = (qp.u, qp.v(), qp.w);
            let (ud, vd, wd) = (qd.u, qd.v(), qd.w);
            for k in sl.offset..sl.offset + sl.m {
                let jp = Vector12::from(st.jp[k]);
                let jd = Vector12::from(st.jd[k]);
                self.jr_p[k] = nullspace_tmul(&up, &vp, &wp, &jp);
                self.jr_d[k] = nullspace_tmul(&ud, &vd, &wd, &jd);
                self.ck[k] = -st.phik[k] - jp.dot(&self.dqp[sl.p]) - jd.dot(&self.dqp[sl.d]);
            }
            if sl.linear() {
                continue;
            }
            let lam = &st.lam_k[sl.offset..sl.offset + sl.m];
            let c = &sl.constraint;
            let (mut hp, mut hd) = (self.h[sl.p], self.h[sl.d]);
            c.add_hessian_product(
                qp,
                qd,
                lam,
                &self.dqp[sl.p],
                &self.dqp[sl.d],
                &mut hp,
                &mut hd,
            );
            (self.h[sl.p], self.h[sl.d]) = (hp, hd);
            let (mut rp, mut rd) = (self.hr[sl.p], self.hr[sl.d]);
            self.hoff[sl.d] = Matrix6::zeros();
            c.add_reduced_hessian(qp, qd, lam, &mut rp, &mut self.hoff[sl.d], &mut rd);
            (self.hr[sl.p], self.hr[sl.d]) = (rp, rd);
        }
        for i in 0..ns {
            let q = &st.q[i];
            self.gr[i] = nullspace_tmul(&q.u, &q.v(), &q.w, &self.h[i]);
        }
        if !self.solve_cholesky(l) {
            self.solve_lu(l, singular_tol)?;
        }
        // Recover dQ, then λʳ⁺ from Kʳᵀ λʳ⁺ = −g − H dQ − Kᵏᵀ λᵏ⁺ (all at the old Q).
        for i in 0..ns {
            let q = &st.q[i];
            self.dq[i] = self.dqp[i] + nullspace_mul(&q.u, &q.v(), &q.w, &self.y[i]);
            self.hdq[i] = kron_mul(&self.a[i], &self.dq[i]);
        }
        for sl in &l.slots {
            if sl.linear() {
                continue;
            }
            let lam = &st.lam_k[sl.offset..sl.offset + sl.m];
            let (mut hp, mut hd) = (self.hdq[sl.p], self.hdq[sl.d]);
            sl.constraint.add_hessian_product(
                &st.q[sl.p],
                &st.q[sl.d],
                lam,
                &self.dq[sl.p],
                &self.dq[sl.d],
                &mut hp,
                &mut hd,
            );
            (self.hdq[sl.p], self.hdq[sl.d]) = (hp, hd);
        }
        for i in 0..ns {
            self.hdq[i] = -(st.g[i] + self.hdq[i]);
        }
        for sl in &l.slots {
            for k in sl.offset..sl.offset + sl.m {
                let lam = self.lam[k];
                self.hdq[sl.p] -= Vector12::from(st.jp[k]) * lam;
                self.hdq[sl.d] -= Vector12::from(st.jd[k]) * lam;
            }
        }
        for i in 0..ns {
            st.lam_r[i] = rigid_multipliers(&self.pinv[i], &self.hdq[i]);
            st.q[i] = from_vector(&(to_vector(&st.q[i]) + self.dq[i]));
        }
        st.lam_k.copy_from_slice(&self.lam);
        Ok(())
    }

    /// Block Cholesky of `ZᵀHZ` and Cholesky of the Schur complement; `false` when a pivot is
    /// not safely positive.
    fn solve_cholesky(&mut self, l: &Layout) -> bool {
        let (ns, mk) = (l.ns, l.mk);
        for i in 0..ns {
            let mut d = self.hr[i];
            if i > 0 && self.coupled[i - 1] {
                // lsub = hoff · L⁻ᵀ
                let x = self.hoff[i - 1] * self.l[i - 1].transpose();
                d -= x * x.transpose();
                self.lsub[i - 1] = x;
            }
            match chol6_inv(&d) {
                Some(f) => self.l[i] = f,
                None => return false,
            }
        }
        // z = L⁻¹(−g_r)
        for i in 0..ns {
            let mut r = -self.gr[i];
            if i > 0 && self.coupled[i - 1] {
                r -= self.lsub[i - 1] * self.z[i - 1];
            }
            self.z[i] = self.l[i] * r;
        }
        // W = L⁻¹ Jᵀ, one column per joint equation, non-zero on the blocks `wrange`.
        for sl in &l.slots {
            for k in sl.offset..sl.offset + sl.m {
                let col = &mut self.w[k * ns..(k + 1) * ns];
                col[sl.d] = self.l[sl.d] * self.jr_d[k];
                let mut r = self.jr_p[k];
                if self.coupled[sl.d] {
                    r -= self.lsub[sl.d] * col[sl.d];
                }
                col[sl.p] = self.l[sl.p] * r;
                for i in sl.p + 1..self.wrange[k].1 {
                    let r = -(self.lsub[i - 1] * col[i - 1]);
                    col[i] = self.l[i] * r;
                }
            }
        }
        if mk > 0 {
            if mk > MAX_SCHUR {
                return false;
            }
            // S = WᵀW (summed segment by segment over the rows covering it), rhs = Wᵀz − c.
            let sm = &mut self.s;
            for a in 0..mk {
                sm[a * MAX_SCHUR..a * MAX_SCHUR + mk].fill(0.0);
            }
            for i in 0..ns {
                let rows = &self.cover[i];
                for (ai, &a) in rows.iter().enumerate() {
                    let wa = &self.w[a * ns + i];
                    for &b in &rows[..=ai] {
                        let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
                        sm[hi * MAX_SCHUR + lo] += wa.dot(&self.w[b * ns + i]);
                    }
                }
            }
            for a in 0..mk {
                let (a0, a1) = self.wrange[a];
                let mut r = -self.ck[a];
                for i in a0..a1 {
                    r += self.w[a * ns + i].dot(&self.z[i]);
                }
                self.srhs[a] = r;
            }
            self.lam.copy_from_slice(&self.srhs);
            if !chol_solve(sm, mk, &mut self.lam) {
                return false;
            }
            for k in 0..mk {
                let (a0, a1) = self.wrange[k];
                let lam = self.lam[k];
                for i in a0..a1 {
                    let wk = self.w[k * ns + i];
                    self.z[i] -= wk * lam;
                }
            }
        }
        // y = L⁻ᵀ (z − W λ)
        for i in (0..ns).rev() {
            let mut r = self.z[i];
            if i + 1 < ns && self.coupled[i] {
                r -= self.lsub[i].transpose() * self.y[i + 1];
            }
            self.y[i] = self.l[i].tr_mul(&r);
        }
        true
    }

    /// LU with partial pivoting of the reduced KKT matrix.
    fn solve_lu(&mut self, l: &Layout, singular_tol: f64) -> Result<(), StepError> {
        let (ns, mk) = (l.ns, l.mk);
        let n = 6 * ns + mk;
        let a = &mut self.dense;
        a.fill(0.0);
        let mut put = |r: usize, c: usize, v: f64| a[c * n + r] += v;
        for i in 0..ns {
            for r in 0..6 {
                for c in 0..6 {
                    put(6 * i + r, 6 * i + c, self.hr[i][(r, c)]);
                }
            }
            if i + 1 < ns && self.coupled[i] {
                for r in 0..6 {
                    for c in 0..6 {
                        let v = self.hoff[i][(r, c)];
                        put(6 * (i + 1) + r, 6 * i + c, v);
                        put(6 * i + c, 6 * (i + 1) + r, v);
                    }
                }
            }
        }
        for sl in &l.slots {
            for k in sl.offset..sl.offset + sl.m {
                let row = 6 * ns + k;
                for c in 0..6 {
                    put(row, 6 * sl.d + c, self.jr_d[k][c]);
                    put(6 * sl.d + c, row, self.jr_d[k][c]);
                    put(row, 6 * sl.p + c, self.jr_p[k][c]);
                    put(6 * sl.p + c, row, self.jr_p[k][c]);
                }
            }
        }
        for i in 0..ns {
            for r in 0..6 {
                self.drhs[6 * i + r] = -self.gr[i][r];
            }
        }
        self.drhs[6 * ns..].copy_from_slice(&self.ck);
        lu_solve(
            &mut self.dense,
            n,
            &mut self.perm,
            &mut self.drhs,
            singular_tol,
        )?;
        for i in 0..ns {
            self.y[i] = Vector6::from_column_slice(&self.drhs[6 * i..6 * i + 6]);
        }
        self.lam.copy_from_slice(&self.drhs[6 * ns..]);
        Ok(())
    }
}

/// `P⁻¹` by the adjugate, `None` when `|det P| ≤ 1e-14 |u| |v| |w|`.
fn inverse3(p: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let (c0, c1, c2) = (p.column(0), p.column(1), p.column(2));
    let x = c1.cross(&c2);
    let det = c0.dot(&x);
    let scale = c0.norm() * c1.norm() * c2.norm();
    if !above(det.abs(), 1e-14 * scale) {
        return None;
    }
    let y = c2.cross(&c0);
    let z = c0.cross(&c1);
    Some(Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]) / det)
}

/// The inverse `L⁻¹` of the lower Cholesky factor of a 6 × 6 symmetric matrix, `None` when a
/// pivot is not above [`CHOLESKY_REL_TOL`] times the largest diagonal entry.
#[allow(clippy::needless_range_loop)]
fn chol6_inv(a: &Matrix6<f64>) -> Option<Matrix6<f64>> {
    let scale = (0..6).map(|i| a[(i, i)]).fold(0.0, f64::max);
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let mut l = [[0.0f64; 6]; 6];
    let mut inv_d = [0.0f64; 6];
    for j in 0..6 {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if !above(d, CHOLESKY_REL_TOL * scale) {
            return None;
        }
        let dj = d.sqrt();
        l[j][j] = dj;
        inv_d[j] = 1.0 / dj;
        for i in j + 1..6 {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv_d[j];
        }
    }
    let mut m = Matrix6::zeros();
    for j in 0..6 {
        m[(j, j)] = inv_d[j];
        for i in j + 1..6 {
            let mut s = 0.0;
            for k in j..i {
                s += l[i][k] * m[(k, j)];
            }
            m[(i, j)] = -s * inv_d[i];
        }
    }
    Some(m)
}

/// Cholesky factorisation and solve of the leading `N × N` block of the row-major matrix `a`
/// (stride [`MAX_SCHUR`]) with right-hand side `b` (overwritten by the solution); `false` when
/// a pivot is not above [`CHOLESKY_REL_TOL`] times the largest diagonal entry. `N` is a
/// constant so that the loops unroll.
#[allow(clippy::needless_range_loop)]
fn chol_solve_n<const N: usize>(a: &[f64; MAX_SCHUR * MAX_SCHUR], b: &mut [f64]) -> bool {
    let mut l = [[0.0f64; N]; N];
    let mut scale = 0.0f64;
    for i in 0..N {
        l[i].copy_from_slice(&a[i * MAX_SCHUR..i * MAX_SCHUR + N]);
        scale = scale.max(l[i][i]);
    }
    if !(scale > 0.0 && scale.is_finite()) {
        return false;
    }
    let mut inv = [0.0f64; N];
    for j in 0..N {
        let mut d = l[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if !above(d, CHOLESKY_REL_TOL * scale) {
            return false;
        }
        inv[j] = 1.0 / d.sqrt();
        for i in j + 1..N {
            let mut s = l[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv[j];
        }
    }
    let b: &mut [f64; N] = (&mut b[..N]).try_into().expect("length N");
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * b[k];
        }
        b[i] = s * inv[i];
    }
    for i in (0..N).rev() {
        let mut s = b[i];
        for k in i + 1..N {
            s -= l[k][i] * b[k];
        }
        b[i] = s * inv[i];
    }
    true
}

/// [`chol_solve_n`] for `n ≤ MAX_SCHUR` equations.
fn chol_solve(a: &[f64; MAX_SCHUR * MAX_SCHUR], n: usize, b: &mut [f64]) -> bool {
    macro_rules! dispatch {
        ($($n:literal)*) => {
            match n {
                $($n => chol_solve_n::<$n>(a, b),)*
                _ => false,
            }
        };
    }
    dispatch!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
}

/// Solves `A x = b` in place by LU with partial pivoting (`A` column-major `n × n`,
/// overwritten); a pivot `≤ tol · max |A|` is singular.
pub(crate) fn lu_solve(
    a: &mut [f64],
    n: usize,
    perm: &mut [usize],
    b: &mut [f64],
    tol: f64,
) -> Result<(), StepError> {
    let amax = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(amax > 0.0 && amax.is_finite()) {
        return Err(StepError::Singular);
    }
    let thr = tol * amax;
    for (i, p) in perm.iter_mut().enumerate().take(n) {
        *p = i;
    }
    for j in 0..n {
        let (mut piv, mut best) = (j, a[j * n + j].abs());
        for i in j + 1..n {
            let v = a[j * n + i].abs();
            if v > best {
                piv = i;
                best = v;
            }
        }
        if !above(best, thr) {
            return Err(StepError::Singular);
        }
        if piv != j {
            for c in 0..n {
                a.swap(c * n + j, c * n + piv);
            }
            b.swap(j, piv);
            perm.swap(j, piv);
        }
        let d = a[j * n + j];
        for i in j + 1..n {
            a[j * n + i] /= d;
        }
        for c in j + 1..n {
            let f = a[c * n + j];
            if f != 0.0 {
                for i in j + 1..n {
                    a[c * n + i] -= a[j * n + i] * f;
                }
            }
        }
    }
    for j in 0..n {
        let x = b[j];
        for i in j + 1..n {
            b[i] -= a[j * n + i] * x;
        }
    }
    for j in (0..n).rev() {
        b[j] /= a[j * n + j];
        let x = b[j];
        for i in 0..j {
            b[i] -= a[j * n + i] * x;
        }
    }
    Ok(())
}
