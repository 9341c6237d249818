//! Unit quaternions `q = [q0; qv]` (scalar first, as the toolbox stores them), after
//! Dumas, Aissaoui & de Guise 2004 and Lee & Shin 2002.
//!
//! A quaternion is a `Vector4<f64>` `[q0, q1, q2, q3]`; `q = [cos(θ/2); k sin(θ/2)]` for a
//! rotation of angle `θ` about the unit axis `k`.

use nalgebra::{Matrix3, Vector3, Vector4};

use crate::Compat;
use crate::vector::skew;

/// A quaternion `[q0, q1, q2, q3]`, scalar first.
pub type Quat = Vector4<f64>;

#[inline]
fn vec_part(q: &Quat) -> Vector3<f64> {
    Vector3::new(q[1], q[2], q[3])
}

#[inline]
fn from_parts(s: f64, v: &Vector3<f64>) -> Quat {
    Vector4::new(s, v.x, v.y, v.z)
}

/// Quaternion product (`qprod_array3`):
/// `p ⊗ q = [p0 q0 − pv·qv ; p0 qv + q0 pv + pv × qv]`.
///
/// ```
/// use nalgebra::Vector4;
/// use kid3d_rigid::quaternion::qprod;
/// let i = Vector4::new(0.0, 1.0, 0.0, 0.0);
/// let j = Vector4::new(0.0, 0.0, 1.0, 0.0);
/// assert_eq!(qprod(&i, &j), Vector4::new(0.0, 0.0, 0.0, 1.0)); // i j = k
/// ```
#[inline]
pub fn qprod(p: &Quat, q: &Quat) -> Quat {
    let (pv, qv) = (vec_part(p), vec_part(q));
    from_parts(
        p[0] * q[0] - pv.dot(&qv),
        &(q[0] * pv + p[0] * qv + pv.cross(&qv)),
    )
}

/// Quaternion inverse (`qinv_array3`): `q⁻¹ = q̄ / ‖q‖²` (the conjugate for a unit
/// quaternion).
///
/// ```
/// use nalgebra::Vector4;
/// use kid3d_rigid::quaternion::{qinv, qprod};
/// let q = Vector4::new(1.0, 2.0, -1.0, 0.5);
/// approx::assert_relative_eq!(qprod(&q, &qinv(&q)), Vector4::new(1.0, 0.0, 0.0, 0.0), epsilon = 1e-15);
/// ```
#[inline]
pub fn qinv(q: &Quat) -> Quat {
    let n2 = q.norm_squared();
    from_parts(q[0] / n2, &(-vec_part(q) / n2))
}

/// Quaternion logarithm (`qlog_array3`): half the attitude vector, `kθ/2`, with
/// `θ = 2 atan2(‖qv‖, q0)` and `k = qv/‖qv‖`; zero for the identity.
///
/// ```
/// use nalgebra::{Vector3, Vector4};
/// use kid3d_rigid::quaternion::qlog;
/// let h = 0.4_f64; // half angle about Z
/// let q = Vector4::new(h.cos(), 0.0, 0.0, h.sin());
/// approx::assert_relative_eq!(qlog(&q), Vector3::new(0.0, 0.0, h), epsilon = 1e-15);
/// ```
#[inline]
pub fn qlog(q: &Quat) -> Vector3<f64> {
    let v = vec_part(q);
    let s = v.norm();
    if s == 0.0 {
        return Vector3::zeros();
    }
    v * (s.atan2(q[0]) / s)
}

/// Vector exponential (`Vexp_array3`), the inverse of [`qlog`]:
/// `q = [cos‖h‖ ; (h/‖h‖) sin‖h‖]` for `h = kθ/2`.
///
/// ```
/// use nalgebra::Vector3;
/// use kid3d_rigid::quaternion::{qlog, vexp};
/// let h = Vector3::new(0.1, -0.7, 0.3);
/// approx::assert_relative_eq!(qlog(&vexp(&h)), h, epsilon = 1e-15);
/// ```
#[inline]
pub fn vexp(h: &Vector3<f64>) -> Quat {
    let n = h.norm();
    if n == 0.0 {
        return Vector4::new(1.0, 0.0, 0.0, 0.0);
    }
    from_parts(n.cos(), &(h * (n.sin() / n)))
}

/// Rotation matrix of a unit quaternion (`q2R_array3`):
/// `R = (q0² − qv·qv) E + 2 qv qvᵀ + 2 q0 q̃v`.
///
/// (The user guide prints `q0² + qv·qv` in the first term; that is a slip: only the minus
/// sign gives an orthogonal `R`.)
///
/// ```
/// use nalgebra::{Rotation3, Vector3, Vector4};
/// use kid3d_rigid::quaternion::q2r;
/// let a = 0.8_f64;
/// let q = Vector4::new((a / 2.0).cos(), (a / 2.0).sin(), 0.0, 0.0);
/// approx::assert_relative_eq!(q2r(&q), Rotation3::from_axis_angle(&Vector3::x_axis(), a).into_inner(), epsilon = 1e-15);
/// ```
#[inline]
pub fn q2r(q: &Quat) -> Matrix3<f64> {
    let v = vec_part(q);
    Matrix3::identity() * (q[0] * q[0] - v.dot(&v))
        + 2.0 * v * v.transpose()
        + 2.0 * q[0] * skew(&v)
}

