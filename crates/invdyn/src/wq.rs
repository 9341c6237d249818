//! Wrenches and quaternions (`Segment_Kinematics_WQ`, `Dynamics_WQ`; Dumas, Aissaoui &
//! de Guise 2004, *Comput Methods Biomech Biomed Engin* 7(3):159–66).
//!
//! Kinematics from the unit quaternion `q` of `R` and `q̄ = q⁻¹` (`⊗` the quaternion
//! product, `vec` the vector part, `[0; x]` a pure quaternion):
//!
//! ```text
//! ω = vec(2 q̇ ⊗ q̄)                      α = vec(2 (q̈ ⊗ q̄ + q̇ ⊗ dq̄/dt))
//! v = ṙP + vec(q̇ ⊗ [0; rCˢ] ⊗ q̄ + q ⊗ [0; rCˢ] ⊗ dq̄/dt)
//! a = r̈P + vec(q̈ ⊗ [0; rCˢ] ⊗ q̄ + 2 q̇ ⊗ [0; rCˢ] ⊗ dq̄/dt + q ⊗ [0; rCˢ] ⊗ d²q̄/dt²)
//! ```
//!
//! each filtered after differentiation. With [`Compat::Correct`](kid3d_rigid::Compat::Correct) `q` represents `R` in every
//! frame; with [`Compat::Toolbox2016`](kid3d_rigid::Compat::Toolbox2016) it reproduces the toolbox's `R2q_array3` (defect 1).
//!
//! Dynamics (wrench notation), with `R = R(q)`, `I = R Iˢ Rᵀ`, `c = R rCˢ`:
//!
//! ```text
//! [F_i]   [m E   0] [a_i − g]   [     0     ]   [E                   0] [F_{i−1}]
//! [M_i] = [m c̃   I] [  α_i  ] + [ω × (I ω)] + [(r_{P,i−1} − r_{P,i})~ E] [M_{i−1}]
//! ```
//!
//! This is the Newton–Euler step of VE written in wrench form; the recursion evaluates it by
//! [`crate::ve::newton_euler`] with `R` = [`rotation`]`(q)`.

use nalgebra::{Matrix3, Vector3, Vector4};

use crate::lanes::{self, Lanes, M3, V3, WIDTH, block};
use kid3d_rigid::quaternion::{Quat, q2r, qprod};
use kid3d_simd::kernel;

use crate::quat_series::quaternion_columns_kernel;

use crate::InvDynError;
use crate::common::{CentreOfMass, Ctx, SegmentScratch, grad, grad2};
use crate::ve::{NewtonEulerInputs, newton_euler_series};
use kid3d_simd::memory::FrameBuffer;

/// The kinematics of one body segment by WQ (module docs), in ICS.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct SegmentKinematics {
    /// Rotation `R` (SCS → ICS) of the segment's `Tuv` frame (`Extend_Segment_Fields`).
    pub r: Vec<Matrix3<f64>>,
    /// Proximal endpoint `rP` (m).
    pub rp: Vec<Vector3<f64>>,
    /// The unit quaternions `q` of `R` used (with
    /// [`Compat::Toolbox2016`](kid3d_rigid::Compat::Toolbox2016) the toolbox's, which do not
    /// represent `R` after frame 0: defect 1).
    pub q: Vec<Quat>,
    /// Angular velocity `ω` (rad/s), filtered.
    pub omega: Vec<Vector3<f64>>,
    /// Angular acceleration `α` (rad/s²), filtered.
    pub alpha: Vec<Vector3<f64>>,
    /// Velocity and acceleration of the centre of mass; `None` for a segment without
    /// inertial parameters.
    pub com: Option<CentreOfMass>,
}

#[inline]
fn vec3(q: &Quat) -> Vector3<f64> {
    Vector3::new(q[1], q[2], q[3])
}

