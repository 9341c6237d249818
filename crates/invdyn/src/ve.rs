//! Vectors and Euler angles (`Segment_Kinematics_VE`, `Dynamics_VE`).
//!
//! Kinematics: the fixed-ZYX Euler angles `[φ, θ, ψ]` of `R = Rx(ψ) Ry(θ) Rz(φ)` and their
//! derivatives give the angular velocity and acceleration. With [`Compat::Correct`] the
//! angles are unwrapped over frames and
//!
//! ```text
//! ω = [ψ̇ + φ̇ sin θ;  θ̇ cos ψ − φ̇ sin ψ cos θ;  θ̇ sin ψ + φ̇ cos ψ cos θ],   α = dω/dt
//! ```
//!
//! (see [`angular_velocity`], [`angular_acceleration`]); with [`Compat::Toolbox2016`] the
//! toolbox's `ω = [ψ̇; θ̇; φ̇]`, `α = [ψ̈; θ̈; φ̈]` (defect 3). Both are filtered, then
//! `v = ṙP + ω × R rCˢ` and `a = r̈P + α × R rCˢ + ω × (ω × R rCˢ)` are formed with the
//! filtered `ω`, `α` and filtered.
//!
//! Dynamics (Newton–Euler in the segment frame; Kadaba et al. 1989, Davis et al. 1991,
//! Vaughan, Davis & O'Connor 1999):
//!
//! ```text
//! F_i = m_i (a_i − g) + F_{i−1}
//! M_iˢ = Iˢ αˢ + ωˢ × (Iˢ ωˢ) + M_{i−1}ˢ + rCˢ × F_iˢ + (r_{P,i−1}ˢ − r_{P,i}ˢ − rCˢ) × F_{i−1}ˢ
//! ```
//!
//! where `xˢ = Rᵀ x` and `F_{i−1}, M_{i−1}` is the action of segment `i` on segment `i − 1`
//! at `r_{P,i−1}` (for `i = 1` the ground wrench at the centre of pressure).

use nalgebra::{Matrix3, Vector3};

use kid3d_natcoord::InertialParameters;
use kid3d_rigid::Compat;

use crate::InvDynError;
use crate::common::{CentreOfMass, Ctx, Ground, SegmentScratch, grad, grad2, stage};
use crate::lanes::{self, Lanes, M3, V3, WIDTH, block};
use crate::trig::{atan2, atan2_lanes};
use kid3d_simd::kernel;
use kid3d_simd::memory::FrameBuffer;

/// The kinematics of one body segment by VE (module docs), in ICS.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct SegmentKinematics {
    /// Rotation `R` (SCS → ICS) of the segment's `Tuv` frame (`Extend_Segment_Fields`).
    pub r: Vec<Matrix3<f64>>,
    /// Proximal endpoint `rP` (m).
    pub rp: Vec<Vector3<f64>>,
    /// Angular velocity `ω` (rad/s), filtered.
    pub omega: Vec<Vector3<f64>>,
    /// Angular acceleration `α` (rad/s²), filtered.
    pub alpha: Vec<Vector3<f64>>,
    /// Per frame, the fixed-ZYX Euler angles in row 0 (`[φ, θ, ψ]`, rad), their first and
    /// second time derivatives (unfiltered) in rows 1 and 2, as the toolbox's
    /// `Segment.Euler`. With [`Compat::Correct`] the angles are unwrapped over frames.
    pub euler: Vec<Matrix3<f64>>,
    /// Velocity and acceleration of the centre of mass; `None` for a segment without
    /// inertial parameters.
    pub com: Option<CentreOfMass>,
}

/// Unwraps an angle series in place as MATLAB's `unwrap`: wherever consecutive values
/// differ by more than π, a multiple of 2π is added to that value and all later ones so
/// that the step lies in `[−π, π]`.
///
/// ```
/// use kid3d_invdyn::ve::unwrap;
/// let mut a = vec![3.0, -3.0, -2.9];
/// unwrap(&mut a);
/// approx::assert_relative_eq!(a[1], -3.0 + 2.0 * std::f64::consts::PI, epsilon = 1e-15);
/// approx::assert_relative_eq!(a[2], -2.9 + 2.0 * std::f64::consts::PI, epsilon = 1e-15);
/// ```
pub fn unwrap(x: &mut [f64]) {
    let mut u = Unwrapping::default();
    for xi in x.iter_mut() {
        *xi = u.next(*xi);
    }
}

/// [`unwrap`] one value at a time, for kernels that produce the angles frame by frame: the
/// first value is kept, each later one gets the correction accumulated so far.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Unwrapping {
    /// The previous raw value (`None` before the first).
    prev: Option<f64>,
    /// The sum of the corrections so far.
    correction: f64,
}

