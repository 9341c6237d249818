//! The whole job on one trial, after the marker model has built its sides: forces to feet,
//! events and cycles, optimisation, joint kinematics, inverse dynamics and joint power, per
//! cycle normalised, with a summary of what was found and what was left out, and why.
//!
//! [`analyse`] is a function from a trial (plus options) to a typed [`GaitResult`]; it
//! keeps no state and prints nothing (stage times are in the result, and an optional
//! [`Observer`] hears of each stage as it ends). What concerns part of a trial (a plate, an
//! event, a cycle, frames) is reported in the result and the rest goes on.
//!
//! # Steps
//! 1. **Plates** at the point rate ([`PlateLoad::from_plate`]), their sign checked against
//!    the laboratory's vertical (the ICS `Y` axis of the sides' rotation).
//! 2. **Events**: the file's foot strikes and foot offs; for a side without any, the
//!    markers' (Zeni et al. 2008) first, to know its stance phases, then the plates' where a
//!    foot's load starts or ends cleanly, completed by the markers'.
//! 3. **Assignment** of the plates to the feet (the foot markers of both sides, whichever
//!    side is analysed), with the stance phases widened by
//!    [`GaitOptions::stance_tolerance`]; each side's segment 0 and `Joint(1)` in its model
//!    frame ([`crate::wrench`]).
//! 4. **Missing markers**: gaps in a segment's `Q` of at most [`GaitOptions::max_gap`] s
//!    are filled by linear interpolation (reported); the trial is cut into runs of frames
//!    where every segment is known.
//! 5. Per run: **multibody optimisation** (default SSS), **joint kinematics**, **inverse
//!    dynamics** (default GC, filtered at [`GaitOptions::fc`]), **joint power**. Frames
//!    whose load is unknown (flagged, or a stance frame without any plate load) get NaN
//!    kinetics.
//! 6. **Cycles** between foot strikes; each kept for kinematics when all its frames are
//!    known and for kinetics when, besides, every frame has its load; normalised to
//!    [`GaitOptions::points`] points; mean ± SD.
//!
//! Steps 1–3 are [`crate::forces::ground_forces`], public so that a `Trial` can be given
//! the pipeline's forces outside it (Python's `trial_from_c3d(..., forces=True)`).

use std::ops::Range;
use std::time::{Duration, Instant};

use nalgebra::{Matrix3, Vector3};

use kid3d_c3d::C3d;
use kid3d_invdyn::{InverseDynamics, inverse_dynamics};
use kid3d_mbo::{Model, Options as MboOptions, Solver};
use kid3d_model::c3d::{C3dRequest, MarkerSetChoice, build_request, guess_markerset};
use kid3d_model::{MarkerSet, MarkerTrajectories, Side, SideTrial};
use kid3d_natcoord::joints::joint_kinematics;
use kid3d_natcoord::{Markers, NaturalCoordinates, Segment, Trial};
use kid3d_rigid::signal::{Butterworth, FILTFILT_PAD};

use crate::assign::Assignment;
use crate::contact::ranges;
use crate::cycles::{Cycle, LeftOut, LeftOutReason, cycles};
use crate::error::{GaitError, Result};
use crate::events::{EventSource, GaitEvent, stance_mask};
pub use crate::forces::PlateSummary;
use crate::forces::{GroundForces, StageSink, fmt_ranges, ground_forces_timed, lowpass};
use crate::normalise::{MeanSd, mean_sd, normalise};
pub use crate::options::GaitOptions;
use crate::plate::PlateLoad;
use crate::power::{angular_velocity, joint_power};
use crate::wrench::{GroundWrench, ground_wrench};

type V = Vector3<f64>;

/// Joint names of a lower limb (joints 1..=3).
pub const JOINTS: [&str; 3] = ["ankle", "knee", "hip"];
/// The anatomical planes, in the order the results give them.
pub const PLANES: [&str; 3] = ["sagittal", "frontal", "transverse"];

/// The JCS component (0 = `θ1`/`e1`, …) that lies in each plane (sagittal, frontal,
/// transverse) at joint `j` (1 ankle, 2 knee, 3 hip): the ankle's sequence is ZYX (flexion,
/// then rotation about the floating axis, then inversion about the foot's long axis), the
/// knee's and hip's ZXY (flexion, ab/adduction, rotation).
pub fn plane_components(j: usize) -> [usize; 3] {
    if j == 1 { [0, 2, 1] } else { [0, 1, 2] }
}

/// What a curve holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// JCS angle (rad).
    Angle,
    /// Joint moment on the JCS axes (N m).
    Moment,
    /// Joint force on the JCS axes (N).
    Force,
    /// Joint power (W): one component.
    Power,
}

impl Quantity {
    /// Every quantity.
    pub const ALL: [Quantity; 4] = [
        Quantity::Angle,
        Quantity::Moment,
        Quantity::Force,
        Quantity::Power,
    ];

    /// `"angle"`, `"moment"`, `"force"`, `"power"`.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Angle => "angle",
            Quantity::Moment => "moment",
            Quantity::Force => "force",
            Quantity::Power => "power",
        }
    }

    /// The SI unit.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::Angle => "rad",
            Quantity::Moment => "N m",
            Quantity::Force => "N",
            Quantity::Power => "W",
        }
    }

    /// Whether it comes from the inverse dynamics (needs the ground wrench).
    pub fn is_kinetic(self) -> bool {
        self != Quantity::Angle
    }
}

