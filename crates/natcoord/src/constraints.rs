//! The rigid-body constraints of a segment in natural coordinates, their Jacobian and the
//! basis of its null space: the one definition the multibody optimisation
//! (`kid3d_mbo::constraints`) and the generalized-coordinates inverse dynamics
//! (`kid3d_invdyn::gc`) share.
//!
//! With `Q = [u; rP; rD; w]` (12×1), `v = rP − rD`, `P = [u v w]` and the segment
//! parameters `(L, α, β, γ)`, the six rigid-body constraints (Dumas & Chèze 2007, *Multibody
//! Syst Dyn* 16:289–308) are the entries of the Gram matrix `PᵀP − G₀ = 0`,
//!
//! ```text
//! Φʳ = [u·u − 1, u·v − L cos γ, u·w − cos β, v·v − L², v·w − L cos α, w·w − 1],
//! ```
//!
//! in that order (the toolbox's `phiri`). Their Jacobian `Kʳ = ∂Φʳ/∂Q` (6 × 12, columns
//! `[u, rP, rD, w]`) has the rows `[2u,0,0,0]`, `[v,u,−u,0]`, `[w,0,0,u]`, `[0,2v,−2v,0]`,
//! `[0,w,−w,v]`, `[0,0,0,2w]` ([`rigid_jacobian`]).
//!
//! The rigid motions of the segment, a rotation `ω` about `rP` and a translation `t`
//! (`du = ω × u`, `drP = t`, `drD = t + v × ω`, `dw = ω × w`), keep `Φʳ` constant: they span
//! the null space of `Kʳ` whenever `P` is invertible ([`rigid_null_space`], columns
//! `(ω, t)`). Any other basis of that space is this one times an invertible 6 × 6 matrix;
//! e.g. rotations about the origin instead of `rP` are `Z [E, 0; r̃P, E]` (columns `(ω, t)`
//! with `drP = t + ω × rP`).

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use crate::NaturalCoordinates;
use crate::basis::SegmentParameters;

/// A 12-vector over the coordinates `[u, rP, rD, w]` of one segment (or their derivatives,
/// or generalized forces on them).
pub type Vector12 = SVector<f64, 12>;

/// The 3-block `b` (0 = u, 1 = rP, 2 = rD, 3 = w) of a 12-vector.
///
/// ```
/// use kid3d_natcoord::constraints::{Vector12, block};
/// let x = Vector12::from_fn(|i, _| i as f64);
/// assert_eq!(block(&x, 2), nalgebra::Vector3::new(6.0, 7.0, 8.0));
/// ```
#[inline]
pub fn block(x: &Vector12, b: usize) -> Vector3<f64> {
    Vector3::new(x[3 * b], x[3 * b + 1], x[3 * b + 2])
}

/// The targets of the rigid-body constraints, `[1, L cos γ, cos β, L², L cos α, 1]`.
#[inline]
pub fn rigid_targets(p: &SegmentParameters) -> [f64; 6] {
    let l = p.length;
    [
        1.0,
        l * p.cos_gamma,
        p.cos_beta,
        l * l,
        l * p.cos_alpha,
        1.0,
    ]
}

/// `Φʳ(Q)` for the targets `t` of [`rigid_targets`] (module docs).
///
/// ```
/// use kid3d_natcoord::NaturalCoordinates;
/// use kid3d_natcoord::basis::SegmentParameters;
/// use kid3d_natcoord::constraints::{rigid_residual, rigid_targets};
/// use nalgebra::Vector3;
/// let q = NaturalCoordinates::new(Vector3::x(), Vector3::new(0.0, 1.0, 0.0), Vector3::zeros(), Vector3::z());
/// // a segment satisfies the constraints of its own parameters
/// let t = rigid_targets(&SegmentParameters::from_q(&q));
/// assert!(rigid_residual(&q, &t).iter().all(|r| r.abs() < 1e-15));
/// ```
#[inline]
pub fn rigid_residual(q: &NaturalCoordinates, t: &[f64; 6]) -> [f64; 6] {
    let (u, v, w) = (q.u, q.v(), q.w);
    [
        u.dot(&u) - t[0],
        u.dot(&v) - t[1],
        u.dot(&w) - t[2],
        v.dot(&v) - t[3],
        v.dot(&w) - t[4],
        w.dot(&w) - t[5],
    ]
}

/// The structurally non-zero 3-blocks of [`rigid_jacobian`]: `(row, block, vector, factor)`,
/// the block `block` (0 = u, 1 = rP, 2 = rD, 3 = w) of row `row` being `factor` times the
/// vector `vector` (0 = u, 1 = v, 2 = w).
pub const RIGID_JACOBIAN_BLOCKS: [(usize, usize, usize, f64); 12] = [
    (0, 0, 0, 2.0),
    (1, 0, 1, 1.0),
    (1, 1, 0, 1.0),
    (1, 2, 0, -1.0),
    (2, 0, 2, 1.0),
    (2, 3, 0, 1.0),
    (3, 1, 1, 2.0),
    (3, 2, 1, -2.0),
    (4, 1, 2, 1.0),
    (4, 2, 2, -1.0),
    (4, 3, 1, 1.0),
    (5, 3, 2, 2.0),
];

