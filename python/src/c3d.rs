//! C3D files: `read_c3d`, `write_c3d`, the `C3d` object, its force plates and events.
//!
//! The arrays of a file read are moved into NumPy without a copy; the `C3d` object keeps
//! the rest (parameters, header, plates) for `parameter`, `with_points` and `write_c3d`.

use std::sync::Arc;

use numpy::{PyArray1, PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use kid3d::c3d::{self, C3d, ForcePlate, ParameterData, PointKind, ReadOptions};

use crate::arrays;
use crate::errors::{self, Kind, guard};

/// A `C3dError` as its Python class.
pub fn c3d_err(e: &c3d::C3dError) -> PyErr {
    let kind = if e.is_not_found() {
        Kind::C3dNotFound
    } else {
        Kind::C3d
    };
    errors::err(kind, e.to_string())
}

fn flat3(v: Vec<[f64; 3]>) -> Vec<f64> {
    // Zero copy when the allocation can be reinterpreted, a copy otherwise.
    match bytemuck::allocation::try_cast_vec::<[f64; 3], f64>(v) {
        Ok(f) => f,
        Err((_, v)) => v.iter().flatten().copied().collect(),
    }
}

fn arr<'py>(py: Python<'py>, shape: &[usize], v: Vec<f64>) -> PyResult<Py<PyArrayDyn<f64>>> {
    Ok(arrays::from_values(py, shape, v)?.unbind())
}

fn arr3<'py>(py: Python<'py>, v: &[[f64; 3]]) -> PyResult<Py<PyArrayDyn<f64>>> {
    arr(py, &[v.len(), 3], v.iter().flatten().copied().collect())
}

/// An event of a C3D file.
#[pyclass(frozen, module = "kid3d._kid3d", name = "C3dEvent")]
pub struct PyEvent {
    /// Context ("Left", "Right", "General", or "" for header events).
    #[pyo3(get)]
    context: String,
    /// Label ("Foot Strike" ...).
    #[pyo3(get)]
    label: String,
    /// Description.
    #[pyo3(get)]
    description: String,
    /// Time from the start of the recording (s).
    #[pyo3(get)]
    time: f64,
    /// Frame number as the file numbers frames: round(time * point_rate) + 1.
    #[pyo3(get)]
    frame: i64,
    /// 0-based index in the stored frames (frame - first_frame), None outside them.
    #[pyo3(get)]
    index: Option<usize>,
}

#[pymethods]
impl PyEvent {
    fn __repr__(&self) -> String {
        format!(
            "C3dEvent(context={:?}, label={:?}, time={}, frame={})",
            self.context, self.label, self.time, self.frame
        )
    }
}

/// A force platform's load at one rate: force (N), moment about the surface centre (N m),
/// centre of pressure (m, NaN below the contact threshold), free moment (N m).
#[pyclass(frozen, module = "kid3d._kid3d", name = "PlateSeries")]
pub struct PyPlateSeries {
    /// (n, 3) force measured by the plate (N), laboratory frame.
    #[pyo3(get)]
    force: Py<PyArrayDyn<f64>>,
    /// (n, 3) moment about the centre of the plate's surface (N m).
    #[pyo3(get)]
    moment: Py<PyArrayDyn<f64>>,
    /// (n, 3) centre of pressure (m), NaN below the contact threshold.
    #[pyo3(get)]
    cop: Py<PyArrayDyn<f64>>,
    /// (n, 3) free moment about the centre of pressure (N m), NaN below the threshold.
    #[pyo3(get)]
    free_moment: Py<PyArrayDyn<f64>>,
}

