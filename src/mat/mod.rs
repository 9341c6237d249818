//! MAT-file input/output: the toolbox's `Segment.mat` / `Joint.mat` format and plain arrays.
//!
//! * [`load_trial`] / [`load_trial_dir`] read the toolbox's input format into a [`Trial`];
//!   [`save_trial`] / [`save_trial_dir`] write it back (bit-exact round trip).
//! * [`read_arrays`] / [`write_arrays`] read and write plain numeric arrays ([`MatArray`],
//!   column-major with MATLAB dimensions), e.g. the reference outputs of the toolbox.
//! * [`read_values`] / [`write_values`] do the same for struct arrays ([`MatValue`]).
//!
//! Files are MAT 5 (what MATLAB writes with `-v6` or `-v7`, Octave with `-v6`/`-v7`, scipy
//! with `savemat`), compressed or not, either byte order. MAT v7.3 (HDF5) and v4 are not
//! supported. Written files are little-endian, zlib-compressed (as `-v7`), readable by
//! MATLAB, Octave and `scipy.io.loadmat`.
//!
//! # Layout
//! MATLAB arrays are column-major: element `(r, c, k)` of an `R x C x n` array is
//! `data[r + R (c + C k)]`. A series of `R x C` matrices over `n` frames is therefore the
//! frames' column-major matrices one after the other, which is how nalgebra stores a
//! `&[SMatrix<f64, R, C>]`. MATLAB drops trailing singleton dimensions: a `3 x 1 x n` array
//! with `n = 1` has dimensions `3 x 1`, and every conversion here accepts that.
//!
//! # Robustness
//! Nothing here panics on a malformed file: the header, every element's size and every
//! array's value count are checked before the values are decoded (with `matrw`), and a
//! panic of the decoder, should one remain, is caught ([`std::panic::catch_unwind`]) and
//! reported as [`MatError::NotMat`]. That guard needs the default `panic = "unwind"`; the
//! panic message is still printed by the panic hook.
//!
//! ```no_run
//! let trial = kid3d::mat::load_trial_dir("data/gait")?;
//! assert_eq!(trial.segments.len(), 5);
//! let refs = kid3d::mat::read_arrays("reference/gait_ESF.mat")?;
//! let t = refs["gait__ESF__Segment2__T"].to_matrices4().expect("4x4xn");
//! assert_eq!(t.len(), trial.n_frames());
//! # Ok::<(), kid3d::mat::MatError>(())
//! ```

mod container;
mod trial;
mod writer;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use matrw::{MatVariable, MatlabType};
use nalgebra::{Matrix3, Matrix4, SMatrix, Vector3, Vector4};

use crate::NaturalCoordinates;
use crate::natcoord::NatCoordError;

pub use trial::{load_trial, load_trial_dir, save_trial, save_trial_dir};

#[cfg(doc)]
use crate::Trial;

/// What went wrong reading or writing a MAT-file. Every variant names the file; field
/// names are MATLAB-style, with 1-based indices (`Segment(3).rM`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MatError {
    /// The file cannot be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// Not a MAT 5 file, or a truncated, corrupt or unsupported one.
    #[error("{}: not a readable MAT-file: {reason}", path.display())]
    NotMat {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The file has no variable of that name.
    #[error("{}: no variable `{name}`", path.display())]
    MissingVariable {
        /// The file.
        path: PathBuf,
        /// The variable looked for.
        name: String,
    },
    /// A struct element lacks a field.
    #[error(
        "{}: {variable}({}) has no field `{field}` (element index {index}, 0-based)",
        path.display(),
        index + 1
    )]
    MissingField {
        /// The file.
        path: PathBuf,
        /// The struct variable (`Segment`, `Joint`).
        variable: String,
        /// The element, 0-based (`Segment(3)` is index 2).
        index: usize,
        /// The field looked for.
        field: String,
    },
    /// A value has the wrong dimensions.
    #[error("{}: {field}: expected {expected}, got {}", path.display(), dims_string(got))]
    Shape {
        /// The file.
        path: PathBuf,
        /// The value, MATLAB-style (`Segment(2).Is`).
        field: String,
        /// The dimensions expected, MATLAB-style (`3x1xn`).
        expected: String,
        /// The dimensions found (MATLAB order).
        got: Vec<usize>,
    },
    /// A series does not have the trial's number of frames.
    #[error("{}: {field}: expected {expected} frames, got {got}", path.display())]
    FrameCount {
        /// The file.
        path: PathBuf,
        /// The series, MATLAB-style (`Segment(4).Q`, `Joint(1).F`).
        field: String,
        /// The trial's number of frames (that of `Segment(1).Q`).
        expected: usize,
        /// The series' number of frames.
        got: usize,
    },
    /// A value has the wrong type (a struct where an array was expected, `char` data, a
    /// complex array, ...).
    #[error("{}: {field}: expected {expected}, got {got}", path.display())]
    Type {
        /// The file.
        path: PathBuf,
        /// The value, MATLAB-style.
        field: String,
        /// The type expected.
        expected: String,
        /// The type found.
        got: String,
    },
    /// A value cannot be written (an invalid MATLAB name, data that does not match its
    /// dimensions, ...).
    #[error("{}: cannot write {field}: {reason}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The variable or field.
        field: String,
        /// Why.
        reason: String,
    },
    /// The data read do not make a valid [`Trial`].
    #[error("{}: {source}", path.display())]
    Trial {
        /// The file (the segment file).
        path: PathBuf,
        /// The data model's error.
        source: NatCoordError,
    },
}