/// One quantity of one joint in one plane (the power: `plane` is `"total"`), per cycle
/// normalised, and its mean ± SD.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// Joint index (1 ankle, 2 knee, 3 hip).
    pub joint: usize,
    /// The quantity.
    pub quantity: Quantity,
    /// `"sagittal"`, `"frontal"`, `"transverse"` or `"total"`.
    pub plane: &'static str,
    /// Per kept cycle (indices into [`SideResult::cycles`] in [`Curve::cycles`]), the
    /// normalised curve (SI unit of the quantity).
    pub per_cycle: Vec<Vec<f64>>,
    /// The cycles the curves come from.
    pub cycles: Vec<usize>,
    /// Mean ± SD over them.
    pub mean_sd: MeanSd,
}

/// Everything computed for one side.
#[derive(Clone, Debug)]
pub struct SideResult {
    /// The side.
    pub side: Side,
    /// Rotation lab → ICS, and whether the side is mirrored (`T = M R`).
    pub rotation: Matrix3<f64>,
    /// Whether the side's model frame is mirrored (a left limb).
    pub mirrored: bool,
    /// The trial as analysed: segments 1–4 after gap filling and the optimisation (NaN
    /// where unknown), segment 0 and the ground wrench from the plates.
    pub trial: Trial,
    /// The ground wrench as assigned (model frame), with its contact and flagged frames.
    pub ground: GroundWrench,
    /// Joint centres (model frame) from the marker model.
    pub centres: Vec<kid3d_model::CentreSeries>,
    /// The events used, and their sources.
    pub events: Vec<GaitEvent>,
    /// Per joint (index 0 = ankle), JCS angles (rad) per frame; NaN where unknown.
    pub angles: [Vec<V>; 3],
    /// Per joint, JCS moment components (N m); NaN where unknown or the load is unknown.
    pub moments: [Vec<V>; 3],
    /// Per joint, JCS force components (N); NaN as the moments.
    pub forces: [Vec<V>; 3],
    /// Per joint, the ICS moment (N m) at the distal segment's `rP`.
    pub moments_ics: [Vec<V>; 3],
    /// Per joint, the ICS force (N).
    pub forces_ics: [Vec<V>; 3],
    /// Per joint, the joint power (W).
    pub power: [Vec<f64>; 3],
    /// Frames whose kinematics are known (every segment, after gap filling).
    pub kinematics_valid: Vec<bool>,
    /// Frames whose kinetics are known (kinematics, and the load is known).
    pub kinetics_valid: Vec<bool>,
    /// The gait cycles found.
    pub cycles: Vec<Cycle>,
    /// Per cycle: whether it is kept for the kinematics, and for the kinetics.
    pub kept: Vec<(bool, bool)>,
    /// Cycles kept for the kinetics with frames whose load is unknown (at most
    /// [`GaitOptions::max_unknown_load`] of the cycle): the cycle's index and those frames,
    /// whose kinetics are NaN (gaps in the normalised curves, left out of the mean there).
    pub kinetic_gaps: Vec<(usize, Vec<Range<usize>>)>,
    /// Stretches between foot strikes that are not cycles, and cycles left out (of the
    /// kinematics, or of the kinetics only), with the reason.
    pub left_out: Vec<LeftOut>,
    /// The normalised curves.
    pub curves: Vec<Curve>,
    /// Frames whose optimisation did not converge (they keep their initial `Q`).
    pub mbo_failed: Vec<Range<usize>>,
    /// Frames filled by interpolation, per segment (1–4).
    pub filled: Vec<(usize, Vec<Range<usize>>)>,
}

impl SideResult {
    /// The curve of `quantity` at `joint` (1–3) in `plane`.
    pub fn curve(&self, joint: usize, quantity: Quantity, plane: &str) -> Option<&Curve> {
        self.curves
            .iter()
            .find(|c| c.joint == joint && c.quantity == quantity && c.plane == plane)
    }

    /// The cycles kept for the kinetics.
    pub fn kinetic_cycles(&self) -> impl Iterator<Item = &Cycle> {
        self.cycles
            .iter()
            .zip(&self.kept)
            .filter(|(_, k)| k.1)
            .map(|(c, _)| c)
    }
}

/// What the pipeline found and left out, and why.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// Frames and rate.
    pub n_frames: usize,
    /// Point rate (Hz).
    pub rate: f64,
    /// The marker set used.
    pub marker_set: String,
    /// Body mass (kg).
    pub body_mass: f64,
    /// Per plate.
    pub plates: Vec<PlateSummary>,
    /// Per side analysed: the events' sources (file, plates, markers) and counts.
    pub events: Vec<(Side, Vec<(EventSource, usize)>)>,
    /// Per side: cycles found, kept for the kinematics, kept for the kinetics.
    pub cycles: Vec<(Side, usize, usize, usize)>,
    /// Frames where plate load reached no foot.
    pub lost: Vec<Range<usize>>,
    /// Sides asked for that could not be analysed, and why (the marker model could not
    /// build them, or no frame of theirs could be analysed).
    pub failed_sides: Vec<(Side, String)>,
    /// Everything else worth knowing, one sentence each (the reader's warnings about the
    /// plates, events not used, markers missing, gaps filled, optimisation failures, cycles
    /// left out).
    pub notes: Vec<String>,
}

/// Time taken by one stage.
#[derive(Clone, Debug, PartialEq)]
pub struct StageTime {
    /// The stage.
    pub stage: String,
    /// Its wall-clock time.
    pub elapsed: Duration,
}