/// A force platform: geometry and load in the laboratory frame, at the analog rate.
#[pyclass(frozen, module = "kid3d._kid3d", name = "ForcePlate")]
pub struct PyForcePlate {
    inner: ForcePlate,
    /// FORCE_PLATFORM:TYPE (1 to 4).
    #[pyo3(get, name = "type")]
    plate_type: u8,
    /// 0-based plate number in FORCE_PLATFORM.
    #[pyo3(get)]
    index: usize,
    /// (4, 3) corners (m).
    #[pyo3(get)]
    corners: Py<PyArrayDyn<f64>>,
    /// (3,) FORCE_PLATFORM:ORIGIN (m, plate frame), as stored.
    #[pyo3(get)]
    origin: Py<PyArrayDyn<f64>>,
    /// (3,) centre of the surface: the mean of the corners (m).
    #[pyo3(get)]
    centre: Py<PyArrayDyn<f64>>,
    /// (3, 3) the plate's x, y, z axes (rows) in the laboratory frame.
    #[pyo3(get)]
    axes: Py<PyArrayDyn<f64>>,
    /// 0-based analog channels of the plate.
    #[pyo3(get)]
    channels: Vec<usize>,
    /// (6, 6) calibration matrix of a type-4 plate, else None.
    #[pyo3(get)]
    cal_matrix: Option<Py<PyArrayDyn<f64>>>,
    /// (first, last) 1-based frames whose mean was removed, or None.
    #[pyo3(get)]
    zero: Option<(usize, usize)>,
    /// (n_analog_frames, 3) force (N).
    #[pyo3(get)]
    force: Py<PyArrayDyn<f64>>,
    /// (n_analog_frames, 3) moment about the surface centre (N m).
    #[pyo3(get)]
    moment: Py<PyArrayDyn<f64>>,
    /// (n_analog_frames, 3) centre of pressure (m), NaN below the contact threshold.
    #[pyo3(get)]
    cop: Py<PyArrayDyn<f64>>,
    /// (n_analog_frames, 3) free moment (N m), NaN below the contact threshold.
    #[pyo3(get)]
    free_moment: Py<PyArrayDyn<f64>>,
}

impl PyForcePlate {
    /// Moves the plate's series into NumPy (no copy); the rest stays for `at_point_rate`.
    fn new(py: Python<'_>, mut p: ForcePlate) -> PyResult<PyForcePlate> {
        let cal = match &p.cal_matrix {
            Some(m) => Some(arr(py, &[6, 6], m.iter().flatten().copied().collect())?),
            None => None,
        };
        let n = p.force.len();
        Ok(PyForcePlate {
            plate_type: p.plate_type,
            index: p.index,
            corners: arr(py, &[4, 3], p.corners.iter().flatten().copied().collect())?,
            origin: arr(py, &[3], p.origin.to_vec())?,
            centre: arr(py, &[3], p.centre.to_vec())?,
            axes: arr(py, &[3, 3], p.axes.iter().flatten().copied().collect())?,
            channels: p.channels.clone(),
            cal_matrix: cal,
            zero: p.zero.map(|z| (z[0], z[1])),
            force: arr(py, &[n, 3], flat3(std::mem::take(&mut p.force)))?,
            moment: arr(py, &[n, 3], flat3(std::mem::take(&mut p.moment)))?,
            cop: arr(py, &[n, 3], flat3(std::mem::take(&mut p.cop)))?,
            free_moment: arr(py, &[n, 3], flat3(std::mem::take(&mut p.free_moment)))?,
            inner: p,
        })
    }
}

fn series3(a: &Bound<'_, PyArrayDyn<f64>>) -> PyResult<Vec<[f64; 3]>> {
    Ok(a.readonly()
        .as_slice()?
        .chunks_exact(3)
        .map(|x| [x[0], x[1], x[2]])
        .collect())
}

