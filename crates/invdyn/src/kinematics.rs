//! Segment kinematics (`Segment_Kinematics_VE/_HM/_WQ`, and the kinematic part of
//! `Inverse_Dynamics_GC`): angular velocity `ω` and acceleration `α` of each segment, linear
//! velocity `v` and acceleration `a` of its centre of mass, all in ICS, from the natural
//! coordinates, with the toolbox's differentiation and filtering order.
//!
//! Derivatives are MATLAB's `gradient` ([`kid3d_rigid::signal::derivative`]); filtering is
//! the toolbox's zero-phase Butterworth ([`kid3d_rigid::signal::Butterworth::filtfilt`]),
//! applied where the toolbox applies it (`REFERENCE.md`, defect 7):
//!
//! | method | filtered |
//! |---|---|
//! | VE, WQ | `ω`, `α`, `v`, `a` after differentiation |
//! | HM | `W = Ṫ T⁻¹` and `H = T̈ T⁻¹` (then `ω, v` from `W`, `α, a` from `H`) |
//! | GC | `Q̇`, then `Q̈ = d/dt(filtered Q̇)` (then `a`, `α` from `Q̈`) |
//!
//! This module is the dispatcher: it checks the trial, computes every segment's `Tuv` frame
//! (with VE's Euler angles and VE's and HM's `R rCˢ` in the same pass), and calls the
//! method's kinematics in its own file ([`ve`], [`hm`], [`wq`], [`gc`]); each method's
//! result is its own type, gathered in [`SegmentKinematics`].

use nalgebra::{Matrix3, Matrix3x4, Vector3};

use rayon::prelude::*;

use crate::lanes::{Lanes, M3, V3, WIDTH, block};
use kid3d_natcoord::basis::{FrameKind, check, q2tuv};
use kid3d_natcoord::{NaturalCoordinates, Trial};
use kid3d_rigid::Compat;
use kid3d_rigid::quaternion::Quat;
use kid3d_simd::{Level, kernel};

/// The number of frames from which the work runs in parallel (defined in the shared
/// helpers).
pub use crate::common::PARALLEL_MIN_FRAMES;
use crate::common::{
    CentreOfMass, Columns, Ctx, Frames, Scratch, SegmentScratch, check_inertial, check_shape,
};
use crate::{InvDynError, Method, Options, gc, hm, ve, wq};
use kid3d_simd::memory::FrameBuffer;

/// The kinematics of one segment over frames, in ICS, by the method that computed them:
/// each method's type holds exactly the series it computes.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
// five values a trial, beside series of megabytes: boxing the GC model would save nothing
#[allow(clippy::large_enum_variant)]
pub enum SegmentKinematics {
    /// Segment 0, the force plate or wheel: `rp`, the centre of pressure (m).
    Plate {
        /// The centre of pressure (m, ICS), per frame.
        rp: Vec<Vector3<f64>>,
    },
    /// A segment whose `Tuv` frame only is needed (GC: segment 4, the pelvis / thorax).
    Frames(Frames),
    /// A body segment by VE.
    Ve(ve::SegmentKinematics),
    /// A body segment by HM.
    Hm(hm::SegmentKinematics),
    /// A body segment by WQ.
    Wq(wq::SegmentKinematics),
    /// A body segment by GC.
    Gc(gc::SegmentKinematics),
}

impl Default for SegmentKinematics {
    /// An empty plate.
    fn default() -> Self {
        SegmentKinematics::Plate { rp: Vec::new() }
    }
}

/// `fn $name(&mut self) -> &mut $ty`: the value of variant `$variant`, made (empty) when the
/// segment holds another one; a reused one keeps its allocations, so that an output of the
/// same length is overwritten in place, with no zero-filling pass.
macro_rules! variant_mut {
    ($name:ident, $variant:ident, $ty:ty) => {
        fn $name(&mut self) -> &mut $ty {
            if !matches!(self, SegmentKinematics::$variant(_)) {
                *self = SegmentKinematics::$variant(Default::default());
            }
            match self {
                SegmentKinematics::$variant(k) => k,
                _ => unreachable!("just set"),
            }
        }
    };
}

