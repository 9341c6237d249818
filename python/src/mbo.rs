//! `optimise` (multibody kinematic optimisation).

use numpy::PyArrayDyn;
use numpy::prelude::*;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use kid3d::mbo::{Chain, LinearSolver, MboError, Model, Options, Solver, StoppingRule};

use crate::arrays;
use crate::errors::{self, Kind, guard};
use crate::trial::PyTrial;

/// Maps an `MboError`.
pub fn mbo_error(ctx: &str, e: &MboError) -> PyErr {
    if let MboError::NatCoord(inner) = e {
        return errors::natcoord(ctx, inner);
    }
    let kind = match e {
        MboError::NonFinite { .. } => Kind::NonFinite,
        MboError::DegenerateBasis { .. } => Kind::Degenerate,
        MboError::TooFewMarkers { .. }
        | MboError::MarkerCount { .. }
        | MboError::SegmentCount { .. }
        | MboError::JointCount { .. }
        | MboError::ShapeMismatch { .. }
        | MboError::NoFrames => Kind::Shape,
        MboError::MarkerNeverVisible { .. } => Kind::Degenerate,
        MboError::InvalidParameter { .. } => Kind::Value,
        _ => Kind::Base,
    };
    errors::err(kind, format!("{ctx}: {e}"))
}

/// The outcome of `optimise`, frame by frame (a frame that did not converge keeps its
/// initial Q: see `status`).
#[pyclass(frozen, module = "kid3d._kid3d", name = "Report")]
pub struct PyReport {
    /// The joint models, e.g. "SSS".
    #[pyo3(get)]
    model: String,
    /// Newton iterations as the toolbox reports them: the maximum over frames.
    #[pyo3(get)]
    iterations: usize,
    /// (n,) Newton steps of each frame.
    #[pyo3(get)]
    frame_iterations: Py<PyArrayDyn<i64>>,
    /// (n,) RMS distance between measured and model markers on the returned Q (m).
    #[pyo3(get)]
    marker_rms: Py<PyArrayDyn<f64>>,
    /// (n,) largest |constraint| (joint and rigid-body) on the returned Q.
    #[pyo3(get)]
    constraint_violation: Py<PyArrayDyn<f64>>,
    /// (n,) KKT residual norm at the last iterate.
    #[pyo3(get)]
    kkt_residual: Py<PyArrayDyn<f64>>,
    /// (n,) why each frame stopped: "converged", "max iterations", "singular",
    /// "underdetermined" or "diverged".
    #[pyo3(get)]
    status: Vec<String>,
    /// True when every frame converged.
    #[pyo3(get)]
    converged: bool,
    /// RMS marker distance over every marker of every frame (m).
    #[pyo3(get)]
    overall_marker_rms: f64,
    /// Mean over frames of the sum of squared marker distances (m^2, the toolbox's
    /// Mean_phim on the returned Q).
    #[pyo3(get)]
    mean_marker_sq_sum: f64,
    /// (5,) model segment lengths L = mean |rP - rD| (m); row 0 (force plate) NaN.
    #[pyo3(get)]
    segment_length: Py<PyArrayDyn<f64>>,
    /// (5, 3) model angles [alpha, beta, gamma] in degrees (as the toolbox); row 0 NaN.
    #[pyo3(get)]
    segment_angles: Py<PyArrayDyn<f64>>,
    /// (5, 3, 3) model basis matrices B = Buv of the mean parameters; row 0 NaN.
    #[pyo3(get)]
    segment_basis: Py<PyArrayDyn<f64>>,
    /// Per segment, the model markers' coordinates nM (m, 3) in the basis (u, rP - rD, w)
    /// with origin rP; entry 0 (force plate) empty.
    #[pyo3(get)]
    marker_coordinates: Py<PyTuple>,
    /// (4, 3) per joint, the joint centre in the proximal segment's basis (u, rP - rD, w)
    /// with origin rP (the hip's virtual marker nV; (0, -1, 0) for the proximal rD); NaN for
    /// joint 0 and joints without a point constraint.
    #[pyo3(get)]
    joint_centres: Py<PyArrayDyn<f64>>,
    /// The toolbox's per-iteration display [Mean_phik, Mean_phir, Mean_phim] as an
    /// (iterations, 3) array (with record_history=True), else None.
    #[pyo3(get)]
    toolbox_log: Option<Py<PyArrayDyn<f64>>>,
}