/// `Segment_Kinematics_WQ` for one segment (module docs), `k.r` and `k.rp` computed: fills
/// `q`, `omega`, `alpha` and, with a centre of mass, `com`.
pub(crate) fn kinematics(
    k: &mut SegmentKinematics,
    com: Option<&Vector3<f64>>,
    ctx: &Ctx,
    segment: usize,
    scratch: &mut SegmentScratch,
) -> Result<(), InvDynError> {
    let n = k.r.len();
    // the quaternions of R (`r2q_series`), and q and q⁻¹ as series of components (the
    // differences read each frame several times)
    k.q.resize_frames(n);
    for c in &mut scratch.quat {
        c.resize_frames(n);
    }
    {
        let [i0, i1, i2, i3] = &mut scratch.quat;
        quaternion_columns_kernel(ctx.level, &k.r, ctx.compat, &mut k.q, [i0, i1, i2, i3]);
    }
    let [i0, i1, i2, i3] = &scratch.quat;
    for x in [&mut k.omega, &mut k.alpha] {
        x.resize_frames(n);
    }
    let [v, a] = CentreOfMass::outputs(&mut k.com, com.is_some(), n);
    rates_kernel(
        ctx.level,
        &k.q,
        [i0, i1, i2, i3],
        &k.rp,
        com,
        ctx.inv_dt,
        &mut k.omega,
        &mut k.alpha,
        v,
        a,
    );
    let (rw, ra) = (&mut k.omega, &mut k.alpha);
    if com.is_some() {
        ctx.smooth(
            [rw, ra, v, a],
            &mut scratch.filter,
            segment,
            "angular and centre of mass velocity and acceleration",
        )?;
    } else {
        ctx.smooth(
            [rw, ra],
            &mut scratch.filter,
            segment,
            "angular velocity and acceleration",
        )?;
    }
    Ok(())
}

/// A quaternion in lanes: scalar part `s`, vector part `v`.
#[derive(Clone, Copy)]
struct QuatLanes<L> {
    s: L,
    v: V3<L>,
}

impl<L: Lanes> QuatLanes<L> {
    /// Frames `i..i + 4` of the component series `c` (all four frames present).
    #[inline(always)]
    fn load(t: L::Token, c: &[&[f64]; 4], i: usize) -> Self {
        Self {
            s: L::load(t, c[0], i),
            v: V3::new(
                L::load(t, c[1], i),
                L::load(t, c[2], i),
                L::load(t, c[3], i),
            ),
        }
    }

    /// Frames `i..i + 4` of the quaternions `q` (all four present), by a 4×4 transpose.
    #[inline(always)]
    fn load_frames(t: L::Token, q: &[Quat], i: usize) -> Self {
        let flat: &[f64] = bytemuck::cast_slice(&q[i..i + WIDTH]);
        let [s, x, y, z] = L::transpose4([
            L::load(t, flat, 0),
            L::load(t, flat, 4),
            L::load(t, flat, 8),
            L::load(t, flat, 12),
        ]);
        Self {
            s,
            v: V3::new(x, y, z),
        }
    }

    /// The middle one of five consecutive values and its central first and second
    /// differences ([`grad`], [`grad2`] inside the series, `h2 = f/2`).
    #[inline(always)]
    fn differences_of(x: [Self; 5], h2: f64) -> (Self, Self, Self) {
        let [m2, m1, x0, p1, p2] = x;
        let d1 = p1.sub(&m1).scale(h2);
        let d2 = p2.sub(&x0).scale(h2).sub(&x0.sub(&m2).scale(h2)).scale(h2);
        (x0, d1, d2)
    }

    /// The series `c` at frames `i..i + 4` and its central first and second differences
    /// there.
    #[inline(always)]
    fn differences(t: L::Token, c: &[&[f64]; 4], i: usize, h2: f64) -> (Self, Self, Self) {
        // no closure: lane operations stay in the kernel's AVX code
        let x = [
            Self::load(t, c, i - 2),
            Self::load(t, c, i - 1),
            Self::load(t, c, i),
            Self::load(t, c, i + 1),
            Self::load(t, c, i + 2),
        ];
        Self::differences_of(x, h2)
    }

