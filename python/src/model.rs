//! `markersets`, `guess_markerset`, `trial_from_markers` and `trial_from_c3d`: segments
//! built from labelled markers (`kid3d::model`).

use nalgebra::Vector3;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use kid3d::c3d::C3d;
use kid3d::gait::GaitError;
use kid3d::gait::forces::{GroundForces, ground_forces};
use kid3d::gait::pipeline::GaitOptions;
use kid3d::gait::wrench::GroundWrench;
use kid3d::model::centres::HipRegression;
use kid3d::model::{
    C3dRequest, HipMethod, LabAxis, MarkerSet, MarkerSetChoice, MarkerTrajectories, ModelError,
    Options, Orientation, Sex, Side, SideTrial, Sides, build_request, build_side,
    build_side_with_static, guess_markerset,
};
use numpy::PyArray1;

use crate::arrays::{self, input};
use crate::c3d::{PyC3d, c3d_err};
use crate::errors::{self, Kind, err, guard};

use crate::trial::PyTrial;

/// markersets() -> list[str]
///
/// The names of the bundled marker sets ("hbm2", "plug-in-gait", "toolbox-gait",
/// "toolbox-wheelchair").
#[pyfunction]
pub fn markersets() -> Vec<&'static str> {
    kid3d::model::bundled_names()
}

/// A `ModelError` with the context `ctx`.
pub fn model_error(ctx: &str, e: &ModelError) -> PyErr {
    let kind = match e {
        ModelError::Degenerate { .. } => Kind::Degenerate,
        ModelError::Shape { .. } => Kind::Shape,
        ModelError::Io { .. } => Kind::Base,
        ModelError::C3d { .. } => Kind::C3d,
        _ => Kind::Value,
    };
    err(kind, format!("{ctx}: {e}"))
}

fn trajectories(
    labels: &Bound<'_, PyAny>,
    positions: &Bound<'_, PyAny>,
    rate: f64,
    what: &str,
) -> PyResult<MarkerTrajectories> {
    let labels: Vec<String> = labels
        .extract()
        .map_err(|_| errors::dtype(format!("{what}: labels must be a sequence of str")))?;
    let a = input(positions, &format!("{what}: positions"))?;
    let dims = a.expect(&[(None, "n"), (Some(labels.len()), "markers"), (Some(3), "")])?;
    let _ = dims;
    let positions: Vec<Vector3<f64>> = a.vectors3().to_vec();
    MarkerTrajectories::new(labels, positions, rate).map_err(|e| model_error(what, &e))
}

fn report<'py>(py: Python<'py>, b: &SideTrial) -> PyResult<Bound<'py, PyDict>> {
    let r = &b.report;
    let d = PyDict::new(py);
    d.set_item("marker_set", &r.marker_set)?;
    d.set_item("side", r.side.name())?;
    d.set_item("n_frames", r.n_frames)?;
    d.set_item("substitutions", &r.substitutions)?;
    d.set_item("constructions", &r.constructions)?;
    let missing: Vec<(String, Vec<(usize, usize)>)> = r
        .missing
        .iter()
        .map(|m| {
            (
                m.label.clone(),
                m.frames.iter().map(|f| (f.start, f.end)).collect(),
            )
        })
        .collect();
    d.set_item("missing", missing)?;
    let incomplete: Vec<(usize, Vec<(usize, usize)>)> = r
        .incomplete
        .iter()
        .map(|s| {
            (
                s.segment,
                s.frames.iter().map(|f| (f.start, f.end)).collect(),
            )
        })
        .collect();
    d.set_item("incomplete", incomplete)?;
    d.set_item("body_mass", r.body_mass.0)?;
    d.set_item(
        "sex",
        if r.sex.0 == Sex::Male {
            "male"
        } else {
            "female"
        },
    )?;
    d.set_item("segment_length", r.segment_length.to_vec())?;
    d.set_item("length_range", r.length_range.to_vec())?;
    d.set_item("mirrored", b.mirrored)?;
    d.set_item(
        "rotation",
        arrays::from_values(py, &[3, 3], b.rotation.transpose().as_slice().to_vec())?,
    )?;
    d.set_item("orientation", &r.orientation)?;
    d.set_item("notes", &r.notes)?;
    d.set_item("calibrated", &r.calibrated)?;
    let centres = PyDict::new(py);
    for c in &b.centres {
        centres.set_item(
            c.name,
            arrays::from_values(py, &[c.points.len(), 3], arrays::vectors_values(&c.points))?,
        )?;
    }
    d.set_item("centres", centres)?;
    Ok(d)
}

