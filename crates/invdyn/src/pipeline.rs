//! The entry point: kinematics, recursive dynamics and JCS components in one call.

use std::sync::Mutex;

use nalgebra::Vector3;
use rayon::prelude::*;

use kid3d_natcoord::Trial;

use crate::common::{PARALLEL_MIN_FRAMES, Scratch};
use crate::dynamics::{JointWrench, dynamics_jcs_into};
use crate::jcs::{Expression, express, project_pair_into};
use crate::kinematics::{Kinematics, SegmentKinematics, segment_kinematics_into};
use crate::{InvDynError, Method, Options};

/// A joint's force and moment series (as components of some basis).
pub type ForceMoment = (Vec<Vector3<f64>>, Vec<Vector3<f64>>);

/// The result of [`inverse_dynamics`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct InverseDynamics {
    /// The method used.
    pub method: Method,
    /// The options used.
    pub options: Options,
    /// Joint wrenches, entry `j` = joint `j`: 0 the ground wrench as given (action of the
    /// foot on the plate / hand on the wheel at the centre of pressure), 1 ankle/wrist,
    /// 2 knee/elbow, 3 hip/shoulder: the action of the proximal segment on the distal one
    /// at the distal segment's `rP`, in ICS, with JCS components (non-orthogonal
    /// projection) for joints 1..=3.
    pub joints: Vec<JointWrench>,
    /// Segment kinematics, entry `i` = segment `i` (see [`SegmentKinematics`]).
    pub segments: Vec<SegmentKinematics>,
    scratch: Scratch,
}

/// The series of the last [`InverseDynamics`] dropped, for the next call of
/// [`inverse_dynamics`] to write into (see [`inverse_dynamics`]).
static SPARE: Mutex<Option<Buffers>> = Mutex::new(None);

/// The largest result kept for reuse when dropped: 512 MiB (a trial of some 250,000
/// frames by HM, the method with the most series).
pub const RECYCLE_MAX_BYTES: usize = 512 << 20;

/// The series of a result, without its meaning.
struct Buffers {
    joints: Vec<JointWrench>,
    segments: Vec<SegmentKinematics>,
    scratch: Scratch,
}

impl Buffers {
    fn capacity_bytes(&self) -> usize {
        self.joints
            .iter()
            .map(JointWrench::capacity_bytes)
            .sum::<usize>()
            + self
                .segments
                .iter()
                .map(SegmentKinematics::capacity_bytes)
                .sum::<usize>()
            + self.scratch.capacity_bytes()
    }
}

/// Frees the series that the last dropped [`InverseDynamics`] left for reuse (see
/// [`inverse_dynamics`]); returns the bytes freed. For a program that is done with
/// inverse dynamics and wants that memory back at once.
///
/// ```
/// use kid3d_invdyn::{inverse_dynamics, release_recycled, Method, Options};
/// use kid3d_synth::chain::{ChainSpec, chain_trial};
/// let s = chain_trial(&ChainSpec::default(), 60, 100.0);
/// drop(inverse_dynamics(&s.trial, Method::VE, &Options::default()).unwrap());
/// assert!(release_recycled() > 0);
/// assert_eq!(release_recycled(), 0);
/// ```
pub fn release_recycled() -> usize {
    let spare = SPARE.lock().map(|mut s| s.take()).unwrap_or_default();
    spare.map_or(0, |b| b.capacity_bytes())
}

impl Drop for InverseDynamics {
    /// Keeps the series (up to [`RECYCLE_MAX_BYTES`]) for the next [`inverse_dynamics`]
    /// call, in place of smaller ones kept before.
    fn drop(&mut self) {
        let b = Buffers {
            joints: std::mem::take(&mut self.joints),
            segments: std::mem::take(&mut self.segments),
            scratch: std::mem::take(&mut self.scratch),
        };
        let bytes = b.capacity_bytes();
        if bytes == 0 || bytes > RECYCLE_MAX_BYTES {
            return;
        }
        // never wait: another thread taking or giving buffers makes this one a plain drop
        if let Ok(mut spare) = SPARE.try_lock()
            && spare.as_ref().is_none_or(|s| s.capacity_bytes() <= bytes)
        {
            *spare = Some(b);
        }
    }
}