impl SegmentKinematics {
    variant_mut!(frames_mut, Frames, Frames);
    variant_mut!(ve_mut, Ve, ve::SegmentKinematics);
    variant_mut!(hm_mut, Hm, hm::SegmentKinematics);
    variant_mut!(wq_mut, Wq, wq::SegmentKinematics);
    variant_mut!(gc_mut, Gc, gc::SegmentKinematics);

    /// The plate's centre of pressure, made (empty) when the segment holds something else.
    fn plate_mut(&mut self) -> &mut Vec<Vector3<f64>> {
        if !matches!(self, SegmentKinematics::Plate { .. }) {
            *self = SegmentKinematics::default();
        }
        match self {
            SegmentKinematics::Plate { rp } => rp,
            _ => unreachable!("just set"),
        }
    }

    /// The bytes the series hold (their capacity).
    pub(crate) fn capacity_bytes(&self) -> usize {
        use crate::common::bytes;
        let com = |c: &Option<CentreOfMass>| c.as_ref().map_or(0, CentreOfMass::capacity_bytes);
        match self {
            SegmentKinematics::Plate { rp } => bytes(rp),
            SegmentKinematics::Frames(k) => bytes(&k.r) + bytes(&k.rp),
            SegmentKinematics::Ve(k) => {
                bytes(&k.r)
                    + bytes(&k.rp)
                    + bytes(&k.omega)
                    + bytes(&k.alpha)
                    + bytes(&k.euler)
                    + com(&k.com)
            }
            SegmentKinematics::Hm(k) => {
                bytes(&k.r)
                    + bytes(&k.rp)
                    + bytes(&k.w)
                    + bytes(&k.h)
                    + bytes(&k.omega)
                    + bytes(&k.alpha)
                    + com(&k.com)
            }
            SegmentKinematics::Wq(k) => {
                bytes(&k.r)
                    + bytes(&k.rp)
                    + bytes(&k.q)
                    + bytes(&k.omega)
                    + bytes(&k.alpha)
                    + com(&k.com)
            }
            SegmentKinematics::Gc(k) => {
                bytes(&k.r) + bytes(&k.rp) + bytes(&k.qdd) + bytes(&k.alpha) + bytes(&k.a)
            }
        }
    }

    /// The method that computed the kinematics (`None` for the plate and a frames-only
    /// segment).
    pub fn method(&self) -> Option<Method> {
        match self {
            SegmentKinematics::Ve(_) => Some(Method::VE),
            SegmentKinematics::Hm(_) => Some(Method::HM),
            SegmentKinematics::Wq(_) => Some(Method::WQ),
            SegmentKinematics::Gc(_) => Some(Method::GC),
            SegmentKinematics::Plate { .. } | SegmentKinematics::Frames(_) => None,
        }
    }

    /// Proximal endpoint `rP` (m) of a segment's `Tuv` frame; the plate's centre of
    /// pressure.
    pub fn rp(&self) -> &[Vector3<f64>] {
        match self {
            SegmentKinematics::Plate { rp } => rp,
            SegmentKinematics::Frames(k) => &k.rp,
            SegmentKinematics::Ve(k) => &k.rp,
            SegmentKinematics::Hm(k) => &k.rp,
            SegmentKinematics::Wq(k) => &k.rp,
            SegmentKinematics::Gc(k) => &k.rp,
        }
    }

    /// Rotation `R` (SCS → ICS) of the segment's `Tuv` frame; `None` for the plate.
    pub fn r(&self) -> Option<&[Matrix3<f64>]> {
        match self {
            SegmentKinematics::Plate { .. } => None,
            SegmentKinematics::Frames(k) => Some(&k.r),
            SegmentKinematics::Ve(k) => Some(&k.r),
            SegmentKinematics::Hm(k) => Some(&k.r),
            SegmentKinematics::Wq(k) => Some(&k.r),
            SegmentKinematics::Gc(k) => Some(&k.r),
        }
    }