/// Parses the options shared by the model's entry points.
pub fn options(
    what: &str,
    mass: Option<f64>,
    sex: Option<&str>,
    hip: &str,
    vertical: Option<&str>,
    ics: bool,
) -> PyResult<Options> {
    let sex = match sex.map(|s| s.to_ascii_lowercase()) {
        None => None,
        Some(s) if s == "male" || s == "m" => Some(Sex::Male),
        Some(s) if s == "female" || s == "f" => Some(Sex::Female),
        Some(s) => {
            return Err(errors::value(format!(
                "{what}: sex = {s:?}: expected \"male\" or \"female\""
            )));
        }
    };
    let r = HipRegression::from_name(hip).ok_or_else(|| {
        let names: Vec<&str> = HipRegression::ALL.iter().map(|r| r.name()).collect();
        errors::value(format!(
            "{what}: hip = {hip:?}: expected one of {}",
            names.join(", ")
        ))
    })?;
    let orientation = if ics {
        Orientation::Ics
    } else if let Some(v) = vertical {
        let axis = LabAxis::parse(v).ok_or_else(|| {
            errors::value(format!("{what}: vertical = {v:?}: expected e.g. \"+Z\""))
        })?;
        Orientation::Lab {
            vertical: axis,
            progression: None,
        }
    } else {
        Orientation::Auto
    };
    Ok(Options {
        body_mass: mass,
        sex,
        hip: HipMethod::Regression(r),
        orientation,
        ..Options::default()
    })
}

/// Sets the marker diameter (m) given to an entry point, checked finite and non-negative.
fn marker_diameter(what: &str, o: &mut Options, d: Option<f64>) -> PyResult<()> {
    if let Some(d) = d {
        if !(d.is_finite() && d >= 0.0) {
            return Err(errors::value(format!(
                "{what}: marker_diameter = {d}: must be finite and non-negative (m)"
            )));
        }
        o.subject.marker_diameter = Some(d);
    }
    Ok(())
}

/// Parses `side`.
pub fn side(what: &str, s: &str) -> PyResult<Side> {
    match s.to_ascii_lowercase().as_str() {
        "right" | "r" => Ok(Side::Right),
        "left" | "l" => Ok(Side::Left),
        _ => Err(errors::value(format!(
            "{what}: side = {s:?}: expected \"right\" or \"left\""
        ))),
    }
}

/// trial_from_markers(labels, positions, rate, markerset, side="right", *, static=None,
/// mass=None, sex=None, hip="harrington", vertical=None, ics=False) -> (Trial, dict)
///
/// Builds one side's Trial (segments 1-4: Q, markers, inertial parameters; segment 0
/// zero) from labelled markers: positions (n, m, 3) in metres, NaN where missing, in the
/// lab frame (vertical +Z unless told; ics=True when already in the toolbox's ICS).
/// markerset: a bundled name (see markersets()) or a TOML file. static: (labels,
/// positions) of a static trial for the calibrated anatomical system technique. A left
/// limb is mirrored (ICS Z -> -Z) and built as a right one. The dict reports what was done:
/// substitutions, constructions, missing markers and incomplete segments (frame ranges),
/// segment lengths, the lab -> ICS rotation.
#[pyfunction]
#[pyo3(signature = (labels, positions, rate, markerset, side="right", *, r#static=None, mass=None, sex=None, hip="harrington", vertical=None, ics=false))]
#[allow(clippy::too_many_arguments)]
pub fn trial_from_markers<'py>(
    py: Python<'py>,
    labels: &Bound<'py, PyAny>,
    positions: &Bound<'py, PyAny>,
    rate: f64,
    markerset: &str,
    side: &str,
    r#static: Option<(Bound<'py, PyAny>, Bound<'py, PyAny>)>,
    mass: Option<f64>,
    sex: Option<&str>,
    hip: &str,
    vertical: Option<&str>,
    ics: bool,
) -> PyResult<(PyTrial, Bound<'py, PyDict>)> {
    let what = "trial_from_markers";
    guard(what, || {
        let motion = trajectories(labels, positions, rate, what)?;
        let st = r#static
            .map(|(l, p)| trajectories(&l, &p, rate, &format!("{what}: static")))
            .transpose()?;
        let set = MarkerSet::named_or_file(markerset).map_err(|e| model_error(what, &e))?;
        let o = options(what, mass, sex, hip, vertical, ics)?;
        let s = self::side(what, side)?;
        let built = errors::detach(py, what, || match &st {
            Some(st) => build_side_with_static(&motion, st, &set, s, &o),
            None => build_side(&motion, &set, s, &o),
        })?
        .map_err(|e| model_error(what, &e))?;
        let rep = report(py, &built)?;
        Ok((PyTrial::wrap(built.trial), rep))
    })
}

