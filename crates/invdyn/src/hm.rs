//! Homogeneous matrices (`Segment_Kinematics_HM`, `Inverse_Dynamics_HM`, `Dynamics_HM`;
//! Legnani, Casolo, Righettini & Zappa 1996; Doriot & Chèze 2004).
//!
//! Kinematics: with `T = [R, rP; 0, 1]` (SCS → ICS), `W = Ṫ T⁻¹` and `H = T̈ T⁻¹` are
//! formed and filtered; `ω` is the axial vector of `W`'s rotation block, `v = W rC`, `α` the
//! axial vector of the antisymmetric part of `H`'s rotation block, `a = H rC`, with
//! `rC = T [rCˢ; 1]`.
//!
//! Dynamics, with the pseudo-inertia `Jˢ` in SCS ([`pseudo_inertia`]), `J = T Jˢ Tᵀ`,
//! `H_g = [0, g; 0, 0]` and the wrench matrices `Φ = [M̃, F; −Fᵀ, 0]` at the ICS origin:
//!
//! ```text
//! Φ_0 = T_COP [M̃_0, F_0; −F_0ᵀ, 0] T_COPᵀ     (T_COP: translation to the centre of pressure)
//! Φ_i = Φ_{i−1} + (H_i − H_g) J_i − J_i (H_i − H_g)ᵀ
//! ```
//!
//! and the joint force and moment at `r_{P,i}` from `T_P⁻¹ Φ_i T_P⁻ᵀ` (`T_P` the translation
//! to `r_{P,i}`).

use nalgebra::{Matrix3, Matrix3x4, Matrix4, Vector3, Vector4};

use kid3d_natcoord::InertialParameters;
use kid3d_rigid::Compat;
use kid3d_rigid::vector::skew;

use crate::InvDynError;
use crate::common::{CentreOfMass, Ctx, Ground, SegmentScratch, axial, grad, grad2, stage};
use crate::lanes::{self, Lanes, M3, V3, WIDTH};
use kid3d_simd::kernel;
use kid3d_simd::memory::FrameBuffer;

/// The kinematics of one body segment by HM (module docs), in ICS.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct SegmentKinematics {
    /// Rotation `R` (SCS → ICS) of the segment's `Tuv` frame (`Extend_Segment_Fields`).
    pub r: Vec<Matrix3<f64>>,
    /// Proximal endpoint `rP` (m).
    pub rp: Vec<Vector3<f64>>,
    /// The homogeneous velocity matrix `W = Ṫ T⁻¹`, filtered: its top three rows (the
    /// fourth row is zero).
    pub w: Vec<Matrix3x4<f64>>,
    /// The homogeneous acceleration matrix `H = T̈ T⁻¹`, filtered: its top three rows (the
    /// fourth row is zero).
    pub h: Vec<Matrix3x4<f64>>,
    /// Angular velocity `ω` (rad/s), the axial vector of the filtered `W`.
    pub omega: Vec<Vector3<f64>>,
    /// Angular acceleration `α` (rad/s²), from the filtered `H`.
    pub alpha: Vec<Vector3<f64>>,
    /// Velocity and acceleration of the centre of mass (`W rC`, `H rC`); `None` for a
    /// segment without inertial parameters.
    pub com: Option<CentreOfMass>,
}

