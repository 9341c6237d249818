//! `markersets` and `trial_from_markers`: segments built from labelled markers
//! (`kid3d::model`).

use nalgebra::Vector3;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use kid3d::model::centres::HipRegression;
use kid3d::model::{
    HipMethod, LabAxis, MarkerSet, MarkerTrajectories, ModelError, Options, Orientation, Sex, Side,
    SideTrial, build_side, build_side_with_static,
};

use crate::arrays::{self, input};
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
        errors::value(format!(
            "{what}: hip = {hip:?}: expected one of harrington, harrington-ll, bell, hara, davis, dumas"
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
