//! The recursive dynamics (`Dynamics_VE/_HM/_WQ` and the dynamic part of
//! `Inverse_Dynamics_GC`): from the ground (or wheel) wrench at the centre of pressure,
//! segment by segment from the distal one up, the joint force and moment at each segment's
//! proximal endpoint, in ICS.

use nalgebra::{Cholesky, SVector, Vector3};

use kid3d_natcoord::{InertialParameters, Trial};

use rayon::prelude::*;

use crate::kinematics::{Kinematics, PARALLEL_MIN_FRAMES, check_shape};
use crate::lanes::{self, Lanes, M3, V3, WIDTH};
use crate::memory::FrameBuffer;
use crate::{InvDynError, Method, gc, hm, ve, wq};
use kid3d_simd::kernel;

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

/// Checks that `kin` holds what `method`'s dynamics reads for segments 1..=3.
fn check_kinematics(kin: &Kinematics, n: usize) -> Result<(), InvDynError> {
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
    if kin.segments[0].rp.len() != n {
        return Err(bad(0, "rP", kin.segments[0].rp.len()));
    }
    for i in 1..=3 {
        let s = &kin.segments[i];
        let lens: &[(&str, usize)] = match kin.method {
            Method::VE => &[
                ("R", s.r.len()),
                ("rP", s.rp.len()),
                ("omega", s.omega.len()),
                ("alpha", s.alpha.len()),
                ("a", s.a.len()),
            ],
            Method::WQ => &[
                ("q", s.q.len()),
                ("rP", s.rp.len()),
                ("omega", s.omega.len()),
                ("alpha", s.alpha.len()),
                ("a", s.a.len()),
            ],
            Method::HM => &[("R", s.r.len()), ("rP", s.rp.len()), ("H", s.h.len())],
            Method::GC => &[("Q''", s.qdd.len()), ("rP", s.rp.len())],
        };
        if let Some((what, got)) = lens.iter().find(|(_, l)| *l != n) {
            return Err(bad(i, what, *got));
        }
        if kin.method == Method::GC && s.gc.is_none() {
            return Err(bad(i, "GC model", 0));
        }
    }
    Ok(())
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
    check_kinematics(kin, n)?;
    check_ground(trial)?;
    out.resize_with(4, JointWrench::default);
    out.truncate(4);
    // the multipliers of the direct GC solver are appended frame by frame: sequential
    let direct = kin.method == Method::GC && opts.gc_solver == crate::GcSolver::Direct;
    let jcs = jcs && !direct;
    // every series is overwritten whole: sized, not cleared (no zeroing pass when a
    // buffer is reused at the same length)
    let zero = Vector3::zeros();
    for (j, w) in out.iter_mut().enumerate() {
        w.lagrange.clear();
        w.force.resize_frames(n, zero);
        w.moment.resize_frames(n, zero);
        let projected = if jcs && j > 0 { n } else { 0 };
        w.force_jcs.resize_frames(projected, zero);
        w.moment_jcs.resize_frames(projected, zero);
    }
    out[0].force.copy_from_slice(&trial.grf_force);
    out[0].moment.copy_from_slice(&trial.grf_moment);
    let g = opts.gravity;
    let seg = &kin.segments;
    let (j0, rest) = out.split_at_mut(1);
    let frames = Frames {
        trial,
        kin,
        p,
        f0: &j0[0].force[..n],
        m0: &j0[0].moment[..n],
        cop: &seg[0].rp[..n],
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
                &seg[joint].r[frames.clone()],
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
    /// [`recurse`] in the copy `level` picks (AVX-512, AVX or portable,
    /// [`kid3d_simd::kernel!`]).
    fn recurse_dispatch<L>(t; fr: &Frames<'_>,
        start: usize,
        out_f: [&mut [Vector3<f64>]; 3],
        out_m: [&mut [Vector3<f64>]; 3],
        lagrange: Option<[&mut Vec<SVector<f64, 6>>; 3]>,
    ) -> Result<(), InvDynError> {
        recurse::<L>(t, fr, start, out_f, out_m, lagrange)
    }
}

/// What the frame loop of [`dynamics_into`] reads.
struct Frames<'a> {
    trial: &'a Trial,
    kin: &'a Kinematics,
    p: [&'a InertialParameters; 3],
    f0: &'a [Vector3<f64>],
    m0: &'a [Vector3<f64>],
    cop: &'a [Vector3<f64>],
    g: Vector3<f64>,
}

/// The frame loop of [`dynamics_into`] over frames `start..start + out_f[0].len()`: frame
/// by frame, up the chain (the distal wrench stays in registers), into the joint outputs
/// (indexed from `start`); the GC multipliers are appended to `lagrange` when given.
#[inline(always)]
fn recurse<L: Lanes>(
    t: L::Token,
    fr: &Frames,
    start: usize,
    mut out_f: [&mut [Vector3<f64>]; 3],
    mut out_m: [&mut [Vector3<f64>]; 3],
    mut lagrange: Option<[&mut Vec<SVector<f64, 6>>; 3]>,
) -> Result<(), InvDynError> {
    let Frames {
        trial,
        kin,
        p,
        f0,
        m0,
        cop,
        g,
    } = *fr;
    let frames = start..start + out_f[0].len();
    let n = frames.len();
    let (seg, opts) = (&kin.segments, &kin.options);
    let ground = (&f0[frames.clone()], &m0[frames.clone()], cop);
    let s = [&seg[1], &seg[2], &seg[3]];
    match kin.method {
        Method::VE | Method::WQ => {
            let ve = kin.method == Method::VE;
            // segment by segment over the frames, the distal wrench read back from the
            // previous segment's output: about ten memory streams at a time instead of
            // thirty, which the hardware prefetchers follow
            // four frames at a time (`ve::newton_euler_lanes`, bitwise `ve::newton_euler`)
            for i in 0..3 {
                let (fd, md, pd, of, om) = stage(i, &mut out_f, &mut out_m, ground, seg);
                let si = s[i];
                let pl = ve::InertiaLanes::<L>::new(t, p[i]);
                let gl = V3::<L>::splat(t, &g);
                for o in (0..n).step_by(WIDTH) {
                    let k = start + o;
                    if ve {
                        lanes::prefetch_ahead(&si.r, k);
                    } else {
                        lanes::prefetch_ahead(&si.q, k);
                    }
                    for x in [&si.rp, &si.omega, &si.alpha, &si.a, pd] {
                        lanes::prefetch_ahead(x, k);
                    }
                    lanes::prefetch_ahead(fd, o);
                    lanes::prefetch_ahead(md, o);
                    // VE uses the rotation of the Tuv frame, WQ the one of its quaternion
                    let r = if ve {
                        M3::<L>::load(t, &si.r, k)
                    } else {
                        wq::rotation_lanes(t, &si.q, k)
                    };
                    let (f, m) = ve::newton_euler_lanes(
                        &pl,
                        &r,
                        &V3::load(t, &si.rp, k),
                        &V3::load(t, &si.omega, k),
                        &V3::load(t, &si.alpha, k),
                        &V3::load(t, &si.a, k),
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
        Method::HM => {
            let js = [1, 2, 3].map(|i| hm::pseudo_inertia(p[i - 1], opts.compat));
            // segment by segment over the frames (see VE/WQ); the distal wrench matrix is
            // formed again from the previous segment's force and moment at its rP
            for i in 0..3 {
                let (fd, md, pd, of, om) = stage(i, &mut out_f, &mut out_m, ground, seg);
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
                let (m, gl) = (L::splat(t, js[(3, 3)]), V3::<L>::splat(t, &g));
                // four frames at a time (`hm::phi_step_lanes`, bitwise `hm::phi_step`)
                for o in (0..n).step_by(WIDTH) {
                    let k = start + o;
                    lanes::prefetch_ahead(&si.h, k);
                    lanes::prefetch_ahead(&si.r, k);
                    lanes::prefetch_ahead(&si.rp, k);
                    lanes::prefetch_ahead(pd, k);
                    lanes::prefetch_ahead(fd, o);
                    lanes::prefetch_ahead(md, o);
                    let rp = V3::load(t, &si.rp, k);
                    let phi = hm::OriginWrenchLanes::at(
                        &V3::load(t, fd, o),
                        &V3::load(t, md, o),
                        &V3::load(t, pd, k),
                    );
                    let h = hm::load_h(t, &si.h, k);
                    let phi = hm::phi_step_lanes(
                        &phi,
                        &j3s,
                        &jv,
                        m,
                        &M3::load(t, &si.r, k),
                        &rp,
                        &h,
                        &gl,
                    );
                    let (f, mo) = phi.about(&rp);
                    f.store(of, o);
                    mo.store(om, o);
                }
            }
        }
        Method::GC => {
            let solver = opts.gc_solver;
            let models = [1, 2, 3].map(|i| seg[i].gc.expect("checked GC model"));
            if let Some(lagrange) = lagrange.as_mut() {
                for l in lagrange.iter_mut() {
                    l.reserve(n);
                }
            }
            // segment by segment over the frames (see VE/WQ): a singular system is reported
            // at the lowest segment that has one, at its first such frame
            for i in 0..3 {
                let (fd, md, pd, of, om) = stage(i, &mut out_f, &mut out_m, ground, seg);
                let (q, qdd) = (&trial.segments[i + 1].q, &seg[i + 1].qdd);
                if solver == crate::GcSolver::NullSpace {
                    // four frames at a time (`gc::null_space_step_lanes`, bitwise
                    // `gc::wrench_step`); the null-space form has no singular system
                    for o in (0..n).step_by(WIDTH) {
                        let k = start + o;
                        lanes::prefetch_ahead(q, k);
                        lanes::prefetch_ahead(qdd, k);
                        lanes::prefetch_ahead(pd, k);
                        lanes::prefetch_ahead(fd, o);
                        lanes::prefetch_ahead(md, o);
                        let (f, m) = gc::null_space_step_lanes::<L>(
                            &models[i],
                            lanes::block(q, k),
                            lanes::block(qdd, k),
                            &V3::load(t, fd, o),
                            &V3::load(t, md, o),
                            &V3::load(t, pd, k),
                            &g,
                        );
                        f.store(of, o);
                        m.store(om, o);
                    }
                    continue;
                }
                for (o, k) in frames.clone().enumerate() {
                    let (fd, md, pd) = (fd[o], md[o], pd[k]);
                    let (f, m, l) =
                        gc::wrench_step(&models[i], &q[k], &qdd[k], &fd, &md, &pd, &g, solver)
                            .map_err(|what| InvDynError::Singular {
                                segment: i + 1,
                                frame: k,
                                what,
                            })?;
                    of[o] = f;
                    om[o] = m;
                    if let (Some(l), Some(lagrange)) = (l, lagrange.as_mut()) {
                        lagrange[i].push(l);
                    }
                }
            }
        }
    }
    Ok(())
}

/// Segment `i`'s stage of [`recurse`] (body segment `i + 1`): the distal wrench — force and
/// moment indexed like the outputs (the ground wrench for `i = 0`, else segment `i − 1`'s
/// outputs), its point indexed by frame (the centre of pressure, else the distal segment's
/// `rP`) — and the segment's own force and moment outputs.
#[inline(always)]
fn stage<'a>(
    i: usize,
    out_f: &'a mut [&mut [Vector3<f64>]; 3],
    out_m: &'a mut [&mut [Vector3<f64>]; 3],
    ground: (Series<'a>, Series<'a>, Series<'a>),
    seg: &'a [crate::SegmentKinematics],
) -> Stage<'a> {
    let (done_f, todo_f) = out_f.split_at_mut(i);
    let (done_m, todo_m) = out_m.split_at_mut(i);
    let (fd, md, pd): (Series, Series, Series) = if i == 0 {
        ground
    } else {
        (&*done_f[i - 1], &*done_m[i - 1], &seg[i].rp)
    };
    (fd, md, pd, &mut *todo_f[0], &mut *todo_m[0])
}

/// A vector series.
type Series<'a> = &'a [Vector3<f64>];

/// What [`stage`] gives: distal force, moment, point; the segment's force and moment.
type Stage<'a> = (
    Series<'a>,
    Series<'a>,
    Series<'a>,
    &'a mut [Vector3<f64>],
    &'a mut [Vector3<f64>],
);