#[pymethods]
impl PyReport {
    /// Indices of the frames that did not converge.
    #[getter]
    fn failed_frames(&self) -> Vec<usize> {
        self.status
            .iter()
            .enumerate()
            .filter(|(_, s)| s.as_str() != "converged")
            .map(|(i, _)| i)
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Report(model={:?}, frames={}, failed={}, iterations={}, marker_rms={:.3e} m)",
            self.model,
            self.status.len(),
            self.failed_frames().len(),
            self.iterations,
            self.overall_marker_rms
        )
    }
}

/// The options of `optimise` from its keyword arguments (the defaults without).
pub fn options(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Options> {
    let mut o = Options::default();
    let Some(kwargs) = kwargs else { return Ok(o) };
    for (k, v) in kwargs.iter() {
        let key: String = k.extract()?;
        let name = format!("optimise: {key}");
        match key.as_str() {
            "tolerance" => o.tolerance = arrays::scalar(&v, &name)?,
            "max_iterations" => {
                let x = arrays::scalar(&v, &name)?;
                if !(x.is_finite() && x >= 1.0 && x.fract() == 0.0 && x <= 1e9) {
                    return Err(errors::value(format!(
                        "{name} = {x}: expected an integer >= 1"
                    )));
                }
                o.max_iterations = x as usize;
            }
            "singular_tolerance" => o.singular_tolerance = arrays::scalar(&v, &name)?,
            "divergence_factor" => o.divergence_factor = arrays::scalar(&v, &name)?,
            "parallel" => o.parallel = arrays::flag(&v, &name)?,
            "warm_start" => o.warm_start = arrays::flag(&v, &name)?,
            "record_history" => o.record_history = arrays::flag(&v, &name)?,
            "stopping" => {
                let s = arrays::string(&v, &name)?;
                o.stopping = match s.to_ascii_lowercase().as_str() {
                    "toolbox" => StoppingRule::Toolbox,
                    "residual" => StoppingRule::Residual,
                    _ => {
                        return Err(errors::value(format!(
                            "{name}: expected \"toolbox\" or \"residual\", got {s:?}"
                        )));
                    }
                };
            }
            "linear_solver" => {
                let s = arrays::string(&v, &name)?;
                o.linear_solver = match s.to_ascii_lowercase().as_str() {
                    "reduced" => LinearSolver::Reduced,
                    "sparse_lu" | "sparse" => LinearSolver::SparseLu,
                    "dense_lu" | "dense" => LinearSolver::DenseLu,
                    _ => {
                        return Err(errors::value(format!(
                            "{name}: expected \"reduced\", \"sparse_lu\" or \"dense_lu\", got {s:?}"
                        )));
                    }
                };
            }
            _ => {
                return Err(errors::value(format!(
                    "optimise: unknown option {key:?} (tolerance, max_iterations, stopping, \
                     linear_solver, parallel, warm_start, singular_tolerance, \
                     divergence_factor, record_history)"
                )));
            }
        }
    }
    o.validate().map_err(|e| mbo_error("optimise", &e))?;
    Ok(o)
}

/// optimise(trial, model, **options) -> (Trial, Report)
///
/// Multibody kinematic optimisation (Multibody_Optimisation_NNN / SSS / UHS / UUS): per
/// frame, the Q of segments 1..4 that best fit the markers under the rigid-body constraints
/// and the joint model "NNN" (no joint constraint), "SSS" (spherical joints), "UHS"
/// (universal ankle, hinge knee, spherical hip) or "UUS" (universal wrist and elbow,
/// spherical shoulder); Newton's method on the KKT system, the model geometry from the mean
/// over frames of the input Q. Options: tolerance (1e-11), max_iterations (20), stopping
/// ("toolbox" or "residual"), linear_solver ("reduced", "sparse_lu", "dense_lu"), parallel
/// (True), warm_start (False), singular_tolerance (1e-12), divergence_factor (1e8),
/// record_history (False). Non-convergence is reported (Report.status), not raised.
#[pyfunction]
#[pyo3(signature = (trial, model, **options))]
pub fn optimise<'py>(
    py: Python<'py>,
    trial: &Bound<'py, PyAny>,
    model: &Bound<'py, PyAny>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyTuple>> {
    const WHAT: &str = "optimise";
    guard(WHAT, || {
        let trial = crate::trial::get(trial, WHAT)?;
        let name = arrays::string(model, "optimise: model")?;
        let chain = match name.to_ascii_uppercase().as_str() {
            "NNN" => Chain::Nnn,
            "SSS" => Chain::Sss,
            "UHS" => Chain::Uhs,
            "UUS" => Chain::Uus,
            _ => {
                return Err(errors::value(format!(
                    "optimise: model: expected \"NNN\", \"SSS\", \"UHS\" or \"UUS\", got {name:?}"
                )));
            }
        };
        let o = self::options(options)?;
        let t = &trial.get().inner;
        let (model, solution) = errors::detach(py, WHAT, || {
            let model = Model::toolbox(t, chain)?;
            let solution = Solver::new(&model, o)?.solve(t)?;
            Ok::<_, MboError>((model, solution))
        })?
        .map_err(|e| mbo_error(WHAT, &e))?;
        let ns = t.segments.len();
        let mut length = vec![f64::NAN; ns];
        let mut angles = vec![f64::NAN; ns * 3];
        let mut basis = vec![f64::NAN; ns * 9];
        let mut markers: Vec<Bound<'py, PyAny>> = (0..ns)
            .map(|_| arrays::from_values(py, &[0, 3], Vec::new()).map(Bound::into_any))
            .collect::<PyResult<_>>()?;
        for sm in model.segments() {
            let k = sm.segment;
            if k >= ns {
                continue;
            }
            length[k] = sm.parameters.length;
            angles[3 * k..3 * k + 3].copy_from_slice(&sm.angles_deg);
            basis[9 * k..9 * k + 9].copy_from_slice(&arrays::matrices_values(&[sm.basis()]));
            markers[k] = arrays::vectors(py, &sm.markers)?.into_any();
        }
        let nj = model.joints().len() + 1;
        let mut centres = vec![f64::NAN; nj * 3];
        for (j, mj) in model.joints().iter().enumerate() {
            if let Some(c) = mj.centre {
                centres[3 * (j + 1)..3 * (j + 2)].copy_from_slice(c.as_slice());
            }
        }
        let r = &solution.report;
        let n = r.frames.len();
        let per_frame = |f: fn(&kid3d::mbo::FrameReport) -> f64| {
            arrays::from_values(py, &[n], r.frames.iter().map(f).collect()).map(Bound::unbind)
        };
        let log = r
            .toolbox_log()
            .map(|log| {
                let k = log.len();
                arrays::from_values(py, &[k, 3], log.into_iter().flatten().collect())
                    .map(Bound::unbind)
            })
            .transpose()?;
        let report = PyReport {
            model: r.model.clone(),
            iterations: r.iterations(),
            frame_iterations: numpy::PyArray1::from_vec(
                py,
                r.frames.iter().map(|f| f.iterations as i64).collect(),
            )
            .to_dyn()
            .clone()
            .unbind(),
            marker_rms: per_frame(|f| f.marker_rms)?,
            constraint_violation: per_frame(|f| f.max_constraint_violation)?,
            kkt_residual: per_frame(|f| f.kkt_residual)?,
            status: r.frames.iter().map(|f| f.termination.to_string()).collect(),
            converged: r.all_converged(),
            overall_marker_rms: r.marker_rms(),
            mean_marker_sq_sum: r.mean_marker_sq_sum(),
            toolbox_log: log,
            segment_length: arrays::from_values(py, &[ns], length)?.unbind(),
            segment_angles: arrays::from_values(py, &[ns, 3], angles)?.unbind(),
            segment_basis: arrays::from_values(py, &[ns, 3, 3], basis)?.unbind(),
            marker_coordinates: PyTuple::new(py, markers)?.unbind(),
            joint_centres: arrays::from_values(py, &[nj, 3], centres)?.unbind(),
        };
        let out_trial = Bound::new(py, PyTrial::wrap(solution.trial))?;
        let out_report = Bound::new(py, report)?;
        arrays::tuple(py, vec![out_trial.into_any(), out_report.into_any()])
    })
}