/// Pseudo-inertia matrix about `rP` in SCS:
///
/// ```text
/// Jˢ = [ tr(Iˢ)/2 E − Iˢ + m rCˢ rCˢᵀ ,  m rCˢ ]
///      [ m rCˢᵀ                        ,  m    ]
/// ```
///
/// i.e. the second moment of mass `∫ r rᵀ dm` about `rP` and the first moment `m rCˢ`
/// (Legnani et al. 1996). With [`Compat::Toolbox2016`] the parallel-axis term `m rCˢ rCˢᵀ`
/// is left out, as `Inverse_Dynamics_HM` does (`REFERENCE.md`, defect 9).
///
/// ```
/// use nalgebra::{Matrix3, Vector3};
/// use kid3d_natcoord::InertialParameters;
/// use kid3d_invdyn::hm::pseudo_inertia;
/// use kid3d_rigid::Compat;
/// let p = InertialParameters { mass: 2.0, com: Vector3::new(0.0, -0.2, 0.0), inertia: Matrix3::from_diagonal(&Vector3::new(0.03, 0.01, 0.03)) };
/// let j = pseudo_inertia(&p, Compat::Correct);
/// // ∫ y² dm = tr(I)/2 − I_yy + m y_C²
/// approx::assert_relative_eq!(j[(1, 1)], (0.03 + 0.01 + 0.03) / 2.0 - 0.01 + 2.0 * 0.04, epsilon = 1e-15);
/// approx::assert_relative_eq!(j[(3, 1)], -0.4, epsilon = 1e-15);
/// ```
pub fn pseudo_inertia(p: &InertialParameters, compat: Compat) -> Matrix4<f64> {
    let is = &p.inertia;
    let mut j3 = Matrix3::identity() * (is.trace() / 2.0) - is;
    if compat == Compat::Correct {
        j3 += p.com * p.com.transpose() * p.mass;
    }
    let mc = p.com * p.mass;
    let mut j = Matrix4::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&j3);
    j.fixed_view_mut::<3, 1>(0, 3).copy_from(&mc);
    j.fixed_view_mut::<1, 3>(3, 0).copy_from(&mc.transpose());
    j[(3, 3)] = p.mass;
    j
}

/// `X T⁻¹` for `X = [X_R, X_r]`, the top rows of a derivative of `T = [R, rP; 0, 1]`:
/// `[X_R Rᵀ, X_r − X_R Rᵀ rP]`.
#[inline]
fn times_tinv(
    xr: &Matrix3<f64>,
    xt: &Vector3<f64>,
    r: &Matrix3<f64>,
    rp: &Vector3<f64>,
) -> Matrix3x4<f64> {
    let a = xr * r.transpose();
    let t = xt - a * rp;
    let mut out = Matrix3x4::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
    out.set_column(3, &t);
    out
}

/// `W` and `H` of frame `i` (scalar; the ends of the series).
#[inline(always)]
fn velocity_frame(
    n: usize,
    i: usize,
    h: f64,
    r: &[Matrix3<f64>],
    rp: &[Vector3<f64>],
) -> (Matrix3x4<f64>, Matrix3x4<f64>) {
    let (ar, ap) = (|j: usize| r[j], |j: usize| rp[j]);
    (
        times_tinv(&grad(n, i, h, ar), &grad(n, i, h, ap), &r[i], &rp[i]),
        times_tinv(&grad2(n, i, h, ar), &grad2(n, i, h, ap), &r[i], &rp[i]),
    )
}

/// [`times_tinv`] in lanes: `X_R` by columns, `X_r`, `R` by columns, `rP`; the result by
/// columns (its operations in nalgebra's order, so bitwise [`times_tinv`] in each lane).
#[inline(always)]
fn times_tinv_lanes<L: Lanes>(
    xr: &[V3<L>; 3],
    xt: &V3<L>,
    r: &[V3<L>; 3],
    rp: &V3<L>,
) -> [V3<L>; 4] {
    // (X_R Rᵀ)_ij = Σ_k X_ik R_jk, i.e. column j = Σ_k (column k of X_R) R_jk
    // (no closures here: each would be compiled without AVX)
    let a = [
        (xr[0].scale(r[0].x) + xr[1].scale(r[1].x)) + xr[2].scale(r[2].x),
        (xr[0].scale(r[0].y) + xr[1].scale(r[1].y)) + xr[2].scale(r[2].y),
        (xr[0].scale(r[0].z) + xr[1].scale(r[1].z)) + xr[2].scale(r[2].z),
    ];
    let arp = (a[0].scale(rp.x) + a[1].scale(rp.y)) + a[2].scale(rp.z);
    [a[0], a[1], a[2], *xt - arp]
}

