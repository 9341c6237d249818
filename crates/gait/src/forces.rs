//! The ground reaction of a C3D trial given to the feet, as the gait pipeline does it
//! (steps 1–3 of [`crate::pipeline`]): the plates at the point rate, the gait events that
//! tell each foot's stance phases, the assignment of each plate's load to the foot over it
//! (contact hysteresis, two plates under one foot summed, a plate under two feet flagged),
//! and each side's segment 0 and `Joint(1)` ([`crate::wrench`]).
//!
//! [`ground_forces`] is what [`crate::pipeline::analyse`] calls before it computes the
//! sides, so that a `Trial` given its forces here ([`GroundForces::attach`]) carries the
//! pipeline's ground wrench bit for bit.

use std::ops::Range;
use std::time::{Duration, Instant};

use kid3d_c3d::{C3d, WarningCode};
use kid3d_model::{MarkerSet, MarkerTrajectories, Side, SideTrial};
use kid3d_natcoord::Trial;
use kid3d_rigid::signal::{Butterworth, FILTFILT_PAD};

use crate::contact::ranges;

use crate::assign::{Assignment, Foot, Owner, assign};
use crate::error::{GaitError, Result};
use crate::events::{
    EventSource, GaitEvent, file_events, merge_events, plate_events, stance_mask, zeni_events,
};
use crate::options::GaitOptions;
use crate::plate::PlateLoad;
use crate::wrench::{GroundWrench, ground_wrench};

type V = nalgebra::Vector3<f64>;

/// The plates' load given to the feet, with the events used and what was not given.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundForces {
    /// The plates at the point rate, their sign checked against the laboratory's vertical.
    pub plates: Vec<PlateLoad>,
    /// Per plate: contacts, rejected runs, frames per owner.
    pub plate_summaries: Vec<PlateSummary>,
    /// The assignment of the plates to the feet (right foot first).
    pub assignment: Assignment,
    /// The events of both sides, sorted: the file's; for a side without any, the plates'
    /// completed by the markers' (Zeni et al. 2008).
    pub events: Vec<GaitEvent>,
    /// Per foot (right first), the frames where one of its points lies over a plate (within
    /// [`crate::assign::AssignOptions::over_margin`]).
    pub over_plates: Vec<(Side, Vec<bool>)>,
    /// Frames where plate load reached no foot (no foot over the plate, or its markers
    /// missing), as ranges.
    pub lost: Vec<Range<usize>>,
    /// The same, one flag a frame.
    pub lost_mask: Vec<bool>,
    /// What is worth knowing, one sentence each (plates negated, the reader's warnings
    /// about the plates, events not used, feet without markers, load lost, plates without
    /// contact or with non-finite load).
    pub notes: Vec<String>,
}

impl GroundForces {
    /// The wrench assigned to `side`'s foot (laboratory frame).
    pub fn foot(&self, side: Side) -> Option<&crate::assign::FootWrench> {
        self.assignment.feet.iter().find(|f| f.side == side)
    }

    /// The events of `side`.
    pub fn events_of(&self, side: Side) -> Vec<GaitEvent> {
        self.events
            .iter()
            .filter(|e| e.side == side)
            .copied()
            .collect()
    }

    /// Where the events of `side` come from, and how many of each.
    pub fn event_sources(&self, side: Side) -> Vec<(EventSource, usize)> {
        let mut counts: Vec<(EventSource, usize)> = Vec::new();
        for e in self.events.iter().filter(|e| e.side == side) {
            match counts.iter_mut().find(|(s, _)| *s == e.source) {
                Some(c) => c.1 += 1,
                None => counts.push((e.source, 1)),
            }
        }
        counts
    }

    /// Segment 0 and `Joint(1)` of `side` in its model frame ([`ground_wrench`]), its
    /// contact and flagged frames.
    pub fn wrench(&self, side: &SideTrial) -> GroundWrench {
        let foot = self.foot(side.side).expect("both feet are assigned");
        ground_wrench(foot, &self.plates, &side.to_model())
    }

    /// Gives `side`'s trial its segment 0 (the force-plate construction: `rP` the centre of
    /// pressure, `rD` the plate's centre, `u` and `w` the plate's axes) and ground wrench
    /// (`Joint(1)`: the foot's action on the plates at the centre of pressure), as the
    /// pipeline does; returns the wrench with its contact and flagged frames. Frames
    /// without contact and flagged frames hold zeros (the inverse dynamics needs a finite
    /// wrench): the kinetics there are not known when flagged, or when in
    /// [`GroundForces::lost_mask`].
    pub fn attach(&self, side: &mut SideTrial) -> GroundWrench {
        let g = self.wrench(side);
        side.trial.segments[0].q = g.q.clone();
        side.trial.grf_force = g.force.clone();
        side.trial.grf_moment = g.moment.clone();
        g
    }
}