/// The result of the pipeline on one trial.
#[derive(Clone, Debug)]
pub struct GaitResult {
    /// Per side analysed (right first).
    pub sides: Vec<SideResult>,
    /// The plates, as the assignment saw them (laboratory frame).
    pub plates: Vec<PlateLoad>,
    /// The assignment of the plates to the feet.
    pub assignment: Assignment,
    /// What was found and left out.
    pub summary: Summary,
    /// Stage times.
    pub times: Vec<StageTime>,
}

/// Hears of each stage of the pipeline as it ends (for progress lines); the default does
/// nothing.
pub trait Observer: Sync {
    /// `stage` has ended after `elapsed`.
    fn stage(&self, _stage: &str, _elapsed: Duration) {}
}

/// An observer that does nothing.
pub struct Silent;

impl Observer for Silent {}

struct Clock<'a> {
    observer: &'a dyn Observer,
    times: std::sync::Mutex<Vec<StageTime>>,
}

impl StageSink for Clock<'_> {
    fn record(&self, stage: &str, elapsed: Duration) {
        self.observer.stage(stage, elapsed);
        self.times.lock().expect("not poisoned").push(StageTime {
            stage: stage.to_string(),
            elapsed,
        });
    }
}

impl Clock<'_> {
    fn time<T>(&self, stage: &str, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        let elapsed = start.elapsed();
        self.observer.stage(stage, elapsed);
        self.times.lock().expect("not poisoned").push(StageTime {
            stage: stage.to_string(),
            elapsed,
        });
        out
    }
}

/// The runs of frames of `frames` where `pred` holds (frame numbers of the trial):
/// `ranges(n, |i| frames.contains(&i) && pred(i))` without going over the whole trial.
fn ranges_in(frames: Range<usize>, pred: impl Fn(usize) -> bool) -> Vec<Range<usize>> {
    let start = frames.start;
    ranges(frames.len(), |k| pred(start + k))
        .into_iter()
        .map(|r| r.start + start..r.end + start)
        .collect()
}

/// `mask` widened by `k` frames on each side.
fn dilate(mask: &[bool], k: usize) -> Vec<bool> {
    let n = mask.len();
    let mut out = vec![false; n];
    for r in ranges(n, |i| mask[i]) {
        out[r.start.saturating_sub(k)..(r.end + k).min(n)].fill(true);
    }
    out
}

/// Fills gaps of at most `max` frames inside each segment's `Q` (1–4) by linear
/// interpolation; returns the frames filled per segment.
fn fill_gaps(t: &mut Trial, max: usize) -> Vec<(usize, Vec<Range<usize>>)> {
    let n = t.n_frames();
    let mut filled = Vec::new();
    for s in 1..t.segments.len() {
        let q = &mut t.segments[s].q;
        let mut done = Vec::new();
        for r in ranges(n, |i| !q[i].is_finite()) {
            if r.start == 0 || r.end == n || r.len() > max {
                continue;
            }
            let (a, b) = (q[r.start - 1].to_array(), q[r.end].to_array());
            let span = (r.end - r.start + 1) as f64;
            for i in r.clone() {
                let t = (i - r.start + 1) as f64 / span;
                let mut x = [0.0; 12];
                for k in 0..12 {
                    x[k] = a[k] * (1.0 - t) + b[k] * t;
                }
                q[i] = NaturalCoordinates::from_array(x);
            }
            done.push(r);
        }
        if !done.is_empty() {
            filled.push((s, done));
        }
    }
    filled
}

fn slice_trial(t: &Trial, r: Range<usize>) -> Trial {
    let segments = t
        .segments
        .iter()
        .map(|s| Segment {
            q: s.q[r.clone()].to_vec(),
            inertial: s.inertial,
            markers: Markers {
                n_markers: s.markers.n_markers,
                positions: if s.markers.n_markers == 0 {
                    Vec::new()
                } else {
                    s.markers.positions[r.start * s.markers.n_markers..r.end * s.markers.n_markers]
                        .to_vec()
                },
            },
        })
        .collect();
    Trial {
        segments,
        grf_force: t.grf_force[r.clone()].to_vec(),
        grf_moment: t.grf_moment[r].to_vec(),
    }
}

/// One run of frames of one side (step 5), carried through the stages: its trial (the
/// run's frames), then the optimised trial, the angles, the inverse dynamics and the power.
struct RunJob {
    side: usize,
    range: Range<usize>,
    trial: Trial,
    mbo_failed: Vec<usize>,
    angles: [Vec<V>; 3],
    id: Option<InverseDynamics>,
    power: [Vec<f64>; 3],
}

/// A run's outcome: the job, or the run's frames and what failed.
type JobResult = std::result::Result<RunJob, (usize, Range<usize>, String)>;

/// Applies `f` to every job still going (in parallel over jobs when `parallel`), turning
/// its error into the run's.
fn job_stage(
    jobs: &mut [JobResult],
    parallel: bool,
    f: impl Fn(&mut RunJob) -> std::result::Result<(), String> + Sync,
) {
    let step = |j: &mut JobResult| {
        if let Ok(job) = j
            && let Err(e) = f(job)
        {
            *j = Err((job.side, job.range.clone(), e));
        }
    };
    if parallel {
        use rayon::prelude::*;
        jobs.par_iter_mut().for_each(step);
    } else {
        jobs.iter_mut().for_each(step);
    }
}