#[pymethods]
impl PyForcePlate {
    /// at_point_rate() -> PlateSeries
    ///
    /// The load at the point rate: force and moment are the means of each point frame's
    /// analog samples; the centre of pressure and free moment are those of the mean load.
    fn at_point_rate(&self, py: Python<'_>) -> PyResult<PyPlateSeries> {
        guard("ForcePlate.at_point_rate", || {
            let mut p = self.inner.clone();
            p.force = series3(self.force.bind(py))?;
            p.moment = series3(self.moment.bind(py))?;
            let s = p.at_point_rate();
            Ok(PyPlateSeries {
                force: arr3(py, &s.force)?,
                moment: arr3(py, &s.moment)?,
                cop: arr3(py, &s.cop)?,
                free_moment: arr3(py, &s.free_moment)?,
            })
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "ForcePlate(index={}, type={}, n_samples={})",
            self.index,
            self.plate_type,
            Python::attach(|py| self.force.bind(py).len().unwrap_or(0))
        )
    }
}

/// The content of a C3D file (see kid3d.read_c3d).
#[pyclass(frozen, module = "kid3d._kid3d", name = "C3d")]
pub struct PyC3d {
    /// The file without its big arrays (moved into the NumPy arrays below).
    inner: Arc<C3d>,
    /// Points frame rate (Hz).
    #[pyo3(get)]
    point_rate: f64,
    /// First frame number as the file stores it (1-based).
    #[pyo3(get)]
    first_frame: u32,
    /// Number of frames.
    #[pyo3(get)]
    n_frames: usize,
    /// Point labels (trimmed).
    #[pyo3(get)]
    point_labels: Vec<String>,
    /// Point descriptions.
    #[pyo3(get)]
    point_descriptions: Vec<String>,
    /// Kind of each point: "marker", "angle", "force", "moment" or "power".
    #[pyo3(get)]
    point_kinds: Vec<String>,
    /// SI unit of each point's values ("m", "rad", "N m/kg" ...).
    #[pyo3(get)]
    point_units: Vec<String>,
    /// (n_frames, n_points, 3) points in SI units (m for markers), NaN where missing.
    #[pyo3(get)]
    points: Py<PyArrayDyn<f64>>,
    /// (n_frames, n_points) True where the point is missing.
    #[pyo3(get)]
    missing: Py<PyArrayDyn<bool>>,
    /// (n_frames, n_points) residuals (m), NaN where missing.
    #[pyo3(get)]
    residuals: Py<PyArrayDyn<f64>>,
    /// (n_frames, n_points) camera masks (uint8), 0 where missing.
    #[pyo3(get)]
    cameras: Py<PyArrayDyn<u8>>,
    /// Analog sampling rate (Hz).
    #[pyo3(get)]
    analog_rate: f64,
    /// Analog samples a point frame.
    #[pyo3(get)]
    analog_samples_per_frame: usize,
    /// Analog channel labels.
    #[pyo3(get)]
    analog_labels: Vec<String>,
    /// Analog channel descriptions.
    #[pyo3(get)]
    analog_descriptions: Vec<String>,
    /// Analog channel units, as stored.
    #[pyo3(get)]
    analog_units: Vec<String>,
    /// (n_analog_frames, n_channels) analog values: (raw - OFFSET) * SCALE * GEN_SCALE.
    #[pyo3(get)]
    analogs: Py<PyArrayDyn<f64>>,
    /// Events (list of C3dEvent).
    #[pyo3(get)]
    events: Py<PyList>,
    /// Force platforms (list of ForcePlate).
    #[pyo3(get)]
    force_plates: Py<PyList>,
    /// The reader's warnings as (code, message) pairs.
    #[pyo3(get)]
    warnings: Vec<(String, String)>,
    /// "Intel", "DEC" or "MIPS".
    #[pyo3(get)]
    processor: String,
}

fn kind_name(k: PointKind) -> String {
    k.as_str().to_string()
}

fn kind_of(s: &str) -> PyResult<PointKind> {
    PointKind::ALL
        .into_iter()
        .find(|k| k.as_str() == s)
        .ok_or_else(|| {
            errors::value(format!(
                "kind: {s:?} is not one of 'marker', 'angle', 'force', 'moment', 'power'"
            ))
        })
}

impl PyC3d {
    /// Moves the arrays of `c` into NumPy.
    fn wrap(py: Python<'_>, mut c: C3d) -> PyResult<PyC3d> {
        let n = c.n_frames;
        let np_ = c.n_points();
        let nch = c.n_channels();
        let na = c.n_analog_frames();
        let missing: Vec<bool> = c.residuals.iter().map(|r| r.is_nan()).collect();
        let points = arr(py, &[n, np_, 3], flat3(std::mem::take(&mut c.points)))?;
        let residuals = arr(py, &[n, np_], std::mem::take(&mut c.residuals))?;
        let missing = PyArray1::from_vec(py, missing)
            .reshape(vec![n, np_])?
            .to_dyn()
            .clone()
            .unbind();
        let cameras = PyArray1::from_vec(py, std::mem::take(&mut c.cameras))
            .reshape(vec![n, np_])?
            .to_dyn()
            .clone()
            .unbind();
        let analogs = arr(py, &[na, nch], std::mem::take(&mut c.analogs))?;
        let first = i64::from(c.first_frame);
        let events: Vec<PyEvent> = c
            .events
            .iter()
            .map(|e| PyEvent {
                context: e.context.clone(),
                label: e.label.clone(),
                description: e.description.clone(),
                time: e.time,
                frame: e.frame,
                index: usize::try_from(e.frame - first).ok().filter(|&i| i < n),
            })
            .collect();
        let events = PyList::new(
            py,
            events
                .into_iter()
                .map(|e| Py::new(py, e))
                .collect::<PyResult<Vec<_>>>()?,
        )?
        .unbind();
        let plates: Vec<ForcePlate> = std::mem::take(&mut c.force_plates);
        let plates = plates
            .into_iter()
            .map(|p| Py::new(py, PyForcePlate::new(py, p)?))
            .collect::<PyResult<Vec<_>>>()?;
        let force_plates = PyList::new(py, plates)?.unbind();
        Ok(PyC3d {
            point_rate: c.point_rate,
            first_frame: c.first_frame,
            n_frames: n,
            point_labels: c.point_labels.clone(),
            point_descriptions: c.point_descriptions.clone(),
            point_kinds: c.point_kinds.iter().map(|&k| kind_name(k)).collect(),
            point_units: c.point_units.clone(),
            points,
            missing,
            residuals,
            cameras,
            analog_rate: c.analog_rate,
            analog_samples_per_frame: c.analog_samples_per_frame,
            analog_labels: c.analog_labels.clone(),
            analog_descriptions: c.analog_descriptions.clone(),
            analog_units: c.analog_units.clone(),
            analogs,
            events,
            force_plates,
            warnings: c
                .warnings
                .iter()
                .map(|w| (w.code.as_str().to_string(), w.message.clone()))
                .collect(),
            processor: c.processor.name().to_string(),
            inner: Arc::new(c),
        })
    }

