"""The exceptions of kid3d.

Every error kid3d raises is a :class:`Kid3dError`. Problems with what was passed also
derive from the built-in class a caller would expect, so ``except ValueError`` keeps working:

* :class:`ShapeError` (``ValueError``): an array of the wrong shape or number of frames.
* :class:`InvalidValueError` (``ValueError``): a value out of range (``f``, ``fc``, ``dt``, an
  unknown method or model name, a negative weight ...).
* :class:`NonFiniteError` (an :class:`InvalidValueError`): NaN or infinity where a value is
  needed.
* :class:`DegenerateGeometryError` (``ValueError``): geometry that does not define the
  result: a degenerate segment basis, gimbal lock, collinear landmarks, a motion that does not
  excite SCoRE or SARA, a singular optimisation system.
* :class:`DTypeError` (``TypeError``): something that is not an array of real numbers
  (strings, ``None``, complex or boolean arrays).
* :class:`MatFileError` (``OSError``): a MAT-file that cannot be read or written, or whose
  content is not the toolbox's format; :class:`MatFileNotFoundError` (also
  ``FileNotFoundError``) when the file does not exist.
* :class:`C3dError` (``OSError``): a C3D file that cannot be read or written (the message
  names the file and the offset or parameter); :class:`C3dFileNotFoundError` (also
  ``FileNotFoundError``) when the file does not exist.
* :class:`C3dWarning` (a ``UserWarning``, not an exception): what :func:`kid3d.read_c3d`
  found questionable in a file it could read (issued with :func:`warnings.warn`).
* :class:`InternalError`: a bug in kid3d (a Rust panic, caught); please report it.

Messages name the argument, and where it applies the segment, joint and frame, with
Python's 0-based indices (segment 0 = force plate / wheel ... 4 = pelvis / thorax).
"""

from __future__ import annotations

__all__ = [
    "Kid3dError",
    "ShapeError",
    "InvalidValueError",
    "NonFiniteError",
    "DegenerateGeometryError",
    "DTypeError",
    "MatFileError",
    "MatFileNotFoundError",
    "C3dError",
    "C3dFileNotFoundError",
    "C3dWarning",
    "InternalError",
]


class Kid3dError(Exception):
    """Base class of every error raised by kid3d."""


class ShapeError(Kid3dError, ValueError):
    """An array has the wrong shape, or series disagree in their number of frames."""


class InvalidValueError(Kid3dError, ValueError):
    """A value is out of its range (a parameter, a name, a weight ...)."""


class NonFiniteError(InvalidValueError):
    """NaN or infinity where the computation needs a value."""


class DegenerateGeometryError(Kid3dError, ValueError):
    """The geometry does not define the result (degenerate basis, gimbal lock, ...)."""


class DTypeError(Kid3dError, TypeError):
    """Not an array of real numbers."""


class MatFileError(Kid3dError, OSError):
    """A MAT-file cannot be read or written, or is not in the expected format."""


class MatFileNotFoundError(MatFileError, FileNotFoundError):
    """A MAT-file does not exist."""


class C3dError(Kid3dError, OSError):
    """A C3D file cannot be read or written (the message names the offset or parameter)."""


class C3dFileNotFoundError(C3dError, FileNotFoundError):
    """A C3D file does not exist."""


class C3dWarning(UserWarning):
    """Something questionable in a C3D file that was read anyway (missing units or rates,
    frame counts that disagree, a damaged parameter section ...)."""


class InternalError(Kid3dError):
    """A bug in kid3d: an internal error (a Rust panic) was caught."""