impl Unwrapping {
    /// The unwrapped value of the next raw value `raw`.
    #[inline(always)]
    pub(crate) fn next(&mut self, raw: f64) -> f64 {
        let out = match self.prev {
            None => raw,
            Some(prev) => {
                self.correction += unwrap_step(raw - prev);
                raw + self.correction
            }
        };
        self.prev = Some(raw);
        out
    }

    /// The first `count` values of `raw` unwrapped in order (the others kept as they are).
    #[inline(always)]
    pub(crate) fn block(&mut self, raw: [f64; WIDTH], count: usize) -> [f64; WIDTH] {
        let mut out = raw;
        for o in out.iter_mut().take(count) {
            *o = self.next(*o);
        }
        out
    }

    /// [`Unwrapping::block`] of four lanes. When the block follows a first value and every
    /// step in it (from the previous value) is below π in magnitude, no correction changes
    /// (`unwrap_step` is 0, and adding 0 keeps the sum's bits: it is never −0), so each
    /// value is `raw + correction`, computed in lanes; otherwise one value at a time.
    #[inline(always)]
    pub(crate) fn lanes<L: Lanes>(&mut self, raw: L, count: usize) -> L {
        let t = raw.token();
        let a = raw.to_array();
        if let Some(prev) = self.prev
            && count == WIDTH
        {
            let before = L::from_array(t, [prev, a[0], a[1], a[2]]);
            if L::all((raw - before).abs().lt(L::splat(t, std::f64::consts::PI))) {
                self.prev = Some(a[3]);
                return raw + self.correction;
            }
        }
        L::from_array(t, self.block(a, count))
    }
}

/// The correction MATLAB's `unwrap` adds for a step `d`: `0` when `|d| < π`, else
/// `dps − d` with `dps = mod(d + π, 2π) − π` (`π` kept for positive steps of `±π`).
#[inline]
fn unwrap_step(d: f64) -> f64 {
    use std::f64::consts::PI;
    if d.abs() < PI {
        return 0.0;
    }
    let two_pi = 2.0 * PI;
    let mut dps = (d + PI) - ((d + PI) / two_pi).floor() * two_pi - PI;
    if dps == -PI && d > 0.0 {
        dps = PI;
    }
    dps - d
}

/// Angular velocity in ICS from fixed-ZYX Euler angles `e = [φ, θ, ψ]` and their rates
/// `ė` (`R = Rx(ψ) Ry(θ) Rz(φ)`):
/// `ω = ψ̇ X + θ̇ Rx(ψ) Y + φ̇ Rx(ψ) Ry(θ) Z
///    = [ψ̇ + φ̇ sθ;  θ̇ cψ − φ̇ sψ cθ;  θ̇ sψ + φ̇ cψ cθ]`.
///
/// ```
/// use nalgebra::Vector3;
/// use kid3d_invdyn::ve::angular_velocity;
/// // a pure rate of ψ is a rotation about X
/// let w = angular_velocity(&Vector3::new(0.3, 0.2, 0.1), &Vector3::new(0.0, 0.0, 2.0));
/// approx::assert_relative_eq!(w, Vector3::new(2.0, 0.0, 0.0), epsilon = 1e-15);
/// ```
#[inline]
pub fn angular_velocity(e: &Vector3<f64>, de: &Vector3<f64>) -> Vector3<f64> {
    Trig::of_angles(e).omega(de)
}

/// Angular acceleration in ICS, the time derivative of [`angular_velocity`], from the
/// angles `e = [φ, θ, ψ]`, their rates `ė` and second derivatives `ë`:
///
/// ```text
/// α = [ψ̈ + φ̈ sθ + φ̇ θ̇ cθ;
///      θ̈ cψ − θ̇ ψ̇ sψ − φ̈ sψ cθ − φ̇ ψ̇ cψ cθ + φ̇ θ̇ sψ sθ;
///      θ̈ sψ + θ̇ ψ̇ cψ + φ̈ cψ cθ − φ̇ ψ̇ sψ cθ − φ̇ θ̇ cψ sθ]
/// ```
#[inline]
pub fn angular_acceleration(
    e: &Vector3<f64>,
    de: &Vector3<f64>,
    dde: &Vector3<f64>,
) -> Vector3<f64> {
    Trig::of_angles(e).alpha(de, dde)
}

/// `sin θ, cos θ, sin ψ, cos ψ` of fixed-ZYX angles.
#[derive(Clone, Copy)]
struct Trig {
    st: f64,
    ct: f64,
    ss: f64,
    cs: f64,
}