kernel! {
    /// `W = Ṫ T⁻¹` and `H = T̈ T⁻¹` (their top rows) of every frame from `R` and `rP`
    /// ([`velocity_frame`]): four frames at a time inside, from the component series of
    /// `R` (by columns) and `rP`, frame by frame at the ends.
    fn velocity_kernel<L>(t; r: &[Matrix3<f64>],
        rp: &[Vector3<f64>],
        h: f64,
        w: &mut [Matrix3x4<f64>],
        hh: &mut [Matrix3x4<f64>],
    ) {
        let n = r.len();
        let (inner_end, edges) = lanes::interior_blocks(n);
        for i in edges {
            (w[i], hh[i]) = velocity_frame(n, i, h, r, rp);
        }
        let k = L::splat(t, 0.5 * h);
        for i in (2..inner_end).step_by(WIDTH) {
            lanes::prefetch_ahead(r, i + 2);
            lanes::prefetch_ahead(rp, i + 2);
            // T at frames i − 2 ..= i + 2 (four frames each), straight from the series
            let m = [
                M3::<L>::load(t, r, i - 2),
                M3::load(t, r, i - 1),
                M3::load(t, r, i),
                M3::load(t, r, i + 1),
                M3::load(t, r, i + 2),
            ];
            let p = [
                V3::<L>::load(t, rp, i - 2),
                V3::load(t, rp, i - 1),
                V3::load(t, rp, i),
                V3::load(t, rp, i + 1),
                V3::load(t, rp, i + 2),
            ];
            // `gradient` and `gradient(gradient)` inside the series, column by column
            let (d0, dd0) = V3::central_differences([&m[0].cols[0], &m[1].cols[0], &m[2].cols[0], &m[3].cols[0], &m[4].cols[0]], k);
            let (d1, dd1) = V3::central_differences([&m[0].cols[1], &m[1].cols[1], &m[2].cols[1], &m[3].cols[1], &m[4].cols[1]], k);
            let (d2, dd2) = V3::central_differences([&m[0].cols[2], &m[1].cols[2], &m[2].cols[2], &m[3].cols[2], &m[4].cols[2]], k);
            let (dp, ddp) = V3::central_differences([&p[0], &p[1], &p[2], &p[3], &p[4]], k);
            let (rot, origin) = (m[2].cols, p[2]);
            let wl = times_tinv_lanes(&[d0, d1, d2], &dp, &rot, &origin);
            let hl = times_tinv_lanes(&[dd0, dd1, dd2], &ddp, &rot, &origin);
            for (out, [c0, c1, c2, c3]) in [(&mut *w, wl), (&mut *hh, hl)] {
                // components by columns (`lanes::store_m34`)
                let m = [
                    c0.x, c0.y, c0.z, c1.x, c1.y, c1.z, c2.x, c2.y, c2.z, c3.x, c3.y, c3.z,
                ];
                lanes::store_m34(&m, out, i);
            }
        }
    }
}

/// `Segment_Kinematics_HM` for one segment (module docs), `k.r` and `k.rp` computed: fills
/// `w`, `h`, `omega`, `alpha` and, with a centre of mass, `com`.
pub(crate) fn kinematics(
    k: &mut SegmentKinematics,
    com: Option<&Vector3<f64>>,
    ctx: &Ctx,
    segment: usize,
    scratch: &mut SegmentScratch,
) -> Result<(), InvDynError> {
    let n = k.r.len();
    k.w.resize_frames(n);
    k.h.resize_frames(n);
    velocity_kernel(ctx.level, &k.r, &k.rp, ctx.inv_dt, &mut k.w, &mut k.h);
    let (wr, hr) = (&mut k.w, &mut k.h);
    ctx.smooth(
        [wr, hr],
        &mut scratch.filter,
        segment,
        "homogeneous velocity and acceleration matrices",
    )?;
    for x in [&mut k.omega, &mut k.alpha] {
        x.resize_frames(n);
    }
    let [v, a] = CentreOfMass::outputs(&mut k.com, com.is_some(), n);
    let [c0, c1, c2] = &scratch.columns.rc;
    rates_kernel(
        ctx.level,
        &k.w,
        &k.h,
        &k.rp,
        [c0, c1, c2],
        com.is_some(),
        &mut k.omega,
        &mut k.alpha,
        v,
        a,
    );
    Ok(())
}

