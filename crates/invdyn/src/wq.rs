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

use kid3d_rigid::quaternion::{Quat, q2r, qinv, qprod, r2q_series_into};

use crate::InvDynError;
use crate::kinematics::{Ctx, SegmentKinematics, SegmentScratch, grad, grad2};

#[inline]
fn vec3(q: &Quat) -> Vector3<f64> {
    Vector3::new(q[1], q[2], q[3])
}

/// `Segment_Kinematics_WQ` for one segment (module docs): fills `q`, `omega`, `alpha` and,
/// with a centre of mass, `v`, `a`.
pub(crate) fn kinematics(
    k: &mut SegmentKinematics,
    com: Option<&Vector3<f64>>,
    ctx: &Ctx,
    segment: usize,
    scratch: &mut SegmentScratch,
) -> Result<(), InvDynError> {
    let n = k.r.len();
    let h = ctx.inv_dt;
    r2q_series_into(&k.r, ctx.compat, &mut k.q);
    let q = &k.q;
    let aq = |j: usize| q[j];
    // q⁻¹ once a frame (the differences below read each several times)
    let inverses = &mut scratch.quat;
    inverses.clear();
    inverses.extend(q.iter().map(qinv));
    let inverses = &*inverses;
    let aqi = |j: usize| inverses[j];
    let (rw, ra, rv, rc) = (&mut k.omega, &mut k.alpha, &mut k.v, &mut k.a);
    for x in [&mut *rw, &mut *ra, &mut *rv, &mut *rc] {
        x.reserve(n);
    }
    let rp = &k.rp;
    let ap = |j: usize| rp[j];
    let qc = com.map(|c| Vector4::new(0.0, c.x, c.y, c.z));
    for (i, qq) in q.iter().enumerate() {
        let qi = aqi(i);
        let (dq, ddq) = (grad(n, i, h, aq), grad2(n, i, h, aq));
        let dqi = grad(n, i, h, aqi);
        rw.push(vec3(&qprod(&dq, &qi)) * 2.0);
        ra.push(vec3(&(qprod(&ddq, &qi) + qprod(&dq, &dqi))) * 2.0);
        if let Some(qc) = &qc {
            let ddqi = grad2(n, i, h, aqi);
            let (c_qi, c_dqi) = (qprod(qc, &qi), qprod(qc, &dqi));
            let v = qprod(&dq, &c_qi) + qprod(qq, &c_dqi);
            let a = qprod(&ddq, &c_qi) + qprod(&dq, &c_dqi) * 2.0 + qprod(qq, &qprod(qc, &ddqi));
            rv.push(grad(n, i, h, ap) + vec3(&v));
            rc.push(grad2(n, i, h, ap) + vec3(&a));
        }
    }
    if qc.is_some() {
        ctx.smooth(
            [rw, ra, rv, rc],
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

/// The rotation matrix the WQ dynamics uses for quaternion `q` (`q2R_array3`).
#[inline(always)]
pub fn rotation(q: &Quat) -> Matrix3<f64> {
    q2r(q)
}