/// The optimisation (default SSS) of a run's trial.
fn optimise_run(job: &mut RunJob, o: &GaitOptions) -> std::result::Result<(), String> {
    if let Some(chain) = o.chain {
        let s = Model::toolbox(&job.trial, chain)
            .and_then(|m| Solver::new(&m, MboOptions::default().warm_start(o.warm_start)))
            .and_then(|solver| solver.solve(&job.trial))
            .map_err(|e| format!("multibody optimisation ({}): {e}", chain.name()))?;
        job.mbo_failed = s.report.failed_frames();
        job.trial = s.trial;
    }
    Ok(())
}

/// The JCS angles of a run.
fn kinematics_run(job: &mut RunJob) -> std::result::Result<(), String> {
    let jk = joint_kinematics(&job.trial).map_err(|e| format!("joint kinematics: {e}"))?;
    let mut jk = jk.into_iter();
    job.angles = std::array::from_fn(|_| jk.next().map(|k| k.angles).unwrap_or_default());
    Ok(())
}

/// The inverse dynamics of a run.
fn dynamics_run(job: &mut RunJob, rate: f64, o: &GaitOptions) -> std::result::Result<(), String> {
    let options = kid3d_invdyn::Options::default()
        .with_f(rate)
        .with_fc(o.fc)
        .with_compat(o.compat);
    let id = inverse_dynamics(&job.trial, o.method, &options)
        .map_err(|e| format!("inverse dynamics ({}): {e}", o.method.name()))?;
    job.id = Some(id);
    Ok(())
}

/// The joint power of a run: moment · relative angular velocity.
fn power_run(
    job: &mut RunJob,
    rate: f64,
    bw: Option<&Butterworth>,
) -> std::result::Result<(), String> {
    let id = job.id.as_ref().expect("the inverse dynamics ran");
    let omega: Vec<Vec<V>> = (1..=4)
        .map(|s| {
            let r = id.segments[s].r().unwrap_or_default();
            angular_velocity(r, rate, bw).map_err(|e| format!("angular velocity: {e}"))
        })
        .collect::<std::result::Result<_, _>>()?;
    job.power = [1, 2, 3].map(|j| joint_power(&id.joints[j].moment, &omega[j - 1], &omega[j]));
    Ok(())
}

/// Steps 5 and 6 on the prepared sides: each stage over every side's runs, timed.
fn side_stages(
    preps: Vec<Result<SidePrep>>,
    over_plates: &[(Side, Vec<bool>)],
    lost: &[bool],
    rate: f64,
    o: &GaitOptions,
    bw: Option<&Butterworth>,
    clock: &Clock<'_>,
) -> Vec<Result<SideResult>> {
    use rayon::prelude::*;
    let mut jobs: Vec<JobResult> = clock.time("run trials", || {
        let specs: Vec<(usize, Range<usize>)> = preps
            .iter()
            .enumerate()
            .filter_map(|(k, p)| p.as_ref().ok().map(|p| (k, p)))
            .flat_map(|(k, p)| p.runs.iter().map(move |r| (k, r.clone())))
            .collect();
        specs
            .into_par_iter()
            .map(|(k, r)| {
                let p = preps[k].as_ref().expect("a prepared side");
                Ok(RunJob {
                    side: k,
                    trial: slice_trial(&p.s.trial, r.clone()),
                    range: r,
                    mbo_failed: Vec::new(),
                    angles: Default::default(),
                    id: None,
                    power: Default::default(),
                })
            })
            .collect()
    });
    clock.time("optimisation", || {
        job_stage(&mut jobs, false, |j| optimise_run(j, o));
    });
    clock.time("joint kinematics", || {
        job_stage(&mut jobs, true, kinematics_run);
    });
    clock.time("inverse dynamics", || {
        job_stage(&mut jobs, false, |j| dynamics_run(j, rate, o));
    });
    clock.time("joint power", || {
        job_stage(&mut jobs, true, |j| power_run(j, rate, bw));
    });
    clock.time("cycles and curves", || {
        let mut per_side: Vec<Vec<JobResult>> = preps.iter().map(|_| Vec::new()).collect();
        for j in jobs {
            let k = match &j {
                Ok(job) => job.side,
                Err((k, _, _)) => *k,
            };
            per_side[k].push(j);
        }
        preps
            .into_par_iter()
            .zip(per_side)
            .map(|(p, jobs)| {
                let p = p?;
                let over = &over_plates
                    .iter()
                    .find(|(side, _)| *side == p.s.side)
                    .expect("both feet")
                    .1;
                Ok(side_result(p, jobs, lost, over, rate, o))
            })
            .collect()
    })
}