/// `ω, α` (the axial vectors of the filtered `W`, `H`) and, with a centre of mass, `v = W
/// [rC; 1]`, `a = H [rC; 1]`, `rC = rP + R rCˢ`, of one frame: the definition
/// [`rates_kernel`] computes four frames at a time, its reference in the tests.
#[cfg_attr(not(test), allow(dead_code))]
#[inline(always)]
fn rates_frame(
    w: &Matrix3x4<f64>,
    h: &Matrix3x4<f64>,
    rc: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let rc4 = Vector4::new(rc.x, rc.y, rc.z, 1.0);
    (axial(w), axial(h), w * rc4, h * rc4)
}

/// [`axial`] of a 3×3 block in lanes.
#[inline(always)]
fn axial_lanes<L: Lanes>(m: &M3<L>) -> V3<L> {
    V3::new(
        (-m.at(1, 2) + m.at(2, 1)) / 2.0,
        (m.at(0, 2) - m.at(2, 0)) / 2.0,
        (-m.at(0, 1) + m.at(1, 0)) / 2.0,
    )
}

kernel! {
    /// [`rates_frame`] of every frame, four frames at a time (the same operations, in
    /// nalgebra's order for the products): `rp`, `rc` the component series of `rP` and
    /// `R rCˢ`; `v`, `a` written only `with_com`.
    fn rates_kernel<L>(t; w: &[Matrix3x4<f64>],
        h: &[Matrix3x4<f64>],
        rp: &[Vector3<f64>],
        rc: [&[f64]; 3],
        with_com: bool,
        omega: &mut [Vector3<f64>],
        alpha: &mut [Vector3<f64>],
        v: &mut [Vector3<f64>],
        a: &mut [Vector3<f64>],
    ) {
        let n = w.len();
        for first in (0..n).step_by(WIDTH) {
            lanes::prefetch_ahead(w, first);
            lanes::prefetch_ahead(h, first);
            if with_com {
                lanes::prefetch_ahead(rp, first);
                for c in rc {
                    lanes::prefetch_ahead(c, first);
                }
            }
            let (w3, w4) = load_h::<L>(t, w, first);
            let (h3, h4) = load_h::<L>(t, h, first);
            axial_lanes(&w3).store(omega, first);
            axial_lanes(&h3).store(alpha, first);
            if with_com {
                // R rCˢ + rP; a last, partial block repeats its last frame
                let centre = if first + WIDTH <= n {
                    V3::<L>::load_columns(t, &rc, first) + V3::load(t, rp, first)
                } else {
                    let at = |c: &[f64], l: usize| c[(first + l).min(n - 1)];
                    let gather = |s: &[&[f64]; 3], c: usize| {
                        [at(s[c], 0), at(s[c], 1), at(s[c], 2), at(s[c], 3)]
                    };
                    let q = [gather(&rc, 0), gather(&rc, 1), gather(&rc, 2)];
                    V3::new(L::from_array(t, q[0]), L::from_array(t, q[1]), L::from_array(t, q[2]))
                        + V3::load(t, rp, first)
                };
                (w3.mul_vec(&centre) + w4).store(v, first);
                (h3.mul_vec(&centre) + h4).store(a, first);
            }
        }
    }
}