/// A C3D argument: a `kid3d.C3d` (its arrays copied back) or a path read here.
pub(crate) fn c3d_arg(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<C3d> {
    if let Ok(c) = obj.cast::<PyC3d>() {
        return c.get().to_rust(py);
    }
    let path = arrays::path(obj, &format!("{what} (a path or a kid3d.C3d)"))?;
    errors::detach(py, what, || kid3d::c3d::read(&path))?.map_err(|e| c3d_err(&e))
}

/// guess_markerset(c3d) -> str
///
/// The bundled marker set whose labels of a side the file (a path or a kid3d.C3d) holds
/// (sets complete on both sides first); of several, the one naming the most points (e.g.
/// "hbm2" over the Plug-in Gait markers Nexus derives from it). ValueError
/// (kid3d.Kid3dError) when none matches, naming the closest set and the labels it lacks.
#[pyfunction]
#[pyo3(name = "guess_markerset")]
pub fn guess_markerset_py(py: Python<'_>, c3d: &Bound<'_, PyAny>) -> PyResult<String> {
    let what = "guess_markerset";
    guard(what, || {
        let c = c3d_arg(py, c3d, what)?;
        let m = MarkerTrajectories::from_c3d(&c).map_err(|e| model_error(what, &e))?;
        guess_markerset(&m)
            .map(|g| g.name)
            .map_err(|e| model_error(what, &e))
    })
}

/// trial_from_c3d(c3d, markerset=None, side="right", *, static=None, mass=None, sex=None,
/// hip="harrington", vertical=None, subject=None, ics=False, marker_diameter=None,
/// forces=False) -> (Trial, dict) | list[(Trial, dict)]
///
/// Builds a side's Trial from a C3D file's markers (c3d: a path or a kid3d.C3d), as
/// trial_from_markers does, with the file's point rate, its vertical (POINT:Y_SCREEN) and
/// its subject parameters (PROCESSING:Bodymass, leg lengths, knee and ankle widths, marker
/// diameter ...; mass/sex given here take precedence). markerset: a bundled name, a TOML
/// file, or None to guess it from the labels. side: "right", "left" (a (Trial, dict) pair)
/// or "both" (a list of two pairs, right first). static: a static trial (path or
/// kid3d.C3d) for calibration. subject: keep only the labels "subject:...". vertical
/// ("+Y" ...) overrides the file's; ics=True when the points are already in the toolbox's
/// ICS. marker_diameter (m) overrides the file's (Plug-in Gait's chord and its Davis hip
/// need one; Vicon's default is 0.014). hip="plug-in-gait" is Davis et al. 1991 with
/// Plug-in Gait's angles, "davis" the paper's.
///
/// forces=True also gives each Trial its segment 0 (the force-plate construction: rP the
/// centre of pressure, rD the plate's centre, u and w the plate's axes) and its ground
/// wrench (Joint(1): the foot's action on the plates at the centre of pressure, the free
/// moment), the plates given to the feet exactly as the gait pipeline (kid3d run) does
/// (contact hysteresis, the foot over the plate, two plates under one foot summed; events
/// from the file, else the plates' and the markers'; both sides are built for it). The
/// Trial is in the toolbox's ICS (Y up), so inverse_dynamics needs no gravity argument.
/// A plate loaded by two feet at once is ambiguous: those frames hold a zero wrench (the
/// inverse dynamics needs a finite one) and the report's "forces" dict flags them, so
/// that their kinetics can be discarded: "flagged" (bool per frame, the foot's load
/// unknown), "lost" (bool per frame: plate load that reached no foot), "contact" (bool per
/// frame), "flagged_frames" and "lost_frames" ((start, end) ranges), "events" ((label,
/// frame, source) used for the stance phases), "plates" (per plate: contacts, frames per
/// owner) and "notes".
#[pyfunction]
#[pyo3(signature = (c3d, markerset=None, side="right", *, r#static=None, mass=None, sex=None, hip="harrington", vertical=None, subject=None, ics=false, marker_diameter=None, forces=false))]
#[allow(clippy::too_many_arguments)]
pub fn trial_from_c3d<'py>(
    py: Python<'py>,
    c3d: &Bound<'py, PyAny>,
    markerset: Option<&str>,
    side: &str,
    r#static: Option<Bound<'py, PyAny>>,
    mass: Option<f64>,
    sex: Option<&str>,
    hip: &str,
    vertical: Option<&str>,
    subject: Option<&str>,
    ics: bool,
    marker_diameter: Option<f64>,
    forces: bool,
) -> PyResult<Py<PyAny>> {
    let what = "trial_from_c3d";
    guard(what, || {
        let sides = Sides::parse(side).ok_or_else(|| {
            errors::value(format!(
                "{what}: side = {side:?}: expected \"right\", \"left\" or \"both\""
            ))
        })?;
        let motion = c3d_arg(py, c3d, what)?;
        let st = r#static
            .map(|s| c3d_arg(py, &s, &format!("{what}: static")))
            .transpose()?;
        let mut opts = options(what, mass, sex, hip, vertical, ics)?;
        self::marker_diameter(what, &mut opts, marker_diameter)?;
        let mut request = C3dRequest {
            markerset: match markerset {
                None => MarkerSetChoice::Guess,
                Some(n) => MarkerSetChoice::Set(Box::new(
                    MarkerSet::named_or_file(n).map_err(|e| model_error(what, &e))?,
                )),
            },
            sides,
            options: opts,
            subject: subject.map(String::from),
            static_trial: None,
        };
        if let Some(st) = &st {
            request = request
                .static_c3d(st)
                .map_err(|e| model_error(&format!("{what}: static"), &e))?;
        }
        let (built, ground) = if forces {
            let (mut built, ground) = errors::detach(py, what, || {
                sides_with_forces(
                    &motion,
                    &request,
                    sides.list(),
                    &kid3d::gait::pipeline::GaitOptions::default(),
                )
            })?
            .map_err(|e| gait_error(what, &e))?;
            let wrenches: Vec<_> = built.iter_mut().map(|b| ground.attach(b)).collect();
            (built, Some((ground, wrenches)))
        } else {
            let built = errors::detach(py, what, || {
                MarkerTrajectories::from_c3d_subject(&motion, request.subject.as_deref())
                    .and_then(|m| build_request(&m, &request))
            })?
            .map_err(|e| model_error(what, &e))?;
            (built, None)
        };
        let mut pairs = Vec::with_capacity(built.len());
        for (k, b) in built.into_iter().enumerate() {
            let rep = report(py, &b)?;
            if let Some((g, w)) = &ground {
                rep.set_item("forces", forces_report(py, g, b.side, &w[k])?)?;
            }
            let t = Bound::new(py, PyTrial::wrap(b.trial))?;
            pairs.push(arrays::tuple(py, vec![t.into_any(), rep.into_any()])?);
        }
        if sides == Sides::Both {
            Ok(pyo3::types::PyList::new(py, pairs)?.into_any().unbind())
        } else {
            Ok(pairs.remove(0).into_any().unbind())
        }
    })
}

