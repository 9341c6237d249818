//! Gait cycles of a C3D trial and their time normalisation, the plates given to the feet,
//! and the whole gait pipeline on one trial (`kid3d::gait`).

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use kid3d::gait::cycles::cycles;
use kid3d::gait::events::{EventSource, file_events};
use kid3d::gait::normalise::normalise;
use kid3d::gait::pipeline::GaitOptions;
use kid3d::model::Side;
use kid3d::model::c3d::{C3dRequest, MarkerSetChoice};

use crate::arrays::{self, input};
use crate::c3d::c3d_err;
use crate::errors::{self, guard};
use crate::model::{c3d_arg, gait_error, model_error, sides_with_forces};

/// `"file"`, `"plates"`, `"markers"`, or the sources joined by `+` (in that order).
fn source_names(sources: impl Iterator<Item = EventSource>) -> String {
    let mut seen = [false; 3];
    for s in sources {
        seen[match s {
            EventSource::File => 0,
            EventSource::Plates => 1,
            EventSource::Markers => 2,
        }] = true;
    }
    let names: Vec<&str> = ["file", "plates", "markers"]
        .iter()
        .zip(seen)
        .filter(|(_, s)| *s)
        .map(|(n, _)| *n)
        .collect();
    names.join("+")
}

/// gait_cycles(c3d, side, *, markerset=None, subject=None, mass=None, source=False) ->
/// list[tuple[float, float, float]] | tuple[list[tuple[float, float, float]], str]
///
/// The gait cycles of `side` ("right" or "left"): one (start, foot_off, end) a cycle,
/// 0-based (fractional) frame indices from one foot strike to the next of the same foot,
/// cycles of implausible duration (0.4 to 3 s) or without one foot off left out. `c3d` is
/// a path or a kid3d.C3d. The events are the file's EVENT group's foot strikes and foot
/// offs; without any for that side, as the gait pipeline finds them: where the foot's load
/// on the force plates starts and ends, completed by the markers' (Zeni et al. 2008: heel
/// and toe against the pelvis) where the plates tell none (markerset: a bundled name or a
/// TOML file, guessed from the labels when None; subject, mass: as trial_from_c3d).
/// source=True returns (cycles, source), source naming where the events of the cycles
/// come from: "file", "plates", "markers" or "plates+markers". ValueError when no event of
/// that side is found (naming the side).
#[pyfunction]
#[pyo3(signature = (c3d, side, *, markerset=None, subject=None, mass=None, source=false))]
pub fn gait_cycles(
    py: Python<'_>,
    c3d: &Bound<'_, PyAny>,
    side: &str,
    markerset: Option<&str>,
    subject: Option<&str>,
    mass: Option<f64>,
    source: bool,
) -> PyResult<Py<PyAny>> {
    let what = "gait_cycles";
    guard(what, || {
        let side = match side.trim().to_ascii_lowercase().as_str() {
            "right" | "r" => Side::Right,
            "left" | "l" => Side::Left,
            _ => {
                return Err(errors::value(format!(
                    "{what}: side = {side:?}: expected \"right\" or \"left\""
                )));
            }
        };
        let c = c3d_arg(py, c3d, what)?;
        let o = GaitOptions::default();
        let (events, _) = file_events(&c);
        let events: Vec<_> = events.into_iter().filter(|e| e.side == side).collect();
        let events = if events.is_empty() {
            let request = C3dRequest {
                markerset: markerset.map_or(MarkerSetChoice::Guess, |n| {
                    MarkerSetChoice::Named(n.to_string())
                }),
                subject: subject.map(String::from),
                options: kid3d::model::Options {
                    body_mass: mass,
                    ..kid3d::model::Options::default()
                },
                ..C3dRequest::default()
            };
            let (_, forces) =
                errors::detach(py, what, || sides_with_forces(&c, &request, &[side], &o))?
                    .map_err(|e| gait_error(what, &e))?;
            forces.events_of(side)
        } else {
            events
        };
        if events.is_empty() {
            return Err(errors::value(format!(
                "{what}: no foot strike or foot off of the {side} side, from the file's events, the plates or the markers"
            )));
        }
        let (found, _) = cycles(&events, side, c.point_rate, o.cycle_durations);
        let list: Vec<(f64, f64, f64)> =
            found.iter().map(|c| (c.start, c.foot_off, c.end)).collect();
        if source {
            let name = source_names(events.iter().map(|e| e.source));
            Ok((list, name).into_pyobject(py)?.into_any().unbind())
        } else {
            Ok(list.into_pyobject(py)?.into_any().unbind())
        }
    })
}