/// The wrench matrix at the ICS origin of a force `f` and moment `m` acting at `p`:
/// `Φ = T_p [M̃, F; −Fᵀ, 0] T_pᵀ` with `T_p` the translation to `p`, i.e.
/// `[skew(m + p × f), f; −fᵀ, 0]` (`Inverse_Dynamics_HM`'s `Φ_1`; also `Joint(i).phi`
/// from the joint force and moment at the segment's `rP`).
///
/// ```
/// use nalgebra::Vector3;
/// use kid3d_invdyn::hm::{wrench_matrix, wrench_at};
/// let (f, m, p) = (Vector3::new(1.0, 2.0, 3.0), Vector3::new(0.1, 0.0, -0.2), Vector3::new(0.5, 0.0, 0.2));
/// let (f2, m2) = wrench_at(&wrench_matrix(&f, &m, &p), &p);
/// approx::assert_relative_eq!(f2, f, epsilon = 1e-15);
/// approx::assert_relative_eq!(m2, m, epsilon = 1e-15);
/// ```
#[inline]
pub fn wrench_matrix(f: &Vector3<f64>, m: &Vector3<f64>, p: &Vector3<f64>) -> Matrix4<f64> {
    let mut phi = Matrix4::zeros();
    phi.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&skew(&(m + p.cross(f))));
    phi.fixed_view_mut::<3, 1>(0, 3).copy_from(f);
    phi.fixed_view_mut::<1, 3>(3, 0)
        .copy_from(&(-f.transpose()));
    phi
}

/// Force and moment at `p` of the wrench matrix `phi` (at the ICS origin), as
/// `Dynamics_HM` extracts them from `T_p⁻¹ Φ T_p⁻ᵀ`: `F = (Φ₁:₃,₄ − Φ₄,₁:₃ᵀ)/2`, `M` the
/// axial vector of its rotation block, which is `M_O + F × p`.
#[inline]
pub fn wrench_at(phi: &Matrix4<f64>, p: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let f = (phi.fixed_view::<3, 1>(0, 3) - phi.fixed_view::<1, 3>(3, 0).transpose()) / 2.0;
    let mo = axial(phi);
    (f, mo + f.cross(p))
}

/// A wrench at the ICS origin, the independent entries of `Φ = [M̃_O, F; −Fᵀ, 0]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OriginWrench {
    /// Force `F` (N).
    pub force: Vector3<f64>,
    /// Moment about the ICS origin `M_O` (N m).
    pub moment: Vector3<f64>,
}

impl OriginWrench {
    /// The wrench of force `f` and moment `m` at `p`, moved to the origin:
    /// `M_O = m + p × f`.
    #[inline(always)]
    pub fn at(f: &Vector3<f64>, m: &Vector3<f64>, p: &Vector3<f64>) -> Self {
        Self {
            force: *f,
            moment: m + p.cross(f),
        }
    }

    /// Force and moment about `p`: `(F, M_O + F × p)`.
    #[inline(always)]
    pub fn about(&self, p: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        (self.force, self.moment + self.force.cross(p))
    }

    /// The 4×4 matrix `Φ = [M̃_O, F; −Fᵀ, 0]`.
    pub fn matrix(&self) -> Matrix4<f64> {
        wrench_matrix(&self.force, &self.moment, &Vector3::zeros())
    }
}

/// One step of `Dynamics_HM`: `Φ_i = Φ_{i−1} + (H − H_g) J − J (H − H_g)ᵀ` with
/// `J = T Jˢ Tᵀ`, `T = [R, rP; 0, 1]`, `H_g = [0, g; 0, 0]`, `h` the top rows of `H`.
///
/// Evaluated on the independent entries of `Φ`: with `A = [A₃, a]` the top rows of
/// `H − H_g`, `Jˢ = [J₃ˢ, jˢ; jˢᵀ, m]`, `c = R jˢ` and `k = c + m rP` (so that
/// `J = [R J₃ˢ Rᵀ + rP cᵀ + k rPᵀ, k; kᵀ, m]`), the increment `P − Pᵀ` of
/// `P = (H − H_g) J` has the force `A₃ k + m a` and the moment
/// `Σ_j r_j × q_j + c × (A₃ rP) + rP × (A₃ k) + k × a`, `r_j`, `q_j` the columns of `R` and
/// of `A₃ R J₃ˢ` (the axial vector of `X − Xᵀ` for `X = x yᵀ` is `y × x`).
#[inline(always)]
pub fn phi_step(
    phi_d: &OriginWrench,
    js: &Matrix4<f64>,
    r: &Matrix3<f64>,
    rp: &Vector3<f64>,
    h: &Matrix3x4<f64>,
    g: &Vector3<f64>,
) -> OriginWrench {
    let j3s: Matrix3<f64> = js.fixed_view::<3, 3>(0, 0).into_owned();
    let jv: Vector3<f64> = js.fixed_view::<3, 1>(0, 3).into_owned();
    let m = js[(3, 3)];
    let a3: Matrix3<f64> = h.fixed_view::<3, 3>(0, 0).into_owned();
    let a = Vector3::new(h[(0, 3)] - g.x, h[(1, 3)] - g.y, h[(2, 3)] - g.z);
    let c = r * jv;
    let k = c + rp * m;
    let a3k = a3 * k;
    let qm = a3 * r * j3s;
    let rot = r.column(0).cross(&qm.column(0))
        + r.column(1).cross(&qm.column(1))
        + r.column(2).cross(&qm.column(2));
    let dm = rot + c.cross(&(a3 * rp)) + rp.cross(&a3k) + k.cross(&a);
    OriginWrench {
        force: phi_d.force + a3k + a * m,
        moment: phi_d.moment + dm,
    }
}

