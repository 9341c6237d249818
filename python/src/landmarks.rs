//! `landmark_kinematics` (after Sommer's `lm2kin3d`).

use nalgebra::Vector3;
use numpy::PyArrayDyn;
use pyo3::prelude::*;

use kid3d::rigid::landmarks::{
    LandmarkInput, LandmarkKinematics as Kin, LandmarkTolerances, landmark_kinematics_batch,
    landmark_kinematics_with,
};

use crate::arrays::{self, Input, input};
use crate::errors::{self, guard};

/// Rigid-body kinematics from landmarks at one instant, or over a time axis.
///
/// Single instant: every attribute is a (3,) array. Sommer's special cases are answers, not
/// None: for a pure translation (omega = 0) the ISA point is the centroid and its sliding
/// velocity the mean velocity; for omega = alpha = 0 the IAP is the centroid with the mean
/// acceleration; for omega parallel to alpha the second-order axis Omega is the zero vector.
/// None only where lm2kin3d has no answer: isa_direction for a body at rest,
/// second_order_axis when omega = 0, central_point and second_order_sliding_velocity when
/// Omega = 0.
/// Time series: every attribute is a (t, 3) array, NaN at the instants where it is None.
#[pyclass(frozen, module = "kid3d._kid3d", name = "LandmarkKinematics")]
pub struct LandmarkKinematics {
    /// Weighted centroid of the landmarks.
    #[pyo3(get)]
    centroid: Py<PyArrayDyn<f64>>,
    /// Angular velocity omega (rad/T).
    #[pyo3(get)]
    omega: Py<PyArrayDyn<f64>>,
    /// Point of the instantaneous screw axis nearest the centroid (the centroid when
    /// omega = 0).
    #[pyo3(get)]
    isa_point: Py<PyArrayDyn<f64>>,
    /// Unit direction of the ISA, omega / |omega| (the translation's direction when
    /// omega = 0; None for a body at rest).
    #[pyo3(get)]
    isa_direction: Option<Py<PyArrayDyn<f64>>>,
    /// Sliding velocity along the ISA (the mean velocity when omega = 0).
    #[pyo3(get)]
    isa_sliding_velocity: Py<PyArrayDyn<f64>>,
    /// Angular acceleration alpha (rad/T^2).
    #[pyo3(get)]
    alpha: Py<PyArrayDyn<f64>>,
    /// Instantaneous acceleration pole (the centroid when omega = alpha = 0).
    #[pyo3(get)]
    iap_point: Py<PyArrayDyn<f64>>,
    /// Acceleration of the body point at the IAP (zero in the general case).
    #[pyo3(get)]
    iap_acceleration: Py<PyArrayDyn<f64>>,
    /// Angular jerk (rad/T^3).
    #[pyo3(get)]
    jerk: Py<PyArrayDyn<f64>>,
    /// Instantaneous jerk pole (the centroid for a uniform jerk field).
    #[pyo3(get)]
    ijp_point: Py<PyArrayDyn<f64>>,
    /// Jerk of the body point at the IJP.
    #[pyo3(get)]
    ijp_jerk: Py<PyArrayDyn<f64>>,
    /// Omega = omega x alpha / |omega|^2 of the second-order screw axis (zero when omega is
    /// parallel to alpha; None when omega = 0).
    #[pyo3(get)]
    second_order_axis: Option<Py<PyArrayDyn<f64>>>,
    /// Central point of the second-order screw axis (None when Omega = 0).
    #[pyo3(get)]
    central_point: Option<Py<PyArrayDyn<f64>>>,
    /// Sliding velocity of the ISA along the second-order axis (None when Omega = 0).
    #[pyo3(get)]
    second_order_sliding_velocity: Option<Py<PyArrayDyn<f64>>>,
}

/// One output of the landmark kinematics: always defined, or defined for some motions.
#[derive(Clone, Copy)]
enum Getter {
    Always(fn(&Kin) -> Vector3<f64>),
    Maybe(fn(&Kin) -> Option<Vector3<f64>>),
}

impl Getter {
    fn get(self, k: &Kin) -> Option<Vector3<f64>> {
        match self {
            Self::Always(g) => Some(g(k)),
            Self::Maybe(g) => g(k),
        }
    }
}