impl Trig {
    #[inline]
    fn of_angles(e: &Vector3<f64>) -> Self {
        let (st, ct) = e[1].sin_cos();
        let (ss, cs) = e[2].sin_cos();
        Self { st, ct, ss, cs }
    }

    /// From `R = Rx(ψ) Ry(θ) Rz(φ)` directly (`R13 = sθ`, `R23 = −sψ cθ`, `R33 = cψ cθ`,
    /// `cθ ≥ 0`): the sines and cosines of [`kid3d_rigid::euler::Sequence::FixedZYX`]'s angles of `R` (hence of
    /// the unwrapped angles), to rounding, without trigonometric calls.
    #[inline]
    fn of_rotation(r: &Matrix3<f64>) -> Self {
        let st = r[(0, 2)].clamp(-1.0, 1.0);
        let ct = (r[(1, 2)] * r[(1, 2)] + r[(2, 2)] * r[(2, 2)]).sqrt();
        if ct > 0.0 {
            Self {
                st,
                ct,
                ss: -r[(1, 2)] / ct,
                cs: r[(2, 2)] / ct,
            }
        } else {
            Self {
                st,
                ct,
                ss: 0.0,
                cs: 1.0,
            }
        }
    }

    #[inline]
    fn omega(&self, de: &Vector3<f64>) -> Vector3<f64> {
        let Self { st, ct, ss, cs } = *self;
        let (dp, dt, ds) = (de[0], de[1], de[2]);
        Vector3::new(ds + dp * st, dt * cs - dp * ss * ct, dt * ss + dp * cs * ct)
    }

    #[inline]
    fn alpha(&self, de: &Vector3<f64>, dde: &Vector3<f64>) -> Vector3<f64> {
        let Self { st, ct, ss, cs } = *self;
        let (dp, dt, ds) = (de[0], de[1], de[2]);
        let (ddp, ddt, dds) = (dde[0], dde[1], dde[2]);
        Vector3::new(
            dds + ddp * st + dp * dt * ct,
            ddt * cs - dt * ds * ss - ddp * ss * ct - dp * ds * cs * ct + dp * dt * ss * st,
            ddt * ss + dt * ds * cs + ddp * cs * ct - dp * ds * ss * ct - dp * dt * cs * st,
        )
    }
}

/// [`Trig`] of four frames in lanes (the same arithmetic, bitwise).
struct TrigLanes<L> {
    st: L,
    ct: L,
    ss: L,
    cs: L,
}

impl<L: Lanes> TrigLanes<L> {
    /// [`Trig::of_rotation`] from `R₁₃, R₂₃, R₃₃`.
    #[inline(always)]
    fn of_rotation(r13: L, r23: L, r33: L) -> Self {
        let t = r13.token();
        // clamp(x, −1, 1) with clamp's NaN (kept) and order (max then min)
        let (lo, hi) = (L::splat(t, -1.0), L::splat(t, 1.0));
        let st = L::select(r13.lt(lo), lo, r13);
        let st = L::select(hi.lt(st), hi, st);
        let ct = (r23 * r23 + r33 * r33).sqrt();
        let pos = L::splat(t, 0.0).lt(ct);
        Self {
            st,
            ct,
            ss: L::select(pos, -r23 / ct, L::splat(t, 0.0)),
            cs: L::select(pos, r33 / ct, L::splat(t, 1.0)),
        }
    }

    /// [`Trig::omega`].
    #[inline(always)]
    fn omega(&self, de: &[L; 3]) -> V3<L> {
        let Self { st, ct, ss, cs } = *self;
        let [dp, dt, ds] = *de;
        V3::new(ds + dp * st, dt * cs - dp * ss * ct, dt * ss + dp * cs * ct)
    }

    /// [`Trig::alpha`].
    #[inline(always)]
    fn alpha(&self, de: &[L; 3], dde: &[L; 3]) -> V3<L> {
        let Self { st, ct, ss, cs } = *self;
        let [dp, dt, ds] = *de;
        let [ddp, ddt, dds] = *dde;
        V3::new(
            dds + ddp * st + dp * dt * ct,
            ddt * cs - dt * ds * ss - ddp * ss * ct - dp * ds * cs * ct + dp * dt * ss * st,
            ddt * ss + dt * ds * cs + ddp * cs * ct - dp * ds * ss * ct - dp * dt * cs * st,
        )
    }
}

