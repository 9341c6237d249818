//! `q2tuv`, `q2tuw`, `q2twu`, `segment_frames`, `joint_kinematics`.

use nalgebra::{Matrix4, Vector3};
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;

use kid3d::natcoord::NatCoordError;
use kid3d::natcoord::basis::{FrameKind, check, q2t};
use kid3d::natcoord::fields::extend_segment_fields;
use kid3d::natcoord::joints::joint_kinematics as jk;
use kid3d::rigid::Compat;

use crate::arrays::{self, input};
use crate::errors::{self, guard};

/// `compat`: None / "correct" = the correct numbers, "toolbox" = the July 2016 toolbox's.
pub fn compat(obj: Option<&Bound<'_, PyAny>>, ctx: &str) -> PyResult<Compat> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Compat::Correct);
    };
    let s: String = obj.extract().map_err(|_| {
        errors::dtype(format!(
            "{ctx}: compat: expected None, \"correct\" or \"toolbox\", got {}",
            obj.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })?;
    match s.to_ascii_lowercase().as_str() {
        "correct" | "default" => Ok(Compat::Correct),
        "toolbox" | "toolbox2016" => Ok(Compat::Toolbox2016),
        _ => Err(errors::value(format!(
            "{ctx}: compat: expected None, \"correct\" or \"toolbox\", got {s:?}"
        ))),
    }
}

fn q2t_py<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    kind: FrameKind,
    checked: Option<&Bound<'py, PyAny>>,
    what: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    guard(what, || {
        let checked = match checked.filter(|c| !c.is_none()) {
            None => true,
            Some(c) => arrays::flag(c, &format!("{what}: check"))?,
        };
        let a = input(q, &format!("{what}: Q"))?;
        let single = a.shape().len() == 1;
        if single {
            a.expect(&[(Some(12), "")])?;
        } else {
            a.expect(&[(None, "n"), (Some(12), "")])?;
        }
        let q = a.coordinates();
        let n = q.len();
        if checked {
            let bad = errors::detach(py, what, || {
                q.iter()
                    .enumerate()
                    .find_map(|(frame, q)| check(q, kind, 0, frame).err().map(|e| (frame, e)))
            })?;
            if let Some((frame, e)) = bad {
                let (k, msg) = match e {
                    NatCoordError::NonFinite { field, .. } => (
                        errors::Kind::NonFinite,
                        format!("non-finite value in {field}"),
                    ),
                    NatCoordError::DegenerateBasis { reason, .. } => (
                        errors::Kind::Degenerate,
                        format!("degenerate basis ({reason})"),
                    ),
                    other => (errors::Kind::Base, other.to_string()),
                };
                let loc = if single {
                    String::new()
                } else {
                    format!(", frame {frame}")
                };
                return Err(errors::err(k, format!("{what}: Q{loc}: {msg}")));
            }
        }
        let shape: Vec<usize> = if single { vec![4, 4] } else { vec![n, 4, 4] };
        arrays::output(py, what, &shape, |out| {
            for (dst, q) in out.chunks_exact_mut(16).zip(q) {
                let t: Matrix4<f64> = q2t(q, kind);
                for r in 0..4 {
                    for c in 0..4 {
                        dst[4 * r + c] = t[(r, c)];
                    }
                }
            }
        })
    })
}

/// q2tuv(Q, *, check=True) -> (n, 4, 4)
///
/// Homogeneous matrices Tuv (Q2Tuv_array3): origin rP, X = u, Z = u x v / |u x v|, from
/// natural coordinates Q (n, 12) (or (12,) for one frame, giving (4, 4)). With check, a
/// non-finite or degenerate frame raises (NonFiniteError, DegenerateGeometryError);
/// check=False computes every frame as it is (NaN propagates).
#[pyfunction]
#[pyo3(signature = (Q, *, check=None))]
#[allow(non_snake_case)]
pub fn q2tuv<'py>(
    py: Python<'py>,
    Q: &Bound<'py, PyAny>,
    check: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    q2t_py(py, Q, FrameKind::Uv, check, "q2tuv")
}