/// The pipeline on `c3d` whose sides the marker model has built from `motion` (its
/// markers: `sides`, each with its lab → model rotation; the foot markers of both sides are
/// read from `motion` with `set`). Most callers want [`analyse_c3d`] or [`analyse_file`],
/// which build the sides.
///
/// # Errors
/// [`GaitError::InvalidOption`] for invalid options; [`GaitError::Side`] when no side has
/// a frame that can be analysed (a side without is in [`Summary::failed_sides`]).
/// Everything that concerns part of the trial is in the result's [`Summary`] and
/// [`SideResult::left_out`].
pub fn analyse(
    c3d: &C3d,
    motion: &MarkerTrajectories,
    sides: Vec<SideTrial>,
    set: &MarkerSet,
    options: &GaitOptions,
    observer: &dyn Observer,
) -> Result<GaitResult> {
    options.validate()?;
    let clock = Clock {
        observer,
        times: std::sync::Mutex::new(Vec::new()),
    };
    let rate = c3d.point_rate;
    let n = c3d.n_frames;
    let mut summary = Summary {
        n_frames: n,
        rate,
        marker_set: set.name().to_string(),
        ..Summary::default()
    };
    let Some(first) = sides.first() else {
        return Err(GaitError::InvalidOption {
            name: "sides",
            value: 0.0,
            reason: "no side to analyse",
        });
    };
    summary.body_mass = first.report.body_mass.0;
    let bw = lowpass(rate, options.fc)?;

    // 1–3. plates, events, forces to feet
    let GroundForces {
        plates,
        plate_summaries,
        assignment,
        events,
        over_plates,
        lost,
        lost_mask,
        notes,
    } = ground_forces_timed(c3d, motion, &sides, set, options, bw.as_ref(), &clock)?;
    summary.plates = plate_summaries;
    summary.notes.extend(notes);
    summary.lost = lost;

    // 4–6: every stage over both sides, one level of parallelism per stage (the
    // optimisation and the inverse dynamics are parallel inside; the other stages run the
    // sides' runs in parallel); the stage times are wall-clock times of both sides together
    let preps: Vec<Result<SidePrep>> = clock.time("gaps and runs", || {
        use rayon::prelude::*;
        sides
            .into_par_iter()
            .map(|s| {
                let foot = assignment
                    .feet
                    .iter()
                    .find(|f| f.side == s.side)
                    .expect("both feet are assigned");
                let ev: Vec<GaitEvent> = events
                    .iter()
                    .filter(|e| e.side == s.side)
                    .copied()
                    .collect();
                prepare_side(s, foot, &plates, ev, rate, options)
            })
            .collect()
    });
    let results = side_stages(
        preps,
        &over_plates,
        &lost_mask,
        rate,
        options,
        bw.as_ref(),
        &clock,
    );
    let mut out_sides = Vec::new();
    let mut first_error = None;
    for r in results {
        let r = match r {
            Ok(r) => r,
            Err(GaitError::Side { side, reason }) => {
                summary.failed_sides.push((side, reason.clone()));
                first_error.get_or_insert(GaitError::Side { side, reason });
                continue;
            }
            Err(e) => return Err(e),
        };
        let mut counts: Vec<(EventSource, usize)> = Vec::new();
        for e in &r.events {
            match counts.iter_mut().find(|(s, _)| *s == e.source) {
                Some(c) => c.1 += 1,
                None => counts.push((e.source, 1)),
            }
        }
        summary.events.push((r.side, counts));
        summary.cycles.push((
            r.side,
            r.cycles.len(),
            r.kept.iter().filter(|k| k.0).count(),
            r.kept.iter().filter(|k| k.1).count(),
        ));
        for (s, f) in &r.filled {
            summary.notes.push(format!(
                "{} side: segment {s} filled by interpolation at frames {}",
                r.side,
                fmt_ranges(f)
            ));
        }
        if !r.mbo_failed.is_empty() {
            summary.notes.push(format!(
                "{} side: the optimisation did not converge at frames {} (they keep their initial Q)",
                r.side,
                fmt_ranges(&r.mbo_failed)
            ));
        }
        for (k, gaps) in &r.kinetic_gaps {
            let c = &r.cycles[*k];
            summary.notes.push(format!(
                "{} cycle at frames {:.1}..{:.1}: kinetics unknown (NaN) at frames {} (two feet on one plate, load that reached no foot, or stance without plate load)",
                r.side,
                c.start,
                c.end,
                fmt_ranges(gaps)
            ));
        }
        for l in &r.left_out {
            summary.notes.push(l.to_string());
        }
        out_sides.push(r);
    }
    if out_sides.is_empty()
        && let Some(e) = first_error
    {
        return Err(e);
    }
    out_sides.sort_by_key(|s| s.side);
    let times = clock.times.into_inner().expect("not poisoned");
    Ok(GaitResult {
        sides: out_sides,
        plates,
        assignment,
        summary,
        times,
    })
}

/// What [`analyse_c3d`] and [`analyse_file`] do: how the marker model builds the sides
/// (marker set, sides, static trial, body mass and joint-centre methods, subject) and the
/// gait pipeline's options.
///
/// ```
/// use kid3d_gait::pipeline::GaitRequest;
/// use kid3d_model::c3d::{C3dRequest, Sides};
/// let r = GaitRequest {
///     model: C3dRequest::default().markerset("plug-in-gait").sides(Sides::Left),
///     ..GaitRequest::default()
/// };
/// assert_eq!(r.options.points, 101);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GaitRequest {
    /// The marker model's request ([`kid3d_model::c3d::trial_from_c3d`]).
    pub model: C3dRequest,
    /// The pipeline's options.
    pub options: GaitOptions,
}

/// The marker set `choice` names for `motion`: bundled by name or read from a file, given,
/// or guessed from the labels ([`guess_markerset`]; then with the guess's description).
///
/// # Errors
/// [`GaitError::MarkerSet`] when the name or file gives no set, or no set fits the labels.
pub fn marker_set(
    choice: &MarkerSetChoice,
    motion: &MarkerTrajectories,
) -> Result<(MarkerSet, Option<String>)> {
    let bad = |reason: String| GaitError::MarkerSet { reason };
    match choice {
        MarkerSetChoice::Guess => {
            let g = guess_markerset(motion).map_err(|e| bad(e.to_string()))?;
            let set = MarkerSet::bundled(&g.name).map_err(|e| bad(e.to_string()))?;
            Ok((set, Some(g.describe())))
        }
        MarkerSetChoice::Named(n) => MarkerSet::named_or_file(n)
            .map(|s| (s, None))
            .map_err(|e| bad(format!("{n}: {e}"))),
        MarkerSetChoice::Set(s) => Ok(((**s).clone(), None)),
    }
}