/// The plates of `c3d` given to the feet whose markers `motion` holds (labels from `set`,
/// both sides whichever are in `sides`), each side of `sides` (built by the marker model
/// from `motion`) telling its lab → model rotation and, for a side without file events,
/// its stance phases from the markers. The vertical is the first side's ICS `Y` axis.
///
/// ```no_run
/// use kid3d_gait::forces::ground_forces;
/// use kid3d_gait::pipeline::GaitOptions;
/// use kid3d_model::c3d::{C3dRequest, build_request};
/// use kid3d_model::{MarkerSet, MarkerTrajectories};
/// let c3d = kid3d_c3d::read("trial.c3d")?;
/// let motion = MarkerTrajectories::from_c3d(&c3d)?;
/// let set = MarkerSet::bundled("plug-in-gait")?;
/// let request = C3dRequest::default().markerset("plug-in-gait");
/// let mut sides = build_request(&motion, &request)?;
/// let forces = ground_forces(&c3d, &motion, &sides, &set, &GaitOptions::default())?;
/// for s in &mut sides {
///     let wrench = forces.attach(s);
///     println!("{}: {} frames flagged", s.side, wrench.flagged.iter().filter(|&&f| f).count());
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`GaitError::InvalidOption`] for invalid options or no side; as [`assign`].
pub fn ground_forces(
    c3d: &C3d,
    motion: &MarkerTrajectories,
    sides: &[SideTrial],
    set: &MarkerSet,
    options: &GaitOptions,
) -> Result<GroundForces> {
    options.validate()?;
    let bw = lowpass(c3d.point_rate, options.fc)?;
    ground_forces_timed(c3d, motion, sides, set, options, bw.as_ref(), &NoStages)
}

