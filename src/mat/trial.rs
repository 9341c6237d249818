//! The toolbox's input format: `Segment.mat` (`Segment`, a struct array with fields `Q`, `m`,
//! `rCs`, `Is`, `rM`) and `Joint.mat` (`Joint`, a struct array whose first element holds the
//! ground wrench `F`, `M`).

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use super::{MatArray, MatError, MatValue, read_value, write_values};
use crate::{InertialParameters, Markers, Segment, Trial};

/// The fields of `Segment`, in the order written.
const SEGMENT_FIELDS: [&str; 5] = ["Q", "m", "rCs", "Is", "rM"];

/// A struct variable read from a file, with what is needed to name its parts in errors.
struct StructVar {
    path: PathBuf,
    name: &'static str,
    dims: Vec<usize>,
    fields: Vec<String>,
    elements: Vec<Vec<MatValue>>,
}

impl StructVar {
    fn read(path: &Path, name: &'static str) -> Result<Self, MatError> {
        match read_value(path, name)? {
            MatValue::Struct {
                dims,
                fields,
                elements,
            } => Ok(Self {
                path: path.to_path_buf(),
                name,
                dims,
                fields,
                elements,
            }),
            other => Err(MatError::Type {
                path: path.to_path_buf(),
                field: name.into(),
                expected: "a struct array".into(),
                got: other.class_name().to_string(),
            }),
        }
    }

    /// `Segment(3).rM` for element index 2.
    fn label(&self, index: usize, field: &str) -> String {
        format!("{}({}).{field}", self.name, index + 1)
    }

    fn shape(&self, index: usize, field: &str, expected: &str, got: &[usize]) -> MatError {
        MatError::Shape {
            path: self.path.clone(),
            field: self.label(index, field),
            expected: expected.into(),
            got: got.to_vec(),
        }
    }

    fn frames(&self, index: usize, field: &str, expected: usize, got: usize) -> MatError {
        MatError::FrameCount {
            path: self.path.clone(),
            field: self.label(index, field),
            expected,
            got,
        }
    }

    /// Field `field` of element `index`, a real numeric array.
    fn array(&self, index: usize, field: &str) -> Result<&MatArray, MatError> {
        let missing = || MatError::MissingField {
            path: self.path.clone(),
            variable: self.name.into(),
            index,
            field: field.into(),
        };
        let j = self
            .fields
            .iter()
            .position(|f| f == field)
            .ok_or_else(missing)?;
        let v = self
            .elements
            .get(index)
            .and_then(|e| e.get(j))
            .ok_or_else(missing)?;
        v.as_array().ok_or_else(|| MatError::Type {
            path: self.path.clone(),
            field: self.label(index, field),
            expected: "a real numeric array".into(),
            got: v.class_name().to_string(),
        })
    }
}

