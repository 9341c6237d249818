//! The gait pipeline as a job of the batch ([`GaitJob`], the adapter between
//! [`kid3d_gait::pipeline`] and [`kid3d_batch::TrialJob`]), and a generator of test trials
//! for scale ([`generate_trials`]): copies of the embedded synthetic gait trial as C3D files,
//! each perturbed (noise, a marker gap, now and then a broken file), deterministic by seed.
//!
//! ```
//! use kid3d::batch::{BatchOptions, Silent, Status, batch};
//! use kid3d::gait_batch::{GaitJob, GenOptions, generate_trials};
//!
//! let dir = std::env::temp_dir().join(format!("kid3d-gait-batch-doc-{}", std::process::id()));
//! let made = generate_trials(&dir, &GenOptions { trials: 2, ..GenOptions::default() })?;
//! assert_eq!(made.len(), 2);
//! let tables = batch(&[dir.to_str().unwrap()], &GaitJob::default(), &BatchOptions::default(), &Silent, None)?;
//! assert_eq!(tables.trials.count(Status::Ok), 2, "{:?}", tables.trials.error);
//! assert!(tables.scalars.len() >= 2 * 3); // the right leg's cycles of both trials
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error + Send + Sync>>(())
//! ```

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use kid3d_batch::{
    CurveRows, CycleRows, FailureKind, LeftOutRow, TrialFailure, TrialInput, TrialJob, TrialRows,
};
use kid3d_c3d::{C3d, Parameter};
use kid3d_gait::GaitError;
use kid3d_gait::cycles::LeftOutReason;
use kid3d_gait::pipeline::{GaitOptions, GaitResult, JOINTS, SideResult, Silent, analyse};
use kid3d_gait::synthesize::{GroundReaction, add_force_plate};
use kid3d_model::c3d::{C3dRequest, MarkerSetChoice, build_request, guess_markerset};
use kid3d_model::{MarkerSet, MarkerTrajectories, Side};
use kid3d_synth::c3d::{GaitMarkers, gait_c3d};
use kid3d_synth::model::GaitModel;
use kid3d_synth::rng::SplitMix64;

type V = Vector3<f64>;

/// The gait pipeline on each trial of a batch: the C3D file read, each side the marker
/// model can build (a side it cannot is a note, the other goes on), calibrated by the
/// session's static trial when there is one, then [`analyse`]; every cycle kept becomes a
/// [`CycleRows`] with its normalised curves.
///
/// The walking speed of a cycle is the hip centre's displacement along the direction of
/// progression (ICS `X`) over the cycle divided by its duration; it is left unknown (null)
/// when the hip moves less than [`GaitJob::MIN_STRIDE`] over the cycle (a treadmill, whose
/// belt speed the file does not give).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GaitJob {
    /// The marker set (default: guessed from each file's labels).
    pub markerset: MarkerSetChoice,
    /// The pipeline's options.
    pub options: GaitOptions,
}

impl GaitJob {
    /// The least stride length (m) for which a speed is given.
    pub const MIN_STRIDE: f64 = 0.1;
}

fn side_name(s: Side) -> &'static str {
    match s {
        Side::Right => "right",
        Side::Left => "left",
    }
}

fn kind_of(e: &GaitError) -> FailureKind {
    match e {
        GaitError::C3d { .. } => FailureKind::Read,
        GaitError::Model { .. } | GaitError::MarkerSet { .. } => FailureKind::Markers,
        GaitError::InvalidOption { .. } => FailureKind::Other,
        _ => FailureKind::Computation,
    }
}

/// The value of `series` at fractional frame `t` (linear interpolation).
fn at(series: &[V], t: f64) -> Option<V> {
    let i = t.floor();
    if i.is_nan() || i < 0.0 {
        return None;
    }
    let i = i as usize;
    let a = series.get(i)?;
    let b = series.get(i + 1).unwrap_or(a);
    let f = t - i as f64;
    let v = a * (1.0 - f) + b * f;
    v.iter().all(|x| x.is_finite()).then_some(v)
}

