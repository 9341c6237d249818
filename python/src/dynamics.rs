//! `inverse_dynamics`.

use std::sync::Arc;

use nalgebra::{Matrix3x4, Matrix4, SMatrix, SVector, Vector3};
use numpy::PyArrayDyn;
use numpy::prelude::*;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple};

use kid3d::Trial;
use kid3d::invdyn::{self, Expression, GcSolver, InvDynError, Method, Options, hm};
use kid3d::natcoord::NaturalCoordinates;
use kid3d::rigid::Compat;
use kid3d_simd::memory;

use crate::arrays::{self, input};
use crate::errors::{self, Kind, guard};
use crate::kinematics::compat;

/// Maps an `InvDynError`.
pub fn invdyn_error(ctx: &str, e: &InvDynError) -> PyErr {
    let kind = match e {
        InvDynError::InvalidOption { .. }
        | InvDynError::MissingInertia { .. }
        | InvDynError::InvalidMass { .. }
        | InvDynError::InvalidInertia { .. } => Kind::Value,
        InvDynError::TooFewFrames { .. }
        | InvDynError::SegmentCount { .. }
        | InvDynError::FrameCount { .. } => Kind::Shape,
        // natcoord's check of a segment's Q: its own class
        InvDynError::Coordinates { source } => errors::natcoord_kind(source),
        InvDynError::NonFinite { .. }
        | InvDynError::NonFiniteWrench { .. }
        | InvDynError::NonFiniteResult { .. } => Kind::NonFinite,
        InvDynError::DegenerateBasis { .. }
        | InvDynError::DegenerateJcs { .. }
        | InvDynError::Singular { .. } => Kind::Degenerate,
        _ => Kind::Base,
    };
    errors::err(kind, format!("{ctx}: {e}"))
}

fn method(obj: &Bound<'_, PyAny>) -> PyResult<Method> {
    let s = arrays::string(obj, "inverse_dynamics: method")?;
    match s.to_ascii_uppercase().as_str() {
        "VE" => Ok(Method::VE),
        "HM" => Ok(Method::HM),
        "WQ" => Ok(Method::WQ),
        "GC" => Ok(Method::GC),
        _ => Err(errors::value(format!(
            "inverse_dynamics: method: expected \"VE\", \"HM\", \"WQ\" or \"GC\", got {s:?}"
        ))),
    }
}

fn expression(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Expression> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Expression::JcsNonOrthogonal);
    };
    let s = arrays::string(obj, "InverseDynamics.express: expression")?;
    match s.to_ascii_lowercase().as_str() {
        "jcs" | "jcs_nonorthogonal" | "jcs_non_orthogonal" => Ok(Expression::JcsNonOrthogonal),
        "jcs_orthogonal" => Ok(Expression::JcsOrthogonal),
        "proximal" | "proximal_scs" => Ok(Expression::ProximalScs),
        "distal" | "distal_scs" => Ok(Expression::DistalScs),
        _ => Err(errors::value(format!(
            "InverseDynamics.express: expression: expected \"jcs\", \"jcs_orthogonal\", \
             \"proximal\" or \"distal\", got {s:?}"
        ))),
    }
}

/// Stacks per-entry series into `(k, n, R, C)` values, NaN where a series is empty; `None`
/// when every series is empty.
fn stack<const R: usize, const C: usize>(
    py: Python<'_>,
    series: &[&[SMatrix<f64, R, C>]],
    n: usize,
    matrix: bool,
) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
    if series.iter().all(|s| s.is_empty()) {
        return Ok(None);
    }
    let mut values = Vec::with_capacity(series.len() * n * R * C);
    for s in series {
        if s.len() == n {
            if matrix {
                values.extend(arrays::matrices_values(s));
            } else {
                values.extend(s.iter().flat_map(|m| m.iter().copied()));
            }
        } else {
            values.extend(std::iter::repeat_n(f64::NAN, n * R * C));
        }
    }
    let shape: Vec<usize> = if matrix {
        vec![series.len(), n, R, C]
    } else {
        vec![series.len(), n, R * C]
    };
    Ok(Some(arrays::from_values(py, &shape, values)?.unbind()))
}