    /// Angular velocity `ω` (rad/s), filtered: VE, HM, WQ.
    pub fn omega(&self) -> Option<&[Vector3<f64>]> {
        match self {
            SegmentKinematics::Ve(k) => Some(&k.omega),
            SegmentKinematics::Hm(k) => Some(&k.omega),
            SegmentKinematics::Wq(k) => Some(&k.omega),
            _ => None,
        }
    }

    /// Angular acceleration `α` (rad/s²), filtered (GC: from the filtered `Q̈`).
    pub fn alpha(&self) -> Option<&[Vector3<f64>]> {
        match self {
            SegmentKinematics::Ve(k) => Some(&k.alpha),
            SegmentKinematics::Hm(k) => Some(&k.alpha),
            SegmentKinematics::Wq(k) => Some(&k.alpha),
            SegmentKinematics::Gc(k) => Some(&k.alpha),
            _ => None,
        }
    }

    /// Velocity and acceleration of the centre of mass: VE, HM, WQ, for a segment with
    /// inertial parameters.
    pub fn centre_of_mass(&self) -> Option<&CentreOfMass> {
        match self {
            SegmentKinematics::Ve(k) => k.com.as_ref(),
            SegmentKinematics::Hm(k) => k.com.as_ref(),
            SegmentKinematics::Wq(k) => k.com.as_ref(),
            _ => None,
        }
    }

    /// Linear velocity `v` of the centre of mass (m/s), filtered
    /// ([`SegmentKinematics::centre_of_mass`]).
    pub fn v(&self) -> Option<&[Vector3<f64>]> {
        self.centre_of_mass().map(|c| c.v.as_slice())
    }

    /// Linear acceleration `a` of the centre of mass (m/s²), filtered (GC: `N^C Q̈`).
    pub fn a(&self) -> Option<&[Vector3<f64>]> {
        match self {
            SegmentKinematics::Gc(k) => Some(&k.a),
            _ => self.centre_of_mass().map(|c| c.a.as_slice()),
        }
    }

    /// VE: the Euler angles and their derivatives ([`ve::SegmentKinematics::euler`]).
    pub fn euler(&self) -> Option<&[Matrix3<f64>]> {
        match self {
            SegmentKinematics::Ve(k) => Some(&k.euler),
            _ => None,
        }
    }

    /// WQ: the quaternions of `R` used ([`wq::SegmentKinematics::q`]).
    pub fn q(&self) -> Option<&[Quat]> {
        match self {
            SegmentKinematics::Wq(k) => Some(&k.q),
            _ => None,
        }
    }

    /// HM: the top rows of `W = Ṫ T⁻¹`, filtered.
    pub fn w(&self) -> Option<&[Matrix3x4<f64>]> {
        match self {
            SegmentKinematics::Hm(k) => Some(&k.w),
            _ => None,
        }
    }

    /// HM: the top rows of `H = T̈ T⁻¹`, filtered.
    pub fn h(&self) -> Option<&[Matrix3x4<f64>]> {
        match self {
            SegmentKinematics::Hm(k) => Some(&k.h),
            _ => None,
        }
    }

    /// GC: `Q̈`, the filtered second derivative of the natural coordinates.
    pub fn qdd(&self) -> Option<&[NaturalCoordinates]> {
        match self {
            SegmentKinematics::Gc(k) => Some(&k.qdd),
            _ => None,
        }
    }

    /// GC: the segment's constant model (mean geometry, mass matrix).
    pub fn gc_model(&self) -> Option<&gc::SegmentModel> {
        match self {
            SegmentKinematics::Gc(k) => Some(&k.model),
            _ => None,
        }
    }
}

/// The kinematics of a trial by one method: `segments[i]` for segment `i` (index 0, the
/// force plate / wheel, holds only `rp`, the centre of pressure).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Kinematics {
    /// The method that computed them.
    pub method: Method,
    /// The options used.
    pub options: Options,
    /// Per segment, 0 = plate (only `rp`), 1..=4 body segments (GC: 1..=3; segment 4 holds
    /// only `r` and `rp`).
    pub segments: Vec<SegmentKinematics>,
    pub(crate) scratch: Scratch,
}