    /// The whole file back as a Rust `C3d` (the arrays copied from NumPy).
    pub(crate) fn to_rust(&self, py: Python<'_>) -> PyResult<C3d> {
        let mut c = (*self.inner).clone();
        let p = self.points.bind(py).readonly();
        c.points = p
            .as_slice()?
            .chunks_exact(3)
            .map(|x| [x[0], x[1], x[2]])
            .collect();
        c.residuals = self.residuals.bind(py).readonly().as_slice()?.to_vec();
        c.cameras = self.cameras.bind(py).readonly().as_slice()?.to_vec();
        c.analogs = self.analogs.bind(py).readonly().as_slice()?.to_vec();
        c.events = self
            .events
            .bind(py)
            .iter()
            .map(|e| {
                let e = e.cast_into::<PyEvent>()?;
                let e = e.get();
                Ok(c3d::Event {
                    context: e.context.clone(),
                    label: e.label.clone(),
                    description: e.description.clone(),
                    time: e.time,
                    frame: e.frame,
                })
            })
            .collect::<PyResult<_>>()?;
        c.force_plates = self
            .force_plates
            .bind(py)
            .iter()
            .map(|p| {
                let p = p.cast_into::<PyForcePlate>()?;
                let p = p.get();
                let mut q = p.inner.clone();
                q.force = series3(p.force.bind(py))?;
                q.moment = series3(p.moment.bind(py))?;
                q.cop = series3(p.cop.bind(py))?;
                q.free_moment = series3(p.free_moment.bind(py))?;
                Ok(q)
            })
            .collect::<PyResult<_>>()?;
        Ok(c)
    }
}

/// A parameter's value in Python: a str (or list of str) for characters; for numbers a
/// float or int when scalar, else a NumPy array of the parameter's dimensions in Fortran
/// order (element [i, j, k] is the C3D element (i, j, k)), float64 or int64.
fn value<'py>(py: Python<'py>, p: &c3d::Parameter) -> PyResult<Bound<'py, PyAny>> {
    if let ParameterData::Char(_) = p.data {
        let v = p.strings_value().unwrap_or_default();
        return Ok(if p.dimensions.len() <= 1 {
            v.into_iter()
                .next()
                .unwrap_or_default()
                .into_pyobject(py)?
                .into_any()
        } else {
            PyList::new(py, v)?.into_any()
        });
    }
    let scalar = p.dimensions.is_empty();
    let shape: Vec<usize> = if scalar {
        vec![1]
    } else {
        p.dimensions.clone()
    };
    let np = arrays::numpy(py)?;
    let kw = PyDict::new(py);
    kw.set_item("order", "F")?;
    let arr = match &p.data {
        ParameterData::Float(v) => {
            if scalar {
                return Ok(f64::from(v.first().copied().unwrap_or(f32::NAN))
                    .into_pyobject(py)?
                    .into_any());
            }
            PyArray1::from_vec(py, v.iter().map(|&x| f64::from(x)).collect::<Vec<f64>>()).into_any()
        }
        ParameterData::Int16(v) => {
            if scalar {
                return Ok(i64::from(v.first().copied().unwrap_or(0))
                    .into_pyobject(py)?
                    .into_any());
            }
            PyArray1::from_vec(py, v.iter().map(|&x| i64::from(x)).collect::<Vec<i64>>()).into_any()
        }
        ParameterData::Byte(v) => {
            if scalar {
                return Ok(i64::from(v.first().copied().unwrap_or(0))
                    .into_pyobject(py)?
                    .into_any());
            }
            PyArray1::from_vec(py, v.iter().map(|&x| i64::from(x)).collect::<Vec<i64>>()).into_any()
        }
        _ => return Ok(py.None().into_bound(py)),
    };
    np.getattr("reshape")?.call((arr, shape), Some(&kw))
}