/// The outputs in the order of the class's fields.
const FIELDS: [Getter; 14] = [
    Getter::Always(|k| k.centroid),
    Getter::Always(|k| k.omega),
    Getter::Always(Kin::isa_point),
    Getter::Maybe(Kin::isa_direction),
    Getter::Always(Kin::isa_sliding_velocity),
    Getter::Always(|k| k.alpha),
    Getter::Always(Kin::iap_point),
    Getter::Always(Kin::iap_acceleration),
    Getter::Always(|k| k.jerk),
    Getter::Always(Kin::ijp_point),
    Getter::Always(Kin::ijp_jerk),
    Getter::Maybe(Kin::second_order_axis),
    Getter::Maybe(Kin::central_point),
    Getter::Maybe(Kin::second_order_sliding_velocity),
];

impl LandmarkKinematics {
    /// The class from its fields in the order of [`FIELDS`]; an `Always` field is never
    /// `None` (a typed error otherwise, never a panic).
    fn from_fields(mut f: Vec<Option<Py<PyArrayDyn<f64>>>>) -> PyResult<Self> {
        f.reverse();
        let mut maybe = || f.pop().flatten();
        let (centroid, omega, isa_point, isa_direction, isa_sliding_velocity) =
            (maybe(), maybe(), maybe(), maybe(), maybe());
        let (alpha, iap_point, iap_acceleration, jerk, ijp_point, ijp_jerk) =
            (maybe(), maybe(), maybe(), maybe(), maybe(), maybe());
        let (second_order_axis, central_point, second_order_sliding_velocity) =
            (maybe(), maybe(), maybe());
        let always = |x: Option<Py<PyArrayDyn<f64>>>, name: &str| {
            x.ok_or_else(|| errors::value(format!("landmark_kinematics: {name} missing")))
        };
        Ok(Self {
            centroid: always(centroid, "centroid")?,
            omega: always(omega, "omega")?,
            isa_point: always(isa_point, "isa_point")?,
            isa_direction,
            isa_sliding_velocity: always(isa_sliding_velocity, "isa_sliding_velocity")?,
            alpha: always(alpha, "alpha")?,
            iap_point: always(iap_point, "iap_point")?,
            iap_acceleration: always(iap_acceleration, "iap_acceleration")?,
            jerk: always(jerk, "jerk")?,
            ijp_point: always(ijp_point, "ijp_point")?,
            ijp_jerk: always(ijp_jerk, "ijp_jerk")?,
            second_order_axis,
            central_point,
            second_order_sliding_velocity,
        })
    }
}

#[pymethods]
impl LandmarkKinematics {
    fn __repr__(&self, py: Python<'_>) -> String {
        let omega = self
            .omega
            .bind(py)
            .repr()
            .map(|r| r.to_string())
            .unwrap_or_default();
        format!("LandmarkKinematics(omega={omega})")
    }
}

fn tolerances(
    min_isotropy: Option<&Bound<'_, PyAny>>,
    zero_rate: Option<&Bound<'_, PyAny>>,
) -> PyResult<LandmarkTolerances> {
    let mut tol = LandmarkTolerances::new();
    if let Some(x) = min_isotropy.filter(|x| !x.is_none()) {
        let x = arrays::scalar(x, "landmark_kinematics: min_isotropy")?;
        if !(0.0..=1.0).contains(&x) {
            return Err(errors::value(format!(
                "landmark_kinematics: min_isotropy = {x}: must be in [0, 1]"
            )));
        }
        tol = tol.with_min_isotropy(x);
    }
    if let Some(x) = zero_rate.filter(|x| !x.is_none()) {
        let x = arrays::scalar(x, "landmark_kinematics: zero_rate")?;
        if !(x.is_finite() && x >= 0.0) {
            return Err(errors::value(format!(
                "landmark_kinematics: zero_rate = {x}: must be finite and non-negative"
            )));
        }
        tol = tol.with_zero_rate(x);
    }
    Ok(tol)
}

