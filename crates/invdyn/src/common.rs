//! What the inverse-dynamics methods share, below all of them (a leaf: it imports no
//! method): the time step, filter and compatibility mode of a run ([`Ctx`]), the work
//! buffers ([`SegmentScratch`]), MATLAB's `gradient` ([`grad`], [`grad2`]), the axial
//! vector ([`axial`]), the checks of a trial's shape and of inertial parameters, the
//! centre-of-mass kinematics type, and the inputs of a recursion stage.

use std::ops::{Mul, Sub};

use nalgebra::{Cholesky, SMatrix, Vector3};

use kid3d_natcoord::constraints::Vector12;
use kid3d_natcoord::{InertialParameters, Trial};
use kid3d_rigid::signal::{Butterworth, FILTFILT_PAD};
use kid3d_rigid::{Compat, RigidError};
use kid3d_simd::Level;

use crate::{InvDynError, Options};
use kid3d_simd::memory::FrameBuffer;

/// From this many frames on, the segments' kinematics run in parallel (rayon), and so do
/// the recursive dynamics (in blocks of frames) and the JCS projections (per joint); below
/// it the work is too short to pay for the threads.
pub const PARALLEL_MIN_FRAMES: usize = 2048;

/// The linear velocity `v` and acceleration `a` of a segment's centre of mass over frames
/// (ICS), filtered.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct CentreOfMass {
    /// Linear velocity `v` (m/s).
    pub v: Vec<nalgebra::Vector3<f64>>,
    /// Linear acceleration `a` (m/s²).
    pub a: Vec<nalgebra::Vector3<f64>>,
}

impl CentreOfMass {
    /// The outputs `[v, a]` of a segment's centre-of-mass kinematics: with a centre of mass,
    /// the series of `com` (made if needed, reused otherwise) of `n` frames; without one,
    /// `com` set to `None` and two empty series.
    pub(crate) fn outputs(
        com: &mut Option<CentreOfMass>,
        with: bool,
        n: usize,
    ) -> [&mut [Vector3<f64>]; 2] {
        if !with {
            *com = None;
            return [&mut [], &mut []];
        }
        let c = com.get_or_insert_with(CentreOfMass::default);
        c.v.resize_frames(n);
        c.a.resize_frames(n);
        [&mut c.v, &mut c.a]
    }
}

/// Series of components (four frames load as one register) written with `R` for the VE and
/// HM kernels.
#[derive(Clone, Debug, Default)]
pub(crate) struct Columns {
    /// VE: the Euler angles `φ, θ, ψ` (unwrapped with [`Compat::Correct`]); HM: unused.
    pub angles: [Vec<f64>; 3],
    /// VE, HM: `R rCˢ`, the centre of mass from `rP` in ICS (zero without inertial
    /// parameters).
    pub rc: [Vec<f64>; 3],
}

/// Reusable work buffers of one segment's kinematics.
#[derive(Clone, Debug, Default)]
pub(crate) struct SegmentScratch {
    /// VE, HM: series of components.
    pub columns: Columns,
    /// GC: `Q̇`.
    pub v12: Vec<Vector12>,
    pub filter: Vec<f64>,
    /// WQ: the components of `q⁻¹`, a series each.
    pub quat: [Vec<f64>; 4],
}

/// Reusable work buffers, one set a segment (segments run in parallel on long trials);
/// their contents are not part of any result (two scratches always compare equal).
#[derive(Clone, Debug, Default)]
pub(crate) struct Scratch {
    pub segments: [SegmentScratch; 5],
}

impl PartialEq for Scratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The work buffers of the last allocating call, for the next one: a trial's work buffers
/// (about 100–300 B a frame, by method) are internal, so that the allocating entry points
/// ([`crate::inverse_dynamics`], [`crate::segment_kinematics`]) need not take them fresh
/// from the system, page by page, at every call. Kept up to [`SPARE_MAX_BYTES`].
static SPARE: std::sync::Mutex<Option<Scratch>> = std::sync::Mutex::new(None);

/// The largest work buffers kept for the next call (a trial of about 200,000 frames).
pub(crate) const SPARE_MAX_BYTES: usize = 64 << 20;

/// The bytes a series holds (its capacity).
pub(crate) fn bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

impl CentreOfMass {
    /// The bytes the series hold.
    pub(crate) fn capacity_bytes(&self) -> usize {
        bytes(&self.v) + bytes(&self.a)
    }
}

impl Scratch {
    /// The bytes the buffers hold.
    pub(crate) fn capacity_bytes(&self) -> usize {
        self.segments
            .iter()
            .map(|s| {
                let c = &s.columns;
                c.angles
                    .iter()
                    .chain(&c.rc)
                    .chain(&s.quat)
                    .map(bytes)
                    .sum::<usize>()
                    + bytes(&s.v12)
                    + bytes(&s.filter)
            })
            .sum()
    }

    /// The work buffers of the last allocating call (empty ones if there are none, or
    /// another call holds them).
    pub(crate) fn take_spare() -> Scratch {
        SPARE
            .try_lock()
            .ok()
            .and_then(|mut s| s.take())
            .unwrap_or_default()
    }