/// Reads a trial: `Segment` from `segment_path`, the ground (or wheel) wrench
/// `Joint(1).F`, `Joint(1).M` from `joint_path`.
///
/// Fields are found by name (their order does not matter; other fields are ignored). Each
/// `Segment(i)` needs `Q` (`12x1xn`; `12xn` is accepted), `m` (`1x1`), `rCs` (`3x1`), `Is`
/// (`3x3`) and `rM` (`3 x markers x n`); `m`, `rCs`, `Is` either all empty (the force
/// plate or wheel: `inertial` is `None`) or all present; `rM` empty when there are no
/// markers. `Joint` needs `F` and `M`, `3x1xn`. Every series must have the frame count of
/// `Segment(1).Q`. Values are taken as they are: NaN (the wheel's `rD`) is valid here.
///
/// # Errors
/// [`MatError::Io`], [`MatError::NotMat`], [`MatError::MissingVariable`] (no `Segment` or
/// `Joint`), [`MatError::Type`] (not a struct, a non-numeric field),
/// [`MatError::MissingField`], [`MatError::Shape`] (including partially present inertial
/// parameters and an empty `Segment` or `Joint`), [`MatError::FrameCount`].
pub fn load_trial(
    segment_path: impl AsRef<Path>,
    joint_path: impl AsRef<Path>,
) -> Result<Trial, MatError> {
    let seg = StructVar::read(segment_path.as_ref(), "Segment")?;
    if seg.elements.is_empty() {
        return Err(MatError::Shape {
            path: seg.path.clone(),
            field: "Segment".into(),
            expected: "a non-empty struct array".into(),
            got: seg.dims.clone(),
        });
    }
    let mut n = None;
    let mut segments = Vec::with_capacity(seg.elements.len());
    for i in 0..seg.elements.len() {
        let q = seg.array(i, "Q")?;
        let q = q
            .to_coordinates()
            .ok_or_else(|| seg.shape(i, "Q", "12x1xn", &q.dims))?;
        let n = *n.get_or_insert(q.len());
        if q.len() != n {
            return Err(seg.frames(i, "Q", n, q.len()));
        }
        let inertial = inertial(&seg, i)?;
        let markers = markers(&seg, i, n)?;
        segments.push(Segment {
            q,
            inertial,
            markers,
        });
    }
    let n = n.unwrap_or(0);

    let joint = StructVar::read(joint_path.as_ref(), "Joint")?;
    if joint.elements.is_empty() {
        return Err(MatError::Shape {
            path: joint.path.clone(),
            field: "Joint".into(),
            expected: "a non-empty struct array".into(),
            got: joint.dims.clone(),
        });
    }
    let wrench = |field: &str| -> Result<Vec<Vector3<f64>>, MatError> {
        let a = joint.array(0, field)?;
        let v = match a.dims[..] {
            [3, 1] | [3, 1, _] | [3, _] => a.to_vectors3(),
            _ => None,
        }
        .ok_or_else(|| joint.shape(0, field, "3x1xn", &a.dims))?;
        if v.len() != n {
            return Err(joint.frames(0, field, n, v.len()));
        }
        Ok(v)
    };
    let force = wrench("F")?;
    let moment = wrench("M")?;
    Trial::new(segments, force, moment).map_err(|source| MatError::Trial {
        path: seg.path.clone(),
        source,
    })
}

/// `m`, `rCs`, `Is` of `Segment(i)`: all empty, or all of the right shape.
fn inertial(seg: &StructVar, i: usize) -> Result<Option<InertialParameters>, MatError> {
    let m = seg.array(i, "m")?;
    let rcs = seg.array(i, "rCs")?;
    let is = seg.array(i, "Is")?;
    let present = [!m.is_empty(), !rcs.is_empty(), !is.is_empty()];
    if present == [false; 3] {
        return Ok(None);
    }
    let partial = present.contains(&false);
    let expect = |what: &str| {
        if partial {
            format!("{what} (m, rCs and Is are either all empty or all present)")
        } else {
            what.to_string()
        }
    };
    let mass = m
        .to_scalar()
        .ok_or_else(|| seg.shape(i, "m", &expect("1x1"), &m.dims))?;
    let com = rcs
        .to_matrix::<3, 1>()
        .ok_or_else(|| seg.shape(i, "rCs", &expect("3x1"), &rcs.dims))?;
    let inertia = is
        .to_matrix::<3, 3>()
        .ok_or_else(|| seg.shape(i, "Is", &expect("3x3"), &is.dims))?;
    Ok(Some(InertialParameters { mass, com, inertia }))
}

/// `rM` of `Segment(i)`: empty, or `3 x m x n` (`3 x m` when `n` = 1).
fn markers(seg: &StructVar, i: usize, n: usize) -> Result<Markers, MatError> {
    let rm = seg.array(i, "rM")?;
    if rm.is_empty() && !matches!(rm.dims[..], [3, m, _] if m > 0) {
        return Ok(Markers::empty());
    }
    let (m, frames) = match rm.dims[..] {
        [3, m] if m > 0 => (m, 1),
        [3, m, k] if m > 0 => (m, k),
        _ => return Err(seg.shape(i, "rM", "3 x markers x n, or empty", &rm.dims)),
    };
    if frames != n {
        return Err(seg.frames(i, "rM", n, frames));
    }
    Ok(Markers {
        n_markers: m,
        positions: rm
            .data
            .chunks_exact(3)
            .map(Vector3::from_column_slice)
            .collect(),
    })
}