/// Shepperd's quaternion from the terms of `R`, given the index (0 = trace, 1..3 = `R11`,
/// `R22`, `R33`) of the branch and the branch's pivot `p = 2 q_branch`; not normalised.
#[inline]
fn shepperd_branch(r: &Matrix3<f64>, branch: usize, p: f64) -> Quat {
    let (r12, r13) = (r[(0, 1)], r[(0, 2)]);
    let (r21, r23) = (r[(1, 0)], r[(1, 2)]);
    let (r31, r32) = (r[(2, 0)], r[(2, 1)]);
    let q = match branch {
        0 => Vector4::new(p, (r32 - r23) / p, (r13 - r31) / p, (r21 - r12) / p),
        1 => Vector4::new((r32 - r23) / p, p, (r21 + r12) / p, (r13 + r31) / p),
        2 => Vector4::new((r13 - r31) / p, (r21 + r12) / p, p, (r32 + r23) / p),
        _ => Vector4::new((r21 - r12) / p, (r13 + r31) / p, (r32 + r23) / p, p),
    };
    q * 0.5
}

/// The four Shepperd terms `[tr R, R11, R22, R33]` and the index of the largest (first one
/// on ties, as MATLAB's `max`).
#[inline]
fn shepperd_terms(r: &Matrix3<f64>) -> ([f64; 4], usize) {
    let m = [r.trace(), r[(0, 0)], r[(1, 1)], r[(2, 2)]];
    let mut imax = 0;
    for k in 1..4 {
        if m[k] > m[imax] {
            imax = k;
        }
    }
    (m, imax)
}

/// Unit quaternion of a rotation matrix by Shepperd's method (Shepperd 1978; Markley 2008):
/// the branch is chosen per matrix from the largest of `tr R, R11, R22, R33`, pivot
/// `p = √(1 + 2 M_max − tr R) = 2 q_max`, then normalised. The sign is the one with the
/// pivot component positive; use [`r2q_series`] for sign continuity over frames.
///
/// ```
/// use nalgebra::Rotation3;
/// use kid3d_rigid::quaternion::{q2r, r2q};
/// let r = Rotation3::from_euler_angles(2.9, -0.4, 1.7).into_inner();
/// approx::assert_relative_eq!(q2r(&r2q(&r)), r, epsilon = 1e-14);
/// ```
pub fn r2q(r: &Matrix3<f64>) -> Quat {
    let (m, imax) = shepperd_terms(r);
    let p = (1.0 + 2.0 * m[imax] - m[0]).sqrt().abs();
    shepperd_branch(r, imax, p).normalize()
}

/// Quaternions of a series of rotation matrices (`R2q_array3`), sign-continuous from frame
/// to frame by Lee & Shin's test: `q_i` is negated when `‖log(q_{i−1}⁻¹ q_i)‖ > π/2`, i.e.
/// when `q_{i−1} · q_i < 0`.
///
/// With [`Compat::Correct`] each frame takes its own Shepperd branch ([`r2q`]). With
/// [`Compat::Toolbox2016`] the toolbox's defect is reproduced: the branch is chosen per frame
/// but the pivot is computed from the *first frame's* term,
/// `p_i = |√(1 + 2 M_max(frame 1) − tr R_i)|` (MATLAB linear indexing `M(imax)`; the modulus
/// of a complex root when negative), so the result does not represent `R_i` after frame 1.
pub fn r2q_series(rs: &[Matrix3<f64>], compat: Compat) -> Vec<Quat> {
    let mut out = Vec::new();
    r2q_series_into(rs, compat, &mut out);
    out
}

/// [`r2q_series`] into `out` (cleared first), reusing its allocation.
///
/// ```
/// use nalgebra::Matrix3;
/// use kid3d_rigid::Compat;
/// use kid3d_rigid::quaternion::{r2q_series, r2q_series_into};
/// let rs = vec![Matrix3::identity(); 3];
/// let mut out = Vec::new();
/// r2q_series_into(&rs, Compat::Correct, &mut out);
/// assert_eq!(out, r2q_series(&rs, Compat::Correct));
/// ```
pub fn r2q_series_into(rs: &[Matrix3<f64>], compat: Compat, out: &mut Vec<Quat>) {
    out.clear();
    out.reserve(rs.len());
    let first = rs.first().map(|r| shepperd_terms(r).0);
    for r in rs {
        let mut q = match (compat, first) {
            (Compat::Toolbox2016, Some(m0)) => {
                let (m, imax) = shepperd_terms(r);
                let p = (1.0 + 2.0 * m0[imax] - m[0]).abs().sqrt();
                shepperd_branch(r, imax, p).normalize()
            }
            _ => r2q(r),
        };
        // ‖log(p⁻¹ q)‖ = atan2(‖v‖, s) with s = p·q / ‖p‖² the scalar part of p⁻¹ q, so
        // the test ‖log(p⁻¹ q)‖ > π/2 is exactly s < 0.
        if let Some(prev) = out.last()
            && prev.dot(&q) < 0.0
        {
            q = -q;
        }
        out.push(q);
    }
}