/// Dimensions as MATLAB prints them: `12x1x131`.
pub(crate) fn dims_string(dims: &[usize]) -> String {
    if dims.is_empty() {
        return "[]".into();
    }
    dims.iter()
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join("x")
}

/// A real numeric array: MATLAB dimensions and column-major values (element
/// `(i0, i1, i2, ...)` at `i0 + d0 (i1 + d1 (i2 + ...))`).
///
/// Dimensions are kept as MATLAB keeps them: at least two, no trailing singleton beyond the
/// second (`3 x 1 x 1` is `3 x 1`). Equality (`==`) is that of `f64`, so NaN differs from
/// itself; [`MatArray::bits_eq`] compares bit patterns.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct MatArray {
    /// Dimensions, MATLAB order.
    pub dims: Vec<usize>,
    /// Values, column-major; `data.len()` is the product of `dims`.
    pub data: Vec<f64>,
}

/// Frames of an `rows x cols x n` array (`rows x cols` alone is one frame). With
/// `series_2d`, a 2-D `rows x n` array is also `n` frames of `rows x 1`.
fn frames_of(dims: &[usize], rows: usize, cols: usize, series_2d: bool) -> Option<usize> {
    match *dims {
        [r, c] if r == rows && c == cols => Some(1),
        [r, c, n] if r == rows && c == cols => Some(n),
        [r, n] if series_2d && cols == 1 && r == rows => Some(n),
        _ => None,
    }
}

impl MatArray {
    /// Builds an array; dimensions are brought to MATLAB's form (see the type's doc).
    ///
    /// # Panics
    /// If `data.len()` is not the product of `dims`; see [`MatArray::try_new`].
    pub fn new(dims: Vec<usize>, data: Vec<f64>) -> Self {
        let n = data.len();
        Self::try_new(dims.clone(), data).unwrap_or_else(|| {
            panic!(
                "MatArray::new: {n} values for dimensions {}",
                dims_string(&dims)
            )
        })
    }

    /// Builds an array, `None` if `data.len()` is not the product of `dims`.
    pub fn try_new(dims: Vec<usize>, data: Vec<f64>) -> Option<Self> {
        (dims.iter().product::<usize>() == data.len()).then(|| Self {
            dims: writer::canonical_dims(&dims),
            data,
        })
    }

    /// A 1x1 array.
    pub fn scalar(x: f64) -> Self {
        Self::new(vec![1, 1], vec![x])
    }

    /// An `R x C` array from one matrix.
    pub fn from_matrix<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Self {
        Self::new(vec![R, C], m.as_slice().to_vec())
    }

    /// An `R x C x n` array from a series of matrices (frame-major).
    pub fn from_series<const R: usize, const C: usize>(series: &[SMatrix<f64, R, C>]) -> Self {
        let data = series.iter().flat_map(|m| m.iter().copied()).collect();
        Self::new(vec![R, C, series.len()], data)
    }

    /// A `1 x 1 x n` array from one value per frame.
    pub fn from_scalars(x: &[f64]) -> Self {
        Self::new(vec![1, 1, x.len()], x.to_vec())
    }