/// An attribute produced on first access, then kept.
type Lazy = PyOnceLock<Option<Py<PyArrayDyn<f64>>>>;

/// The result of `inverse_dynamics`. Joint rows: 0 = the ground wrench as given (at the
/// centre of pressure), 1 = ankle / wrist, 2 = knee / elbow, 3 = hip / shoulder (action of
/// the proximal segment on the distal one at the distal segment's rP, ICS). Segment rows:
/// 0 = force plate / wheel ... 4 = pelvis / thorax; NaN where a quantity is not computed
/// for that segment, None when it is not computed by the method at all.
///
/// The joint forces and moments (ICS and JCS) are NumPy arrays made when the result is;
/// every other series is converted from the Rust result on first access and kept (a
/// result costs what is read of it).
#[pyclass(frozen, module = "kid3d._kid3d", name = "InverseDynamics")]
pub struct PyInverseDynamics {
    result: invdyn::InverseDynamics,
    trial: Arc<Trial>,
    compat: Compat,
    /// (4, n, 3) joint forces (N, ICS).
    #[pyo3(get)]
    force: Py<PyArrayDyn<f64>>,
    /// (4, n, 3) joint moments (N m, ICS).
    #[pyo3(get)]
    moment: Py<PyArrayDyn<f64>>,
    /// (4, n, 3) joint forces on the JCS axes (non-orthogonal projection); row 0 NaN.
    #[pyo3(get)]
    force_jcs: Py<PyArrayDyn<f64>>,
    /// (4, n, 3) joint moments on the JCS axes; row 0 NaN.
    #[pyo3(get)]
    moment_jcs: Py<PyArrayDyn<f64>>,
    omega: Lazy,
    alpha: Lazy,
    v: Lazy,
    a: Lazy,
    r: Lazy,
    rp: Lazy,
    euler: Lazy,
    quaternions: Lazy,
    w: Lazy,
    h: Lazy,
    phi: Lazy,
    js: Lazy,
    qdd: Lazy,
}

/// `(k, n, dims...)` values from one series per entry, each frame written by `frame`
/// (`width` values, C order) straight into the memory handed to NumPy, the GIL released;
/// NaN where a series has not `n` frames; `None` when every series is empty.
fn lazy_stack<T: Sync>(
    py: Python<'_>,
    what: &str,
    series: &[&[T]],
    n: usize,
    dims: &[usize],
    frame: impl Fn(&T, &mut Vec<f64>) + Sync,
) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
    if series.iter().all(|s| s.is_empty()) {
        return Ok(None);
    }
    let width: usize = dims.iter().product();
    let values = errors::detach(py, what, || {
        let mut values: Vec<f64> = memory::with_frames(series.len() * n * width);
        for s in series {
            if s.len() == n {
                s.iter().for_each(|x| frame(x, &mut values));
            } else {
                values.resize(values.len() + n * width, f64::NAN);
            }
        }
        values
    })?;
    let mut shape = vec![series.len(), n];
    shape.extend_from_slice(dims);
    Ok(Some(arrays::from_values(py, &shape, values)?.unbind()))
}

/// Appends a matrix in C order (row by row).
fn push_rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>, out: &mut Vec<f64>) {
    out.extend_from_slice(m.transpose().as_slice());
}

/// `(k, n, R)` values from one series of column vectors per entry, as [`lazy_stack`] makes
/// them but one copy of memory per series (a vector's memory is its `R` values in order).
fn vector_stack<const R: usize>(
    py: Python<'_>,
    what: &str,
    series: &[&[SVector<f64, R>]],
    n: usize,
) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
    if series.iter().all(|s| s.is_empty()) {
        return Ok(None);
    }
    let values = errors::detach(py, what, || {
        let mut values: Vec<f64> = memory::with_frames(series.len() * n * R);
        for s in series {
            if s.len() == n {
                values.extend_from_slice(bytemuck::cast_slice(s));
            } else {
                values.resize(values.len() + n * R, f64::NAN);
            }
        }
        values
    })?;
    Ok(Some(
        arrays::from_values(py, &[series.len(), n, R], values)?.unbind(),
    ))
}

