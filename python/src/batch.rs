//! The batch of many trials (`kid3d::batch` with the gait job): the local run
//! (`_batch_run`, the GIL released for the whole batch), and the pieces of the Dask helper
//! (`_batch_plan` on the client, `_batch_trial` per task), tables handed over as columns
//! (see `kid3d/_tables.py`, which makes DataFrames, Arrow tables or NumPy dicts of them).

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use kid3d::batch::{
    BatchError, BatchOptions, ColumnData, FailureKind, Plan, PlanOptions, PlannedFile, Silent,
    Tables, TrialFailure, TrialInput, plan, read_csv, run_plan, write_csv,
};
use kid3d::gait::pipeline::GaitOptions;
use kid3d::gait_batch::{GaitJob, GenOptions, Made, generate_trials};
use kid3d::invdyn::Method;
use kid3d::mbo::Chain;
use kid3d::model::c3d::MarkerSetChoice;

use crate::errors::{self, Kind, detach, guard};

fn batch_err(what: &str, e: &BatchError) -> PyErr {
    let kind = match e {
        BatchError::Io { .. } => Kind::Base,
        _ => Kind::Value,
    };
    errors::err(kind, format!("{what}: {e}"))
}

/// The gait job of the settings (`what` names the caller in the errors).
pub(crate) fn job_for(
    what: &str,
    markerset: Option<String>,
    model: &str,
    method: &str,
    fc: Option<f64>,
) -> PyResult<GaitJob> {
    let chain = match model.to_ascii_uppercase().as_str() {
        "NONE" => None,
        "NNN" => Some(Chain::Nnn),
        "SSS" => Some(Chain::Sss),
        "UHS" => Some(Chain::Uhs),
        _ => {
            return Err(errors::value(format!(
                "{what}: model: expected \"none\", \"NNN\", \"SSS\" or \"UHS\", got {model:?}"
            )));
        }
    };
    let method = match method.to_ascii_uppercase().as_str() {
        "VE" => Method::VE,
        "HM" => Method::HM,
        "WQ" => Method::WQ,
        "GC" => Method::GC,
        _ => {
            return Err(errors::value(format!(
                "{what}: method: expected \"VE\", \"HM\", \"WQ\" or \"GC\", got {method:?}"
            )));
        }
    };
    let options = GaitOptions {
        chain,
        method,
        fc,
        ..GaitOptions::default()
    };
    options
        .validate()
        .map_err(|e| errors::value(format!("{what}: {e}")))?;
    Ok(GaitJob {
        markerset: markerset.map_or(MarkerSetChoice::Guess, MarkerSetChoice::Named),
        options,
    })
}

fn array<'py, T: numpy::Element>(py: Python<'py>, v: Vec<T>) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v).into_any()
}

/// One column as `(tag, payload)`: `"f64"`, `"u32"`, `"bool"` arrays; `"f64?"`, `"u64?"`
/// `(values, valid)` array pairs; `"text"` and `"text?"` lists; `"cat"` `(codes, levels)`.
fn column<'py>(py: Python<'py>, c: &ColumnData<'_>) -> PyResult<Bound<'py, PyTuple>> {
    let opt_text = |v: Vec<Option<&str>>| PyList::new(py, v).map(Bound::into_any);
    let (tag, payload): (&str, Bound<'py, PyAny>) = match c {
        ColumnData::Text(v) => ("text", PyList::new(py, v.iter())?.into_any()),
        ColumnData::OptText(v) => ("text?", opt_text(v.iter().map(|s| s.as_deref()).collect())?),
        ColumnData::Status(v) => (
            "text",
            PyList::new(py, v.iter().map(|s| s.name()))?.into_any(),
        ),
        ColumnData::Kind(v) => (
            "text?",
            opt_text(v.iter().map(|k| k.map(FailureKind::name)).collect())?,
        ),
        ColumnData::Category(v) => (
            "cat",
            PyTuple::new(
                py,
                [
                    array(py, v.codes().to_vec()),
                    PyList::new(py, v.levels())?.into_any(),
                ],
            )?
            .into_any(),
        ),
        ColumnData::U32(v) => ("u32", array(py, v.to_vec())),
        ColumnData::OptU64(v) => (
            "u64?",
            PyTuple::new(
                py,
                [
                    array(py, v.iter().map(|x| x.unwrap_or(0)).collect::<Vec<u64>>()),
                    array(py, v.iter().map(Option::is_some).collect::<Vec<bool>>()),
                ],
            )?
            .into_any(),
        ),
        ColumnData::F64(v) => ("f64", array(py, v.to_vec())),
        ColumnData::OptF64(v) => (
            "f64?",
            PyTuple::new(
                py,
                [
                    array(
                        py,
                        v.iter()
                            .map(|x| x.unwrap_or(f64::NAN))
                            .collect::<Vec<f64>>(),
                    ),
                    array(py, v.iter().map(Option::is_some).collect::<Vec<bool>>()),
                ],
            )?
            .into_any(),
        ),
        ColumnData::Bool(v) => ("bool", array(py, v.to_vec())),
    };
    PyTuple::new(py, [tag.into_pyobject(py)?.into_any(), payload])
}