    /// A `3 x 1 x n` array from vectors.
    pub fn from_vectors3(v: &[Vector3<f64>]) -> Self {
        Self::from_series(v)
    }

    /// A `4 x 1 x n` array from vectors (quaternions: `[q0; q1; q2; q3]`).
    pub fn from_vec4(v: &[Vector4<f64>]) -> Self {
        Self::from_series(v)
    }

    /// A `3 x 3 x n` array from matrices.
    pub fn from_matrices3(m: &[Matrix3<f64>]) -> Self {
        Self::from_series(m)
    }

    /// A `4 x 4 x n` array from matrices.
    pub fn from_matrices4(m: &[Matrix4<f64>]) -> Self {
        Self::from_series(m)
    }

    /// A `3 x m x n` array from a segment's `m` markers over `n` frames (the toolbox's
    /// `rM`; frame-major positions, so the data is already in MATLAB's column order).
    pub fn from_markers(m: &crate::Markers) -> Self {
        let n = m.positions.len().checked_div(m.n_markers).unwrap_or(0);
        let data = m.positions.iter().flat_map(|p| p.iter().copied()).collect();
        Self::new(vec![3, m.n_markers, n], data)
    }

    /// A `12 x 1 x n` array from natural coordinates (`[u; rP; rD; w]` per frame).
    pub fn from_coordinates(q: &[NaturalCoordinates]) -> Self {
        Self::new(
            vec![12, 1, q.len()],
            NaturalCoordinates::as_flat(q).to_vec(),
        )
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// True when the array holds no value (some dimension is 0).
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// True when both arrays have the same dimensions and bit-identical values (NaN
    /// equals NaN of the same payload; 0.0 differs from -0.0).
    pub fn bits_eq(&self, other: &MatArray) -> bool {
        self.dims == other.dims
            && self.data.len() == other.data.len()
            && self
                .data
                .iter()
                .zip(&other.data)
                .all(|(a, b)| a.to_bits() == b.to_bits())
    }

    /// Number of frames when the array is a series of `rows x cols` matrices, i.e.
    /// `rows x cols x n` (`rows x cols` is one frame); for `cols = 1`, a 2-D `rows x n`
    /// array is also accepted. `None` for any other shape.
    pub fn n_frames(&self, rows: usize, cols: usize) -> Option<usize> {
        frames_of(&self.dims, rows, cols, true)
    }

    /// The series of `R x C` matrices held by an `R x C x n` array (see
    /// [`MatArray::n_frames`] for the shapes accepted); `None` for another shape.
    pub fn to_series<const R: usize, const C: usize>(&self) -> Option<Vec<SMatrix<f64, R, C>>> {
        self.n_frames(R, C)?;
        Some(
            self.data
                .chunks_exact(R * C)
                .map(SMatrix::<f64, R, C>::from_column_slice)
                .collect(),
        )
    }

    /// The one `R x C` matrix of an `R x C` array; `None` for another shape.
    pub fn to_matrix<const R: usize, const C: usize>(&self) -> Option<SMatrix<f64, R, C>> {
        (self.dims == [R, C]).then(|| SMatrix::<f64, R, C>::from_column_slice(&self.data))
    }

    /// The value of a 1x1 array; `None` for another shape.
    pub fn to_scalar(&self) -> Option<f64> {
        (self.dims == [1, 1]).then(|| self.data[0])
    }

    /// One value per frame from a `1 x 1 x n`, `1 x n` or `n x 1` array.
    pub fn to_scalars(&self) -> Option<Vec<f64>> {
        match *self.dims {
            [1, _] | [_, 1] | [1, 1, _] => Some(self.data.clone()),
            _ => None,
        }
    }

    /// Vectors from a `3 x 1 x n` or `1 x 3 x n` array (also `3 x n`, `3 x 1`, `1 x 3`).
    pub fn to_vectors3(&self) -> Option<Vec<Vector3<f64>>> {
        if self.dims.len() == 3 && self.dims[..2] == [1, 3] || self.dims == [1, 3] {
            return Some(
                self.data
                    .chunks_exact(3)
                    .map(Vector3::from_column_slice)
                    .collect(),
            );
        }
        self.to_series::<3, 1>()
    }

    /// Vectors from a `4 x 1 x n` or `1 x 4 x n` array (also `4 x n`, `4 x 1`, `1 x 4`).
    pub fn to_vec4(&self) -> Option<Vec<Vector4<f64>>> {
        if self.dims.len() == 3 && self.dims[..2] == [1, 4] || self.dims == [1, 4] {
            return Some(
                self.data
                    .chunks_exact(4)
                    .map(Vector4::from_column_slice)
                    .collect(),
            );
        }
        self.to_series::<4, 1>()
    }

    /// Matrices from a `3 x 3 x n` array (`3 x 3` is one frame).
    pub fn to_matrices3(&self) -> Option<Vec<Matrix3<f64>>> {
        self.to_series::<3, 3>()
    }

    /// Matrices from a `4 x 4 x n` array (`4 x 4` is one frame).
    pub fn to_matrices4(&self) -> Option<Vec<Matrix4<f64>>> {
        self.to_series::<4, 4>()
    }

    /// Natural coordinates from a `12 x 1 x n` array (also `12 x n`, `12 x 1`).
    pub fn to_coordinates(&self) -> Option<Vec<NaturalCoordinates>> {
        self.n_frames(12, 1)?;
        Some(
            self.data
                .chunks_exact(12)
                .map(NaturalCoordinates::from_slice)
                .collect(),
        )
    }
}

/// A MAT-file value: a real numeric array or a struct array (what this crate reads and
/// writes; other classes are read as [`MatValue::Unsupported`]).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum MatValue {
    /// A real numeric array (integer and single classes are converted to `f64`; `logical`
    /// to 0 and 1). Written as `double`.
    Array(MatArray),
    /// A struct array.
    Struct {
        /// Dimensions, MATLAB order (`1 x 5` for `Segment`).
        dims: Vec<usize>,
        /// Field names, in order.
        fields: Vec<String>,
        /// The elements, column-major, each one value per field in the order of `fields`.
        elements: Vec<Vec<MatValue>>,
    },
    /// A value of another class (`char`, `cell`, `sparse`, complex, objects, ...): read, not
    /// decoded; cannot be written.
    Unsupported {
        /// Its MATLAB class (`char`, `cell`, `complex double`, ...).
        class: String,
    },
}