impl Default for InverseDynamics {
    /// An empty result, to be filled by [`inverse_dynamics_into`].
    fn default() -> Self {
        Self {
            method: Method::VE,
            options: Options::default(),
            joints: Vec::new(),
            segments: Vec::new(),
            scratch: Scratch::default(),
        }
    }
}

impl InverseDynamics {
    /// Force and moment of joint `joint` (1..=3) expressed as `expression` says
    /// ([`crate::jcs`]); `trial` must be the trial the result was computed from.
    ///
    /// # Errors
    /// [`InvDynError::SegmentCount`] for a joint outside 1..=3 or a trial with too few
    /// segments; as [`crate::jcs::express`].
    pub fn express(
        &self,
        trial: &Trial,
        joint: usize,
        expression: Expression,
    ) -> Result<ForceMoment, InvDynError> {
        if !(1..=3).contains(&joint) || trial.segments.len() < 5 || self.segments.len() < 5 {
            return Err(InvDynError::SegmentCount {
                expected: 5,
                got: trial.segments.len().min(self.segments.len()),
            });
        }
        let w = &self.joints[joint];
        let (q, rp, rd) = (
            &trial.segments[joint + 1].q,
            self.segments[joint + 1].r().unwrap_or_default(),
            self.segments[joint].r().unwrap_or_default(),
        );
        Ok((
            express(joint, &w.force, q, rp, rd, expression)?,
            express(joint, &w.moment, q, rp, rd, expression)?,
        ))
    }
}

/// Inverse dynamics of a trial by `method`: segment kinematics
/// ([`crate::segment_kinematics`]), the recursive dynamics from the ground wrench up
/// ([`crate::dynamics()`]), and the JCS components of joints 1..=3 ([`crate::jcs`]), as
/// `Inverse_Dynamics_*` followed by the JCS projection of `Main_Question_3`/`_6`.
///
/// With the default options the results are correct (`REFERENCE.md`'s `*fix` variants);
/// with `options.compat = Compat::Toolbox2016` they are the toolbox's, defects included.
///
/// Trials of [`crate::kinematics::PARALLEL_MIN_FRAMES`] frames or more run in parallel on
/// rayon's current pool (the segments' kinematics, blocks of frames of the recursion, the
/// joints' projections); the results are bitwise those of one thread (run inside
/// `rayon::ThreadPool::install` to choose the threads).
///
/// # Errors
/// As [`crate::segment_kinematics`], [`crate::dynamics()`] and [`crate::jcs::express`]:
/// every error names the segment, frame or option at fault.
///
/// ```
/// use kid3d_invdyn::{inverse_dynamics, Method, Options};
/// use kid3d_synth::chain::{ChainSpec, chain_trial};
/// let s = chain_trial(&ChainSpec::default(), 60, 100.0);
/// let id = inverse_dynamics(&s.trial, Method::WQ, &Options::default()).unwrap();
/// assert_eq!(id.joints.len(), 4);
/// assert_eq!(id.joints[3].moment_jcs.len(), 60);
/// ```
pub fn inverse_dynamics(
    trial: &Trial,
    method: Method,
    options: &Options,
) -> Result<InverseDynamics, InvDynError> {
    let mut out = recycled();
    inverse_dynamics_into(trial, method, options, &mut out)?;
    Ok(out)
}