impl Default for Kinematics {
    /// Empty kinematics, to be filled by [`segment_kinematics_into`].
    fn default() -> Self {
        Self {
            method: Method::VE,
            options: Options::default(),
            segments: Vec::new(),
            scratch: Scratch::default(),
        }
    }
}

impl Kinematics {
    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.segments.first().map_or(0, |s| s.rp().len())
    }
}

/// What [`tuv_frames`] writes besides `R` and `rP`: the series of components of
/// [`Columns`] the method's kernels read.
pub(crate) struct ColumnsFor<'a> {
    /// The series to fill.
    pub columns: &'a mut Columns,
    /// The segment's centre of mass `rCˢ` (zero without inertial parameters).
    pub com: &'a Vector3<f64>,
    /// The method: VE or HM.
    pub method: Method,
    /// VE: the angles unwrapped over frames as they are computed ([`ve::unwrap`], for
    /// [`Compat::Correct`]).
    pub unwrap: bool,
}

/// `Tuv` rotation and origin of a body segment over frames into `r`, `rp` (resized to the
/// frames of `q`), each frame checked: NaN in `Q` or a degenerate basis is an error naming
/// the segment and frame. With `columns`, also the series of components of [`Columns`]
/// the method's kernels read. Four frames at a time ([`tuv_lanes`]).
pub(crate) fn tuv_frames(
    level: Level,
    q: &[NaturalCoordinates],
    segment: usize,
    r: &mut Vec<Matrix3<f64>>,
    rp: &mut Vec<Vector3<f64>>,
    columns: Option<ColumnsFor<'_>>,
) -> Result<(), InvDynError> {
    let n = q.len();
    r.resize_frames(n);
    rp.resize_frames(n);
    let bad = match columns {
        Some(ColumnsFor {
            columns,
            com,
            method,
            unwrap,
        }) => {
            let Columns { angles, rc } = columns;
            let with_angles = method == Method::VE;
            let with_rc = with_angles || method == Method::HM;
            let lengths = |on: bool| if on { n } else { 0 };
            for a in angles.iter_mut() {
                a.resize_frames(lengths(with_angles));
            }
            for a in rc.iter_mut() {
                a.resize_frames(lengths(with_rc));
            }
            let [a0, a1, a2] = angles;
            let [c0, c1, c2] = rc;
            tuv_columns_kernel(
                level,
                q,
                r,
                rp,
                [a0, a1, a2],
                [c0, c1, c2],
                com,
                with_angles,
                with_angles && unwrap,
                with_rc,
            )
        }
        None => tuv_kernel(level, q, r, rp),
    };
    if bad == usize::MAX {
        return Ok(());
    }
    // T depends on every value of Q, and q2tuv divides by sin γ, |v| and the third pivot:
    // NaN or a degenerate basis shows as a non-finite T (x · 0 is NaN exactly for
    // non-finite x). In the block holding one, find its first bad frame and say why.
    for (frame, qi) in q.iter().enumerate().skip(bad) {
        let t = q2tuv(qi);
        if t.iter().fold(0.0, |acc, x| acc + x * 0.0) != 0.0 {
            check(qi, FrameKind::Uv, segment, frame)?;
            return Err(InvDynError::DegenerateBasis {
                segment,
                frame,
                reason: "u, rP - rD and w give no orthonormal frame",
            });
        }
    }
    unreachable!("a block of frames flagged non-finite holds a non-finite frame")
}