/// The whole job on a C3D trial already read: the marker model builds each side asked for
/// (a side it cannot build is reported in [`Summary::failed_sides`] and the other goes
/// on), then [`analyse`].
///
/// # Errors
/// [`GaitError::Model`] when the markers cannot be read or no side can be built (the first
/// side's error), [`GaitError::MarkerSet`] when no marker set is given and none fits the
/// labels; as [`analyse`].
pub fn analyse_c3d(
    c3d: &C3d,
    request: &GaitRequest,
    observer: &dyn Observer,
) -> Result<GaitResult> {
    request.options.validate()?;
    let start = Instant::now();
    let side0 = request.model.sides.list()[0];
    let motion = MarkerTrajectories::from_c3d_subject(c3d, request.model.subject.as_deref())
        .map_err(|source| GaitError::Model {
            side: side0,
            source,
        })?;
    let (set, guessed) = marker_set(&request.model.markerset, &motion)?;
    let mut notes: Vec<String> = guessed.into_iter().collect();
    let build = |side: Side| {
        let r = C3dRequest {
            markerset: MarkerSetChoice::Set(Box::new(set.clone())),
            sides: side.into(),
            static_trial: request.model.static_trial.clone(),
            options: request.model.options.clone(),
            subject: request.model.subject.clone(),
        };
        build_request(&motion, &r)
            .map(|mut v| v.remove(0))
            .map_err(|source| GaitError::Model { side, source })
    };
    let built: Vec<Result<SideTrial>> = match request.model.sides.list() {
        [a, b] => {
            let (x, y) = rayon::join(|| build(*a), || build(*b));
            vec![x, y]
        }
        list => list.iter().map(|&s| build(s)).collect(),
    };
    let model_time = start.elapsed();
    observer.stage("marker model", model_time);
    let mut sides = Vec::new();
    let mut failed = Vec::new();
    let mut first_error = None;
    for b in built {
        match b {
            Ok(s) => sides.push(s),
            Err(e) => {
                if let GaitError::Model { side, source } = &e {
                    failed.push((*side, source.to_string()));
                }
                first_error.get_or_insert(e);
            }
        }
    }
    if sides.is_empty() {
        return Err(first_error.expect("a side was asked for"));
    }
    for s in &sides {
        for n in &s.report.notes {
            if !notes.contains(n) {
                notes.push(n.clone());
            }
        }
    }
    let mut r = analyse(c3d, &motion, sides, &set, &request.options, observer)?;
    r.summary.failed_sides.splice(0..0, failed);
    r.summary.notes.splice(0..0, notes);
    r.times.insert(
        0,
        StageTime {
            stage: "marker model".into(),
            elapsed: model_time,
        },
    );
    Ok(r)
}

/// [`analyse_c3d`] on the C3D file `path` (the function a batch calls per file: no state,
/// nothing printed, `Send` and `Sync` results).
///
/// # Errors
/// [`GaitError::C3d`] when the file cannot be read; as [`analyse_c3d`].
pub fn analyse_file(
    path: impl AsRef<std::path::Path>,
    request: &GaitRequest,
    observer: &dyn Observer,
) -> Result<GaitResult> {
    let path = path.as_ref();
    let start = Instant::now();
    let c3d = kid3d_c3d::read(path).map_err(|source| GaitError::C3d {
        path: path.display().to_string(),
        source,
    })?;
    let read_time = start.elapsed();
    observer.stage("reading the C3D", read_time);
    let mut r = analyse_c3d(&c3d, request, observer)?;
    r.times.insert(
        0,
        StageTime {
            stage: "reading the C3D".into(),
            elapsed: read_time,
        },
    );
    Ok(r)
}

/// A side after step 4: its trial with segment 0 and the ground wrench, gaps filled, and
/// its runs of frames where every segment is known.
struct SidePrep {
    s: SideTrial,
    ground: GroundWrench,
    events: Vec<GaitEvent>,
    filled: Vec<(usize, Vec<Range<usize>>)>,
    runs: Vec<Range<usize>>,
}

/// Step 4 of a side: the ground wrench on segment 0, the gaps filled, the runs.
fn prepare_side(
    s: SideTrial,
    foot: &crate::assign::FootWrench,
    plates: &[PlateLoad],
    events: Vec<GaitEvent>,
    rate: f64,
    o: &GaitOptions,
) -> Result<SidePrep> {
    let mut s = s;
    let side = s.side;
    let n = s.trial.n_frames();
    let to_model = s.to_model();
    let ground = ground_wrench(foot, plates, &to_model);
    let trial = &mut s.trial;
    trial.segments[0].q = ground.q.clone();
    trial.grf_force = ground.force.clone();
    trial.grf_moment = ground.moment.clone();

    // 4. gaps
    let filled = fill_gaps(trial, (o.max_gap * rate).round() as usize);
    let known: Vec<bool> = (0..n)
        .map(|i| trial.segments[1..].iter().all(|seg| seg.q[i].is_finite()))
        .collect();
    let min_run = (2 * FILTFILT_PAD + 2).max(4);
    let runs: Vec<Range<usize>> = ranges(n, |i| known[i])
        .into_iter()
        .filter(|r| r.len() >= min_run)
        .collect();
    if runs.is_empty() {
        return Err(GaitError::Side {
            side,
            reason: format!(
                "no run of {min_run} frames or more has every segment (missing markers)"
            ),
        });
    }
    Ok(SidePrep {
        s,
        ground,
        events,
        filled,
        runs,
    })
}

