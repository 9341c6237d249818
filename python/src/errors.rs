//! Errors: the Python exception classes (defined in `kid3d/_errors.py`), the mapping of
//! kid3d's Rust errors onto them, and the guards that turn a Rust panic into
//! `kid3d.InternalError` instead of letting it reach Python.

use std::panic::{AssertUnwindSafe, catch_unwind};

use kid3d::mat::MatError;
use kid3d::natcoord::NatCoordError;
use kid3d::rigid::RigidError;
use kid3d::rigid::functional::FunctionalError;
use kid3d::rigid::landmarks::LandmarkError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;

/// The Python exception classes of `kid3d._errors`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `Kid3dError`.
    Base,
    /// `ShapeError(Kid3dError, ValueError)`.
    Shape,
    /// `InvalidValueError(Kid3dError, ValueError)`.
    Value,
    /// `NonFiniteError(InvalidValueError)`.
    NonFinite,
    /// `DegenerateGeometryError(Kid3dError, ValueError)`.
    Degenerate,
    /// `DTypeError(Kid3dError, TypeError)`.
    DType,
    /// `MatFileError(Kid3dError, OSError)`.
    MatFile,
    /// `MatFileNotFoundError(MatFileError, FileNotFoundError)`.
    MatFileNotFound,
    /// `C3dError(Kid3dError, OSError)`.
    C3d,
    /// `C3dFileNotFoundError(C3dError, FileNotFoundError)`.
    C3dNotFound,
    /// `C3dWarning(UserWarning)` (a warning category, not an exception).
    C3dWarning,
    /// `InternalError(Kid3dError)`.
    Internal,
}

impl Kind {
    fn class_name(self) -> &'static str {
        match self {
            Kind::Base => "Kid3dError",
            Kind::Shape => "ShapeError",
            Kind::Value => "InvalidValueError",
            Kind::NonFinite => "NonFiniteError",
            Kind::Degenerate => "DegenerateGeometryError",
            Kind::DType => "DTypeError",
            Kind::MatFile => "MatFileError",
            Kind::MatFileNotFound => "MatFileNotFoundError",
            Kind::C3d => "C3dError",
            Kind::C3dNotFound => "C3dFileNotFoundError",
            Kind::C3dWarning => "C3dWarning",
            Kind::Internal => "InternalError",
        }
    }
}

static ERRORS_MODULE: PyOnceLock<Py<PyModule>> = PyOnceLock::new();

/// The Python class of `kind`.
pub fn class<'py>(py: Python<'py>, kind: Kind) -> PyResult<Bound<'py, PyType>> {
    let module =
        ERRORS_MODULE.get_or_try_init(py, || py.import("kid3d._errors").map(Bound::unbind))?;
    Ok(module
        .bind(py)
        .getattr(kind.class_name())?
        .cast_into::<PyType>()?)
}

/// A Python exception of class `kind` with message `msg`.
pub fn err(kind: Kind, msg: impl Into<String>) -> PyErr {
    let msg = msg.into();
    Python::attach(|py| match class(py, kind) {
        Ok(cls) => PyErr::from_type(cls, msg),
        // `kid3d._errors` missing (the native module imported on its own): closest built-in.
        Err(_) => match kind {
            Kind::Internal | Kind::Base => PyRuntimeError::new_err(msg),
            Kind::C3d | Kind::C3dNotFound => pyo3::exceptions::PyOSError::new_err(msg),
            _ => PyValueError::new_err(msg),
        },
    })
}

/// `ShapeError`.
pub fn shape(msg: impl Into<String>) -> PyErr {
    err(Kind::Shape, msg)
}

/// `InvalidValueError`.
pub fn value(msg: impl Into<String>) -> PyErr {
    err(Kind::Value, msg)
}