/// [`kid3d_rigid::euler::Sequence::FixedZYX`]'s angles of `r`, `[atan2(−R₁₂, R₁₁), atan2(R₁₃, √(R₂₃² + R₃₃²)),
/// atan2(−R₂₃, R₃₃)]` (the second equal to `asin R₁₃` for a rotation, and better
/// conditioned near ±90°), with the crate's fast `atan2`.
///
/// The reference of [`fixed_zyx_angles_lanes`] in the tests.
#[cfg_attr(not(test), allow(dead_code))]
#[inline]
pub(crate) fn fixed_zyx_angles(r: &Matrix3<f64>) -> Vector3<f64> {
    let e = |i: usize, j: usize| r[(i - 1, j - 1)];
    let ct = (e(2, 3) * e(2, 3) + e(3, 3) * e(3, 3)).sqrt();
    Vector3::new(
        atan2(-e(1, 2), e(1, 1)),
        atan2(e(1, 3), ct),
        atan2(-e(2, 3), e(3, 3)),
    )
}

/// [`fixed_zyx_angles`] of four rotations in lanes: bitwise its result in each lane.
#[inline(always)]
pub(crate) fn fixed_zyx_angles_lanes<L: Lanes>(r: &M3<L>) -> V3<L> {
    let e = |i: usize, j: usize| r.at(i - 1, j - 1);
    let ct = (e(2, 3) * e(2, 3) + e(3, 3) * e(3, 3)).sqrt();
    V3::new(
        atan2_lanes(-e(1, 2), e(1, 1)),
        atan2_lanes(e(1, 3), ct),
        atan2_lanes(-e(2, 3), e(3, 3)),
    )
}

/// `Segment_Kinematics_VE` for one segment (module docs), `k.r` and `k.rp` computed: fills
/// `omega`, `alpha`, `euler` and, with a centre of mass, `com`.
pub(crate) fn kinematics(
    k: &mut SegmentKinematics,
    com: Option<&Vector3<f64>>,
    ctx: &Ctx,
    segment: usize,
    scratch: &mut SegmentScratch,
) -> Result<(), InvDynError> {
    let n = k.r.len();
    // the angles of each R, computed with it, unwrapped with `Compat::Correct`
    // (by the dispatcher, with `R`: `crate::kinematics`)
    let correct = ctx.compat == Compat::Correct;
    let [phi, theta, psi] = &scratch.columns.angles;
    assert!(phi.len() == n && theta.len() == n && psi.len() == n);
    for s in [&mut k.omega, &mut k.alpha] {
        s.resize_frames(n);
    }
    k.euler.resize_frames(n);
    rates_kernel(
        ctx.level,
        [phi, theta, psi],
        &k.r,
        ctx.inv_dt,
        correct,
        &mut k.omega,
        &mut k.alpha,
        &mut k.euler,
    );
    ctx.smooth(
        [&mut k.omega, &mut k.alpha],
        &mut scratch.filter,
        segment,
        "angular velocity and acceleration",
    )?;
    // with a centre of mass, `R rCˢ` is in `scratch.columns.rc` (written with `R`)
    if com.is_some() {
        let [v, a] = CentreOfMass::outputs(&mut k.com, true, n);
        let [c0, c1, c2] = &scratch.columns.rc;
        com_kernel(
            ctx.level,
            &k.rp,
            [c0, c1, c2],
            &k.omega,
            &k.alpha,
            ctx.inv_dt,
            v,
            a,
        );
        ctx.smooth(
            [v, a],
            &mut scratch.filter,
            segment,
            "centre of mass velocity and acceleration",
        )?;
    } else {
        k.com = None;
    }
    Ok(())
}

/// `ω`, `α` and `Segment.Euler` of frame `i` from the angles `e` (given by frame), their
/// `gradient` and `gradient(gradient)`, and `R` (scalar; the ends of the series).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn rates_frame(
    n: usize,
    i: usize,
    h: f64,
    at: impl Fn(usize) -> Vector3<f64>,
    r: &Matrix3<f64>,
    correct: bool,
) -> (Vector3<f64>, Vector3<f64>, Matrix3<f64>) {
    let ei = at(i);
    let de = grad(n, i, h, &at);
    let dde = grad2(n, i, h, &at);
    let (omega, alpha) = if correct {
        let trig = Trig::of_rotation(r);
        (trig.omega(&de), trig.alpha(&de, &dde))
    } else {
        (
            Vector3::new(de[2], de[1], de[0]),
            Vector3::new(dde[2], dde[1], dde[0]),
        )
    };
    let euler = Matrix3::from_rows(&[ei.transpose(), de.transpose(), dde.transpose()]);
    (omega, alpha, euler)
}