    /// Keeps these buffers for the next allocating call (dropped when larger than
    /// [`SPARE_MAX_BYTES`]).
    pub(crate) fn keep_spare(self) {
        if self.capacity_bytes() > SPARE_MAX_BYTES {
            return;
        }
        if let Ok(mut s) = SPARE.try_lock() {
            *s = Some(self);
        }
    }
}

/// Time step, filter and compatibility mode, shared by the kinematics of every method.
pub(crate) struct Ctx {
    /// `1/dt = f`.
    pub inv_dt: f64,
    pub filter: Option<Butterworth>,
    pub compat: Compat,
    /// The copies of the kernels that may run.
    pub level: Level,
}

impl Ctx {
    pub fn new(options: &Options) -> Result<Self, InvDynError> {
        Ok(Self {
            inv_dt: 1.0 / options.dt(),
            filter: options.filter()?,
            compat: options.compat,
            level: options.level,
        })
    }

    /// Low-pass filters the series in place, together (unchanged without a cut-off), with
    /// the work buffer `work`; `what` names them in an error.
    ///
    /// # Errors
    /// [`InvDynError::NonFiniteResult`] when a series holds NaN or infinity.
    pub fn smooth<const R: usize, const C: usize, const N: usize>(
        &self,
        series: [&mut [SMatrix<f64, R, C>]; N],
        work: &mut Vec<f64>,
        segment: usize,
        what: &'static str,
    ) -> Result<(), InvDynError> {
        let non_finite = |frame| InvDynError::NonFiniteResult {
            segment,
            frame,
            what,
        };
        match &self.filter {
            None => {
                let first_bad = series
                    .iter()
                    .filter_map(|s| s.iter().position(|m| m.iter().any(|v| !v.is_finite())))
                    .min();
                if let Some(frame) = first_bad {
                    return Err(non_finite(frame));
                }
            }
            Some(bw) => bw
                .filtfilt_in_place_with(series, work)
                .map_err(|e| match e {
                    RigidError::NonFinite { frame, .. } => non_finite(frame),
                    _ => non_finite(0),
                })?,
        }
        Ok(())
    }
}

/// MATLAB's `gradient` of the series `x(0..n)` at frame `i` (`x` given by index), as
/// [`kid3d_rigid::signal::derivative`]: `(x_{i+1} − x_{i−1}) f/2` inside, one-sided
/// `(x_1 − x_0) f` and `(x_{n−1} − x_{n−2}) f` at the ends.
#[inline(always)]
pub(crate) fn grad<T, F>(n: usize, i: usize, inv_dt: f64, x: F) -> T
where
    T: Copy + Sub<Output = T> + Mul<f64, Output = T>,
    F: Fn(usize) -> T,
{
    if i == 0 {
        (x(1) - x(0)) * inv_dt
    } else if i + 1 == n {
        (x(n - 1) - x(n - 2)) * inv_dt
    } else {
        (x(i + 1) - x(i - 1)) * (0.5 * inv_dt)
    }
}

/// `gradient(gradient(x))` at frame `i` (see [`grad`]).
#[inline(always)]
pub(crate) fn grad2<T, F>(n: usize, i: usize, inv_dt: f64, x: F) -> T
where
    T: Copy + Sub<Output = T> + Mul<f64, Output = T>,
    F: Fn(usize) -> T,
{
    if i >= 2 && i + 2 < n {
        let h = 0.5 * inv_dt;
        ((x(i + 2) - x(i)) * h - (x(i) - x(i - 2)) * h) * h
    } else {
        let g = |j: usize| grad(n, j, inv_dt, &x);
        grad(n, i, inv_dt, g)
    }
}

/// The minimum number of frames: more than the filter's padding when filtering, 2 for the
/// derivatives otherwise.
pub(crate) fn frames_needed(options: &Options) -> (usize, &'static str) {
    if options.fc.is_some() {
        (
            FILTFILT_PAD + 1,
            "zero-phase filtering pads 12 frames at each end",
        )
    } else {
        (2, "a time derivative needs two frames")
    }
}

/// The rotation `R` (SCS → ICS) and the origin `rP` of a segment's `Tuv` frame over frames
/// (`Extend_Segment_Fields`), the part of the kinematics every method has.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct Frames {
    /// Rotation `R` (SCS → ICS) of the `Tuv` frame.
    pub r: Vec<nalgebra::Matrix3<f64>>,
    /// Proximal endpoint `rP` (m).
    pub rp: Vec<Vector3<f64>>,
}