/// [`ground_forces`] with the pipeline's clock and filter.
pub(crate) fn ground_forces_timed(
    c3d: &C3d,
    motion: &MarkerTrajectories,
    sides: &[SideTrial],
    set: &MarkerSet,
    options: &GaitOptions,
    bw: Option<&Butterworth>,
    clock: &dyn StageSink,
) -> Result<GroundForces> {
    let rate = c3d.point_rate;
    let n = c3d.n_frames;
    let Some(first) = sides.first() else {
        return Err(GaitError::InvalidOption {
            name: "sides",
            value: 0.0,
            reason: "no side to analyse",
        });
    };
    let up = first.rotation.transpose() * V::y();
    let mut notes = Vec::new();
    let mut plate_summaries = Vec::new();

    // 1. plates
    let plates: Vec<PlateLoad> = timed(clock, "plates", || {
        c3d.force_plates
            .iter()
            .map(|p| {
                let (pl, flipped) = PlateLoad::from_plate(p, &up);
                if flipped {
                    notes.push(format!(
                        "plate {}: its force points down in stance; read as the action on the plate and negated",
                        p.index
                    ));
                }
                plate_summaries.push(PlateSummary {
                    plate: pl.index,
                    negated: flipped,
                    ..PlateSummary::default_for(pl.index)
                });
                pl
            })
            .collect()
    });
    for w in c3d.warnings.iter().filter(|w| {
        matches!(
            w.code,
            WarningCode::ForcePlate | WarningCode::ZeroBaseline | WarningCode::PlateOrigin
        )
    }) {
        notes.push(format!("C3D: {}", w.message));
    }

    // 2. events
    let (file_ev, ev_notes) = file_events(c3d);
    notes.extend(ev_notes);
    let both = [Side::Right, Side::Left];
    let zeni_of = |s: &SideTrial| -> Vec<GaitEvent> {
        let (h, t, p) = zeni_points(&s.trial);
        let (h, t, p) = (
            lowpass_points(&h, bw),
            lowpass_points(&t, bw),
            lowpass_points(&p, bw),
        );
        zeni_events(s.side, &h, &t, &p, &V::x(), rate, options.zeni_window)
    };
    let (mut events, stance) = timed(clock, "events", || {
        let mut events: Vec<GaitEvent> = Vec::new();
        let mut stance: Vec<Option<Vec<bool>>> = Vec::new();
        for side in both {
            let mine: Vec<GaitEvent> = file_ev.iter().filter(|e| e.side == side).copied().collect();
            if !mine.is_empty() {
                stance.push(stance_mask(&mine, side, n, options.stance_tolerance * rate));
                events.extend(mine);
                continue;
            }
            let z = sides
                .iter()
                .find(|s| s.side == side)
                .map(zeni_of)
                .unwrap_or_default();
            stance.push(stance_mask(
                &z,
                side,
                n,
                3.0 * options.stance_tolerance * rate,
            ));
            events.extend(z);
        }
        (events, stance)
    });

    // 3. assignment
    let mut over_plates: Vec<(Side, Vec<bool>)> = Vec::new();
    let assignment = timed(clock, "forces to feet", || {
        let feet: Vec<Foot> = both
            .iter()
            .zip(stance)
            .map(|(&side, stance)| {
                let (points, n_points, labels) = foot_points(motion, set, side);
                if labels.is_empty() {
                    notes.push(format!(
                        "{side} foot: none of the marker set's foot markers is in the file; no plate load can reach it"
                    ));
                }
                Foot {
                    side,
                    n_points,
                    points,
                    stance,
                }
            })
            .collect();
        for f in &feet {
            let m = options.assign.over_margin;
            let over: Vec<bool> = (0..n)
                .map(|i| {
                    plates.iter().any(|p| {
                        f.frame(i)
                            .iter()
                            .filter(|q| q.iter().all(|x| x.is_finite()))
                            .any(|q| p.outside_distance(q) <= m)
                    })
                })
                .collect();
            over_plates.push((f.side, over));
        }
        assign(&plates, &feet, rate, &options.assign)
    })?;
    let lost = assignment.lost_frames();
    let mut lost_mask = vec![false; n];
    for r in &lost {
        lost_mask[r.clone()].fill(true);
    }
    if !lost.is_empty() {
        notes.push(format!(
            "plate load reached no foot (no foot over the plate, or its markers missing) at frames {}",
            fmt_ranges(&lost)
        ));
    }
    for (ps, pa) in plate_summaries.iter_mut().zip(&assignment.plates) {
        ps.contacts = pa.contacts.runs.len();
        ps.rejected = pa.contacts.rejected.len();
        ps.non_finite = pa.contacts.non_finite.iter().map(Range::len).sum();
        for o in &pa.owner {
            match o {
                Owner::Foot(Side::Right) => ps.frames[0] += 1,
                Owner::Foot(Side::Left) => ps.frames[1] += 1,
                Owner::Ambiguous => ps.frames[2] += 1,
                Owner::Unassigned => ps.frames[3] += 1,
                Owner::NoContact => {}
            }
        }
        if pa.contacts.runs.is_empty() {
            notes.push(format!("plate {}: no contact in the trial", pa.plate));
        }
        if !pa.contacts.non_finite.is_empty() {
            notes.push(format!(
                "plate {}: non-finite load (channels out of range) at frames {}",
                pa.plate,
                fmt_ranges(&pa.contacts.non_finite)
            ));
        }
    }

    // events from the plates for sides without file events
    for side in both {
        if file_ev.iter().any(|e| e.side == side) {
            continue;
        }
        let Some(w) = assignment.feet.iter().find(|f| f.side == side) else {
            continue;
        };
        let min = (0.1 * rate).round() as usize;
        let from_plates = plate_events(w, &lost_mask, min);
        let markers: Vec<GaitEvent> = events.iter().filter(|e| e.side == side).copied().collect();
        let merged = merge_events(&from_plates, &markers, 0.15 * rate);
        events.retain(|e| e.side != side);
        events.extend(merged);
    }
    events.sort_by(|a, b| a.frame.total_cmp(&b.frame));
    Ok(GroundForces {
        plates,
        plate_summaries,
        assignment,
        events,
        over_plates,
        lost,
        lost_mask,
        notes,
    })
}

/// Hears of the stages' times (the pipeline's clock).
pub(crate) trait StageSink: Sync {
    /// `stage` took `elapsed`.
    fn record(&self, _stage: &str, _elapsed: Duration) {}
}

/// Hears nothing.
struct NoStages;

impl StageSink for NoStages {}

fn timed<T>(sink: &dyn StageSink, stage: &str, f: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    let out = f();
    sink.record(stage, start.elapsed());
    out
}

/// How a plate was used.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateSummary {
    /// The plate's number in the file (0-based).
    pub plate: usize,
    /// Whether its load was negated (the file gives the action on the plate).
    pub negated: bool,
    /// Contacts found.
    pub contacts: usize,
    /// Loaded runs rejected (too short).
    pub rejected: usize,
    /// Frames given to the right foot, to the left foot, ambiguous, unassigned.
    pub frames: [usize; 4],
    /// Frames whose load is not finite.
    pub non_finite: usize,
}