kernel! {
    /// `ω`, `α` and `Segment.Euler` of every frame from the angle series `e` (`φ, θ, ψ`)
    /// and the rotations `r`: four frames at a time inside, where the central differences
    /// apply ([`rates_frame`]'s arithmetic in lanes), frame by frame at the ends.
    fn rates_kernel<L>(t; e: [&[f64]; 3],
        r: &[Matrix3<f64>],
        h: f64,
        correct: bool,
        omega: &mut [Vector3<f64>],
        alpha: &mut [Vector3<f64>],
        euler: &mut [Matrix3<f64>],
    ) {
        let n = r.len();
        let at = |j: usize| Vector3::new(e[0][j], e[1][j], e[2][j]);
        let mut scalar = |i: usize| {
            (omega[i], alpha[i], euler[i]) = rates_frame(n, i, h, at, &r[i], correct);
        };
        let (inner_end, edges) = lanes::interior_blocks(n);
        for i in edges {
            scalar(i);
        }
        let h2 = 0.5 * h;
        for i in (2..inner_end).step_by(WIDTH) {
            for c in e {
                lanes::prefetch_ahead(c, i + 2);
            }
            lanes::prefetch_ahead(r, i);
            let x0 = V3::<L>::load_columns(t, &e, i);
            let (d1, d2) = V3::<L>::differences(t, &e, i, h2);
            let (ei, de, dde) = ([x0.x, x0.y, x0.z], [d1.x, d1.y, d1.z], [d2.x, d2.y, d2.z]);
            let (w, a) = if correct {
                let b = block(r, i);
                let r13 = L::from_fn(t, |l| b[l][(0, 2)]);
                let r23 = L::from_fn(t, |l| b[l][(1, 2)]);
                let r33 = L::from_fn(t, |l| b[l][(2, 2)]);
                let trig = TrigLanes::of_rotation(r13, r23, r33);
                (trig.omega(&de), trig.alpha(&de, &dde))
            } else {
                (
                    V3::new(de[2], de[1], de[0]),
                    V3::new(dde[2], dde[1], dde[0]),
                )
            };
            w.store(omega, i);
            a.store(alpha, i);
            let (ei, de, dde) = (
                [ei[0].to_array(), ei[1].to_array(), ei[2].to_array()],
                [de[0].to_array(), de[1].to_array(), de[2].to_array()],
                [dde[0].to_array(), dde[1].to_array(), dde[2].to_array()],
            );
            for (l, m) in euler[i..i + WIDTH].iter_mut().enumerate() {
                *m = Matrix3::new(
                    ei[0][l], ei[1][l], ei[2][l], //
                    de[0][l], de[1][l], de[2][l], //
                    dde[0][l], dde[1][l], dde[2][l],
                );
            }
        }
    }
}

kernel! {
    /// `v = ṙP + ω × R rCˢ` and `a = r̈P + α × R rCˢ + ω × (ω × R rCˢ)` of every frame
    /// (module docs), four frames at a time inside, frame by frame at the ends.
    fn com_kernel<L>(t; rp: &[Vector3<f64>],
        rc: [&[f64]; 3],
        omega: &[Vector3<f64>],
        alpha: &[Vector3<f64>],
        h: f64,
        v: &mut [Vector3<f64>],
        a: &mut [Vector3<f64>],
    ) {
        let n = omega.len();
        let at = |j: usize| rp[j];
        let (inner_end, edges) = lanes::interior_blocks(n);
        for i in edges {
            let rc = Vector3::new(rc[0][i], rc[1][i], rc[2][i]);
            let (w, al) = (omega[i], alpha[i]);
            v[i] = grad(n, i, h, at) + w.cross(&rc);
            a[i] = grad2(n, i, h, at) + al.cross(&rc) + w.cross(&w.cross(&rc));
        }
        for i in (2..inner_end).step_by(WIDTH) {
            lanes::prefetch_ahead(rp, i + 2);
            for c in rc {
                lanes::prefetch_ahead(c, i);
            }
            lanes::prefetch_ahead(omega, i);
            lanes::prefetch_ahead(alpha, i);
            let (d1, d2) = V3::<L>::differences_of(t, rp, i, 0.5 * h);
            let rc = V3::load_columns(t, &rc, i);
            let (w, al) = (V3::load(t, omega, i), V3::load(t, alpha, i));
            (d1 + w.cross(&rc)).store(v, i);
            ((d2 + al.cross(&rc)) + w.cross(&w.cross(&rc))).store(a, i);
        }
    }
}