/// Checks the trial's shape (segments, frame counts) for `options`.
pub(crate) fn check_shape(trial: &Trial, options: &Options) -> Result<usize, InvDynError> {
    if trial.segments.len() < 5 {
        return Err(InvDynError::SegmentCount {
            expected: 5,
            got: trial.segments.len(),
        });
    }
    let n = trial.segments[0].q.len();
    for (i, s) in trial.segments.iter().enumerate().take(5) {
        if s.q.len() != n {
            return Err(InvDynError::FrameCount {
                field: format!("segment {i} Q"),
                expected: n,
                got: s.q.len(),
            });
        }
    }
    for (field, len) in [
        ("ground force", trial.grf_force.len()),
        ("ground moment", trial.grf_moment.len()),
    ] {
        if len != n {
            return Err(InvDynError::FrameCount {
                field: field.into(),
                expected: n,
                got: len,
            });
        }
    }
    let (needed, why) = frames_needed(options);
    if n < needed {
        return Err(InvDynError::TooFewFrames {
            got: n,
            needed,
            why,
        });
    }
    Ok(n)
}

/// Relative tolerance on the symmetry of an inertia tensor.
pub const INERTIA_SYMMETRY_TOLERANCE: f64 = 1e-9;

/// Checks a segment's inertial parameters: mass positive and finite, centre of mass
/// finite, inertia tensor finite, symmetric (`|I − Iᵀ| ≤ 1e-9 |I|`, elementwise) and
/// positive definite (Cholesky).
///
/// # Errors
/// [`InvDynError::InvalidMass`] or [`InvDynError::InvalidInertia`] naming the segment.
pub fn check_inertial(p: &InertialParameters, segment: usize) -> Result<(), InvDynError> {
    if !(p.mass.is_finite() && p.mass > 0.0) {
        return Err(InvDynError::InvalidMass {
            segment,
            mass: p.mass,
        });
    }
    let bad = |field, reason| InvDynError::InvalidInertia {
        segment,
        field,
        reason,
    };
    if !p.com.iter().all(|x| x.is_finite()) {
        return Err(bad("centre of mass", "non-finite"));
    }
    let i = &p.inertia;
    if !i.iter().all(|x| x.is_finite()) {
        return Err(bad("inertia tensor", "non-finite"));
    }
    let scale = i.amax();
    if (i - i.transpose()).amax() > INERTIA_SYMMETRY_TOLERANCE * scale {
        return Err(bad("inertia tensor", "not symmetric"));
    }
    if scale == 0.0 || Cholesky::new(*i).is_none() {
        return Err(bad("inertia tensor", "not positive definite"));
    }
    Ok(())
}

/// A vector series.
pub(crate) type Series<'a> = &'a [Vector3<f64>];

/// What every recursion reads besides its own kinematics: the ground (or wheel) wrench of
/// the frames `start..start + len` being computed (indexed like the outputs), the centre
/// of pressure (indexed by frame) and gravity.
pub(crate) struct Ground<'a> {
    /// The first frame.
    pub start: usize,
    /// Ground force of the frames (N, ICS).
    pub force: Series<'a>,
    /// Ground moment of the frames at the centre of pressure (N m, ICS).
    pub moment: Series<'a>,
    /// Centre of pressure, every frame.
    pub cop: Series<'a>,
    /// Gravity (m/s², ICS).
    pub g: Vector3<f64>,
}

/// What [`stage`] gives: distal force, moment, point; the segment's force and moment.
pub(crate) type Stage<'a> = (
    Series<'a>,
    Series<'a>,
    Series<'a>,
    &'a mut [Vector3<f64>],
    &'a mut [Vector3<f64>],
);

/// Segment `i`'s stage of a recursion (body segment `i + 1`): the distal wrench — force and
/// moment indexed like the outputs (the ground wrench for `i = 0`, else segment `i − 1`'s
/// outputs), its point indexed by frame (the centre of pressure, else `points[i]`, the
/// distal segment's `rP`) — and the segment's own force and moment outputs.
#[inline(always)]
pub(crate) fn stage<'a>(
    i: usize,
    out_f: &'a mut [&mut [Vector3<f64>]; 3],
    out_m: &'a mut [&mut [Vector3<f64>]; 3],
    ground: &Ground<'a>,
    points: [Series<'a>; 3],
) -> Stage<'a> {
    let (done_f, todo_f) = out_f.split_at_mut(i);
    let (done_m, todo_m) = out_m.split_at_mut(i);
    let (fd, md, pd): (Series, Series, Series) = if i == 0 {
        (ground.force, ground.moment, ground.cop)
    } else {
        (&*done_f[i - 1], &*done_m[i - 1], points[i])
    };
    (fd, md, pd, &mut *todo_f[0], &mut *todo_m[0])
}

/// Vector of the antisymmetric part of `m`'s upper-left 3×3 block:
/// `[(m₃₂ − m₂₃)/2, (m₁₃ − m₃₁)/2, (m₂₁ − m₁₂)/2]` (the toolbox's extraction of `ω` from
/// `W` and of `α` from `H`).
#[inline]
pub(crate) fn axial<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vector3<f64> {
    Vector3::new(
        (-m[(1, 2)] + m[(2, 1)]) / 2.0,
        (m[(0, 2)] - m[(2, 0)]) / 2.0,
        (-m[(0, 1)] + m[(1, 0)]) / 2.0,
    )
}