/// `(k, n, 3)` joint series, NaN where a joint's series has not `n` frames (the JCS
/// components of row 0).
fn joint_series(
    py: Python<'_>,
    joints: &[&[Vector3<f64>]],
    n: usize,
) -> PyResult<Py<PyArrayDyn<f64>>> {
    match vector_stack(py, "inverse_dynamics", joints, n)? {
        Some(a) => Ok(a),
        None => Ok(arrays::from_values(
            py,
            &[joints.len(), n, 3],
            vec![f64::NAN; joints.len() * n * 3],
        )?
        .unbind()),
    }
}

impl PyInverseDynamics {
    /// The result of `inverse_dynamics` for Python: the joint series made now, the others
    /// on first access.
    fn new(
        py: Python<'_>,
        result: invdyn::InverseDynamics,
        trial: Arc<Trial>,
        compat: Compat,
    ) -> PyResult<Self> {
        let n = trial.n_frames();
        let series = |get: fn(&invdyn::JointWrench) -> &[Vector3<f64>]| {
            let v: Vec<&[Vector3<f64>]> = result.joints.iter().map(get).collect();
            joint_series(py, &v, n)
        };
        Ok(PyInverseDynamics {
            force: series(|j| &j.force)?,
            moment: series(|j| &j.moment)?,
            force_jcs: series(|j| &j.force_jcs)?,
            moment_jcs: series(|j| &j.moment_jcs)?,
            omega: Lazy::new(),
            alpha: Lazy::new(),
            v: Lazy::new(),
            a: Lazy::new(),
            r: Lazy::new(),
            rp: Lazy::new(),
            euler: Lazy::new(),
            quaternions: Lazy::new(),
            w: Lazy::new(),
            h: Lazy::new(),
            phi: Lazy::new(),
            js: Lazy::new(),
            qdd: Lazy::new(),
            result,
            trial,
            compat,
        })
    }

    /// The cached attribute `cell`, made by `make` on first access.
    fn cached(
        py: Python<'_>,
        cell: &Lazy,
        make: impl FnOnce() -> PyResult<Option<Py<PyArrayDyn<f64>>>>,
    ) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        Ok(cell
            .get_or_try_init(py, make)?
            .as_ref()
            .map(|a| a.clone_ref(py)))
    }

    fn n(&self) -> usize {
        self.trial.n_frames()
    }

    /// A `(5, n, 3)` segment series.
    fn segment_vectors(
        &self,
        py: Python<'_>,
        cell: &Lazy,
        get: fn(&invdyn::SegmentKinematics) -> &[Vector3<f64>],
    ) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        Self::cached(py, cell, || {
            let v: Vec<&[Vector3<f64>]> = self.result.segments.iter().map(get).collect();
            vector_stack(py, "InverseDynamics", &v, self.n())
        })
    }

    /// A `(5, n, 4, 4)` HM series (W, H) from the top three rows (the last row zero).
    fn homogeneous(
        &self,
        py: Python<'_>,
        cell: &Lazy,
        get: fn(&invdyn::SegmentKinematics) -> Option<&[Matrix3x4<f64>]>,
    ) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        Self::cached(py, cell, || {
            let v: Vec<&[Matrix3x4<f64>]> = self
                .result
                .segments
                .iter()
                .map(|s| get(s).unwrap_or_default())
                .collect();
            lazy_stack(py, "InverseDynamics", &v, self.n(), &[4, 4], |m, out| {
                push_rows(m, out);
                out.extend_from_slice(&[0.0; 4]);
            })
        })
    }
}

#[pymethods]
impl PyInverseDynamics {
    /// (5, n, 3) segment angular velocities (rad/s), filtered; None for GC.
    #[getter]
    fn omega(&self, py: Python<'_>) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        self.segment_vectors(py, &self.omega, |s| s.omega().unwrap_or_default())
    }

    /// (5, n, 3) segment angular accelerations (rad/s^2).
    #[getter]
    fn alpha(&self, py: Python<'_>) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        self.segment_vectors(py, &self.alpha, |s| s.alpha().unwrap_or_default())
    }

    /// (5, n, 3) velocities of the centres of mass (m/s); None for GC.
    #[getter]
    fn v(&self, py: Python<'_>) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        self.segment_vectors(py, &self.v, |s| s.v().unwrap_or_default())
    }

