//! The rigid-body constraints of a segment as the optimisation uses them (their products
//! with multipliers and with the rigid-motion basis of the null space, in closed form), and
//! the marker (driving) term.
//!
//! The constraints `Φʳ`, their Jacobian `Kʳ` and the rigid-motion basis `Z` of its null
//! space are [`kid3d_natcoord::constraints`]'s, re-exported here (`nullspace` is its
//! `rigid_null_space`). With `P = [u v w]` (`v = rP − rD`), `Σ λ_k ∂²Φʳ_k = Λ(λ) ⊗ E₃` with
//!
//! ```text
//! Λ = [[2λ₁, λ₂, −λ₂, λ₃], [λ₂, 2λ₄, −2λ₄, λ₅], [−λ₂, −2λ₄, 2λ₄, −λ₅], [λ₃, λ₅, −λ₅, 2λ₆]].
//! ```
//!
//! A marker of non-orthogonal coordinates `n` is modelled at `N(n) Q = (c(n)ᵀ ⊗ E₃) Q` with
//! `c(n) = [n₁, 1 + n₂, −n₂, n₃]`, so the weighted sum of squared marker residuals
//! `½ Σ_j w_j |r_j − N_j Q|²` has the Hessian `C ⊗ E₃`, `C = Σ_j w_j c_j c_jᵀ` (4 × 4), and the
//! gradient `(C ⊗ E₃) Q − b`, `b = Σ_j w_j c_j ⊗ r_j`.
//!
//! Rigid motions `(ω, t)` (`du = ω × u`, `drP = t`, `drD = t + v × ω`, `dw = ω × w`) span the
//! null space of `Kʳ` whenever `P` is invertible: [`nullspace`] is that 12 × 6 basis `Z`, and
//! [`nullspace_mul`], [`nullspace_tmul`], [`reduced_kron`] its products in closed form.

use nalgebra::{Matrix3, Matrix4, Matrix6, Vector3, Vector6};

use kid3d_natcoord::NaturalCoordinates;

/// The rigid-body constraints, their Jacobian and its null space, defined once in
/// [`kid3d_natcoord::constraints`] (`nullspace` is its `rigid_null_space`).
pub use kid3d_natcoord::constraints::{
    RIGID_JACOBIAN_BLOCKS, Vector12, block, rigid_jacobian, rigid_null_space as nullspace,
    rigid_residual, rigid_targets,
};

/// The natural coordinates as a 12-vector.
#[inline]
pub fn to_vector(q: &NaturalCoordinates) -> Vector12 {
    Vector12::from(q.to_array())
}

/// The natural coordinates of a 12-vector.
#[inline]
pub fn from_vector(x: &Vector12) -> NaturalCoordinates {
    NaturalCoordinates::from_slice(x.as_slice())
}

/// `P = [u v w]`.
#[inline]
pub fn basis_matrix(q: &NaturalCoordinates) -> Matrix3<f64> {
    Matrix3::from_columns(&[q.u, q.v(), q.w])
}

/// The Gram matrix `G₀` the rigid-body constraints hold `PᵀP` to.
#[inline]
pub fn target_gram(t: &[f64; 6]) -> Matrix3<f64> {
    Matrix3::new(t[0], t[1], t[2], t[1], t[3], t[4], t[2], t[4], t[5])
}

/// `Λ(λ)`: `Σ_k λ_k ∂²Φʳ_k = Λ ⊗ E₃` (module docs).
#[inline]
pub fn rigid_hessian_kernel(l: &[f64; 6]) -> Matrix4<f64> {
    Matrix4::new(
        2.0 * l[0],
        l[1],
        -l[1],
        l[2],
        l[1],
        2.0 * l[3],
        -2.0 * l[3],
        l[4],
        -l[1],
        -2.0 * l[3],
        2.0 * l[3],
        -l[4],
        l[2],
        l[4],
        -l[4],
        2.0 * l[5],
    )
}

