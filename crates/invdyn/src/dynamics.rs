//! The recursive dynamics (`Dynamics_VE/_HM/_WQ` and the dynamic part of
//! `Inverse_Dynamics_GC`): from the ground (or wheel) wrench at the centre of pressure,
//! segment by segment from the distal one up, the joint force and moment at each segment's
//! proximal endpoint, in ICS.
//!
//! This module is the dispatcher: it checks the inputs, splits the frames into tiles (in
//! parallel on long trials) and runs the method's recursion step, which lives beside its
//! kinematics in the method's file ([`ve`], [`hm`], [`gc`]; [`wq`] runs VE's with its own
//! rotations),
//! then the JCS projection of each tile.

use nalgebra::{SVector, Vector3};

use kid3d_natcoord::{InertialParameters, NaturalCoordinates, Trial};
use kid3d_rigid::Compat;

use rayon::prelude::*;

use crate::common::{Ground, PARALLEL_MIN_FRAMES, check_shape};
/// The checks of inertial parameters (defined in the shared helpers).
pub use crate::common::{INERTIA_SYMMETRY_TOLERANCE, check_inertial};
use crate::kinematics::{Kinematics, SegmentKinematics};
use crate::{GcSolver, InvDynError, Method, gc, hm, ve, wq};
use kid3d_simd::kernel;
use kid3d_simd::memory::FrameBuffer;

/// The wrench at one joint over frames: the action of the proximal segment on the distal
/// one, at the distal segment's proximal endpoint `rP`, in ICS (joint 0: the ground wrench,
/// the action of the foot on the plate / the hand on the wheel at the centre of pressure).
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct JointWrench {
    /// Force `F` (N, ICS).
    pub force: Vec<Vector3<f64>>,
    /// Moment `M` (N m, ICS, about the distal segment's `rP`; joint 0: about the centre of
    /// pressure).
    pub moment: Vec<Vector3<f64>>,
    /// Force components on the JCS axes (non-orthogonal projection, see [`crate::jcs`]);
    /// empty for joint 0 and from [`dynamics`].
    pub force_jcs: Vec<Vector3<f64>>,
    /// Moment components on the JCS axes; empty for joint 0 and from [`dynamics`].
    pub moment_jcs: Vec<Vector3<f64>>,
    /// GC with [`crate::GcSolver::Direct`] only (joints 1..=3): the Lagrange multipliers
    /// `λʳ` of the six rigid-body constraints of the distal segment.
    pub lagrange: Vec<SVector<f64, 6>>,
}

impl JointWrench {
    /// The bytes the series hold (their capacity).
    pub(crate) fn capacity_bytes(&self) -> usize {
        use crate::common::bytes;
        bytes(&self.force)
            + bytes(&self.moment)
            + bytes(&self.force_jcs)
            + bytes(&self.moment_jcs)
            + bytes(&self.lagrange)
    }
}

fn inertial(trial: &Trial, segment: usize) -> Result<&InertialParameters, InvDynError> {
    let p = trial.segments[segment]
        .inertial
        .as_ref()
        .ok_or(InvDynError::MissingInertia { segment })?;
    check_inertial(p, segment)?;
    Ok(p)
}

/// Checks the ground wrench of the trial (finite).
fn check_ground(trial: &Trial) -> Result<(), InvDynError> {
    for (frame, (f, m)) in trial.grf_force.iter().zip(&trial.grf_moment).enumerate() {
        if !f.iter().all(|x| x.is_finite()) {
            return Err(InvDynError::NonFiniteWrench {
                frame,
                field: "force",
            });
        }
        if !m.iter().all(|x| x.is_finite()) {
            return Err(InvDynError::NonFiniteWrench {
                frame,
                field: "moment",
            });
        }
    }
    Ok(())
}