/// A segment's inertial parameters in lanes (every lane the same), for
/// [`newton_euler_lanes`].
pub(crate) struct InertiaLanes<L> {
    mass: L,
    com: V3<L>,
    inertia: M3<L>,
}

impl<L: Lanes> InertiaLanes<L> {
    #[inline(always)]
    pub(crate) fn new(t: L::Token, p: &InertialParameters) -> Self {
        let col = |c: usize| p.inertia.column(c).into_owned();
        Self {
            mass: L::splat(t, p.mass),
            com: V3::splat(t, &p.com),
            inertia: M3 {
                cols: [
                    V3::splat(t, &col(0)),
                    V3::splat(t, &col(1)),
                    V3::splat(t, &col(2)),
                ],
            },
        }
    }
}

/// [`newton_euler`] on four frames in lanes: its operations in its order (nalgebra's for
/// the products), so bitwise its result in each lane.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn newton_euler_lanes<L: Lanes>(
    p: &InertiaLanes<L>,
    r: &M3<L>,
    rp: &V3<L>,
    omega: &V3<L>,
    alpha: &V3<L>,
    a: &V3<L>,
    f_d: &V3<L>,
    m_d: &V3<L>,
    rp_d: &V3<L>,
    g: &V3<L>,
) -> (V3<L>, V3<L>) {
    let f = (*a - *g).scale(p.mass) + *f_d;
    let ia = r.mul_vec(&p.inertia.mul_vec(&r.tr_mul_vec(alpha)));
    let iw = r.mul_vec(&p.inertia.mul_vec(&r.tr_mul_vec(omega)));
    let c = r.mul_vec(&p.com);
    let m = (((ia + omega.cross(&iw)) + *m_d) + c.cross(&f)) + ((*rp_d - *rp) - c).cross(f_d);
    (f, m)
}

/// One step of `Dynamics_VE` (module docs): the joint force and moment at the proximal
/// endpoint `rp` of a segment (ICS), from its inertial parameters `p`, rotation `r`,
/// kinematics `omega`, `alpha`, `a` (ICS), the distal wrench `(f_d, m_d)` (action of this
/// segment on the distal one at `rp_d`) and gravity `g`.
///
/// ```
/// use nalgebra::{Matrix3, Vector3};
/// use kid3d_natcoord::InertialParameters;
/// use kid3d_invdyn::ve::newton_euler;
/// // at rest, no distal load: the joint carries the weight, and its moment about rP
/// let p = InertialParameters {
///     mass: 2.0,
///     com: Vector3::new(0.1, 0.0, 0.0),
///     inertia: Matrix3::identity() * 0.01,
/// };
/// let (r, z) = (Matrix3::identity(), Vector3::zeros());
/// let g = Vector3::new(0.0, -9.81, 0.0);
/// let (f, m) = newton_euler(&p, &r, &z, &z, &z, &z, &z, &z, &z, &g);
/// approx::assert_relative_eq!(f, Vector3::new(0.0, 19.62, 0.0), epsilon = 1e-12);
/// approx::assert_relative_eq!(m, Vector3::new(0.0, 0.0, 1.962), epsilon = 1e-12);
/// ```
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn newton_euler(
    p: &InertialParameters,
    r: &Matrix3<f64>,
    rp: &Vector3<f64>,
    omega: &Vector3<f64>,
    alpha: &Vector3<f64>,
    a: &Vector3<f64>,
    f_d: &Vector3<f64>,
    m_d: &Vector3<f64>,
    rp_d: &Vector3<f64>,
    g: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    // The toolbox works in the segment frame (xˢ = Rᵀ x); the same equation in ICS needs
    // fewer products: M = R(Iˢ Rᵀα) + ω × R(Iˢ Rᵀω) + M_d + c × F + (r_d − r_P − c) × F_d.
    let f = (a - g) * p.mass + f_d;
    let rt = r.transpose();
    let ia = r * (p.inertia * (rt * alpha));
    let iw = r * (p.inertia * (rt * omega));
    let c = r * p.com;
    let m = ia + omega.cross(&iw) + m_d + c.cross(&f) + (rp_d - rp - c).cross(f_d);
    (f, m)
}

/// What the Newton–Euler recursion reads of a segment's kinematics (VE's, or WQ's with the
/// rotation of its quaternions): `rP`, `ω`, `α`, the centre of mass's `a`, and `R` four
/// frames at a time.
pub(crate) trait NewtonEulerInputs {
    /// `rP`, `ω`, `α`, `a` of the centre of mass.
    ///
    /// # Panics
    /// When the segment has no centre-of-mass kinematics (the dispatcher checks it).
    fn series(&self) -> [&[Vector3<f64>]; 4];
    /// Asks the cache for the frames of `R` (or what it is made of) four from `first`.
    fn prefetch_rotation(&self, first: usize);
    /// `R` of frames `first..first + 4`.
    fn rotation<L: Lanes>(&self, t: L::Token, first: usize) -> M3<L>;
}