/// `Kʳᵀ λ` without forming `Kʳ`: `[P m₁, P m₂, −P m₂, P m₃]` with
/// `[m₁ m₂ m₃] = [[2λ₁, λ₂, λ₃], [λ₂, 2λ₄, λ₅], [λ₃, λ₅, 2λ₆]]`.
#[inline]
pub fn rigid_jacobian_transpose_mul(p: &Matrix3<f64>, l: &[f64; 6]) -> Vector12 {
    let a = p * Vector3::new(2.0 * l[0], l[1], l[2]);
    let b = p * Vector3::new(l[1], 2.0 * l[3], l[4]);
    let c = p * Vector3::new(l[2], l[4], 2.0 * l[5]);
    let mut x = Vector12::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(&a);
    x.fixed_rows_mut::<3>(3).copy_from(&b);
    x.fixed_rows_mut::<3>(6).copy_from(&(-b));
    x.fixed_rows_mut::<3>(9).copy_from(&c);
    x
}

/// The multipliers `λ` with `Kʳᵀ λ = s`, for `s` in the range of `Kʳᵀ`, given `P⁻¹`:
/// `M = P⁻¹ [s_u, (s_rP − s_rD)/2, s_w]` is the symmetric matrix of
/// [`rigid_jacobian_transpose_mul`], read back symmetrised.
#[inline]
pub fn rigid_multipliers(p_inv: &Matrix3<f64>, s: &Vector12) -> [f64; 6] {
    let m = p_inv
        * Matrix3::from_columns(&[block(s, 0), (block(s, 1) - block(s, 2)) * 0.5, block(s, 3)]);
    [
        0.5 * m[(0, 0)],
        0.5 * (m[(0, 1)] + m[(1, 0)]),
        0.5 * (m[(0, 2)] + m[(2, 0)]),
        0.5 * m[(1, 1)],
        0.5 * (m[(1, 2)] + m[(2, 1)]),
        0.5 * m[(2, 2)],
    ]
}

/// `(A ⊗ E₃) x` for a 4 × 4 `A` and a 12-vector `x`.
#[inline]
pub fn kron_mul(a: &Matrix4<f64>, x: &Vector12) -> Vector12 {
    let (x0, x1, x2, x3) = (block(x, 0), block(x, 1), block(x, 2), block(x, 3));
    let row = |r: usize| x0 * a[(r, 0)] + x1 * a[(r, 1)] + x2 * a[(r, 2)] + x3 * a[(r, 3)];
    let (y0, y1, y2, y3) = (row(0), row(1), row(2), row(3));
    Vector12::from([
        y0.x, y0.y, y0.z, y1.x, y1.y, y1.z, y2.x, y2.y, y2.z, y3.x, y3.y, y3.z,
    ])
}

/// `Z y` (the coordinate change of the rigid motion `y = (ω, t)`).
#[inline]
pub fn nullspace_mul(
    u: &Vector3<f64>,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
    y: &Vector6<f64>,
) -> Vector12 {
    let om = Vector3::new(y[0], y[1], y[2]);
    let t = Vector3::new(y[3], y[4], y[5]);
    let mut x = Vector12::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(&om.cross(u));
    x.fixed_rows_mut::<3>(3).copy_from(&t);
    x.fixed_rows_mut::<3>(6).copy_from(&(t + v.cross(&om)));
    x.fixed_rows_mut::<3>(9).copy_from(&om.cross(w));
    x
}