/// The kinematics of segments 1..=3 as their method's recursion reads them.
#[derive(Clone, Copy)]
enum Chain<'a> {
    Ve([&'a ve::SegmentKinematics; 3]),
    Hm([&'a hm::SegmentKinematics; 3]),
    Wq([&'a wq::SegmentKinematics; 3]),
    Gc([&'a gc::SegmentKinematics; 3]),
}

/// The kinematics of segments 1..=3 of `kin` for its method's recursion, checked: computed
/// by that method, with the trial's `n` frames (and a centre of mass for VE and WQ).
fn check_kinematics(kin: &Kinematics, n: usize) -> Result<Chain<'_>, InvDynError> {
    let bad = |segment: usize, what: &str, got: usize| InvDynError::FrameCount {
        field: format!("segment {segment} {what} kinematics"),
        expected: n,
        got,
    };
    if kin.segments.len() < 5 {
        return Err(InvDynError::SegmentCount {
            expected: 5,
            got: kin.segments.len(),
        });
    }
    if kin.segments[0].rp().len() != n {
        return Err(bad(0, "rP", kin.segments[0].rp().len()));
    }
    let check = |i: usize, lens: &[(&str, usize)]| match lens.iter().find(|(_, l)| *l != n) {
        Some((what, got)) => Err(bad(i, what, *got)),
        None => Ok(()),
    };
    let com_a = |c: &Option<crate::common::CentreOfMass>| c.as_ref().map_or(0, |c| c.a.len());
    macro_rules! chain {
        ($variant:ident, |$s:ident| $lens:expr) => {{
            let mut out = Vec::with_capacity(3);
            for i in 1..=3 {
                let SegmentKinematics::$variant($s) = &kin.segments[i] else {
                    return Err(bad(i, kin.method.name(), 0));
                };
                check(i, &$lens)?;
                out.push($s);
            }
            Chain::$variant([out[0], out[1], out[2]])
        }};
    }
    Ok(match kin.method {
        Method::VE => chain!(Ve, |s| [
            ("R", s.r.len()),
            ("rP", s.rp.len()),
            ("omega", s.omega.len()),
            ("alpha", s.alpha.len()),
            ("a", com_a(&s.com)),
        ]),
        Method::WQ => chain!(Wq, |s| [
            ("q", s.q.len()),
            ("rP", s.rp.len()),
            ("omega", s.omega.len()),
            ("alpha", s.alpha.len()),
            ("a", com_a(&s.com)),
        ]),
        Method::HM => chain!(Hm, |s| [
            ("R", s.r.len()),
            ("rP", s.rp.len()),
            ("H", s.h.len())
        ]),
        Method::GC => chain!(Gc, |s| [("Q''", s.qdd.len()), ("rP", s.rp.len())]),
    })
}

/// The recursive dynamics of joints 1..=3 from kinematics computed by
/// [`crate::segment_kinematics`] on the same trial: entry `j` of the result is joint `j`
/// (0 = the ground wrench as given, 1 = ankle/wrist, 2 = knee/elbow, 3 = hip/shoulder),
/// without JCS components. Gravity, compatibility mode and the GC solver are those of
/// `kin.options`.
///
/// # Errors
/// [`InvDynError::SegmentCount`] / [`InvDynError::FrameCount`] when `kin` does not fit the
/// trial; [`InvDynError::NonFiniteWrench`] for NaN in the ground wrench;
/// [`InvDynError::MissingInertia`], [`InvDynError::InvalidMass`],
/// [`InvDynError::InvalidInertia`] for segments 1..=3; [`InvDynError::Singular`] (GC, direct
/// solver: the lowest segment with a singular system, at its first such frame).
pub fn dynamics(trial: &Trial, kin: &Kinematics) -> Result<Vec<JointWrench>, InvDynError> {
    let mut out = Vec::new();
    dynamics_into(trial, kin, &mut out)?;
    Ok(out)
}

/// [`dynamics()`] into `out`, reusing its allocations.
///
/// # Errors
/// As [`dynamics()`].
pub fn dynamics_into(
    trial: &Trial,
    kin: &Kinematics,
    out: &mut Vec<JointWrench>,
) -> Result<(), InvDynError> {
    dynamics_jcs_into(trial, kin, out, false).map(|_| ())
}

/// Frames of a tile of [`dynamics_jcs_into`]: the recursion's outputs of a tile (three
/// joints' force and moment, 48 B a frame each) and what the JCS projection reads back
/// (the proximal `Q`, the distal `R`) stay in the L2 cache between the two.
const TILE: usize = 512;

/// One tile of the joint outputs: frames `start..start + len` of joints 1..=3.
struct Tile<'a> {
    start: usize,
    force: [&'a mut [Vector3<f64>]; 3],
    moment: [&'a mut [Vector3<f64>]; 3],
    /// Empty slices without the JCS projection.
    force_jcs: [&'a mut [Vector3<f64>]; 3],
    moment_jcs: [&'a mut [Vector3<f64>]; 3],
}

/// The tiles of `TILE` frames of the outputs of joints 1..=3 (`joints` = `out[1..=3]`, the
/// wrenches sized; the JCS outputs sized like them, or empty).
fn tiles(joints: &mut [JointWrench]) -> Vec<Tile<'_>> {
    type Chunks<'a> = std::slice::ChunksMut<'a, Vector3<f64>>;
    fn chunks(v: &mut [Vector3<f64>]) -> Chunks<'_> {
        v.chunks_mut(TILE)
    }
    let [j1, j2, j3] = joints else {
        unreachable!("three joints")
    };
    let mut f = [&mut j1.force, &mut j2.force, &mut j3.force].map(|v| chunks(v));
    let mut m = [&mut j1.moment, &mut j2.moment, &mut j3.moment].map(|v| chunks(v));
    let mut fj = [&mut j1.force_jcs, &mut j2.force_jcs, &mut j3.force_jcs].map(|v| chunks(v));
    let mut mj = [&mut j1.moment_jcs, &mut j2.moment_jcs, &mut j3.moment_jcs].map(|v| chunks(v));
    // empty JCS outputs give empty tiles
    fn next3<'a>(c: &mut [Chunks<'a>; 3]) -> [&'a mut [Vector3<f64>]; 3] {
        let [a, b, d] = c;
        [
            a.next().unwrap_or_default(),
            b.next().unwrap_or_default(),
            d.next().unwrap_or_default(),
        ]
    }
    let mut out = Vec::new();
    let mut start = 0;
    while let ([Some(f1), Some(f2), Some(f3)], [Some(m1), Some(m2), Some(m3)]) = (
        [f[0].next(), f[1].next(), f[2].next()],
        [m[0].next(), m[1].next(), m[2].next()],
    ) {
        let len = f1.len();
        out.push(Tile {
            start,
            force: [f1, f2, f3],
            moment: [m1, m2, m3],
            force_jcs: next3(&mut fj),
            moment_jcs: next3(&mut mj),
        });
        start += len;
    }
    out
}

/// [`dynamics_into`] and, with `jcs`, the JCS components of joints 1..=3 (`force_jcs`,
/// `moment_jcs`, as [`crate::jcs::project_pair_into`]) computed tile by tile right after
/// the recursion of each tile of frames, while its wrenches are in the cache.
///
/// `Ok(false)` when some frame's JCS is degenerate: the JCS outputs are then incomplete,
/// and the caller projects again joint by joint to report the first degenerate frame in
/// joint order (the wrenches are complete). With the direct GC solver (frame by frame,
/// sequential) the projection is left to the caller too (`Ok(false)`).
///
/// # Errors
/// As [`dynamics()`].
pub(crate) fn dynamics_jcs_into(
    trial: &Trial,
    kin: &Kinematics,
    out: &mut Vec<JointWrench>,
    jcs: bool,
) -> Result<bool, InvDynError> {
    let opts = &kin.options;
    let n = check_shape(trial, opts)?;
    let p = [
        inertial(trial, 1)?,
        inertial(trial, 2)?,
        inertial(trial, 3)?,
    ];
    let chain = check_kinematics(kin, n)?;
    check_ground(trial)?;
    out.resize_with(4, JointWrench::default);
    out.truncate(4);
    // the multipliers of the direct GC solver are appended frame by frame: sequential
    let direct = kin.method == Method::GC && opts.gc_solver == GcSolver::Direct;
    let jcs = jcs && !direct;
    // every series is overwritten whole: sized, not cleared (no zeroing pass when a
    // buffer is reused at the same length, none either on fresh memory)
    for (j, w) in out.iter_mut().enumerate() {
        w.lagrange.clear();
        if j == 0 {
            // the ground wrench as given
            w.force.clone_from(&trial.grf_force);
            w.moment.clone_from(&trial.grf_moment);
        } else {
            w.force.resize_frames(n);
            w.moment.resize_frames(n);
        }
        let projected = if jcs && j > 0 { n } else { 0 };
        w.force_jcs.resize_frames(projected);
        w.moment_jcs.resize_frames(projected);
    }
    let g = opts.gravity;
    let seg = &kin.segments;
    let (j0, rest) = out.split_at_mut(1);
    let frames = Frames {
        chain,
        q: [1, 2, 3].map(|i| trial.segments[i].q.as_slice()),
        p,
        compat: opts.compat,
        solver: opts.gc_solver,
        f0: &j0[0].force[..n],
        m0: &j0[0].moment[..n],
        cop: &seg[0].rp()[..n],
        g,
    };
    if direct {
        let [j1, j2, j3] = rest else {
            unreachable!("three joints")
        };
        let out_f = [&mut j1.force[..n], &mut j2.force[..n], &mut j3.force[..n]];
        let out_m = [
            &mut j1.moment[..n],
            &mut j2.moment[..n],
            &mut j3.moment[..n],
        ];
        let lagrange = [&mut j1.lagrange, &mut j2.lagrange, &mut j3.lagrange];
        recurse_dispatch(opts.level, &frames, 0, out_f, out_m, Some(lagrange))?;
        return Ok(false);
    }
    // tile by tile (in parallel on long trials): the recursion, then the projections
    let tile = |t: Tile<'_>| -> Result<bool, InvDynError> {
        let Tile {
            start,
            force: [f1, f2, f3],
            moment: [m1, m2, m3],
            force_jcs,
            moment_jcs,
        } = t;
        recurse_dispatch(
            opts.level,
            &frames,
            start,
            [&mut *f1, &mut *f2, &mut *f3],
            [&mut *m1, &mut *m2, &mut *m3],
            None,
        )?;
        if !jcs {
            return Ok(true);
        }
        let frames = start..start + f1.len();
        let (force, moment) = ([&*f1, &*f2, &*f3], [&*m1, &*m2, &*m3]);
        for (j, (fj, mj)) in force_jcs.into_iter().zip(moment_jcs).enumerate() {
            let joint = j + 1;
            let projected = crate::jcs::project_blocks(
                opts.level,
                joint,
                force[j],
                moment[j],
                &trial.segments[joint + 1].q[frames.clone()],
                &seg[joint].r().unwrap_or_default()[frames.clone()],
                fj,
                mj,
            );
            if projected.is_err() {
                return Ok(false);
            }
        }
        Ok(true)
    };
    let tiles = tiles(rest);
    // the first error in frame order (the recursion's), else whether every JCS was defined
    let results: Vec<Result<bool, InvDynError>> = if n >= PARALLEL_MIN_FRAMES {
        tiles.into_par_iter().map(tile).collect()
    } else {
        tiles.into_iter().map(tile).collect()
    };
    let mut complete = true;
    for r in results {
        complete &= r?;
    }
    Ok(complete)
}

kernel! {
    /// The recursion of the method of `fr` over frames `start..start + out_f[0].len()`, into
    /// the joint outputs (indexed from `start`; the GC multipliers appended to `lagrange`
    /// when given), in the copy `level` picks ([`kid3d_simd::kernel!`]): `ve::recurse`
    /// (VE, and WQ with its rotations), `hm::recurse` or `gc::recurse`.
    fn recurse_dispatch<L>(t; fr: &Frames<'_>,
        start: usize,
        out_f: [&mut [Vector3<f64>]; 3],
        out_m: [&mut [Vector3<f64>]; 3],
        lagrange: Option<[&mut Vec<SVector<f64, 6>>; 3]>,
    ) -> Result<(), InvDynError> {
        let frames = start..start + out_f[0].len();
        let ground = Ground {
            start,
            force: &fr.f0[frames.clone()],
            moment: &fr.m0[frames],
            cop: fr.cop,
            g: fr.g,
        };
        match fr.chain {
            Chain::Ve(s) => ve::recurse::<L, _>(t, &ground, fr.p, s, out_f, out_m),
            Chain::Hm(s) => hm::recurse::<L>(t, &ground, fr.p, fr.compat, s, out_f, out_m),
            Chain::Wq(s) => ve::recurse::<L, _>(t, &ground, fr.p, s, out_f, out_m),
            Chain::Gc(s) => {
                return gc::recurse::<L>(t, &ground, fr.q, s, fr.solver, out_f, out_m, lagrange);
            }
        }
        Ok(())
    }
}

/// What the frame loop of [`dynamics_into`] reads.
struct Frames<'a> {
    /// The kinematics of segments 1..=3, by method.
    chain: Chain<'a>,
    /// The natural coordinates of segments 1..=3 (GC).
    q: [&'a [NaturalCoordinates]; 3],
    /// The inertial parameters of segments 1..=3.
    p: [&'a InertialParameters; 3],
    /// HM's pseudo-inertia.
    compat: Compat,
    /// GC's solver.
    solver: GcSolver,
    /// The ground wrench, every frame.
    f0: &'a [Vector3<f64>],
    m0: &'a [Vector3<f64>],
    /// The centre of pressure, every frame.
    cop: &'a [Vector3<f64>],
    /// Gravity.
    g: Vector3<f64>,
}