/// q2tuw(Q, *, check=True) -> (n, 4, 4)
///
/// Homogeneous matrices Tuw (Q2Tuw_array3): origin rP, X = u, Y = w x u / |w x u|.
#[pyfunction]
#[pyo3(signature = (Q, *, check=None))]
#[allow(non_snake_case)]
pub fn q2tuw<'py>(
    py: Python<'py>,
    Q: &Bound<'py, PyAny>,
    check: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    q2t_py(py, Q, FrameKind::Uw, check, "q2tuw")
}

/// q2twu(Q, *, check=True) -> (n, 4, 4)
///
/// Homogeneous matrices Twu (Q2Twu_array3): origin rD, Z = w, Y = w x u / |w x u|.
#[pyfunction]
#[pyo3(signature = (Q, *, check=None))]
#[allow(non_snake_case)]
pub fn q2twu<'py>(
    py: Python<'py>,
    Q: &Bound<'py, PyAny>,
    check: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    q2t_py(py, Q, FrameKind::Wu, check, "q2twu")
}

/// The derived segment fields of a trial (Extend_Segment_Fields), one row per segment.
#[pyclass(frozen, module = "kid3d._kid3d", name = "SegmentFrames")]
pub struct SegmentFrames {
    /// (5, n, 4, 4) homogeneous matrices SCS -> ICS (Tuv; [u, w x u, w, rP] for segment 0).
    #[pyo3(get, name = "T")]
    t: Py<PyArrayDyn<f64>>,
    /// (5, n, 3, 3) rotation matrices.
    #[pyo3(get, name = "R")]
    r: Py<PyArrayDyn<f64>>,
    /// (5, n, 3) proximal endpoints rP (m, ICS).
    #[pyo3(get, name = "rP")]
    rp: Py<PyArrayDyn<f64>>,
    /// (5, n, 4) unit quaternions [q0, q1, q2, q3].
    #[pyo3(get)]
    q: Py<PyArrayDyn<f64>>,
    /// (5, n, 3) fixed-ZYX Euler angles [phi, theta, psi] (rad).
    #[pyo3(get)]
    euler: Py<PyArrayDyn<f64>>,
}

#[pymethods]
impl SegmentFrames {
    fn __repr__(&self, py: Python<'_>) -> String {
        let s = self.t.bind(py).shape().to_vec();
        format!("SegmentFrames(segments={}, n_frames={})", s[0], s[1])
    }
}

use numpy::PyUntypedArrayMethods;

/// segment_frames(trial, compat=None) -> SegmentFrames
///
/// Extend_Segment_Fields: T, R, rP, quaternions q and Euler angles of every segment. With
/// compat="toolbox" the quaternions reproduce the toolbox's (wrong after frame 1).
#[pyfunction]
#[pyo3(signature = (trial, compat=None))]
pub fn segment_frames(
    py: Python<'_>,
    trial: &Bound<'_, PyAny>,
    compat: Option<&Bound<'_, PyAny>>,
) -> PyResult<SegmentFrames> {
    guard("segment_frames", || {
        let trial = crate::trial::get(trial, "segment_frames")?;
        let c = self::compat(compat, "segment_frames")?;
        let t = &trial.get().inner;
        let fields = errors::detach(py, "segment_frames", || extend_segment_fields(t, c))?
            .map_err(|e| errors::natcoord("segment_frames", &e))?;
        let (s, n) = (fields.len(), t.n_frames());
        let mut tv = Vec::with_capacity(s * n * 16);
        let mut rv = Vec::with_capacity(s * n * 9);
        let mut pv = Vec::with_capacity(s * n * 3);
        let mut qv = Vec::with_capacity(s * n * 4);
        let mut ev = Vec::with_capacity(s * n * 3);
        for f in &fields {
            tv.extend(arrays::matrices_values(&f.t));
            rv.extend(arrays::matrices_values(&f.r));
            pv.extend(arrays::vectors_values(&f.rp));
            qv.extend(arrays::vectors_values(&f.q));
            ev.extend(arrays::vectors_values(&f.euler));
        }
        Ok(SegmentFrames {
            t: arrays::from_values(py, &[s, n, 4, 4], tv)?.unbind(),
            r: arrays::from_values(py, &[s, n, 3, 3], rv)?.unbind(),
            rp: arrays::from_values(py, &[s, n, 3], pv)?.unbind(),
            q: arrays::from_values(py, &[s, n, 4], qv)?.unbind(),
            euler: arrays::from_values(py, &[s, n, 3], ev)?.unbind(),
        })
    })
}