/// `Zᵀ h = [u × h_u − v × h_rD + w × h_w; h_rP + h_rD]`.
#[inline]
pub fn nullspace_tmul(
    u: &Vector3<f64>,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
    h: &Vector12,
) -> Vector6<f64> {
    let (hu, hp, hd, hw) = (block(h, 0), block(h, 1), block(h, 2), block(h, 3));
    let a = u.cross(&hu) - v.cross(&hd) + w.cross(&hw);
    let b = hp + hd;
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// `Zᵀ (A ⊗ E₃) Z` in closed form (6 × 6): with `x_a = A_{a,u} u − A_{a,rD} v + A_{a,w} w`
/// and `s_a = A_{a,rP} + A_{a,rD}` for each block row `a`,
/// `[[−[u]×[x_u]× + [v]×[x_rD]× − [w]×[x_w]×, [x_rP + x_rD]×], [·ᵀ, (s_rP + s_rD) E₃]]`.
pub fn reduced_kron(
    u: &Vector3<f64>,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
    a: &Matrix4<f64>,
) -> Matrix6<f64> {
    let x = |r: usize| u * a[(r, 0)] - v * a[(r, 2)] + w * a[(r, 3)];
    let s = |r: usize| a[(r, 1)] + a[(r, 2)];
    let (xu, xp, xd, xw) = (x(0), x(1), x(2), x(3));
    // [a]×[b]× = b aᵀ − (a·b) E
    let ss =
        |a: &Vector3<f64>, b: &Vector3<f64>| b * a.transpose() - Matrix3::identity() * a.dot(b);
    let tl = -ss(u, &xu) + ss(v, &xd) - ss(w, &xw);
    let tl = (tl + tl.transpose()) * 0.5;
    let tr = (xp + xd).cross_matrix();
    let br = Matrix3::identity() * (s(1) + s(2));
    let mut h = Matrix6::zeros();
    h.fixed_view_mut::<3, 3>(0, 0).copy_from(&tl);
    h.fixed_view_mut::<3, 3>(0, 3).copy_from(&tr);
    h.fixed_view_mut::<3, 3>(3, 0).copy_from(&tr.transpose());
    h.fixed_view_mut::<3, 3>(3, 3).copy_from(&br);
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{SMatrix, SVector};

    fn sample() -> NaturalCoordinates {
        NaturalCoordinates::new(
            Vector3::new(0.9, 0.3, -0.2),
            Vector3::new(0.1, 0.9, 0.2),
            Vector3::new(0.15, 0.5, 0.25),
            Vector3::new(0.2, -0.1, 0.95),
        )
    }

    fn perturbed(q: &NaturalCoordinates, i: usize, h: f64) -> NaturalCoordinates {
        let mut x = to_vector(q);
        x[i] += h;
        from_vector(&x)
    }

    #[test]
    fn rigid_hessian_kernel_is_derivative_of_jt_lambda() {
        let q = sample();
        let l = [0.3, -0.2, 0.5, 0.7, -0.4, 0.1];
        let big = rigid_hessian_kernel(&l);
        let h = 1e-6;
        for i in 0..12 {
            let lv = SVector::<f64, 6>::from(l);
            let a = rigid_jacobian(&perturbed(&q, i, h)).transpose() * lv;
            let b = rigid_jacobian(&perturbed(&q, i, -h)).transpose() * lv;
            let mut e = Vector12::zeros();
            e[i] = 1.0;
            let col = kron_mul(&big, &e);
            for r in 0..12 {
                assert_relative_eq!(col[r], (a[r] - b[r]) / (2.0 * h), epsilon = 1e-8);
            }
        }
    }

    #[test]
    fn structured_products_match_explicit_matrices() {
        let q = sample();
        let p = basis_matrix(&q);
        let l = [0.3, -0.2, 0.5, 0.7, -0.4, 0.1];
        let k = rigid_jacobian(&q);
        let lv = SVector::<f64, 6>::from(l);
        assert_relative_eq!(
            rigid_jacobian_transpose_mul(&p, &l),
            k.transpose() * lv,
            epsilon = 1e-14
        );
        let back = rigid_multipliers(&p.try_inverse().unwrap(), &(k.transpose() * lv));
        for i in 0..6 {
            assert_relative_eq!(back[i], l[i], epsilon = 1e-12);
        }
        let z = nullspace(&q);
        assert!((k * z).abs().max() < 1e-15);
        let (u, v, w) = (q.u, q.v(), q.w);
        let y = Vector6::new(0.1, -0.3, 0.2, 0.5, 0.4, -0.6);
        assert_relative_eq!(nullspace_mul(&u, &v, &w, &y), z * y, epsilon = 1e-15);
        let hx = Vector12::from_fn(|i, _| (i as f64 * 0.37).sin());
        assert_relative_eq!(
            nullspace_tmul(&u, &v, &w, &hx),
            z.transpose() * hx,
            epsilon = 1e-14
        );
        let a = Matrix4::from_fn(|r, c| ((r * 4 + c) as f64).cos() + ((c * 4 + r) as f64).cos());
        let mut big = SMatrix::<f64, 12, 12>::zeros();
        for r in 0..4 {
            for c in 0..4 {
                for i in 0..3 {
                    big[(3 * r + i, 3 * c + i)] = a[(r, c)];
                }
            }
        }
        assert_relative_eq!(
            reduced_kron(&u, &v, &w, &a),
            z.transpose() * big * z,
            epsilon = 1e-13
        );
        assert_relative_eq!(kron_mul(&a, &hx), big * hx, epsilon = 1e-14);
    }
}