/// `Tuv` of frames `first..first + 4` of `q` ([`kid3d_natcoord::basis::q2tuv`], the same
/// operations in the same order, so bitwise its result in each lane): the rotation
/// `[u, (v − u L cos γ)/(L sin γ), (w − u cos β − Y b₂₃)/b₃₃]` with `v = rP − rD`, and the
/// origin `rP`.
#[inline(always)]
fn tuv_lanes<L: Lanes>(t: L::Token, q: &[NaturalCoordinates], first: usize) -> (M3<L>, V3<L>) {
    let b = block(q, first);
    let u = V3::<L>::of_block(t, b, |q| &q.u);
    let rp = V3::<L>::of_block(t, b, |q| &q.rp);
    let rd = V3::<L>::of_block(t, b, |q| &q.rd);
    let w = V3::<L>::of_block(t, b, |q| &q.w);
    let v = rp - rd;
    let l = v.norm_squared().sqrt();
    let ca = v.dot(&w) / l;
    let cb = u.dot(&w);
    let cg = u.dot(&v) / l;
    let one = L::splat(t, 1.0);
    let one_minus = one - cg * cg;
    let sg = L::select(one_minus.lt(L::splat(t, 0.0)), L::splat(t, 0.0), one_minus).sqrt();
    let b23 = (ca - cb * cg) / sg;
    let b33 = ((one - cb * cb) - b23 * b23).sqrt();
    let y = (v - u.scale(l * cg)).div(l * sg);
    let z = ((w - u.scale(cb)) - y.scale(b23)).div(b33);
    (M3 { cols: [u, y, z] }, rp)
}

/// [`tuv_lanes`] of frames `first..first + 4`, stored into `r`, `rp` when every value is
/// finite (`None`, nothing stored, otherwise).
#[inline(always)]
fn tuv_block<L: Lanes>(
    t: L::Token,
    q: &[NaturalCoordinates],
    first: usize,
    r: &mut [Matrix3<f64>],
    rp: &mut [Vector3<f64>],
) -> Option<(M3<L>, V3<L>)> {
    let (rot, origin) = tuv_lanes::<L>(t, q, first);
    let nan = rot.cols[0].nan_if_not_finite()
        + rot.cols[1].nan_if_not_finite()
        + rot.cols[2].nan_if_not_finite()
        + origin.nan_if_not_finite();
    if nan != 0.0 {
        return None;
    }
    rot.store(r, first);
    origin.store(rp, first);
    Some((rot, origin))
}

kernel! {
    /// [`tuv_lanes`] over all frames into `r`, `rp` (of `q`'s length); the first frame of
    /// the first block holding a non-finite value, or `usize::MAX`.
    fn tuv_kernel<L>(t; q: &[NaturalCoordinates],
        r: &mut [Matrix3<f64>],
        rp: &mut [Vector3<f64>],
    ) -> usize {
        for first in (0..q.len()).step_by(WIDTH) {
            crate::lanes::prefetch_ahead(q, first);
            if tuv_block::<L>(t, q, first, r, rp).is_none() {
                return first;
            }
        }
        usize::MAX
    }
}

kernel! {
    /// [`tuv_kernel`], and (`with_rc`, VE and HM) `R rCˢ` and (`with_angles`, VE) the
    /// fixed-ZYX Euler angles of each rotation ([`ve::fixed_zyx_angles_lanes`]; unwrapped
    /// over frames with `unwrap`, [`ve::unwrap`]) into series of components.
    fn tuv_columns_kernel<L>(t; q: &[NaturalCoordinates],
        r: &mut [Matrix3<f64>],
        rp: &mut [Vector3<f64>],
        angles: [&mut [f64]; 3],
        rcs: [&mut [f64]; 3],
        com: &Vector3<f64>,
        with_angles: bool,
        unwrap: bool,
        with_rc: bool,
    ) -> usize {
        let (mut angles, mut rcs) = (angles, rcs);
        let c = V3::splat(t, com);
        let mut unwrapping = [ve::Unwrapping::default(); 3];
        for first in (0..q.len()).step_by(WIDTH) {
            crate::lanes::prefetch_ahead(q, first);
            let Some((rot, _)) = tuv_block::<L>(t, q, first, r, rp) else {
                return first;
            };
            if with_rc {
                rot.mul_vec(&c).store_columns(&mut rcs, first);
            }
            if with_angles {
                let e = ve::fixed_zyx_angles_lanes(&rot);
                if unwrap {
                    // each value's correction depends on the previous one (in lanes when
                    // the block has no jump of π)
                    let count = (q.len() - first).min(WIDTH);
                    let [u0, u1, u2] = &mut unwrapping;
                    u0.lanes(e.x, count).store(angles[0], first);
                    u1.lanes(e.y, count).store(angles[1], first);
                    u2.lanes(e.z, count).store(angles[2], first);
                } else {
                    e.store_columns(&mut angles, first);
                }
            }
        }
        usize::MAX
    }
}