    /// [`QuatLanes::differences`] of a series of quaternions.
    #[inline(always)]
    fn differences_frames(t: L::Token, q: &[Quat], i: usize, h2: f64) -> (Self, Self, Self) {
        let x = [
            Self::load_frames(t, q, i - 2),
            Self::load_frames(t, q, i - 1),
            Self::load_frames(t, q, i),
            Self::load_frames(t, q, i + 1),
            Self::load_frames(t, q, i + 2),
        ];
        Self::differences_of(x, h2)
    }

    /// [`qprod`] lane by lane, its operations in its order.
    #[inline(always)]
    fn prod(&self, q: &Self) -> Self {
        Self {
            s: self.s * q.s - self.v.dot(&q.v),
            v: (self.v.scale(q.s) + q.v.scale(self.s)) + self.v.cross(&q.v),
        }
    }

    /// Component-wise sum.
    #[inline(always)]
    fn add(&self, q: &Self) -> Self {
        Self {
            s: self.s + q.s,
            v: self.v + q.v,
        }
    }

    /// Component-wise difference.
    #[inline(always)]
    fn sub(&self, q: &Self) -> Self {
        Self {
            s: self.s - q.s,
            v: self.v - q.v,
        }
    }

    /// Each component times `k`.
    #[inline(always)]
    fn scale(&self, k: f64) -> Self {
        let k = L::splat(self.s.token(), k);
        Self {
            s: self.s * k,
            v: self.v.scale(k),
        }
    }
}

/// `ω`, `α` and, with a centre of mass, `(v, a)` of one frame.
type FrameRates = (
    Vector3<f64>,
    Vector3<f64>,
    Option<(Vector3<f64>, Vector3<f64>)>,
);

/// `ω`, `α` and, with the centre of mass `com`, `v`, `a` of frame `i` (module docs), from
/// `q`, `q⁻¹` and `rP` given by frame (scalar; the ends of the series).
#[inline(always)]
fn rates_frame(
    n: usize,
    i: usize,
    h: f64,
    aq: impl Fn(usize) -> Quat,
    aqi: impl Fn(usize) -> Quat,
    ap: impl Fn(usize) -> Vector3<f64>,
    com: Option<&Vector3<f64>>,
) -> FrameRates {
    let (qq, qi) = (aq(i), aqi(i));
    let (dq, ddq) = (grad(n, i, h, &aq), grad2(n, i, h, &aq));
    let dqi = grad(n, i, h, &aqi);
    let w = vec3(&qprod(&dq, &qi)) * 2.0;
    let a = vec3(&(qprod(&ddq, &qi) + qprod(&dq, &dqi))) * 2.0;
    let lin = com.map(|c| {
        let qc = Vector4::new(0.0, c.x, c.y, c.z);
        let ddqi = grad2(n, i, h, &aqi);
        let (c_qi, c_dqi) = (qprod(&qc, &qi), qprod(&qc, &dqi));
        let v = qprod(&dq, &c_qi) + qprod(&qq, &c_dqi);
        let acc = qprod(&ddq, &c_qi) + qprod(&dq, &c_dqi) * 2.0 + qprod(&qq, &qprod(&qc, &ddqi));
        (
            grad(n, i, h, &ap) + vec3(&v),
            grad2(n, i, h, &ap) + vec3(&acc),
        )
    });
    (w, a, lin)
}