/// An empty result holding the series of the last result dropped, if any (the memory
/// [`inverse_dynamics`] writes into).
///
/// A result of a long trial holds some 1.2–2 kB a frame (100,000 frames: 120–200 MB).
/// Memory that the allocator returns to the system between two calls comes back as fresh
/// pages, each cleared by the kernel on its first write: measured, that made a call
/// 2–4 times the cost of writing into reused outputs ([`inverse_dynamics_into`]). So a
/// result dropped keeps its series (up to [`RECYCLE_MAX_BYTES`]) for the next call, which
/// writes into them as `inverse_dynamics_into` would (the values are the same bits either
/// way: every value is overwritten); [`release_recycled`] frees them.
fn recycled() -> InverseDynamics {
    let spare = SPARE.try_lock().ok().and_then(|mut s| s.take());
    let mut out = InverseDynamics::default();
    if let Some(b) = spare {
        out.joints = b.joints;
        out.segments = b.segments;
        out.scratch = b.scratch;
    }
    out
}

/// [`inverse_dynamics`] into `out`, reusing its allocations: for repeated calls (a
/// stream of trials, a benchmark) this avoids allocating and first-touching the output
/// series each time. On error `out` holds partial results.
///
/// # Errors
/// As [`inverse_dynamics`].
pub fn inverse_dynamics_into(
    trial: &Trial,
    method: Method,
    options: &Options,
    out: &mut InverseDynamics,
) -> Result<(), InvDynError> {
    let mut kin = Kinematics {
        segments: std::mem::take(&mut out.segments),
        scratch: std::mem::take(&mut out.scratch),
        ..Kinematics::default()
    };
    let result = run(trial, method, options, &mut kin, &mut out.joints);
    out.method = method;
    out.options = *options;
    out.segments = kin.segments;
    out.scratch = kin.scratch;
    result
}