/// Segment kinematics of a trial by `method` (the kinematic half of `Inverse_Dynamics_*`).
///
/// Segments 1..=4 (foot to pelvis) for VE, HM and WQ; 1..=3 for GC, as the toolbox. Every
/// body segment's `Q` is checked (finite, non-degenerate basis); the plate / wheel
/// (segment 0) contributes only its `rP`, the centre of pressure, which must be finite (its
/// `u`, `w` and `rD` are not used: zeros on the gait plate, NaN on the wheel).
///
/// # Errors
/// [`InvDynError::InvalidOption`], [`InvDynError::SegmentCount`],
/// [`InvDynError::FrameCount`], [`InvDynError::TooFewFrames`] (fewer than 13 frames with
/// filtering, 2 without), [`InvDynError::Coordinates`] (natcoord's
/// [`NonFinite`](kid3d_natcoord::NatCoordError::NonFinite) /
/// [`DegenerateBasis`](kid3d_natcoord::NatCoordError::DegenerateBasis) check of a body
/// segment's `Q`), [`InvDynError::NonFinite`] (the centre of pressure)
/// naming segment and frame, [`InvDynError::InvalidInertia`] for a non-finite centre of
/// mass; for GC also the checks of [`crate::check_inertial`] on segments 1..=3.
///
/// ```
/// use kid3d_invdyn::{segment_kinematics, Method, Options};
/// use kid3d_synth::chain::{ChainSpec, chain_trial};
/// let s = chain_trial(&ChainSpec::default(), 40, 100.0);
/// let k = segment_kinematics(&s.trial, Method::HM, &Options::default()).unwrap();
/// assert_eq!(k.segments[1].omega().unwrap().len(), 40);
/// assert_eq!(k.segments[1].w().unwrap().len(), 40);
/// // GC computes no ω; HM no quaternions
/// assert!(k.segments[1].q().is_none());
/// ```
pub fn segment_kinematics(
    trial: &Trial,
    method: Method,
    options: &Options,
) -> Result<Kinematics, InvDynError> {
    let mut out = Kinematics {
        scratch: Scratch::take_spare(),
        ..Kinematics::default()
    };
    let result = segment_kinematics_into(trial, method, options, &mut out);
    std::mem::take(&mut out.scratch).keep_spare();
    result.map(|()| out)
}

/// [`segment_kinematics`] into `out`, reusing its allocations (for repeated calls on
/// trials of similar length). On error `out` holds partial results.
///
/// # Errors
/// As [`segment_kinematics`].
pub fn segment_kinematics_into(
    trial: &Trial,
    method: Method,
    options: &Options,
    out: &mut Kinematics,
) -> Result<(), InvDynError> {
    let ctx = Ctx::new(options)?;
    let n = check_shape(trial, options)?;
    out.method = method;
    out.options = *options;
    out.segments.resize_with(5, SegmentKinematics::default);
    out.segments.truncate(5);
    let plate = out.segments[0].plate_mut();
    plate.resize_frames(n);
    for (frame, (q, rp)) in trial.segments[0].q.iter().zip(plate.iter_mut()).enumerate() {
        if !q.rp.iter().all(|x| x.is_finite()) {
            plate.truncate(frame);
            return Err(InvDynError::NonFinite {
                segment: 0,
                frame,
                field: "rP",
            });
        }
        *rp = q.rp;
    }
    let jobs = out
        .segments
        .iter_mut()
        .zip(out.scratch.segments.iter_mut())
        .enumerate()
        .skip(1);
    // every segment computed, the first error in segment order reported: the same error as
    // a sequential run stopping at it
    let results: Vec<Result<(), InvDynError>> = if n >= PARALLEL_MIN_FRAMES {
        jobs.collect::<Vec<_>>()
            .into_par_iter()
            .map(|(i, (k, sc))| segment_job(trial, method, &ctx, i, k, sc))
            .collect()
    } else {
        jobs.map(|(i, (k, sc))| segment_job(trial, method, &ctx, i, k, sc))
            .collect()
    };
    results.into_iter().collect()
}