kernel! {
    /// [`rates_frame`] for every frame: four frames at a time inside, where the central
    /// differences apply (its arithmetic in lanes), frame by frame at the ends. `v`, `a`
    /// are written only with `com`.
    fn rates_kernel<L>(t; q: &[Quat],
        qi: [&[f64]; 4],
        rp: &[Vector3<f64>],
        com: Option<&Vector3<f64>>,
        h: f64,
        omega: &mut [Vector3<f64>],
        alpha: &mut [Vector3<f64>],
        v: &mut [Vector3<f64>],
        a: &mut [Vector3<f64>],
    ) {
        let n = omega.len();
        let aq = |j: usize| q[j];
        let aqi = |j: usize| Vector4::new(qi[0][j], qi[1][j], qi[2][j], qi[3][j]);
        let ap = |j: usize| rp[j];
        let (inner_end, edges) = lanes::interior_blocks(n);
        for i in edges {
            let (w, al, lin) = rates_frame(n, i, h, aq, aqi, ap, com);
            (omega[i], alpha[i]) = (w, al);
            if let Some((vi, ai)) = lin {
                (v[i], a[i]) = (vi, ai);
            }
        }
        let h2 = 0.5 * h;
        let qc = com.map(|c| QuatLanes {
            s: L::splat(t, 0.0),
            v: V3::splat(t, c),
        });
        for i in (2..inner_end).step_by(WIDTH) {
            lanes::prefetch_ahead(q, i + 2);
            for c in &qi {
                lanes::prefetch_ahead(c, i + 2);
            }
            lanes::prefetch_ahead(rp, i + 2);
            let (qq, dq, ddq) = QuatLanes::<L>::differences_frames(t, q, i, h2);
            let (qinv, dqi, ddqi) = QuatLanes::<L>::differences(t, &qi, i, h2);
            let two = L::splat(t, 2.0);
            dq.prod(&qinv).v.scale(two).store(omega, i);
            ddq.prod(&qinv).add(&dq.prod(&dqi)).v.scale(two).store(alpha, i);
            if let Some(qc) = &qc {
                let (c_qi, c_dqi) = (qc.prod(&qinv), qc.prod(&dqi));
                let vq = dq.prod(&c_qi).add(&qq.prod(&c_dqi));
                let aq = ddq
                    .prod(&c_qi)
                    .add(&dq.prod(&c_dqi).scale(2.0))
                    .add(&qq.prod(&qc.prod(&ddqi)));
                let (d1, d2) = V3::<L>::differences_of(t, rp, i, h2);
                (d1 + vq.v).store(v, i);
                (d2 + aq.v).store(a, i);
            }
        }
    }
}

/// [`rotation`] of frames `first..first + 4` of `q` in lanes (the last frame repeated past
/// the end): `q2r`'s operations in its order, `E (s² − v·v) + 2 v vᵀ + 2 s ṽ` element by
/// element, so bitwise its result in each lane.
#[inline(always)]
pub(crate) fn rotation_lanes<L: Lanes>(t: L::Token, q: &[Quat], first: usize) -> M3<L> {
    let b = block(q, first);
    let s = L::from_fn(t, |l| b[l][0]);
    let v = [
        L::from_fn(t, |l| b[l][1]),
        L::from_fn(t, |l| b[l][2]),
        L::from_fn(t, |l| b[l][3]),
    ];
    let vv = V3::new(v[0], v[1], v[2]);
    let k = s * s - vv.dot(&vv);
    let (two_s, two_v) = (L::splat(t, 2.0) * s, [v[0] * 2.0, v[1] * 2.0, v[2] * 2.0]);
    let zero = L::splat(t, 0.0);
    // skew(v) = [0, −z, y; z, 0, −x; −y, x, 0]
    let skew = [
        [zero, -v[2], v[1]],
        [v[2], zero, -v[0]],
        [-v[1], v[0], zero],
    ];
    let mut m = [[zero; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            let id = if i == j { 1.0 } else { 0.0 };
            *x = ((k * id) + two_v[i] * v[j]) + two_s * skew[i][j];
        }
    }
    M3 {
        cols: [
            V3::new(m[0][0], m[1][0], m[2][0]),
            V3::new(m[0][1], m[1][1], m[2][1]),
            V3::new(m[0][2], m[1][2], m[2][2]),
        ],
    }
}

/// The rotation matrix the WQ dynamics uses for quaternion `q` (`q2R_array3`).
#[inline(always)]
pub fn rotation(q: &Quat) -> Matrix3<f64> {
    q2r(q)
}