fn run(
    trial: &Trial,
    method: Method,
    options: &Options,
    kin: &mut Kinematics,
    joints: &mut Vec<JointWrench>,
) -> Result<(), InvDynError> {
    segment_kinematics_into(trial, method, options, kin)?;
    // the recursion and the JCS projections tile by tile; joint by joint only when some
    // JCS is degenerate (to report its first frame in joint order) or for the direct GC
    // solver
    if dynamics_jcs_into(trial, kin, joints, true)? {
        return Ok(());
    }
    let project = |(j, w): (usize, &mut JointWrench)| {
        let JointWrench {
            force,
            moment,
            force_jcs,
            moment_jcs,
            ..
        } = w;
        project_pair_into(
            options.level,
            j,
            [force, moment],
            &trial.segments[j + 1].q,
            kin.segments[j].r().unwrap_or_default(),
            [force_jcs, moment_jcs],
        )
    };
    // joints in parallel on long trials, the first error in joint order reported
    let results: Vec<Result<(), InvDynError>> = if kin.n_frames() >= PARALLEL_MIN_FRAMES {
        joints
            .par_iter_mut()
            .enumerate()
            .skip(1)
            .map(project)
            .collect()
    } else {
        joints.iter_mut().enumerate().skip(1).map(project).collect()
    };
    results.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::dynamics;
    use kid3d_synth::chain::{ChainSpec, chain_trial};

    const METHODS: [Method; 4] = [Method::VE, Method::HM, Method::WQ, Method::GC];

    /// The JCS components computed tile by tile after the recursion are bitwise those of
    /// the joint-by-joint projection of the whole wrench series, on one tile, several
    /// tiles and (from `PARALLEL_MIN_FRAMES` on) tiles in parallel.
    #[test]
    fn tiles_project_as_the_joint_by_joint_path() {
        for n in [40, 1300, PARALLEL_MIN_FRAMES + 77] {
            let s = chain_trial(&ChainSpec::default(), n, 200.0);
            for method in METHODS {
                let opts = Options::default();
                let id = inverse_dynamics(&s.trial, method, &opts).unwrap();
                let kin = crate::segment_kinematics(&s.trial, method, &opts).unwrap();
                let joints = dynamics(&s.trial, &kin).unwrap();
                for (j, w) in joints.iter().enumerate() {
                    assert_eq!(w.force, id.joints[j].force, "{method:?} joint {j} force");
                    assert_eq!(w.moment, id.joints[j].moment, "{method:?} joint {j}");
                    if j == 0 {
                        continue;
                    }
                    let (mut f, mut m) = (Vec::new(), Vec::new());
                    project_pair_into(
                        opts.level,
                        j,
                        [&w.force, &w.moment],
                        &s.trial.segments[j + 1].q,
                        kin.segments[j].r().unwrap_or_default(),
                        [&mut f, &mut m],
                    )
                    .unwrap();
                    let bits = |v: &[Vector3<f64>]| -> Vec<u64> {
                        v.iter()
                            .flat_map(|x| x.iter().map(|c| c.to_bits()))
                            .collect()
                    };
                    assert_eq!(
                        bits(&f),
                        bits(&id.joints[j].force_jcs),
                        "{method:?} {n} {j}"
                    );
                    assert_eq!(
                        bits(&m),
                        bits(&id.joints[j].moment_jcs),
                        "{method:?} {n} {j}"
                    );
                }
            }
        }
    }

    /// A degenerate JCS found in a late tile of joint 1 is reported before one in an
    /// early tile of joint 2 (joint order, then frame order), with the outputs of joint 1
    /// holding the frames before it, as the joint-by-joint path does.
    #[test]
    fn every_copy_of_the_kernels_gives_the_same_bits() {
        // the whole pipeline with the AVX-512, AVX and portable copies of every kernel
        // (each copy the processor has; the others fall back), the GC multipliers included
        let s = chain_trial(&ChainSpec::default(), 157, 200.0);
        for method in METHODS {
            let run = |level| {
                let opts = Options::default().with_level(level);
                inverse_dynamics(&s.trial, method, &opts).unwrap()
            };
            let best = run(kid3d_simd::Level::Best);
            for level in kid3d_simd::Level::ALL {
                let other = run(level);
                for (j, (a, b)) in best.joints.iter().zip(&other.joints).enumerate() {
                    assert_eq!(a.force, b.force, "{method:?} {level:?} joint {j} force");
                    assert_eq!(a.moment, b.moment, "{method:?} {level:?} joint {j} moment");
                    assert_eq!(a.force_jcs, b.force_jcs, "{method:?} {level:?} joint {j}");
                    assert_eq!(a.moment_jcs, b.moment_jcs, "{method:?} {level:?} joint {j}");
                }
                for (i, (a, b)) in best.segments.iter().zip(&other.segments).enumerate() {
                    assert_eq!(a, b, "{method:?} {level:?} segment {i} kinematics");
                }
            }
        }
    }

    #[test]
    fn a_degenerate_jcs_is_reported_in_joint_order() {
        let n = 1500;
        let s = chain_trial(&ChainSpec::default(), n, 200.0);
        let opts = Options::default();
        let kin = crate::segment_kinematics(&s.trial, Method::VE, &opts).unwrap();
        let mut trial = s.trial.clone();
        // joint 2 (knee): e1 = w of the thigh (segment 3) along e3 = Y of the shank at
        // frame 300; joint 1 (ankle): w of the shank (segment 2) along X = u of the foot at
        // frame 1100
        let (k2, k1) = (300, 1100);
        trial.segments[3].q[k2].w = kin.segments[2].r().unwrap()[k2].column(1).into_owned();
        let e = inverse_dynamics(&trial, Method::VE, &opts).unwrap_err();
        assert_eq!(
            e,
            InvDynError::DegenerateJcs {
                joint: 2,
                frame: k2
            }
        );
        trial.segments[2].q[k1].w = trial.segments[1].q[k1].u;
        for method in [Method::VE, Method::WQ, Method::HM] {
            let mut out = InverseDynamics::default();
            let e = inverse_dynamics_into(&trial, method, &opts, &mut out).unwrap_err();
            assert_eq!(
                e,
                InvDynError::DegenerateJcs {
                    joint: 1,
                    frame: k1
                },
                "{method:?}"
            );
            assert_eq!(out.joints[1].force_jcs.len(), k1, "{method:?}");
        }
    }
}