/// [`OriginWrench`] in lanes.
#[derive(Clone, Copy)]
pub(crate) struct OriginWrenchLanes<L> {
    pub force: V3<L>,
    pub moment: V3<L>,
}

impl<L: Lanes> OriginWrenchLanes<L> {
    /// [`OriginWrench::at`].
    #[inline(always)]
    pub(crate) fn at(f: &V3<L>, m: &V3<L>, p: &V3<L>) -> Self {
        Self {
            force: *f,
            moment: *m + p.cross(f),
        }
    }

    /// [`OriginWrench::about`].
    #[inline(always)]
    pub(crate) fn about(&self, p: &V3<L>) -> (V3<L>, V3<L>) {
        (self.force, self.moment + self.force.cross(p))
    }
}

/// Frames `first..first + 4` of a series of `H` (top rows) in lanes: the 3×3 block and the
/// fourth column (the last frame repeated past the end).
#[inline(always)]
pub(crate) fn load_h<L: Lanes>(t: L::Token, h: &[Matrix3x4<f64>], first: usize) -> (M3<L>, V3<L>) {
    let m = lanes::load_m34::<L>(t, h, first);
    (
        M3 {
            cols: [
                V3::new(m[0], m[1], m[2]),
                V3::new(m[3], m[4], m[5]),
                V3::new(m[6], m[7], m[8]),
            ],
        },
        V3::new(m[9], m[10], m[11]),
    )
}

/// [`phi_step`] on four frames in lanes (its operations in its order, nalgebra's for the
/// products), so bitwise its result in each lane: `js3` the 3×3 block of `Jˢ`, `jv` its
/// fourth column, `m` the mass (all the same in every lane), `h` as [`load_h`] gives it.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn phi_step_lanes<L: Lanes>(
    phi_d: &OriginWrenchLanes<L>,
    j3s: &M3<L>,
    jv: &V3<L>,
    m: L,
    r: &M3<L>,
    rp: &V3<L>,
    h: &(M3<L>, V3<L>),
    g: &V3<L>,
) -> OriginWrenchLanes<L> {
    let (a3, h4) = h;
    let a = *h4 - *g;
    let c = r.mul_vec(jv);
    let k = c + rp.scale(m);
    let a3k = a3.mul_vec(&k);
    let qm = a3.mul(r).mul(j3s);
    let rot = (r.cols[0].cross(&qm.cols[0]) + r.cols[1].cross(&qm.cols[1]))
        + r.cols[2].cross(&qm.cols[2]);
    let dm = ((rot + c.cross(&a3.mul_vec(rp))) + rp.cross(&a3k)) + k.cross(&a);
    OriginWrenchLanes {
        force: (phi_d.force + a3k) + a.scale(m),
        moment: phi_d.moment + dm,
    }
}