/// A `GaitError` with the context `what`.
pub(crate) fn gait_error(what: &str, e: &GaitError) -> PyErr {
    match e {
        GaitError::C3d { source, .. } => c3d_err(source),
        GaitError::Model { source, .. } => model_error(&format!("{what}: {e}"), source),
        _ => errors::err(Kind::Value, format!("{what}: {e}")),
    }
}

/// The sides of `request` built from `c3d`'s markers (`wanted`, right first) and the plates
/// given to the feet as the gait pipeline does it: both sides are built (the other one
/// only tells its stance phases from the markers when the file has no events; its error
/// is then ignored), in the pipeline's order.
pub(crate) fn sides_with_forces(
    c3d: &C3d,
    request: &C3dRequest,
    wanted: &[Side],
    options: &GaitOptions,
) -> Result<(Vec<SideTrial>, GroundForces), GaitError> {
    let side0 = wanted[0];
    let motion = MarkerTrajectories::from_c3d_subject(c3d, request.subject.as_deref()).map_err(
        |source| GaitError::Model {
            side: side0,
            source,
        },
    )?;
    let (set, _) = kid3d::gait::pipeline::marker_set(&request.markerset, &motion)?;
    let mut all = Vec::new();
    for side in [Side::Right, Side::Left] {
        let r = C3dRequest {
            markerset: MarkerSetChoice::Set(Box::new(set.clone())),
            sides: side.into(),
            ..request.clone()
        };
        match build_request(&motion, &r) {
            Ok(mut v) => all.push(v.remove(0)),
            Err(source) if wanted.contains(&side) => {
                return Err(GaitError::Model { side, source });
            }
            Err(_) => {}
        }
    }
    // the pipeline's order: the sides asked for first (the vertical is the first one's)
    all.sort_by_key(|s| !wanted.contains(&s.side));
    let forces = ground_forces(c3d, &motion, &all, &set, options)?;
    all.retain(|s| wanted.contains(&s.side));
    Ok((all, forces))
}