impl MatValue {
    /// The array, if this is one.
    pub fn as_array(&self) -> Option<&MatArray> {
        match self {
            MatValue::Array(a) => Some(a),
            _ => None,
        }
    }

    /// The value of field `field` of struct element `index` (0-based, column-major).
    pub fn field(&self, index: usize, field: &str) -> Option<&MatValue> {
        match self {
            MatValue::Struct {
                fields, elements, ..
            } => {
                let j = fields.iter().position(|f| f == field)?;
                elements.get(index)?.get(j)
            }
            _ => None,
        }
    }

    /// MATLAB's name of the value's class (`double`, `struct`, or the unsupported class).
    pub fn class_name(&self) -> &str {
        match self {
            MatValue::Array(_) => "double",
            MatValue::Struct { .. } => "struct",
            MatValue::Unsupported { class } => class,
        }
    }
}

fn class_of_type(t: &MatlabType) -> &'static str {
    match t {
        MatlabType::U8(_) => "uint8",
        MatlabType::I8(_) => "int8",
        MatlabType::U16(_) => "uint16",
        MatlabType::I16(_) => "int16",
        MatlabType::U32(_) => "uint32",
        MatlabType::I32(_) => "int32",
        MatlabType::U64(_) => "uint64",
        MatlabType::I64(_) => "int64",
        MatlabType::F32(_) => "single",
        MatlabType::F64(_) => "double",
        MatlabType::UTF8(_) | MatlabType::UTF16(_) => "char",
        MatlabType::BOOL(_) => "logical",
    }
}

/// Values as `f64` (`None` for character data).
fn to_f64(t: MatlabType) -> Option<Vec<f64>> {
    fn conv<T: Copy>(v: Vec<T>, f: impl Fn(T) -> f64) -> Option<Vec<f64>> {
        Some(v.into_iter().map(f).collect())
    }
    match t {
        MatlabType::F64(v) => Some(v),
        MatlabType::F32(v) => conv(v, f64::from),
        MatlabType::U8(v) => conv(v, f64::from),
        MatlabType::I8(v) => conv(v, f64::from),
        MatlabType::U16(v) => conv(v, f64::from),
        MatlabType::I16(v) => conv(v, f64::from),
        MatlabType::U32(v) => conv(v, f64::from),
        MatlabType::I32(v) => conv(v, f64::from),
        MatlabType::U64(v) => conv(v, |x| x as f64),
        MatlabType::I64(v) => conv(v, |x| x as f64),
        MatlabType::BOOL(v) => conv(v, |x| if x { 1.0 } else { 0.0 }),
        MatlabType::UTF8(_) | MatlabType::UTF16(_) => None,
    }
}