/// Reads `dir/Segment.mat` and `dir/Joint.mat` with [`load_trial`].
///
/// # Errors
/// As [`load_trial`].
pub fn load_trial_dir(dir: impl AsRef<Path>) -> Result<Trial, MatError> {
    let dir = dir.as_ref();
    load_trial(dir.join("Segment.mat"), dir.join("Joint.mat"))
}

/// Checks that every series of `trial` has `trial.n_frames()` frames (the fields are public,
/// so a `Trial` may have been built without [`Trial::new`]).
fn check_frames(trial: &Trial, segment_path: &Path, joint_path: &Path) -> Result<(), MatError> {
    let n = trial.n_frames();
    let err = |path: &Path, field: String, got: usize| MatError::FrameCount {
        path: path.to_path_buf(),
        field,
        expected: n,
        got,
    };
    for (i, s) in trial.segments.iter().enumerate() {
        if s.q.len() != n {
            return Err(err(
                segment_path,
                format!("Segment({}).Q", i + 1),
                s.q.len(),
            ));
        }
        let m = s.markers.n_markers;
        if s.markers.positions.len() != n * m {
            return Err(MatError::FrameCount {
                path: segment_path.to_path_buf(),
                field: format!("Segment({}).rM (marker positions)", i + 1),
                expected: n * m,
                got: s.markers.positions.len(),
            });
        }
    }
    if trial.grf_moment.len() != n {
        return Err(err(joint_path, "Joint(1).M".into(), trial.grf_moment.len()));
    }
    Ok(())
}

/// Writes a trial in the toolbox's format: `Segment` (a `1 x segments` struct array with
/// fields `Q`, `m`, `rCs`, `Is`, `rM`; 0x0 `[]` where the segment has no inertial parameters
/// or no markers) to `segment_path`, `Joint` (a 1x1 struct with `F`, `M`) to `joint_path`.
/// Both zlib-compressed; values bit-exact, so [`load_trial`] gives `trial` back.
///
/// # Errors
/// [`MatError::FrameCount`] if a series does not have `trial.n_frames()` frames;
/// [`MatError::Io`].
pub fn save_trial(
    trial: &Trial,
    segment_path: impl AsRef<Path>,
    joint_path: impl AsRef<Path>,
) -> Result<(), MatError> {
    let (segment_path, joint_path) = (segment_path.as_ref(), joint_path.as_ref());
    check_frames(trial, segment_path, joint_path)?;
    let empty = || MatValue::Array(MatArray::new(vec![0, 0], Vec::new()));
    let elements = trial
        .segments
        .iter()
        .map(|s| {
            let (m, rcs, is) = match &s.inertial {
                Some(p) => (
                    MatValue::Array(MatArray::scalar(p.mass)),
                    MatValue::Array(MatArray::from_matrix(&p.com)),
                    MatValue::Array(MatArray::from_matrix(&p.inertia)),
                ),
                None => (empty(), empty(), empty()),
            };
            let rm = if s.markers.n_markers == 0 {
                empty()
            } else {
                MatValue::Array(MatArray::from_markers(&s.markers))
            };
            vec![
                MatValue::Array(MatArray::from_coordinates(&s.q)),
                m,
                rcs,
                is,
                rm,
            ]
        })
        .collect::<Vec<_>>();
    let segment = MatValue::Struct {
        dims: vec![1, elements.len()],
        fields: SEGMENT_FIELDS.iter().map(|f| f.to_string()).collect(),
        elements,
    };
    let joint = MatValue::Struct {
        dims: vec![1, 1],
        fields: vec!["F".into(), "M".into()],
        elements: vec![vec![
            MatValue::Array(MatArray::from_vectors3(&trial.grf_force)),
            MatValue::Array(MatArray::from_vectors3(&trial.grf_moment)),
        ]],
    };
    write_values(segment_path, &[("Segment", &segment)])?;
    write_values(joint_path, &[("Joint", &joint)])
}

/// Writes `dir/Segment.mat` and `dir/Joint.mat` with [`save_trial`] (the directory must
/// exist).
///
/// # Errors
/// As [`save_trial`].
pub fn save_trial_dir(trial: &Trial, dir: impl AsRef<Path>) -> Result<(), MatError> {
    let dir = dir.as_ref();
    save_trial(trial, dir.join("Segment.mat"), dir.join("Joint.mat"))
}