/// The rows of one side.
fn side_rows(s: &SideResult, rate: f64, rows: &mut TrialRows) {
    let side = side_name(s.side);
    let hip = s.centres.iter().find(|c| c.name == "hip");
    for (i, (c, kept)) in s.cycles.iter().zip(&s.kept).enumerate() {
        if !kept.0 {
            continue;
        }
        let duration = c.duration(rate);
        let speed = hip.and_then(|h| {
            let d = at(&h.points, c.end)?.x - at(&h.points, c.start)?.x;
            (d.abs() >= GaitJob::MIN_STRIDE).then(|| d.abs() / duration)
        });
        let curves = s
            .curves
            .iter()
            .filter_map(|k| {
                let pos = k.cycles.iter().position(|&j| j == i)?;
                Some(CurveRows {
                    joint: JOINTS[k.joint - 1].to_string(),
                    quantity: k.quantity.name().to_string(),
                    plane: k.plane.to_string(),
                    values: k.per_cycle[pos].clone(),
                })
            })
            .collect();
        rows.cycles.push(CycleRows {
            side: side.to_string(),
            cycle: i as u32,
            start: c.start / rate,
            duration,
            stance_percent: c.stance_percent(),
            speed,
            kinetics: kept.1,
            curves,
        });
    }
    for l in &s.left_out {
        let cycle = s
            .cycles
            .iter()
            .position(|c| c.start == l.start && c.end == l.end)
            .map(|i| i as u32);
        rows.left_out.push(LeftOutRow {
            side: side.to_string(),
            cycle,
            kinetics_only: matches!(l.reason, LeftOutReason::Kinetics { .. }),
            reason: l.reason.to_string(),
        });
    }
}

/// The batch's rows of a gait result.
pub fn trial_rows(r: &GaitResult) -> TrialRows {
    let mut rows = TrialRows {
        frames: r.summary.n_frames,
        notes: r.summary.notes.clone(),
        ..TrialRows::default()
    };
    for s in &r.sides {
        side_rows(s, r.summary.rate, &mut rows);
    }
    rows
}

impl GaitJob {
    fn analyse(&self, input: &TrialInput) -> Result<(GaitResult, Vec<String>), TrialFailure> {
        let c3d = kid3d_c3d::read(&input.path)
            .map_err(|e| TrialFailure::new(FailureKind::Read, e.to_string()))?;
        let markers =
            |e: kid3d_model::ModelError| TrialFailure::new(FailureKind::Markers, e.to_string());
        let motion = MarkerTrajectories::from_c3d(&c3d).map_err(markers)?;
        let mut notes = Vec::new();
        let set = match &self.markerset {
            MarkerSetChoice::Guess => {
                let g = guess_markerset(&motion).map_err(markers)?;
                notes.push(g.describe());
                MarkerSet::bundled(&g.name).map_err(markers)?
            }
            MarkerSetChoice::Named(n) => MarkerSet::named_or_file(n).map_err(markers)?,
            MarkerSetChoice::Set(s) => (**s).clone(),
        };
        let mut request = C3dRequest::default().markerset_of(set.clone());
        if let Some(st) = &input.static_path {
            request = request.static_path(st).map_err(|e| {
                TrialFailure::new(FailureKind::Static, format!("{}: {e}", st.display()))
            })?;
        }
        let mut sides = Vec::new();
        let mut first_error = None;
        for side in [Side::Right, Side::Left] {
            match build_request(&motion, &request.clone().sides(side)) {
                Ok(mut v) => sides.append(&mut v),
                Err(e) => {
                    notes.push(format!("{} side not built: {e}", side_name(side)));
                    first_error.get_or_insert(e);
                }
            }
        }
        if sides.is_empty() {
            return Err(markers(first_error.expect("a side was tried")));
        }
        let r = analyse(&c3d, &motion, sides, &set, &self.options, &Silent)
            .map_err(|e| TrialFailure::new(kind_of(&e), e.to_string()))?;
        Ok((r, notes))
    }
}

impl TrialJob for GaitJob {
    fn run(&self, input: &TrialInput) -> Result<TrialRows, TrialFailure> {
        let (r, notes) = self.analyse(input)?;
        let mut rows = trial_rows(&r);
        rows.notes.splice(0..0, notes);
        Ok(rows)
    }

    fn config(&self) -> String {
        let set = match &self.markerset {
            MarkerSetChoice::Guess => "guess".to_string(),
            MarkerSetChoice::Named(n) => n.clone(),
            MarkerSetChoice::Set(s) => s.name().to_string(),
        };
        format!(
            "kid3d {} gait; marker set {set}; {:?}",
            env!("CARGO_PKG_VERSION"),
            self.options
        )
    }
}

/// The embedded synthetic gait trial ([`kid3d_synth::synthetic_gait`] with `seed`) as a C3D
/// trial: the project's own writing of it ([`kid3d_synth::c3d::gait_c3d`]: its measured
/// markers with toolbox-gait labels, ICS axes, the subject's mass, height and sex, its foot
/// strikes and foot offs as events) and one type-2 force plate carrying its ground reaction
/// ([`add_force_plate`]), a stride larger than the stances so that the last foot strike
/// lands on it.
///
/// # Errors
/// The C3D writer's or the plate synthesis' errors (none for the embedded trial).
pub fn synthetic_c3d(seed: u64) -> Result<C3d, Box<dyn std::error::Error + Send + Sync>> {
    let s = kid3d_synth::synthetic_gait(seed);
    let mut c = gait_c3d(&GaitModel::standard(), &s, GaitMarkers::Measured)?;
    let t = &s.trial;
    // the ground reaction: the opposite of Joint(1), at the centre of pressure
    let load = GroundReaction {
        force: t.grf_force.iter().map(|f| -f).collect(),
        cop: t.segments[0].q.iter().map(|q| q.rp).collect(),
        free_moment: t.grf_moment.iter().map(|m| -m).collect(),
    };
    add_force_plate(&mut c, &load, &V::y(), &V::x(), 1.6)?;
    Ok(c)
}