/// Converts a decoded `matrw` value.
fn from_matrw(v: MatVariable) -> MatValue {
    match v {
        MatVariable::NumericArray(a) => {
            let class = class_of_type(&a.value);
            if a.value_cmp.is_some() {
                return MatValue::Unsupported {
                    class: format!("complex {class}"),
                };
            }
            let dims = a.dim;
            match to_f64(a.value) {
                Some(data) => match MatArray::try_new(dims, data) {
                    Some(arr) => MatValue::Array(arr),
                    None => MatValue::Unsupported {
                        class: format!("{class} (inconsistent dimensions)"),
                    },
                },
                None => MatValue::Unsupported {
                    class: class.into(),
                },
            }
        }
        MatVariable::Structure(s) => {
            let fields = s.fieldnames();
            let element = s.value.into_values().map(from_matrw).collect();
            MatValue::Struct {
                dims: vec![1, 1],
                fields,
                elements: vec![element],
            }
        }
        MatVariable::StructureArray(sa) => {
            let fields = sa.fieldnames();
            let dims = writer::canonical_dims(&sa.dim);
            let n: usize = dims.iter().product();
            let mut elements: Vec<Vec<MatValue>> = sa
                .value
                .into_iter()
                .map(|e| match e {
                    MatVariable::Structure(mut s) => fields
                        .iter()
                        .map(|f| {
                            s.take(f).map_or(
                                MatValue::Unsupported {
                                    class: "missing".into(),
                                },
                                from_matrw,
                            )
                        })
                        .collect(),
                    _ => Vec::new(),
                })
                .collect();
            if fields.is_empty() {
                elements = vec![Vec::new(); n];
            }
            MatValue::Struct {
                dims,
                fields,
                elements,
            }
        }
        MatVariable::CellArray(_) => MatValue::Unsupported {
            class: "cell".into(),
        },
        MatVariable::SparseArray(_) => MatValue::Unsupported {
            class: "sparse".into(),
        },
        _ => MatValue::Unsupported {
            class: "unsupported".into(),
        },
    }
}

