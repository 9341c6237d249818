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
use crate::kinematics::{Ctx, SegmentKinematics, SegmentScratch, grad, grad2};
use crate::trig::atan2;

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
    let mut correction = 0.0;
    let Some(&first) = x.first() else { return };
    let mut prev = first;
    for xi in x.iter_mut().skip(1) {
        let raw = *xi;
        correction += unwrap_step(raw - prev);
        prev = raw;
        *xi = raw + correction;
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

/// [`kid3d_rigid::euler::Sequence::FixedZYX`]'s angles of `r`, `[atan2(−R₁₂, R₁₁), atan2(R₁₃, √(R₂₃² + R₃₃²)),
/// atan2(−R₂₃, R₃₃)]` (the second equal to `asin R₁₃` for a rotation, and better
/// conditioned near ±90°), with the crate's fast `atan2`.
#[inline]
fn fixed_zyx_angles(r: &Matrix3<f64>) -> Vector3<f64> {
    let e = |i: usize, j: usize| r[(i - 1, j - 1)];
    let ct = (e(2, 3) * e(2, 3) + e(3, 3) * e(3, 3)).sqrt();
    Vector3::new(
        atan2(-e(1, 2), e(1, 1)),
        atan2(e(1, 3), ct),
        atan2(-e(2, 3), e(3, 3)),
    )
}

/// Unwraps each component of a series of angle triples (see [`unwrap`]).
fn unwrap3(x: &mut [Vector3<f64>]) {
    let Some(&first) = x.first() else { return };
    let mut prev = first;
    let mut correction = Vector3::zeros();
    for xi in x.iter_mut().skip(1) {
        let raw = *xi;
        for c in 0..3 {
            correction[c] += unwrap_step(raw[c] - prev[c]);
        }
        prev = raw;
        *xi = raw + correction;
    }
}

/// `Segment_Kinematics_VE` for one segment (module docs). Fills `omega`, `alpha`, `euler`
/// and, with a centre of mass, `v`, `a`.
pub(crate) fn kinematics(
    k: &mut SegmentKinematics,
    com: Option<&Vector3<f64>>,
    ctx: &Ctx,
    segment: usize,
    scratch: &mut SegmentScratch,
) -> Result<(), InvDynError> {
    let n = k.r.len();
    let h = ctx.inv_dt;
    let e = &mut scratch.angles;
    e.clear();
    e.extend(k.r.iter().map(fixed_zyx_angles));
    let correct = ctx.compat == Compat::Correct;
    if correct {
        unwrap3(e);
    }
    let e = &*e;
    let at = |j: usize| e[j];
    k.omega.reserve(n);
    k.alpha.reserve(n);
    k.euler.reserve(n);
    for (i, (ei, r)) in e.iter().zip(&k.r).enumerate() {
        let de = grad(n, i, h, at);
        let dde = grad2(n, i, h, at);
        if correct {
            let trig = Trig::of_rotation(r);
            k.omega.push(trig.omega(&de));
            k.alpha.push(trig.alpha(&de, &dde));
        } else {
            k.omega.push(Vector3::new(de[2], de[1], de[0]));
            k.alpha.push(Vector3::new(dde[2], dde[1], dde[0]));
        }
        k.euler.push(Matrix3::from_rows(&[
            ei.transpose(),
            de.transpose(),
            dde.transpose(),
        ]));
    }
    ctx.smooth(
        [&mut k.omega, &mut k.alpha],
        &mut scratch.filter,
        segment,
        "angular velocity and acceleration",
    )?;
    if let Some(com) = com {
        let rp = &k.rp;
        let at = |j: usize| rp[j];
        k.v.reserve(n);
        k.a.reserve(n);
        for i in 0..n {
            let rc = k.r[i] * com;
            let (w, al) = (k.omega[i], k.alpha[i]);
            k.v.push(grad(n, i, h, at) + w.cross(&rc));
            k.a.push(grad2(n, i, h, at) + al.cross(&rc) + w.cross(&w.cross(&rc)));
        }
        ctx.smooth(
            [&mut k.v, &mut k.a],
            &mut scratch.filter,
            segment,
            "centre of mass velocity and acceleration",
        )?;
    }
    Ok(())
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
