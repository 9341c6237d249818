//! `_bench`: the Rust API timed from inside the wheel, for `python/benchmarks/` to print
//! beside the Python figures of the same build (not part of the public API).

use std::sync::Arc;
use std::time::Instant;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use kid3d::Trial;
use kid3d::invdyn::{self, InverseDynamics};
use kid3d::mbo::{Model, Solver};
use kid3d::natcoord::joints::joint_kinematics;

use crate::errors::{self, guard};

/// The best of `repeats` runs of `run`, in seconds.
fn best(repeats: usize, mut run: impl FnMut() -> Result<(), String>) -> Result<f64, String> {
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let start = Instant::now();
        run()?;
        best = best.min(start.elapsed().as_secs_f64());
    }
    Ok(best)
}

/// _bench(what, trial, arg=None, f=100.0, fc=6.0, repeats=5) -> dict
///
/// The Rust API on `trial`, timed inside this binary with the GIL released, best of
/// `repeats`, seconds a call: `what` = "inverse_dynamics" (`arg` the method; keys
/// "allocating", the call a user makes, and "into", reused outputs), "optimise" (`arg` the
/// joint models, default options; key "allocating") or "joint_kinematics" (key
/// "allocating").
#[pyfunction]
#[pyo3(signature = (what, trial, arg=None, f=100.0, fc=Some(6.0), repeats=5))]
#[allow(clippy::too_many_arguments)]
pub fn _bench<'py>(
    py: Python<'py>,
    what: &str,
    trial: &Bound<'py, PyAny>,
    arg: Option<&str>,
    f: f64,
    fc: Option<f64>,
    repeats: usize,
) -> PyResult<Bound<'py, PyDict>> {
    guard("_bench", || {
        let trial = crate::trial::get(trial, "_bench")?;
        let t: Arc<Trial> = trial.get().inner.clone();
        let d = PyDict::new(py);
        let timings: Vec<(&str, f64)> = match what {
            "inverse_dynamics" => {
                let method = match arg.unwrap_or("VE").to_ascii_uppercase().as_str() {
                    "VE" => invdyn::Method::VE,
                    "HM" => invdyn::Method::HM,
                    "WQ" => invdyn::Method::WQ,
                    "GC" => invdyn::Method::GC,
                    m => return Err(errors::value(format!("_bench: method {m:?}"))),
                };
                let o = invdyn::Options::default().with_f(f).with_fc(fc);
                errors::detach(py, "_bench", || {
                    let fresh = best(repeats, || {
                        let r = invdyn::inverse_dynamics(&t, method, &o);
                        std::hint::black_box(r).map(drop).map_err(|e| e.to_string())
                    })?;
                    let mut out = InverseDynamics::default();
                    let into = best(repeats, || {
                        invdyn::inverse_dynamics_into(&t, method, &o, &mut out)
                            .map_err(|e| e.to_string())?;
                        std::hint::black_box(&out);
                        Ok(())
                    })?;
                    Ok::<_, String>(vec![("allocating", fresh), ("into", into)])
                })?
            }
            "optimise" => {
                let chain = match arg.unwrap_or("SSS").to_ascii_uppercase().as_str() {
                    "NNN" => kid3d::mbo::Chain::Nnn,
                    "SSS" => kid3d::mbo::Chain::Sss,
                    "UHS" => kid3d::mbo::Chain::Uhs,
                    "UUS" => kid3d::mbo::Chain::Uus,
                    m => return Err(errors::value(format!("_bench: model {m:?}"))),
                };
                let o = crate::mbo::options(None)?;
                errors::detach(py, "_bench", || {
                    let s = best(repeats, || {
                        let model = Model::toolbox(&t, chain).map_err(|e| e.to_string())?;
                        let solver = Solver::new(&model, o).map_err(|e| e.to_string())?;
                        std::hint::black_box(solver.solve(&t).map_err(|e| e.to_string())?);
                        Ok(())
                    })?;
                    Ok::<_, String>(vec![("allocating", s)])
                })?
            }
            "joint_kinematics" => errors::detach(py, "_bench", || {
                let s = best(repeats, || {
                    std::hint::black_box(joint_kinematics(&t).map_err(|e| e.to_string())?);
                    Ok(())
                })?;
                Ok::<_, String>(vec![("allocating", s)])
            })?,
            _ => {
                return Err(errors::value(format!(
                    "_bench: what: expected \"inverse_dynamics\", \"optimise\" or \
                     \"joint_kinematics\", got {what:?}"
                )));
            }
        }
        .map_err(|e| errors::err(errors::Kind::Base, format!("_bench: {e}")))?;
        for (k, v) in timings {
            d.set_item(k, v)?;
        }
        Ok(d)
    })
}