/// Every table as `{name: {column: (tag, payload)}}`.
fn tables<'py>(py: Python<'py>, t: &Tables) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for name in Tables::NAMES {
        let d = PyDict::new(py);
        for (col, data) in t.columns(name).expect("one of the names") {
            d.set_item(col, column(py, &data)?)?;
        }
        out.set_item(name, d)?;
    }
    Ok(out)
}

fn inputs(paths: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<String>> {
    let list: Vec<Bound<'_, PyAny>> = match paths.extract::<PathBuf>() {
        Ok(_) => vec![paths.clone()],
        Err(_) => paths
            .try_iter()
            .map_err(|_| {
                errors::dtype(format!("{what}: paths: expected a path or a list of paths"))
            })?
            .collect::<PyResult<_>>()?,
    };
    list.iter()
        .map(|p| {
            let p = crate::arrays::path(p, &format!("{what}: paths"))?;
            Ok(p.to_string_lossy().into_owned())
        })
        .collect()
}

/// _batch_run(paths, out, jobs, force, manifest, static_frames, markerset, model, method, fc)
///
/// The whole batch (see kid3d.batch): plan, jobs in parallel, tables; with `out`, the
/// previous run's CSV tables there are read (unless `force`) and the new ones written.
#[pyfunction]
#[pyo3(signature = (paths, out, jobs, force, manifest, static_frames, markerset, model, method, fc))]
#[allow(clippy::too_many_arguments)]
pub fn _batch_run<'py>(
    py: Python<'py>,
    paths: &Bound<'py, PyAny>,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    force: bool,
    manifest: Option<PathBuf>,
    static_frames: usize,
    markerset: Option<String>,
    model: &str,
    method: &str,
    fc: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    const WHAT: &str = "batch";
    guard(WHAT, || {
        let inputs = inputs(paths, WHAT)?;
        let job = job_for("batch", markerset, model, method, fc)?;
        let options = BatchOptions {
            jobs,
            force,
            plan: PlanOptions {
                manifest,
                static_max_frames: static_frames,
            },
        };
        let t = detach(py, WHAT, || -> Result<Tables, BatchError> {
            let previous = match (&out, force) {
                (Some(o), false) => read_csv(o)?,
                _ => None,
            };
            let t = kid3d::batch::batch(&inputs, &job, &options, &Silent, previous.as_ref())?;
            if let Some(o) = &out {
                write_csv(&t, o)?;
            }
            Ok(t)
        })?
        .map_err(|e| batch_err(WHAT, &e))?;
        tables(py, &t)
    })
}

/// _batch_plan(paths, manifest, static_frames) -> list[dict]
///
/// The plan of a batch (files, names, static trials, hashes), one dict per file, for
/// _batch_trial.
#[pyfunction]
#[pyo3(signature = (paths, manifest, static_frames))]
pub fn _batch_plan<'py>(
    py: Python<'py>,
    paths: &Bound<'py, PyAny>,
    manifest: Option<PathBuf>,
    static_frames: usize,
) -> PyResult<Bound<'py, PyList>> {
    const WHAT: &str = "dask.batch";
    guard(WHAT, || {
        let inputs = inputs(paths, WHAT)?;
        let options = PlanOptions {
            manifest,
            static_max_frames: static_frames,
        };
        let p = detach(py, WHAT, || plan(&inputs, &options))?.map_err(|e| batch_err(WHAT, &e))?;
        let list = PyList::empty(py);
        for f in &p.files {
            let d = PyDict::new(py);
            d.set_item("path", f.input.path.to_string_lossy().into_owned())?;
            d.set_item(
                "static_path",
                f.input
                    .static_path
                    .as_ref()
                    .map(|s| s.to_string_lossy().into_owned()),
            )?;
            d.set_item("subject", &f.input.subject)?;
            d.set_item("session", &f.input.session)?;
            d.set_item("trial", &f.input.trial)?;
            d.set_item("is_static", f.is_static)?;
            d.set_item("hash", &f.hash)?;
            d.set_item("static_hash", &f.static_hash)?;
            d.set_item("frames", f.frames)?;
            d.set_item("failure_kind", f.failure.as_ref().map(|x| x.kind.name()))?;
            d.set_item("failure", f.failure.as_ref().map(|x| x.message.clone()))?;
            d.set_item("notes", PyList::new(py, &f.notes)?)?;
            list.append(d)?;
        }
        Ok(list)
    })
}