/// Settings of [`generate_trials`].
#[derive(Clone, Debug, PartialEq)]
pub struct GenOptions {
    /// Trials to write.
    pub trials: usize,
    /// Seed of the perturbations.
    pub seed: u64,
    /// Subjects the trials are spread over (directories `P001`, `P002` …, each with a
    /// session `S1`; `SUBJECTS:NAMES` set).
    pub subjects: usize,
    /// Standard deviation (m) of the white noise added to every marker coordinate.
    pub noise: f64,
    /// Every `gap_every`-th trial (1-based index divisible by it) has a gap of 5 to 30
    /// frames in one marker; 0 for none.
    pub gap_every: usize,
    /// Every `broken_every`-th trial is broken: alternately not a C3D file (a damaged
    /// header) and cut short inside its parameter section; 0 for none.
    pub broken_every: usize,
}

impl Default for GenOptions {
    fn default() -> Self {
        GenOptions {
            trials: 10,
            seed: 1,
            subjects: 1,
            noise: 0.0005,
            gap_every: 3,
            broken_every: 0,
        }
    }
}

/// What [`generate_trials`] made of one trial.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Made {
    /// A trial that should be processed.
    Trial(PathBuf),
    /// A trial with a gap in a marker (label, first frame, frames).
    Gap(PathBuf, String, usize, usize),
    /// A broken file.
    Broken(PathBuf),
}

impl Made {
    /// The file.
    pub fn path(&self) -> &Path {
        match self {
            Made::Trial(p) | Made::Gap(p, ..) | Made::Broken(p) => p,
        }
    }
}

/// Writes `options.trials` copies of [`synthetic_c3d`] under `dir` (`P001/S1/walk0001.c3d`
/// …), each with its own noise; some with a gap, some broken (see [`GenOptions`]). The same
/// options give the same files, byte for byte ([`SplitMix64`] seeded with
/// `options.seed`, then one generator per trial seeded from it).
///
/// # Errors
/// The writer's or the file system's errors.
pub fn generate_trials(
    dir: &Path,
    options: &GenOptions,
) -> Result<Vec<Made>, Box<dyn std::error::Error + Send + Sync>> {
    let base = synthetic_c3d(kid3d_synth::DEFAULT_SEED)?;
    let mut master = SplitMix64::new(options.seed);
    let subjects = options.subjects.max(1);
    let n = base.n_frames;
    let mut made = Vec::with_capacity(options.trials);
    let mut broken = 0usize;
    for t in 0..options.trials {
        let mut rng = SplitMix64::new(master.next_u64());
        let subject = format!("P{:03}", t % subjects + 1);
        let path = dir
            .join(&subject)
            .join("S1")
            .join(format!("walk{:04}.c3d", t + 1));
        std::fs::create_dir_all(path.parent().expect("a directory"))?;
        let mut c = base.clone();
        c.parameters.set(
            "SUBJECTS",
            Parameter::strings("NAMES", &[subject.as_str()], 1),
        );
        for p in c.points.iter_mut() {
            for x in p.iter_mut() {
                *x += options.noise * rng.normal();
            }
        }
        let k = t + 1;
        let mut what = Made::Trial(path.clone());
        if options.gap_every > 0 && k.is_multiple_of(options.gap_every) {
            let np = c.n_points();
            let m = (rng.next_u64() % np as u64) as usize;
            let len = 5 + (rng.next_u64() % 26) as usize;
            let first = 20 + (rng.next_u64() % (n as u64 - len as u64 - 40)) as usize;
            for i in first..first + len {
                c.points[i * np + m] = [f64::NAN; 3];
                c.residuals[i * np + m] = f64::NAN;
            }
            what = Made::Gap(path.clone(), c.point_labels[m].clone(), first, len);
        }
        let mut bytes = kid3d_c3d::to_bytes(&c)?;
        if options.broken_every > 0 && k.is_multiple_of(options.broken_every) {
            if broken.is_multiple_of(2) {
                bytes[1] = 0x00; // not the C3D key
            } else {
                bytes.truncate(512 + 200); // inside the parameter section
            }
            broken += 1;
            what = Made::Broken(path.clone());
        }
        std::fs::write(&path, bytes)?;
        made.push(what);
    }
    Ok(made)
}