    /// (5, n, 3) accelerations of the centres of mass (m/s^2).
    #[getter]
    fn a(&self, py: Python<'_>) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        self.segment_vectors(py, &self.a, |s| s.a().unwrap_or_default())
    }

    /// (5, n, 3) proximal endpoints rP (m).
    #[getter(rP)]
    fn rp(&self, py: Python<'_>) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        self.segment_vectors(py, &self.rp, |s| s.rp())
    }

    /// (5, n, 3, 3) rotations R of the segments' Tuv frames.
    #[getter(R)]
    fn r(&self, py: Python<'_>) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        Self::cached(py, &self.r, || {
            let v: Vec<_> = self
                .result
                .segments
                .iter()
                .map(|s| s.r().unwrap_or_default())
                .collect();
            lazy_stack(py, "InverseDynamics.R", &v, self.n(), &[3, 3], push_rows)
        })
    }

    /// VE: (5, n, 3, 3) fixed-ZYX Euler angles (row 0) and their first and second
    /// derivatives (rows 1, 2), as the toolbox's Segment.Euler; None otherwise.
    #[getter]
    fn euler(&self, py: Python<'_>) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        Self::cached(py, &self.euler, || {
            let v: Vec<_> = self
                .result
                .segments
                .iter()
                .map(|s| s.euler().unwrap_or_default())
                .collect();
            lazy_stack(
                py,
                "InverseDynamics.euler",
                &v,
                self.n(),
                &[3, 3],
                push_rows,
            )
        })
    }

    /// WQ: (5, n, 4) quaternions used; None otherwise.
    #[getter]
    fn quaternions(&self, py: Python<'_>) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        Self::cached(py, &self.quaternions, || {
            let v: Vec<_> = self
                .result
                .segments
                .iter()
                .map(|s| s.q().unwrap_or_default())
                .collect();
            vector_stack(py, "InverseDynamics.quaternions", &v, self.n())
        })
    }

    /// HM: (5, n, 4, 4) homogeneous velocity matrices W, filtered; None otherwise.
    #[getter(W)]
    fn w(&self, py: Python<'_>) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        self.homogeneous(py, &self.w, invdyn::SegmentKinematics::w)
    }

    /// HM: (5, n, 4, 4) homogeneous acceleration matrices H, filtered; None otherwise.
    #[getter(H)]
    fn h(&self, py: Python<'_>) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        self.homogeneous(py, &self.h, invdyn::SegmentKinematics::h)
    }

    /// HM: (4, n, 4, 4) wrench matrices Phi at the ICS origin (Joint(i).phi, from the wrench
    /// at the distal segment's rP, the centre of pressure for joint 0); None otherwise.
    #[getter]
    fn phi(&self, py: Python<'_>) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        Self::cached(py, &self.phi, || {
            if self.result.method != Method::HM {
                return Ok(None);
            }
            let (joints, segs, n) = (&self.result.joints, &self.result.segments, self.n());
            let phi = errors::detach(py, "InverseDynamics.phi", || {
                joints
                    .iter()
                    .enumerate()
                    .map(|(k, j)| {
                        let rp = segs[k].rp();
                        (0..n.min(rp.len()).min(j.force.len()))
                            .map(|f| hm::wrench_matrix(&j.force[f], &j.moment[f], &rp[f]))
                            .collect::<Vec<Matrix4<f64>>>()
                    })
                    .collect::<Vec<_>>()
            })?;
            let refs: Vec<&[Matrix4<f64>]> = phi.iter().map(|x| x.as_slice()).collect();
            lazy_stack(py, "InverseDynamics.phi", &refs, n, &[4, 4], push_rows)
        })
    }

    /// HM: (5, 4, 4) pseudo-inertia matrices about rP in the SCS (NaN for the force plate);
    /// None otherwise.
    #[getter(Js)]
    fn js(&self, py: Python<'_>) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        Self::cached(py, &self.js, || {
            if self.result.method != Method::HM {
                return Ok(None);
            }
            let js: Vec<Vec<Matrix4<f64>>> = self
                .trial
                .segments
                .iter()
                .map(|s| {
                    s.inertial
                        .as_ref()
                        .map(|p| vec![hm::pseudo_inertia(p, self.compat)])
                        .unwrap_or_default()
                })
                .collect();
            let refs: Vec<&[Matrix4<f64>]> = js.iter().map(|x| x.as_slice()).collect();
            lazy_stack(py, "InverseDynamics.Js", &refs, 1, &[4, 4], push_rows)?
                .map(|a| {
                    a.bind(py)
                        .reshape([js.len(), 4, 4])
                        .map(|r| r.to_dyn().clone().unbind())
                })
                .transpose()
        })
    }

    /// GC: (5, n, 12) second derivatives of Q, filtered; None otherwise.
    #[getter]
    fn qdd(&self, py: Python<'_>) -> PyResult<Option<Py<PyArrayDyn<f64>>>> {
        Self::cached(py, &self.qdd, || {
            let v: Vec<&[NaturalCoordinates]> = self
                .result
                .segments
                .iter()
                .map(|s| s.qdd().unwrap_or_default())
                .collect();
            lazy_stack(py, "InverseDynamics.qdd", &v, self.n(), &[12], |q, out| {
                out.extend_from_slice(&q.to_array())
            })
        })
    }

    /// The method used ("VE", "HM", "WQ" or "GC").
    #[getter]
    fn method(&self) -> &'static str {
        self.result.method.name()
    }

    /// express(joint, expression="jcs") -> (force, moment), each (n, 3)
    ///
    /// The force and moment of joint 1..3 expressed as in Main_Question_4: "jcs" (the
    /// non-orthogonal JCS components, as force_jcs), "jcs_orthogonal" (dot products with the
    /// JCS axes), "proximal" / "distal" (components in the proximal / distal segment's Tuv
    /// frame, reordered [Z, Y, X] at the ankle and [Z, X, Y] elsewhere).
    #[pyo3(signature = (joint, expression=None))]
    fn express<'py>(
        &self,
        py: Python<'py>,
        joint: &Bound<'py, PyAny>,
        expression: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        guard("InverseDynamics.express", || {
            let j: i64 = joint.extract().map_err(|_| {
                errors::dtype("InverseDynamics.express: joint: expected an integer 1, 2 or 3")
            })?;
            if !(1..=3).contains(&j) {
                return Err(errors::value(format!(
                    "InverseDynamics.express: joint = {j}: expected 1 (ankle/wrist), 2 (knee/elbow) or 3 (hip/shoulder)"
                )));
            }
            let e = self::expression(expression)?;
            let (result, trial) = (&self.result, &self.trial);
            let (f, m) = errors::detach(py, "InverseDynamics.express", || {
                result.express(trial, j as usize, e)
            })?
            .map_err(|e| invdyn_error("InverseDynamics.express", &e))?;
            arrays::tuple(
                py,
                vec![
                    arrays::vectors(py, &f)?.into_any(),
                    arrays::vectors(py, &m)?.into_any(),
                ],
            )
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "InverseDynamics(method={:?}, n_frames={})",
            self.result.method.name(),
            self.trial.n_frames()
        )
    }
}