/// No centre of mass.
const ZERO: Vector3<f64> = Vector3::new(0.0, 0.0, 0.0);

/// The kinematics of body segment `i` into `k` (see [`segment_kinematics`]).
fn segment_job(
    trial: &Trial,
    method: Method,
    ctx: &Ctx,
    i: usize,
    k: &mut SegmentKinematics,
    scratch: &mut SegmentScratch,
) -> Result<(), InvDynError> {
    let seg = &trial.segments[i];
    let com = match &seg.inertial {
        Some(p) => {
            if !p.com.iter().all(|x| x.is_finite()) {
                return Err(InvDynError::InvalidInertia {
                    segment: i,
                    field: "centre of mass",
                    reason: "non-finite",
                });
            }
            Some(p.com)
        }
        None => None,
    };
    let columns = matches!(method, Method::VE | Method::HM).then(|| ColumnsFor {
        columns: &mut scratch.columns,
        com: com.as_ref().unwrap_or(&ZERO),
        method,
        unwrap: ctx.compat == Compat::Correct,
    });
    let (q, level) = (&seg.q, ctx.level);
    match method {
        // the pelvis / thorax: its frame only (joint 3's JCS)
        Method::GC if i > 3 => {
            let k = k.frames_mut();
            tuv_frames(level, q, i, &mut k.r, &mut k.rp, columns)
        }
        Method::VE => {
            let k = k.ve_mut();
            tuv_frames(level, q, i, &mut k.r, &mut k.rp, columns)?;
            ve::kinematics(k, com.as_ref(), ctx, i, scratch)
        }
        Method::HM => {
            let k = k.hm_mut();
            tuv_frames(level, q, i, &mut k.r, &mut k.rp, columns)?;
            hm::kinematics(k, com.as_ref(), ctx, i, scratch)
        }
        Method::WQ => {
            let k = k.wq_mut();
            tuv_frames(level, q, i, &mut k.r, &mut k.rp, columns)?;
            wq::kinematics(k, com.as_ref(), ctx, i, scratch)
        }
        Method::GC => {
            let k = k.gc_mut();
            tuv_frames(level, q, i, &mut k.r, &mut k.rp, columns)?;
            let p = seg
                .inertial
                .as_ref()
                .ok_or(InvDynError::MissingInertia { segment: i })?;
            check_inertial(p, i)?;
            gc::kinematics(k, q, p, ctx, i, scratch)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kid3d_natcoord::NatCoordError;

    /// Natural coordinates of a slightly non-orthogonal segment turning over frames.
    fn coordinates(n: usize) -> Vec<NaturalCoordinates> {
        turning(n, 0.21)
    }

    /// [`coordinates`] turning `rate` rad a frame (from 1 rad, the angles wrap).
    fn turning(n: usize, rate: f64) -> Vec<NaturalCoordinates> {
        (0..n)
            .map(|i| {
                let t = i as f64 * rate;
                let u = Vector3::new(t.cos(), t.sin(), 0.05).normalize();
                let rp = Vector3::new(0.1 * t, 0.9 + 0.01 * t.sin(), -0.05);
                let rd = rp - Vector3::new(0.02 * t.sin(), 0.41, 0.03 * t.cos());
                let w = Vector3::new(-0.1 * t.sin(), 0.08, 1.0).normalize();
                NaturalCoordinates { u, rp, rd, w }
            })
            .collect()
    }

    #[test]
    fn lane_tuv_is_q2tuv_bit_for_bit_and_reports_the_first_bad_frame() {
        // the AVX-512, AVX and portable kernels
        for level in kid3d_simd::Level::ALL {
            {
                for n in [1, 3, 4, 5, 9, 14] {
                    let q = coordinates(n);
                    let (mut r, mut rp) = (Vec::new(), Vec::new());
                    let mut lanes = Columns::default();
                    let com = Vector3::new(0.01, -0.2, 0.02);
                    tuv_frames(
                        level,
                        &q,
                        2,
                        &mut r,
                        &mut rp,
                        Some(ColumnsFor {
                            columns: &mut lanes,
                            com: &com,
                            method: Method::VE,
                            unwrap: true,
                        }),
                    )
                    .unwrap();
                    for (i, qi) in q.iter().enumerate() {
                        let t = q2tuv(qi);
                        assert_eq!(
                            r[i],
                            t.fixed_view::<3, 3>(0, 0).into_owned(),
                            "n {n}, frame {i}"
                        );
                        assert_eq!(rp[i], qi.rp);
                        let rc = r[i] * com;
                        for c in 0..3 {
                            assert_eq!(lanes.rc[c][i], rc[c]);
                        }
                    }
                    let (mut r2, mut rp2) = (Vec::new(), Vec::new());
                    tuv_frames(level, &q, 2, &mut r2, &mut rp2, None).unwrap();
                    assert_eq!((r2, rp2), (r, rp));
                }
                let mut q = coordinates(11);
                q[6].u.y = f64::NAN;
                q[9].rd = q[9].rp;
                let err =
                    tuv_frames(level, &q, 3, &mut Vec::new(), &mut Vec::new(), None).unwrap_err();
                assert!(
                    matches!(
                        err,
                        InvDynError::Coordinates {
                            source: NatCoordError::NonFinite {
                                segment: 3,
                                frame: 6,
                                field: "u"
                            }
                        }
                    ),
                    "{err:?}"
                );
                q[6].u.y = 0.0;
                let err =
                    tuv_frames(level, &q, 3, &mut Vec::new(), &mut Vec::new(), None).unwrap_err();
                assert!(
                    matches!(
                        err,
                        InvDynError::Coordinates {
                            source: NatCoordError::DegenerateBasis {
                                segment: 3,
                                frame: 9,
                                ..
                            }
                        }
                    ),
                    "{err:?}"
                );
            };
        }
    }

    #[test]
    fn lane_angles_are_unwrapped_as_the_series_bit_for_bit() {
        for level in kid3d_simd::Level::ALL {
            {
                // fast enough to wrap φ and ψ in most blocks of four frames, and slow
                // enough for most blocks to have no wrap (unwrapped in lanes)
                for (n, rate) in [1, 2, 5, 8, 13, 40, 200]
                    .into_iter()
                    .flat_map(|n| [(n, 1.3), (n, 0.4)])
                {
                    let q = turning(n, rate);
                    let com = Vector3::zeros();
                    for unwrap in [false, true] {
                        let (mut r, mut rp, mut c) = (Vec::new(), Vec::new(), Columns::default());
                        let columns = ColumnsFor {
                            columns: &mut c,
                            com: &com,
                            method: Method::VE,
                            unwrap,
                        };
                        tuv_frames(level, &q, 1, &mut r, &mut rp, Some(columns)).unwrap();
                        let mut expected: [Vec<f64>; 3] = Default::default();
                        for ri in &r {
                            let e = ve::fixed_zyx_angles(ri);
                            for k in 0..3 {
                                expected[k].push(e[k]);
                            }
                        }
                        if unwrap {
                            expected.iter_mut().for_each(|a| ve::unwrap(a));
                        }
                        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                        for (k, (got, want)) in c.angles.iter().zip(&expected).enumerate() {
                            assert_eq!(bits(got), bits(want), "n {n} angle {k}");
                        }
                        if n == 40 && unwrap {
                            let raw: Vec<f64> =
                                r.iter().map(|ri| ve::fixed_zyx_angles(ri)[0]).collect();
                            assert_ne!(c.angles[0], raw, "the test series wraps");
                        }
                    }
                }
            };
        }
    }
}
