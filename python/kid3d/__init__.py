"""kid3d: kinematics and inverse dynamics in 3D for human limbs.

A reimplementation in Rust of R. Dumas' "3D Kinematics and Inverse Dynamics" MATLAB
toolbox: natural coordinates, segment and joint kinematics, multibody kinematic
optimisation, inverse dynamics by four methods, SCoRE and SARA, landmark kinematics.

Conventions
-----------
* Arrays are float64, frames first, C-contiguous on output: ``(n, 12)`` natural
  coordinates ``[u, rP, rD, w]``, ``(n, 3)`` vectors, ``(n, 4, 4)`` homogeneous matrices,
  ``(n, m, 3)`` markers. Inputs of other layouts (Fortran-ordered, strided) or integer dtypes
  are converted; C-contiguous float64 input is used without a copy.
* Indices are MATLAB's minus one: segment 0 = force plate / wheel, 1 = foot / hand,
  2 = shank / forearm, 3 = thigh / arm, 4 = pelvis / thorax; joint 0 = centre of pressure,
  1 = ankle / wrist, 2 = knee / elbow, 3 = hip / shoulder.
* ICS: Y up, X the direction of progression, Z to the right; SI units, angles in rad.
* ``compat="toolbox"`` reproduces the July 2016 toolbox's numbers, defects included;
  ``compat=None`` (or ``"correct"``) gives the correct ones.
* :func:`from_matlab` / :func:`to_matlab` convert the toolbox's ``12x1xn``, ``3x1xn``,
  ``4x4xn``, ``3xmxn`` arrays to and from these layouts.
* Errors derive from :class:`Kid3dError` (see :mod:`kid3d._errors`).
* :func:`batch` runs the gait pipeline over many C3D trials into tables (pandas, pyarrow or
  NumPy); :mod:`kid3d.dask` does the same on a Dask cluster; :func:`generate_trials` writes
  test trials for scale.
* :func:`read_c3d` reads motion-capture files (points in metres, NaN where missing; analogs;
  force plates in the laboratory frame; events; parameters); :func:`write_c3d` writes them.

Example
-------
>>> import kid3d
>>> trial = kid3d.load_mat("Segment.mat", "Joint.mat")          # doctest: +SKIP
>>> trial, report = kid3d.optimise(trial, "SSS")                 # doctest: +SKIP
>>> angles = kid3d.joint_kinematics(trial).angles                # doctest: +SKIP
>>> dyn = kid3d.inverse_dynamics(trial, "GC", f=100.0, fc=6.0)  # doctest: +SKIP
"""

# No `from __future__ import annotations` here: it would bind `annotations` in the package's
# namespace (nothing below needs it).
from . import _kid3d
from ._errors import (
    C3dError,
    C3dFileNotFoundError,
    C3dWarning,
    DegenerateGeometryError,
    DTypeError,
    InternalError,
    InvalidValueError,
    Kid3dError,
    MatFileError,
    MatFileNotFoundError,
    NonFiniteError,
    ShapeError,
)
from ._kid3d import (
    analyse_gait,
    C3d,
    C3dEvent,
    ForcePlate,
    PlateSeries,
    InverseDynamics,
    JointKinematics,
    LandmarkKinematics,
    Report,
    Segment,
    SegmentFrames,
    Trial,
    derivative,
    gait_cycles,
    generate_trials,
    inverse_dynamics,
    joint_kinematics,
    landmark_kinematics,
    load_mat,
    guess_markerset,
    lowpass,
    markersets,
    normalise_cycles,
    optimise,
    q2tuv,
    q2tuw,
    q2twu,
    read_c3d,
    read_mat_arrays,
    sara,
    save_mat,
    score,
    segment_frames,
    trial_from_c3d,
    trial_from_markers,
    write_c3d,
    write_mat_arrays,
)
from . import dask
from ._batch import batch
from ._matlab import from_matlab, to_matlab

__version__: str = _kid3d.__version__

__all__ = [
    "__version__",
    # data model and files
    "Trial",
    "Segment",
    "load_mat",
    "save_mat",
    "read_mat_arrays",
    "write_mat_arrays",
    "from_matlab",
    "to_matlab",
    # C3D motion-capture files
    "read_c3d",
    "write_c3d",
    "C3d",
    "C3dEvent",
    "ForcePlate",
    "PlateSeries",
    # kinematics
    "q2tuv",
    "q2tuw",
    "q2twu",
    "segment_frames",
    "SegmentFrames",
    "joint_kinematics",
    "JointKinematics",
    # segments from markers
    "markersets",
    "guess_markerset",
    "trial_from_markers",
    "trial_from_c3d",
    # gait cycles and the gait pipeline
    "gait_cycles",
    "normalise_cycles",
    "analyse_gait",
    # optimisation and dynamics
    "optimise",
    "Report",
    "inverse_dynamics",
    "InverseDynamics",
    # many trials (kid3d.dask.batch: the same on a Dask cluster)
    "batch",
    "dask",
    "generate_trials",
    # tools
    "score",
    "sara",
    "landmark_kinematics",
    "LandmarkKinematics",
    "lowpass",
    "derivative",
    # errors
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