#[pymethods]
impl PyC3d {
    /// C3d(point_rate, n_frames) -> C3d
    ///
    /// An empty trial (no point, no analog channel) to fill with with_points and write.
    #[new]
    fn py_new(py: Python<'_>, point_rate: f64, n_frames: usize) -> PyResult<PyC3d> {
        guard("C3d", || {
            let c =
                C3d::new(point_rate, n_frames).map_err(|e| errors::value(format!("C3d: {e}")))?;
            PyC3d::wrap(py, c)
        })
    }

    /// parameter(group, name) -> str | list[str] | float | int | numpy.ndarray | None
    ///
    /// The parameter group:name (case-insensitive), e.g. parameter("PROCESSING",
    /// "Bodymass"); None when absent.
    fn parameter<'py>(
        &self,
        py: Python<'py>,
        group: &str,
        name: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard("C3d.parameter", || {
            match self.inner.parameter(group, name) {
                Some(p) => value(py, p),
                None => Ok(py.None().into_bound(py)),
            }
        })
    }

    /// {group: {name: value}} of every parameter (values as C3d.parameter gives them).
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard("C3d.parameters", || {
            let out = PyDict::new(py);
            for g in &self.inner.parameters.groups {
                let d = PyDict::new(py);
                for p in &g.parameters {
                    d.set_item(&p.name, value(py, p)?)?;
                }
                out.set_item(&g.name, d)?;
            }
            Ok(out)
        })
    }

    /// point(label) -> numpy.ndarray | None
    ///
    /// (n_frames, 3) trajectory of the point labelled label: exact match first, then
    /// ignoring case and a subject prefix ("Subject:LASI" and "LASI" match).
    fn point<'py>(&self, py: Python<'py>, label: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        guard("C3d.point", || {
            let Some(k) = point_index(&self.point_labels, label) else {
                return Ok(None);
            };
            let pts = self.points.bind(py);
            Ok(Some(
                pts.get_item((pyo3::types::PySlice::full(py), k))?
                    .call_method0("copy")?,
            ))
        })
    }

    /// point_index(label) -> int | None
    ///
    /// Index of a point by label (see point).
    fn point_index(&self, label: &str) -> Option<usize> {
        point_index(&self.point_labels, label)
    }

    /// Number of points.
    #[getter]
    fn n_points(&self) -> usize {
        self.point_labels.len()
    }

    /// Number of analog channels.
    #[getter]
    fn n_channels(&self) -> usize {
        self.analog_labels.len()
    }

    /// The printable summary (rates, frames, labels, plates, events, warnings).
    fn summary(&self, py: Python<'_>) -> PyResult<String> {
        guard("C3d.summary", || {
            Ok(self.to_rust(py)?.summary().to_string())
        })
    }

    /// with_points(labels, values, kind="marker") -> C3d
    ///
    /// A new C3d with point channels appended: values (n_frames, k, 3) in SI units (m, rad,
    /// N, N m, W; NaN where missing), one label each; kind is "marker", "angle", "force",
    /// "moment" or "power" (model outputs go to POINT:ANGLES ... with their units, as lab
    /// software stores them).
    #[pyo3(signature = (labels, values, kind="marker"))]
    fn with_points(
        &self,
        py: Python<'_>,
        labels: Vec<String>,
        values: &Bound<'_, PyAny>,
        kind: &str,
    ) -> PyResult<PyC3d> {
        guard("C3d.with_points", || {
            let kind = kind_of(kind)?;
            let v = arrays::input(values, "with_points: values")?;
            let shape = v.expect(&[
                (Some(self.n_frames), "n_frames"),
                (Some(labels.len()), "len(labels)"),
                (Some(3), "3"),
            ])?;
            let k = shape[1];
            let data = v.data();
            let mut c = self.to_rust(py)?;
            for (j, l) in labels.iter().enumerate() {
                let traj: Vec<[f64; 3]> = (0..self.n_frames)
                    .map(|i| {
                        let o = (i * k + j) * 3;
                        [data[o], data[o + 1], data[o + 2]]
                    })
                    .collect();
                c.add_point(l, kind, &traj)
                    .map_err(|e| errors::value(format!("with_points: {e}")))?;
            }
            PyC3d::wrap(py, c)
        })
    }

    /// without_events() -> C3d
    ///
    /// A new C3d without events (the EVENT group's and the header's): write_c3d writes it
    /// with EVENT:USED = 0, e.g. to see what the gait functions find without them.
    fn without_events(&self, py: Python<'_>) -> PyResult<PyC3d> {
        guard("C3d.without_events", || {
            let mut c = self.to_rust(py)?;
            c.events.clear();
            c.header.events.clear();
            PyC3d::wrap(py, c)
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "C3d(n_frames={}, point_rate={}, n_points={}, n_channels={}, force_plates={}, events={})",
            self.n_frames,
            self.point_rate,
            self.point_labels.len(),
            self.analog_labels.len(),
            self.inner
                .parameters
                .get("FORCE_PLATFORM", "USED")
                .and_then(|p| p.i64())
                .unwrap_or(0),
            Python::attach(|py| self.events.bind(py).len())
        )
    }
}