/// Reads and takes apart a file.
fn open(path: &Path) -> Result<container::Container, MatError> {
    let bytes = std::fs::read(path).map_err(|source| MatError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    container::Container::parse(&bytes).map_err(|reason| MatError::NotMat {
        path: path.to_path_buf(),
        reason,
    })
}

/// Decodes one element into a [`MatValue`]: `char`, `cell`, `sparse`, complex and object
/// variables are [`MatValue::Unsupported`] without being decoded.
fn decode(
    path: &Path,
    file: &container::Container,
    e: &container::Element,
) -> Result<MatValue, MatError> {
    use container::{class, flag};
    let decodable = e.class == class::STRUCT || class::is_numeric(e.class);
    if !decodable || e.flags & flag::COMPLEX != 0 {
        let mut name = class::name(e.class).to_string();
        if e.flags & flag::COMPLEX != 0 {
            name = format!("complex {name}");
        }
        return Ok(MatValue::Unsupported { class: name });
    }
    let v = file.decode(e).map_err(|reason| MatError::NotMat {
        path: path.to_path_buf(),
        reason,
    })?;
    Ok(from_matrw(v))
}

/// Reads one variable of a MAT-file.
///
/// # Errors
/// [`MatError::Io`], [`MatError::NotMat`] (not a MAT 5 file, truncated, corrupt),
/// [`MatError::MissingVariable`].
pub fn read_value(path: impl AsRef<Path>, name: &str) -> Result<MatValue, MatError> {
    let path = path.as_ref();
    let file = open(path)?;
    let e = file.find(name).ok_or_else(|| MatError::MissingVariable {
        path: path.to_path_buf(),
        name: name.to_string(),
    })?;
    decode(path, &file, e)
}

/// Reads every variable of a MAT-file, by name (a name repeated in the file: the first).
///
/// # Errors
/// [`MatError::Io`], [`MatError::NotMat`].
pub fn read_values(path: impl AsRef<Path>) -> Result<BTreeMap<String, MatValue>, MatError> {
    let path = path.as_ref();
    let file = open(path)?;
    let mut out = BTreeMap::new();
    for e in &file.elements {
        if !out.contains_key(&e.name) {
            out.insert(e.name.clone(), decode(path, &file, e)?);
        }
    }
    Ok(out)
}

/// Decodes every variable of a MAT-file held in memory, by name (as [`read_values`];
/// `name` stands for the file in error messages). The fuzz target of the MAT reader calls
/// this.
///
/// # Errors
/// [`MatError::NotMat`] (not a MAT 5 file, truncated, corrupt).
pub fn read_values_from_bytes(
    bytes: &[u8],
    name: impl AsRef<Path>,
) -> Result<BTreeMap<String, MatValue>, MatError> {
    let path = name.as_ref();
    let file = container::Container::parse(bytes).map_err(|reason| MatError::NotMat {
        path: path.to_path_buf(),
        reason,
    })?;
    let mut out = BTreeMap::new();
    for e in &file.elements {
        if !out.contains_key(&e.name) {
            out.insert(e.name.clone(), decode(path, &file, e)?);
        }
    }
    Ok(out)
}

/// Reads every real numeric variable of a MAT-file (as `f64`, whatever its numeric class;
/// `logical` as 0 and 1), by name. Structs, cells, `char`, sparse, complex and object
/// variables are skipped.
///
/// # Errors
/// [`MatError::Io`], [`MatError::NotMat`] (not a MAT 5 file, truncated, corrupt).
pub fn read_arrays(path: impl AsRef<Path>) -> Result<BTreeMap<String, MatArray>, MatError> {
    let path = path.as_ref();
    let file = open(path)?;
    let mut out = BTreeMap::new();
    for e in &file.elements {
        if !container::class::is_numeric(e.class) || out.contains_key(&e.name) {
            continue;
        }
        if let MatValue::Array(a) = decode(path, &file, e)? {
            out.insert(e.name.clone(), a);
        }
    }
    Ok(out)
}

/// Encodes and writes variables (compressed or not).
fn write_file(path: &Path, vars: &[(&str, &MatValue)], compress: bool) -> Result<(), MatError> {
    let mut out = writer::header();
    for (name, value) in vars {
        writer::variable(&mut out, name, value, compress).map_err(|(field, reason)| {
            MatError::Invalid {
                path: path.to_path_buf(),
                field,
                reason,
            }
        })?;
    }
    std::fs::write(path, out).map_err(|source| MatError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes variables (arrays and struct arrays) to a MAT-file, zlib-compressed (as
/// MATLAB's `-v7`). The file is replaced.
///
/// # Errors
/// [`MatError::Invalid`] for a name that is not a valid MATLAB name, an array whose data do
/// not match its dimensions, a struct whose elements do not match its dimensions or fields,
/// or a [`MatValue::Unsupported`]; [`MatError::Io`].
pub fn write_values(path: impl AsRef<Path>, vars: &[(&str, &MatValue)]) -> Result<(), MatError> {
    write_file(path.as_ref(), vars, true)
}

/// Writes variables like [`write_values`], uncompressed (as MATLAB's `-v6`).
///
/// # Errors
/// As [`write_values`].
pub fn write_values_uncompressed(
    path: impl AsRef<Path>,
    vars: &[(&str, &MatValue)],
) -> Result<(), MatError> {
    write_file(path.as_ref(), vars, false)
}

/// Writes plain double arrays to a MAT-file, zlib-compressed. The file is replaced.
///
/// # Errors
/// [`MatError::Invalid`] for an invalid MATLAB name or data that do not match their
/// dimensions; [`MatError::Io`].
pub fn write_arrays(path: impl AsRef<Path>, arrays: &[(&str, &MatArray)]) -> Result<(), MatError> {
    let values: Vec<(&str, MatValue)> = arrays
        .iter()
        .map(|(n, a)| (*n, MatValue::Array((*a).clone())))
        .collect();
    let refs: Vec<(&str, &MatValue)> = values.iter().map(|(n, v)| (*n, v)).collect();
    write_file(path.as_ref(), &refs, true)
}