/// normalise_cycles(values, cycles, points=101) -> numpy.ndarray
///
/// Each cycle of `values` (frames first, any trailing shape) resampled by linear
/// interpolation to `points` points from its start to its end (0 to 100 %): an array
/// (n_cycles, points, ...). `cycles` holds (start, end) or (start, foot_off, end) frame
/// indices, as gait_cycles gives them. NaN frames give NaN where they are used. ValueError
/// naming the cycle when it lies outside the frames or is empty.
#[pyfunction]
#[pyo3(signature = (values, cycles, points=101))]
pub fn normalise_cycles<'py>(
    py: Python<'py>,
    values: &Bound<'py, PyAny>,
    cycles: Vec<Vec<f64>>,
    points: usize,
) -> PyResult<Bound<'py, numpy::PyArrayDyn<f64>>> {
    let what = "normalise_cycles";
    guard(what, || {
        let v = input(values, &format!("{what}: values"))?;
        let shape = v.shape().to_vec();
        let Some((&n, rest)) = shape.split_first() else {
            return Err(errors::value(format!(
                "{what}: values must have a frame axis"
            )));
        };
        let width: usize = rest.iter().product();
        let data = v.data();
        let mut spans = Vec::with_capacity(cycles.len());
        for (k, c) in cycles.iter().enumerate() {
            let (start, end) = match c.as_slice() {
                [a, b] | [a, _, b] => (*a, *b),
                _ => {
                    return Err(errors::value(format!(
                        "{what}: cycle {k} has {} values; expected (start, end) or (start, foot_off, end)",
                        c.len()
                    )));
                }
            };
            spans.push((start, end));
        }
        let mut out = Vec::with_capacity(cycles.len() * points * width);
        for (k, &(start, end)) in spans.iter().enumerate() {
            let mut block = vec![0.0; points * width];
            for col in 0..width {
                let series: Vec<f64> = (0..n).map(|i| data[i * width + col]).collect();
                let y = normalise(&series, start, end, points)
                    .map_err(|e| errors::value(format!("{what}: cycle {k}: {e}")))?;
                for (p, yv) in y.into_iter().enumerate() {
                    block[p * width + col] = yv;
                }
            }
            out.extend(block);
        }
        let mut out_shape = vec![cycles.len(), points];
        out_shape.extend_from_slice(rest);
        arrays::from_values(py, &out_shape, out)
    })
}

fn bools<'py>(py: Python<'py>, v: &[bool]) -> Bound<'py, PyArray1<bool>> {
    PyArray1::from_vec(py, v.to_vec())
}

/// `(n, 3, 3)`: frames, joints (ankle, knee, hip), components.
fn per_joint<'py>(
    py: Python<'py>,
    v: &[Vec<nalgebra::Vector3<f64>>; 3],
) -> PyResult<Bound<'py, numpy::PyArrayDyn<f64>>> {
    let n = v[0].len();
    let mut out = Vec::with_capacity(n * 9);
    for i in 0..n {
        for j in v {
            out.extend_from_slice(j[i].as_slice());
        }
    }
    arrays::from_values(py, &[n, 3, 3], out)
}