/// `[rP, ω, α, a]` for [`NewtonEulerInputs::series`], `a` that of the centre of mass `com`.
///
/// # Panics
/// Without a centre of mass.
#[inline(always)]
pub(crate) fn newton_euler_series<'a>(
    rp: &'a [Vector3<f64>],
    omega: &'a [Vector3<f64>],
    alpha: &'a [Vector3<f64>],
    com: &'a Option<CentreOfMass>,
) -> [&'a [Vector3<f64>]; 4] {
    let a = &com.as_ref().expect("checked: a centre of mass").a;
    [rp, omega, alpha, a]
}

impl NewtonEulerInputs for SegmentKinematics {
    #[inline(always)]
    fn series(&self) -> [&[Vector3<f64>]; 4] {
        newton_euler_series(&self.rp, &self.omega, &self.alpha, &self.com)
    }
    #[inline(always)]
    fn prefetch_rotation(&self, first: usize) {
        lanes::prefetch_ahead(&self.r, first);
    }
    #[inline(always)]
    fn rotation<L: Lanes>(&self, t: L::Token, first: usize) -> M3<L> {
        M3::load(t, &self.r, first)
    }
}

/// `Dynamics_VE` of segments 1..=3 over the frames of `ground` (module docs), into the joint
/// outputs indexed from `ground.start`: segment by segment over the frames, the distal
/// wrench read back from the previous segment's output (about ten memory streams at a time
/// instead of thirty, which the hardware prefetchers follow), four frames at a time
/// ([`newton_euler_lanes`], bitwise [`newton_euler`]). WQ runs it with its own rotations.
#[inline(always)]
pub(crate) fn recurse<L: Lanes, S: NewtonEulerInputs>(
    t: L::Token,
    ground: &Ground<'_>,
    p: [&InertialParameters; 3],
    s: [&S; 3],
    mut out_f: [&mut [Vector3<f64>]; 3],
    mut out_m: [&mut [Vector3<f64>]; 3],
) {
    let (start, n) = (ground.start, out_f[0].len());
    let points = [ground.cop, s[0].series()[0], s[1].series()[0]];
    for i in 0..3 {
        let (fd, md, pd, of, om) = stage(i, &mut out_f, &mut out_m, ground, points);
        let si = s[i];
        let [rp, omega, alpha, a] = si.series();
        let pl = InertiaLanes::<L>::new(t, p[i]);
        let gl = V3::<L>::splat(t, &ground.g);
        for o in (0..n).step_by(WIDTH) {
            let k = start + o;
            si.prefetch_rotation(k);
            for x in [rp, omega, alpha, a, pd] {
                lanes::prefetch_ahead(x, k);
            }
            lanes::prefetch_ahead(fd, o);
            lanes::prefetch_ahead(md, o);
            let (f, m) = newton_euler_lanes(
                &pl,
                &si.rotation(t, k),
                &V3::load(t, rp, k),
                &V3::load(t, omega, k),
                &V3::load(t, alpha, k),
                &V3::load(t, a, k),
                &V3::load(t, fd, o),
                &V3::load(t, md, o),
                &V3::load(t, pd, k),
                &gl,
            );
            f.store(of, o);
            m.store(om, o);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn rotations(n: usize) -> Vec<Matrix3<f64>> {
        (0..n)
            .map(|i| {
                let t = i as f64;
                let axis = Vector3::new((0.7 * t).sin(), (1.3 * t).cos(), 0.4 + 0.1 * t);
                Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), 0.37 * t - 3.0)
                    .into_inner()
            })
            .collect()
    }

    #[test]
    fn lane_kernels_are_the_frame_formulas_bit_for_bit() {
        // the AVX-512, AVX and portable kernels
        for level in kid3d_simd::Level::ALL {
            {
                for n in [2, 3, 4, 5, 7, 8, 9, 10, 13, 40] {
                    let r = rotations(n);
                    let e: [Vec<f64>; 3] =
                        std::array::from_fn(|c| r.iter().map(|m| fixed_zyx_angles(m)[c]).collect());
                    let rp: Vec<Vector3<f64>> = (0..n)
                        .map(|i| Vector3::new((0.2 * i as f64).sin(), 0.01 * (i * i) as f64, 0.3))
                        .collect();
                    let com = Vector3::new(0.01, -0.2, 0.03);
                    let h = 100.0;
                    for correct in [true, false] {
                        let (mut w, mut a) = (vec![Vector3::zeros(); n], vec![Vector3::zeros(); n]);
                        let mut eu = vec![Matrix3::zeros(); n];
                        rates_kernel(
                            level,
                            [&e[0], &e[1], &e[2]],
                            &r,
                            h,
                            correct,
                            &mut w,
                            &mut a,
                            &mut eu,
                        );
                        let at = |j: usize| Vector3::new(e[0][j], e[1][j], e[2][j]);
                        for i in 0..n {
                            let (ws, as_, es) = rates_frame(n, i, h, at, &r[i], correct);
                            assert_eq!((w[i], a[i], eu[i]), (ws, as_, es), "n {n}, frame {i}");
                        }
                        let (mut v, mut acc) =
                            (vec![Vector3::zeros(); n], vec![Vector3::zeros(); n]);
                        let rcs: [Vec<f64>; 3] =
                            std::array::from_fn(|c| r.iter().map(|m| (m * com)[c]).collect());
                        com_kernel(
                            level,
                            &rp,
                            [&rcs[0], &rcs[1], &rcs[2]],
                            &w,
                            &a,
                            h,
                            &mut v,
                            &mut acc,
                        );
                        let at = |j: usize| rp[j];
                        for i in 0..n {
                            let rc = r[i] * com;
                            let vs = grad(n, i, h, at) + w[i].cross(&rc);
                            let as_ =
                                grad2(n, i, h, at) + a[i].cross(&rc) + w[i].cross(&w[i].cross(&rc));
                            assert_eq!((v[i], acc[i]), (vs, as_), "n {n}, frame {i}");
                        }
                    }
                }
            };
        }
    }

    #[test]
    fn lane_newton_euler_is_the_scalar_step_bit_for_bit() {
        use kid3d_simd::{Arr4, Portable};
        let t = Portable;
        let p = InertialParameters {
            mass: 3.7,
            com: Vector3::new(0.01, -0.21, 0.02),
            inertia: Matrix3::new(0.05, 0.001, -0.002, 0.001, 0.01, 0.003, -0.002, 0.003, 0.04),
        };
        let r = rotations(6);
        let v = |s: f64| -> Vec<Vector3<f64>> {
            (0..6)
                .map(|i| {
                    Vector3::new(
                        (s * i as f64).sin(),
                        (s + 0.3 * i as f64).cos(),
                        s - 0.1 * i as f64,
                    )
                })
                .collect()
        };
        let (rp, w, al, a, fd, md, pd) = (v(0.3), v(1.1), v(-2.0), v(0.7), v(5.0), v(-0.4), v(0.9));
        let g = Vector3::new(0.0, -9.81, 0.0);
        for first in [0, 4] {
            let (f, m) = newton_euler_lanes::<Arr4>(
                &InertiaLanes::new(t, &p),
                &M3::load(t, &r, first),
                &V3::load(t, &rp, first),
                &V3::load(t, &w, first),
                &V3::load(t, &al, first),
                &V3::load(t, &a, first),
                &V3::load(t, &fd, first),
                &V3::load(t, &md, first),
                &V3::load(t, &pd, first),
                &V3::splat(t, &g),
            );
            let (mut fo, mut mo) = (vec![Vector3::zeros(); 6], vec![Vector3::zeros(); 6]);
            f.store(&mut fo, first);
            m.store(&mut mo, first);
            for k in first..(first + 4).min(6) {
                let s = newton_euler(
                    &p, &r[k], &rp[k], &w[k], &al[k], &a[k], &fd[k], &md[k], &pd[k], &g,
                );
                assert_eq!((fo[k], mo[k]), s, "frame {k}");
            }
        }
    }

    #[test]
    fn lane_angles_are_the_scalar_angles_bit_for_bit() {
        let rs: Vec<Matrix3<f64>> = rotations(23)
            .into_iter()
            .chain([Matrix3::identity(), -Matrix3::identity()])
            .collect();
        for first in (0..rs.len()).step_by(4) {
            let e = fixed_zyx_angles_lanes(&M3::<kid3d_simd::Arr4>::load(
                kid3d_simd::Portable,
                &rs,
                first,
            ));
            let mut out = vec![Vector3::zeros(); rs.len()];
            e.store(&mut out, first);
            for k in first..(first + 4).min(rs.len()) {
                let s = fixed_zyx_angles(&rs[k]);
                assert_eq!(out[k].map(f64::to_bits), s.map(f64::to_bits), "frame {k}");
            }
        }
    }
}