/// inverse_dynamics(trial, method, f, fc, compat=None, *, gravity=None, gc_solver=None)
///     -> InverseDynamics
///
/// Inverse dynamics of the chain from the ground (wheel) wrench up by method "VE" (vectors
/// and Euler angles), "HM" (homogeneous matrices), "WQ" (wrenches and quaternions) or "GC"
/// (generalized coordinates): f the sampling frequency (Hz), fc the cut-off frequency of
/// the derivative filtering (Hz; None: no filtering), gravity (3,) (default [0, -9.81, 0]),
/// gc_solver "null_space" (default) or "direct". compat="toolbox" reproduces the July 2016
/// toolbox's numbers, defects included.
#[pyfunction]
#[pyo3(signature = (trial, method, f, fc, compat=None, *, gravity=None, gc_solver=None))]
#[allow(clippy::too_many_arguments)]
pub fn inverse_dynamics(
    py: Python<'_>,
    trial: &Bound<'_, PyAny>,
    method: &Bound<'_, PyAny>,
    f: &Bound<'_, PyAny>,
    fc: Option<&Bound<'_, PyAny>>,
    compat: Option<&Bound<'_, PyAny>>,
    gravity: Option<&Bound<'_, PyAny>>,
    gc_solver: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyInverseDynamics> {
    const WHAT: &str = "inverse_dynamics";
    guard(WHAT, || {
        let trial = crate::trial::get(trial, WHAT)?;
        let m = self::method(method)?;
        let f = arrays::scalar(f, "inverse_dynamics: f")?;
        let fc = fc
            .filter(|x| !x.is_none())
            .map(|x| arrays::scalar(x, "inverse_dynamics: fc"))
            .transpose()?;
        let mut options = Options::default()
            .with_f(f)
            .with_fc(fc)
            .with_compat(self::compat(compat, WHAT)?);
        if let Some(g) = gravity.filter(|g| !g.is_none()) {
            let g = input(g, "inverse_dynamics: gravity")?;
            g.expect(&[(Some(3), "")])?;
            options = options.with_gravity(Vector3::from_column_slice(g.data()));
        }
        if let Some(s) = gc_solver.filter(|s| !s.is_none()) {
            let s = arrays::string(s, "inverse_dynamics: gc_solver")?;
            options = options.with_gc_solver(match s.to_ascii_lowercase().as_str() {
                "null_space" | "nullspace" => GcSolver::NullSpace,
                "direct" => GcSolver::Direct,
                _ => {
                    return Err(errors::value(format!(
                        "inverse_dynamics: gc_solver: expected \"null_space\" or \"direct\", got {s:?}"
                    )));
                }
            });
        }
        let t: Arc<Trial> = trial.get().inner.clone();
        let result = errors::detach(py, WHAT, || invdyn::inverse_dynamics(&t, m, &options))?
            .map_err(|e| invdyn_error(WHAT, &e))?;
        PyInverseDynamics::new(py, result, t, options.compat)
    })
}

/// _eager_reference(result) -> dict
///
/// Every attribute of an `InverseDynamics` converted at once, as results were before they
/// became lazy (the reference the tests compare the lazy attributes with, bit for bit).
#[pyfunction]
pub fn _eager_reference<'py>(
    py: Python<'py>,
    result: &Bound<'py, PyInverseDynamics>,
) -> PyResult<Bound<'py, PyDict>> {
    guard("_eager_reference", || {
        let r = result.get();
        let (result, t, compat, m) = (&r.result, &r.trial, r.compat, r.result.method);
        let n = t.n_frames();
        let joints = &result.joints;
        let segs = &result.segments;
        let forces: Vec<&[Vector3<f64>]> = joints.iter().map(|j| j.force.as_slice()).collect();
        let moments: Vec<&[Vector3<f64>]> = joints.iter().map(|j| j.moment.as_slice()).collect();
        let fj: Vec<&[Vector3<f64>]> = joints.iter().map(|j| j.force_jcs.as_slice()).collect();
        let mj: Vec<&[Vector3<f64>]> = joints.iter().map(|j| j.moment_jcs.as_slice()).collect();
        let nan_if_none =
            |x: Option<Py<PyArrayDyn<f64>>>, k: usize| -> PyResult<Py<PyArrayDyn<f64>>> {
                match x {
                    Some(x) => Ok(x),
                    None => Ok(
                        arrays::from_values(py, &[k, n, 3], vec![f64::NAN; k * n * 3])?.unbind(),
                    ),
                }
            };
        let seg3 = |get: fn(&invdyn::SegmentKinematics) -> &[Vector3<f64>]| {
            let v: Vec<&[Vector3<f64>]> = segs.iter().map(get).collect();
            stack(py, &v, n, false)
        };
        let qdd: Vec<Vec<SMatrix<f64, 12, 1>>> = segs
            .iter()
            .map(|s| {
                s.qdd()
                    .unwrap_or_default()
                    .iter()
                    .map(|q: &NaturalCoordinates| {
                        SMatrix::<f64, 12, 1>::from_column_slice(&q.to_array())
                    })
                    .collect()
            })
            .collect();
        let qdd_refs: Vec<&[SMatrix<f64, 12, 1>]> = qdd.iter().map(|v| v.as_slice()).collect();
        // W and H: the toolbox's 4x4 matrices (last row zero) from their top three rows
        let homogeneous = |x: &[Matrix3x4<f64>]| -> Vec<Matrix4<f64>> {
            x.iter()
                .map(|m| {
                    let mut h = Matrix4::zeros();
                    h.fixed_view_mut::<3, 4>(0, 0).copy_from(m);
                    h
                })
                .collect()
        };
        let w4: Vec<Vec<Matrix4<f64>>> = segs
            .iter()
            .map(|s| homogeneous(s.w().unwrap_or_default()))
            .collect();
        let h4: Vec<Vec<Matrix4<f64>>> = segs
            .iter()
            .map(|s| homogeneous(s.h().unwrap_or_default()))
            .collect();
        let mats = |v: &[Vec<Matrix4<f64>>]| {
            let refs: Vec<&[Matrix4<f64>]> = v.iter().map(|x| x.as_slice()).collect();
            stack(py, &refs, n, true)
        };
        // HM: the wrench matrices at the ICS origin of every joint (Joint(i).phi), from the
        // wrench at the distal segment's rP (the centre of pressure for joint 0)
        let phi: Vec<Vec<Matrix4<f64>>> = if m == Method::HM {
            joints
                .iter()
                .enumerate()
                .map(|(k, j)| {
                    let rp = segs[k].rp();
                    (0..n.min(rp.len()).min(j.force.len()))
                        .map(|f| hm::wrench_matrix(&j.force[f], &j.moment[f], &rp[f]))
                        .collect()
                })
                .collect()
        } else {
            Vec::new()
        };
        // HM: the pseudo-inertia matrices about rP in the SCS
        let js: Vec<Vec<Matrix4<f64>>> = if m == Method::HM {
            t.segments
                .iter()
                .map(|s| {
                    s.inertial
                        .as_ref()
                        .map(|p| vec![hm::pseudo_inertia(p, compat)])
                        .unwrap_or_default()
                })
                .collect()
        } else {
            Vec::new()
        };
        let js_refs: Vec<&[Matrix4<f64>]> = js.iter().map(|x| x.as_slice()).collect();
        let d = PyDict::new(py);
        let items: Vec<(&str, Option<Py<PyArrayDyn<f64>>>)> = vec![
            (
                "force",
                Some(nan_if_none(stack(py, &forces, n, false)?, joints.len())?),
            ),
            (
                "moment",
                Some(nan_if_none(stack(py, &moments, n, false)?, joints.len())?),
            ),
            (
                "force_jcs",
                Some(nan_if_none(stack(py, &fj, n, false)?, joints.len())?),
            ),
            (
                "moment_jcs",
                Some(nan_if_none(stack(py, &mj, n, false)?, joints.len())?),
            ),
            ("omega", seg3(|s| s.omega().unwrap_or_default())?),
            ("alpha", seg3(|s| s.alpha().unwrap_or_default())?),
            ("v", seg3(|s| s.v().unwrap_or_default())?),
            ("a", seg3(|s| s.a().unwrap_or_default())?),
            ("rP", seg3(|s| s.rp())?),
            (
                "R",
                stack(
                    py,
                    &segs
                        .iter()
                        .map(|s| s.r().unwrap_or_default())
                        .collect::<Vec<_>>(),
                    n,
                    true,
                )?,
            ),
            (
                "euler",
                stack(
                    py,
                    &segs
                        .iter()
                        .map(|s| s.euler().unwrap_or_default())
                        .collect::<Vec<_>>(),
                    n,
                    true,
                )?,
            ),
            (
                "quaternions",
                stack(
                    py,
                    &segs
                        .iter()
                        .map(|s| s.q().unwrap_or_default())
                        .collect::<Vec<_>>(),
                    n,
                    false,
                )?,
            ),
            ("W", mats(&w4)?),
            ("H", mats(&h4)?),
            ("phi", if phi.is_empty() { None } else { mats(&phi)? }),
            (
                "Js",
                if js.is_empty() {
                    None
                } else {
                    stack(py, &js_refs, 1, true)?
                        .map(|a| {
                            a.bind(py)
                                .reshape([js.len(), 4, 4])
                                .map(|r| r.to_dyn().clone().unbind())
                        })
                        .transpose()?
                },
            ),
            ("qdd", stack(py, &qdd_refs, n, false)?),
        ];
        for (k, v) in items {
            d.set_item(k, v)?;
        }
        Ok(d)
    })
}