fn planned(entry: &Bound<'_, PyDict>) -> PyResult<PlannedFile> {
    let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
        entry
            .get_item(k)?
            .ok_or_else(|| errors::value(format!("dask.batch: a plan entry without {k:?}")))
    };
    let failure = match get("failure_kind")?.extract::<Option<String>>()? {
        Some(k) => Some(TrialFailure::new(
            FailureKind::from_name(&k)
                .ok_or_else(|| errors::value(format!("dask.batch: unknown failure kind {k:?}")))?,
            get("failure")?.extract::<String>()?,
        )),
        None => None,
    };
    Ok(PlannedFile {
        input: TrialInput {
            path: get("path")?.extract()?,
            static_path: get("static_path")?.extract()?,
            subject: get("subject")?.extract()?,
            session: get("session")?.extract()?,
            trial: get("trial")?.extract()?,
        },
        is_static: get("is_static")?.extract()?,
        hash: get("hash")?.extract()?,
        static_hash: get("static_hash")?.extract()?,
        frames: get("frames")?.extract()?,
        failure,
        notes: get("notes")?.extract()?,
    })
}

/// _batch_trial(entry, markerset, model, method, fc) -> dict
///
/// One file of a plan (a dict of _batch_plan) through the gait job, on the calling thread:
/// its tables (one report row, its cycles' rows), as _batch_run gives them.
#[pyfunction]
#[pyo3(signature = (entry, markerset, model, method, fc))]
pub fn _batch_trial<'py>(
    py: Python<'py>,
    entry: &Bound<'py, PyDict>,
    markerset: Option<String>,
    model: &str,
    method: &str,
    fc: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    const WHAT: &str = "dask.batch";
    guard(WHAT, || {
        let file = planned(entry)?;
        let job = job_for("batch", markerset, model, method, fc)?;
        let options = BatchOptions {
            jobs: Some(1),
            ..BatchOptions::default()
        };
        let plan = Plan { files: vec![file] };
        let t = detach(py, WHAT, || run_plan(&plan, &job, &options, &Silent, None))?
            .map_err(|e| batch_err(WHAT, &e))?;
        tables(py, &t)
    })
}

/// generate_trials(dir, *, trials=10, seed=1, subjects=1, noise=0.0005, gap_every=3,
/// broken_every=0) -> list[tuple[str, str]]
///
/// Writes copies of the embedded synthetic gait trial as C3D files under `dir`
/// (P001/S1/walk0001.c3d …), each with its own marker noise (m), a marker gap in every
/// gap_every-th, every broken_every-th broken; deterministic by seed. Returns
/// (path, "trial" | "gap" | "broken") per file.
#[pyfunction]
#[pyo3(name = "generate_trials", signature = (dir, *, trials=10, seed=1, subjects=1, noise=0.0005, gap_every=3, broken_every=0))]
#[allow(clippy::too_many_arguments)]
pub fn generate_trials_py<'py>(
    py: Python<'py>,
    dir: PathBuf,
    trials: usize,
    seed: u64,
    subjects: usize,
    noise: f64,
    gap_every: usize,
    broken_every: usize,
) -> PyResult<Bound<'py, PyList>> {
    const WHAT: &str = "generate_trials";
    guard(WHAT, || {
        if !(noise.is_finite() && noise >= 0.0) {
            return Err(errors::value(format!(
                "generate_trials: noise = {noise} m, expected a finite value >= 0"
            )));
        }
        let options = GenOptions {
            trials,
            seed,
            subjects,
            noise,
            gap_every,
            broken_every,
        };
        let made = detach(py, WHAT, || {
            generate_trials(&dir, &options).map_err(|e| e.to_string())
        })?
        .map_err(|e| errors::err(Kind::Base, format!("{WHAT}: {e}")))?;
        let list = PyList::empty(py);
        for m in &made {
            let kind = match m {
                Made::Trial(_) => "trial",
                Made::Gap(..) => "gap",
                Made::Broken(_) => "broken",
            };
            list.append((m.path().to_string_lossy().into_owned(), kind))?;
        }
        Ok(list)
    })
}