impl PlateSummary {
    fn default_for(plate: usize) -> Self {
        PlateSummary {
            plate,
            negated: false,
            contacts: 0,
            rejected: 0,
            frames: [0; 4],
            non_finite: 0,
        }
    }
}

/// The foot's points over frames in the laboratory frame from the trial's labels: the
/// marker set's foot markers and, when the set has them, the malleoli.
pub(crate) fn foot_points(
    motion: &MarkerTrajectories,
    set: &MarkerSet,
    side: Side,
) -> (Vec<V>, usize, Vec<String>) {
    let mut templates: Vec<String> = set
        .segment_markers(1)
        .map(<[String]>::to_vec)
        .unwrap_or_default();
    for lm in [
        kid3d_model::Landmark::Calcaneus,
        kid3d_model::Landmark::LateralMalleolus,
        kid3d_model::Landmark::MedialMalleolus,
    ] {
        if let Some(t) = set.label_templates(lm).first()
            && !templates.contains(t)
        {
            templates.push(t.clone());
        }
    }
    let idx: Vec<usize> = templates
        .iter()
        .filter_map(|t| motion.index(&set.label(t, side)))
        .collect();
    let labels = idx.iter().map(|&k| motion.labels[k].clone()).collect();
    let n = motion.n_frames();
    if idx.is_empty() {
        // no foot marker in the file: one missing point, never over a plate
        return (vec![V::repeat(f64::NAN); n], 1, labels);
    }
    let mut pts = Vec::with_capacity(n * idx.len());
    for i in 0..n {
        for &j in &idx {
            pts.push(motion.position(i, j));
        }
    }
    (pts, idx.len(), labels)
}

/// The heel (most posterior foot marker along the foot's `u`), the toe (`rD` of the foot)
/// and a pelvis point (`rP` of the pelvis) over frames, in the model frame, for Zeni's
/// events.
pub(crate) fn zeni_points(t: &Trial) -> (Vec<V>, Vec<V>, Vec<V>) {
    let foot = &t.segments[1];
    let nm = foot.markers.n_markers;
    let n = t.n_frames();
    let mut heel = Vec::with_capacity(n);
    for i in 0..n {
        let q = &foot.q[i];
        let h = (0..nm)
            .map(|k| foot.markers.positions[i * nm + k])
            .filter(|p| p.iter().all(|x| x.is_finite()))
            .min_by(|a, b| (a - q.rd).dot(&q.u).total_cmp(&(b - q.rd).dot(&q.u)));
        heel.push(h.unwrap_or(V::repeat(f64::NAN)));
    }
    let toe = foot.q.iter().map(|q| q.rd).collect();
    let pelvis = t.segments[4].q.iter().map(|q| q.rp).collect();
    (heel, toe, pelvis)
}

pub(crate) fn lowpass_points(p: &[V], bw: Option<&Butterworth>) -> Vec<V> {
    // each run of finite values on its own
    let Some(bw) = bw else { return p.to_vec() };
    let mut out = p.to_vec();
    for r in ranges(p.len(), |i| p[i].iter().all(|x| x.is_finite())) {
        if r.len() > FILTFILT_PAD + 1
            && let Ok(y) = bw.filtfilt(&p[r.clone()])
        {
            out[r].copy_from_slice(&y);
        }
    }
    out
}

/// The pipeline's low-pass filter at the point rate `rate` (none without a cut-off).
pub(crate) fn lowpass(rate: f64, fc: Option<f64>) -> Result<Option<Butterworth>> {
    match fc {
        Some(fc) => Ok(Some(Butterworth::lowpass(rate, fc).map_err(|_| {
            GaitError::InvalidOption {
                name: "fc",
                value: fc,
                reason: "the cut-off frequency must lie strictly between 0 and half the point rate",
            }
        })?)),
        None => Ok(None),
    }
}

pub(crate) fn fmt_ranges(r: &[Range<usize>]) -> String {
    let shown: Vec<String> = r
        .iter()
        .take(6)
        .map(|r| {
            if r.len() == 1 {
                format!("{}", r.start)
            } else {
                format!("{}..{}", r.start, r.end)
            }
        })
        .collect();
    let more = if r.len() > 6 {
        format!(" and {} more", r.len() - 6)
    } else {
        String::new()
    };
    format!("{}{more}", shown.join(", "))
}