fn mask_ranges(m: &[bool]) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    for (i, &f) in m.iter().enumerate() {
        match out.last_mut() {
            Some(r) if f && r.1 == i => r.1 = i + 1,
            _ if f => out.push((i, i + 1)),
            _ => {}
        }
    }
    out
}

fn ranges_list(r: &[std::ops::Range<usize>]) -> Vec<(usize, usize)> {
    r.iter().map(|r| (r.start, r.end)).collect()
}

/// The `"forces"` entry of `trial_from_c3d(..., forces=True)`'s report.
pub(crate) fn forces_report<'py>(
    py: Python<'py>,
    forces: &GroundForces,
    side: Side,
    wrench: &GroundWrench,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("contact", PyArray1::from_vec(py, wrench.contact.clone()))?;
    d.set_item("flagged", PyArray1::from_vec(py, wrench.flagged.clone()))?;
    d.set_item("lost", PyArray1::from_vec(py, forces.lost_mask.clone()))?;
    d.set_item("flagged_frames", mask_ranges(&wrench.flagged))?;
    d.set_item("lost_frames", ranges_list(&forces.lost))?;
    let events: Vec<(&str, f64, &str)> = forces
        .events_of(side)
        .iter()
        .map(|e| (e.kind.label(), e.frame, e.source.name()))
        .collect();
    d.set_item("events", events)?;
    let plates = pyo3::types::PyList::empty(py);
    for p in &forces.plate_summaries {
        let pd = PyDict::new(py);
        pd.set_item("plate", p.plate)?;
        pd.set_item("negated", p.negated)?;
        pd.set_item("contacts", p.contacts)?;
        pd.set_item("rejected", p.rejected)?;
        pd.set_item("right", p.frames[0])?;
        pd.set_item("left", p.frames[1])?;
        pd.set_item("ambiguous", p.frames[2])?;
        pd.set_item("unassigned", p.frames[3])?;
        pd.set_item("non_finite", p.non_finite)?;
        plates.append(pd)?;
    }
    d.set_item("plates", plates)?;
    d.set_item("notes", &forces.notes)?;
    Ok(d)
}