/// landmark_kinematics(f, r, rd=None, rdd=None, rddd=None, *, min_isotropy=None,
///     zero_rate=None) -> LandmarkKinematics
///
/// Rigid-body kinematics from K landmarks (Sommer's lm2kin3d): weights f (K,) (0 = missing
/// landmark), positions r, velocities rd, accelerations rdd and jerks rddd, each (K, 3) for
/// one instant or (T, K, 3) for a time series (then f may be (T, K)). A missing derivative
/// is taken as zero. Units are free but consistent.
#[pyfunction]
#[pyo3(signature = (f, r, rd=None, rdd=None, rddd=None, *, min_isotropy=None, zero_rate=None))]
#[allow(clippy::too_many_arguments)]
pub fn landmark_kinematics<'py>(
    py: Python<'py>,
    f: &Bound<'py, PyAny>,
    r: &Bound<'py, PyAny>,
    rd: Option<&Bound<'py, PyAny>>,
    rdd: Option<&Bound<'py, PyAny>>,
    rddd: Option<&Bound<'py, PyAny>>,
    min_isotropy: Option<&Bound<'py, PyAny>>,
    zero_rate: Option<&Bound<'py, PyAny>>,
) -> PyResult<LandmarkKinematics> {
    const WHAT: &str = "landmark_kinematics";
    guard(WHAT, || {
        let tol = tolerances(min_isotropy, zero_rate)?;
        let r = input(r, "landmark_kinematics: r")?;
        let batch = r.shape().len() == 3;
        let shape = if batch {
            r.expect(&[(None, "T"), (None, "K"), (Some(3), "")])?
        } else {
            r.expect(&[(None, "K"), (Some(3), "")])?
        };
        let (t, k) = if batch {
            (shape[0], shape[1])
        } else {
            (1, shape[0])
        };
        let zeros = vec![Vector3::<f64>::zeros(); t * k];
        let derivs: Vec<Option<Input<'py>>> = [("rd", rd), ("rdd", rdd), ("rddd", rddd)]
            .into_iter()
            .map(|(name, obj)| {
                obj.filter(|o| !o.is_none())
                    .map(|o| {
                        let a = input(o, &format!("{WHAT}: {name}"))?;
                        a.expect(&shape.iter().map(|d| (Some(*d), "")).collect::<Vec<_>>())?;
                        Ok(a)
                    })
                    .transpose()
            })
            .collect::<PyResult<_>>()?;
        let view = |a: &Option<Input<'py>>| -> Vec<Vector3<f64>> {
            match a {
                Some(a) => a.vectors3().to_vec(),
                None => Vec::new(),
            }
        };
        let (v1, v2, v3) = (view(&derivs[0]), view(&derivs[1]), view(&derivs[2]));
        let pick =
            |v: &'_ [Vector3<f64>], i: usize| -> bool { derivs[i].is_some() && v.len() == t * k };
        let rd_s: &[Vector3<f64>] = if pick(&v1, 0) { &v1 } else { &zeros };
        let rdd_s: &[Vector3<f64>] = if pick(&v2, 1) { &v2 } else { &zeros };
        let rddd_s: &[Vector3<f64>] = if pick(&v3, 2) { &v3 } else { &zeros };
        let fw = input(f, "landmark_kinematics: f")?;
        let weights: Vec<f64> = if fw.shape().len() == 1 {
            fw.expect(&[(Some(k), "K")])?;
            let w = fw.data();
            (0..t).flat_map(|_| w.iter().copied()).collect()
        } else if batch {
            fw.expect(&[(Some(t), "T"), (Some(k), "K")])?;
            fw.to_vec()
        } else {
            // (T, K) weights need (T, K, 3) data: this reports the shape expected.
            fw.expect(&[(Some(k), "K")])?;
            Vec::new()
        };
        let pos = r.vectors3();
        let li = LandmarkInput::new(&weights, pos, rd_s, rdd_s, rddd_s);
        if !batch {
            let kin = errors::detach(py, WHAT, || landmark_kinematics_with(&li, &tol))?
                .map_err(|e| errors::landmark(WHAT, None, &e))?;
            let fields = FIELDS
                .iter()
                .map(|g| {
                    g.get(&kin)
                        .map(|v| arrays::vector3(py, &v).map(Bound::unbind))
                        .transpose()
                })
                .collect::<PyResult<Vec<_>>>()?;
            return LandmarkKinematics::from_fields(fields);
        }
        if k == 0 {
            return Err(errors::err(
                errors::Kind::Degenerate,
                format!("{WHAT}: no landmarks (K = 0); at least 3 are needed"),
            ));
        }
        let results = errors::detach(py, WHAT, || landmark_kinematics_batch(k, &li, &tol))?
            .map_err(|e| errors::landmark(WHAT, None, &e))?;
        let mut kins = Vec::with_capacity(t);
        for (i, res) in results.into_iter().enumerate() {
            kins.push(res.map_err(|e| errors::landmark(WHAT, Some(i), &e))?);
        }
        let fields = FIELDS
            .iter()
            .map(|g| {
                let values: Vec<f64> = kins
                    .iter()
                    .flat_map(|kin| {
                        let v = g.get(kin).unwrap_or_else(|| Vector3::repeat(f64::NAN));
                        [v.x, v.y, v.z]
                    })
                    .collect();
                arrays::from_values(py, &[t, 3], values).map(|a| Some(a.unbind()))
            })
            .collect::<PyResult<Vec<_>>>()?;
        LandmarkKinematics::from_fields(fields)
    })
}