/// The rest of a side once its runs have gone through step 5: the runs' results in the
/// side's frames, the kinetics' validity, step 6.
fn side_result(
    p: SidePrep,
    jobs: Vec<JobResult>,
    lost: &[bool],
    over_plate: &[bool],
    rate: f64,
    o: &GaitOptions,
) -> SideResult {
    let SidePrep {
        s,
        ground,
        events,
        filled,
        runs: _,
    } = p;
    let side = s.side;
    let mut trial = s.trial;
    let n = trial.n_frames();

    // 5. the runs' results
    let nan3 = V::repeat(f64::NAN);
    let mut angles: [Vec<V>; 3] = std::array::from_fn(|_| vec![nan3; n]);
    let mut moments = angles.clone();
    let mut forces = angles.clone();
    let mut moments_ics = angles.clone();
    let mut forces_ics = angles.clone();
    let mut power: [Vec<f64>; 3] = std::array::from_fn(|_| vec![f64::NAN; n]);
    let mut kin_valid = vec![false; n];
    let mut failed_frames = Vec::new();
    let mut run_errors: Vec<(Range<usize>, String)> = Vec::new();
    for out in jobs {
        match out {
            Err((_, r, e)) => run_errors.push((r, e)),
            Ok(ro) => {
                let r = ro.range.clone();
                let id = ro.id.as_ref().expect("the inverse dynamics ran");
                for (k, seg) in ro.trial.segments.iter().enumerate().skip(1) {
                    trial.segments[k].q[r.clone()].copy_from_slice(&seg.q);
                }
                for j in 0..3 {
                    angles[j][r.clone()].copy_from_slice(&ro.angles[j]);
                    let w = &id.joints[j + 1];
                    moments[j][r.clone()].copy_from_slice(&w.moment_jcs);
                    forces[j][r.clone()].copy_from_slice(&w.force_jcs);
                    moments_ics[j][r.clone()].copy_from_slice(&w.moment);
                    forces_ics[j][r.clone()].copy_from_slice(&w.force);
                    power[j][r.clone()].copy_from_slice(&ro.power[j]);
                }
                kin_valid[r.clone()].fill(true);
                failed_frames.extend(ro.mbo_failed.iter().map(|f| f + r.start));
            }
        }
    }
    run_errors.sort_by_key(|(r, _)| r.start);
    failed_frames.sort_unstable();
    let mbo_failed = ranges(n, |i| failed_frames.binary_search(&i).is_ok());
    // segments whose frames are not in a computed run are NaN in the result
    for (i, &v) in kin_valid.iter().enumerate() {
        if !v {
            for seg in trial.segments.iter_mut().skip(1) {
                seg.q[i] = NaturalCoordinates::from_array([f64::NAN; 12]);
            }
        }
    }

    // the load is unknown where flagged, lost, or in stance with the foot over no plate; the
    // events and the contacts' hysteresis may disagree by a few frames at the ends of a
    // stance (its first and last newtons), which are not a missing load, nor is a stance
    // frame of a foot over a plate that is not loaded (it carries no load)
    let true_stance = stance_mask(&events, side, n, 0.0);
    let near_contact = dilate(
        &ground.contact,
        (o.stance_tolerance * rate).round() as usize,
    );
    let kinetics_valid: Vec<bool> = (0..n)
        .map(|i| {
            let in_stance = true_stance.as_ref().is_some_and(|m| m[i]);
            kin_valid[i]
                && !ground.flagged[i]
                && !lost[i]
                && (near_contact[i] || !in_stance || over_plate[i])
        })
        .collect();
    for i in 0..n {
        if !kinetics_valid[i] {
            for j in 0..3 {
                moments[j][i] = nan3;
                forces[j][i] = nan3;
                moments_ics[j][i] = nan3;
                forces_ics[j][i] = nan3;
                power[j][i] = f64::NAN;
            }
        }
    }

    // 6. cycles
    let (cyc, mut left_out) = cycles(&events, side, rate, o.cycle_durations);
    let mut kinetic_gaps = Vec::new();
    let mut kept = Vec::with_capacity(cyc.len());
    for c in &cyc {
        let frames = c.frames();
        let frames = frames.start..frames.end.min(n);
        let reason_kin = if let Some((r, e)) = run_errors
            .iter()
            .find(|(r, _)| r.start < frames.end && frames.start < r.end)
        {
            Some(LeftOutReason::Computation {
                detail: format!("frames {}..{}: {e}", r.start, r.end),
            })
        } else {
            let missing = ranges(frames.len(), |k| !kin_valid[frames.start + k]);
            (!missing.is_empty()).then(|| {
                let shifted: Vec<Range<usize>> = missing
                    .iter()
                    .map(|r| r.start + frames.start..r.end + frames.start)
                    .collect();
                LeftOutReason::MissingMarkers {
                    detail: format!("segments unknown at frames {}", fmt_ranges(&shifted)),
                }
            })
        };
        let kin_ok = reason_kin.is_none();
        if let Some(reason) = reason_kin {
            left_out.push(LeftOut {
                side,
                start: c.start,
                end: c.end,
                reason,
            });
            kept.push((false, false));
            continue;
        }
        let bad: Vec<usize> = frames.clone().filter(|&i| !kinetics_valid[i]).collect();
        let kinetic_ok = bad.len() as f64 <= o.max_unknown_load * frames.len() as f64;
        if !bad.is_empty() && kinetic_ok {
            kinetic_gaps.push((
                kept.len(),
                ranges_in(frames.clone(), |i| !kinetics_valid[i]),
            ));
        }
        if !kinetic_ok {
            let flagged = bad.iter().filter(|&&i| ground.flagged[i]).count();
            let lost_n = bad.iter().filter(|&&i| lost[i]).count();
            let unloaded = bad.len() - flagged - lost_n;
            let mut what = Vec::new();
            if flagged > 0 {
                what.push(format!("{flagged} frames flagged (two feet on one plate)"));
            }
            if lost_n > 0 {
                what.push(format!(
                    "{lost_n} frames with plate load that reached no foot"
                ));
            }
            if unloaded > 0 {
                what.push(format!("{unloaded} stance frames without plate load"));
            }
            let r = ranges_in(frames.clone(), |i| !kinetics_valid[i]);
            what.push(format!("at frames {}", fmt_ranges(&r)));
            left_out.push(LeftOut {
                side,
                start: c.start,
                end: c.end,
                reason: LeftOutReason::Kinetics {
                    detail: what.join(", "),
                },
            });
        }
        kept.push((kin_ok, kinetic_ok));
    }

    // normalised curves
    let mut curves = Vec::new();
    for j in 1..=3 {
        let comps = plane_components(j);
        for q in Quantity::ALL {
            let planes: Vec<(&'static str, Option<usize>)> = if q == Quantity::Power {
                vec![("total", None)]
            } else {
                PLANES
                    .iter()
                    .zip(comps)
                    .map(|(p, c)| (*p, Some(c)))
                    .collect()
            };
            for (plane, comp) in planes {
                let series: Vec<f64> = match (q, comp) {
                    (Quantity::Angle, Some(c)) => angles[j - 1].iter().map(|v| v[c]).collect(),
                    (Quantity::Moment, Some(c)) => moments[j - 1].iter().map(|v| v[c]).collect(),
                    (Quantity::Force, Some(c)) => forces[j - 1].iter().map(|v| v[c]).collect(),
                    _ => power[j - 1].clone(),
                };
                let mut per_cycle = Vec::new();
                let mut ids = Vec::new();
                for (k, (c, kp)) in cyc.iter().zip(&kept).enumerate() {
                    let ok = if q.is_kinetic() { kp.1 } else { kp.0 };
                    if !ok {
                        continue;
                    }
                    if let Ok(y) = normalise(&series, c.start, c.end, o.points) {
                        per_cycle.push(y);
                        ids.push(k);
                    }
                }
                curves.push(Curve {
                    joint: j,
                    quantity: q,
                    plane,
                    mean_sd: mean_sd(&per_cycle),
                    per_cycle,
                    cycles: ids,
                });
            }
        }
    }
    for (r, e) in &run_errors {
        left_out.push(LeftOut {
            side,
            start: r.start as f64,
            end: r.end as f64,
            reason: LeftOutReason::Computation { detail: e.clone() },
        });
    }
    left_out.sort_by(|a, b| a.start.total_cmp(&b.start));
    SideResult {
        side,
        rotation: s.rotation,
        mirrored: s.mirrored,
        trial,
        ground,
        centres: s.centres,
        events,
        angles,
        moments,
        forces,
        moments_ics,
        forces_ics,
        power,
        kinematics_valid: kin_valid,
        kinetics_valid,
        cycles: cyc,
        kept,
        kinetic_gaps,
        left_out,
        curves,
        mbo_failed,
        filled,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_and_requests_cross_threads() {
        fn send_sync<T: Send + Sync>() {}
        send_sync::<GaitResult>();
        send_sync::<GaitRequest>();
        send_sync::<GaitError>();
    }

    #[test]
    #[allow(clippy::single_range_in_vec_init)]
    fn gaps_up_to_the_limit_are_filled_linearly() {
        let q = |x: f64| NaturalCoordinates::from_array([x; 12]);
        let nan = NaturalCoordinates::from_array([f64::NAN; 12]);
        let mut qs: Vec<NaturalCoordinates> = (0..20).map(|i| q(i as f64)).collect();
        for i in [3, 4, 10, 11, 12, 13] {
            qs[i] = nan;
        }
        qs[0] = nan;
        let seg = |q: Vec<NaturalCoordinates>| Segment {
            q,
            inertial: None,
            markers: Markers::empty(),
        };
        let mut t = Trial {
            segments: vec![seg(vec![q(0.0); 20]), seg(qs)],
            grf_force: vec![V::zeros(); 20],
            grf_moment: vec![V::zeros(); 20],
        };
        let filled = fill_gaps(&mut t, 3);
        assert_eq!(filled, vec![(1, vec![3..5])]);
        let q1 = &t.segments[1].q;
        assert_eq!(q1[3].u.x, 3.0);
        assert_eq!(q1[4].u.x, 4.0);
        assert!(q1[0].u.x.is_nan() && q1[11].u.x.is_nan());
    }
}