/// `Dynamics_WQ` (module docs) is [`crate::ve::recurse`] with the rotation of each frame's
/// quaternion ([`rotation_lanes`]).
impl NewtonEulerInputs for SegmentKinematics {
    #[inline(always)]
    fn series(&self) -> [&[Vector3<f64>]; 4] {
        newton_euler_series(&self.rp, &self.omega, &self.alpha, &self.com)
    }
    #[inline(always)]
    fn prefetch_rotation(&self, first: usize) {
        lanes::prefetch_ahead(&self.q, first);
    }
    #[inline(always)]
    fn rotation<L: Lanes>(&self, t: L::Token, first: usize) -> M3<L> {
        rotation_lanes(t, &self.q, first)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kid3d_rigid::quaternion::qinv;

    #[test]
    fn lane_rotation_is_q2r_bit_for_bit() {
        let q: Vec<Quat> = (0..7)
            .map(|i| {
                Vector4::new(0.9 - 0.3 * i as f64, 0.2, -0.4 + 0.1 * i as f64, 0.3).normalize()
            })
            .collect();
        for first in [0, 4] {
            let r = rotation_lanes::<kid3d_simd::Arr4>(kid3d_simd::Portable, &q, first);
            let mut out = vec![Matrix3::zeros(); 7];
            r.store(&mut out, first);
            for k in first..(first + 4).min(7) {
                assert_eq!(out[k], rotation(&q[k]), "frame {k}");
            }
        }
    }

    #[test]
    fn lane_kernels_are_the_frame_formulas_bit_for_bit() {
        // the AVX-512, AVX and portable kernels
        for level in kid3d_simd::Level::ALL {
            {
                for n in [2, 3, 4, 5, 8, 9, 13, 30] {
                    let q: Vec<Quat> = (0..n)
                        .map(|i| {
                            let t = i as f64 * 0.13;
                            Vector4::new(t.cos(), 0.3 * t.sin(), -0.2, 0.1 * (2.0 * t).cos())
                                .normalize()
                        })
                        .collect();
                    let cols: [Vec<f64>; 8] = std::array::from_fn(|c| {
                        q.iter()
                            .map(|qq| if c < 4 { qq[c] } else { qinv(qq)[c - 4] })
                            .collect()
                    });
                    let rp: Vec<Vector3<f64>> = (0..n)
                        .map(|i| Vector3::from_fn(|c, _| (0.1 * (i * (c + 1)) as f64).sin()))
                        .collect();
                    let com = Vector3::new(0.02, -0.25, 0.01);
                    for com in [Some(&com), None] {
                        let zeros = vec![Vector3::zeros(); n];
                        let (mut w, mut a, mut v, mut acc) =
                            (zeros.clone(), zeros.clone(), zeros.clone(), zeros);
                        let [_, _, _, _, i0, i1, i2, i3] = &cols;
                        rates_kernel(
                            level,
                            &q,
                            [i0, i1, i2, i3],
                            &rp,
                            com,
                            100.0,
                            &mut w,
                            &mut a,
                            &mut v,
                            &mut acc,
                        );
                        let aq =
                            |j: usize| Vector4::new(cols[0][j], cols[1][j], cols[2][j], cols[3][j]);
                        let aqi =
                            |j: usize| Vector4::new(cols[4][j], cols[5][j], cols[6][j], cols[7][j]);
                        let ap = |j: usize| rp[j];
                        for i in 0..n {
                            let (ws, als, lin) = rates_frame(n, i, 100.0, aq, aqi, ap, com);
                            assert_eq!((w[i], a[i]), (ws, als), "n {n}, frame {i}");
                            let expected = lin.unwrap_or((Vector3::zeros(), Vector3::zeros()));
                            assert_eq!((v[i], acc[i]), expected, "n {n}, frame {i}");
                        }
                    }
                }
            };
        }
    }
}