/// analyse_gait(c3d, *, markerset=None, side="both", static=None, mass=None,
/// subject=None, model="SSS", method="GC", fc=6.0, results_c3d=None) -> dict
///
/// The whole gait pipeline on one C3D trial, as `kid3d run TRIAL.c3d` runs it (the plates
/// given to the feet, events and cycles, the multibody optimisation `model` ("none",
/// "NNN", "SSS", "UHS"), joint kinematics, inverse dynamics by `method` filtered at `fc`
/// Hz, joint power), the GIL released. c3d and static: paths or kid3d.C3d; markerset: a
/// bundled name or a TOML file (guessed when None); mass (kg) overrides the file's.
/// results_c3d: a path where a copy of the file with the results as point channels
/// (labels ending in "_kid3d", in the groups and units lab software uses) is written.
///
/// Returns {"sides": {"right": {...}, "left": {...}}, "notes": [...], "failed_sides":
/// [(side, why)], "body_mass": kg, "rate": Hz}; per side, frames first, model frame (ICS):
/// "Q0" (n, 12) segment 0, "grf_force" and "grf_moment" (n, 3) Joint(1), "angles" (rad),
/// "moments" (N m), "forces" (N): (n, 3, 3) per joint (ankle, knee, hip) on the JCS axes;
/// "power" (n, 3) (W); "kinematics_valid", "kinetics_valid", "contact", "flagged" (bool
/// per frame; the kinetics are NaN where not valid); "cycles" [(start, foot_off, end)];
/// "kept" [(kinematics, kinetics)] per cycle; "left_out" [str]. ValueError (or the
/// model's, the reader's error) when no side can be analysed.
#[pyfunction]
#[pyo3(signature = (c3d, *, markerset=None, side="both", r#static=None, mass=None, subject=None, model="SSS", method="GC", fc=Some(6.0), results_c3d=None))]
#[allow(clippy::too_many_arguments)]
pub fn analyse_gait<'py>(
    py: Python<'py>,
    c3d: &Bound<'py, PyAny>,
    markerset: Option<String>,
    side: &str,
    r#static: Option<Bound<'py, PyAny>>,
    mass: Option<f64>,
    subject: Option<String>,
    model: &str,
    method: &str,
    fc: Option<f64>,
    results_c3d: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let what = "analyse_gait";
    guard(what, || {
        let sides = kid3d::model::c3d::Sides::parse(side).ok_or_else(|| {
            errors::value(format!(
                "{what}: side = {side:?}: expected \"right\", \"left\" or \"both\""
            ))
        })?;
        let job = crate::batch::job_for(what, markerset, model, method, fc)?;
        let c = c3d_arg(py, c3d, what)?;
        let mut request = kid3d::gait::pipeline::GaitRequest {
            model: C3dRequest {
                markerset: job.markerset,
                sides,
                subject,
                options: kid3d::model::Options {
                    body_mass: mass,
                    ..kid3d::model::Options::default()
                },
                static_trial: None,
            },
            options: job.options,
        };
        if let Some(st) = r#static {
            let st = c3d_arg(py, &st, &format!("{what}: static"))?;
            request.model = request
                .model
                .static_c3d(&st)
                .map_err(|e| model_error(&format!("{what}: static"), &e))?;
        }
        let out_path = results_c3d
            .map(|p| arrays::path(&p, &format!("{what}: results_c3d")))
            .transpose()?;
        let r = errors::detach(py, what, || {
            kid3d::gait::pipeline::analyse_c3d(&c, &request, &kid3d::gait::pipeline::Silent)
        })?
        .map_err(|e| gait_error(what, &e))?;
        if let Some(path) = &out_path {
            let (out, _) =
                kid3d::gait::output::results_c3d(&c, &r).map_err(|e| gait_error(what, &e))?;
            errors::detach(py, what, || kid3d::c3d::write(&out, path))?.map_err(|e| c3d_err(&e))?;
        }
        let d = PyDict::new(py);
        let per_side = PyDict::new(py);
        for s in &r.sides {
            let sd = PyDict::new(py);
            let t = &s.trial;
            let n = t.n_frames();
            let q0: Vec<f64> = t.segments[0].q.iter().flat_map(|q| q.to_array()).collect();
            sd.set_item("Q0", arrays::from_values(py, &[n, 12], q0)?)?;
            sd.set_item("grf_force", arrays::vectors(py, &t.grf_force)?)?;
            sd.set_item("grf_moment", arrays::vectors(py, &t.grf_moment)?)?;
            sd.set_item("angles", per_joint(py, &s.angles)?)?;
            sd.set_item("moments", per_joint(py, &s.moments)?)?;
            sd.set_item("forces", per_joint(py, &s.forces)?)?;
            let mut p = Vec::with_capacity(n * 3);
            for i in 0..n {
                p.extend(s.power.iter().map(|j| j[i]));
            }
            sd.set_item("power", arrays::from_values(py, &[n, 3], p)?)?;
            sd.set_item("kinematics_valid", bools(py, &s.kinematics_valid))?;
            sd.set_item("kinetics_valid", bools(py, &s.kinetics_valid))?;
            sd.set_item("contact", bools(py, &s.ground.contact))?;
            sd.set_item("flagged", bools(py, &s.ground.flagged))?;
            let cyc: Vec<(f64, f64, f64)> = s
                .cycles
                .iter()
                .map(|c| (c.start, c.foot_off, c.end))
                .collect();
            sd.set_item("cycles", cyc)?;
            sd.set_item("kept", s.kept.clone())?;
            let left: Vec<String> = s.left_out.iter().map(ToString::to_string).collect();
            sd.set_item("left_out", left)?;
            per_side.set_item(s.side.name(), sd)?;
        }
        d.set_item("sides", per_side)?;
        d.set_item("notes", &r.summary.notes)?;
        let failed: Vec<(&str, String)> = r
            .summary
            .failed_sides
            .iter()
            .map(|(s, w)| (s.name(), w.clone()))
            .collect();
        d.set_item("failed_sides", failed)?;
        d.set_item("body_mass", r.summary.body_mass)?;
        d.set_item("rate", r.summary.rate)?;
        Ok(d)
    })
}