/// `DTypeError`.
pub fn dtype(msg: impl Into<String>) -> PyErr {
    err(Kind::DType, msg)
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

fn internal(what: &str, payload: &(dyn std::any::Any + Send)) -> PyErr {
    err(
        Kind::Internal,
        format!(
            "{what}: internal error (a Rust panic), please report it: {}",
            panic_message(payload)
        ),
    )
}

/// Runs the body of a binding, turning a panic into `kid3d.InternalError` (the last line of
/// defence: the binding checks its inputs so that kid3d never panics on them).
pub fn guard<T>(what: &str, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => Err(internal(what, payload.as_ref())),
    }
}

/// Runs `f` with the GIL released (other Python threads run meanwhile), a panic turned into
/// `kid3d.InternalError`.
pub fn detach<T, F>(py: Python<'_>, what: &str, f: F) -> PyResult<T>
where
    F: FnOnce() -> T + Send,
    T: Send,
{
    match py.detach(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(v) => Ok(v),
        Err(payload) => Err(internal(what, payload.as_ref())),
    }
}

/// The Python class of a `NatCoordError`.
pub fn natcoord_kind(e: &NatCoordError) -> Kind {
    match e {
        NatCoordError::NonFinite { .. } => Kind::NonFinite,
        NatCoordError::DegenerateBasis { .. } | NatCoordError::GimbalLock { .. } => {
            Kind::Degenerate
        }
        NatCoordError::FrameCount { .. } | NatCoordError::SegmentCount { .. } => Kind::Shape,
        _ => Kind::Base,
    }
}

/// A `NatCoordError` with the context `ctx` (the function, or the argument).
pub fn natcoord(ctx: &str, e: &NatCoordError) -> PyErr {
    err(natcoord_kind(e), format!("{ctx}: {e}"))
}

/// A `RigidError` about the argument `arg`.
pub fn rigid(ctx: &str, e: &RigidError) -> PyErr {
    let kind = match e {
        RigidError::NonFinite { .. } => Kind::NonFinite,
        RigidError::InvalidParameter { .. } => Kind::Value,
        RigidError::TooShort { .. } => Kind::Shape,
        RigidError::GimbalLock { .. }
        | RigidError::ZeroLength
        | RigidError::CoplanarBasis { .. } => Kind::Degenerate,
        _ => Kind::Base,
    };
    err(kind, format!("{ctx}: {e}"))
}

/// A `FunctionalError` (SCoRE, SARA).
pub fn functional(ctx: &str, e: &FunctionalError) -> PyErr {
    let kind = match e {
        FunctionalError::LengthMismatch { .. } | FunctionalError::TooFewFrames { .. } => {
            Kind::Shape
        }
        FunctionalError::NonFinite { .. } => Kind::NonFinite,
        FunctionalError::PoorExcitation { .. } | FunctionalError::AmbiguousAxis { .. } => {
            Kind::Degenerate
        }
        FunctionalError::InvalidOption { .. } => Kind::Value,
        _ => Kind::Base,
    };
    let msg = match e {
        FunctionalError::NonFinite { segment, frame } => {
            format!("{ctx}: T_{segment}: non-finite element in the pose at frame {frame}")
        }
        _ => format!("{ctx}: {e}"),
    };
    err(kind, msg)
}

/// A `LandmarkError`; `instant` is the time index in a batch.
pub fn landmark(ctx: &str, instant: Option<usize>, e: &LandmarkError) -> PyErr {
    let kind = match e {
        LandmarkError::ShapeMismatch { .. } => Kind::Shape,
        LandmarkError::InvalidWeight { .. } => Kind::Value,
        LandmarkError::NonFinite { .. } | LandmarkError::Overflow { .. } => Kind::NonFinite,
        LandmarkError::TooFewLandmarks { .. } | LandmarkError::Collinear { .. } => Kind::Degenerate,
        _ => Kind::Base,
    };
    match instant {
        Some(t) => err(kind, format!("{ctx}: instant {t}: {e}")),
        None => err(kind, format!("{ctx}: {e}")),
    }
}

/// A `MatError`.
pub fn mat(e: &MatError) -> PyErr {
    let kind = match e {
        MatError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            Kind::MatFileNotFound
        }
        _ => Kind::MatFile,
    };
    err(kind, e.to_string())
}