/// `Dynamics_HM` of segments 1..=3 over the frames of `ground` (module docs), into the joint
/// outputs indexed from `ground.start`: segment by segment over the frames, the distal
/// wrench matrix formed again from the previous segment's force and moment at its `rP`,
/// four frames at a time ([`phi_step_lanes`], bitwise [`phi_step`]); `compat` chooses the
/// pseudo-inertia ([`pseudo_inertia`]).
#[inline(always)]
pub(crate) fn recurse<L: Lanes>(
    t: L::Token,
    ground: &Ground<'_>,
    p: [&InertialParameters; 3],
    compat: Compat,
    s: [&SegmentKinematics; 3],
    mut out_f: [&mut [Vector3<f64>]; 3],
    mut out_m: [&mut [Vector3<f64>]; 3],
) {
    let (start, n) = (ground.start, out_f[0].len());
    let js = p.map(|p| pseudo_inertia(p, compat));
    let points = [ground.cop, &s[0].rp[..], &s[1].rp[..]];
    for i in 0..3 {
        let (fd, md, pd, of, om) = stage(i, &mut out_f, &mut out_m, ground, points);
        let si = s[i];
        let js = &js[i];
        let j3s = M3::<L> {
            cols: [
                V3::splat(t, &js.fixed_view::<3, 1>(0, 0).into_owned()),
                V3::splat(t, &js.fixed_view::<3, 1>(0, 1).into_owned()),
                V3::splat(t, &js.fixed_view::<3, 1>(0, 2).into_owned()),
            ],
        };
        let jv = V3::<L>::splat(t, &js.fixed_view::<3, 1>(0, 3).into_owned());
        let (m, gl) = (L::splat(t, js[(3, 3)]), V3::<L>::splat(t, &ground.g));
        for o in (0..n).step_by(WIDTH) {
            let k = start + o;
            lanes::prefetch_ahead(&si.h, k);
            lanes::prefetch_ahead(&si.r, k);
            lanes::prefetch_ahead(&si.rp, k);
            lanes::prefetch_ahead(pd, k);
            lanes::prefetch_ahead(fd, o);
            lanes::prefetch_ahead(md, o);
            let rp = V3::load(t, &si.rp, k);
            let phi = OriginWrenchLanes::at(
                &V3::load(t, fd, o),
                &V3::load(t, md, o),
                &V3::load(t, pd, k),
            );
            let h = load_h(t, &si.h, k);
            let phi = phi_step_lanes(&phi, &j3s, &jv, m, &M3::load(t, &si.r, k), &rp, &h, &gl);
            let (f, mo) = phi.about(&rp);
            f.store(of, o);
            mo.store(om, o);
        }
    }
}