/// Joint kinematics (Joint_Kinematics), one row per joint: 0 = centre of pressure (NaN),
/// 1 = ankle / wrist, 2 = knee / elbow, 3 = hip / shoulder. The angles and displacements
/// are made with the result; T on first access (then kept).
#[pyclass(frozen, module = "kid3d._kid3d", name = "JointKinematics")]
pub struct JointKinematics {
    joints: Vec<kid3d::natcoord::joints::JointKinematics>,
    n: usize,
    /// (4, n, 3) JCS angles [theta1, theta2, theta3] (rad), sequence ZYX at the ankle,
    /// ZXY at knee and hip.
    #[pyo3(get)]
    angles: Py<PyArrayDyn<f64>>,
    /// (4, n, 3) joint displacements along the JCS axes (m); hip: trial mean removed.
    #[pyo3(get)]
    displacements: Py<PyArrayDyn<f64>>,
    t: PyOnceLock<Py<PyArrayDyn<f64>>>,
}

/// `(k + 1, n, width)` values: row 0 NaN, then `frame` of each joint's frames (written once,
/// the GIL released).
fn joint_rows(
    py: Python<'_>,
    joints: &[kid3d::natcoord::joints::JointKinematics],
    n: usize,
    dims: &[usize],
    frame: impl Fn(&kid3d::natcoord::joints::JointKinematics, &mut Vec<f64>) + Sync,
) -> PyResult<Py<PyArrayDyn<f64>>> {
    let width: usize = dims.iter().product();
    let k = joints.len() + 1;
    let values = errors::detach(py, "joint_kinematics", || {
        let mut v: Vec<f64> = kid3d_simd::memory::with_frames(k * n * width);
        v.resize(n * width, f64::NAN);
        joints.iter().for_each(|j| frame(j, &mut v));
        v
    })?;
    let mut shape = vec![k, n];
    shape.extend_from_slice(dims);
    Ok(arrays::from_values(py, &shape, values)?.unbind())
}

#[pymethods]
impl JointKinematics {
    /// (4, n, 4, 4) pose of the distal segment in the proximal one.
    #[getter(T)]
    fn t(&self, py: Python<'_>) -> PyResult<Py<PyArrayDyn<f64>>> {
        let t = self.t.get_or_try_init(py, || {
            joint_rows(py, &self.joints, self.n, &[4, 4], |j, out| {
                j.t.iter()
                    .for_each(|m| out.extend_from_slice(m.transpose().as_slice()))
            })
        })?;
        Ok(t.clone_ref(py))
    }

    fn __repr__(&self) -> String {
        format!(
            "JointKinematics(joints={}, n_frames={})",
            self.joints.len() + 1,
            self.n
        )
    }
}

/// joint_kinematics(trial) -> JointKinematics
///
/// Joint_Kinematics: angles, displacements and T of joints 1..3 (row 0, the centre of
/// pressure, is NaN).
#[pyfunction]
pub fn joint_kinematics(py: Python<'_>, trial: &Bound<'_, PyAny>) -> PyResult<JointKinematics> {
    guard("joint_kinematics", || {
        let trial = crate::trial::get(trial, "joint_kinematics")?;
        let t = &trial.get().inner;
        let joints = errors::detach(py, "joint_kinematics", || jk(t))?
            .map_err(|e| errors::natcoord("joint_kinematics", &e))?;
        let n = t.n_frames();
        let vectors = |get: fn(&kid3d::natcoord::joints::JointKinematics) -> &[Vector3<f64>]| {
            joint_rows(py, &joints, n, &[3], |j, out| {
                // a vector's memory is its three values in order: one copy per joint
                out.extend_from_slice(bytemuck::cast_slice(get(j)))
            })
        };
        Ok(JointKinematics {
            angles: vectors(|j| &j.angles)?,
            displacements: vectors(|j| &j.displacements)?,
            t: PyOnceLock::new(),
            joints,
            n,
        })
    })
}