/// `Kʳ(Q) = ∂Φʳ/∂Q` (6 × 12, module docs): each block of [`RIGID_JACOBIAN_BLOCKS`] is
/// `u`, `v` or `w`, doubled or negated (`2u`, `−u`, `−2v`, …), the other entries zero.
///
/// ```
/// use kid3d_natcoord::NaturalCoordinates;
/// use kid3d_natcoord::constraints::{rigid_jacobian, rigid_null_space};
/// use nalgebra::Vector3;
/// let q = NaturalCoordinates::new(
///     Vector3::new(0.9, 0.3, -0.2), Vector3::new(0.1, 0.9, 0.2),
///     Vector3::new(0.15, 0.5, 0.25), Vector3::new(0.2, -0.1, 0.95),
/// );
/// // the rigid motions keep the constraints: Kʳ Z = 0
/// assert!((rigid_jacobian(&q) * rigid_null_space(&q)).amax() < 1e-15);
/// ```
pub fn rigid_jacobian(q: &NaturalCoordinates) -> SMatrix<f64, 6, 12> {
    let (u, v, w) = (q.u, q.v(), q.w);
    let mut k = SMatrix::<f64, 6, 12>::zeros();
    for (row, b, x) in [
        (0, 0, u * 2.0),
        (1, 0, v),
        (1, 1, u),
        (1, 2, -u),
        (2, 0, w),
        (2, 3, u),
        (3, 1, v * 2.0),
        (3, 2, -v * 2.0),
        (4, 1, w),
        (4, 2, -w),
        (4, 3, v),
        (5, 3, w * 2.0),
    ] {
        k.fixed_view_mut::<1, 3>(row, 3 * b)
            .copy_from(&x.transpose());
    }
    k
}

/// The basis `Z` (12 × 6) of the null space of `Kʳ(Q)` made of the rigid motions, columns
/// `(ω, t)`: a rotation `ω` about `rP` and a translation `t` (module docs),
/// `Z = [[−[u]×, 0], [0, E₃], [[v]×, E₃], [−[w]×, 0]]`. Full rank unless `u`, `v`, `w` are
/// coplanar.
pub fn rigid_null_space(q: &NaturalCoordinates) -> SMatrix<f64, 12, 6> {
    let mut z = SMatrix::<f64, 12, 6>::zeros();
    let sk = |a: &Vector3<f64>| a.cross_matrix();
    z.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-sk(&q.u)));
    z.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&Matrix3::identity());
    z.fixed_view_mut::<3, 3>(6, 0).copy_from(&sk(&q.v()));
    z.fixed_view_mut::<3, 3>(6, 3)
        .copy_from(&Matrix3::identity());
    z.fixed_view_mut::<3, 3>(9, 0).copy_from(&(-sk(&q.w)));
    z
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn sample() -> NaturalCoordinates {
        NaturalCoordinates::new(
            Vector3::new(0.9, 0.3, -0.2),
            Vector3::new(0.1, 0.9, 0.2),
            Vector3::new(0.15, 0.5, 0.25),
            Vector3::new(0.2, -0.1, 0.95),
        )
    }

    fn perturbed(q: &NaturalCoordinates, i: usize, h: f64) -> NaturalCoordinates {
        let mut x = q.to_array();
        x[i] += h;
        NaturalCoordinates::from_array(x)
    }

    #[test]
    fn rigid_jacobian_matches_central_differences() {
        let q = sample();
        let t = [1.0, 0.1, 0.2, 0.16, 0.05, 1.0];
        let k = rigid_jacobian(&q);
        let h = 1e-6;
        for i in 0..12 {
            let (a, b) = (
                rigid_residual(&perturbed(&q, i, h), &t),
                rigid_residual(&perturbed(&q, i, -h), &t),
            );
            for r in 0..6 {
                assert_relative_eq!(k[(r, i)], (a[r] - b[r]) / (2.0 * h), epsilon = 1e-8);
            }
        }
    }

    #[test]
    fn the_block_table_is_the_jacobian() {
        let q = sample();
        let k = rigid_jacobian(&q);
        let vectors = [q.u, q.v(), q.w];
        let mut rebuilt = SMatrix::<f64, 6, 12>::zeros();
        for (row, b, x, factor) in RIGID_JACOBIAN_BLOCKS {
            for c in 0..3 {
                rebuilt[(row, 3 * b + c)] = vectors[x][c] * factor;
            }
        }
        assert_eq!(rebuilt, k);
    }

    #[test]
    fn the_rigid_motions_span_the_null_space() {
        let q = sample();
        let (k, z) = (rigid_jacobian(&q), rigid_null_space(&q));
        assert!((k * z).amax() < 1e-15);
        assert_eq!(z.rank(1e-12), 6);
        assert_eq!(k.rank(1e-12), 6);
        // a small rigid motion keeps the Gram matrix of `q` to second order
        let t = rigid_residual(&q, &[0.0; 6]);
        let y = SVector::<f64, 6>::new(0.3, -0.2, 0.1, 0.5, 0.4, -0.6) * 1e-4;
        let dq = z * y;
        let moved = NaturalCoordinates::from_slice((Vector12::from(q.to_array()) + dq).as_slice());
        for r in rigid_residual(&moved, &t) {
            assert!(r.abs() < 1e-7, "{r}");
        }
    }
}