#[cfg(test)]
mod lane_tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn lane_phi_step_is_the_scalar_step_bit_for_bit() {
        use kid3d_simd::{Arr4, Portable};
        let t = Portable;
        let p = InertialParameters {
            mass: 3.7,
            com: Vector3::new(0.01, -0.21, 0.02),
            inertia: Matrix3::new(0.05, 0.001, -0.002, 0.001, 0.01, 0.003, -0.002, 0.003, 0.04),
        };
        let js = pseudo_inertia(&p, Compat::Correct);
        let r: Vec<Matrix3<f64>> = (0..6)
            .map(|i| nalgebra::Rotation3::from_euler_angles(0.3 * i as f64, 0.1, -0.2).into_inner())
            .collect();
        let v = |s: f64| -> Vec<Vector3<f64>> {
            (0..6)
                .map(|i| Vector3::new((s * i as f64).sin(), s.cos(), s - 0.1 * i as f64))
                .collect()
        };
        let (rp, fd, md, pd) = (v(0.3), v(1.7), v(-0.6), v(2.2));
        let h: Vec<Matrix3x4<f64>> = (0..6)
            .map(|i| Matrix3x4::from_fn(|a, b| ((a * 4 + b + i) as f64 * 0.41).cos()))
            .collect();
        let g = Vector3::new(0.0, -9.81, 0.0);
        let j3s: Matrix3<f64> = js.fixed_view::<3, 3>(0, 0).into_owned();
        let jv: Vector3<f64> = js.fixed_view::<3, 1>(0, 3).into_owned();
        let j3l = M3::<Arr4> {
            cols: [0, 1, 2].map(|c| V3::splat(t, &j3s.column(c).into_owned())),
        };
        for first in [0, 4] {
            let phi = OriginWrenchLanes::at(
                &V3::<Arr4>::load(t, &fd, first),
                &V3::load(t, &md, first),
                &V3::load(t, &pd, first),
            );
            let out = phi_step_lanes(
                &phi,
                &j3l,
                &V3::splat(t, &jv),
                Arr4::splat(t, js[(3, 3)]),
                &M3::load(t, &r, first),
                &V3::load(t, &rp, first),
                &load_h(t, &h, first),
                &V3::splat(t, &g),
            );
            let (f, m) = out.about(&V3::load(t, &rp, first));
            let (mut fo, mut mo) = (vec![Vector3::zeros(); 6], vec![Vector3::zeros(); 6]);
            f.store(&mut fo, first);
            m.store(&mut mo, first);
            for k in first..(first + 4).min(6) {
                let phi = OriginWrench::at(&fd[k], &md[k], &pd[k]);
                let s = phi_step(&phi, &js, &r[k], &rp[k], &h[k], &g).about(&rp[k]);
                assert_eq!((fo[k], mo[k]), s, "frame {k}");
            }
        }
    }

    #[test]
    fn lane_rates_are_the_frame_formulas_bit_for_bit() {
        for n in [1, 3, 4, 6, 9] {
            let m = |s: f64| -> Vec<Matrix3x4<f64>> {
                (0..n)
                    .map(|i| Matrix3x4::from_fn(|a, b| ((a * 4 + b + i) as f64 * s).sin()))
                    .collect()
            };
            let (w, h) = (m(0.37), m(-0.91));
            let col = |s: f64| -> [Vec<f64>; 3] {
                std::array::from_fn(|c| (0..n).map(|i| (s * (i + c) as f64).cos()).collect())
            };
            let (rp, rc) = (col(0.2), col(1.3));
            let rp: Vec<Vector3<f64>> = (0..n)
                .map(|i| Vector3::new(rp[0][i], rp[1][i], rp[2][i]))
                .collect();
            for level in kid3d_simd::Level::ALL {
                let zeros = vec![Vector3::zeros(); n];
                let mut out = [zeros.clone(), zeros.clone(), zeros.clone(), zeros];
                let [o0, o1, o2, o3] = &mut out;
                rates_kernel(
                    level,
                    &w,
                    &h,
                    &rp,
                    [&rc[0], &rc[1], &rc[2]],
                    true,
                    o0,
                    o1,
                    o2,
                    o3,
                );
                for i in 0..n {
                    // rC = R rCˢ + rP, in that order
                    let centre = Vector3::new(rc[0][i], rc[1][i], rc[2][i]) + rp[i];
                    let expected = rates_frame(&w[i], &h[i], &centre);
                    assert_eq!(
                        (out[0][i], out[1][i], out[2][i], out[3][i]),
                        expected,
                        "n {n}, frame {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn lane_kernel_is_the_frame_formula_bit_for_bit() {
        // the AVX-512, AVX and portable kernels
        for level in kid3d_simd::Level::ALL {
            {
                for n in [2, 3, 4, 5, 8, 9, 13, 30] {
                    let r: Vec<Matrix3<f64>> = (0..n)
                        .map(|i| {
                            let t = i as f64 * 0.17;
                            Rotation3::from_euler_angles(0.3 * t, -0.2 + t, 0.7 * t.sin())
                                .into_inner()
                        })
                        .collect();
                    let rp: Vec<Vector3<f64>> = (0..n)
                        .map(|i| Vector3::new((0.1 * i as f64).sin(), 0.02 * i as f64, 0.4))
                        .collect();
                    let (mut w, mut hh) =
                        (vec![Matrix3x4::zeros(); n], vec![Matrix3x4::zeros(); n]);
                    velocity_kernel(level, &r, &rp, 100.0, &mut w, &mut hh);
                    for i in 0..n {
                        assert_eq!(
                            (w[i], hh[i]),
                            velocity_frame(n, i, 100.0, &r, &rp),
                            "n {n}, frame {i}"
                        );
                    }
                }
            };
        }
    }
}