fn point_index(labels: &[String], label: &str) -> Option<usize> {
    if let Some(i) = labels.iter().position(|l| l == label) {
        return Some(i);
    }
    let bare = |s: &str| {
        s.rsplit(':')
            .next()
            .unwrap_or(s)
            .trim()
            .to_ascii_uppercase()
    };
    let want = bare(label);
    let mut it = labels
        .iter()
        .enumerate()
        .filter(|(_, l)| bare(l) == want)
        .map(|(i, _)| i);
    let first = it.next()?;
    it.next().is_none().then_some(first)
}

/// read_c3d(path, *, zero_baseline=True, contact_threshold=10.0) -> C3d
///
/// Reads a C3D file (Intel, DEC or MIPS; int16 or float): points in metres (NaN where
/// missing), analogs scaled, force plates in the laboratory frame, events, parameters.
/// What the file does not say or says wrongly is reported with warnings.warn(...,
/// kid3d.C3dWarning); errors are kid3d.C3dError (an OSError; C3dFileNotFoundError when
/// the file does not exist).
#[pyfunction]
#[pyo3(signature = (path, *, zero_baseline=true, contact_threshold=10.0))]
pub fn read_c3d(
    py: Python<'_>,
    path: &Bound<'_, PyAny>,
    zero_baseline: bool,
    contact_threshold: f64,
) -> PyResult<PyC3d> {
    guard("read_c3d", || {
        let path = arrays::path(path, "read_c3d: path")?;
        if !(contact_threshold.is_finite() && contact_threshold >= 0.0) {
            return Err(errors::value(format!(
                "read_c3d: contact_threshold = {contact_threshold} N, expected a finite value >= 0"
            )));
        }
        let options = ReadOptions {
            zero_baseline,
            contact_threshold,
        };
        let c = errors::detach(py, "read_c3d", || c3d::read_with(&path, &options))?
            .map_err(|e| c3d_err(&e))?;
        if !c.warnings.is_empty() {
            let warnings = py.import("warnings")?;
            let category = errors::class(py, Kind::C3dWarning)?;
            for w in &c.warnings {
                let msg = format!("{}: [{}] {}", path.display(), w.code, w.message);
                warnings.call_method1("warn", (msg, &category, 2))?;
            }
        }
        PyC3d::wrap(py, c)
    })
}

/// write_c3d(path, c3d) -> None
///
/// Writes a C3d (as read, or built with C3d(...) and with_points) as an Intel C3D file with
/// float storage; reading it back gives the same values and parameters, bit for bit.
#[pyfunction]
pub fn write_c3d(py: Python<'_>, path: &Bound<'_, PyAny>, c3d: &Bound<'_, PyAny>) -> PyResult<()> {
    guard("write_c3d", || {
        let path = arrays::path(path, "write_c3d: path")?;
        let c = c3d.cast::<PyC3d>().map_err(|_| {
            errors::dtype(format!(
                "write_c3d: c3d: expected a kid3d.C3d, got {}",
                c3d.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ))
        })?;
        let c = c.get().to_rust(py)?;
        errors::detach(py, "write_c3d", || c3d::write(&c, &path))?.map_err(|e| c3d_err(&e))
    })
}

#[cfg(test)]
mod tests {
    use super::point_index;

    #[test]
    fn point_index_is_exact_then_prefix_tolerant() {
        let l: Vec<String> = ["Sub:LASI", "RASI", "LASI2"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(point_index(&l, "RASI"), Some(1));
        assert_eq!(point_index(&l, "lasi"), Some(0));
        assert_eq!(point_index(&l, "X:RASI"), Some(1));
        assert_eq!(point_index(&l, "NOPE"), None);
    }
}
