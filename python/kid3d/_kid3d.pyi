"""Type stubs of the native module kid3d._kid3d (see the docstrings of the functions)."""

import os
from collections.abc import Iterable, Mapping
from typing import Any, Literal, Optional, Union, final, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "__version__",
    "Segment",
    "Trial",
    "SegmentFrames",
    "JointKinematics",
    "LandmarkKinematics",
    "InverseDynamics",
    "Report",
    "C3d",
    "C3dEvent",
    "ForcePlate",
    "PlateSeries",
    "read_c3d",
    "write_c3d",
    "load_mat",
    "save_mat",
    "read_mat_arrays",
    "write_mat_arrays",
    "q2tuv",
    "q2tuw",
    "q2twu",
    "segment_frames",
    "joint_kinematics",
    "lowpass",
    "derivative",
    "score",
    "sara",
    "landmark_kinematics",
    "inverse_dynamics",
    "optimise",
    "markersets",
    "guess_markerset",
    "trial_from_markers",
    "trial_from_c3d",
    "gait_cycles",
    "analyse_gait",
    "normalise_cycles",
    "generate_trials",
    "_batch_run",
    "_batch_plan",
    "_batch_trial",
    "_panic_for_testing",
    "_eager_reference",
    "_bench",
]

__version__: str

_F64 = NDArray[np.float64]
_Path = Union[str, "os.PathLike[str]"]
_Compat = Optional[Literal["correct", "toolbox"]]

@final
class Segment:
    """One segment: Segment(Q, markers=None, mass=None, com=None, inertia=None)."""

    def __new__(
        cls,
        Q: ArrayLike,
        markers: Optional[ArrayLike] = None,
        mass: Optional[float] = None,
        com: Optional[ArrayLike] = None,
        inertia: Optional[ArrayLike] = None,
    ) -> "Segment": ...
    @property
    def Q(self) -> _F64: ...
    @property
    def markers(self) -> _F64: ...
    @property
    def n_markers(self) -> int: ...
    @property
    def n_frames(self) -> int: ...
    @property
    def mass(self) -> Optional[float]: ...
    @property
    def com(self) -> Optional[_F64]: ...
    @property
    def inertia(self) -> Optional[_F64]: ...

@final
class Trial:
    """A trial: Trial(segments, grf_force, grf_moment)."""

    def __new__(
        cls, segments: Iterable[Segment], grf_force: ArrayLike, grf_moment: ArrayLike
    ) -> "Trial": ...
    @property
    def n_frames(self) -> int: ...
    @property
    def segments(self) -> tuple[Segment, ...]: ...
    @property
    def grf_force(self) -> _F64: ...
    @property
    def grf_moment(self) -> _F64: ...
    def with_Q(self, i: int, Q: ArrayLike) -> "Trial": ...
    def with_segment(self, i: int, segment: Segment) -> "Trial": ...
    def with_grf(
        self, force: Optional[ArrayLike] = None, moment: Optional[ArrayLike] = None
    ) -> "Trial": ...

@final
class SegmentFrames:
    @property
    def T(self) -> _F64: ...
    @property
    def R(self) -> _F64: ...
    @property
    def rP(self) -> _F64: ...
    @property
    def q(self) -> _F64: ...
    @property
    def euler(self) -> _F64: ...

@final
class JointKinematics:
    @property
    def angles(self) -> _F64: ...
    @property
    def displacements(self) -> _F64: ...
    @property
    def T(self) -> _F64: ...

@final
class InverseDynamics:
    @property
    def method(self) -> Literal["VE", "HM", "WQ", "GC"]: ...
    @property
    def force(self) -> _F64: ...
    @property
    def moment(self) -> _F64: ...
    @property
    def force_jcs(self) -> _F64: ...
    @property
    def moment_jcs(self) -> _F64: ...
    @property
    def omega(self) -> Optional[_F64]: ...
    @property
    def alpha(self) -> Optional[_F64]: ...
    @property
    def v(self) -> Optional[_F64]: ...
    @property
    def a(self) -> Optional[_F64]: ...
    @property
    def R(self) -> Optional[_F64]: ...
    @property
    def rP(self) -> Optional[_F64]: ...
    @property
    def euler(self) -> Optional[_F64]: ...
    @property
    def quaternions(self) -> Optional[_F64]: ...
    @property
    def W(self) -> Optional[_F64]: ...
    @property
    def H(self) -> Optional[_F64]: ...
    @property
    def phi(self) -> Optional[_F64]: ...
    @property
    def Js(self) -> Optional[_F64]: ...
    @property
    def qdd(self) -> Optional[_F64]: ...
    def express(
        self,
        joint: int,
        expression: Optional[
            Literal["jcs", "jcs_orthogonal", "proximal", "distal"]
        ] = None,
    ) -> tuple[_F64, _F64]: ...

@final
class Report:
    @property
    def model(self) -> str: ...
    @property
    def iterations(self) -> int: ...
    @property
    def frame_iterations(self) -> NDArray[np.int64]: ...
    @property
    def marker_rms(self) -> _F64: ...
    @property
    def constraint_violation(self) -> _F64: ...
    @property
    def kkt_residual(self) -> _F64: ...
    @property
    def status(self) -> list[str]: ...
    @property
    def converged(self) -> bool: ...
    @property
    def overall_marker_rms(self) -> float: ...
    @property
    def mean_marker_sq_sum(self) -> float: ...
    @property
    def toolbox_log(self) -> Optional[_F64]: ...
    @property
    def segment_length(self) -> _F64: ...
    @property
    def segment_angles(self) -> _F64: ...
    @property
    def segment_basis(self) -> _F64: ...
    @property
    def marker_coordinates(self) -> tuple[_F64, ...]: ...
    @property
    def joint_centres(self) -> _F64: ...
    @property
    def failed_frames(self) -> list[int]: ...

@final
class LandmarkKinematics:
    @property
    def centroid(self) -> _F64: ...
    @property
    def omega(self) -> _F64: ...
    @property
    def isa_point(self) -> _F64: ...
    @property
    def isa_direction(self) -> Optional[_F64]: ...
    @property
    def isa_sliding_velocity(self) -> _F64: ...
    @property
    def alpha(self) -> _F64: ...
    @property
    def iap_point(self) -> _F64: ...
    @property
    def iap_acceleration(self) -> _F64: ...
    @property
    def jerk(self) -> _F64: ...
    @property
    def ijp_point(self) -> _F64: ...
    @property
    def ijp_jerk(self) -> _F64: ...
    @property
    def second_order_axis(self) -> Optional[_F64]: ...
    @property
    def central_point(self) -> Optional[_F64]: ...
    @property
    def second_order_sliding_velocity(self) -> Optional[_F64]: ...

def load_mat(segment_path: _Path, joint_path: Optional[_Path] = None) -> Trial: ...
def save_mat(trial: Trial, segment_path: _Path, joint_path: Optional[_Path] = None) -> None: ...
def read_mat_arrays(path: _Path) -> dict[str, _F64]: ...
def write_mat_arrays(path: _Path, arrays: Mapping[str, ArrayLike]) -> None: ...
def q2tuv(Q: ArrayLike, *, check: Optional[bool] = None) -> _F64: ...
def q2tuw(Q: ArrayLike, *, check: Optional[bool] = None) -> _F64: ...
def q2twu(Q: ArrayLike, *, check: Optional[bool] = None) -> _F64: ...
def segment_frames(trial: Trial, compat: _Compat = None) -> SegmentFrames: ...
def joint_kinematics(trial: Trial) -> JointKinematics: ...
def inverse_dynamics(
    trial: Trial,
    method: Literal["VE", "HM", "WQ", "GC"],
    f: float,
    fc: Optional[float],
    compat: _Compat = None,
    *,
    gravity: Optional[ArrayLike] = None,
    gc_solver: Optional[Literal["null_space", "direct"]] = None,
) -> InverseDynamics: ...
def optimise(
    trial: Trial,
    model: Literal["NNN", "SSS", "UHS", "UUS"],
    *,
    tolerance: float = ...,
    max_iterations: int = ...,
    stopping: Literal["toolbox", "residual"] = ...,
    linear_solver: Literal["reduced", "sparse_lu", "dense_lu"] = ...,
    parallel: bool = ...,
    warm_start: bool = ...,
    singular_tolerance: float = ...,
    divergence_factor: float = ...,
    record_history: bool = ...,
) -> tuple[Trial, Report]: ...
def score(
    T_i: ArrayLike, T_j: ArrayLike, *, min_singular_ratio: Optional[float] = None
) -> tuple[_F64, _F64, _F64]: ...
def sara(
    T_i: ArrayLike,
    T_j: ArrayLike,
    *,
    min_singular_ratio: Optional[float] = None,
    direction_i: Optional[ArrayLike] = None,
    direction_ics: Optional[ArrayLike] = None,
) -> tuple[_F64, _F64, _F64, _F64, _F64, _F64]: ...
def landmark_kinematics(
    f: ArrayLike,
    r: ArrayLike,
    rd: Optional[ArrayLike] = None,
    rdd: Optional[ArrayLike] = None,
    rddd: Optional[ArrayLike] = None,
    *,
    min_isotropy: Optional[float] = None,
    zero_rate: Optional[float] = None,
) -> LandmarkKinematics: ...
def lowpass(x: ArrayLike, f: float, fc: float) -> _F64: ...
def derivative(x: ArrayLike, dt: float) -> _F64: ...
def _panic_for_testing(detached: bool) -> None: ...
def _eager_reference(result: InverseDynamics) -> dict[str, Optional[_F64]]: ...
def _bench(
    what: Literal["inverse_dynamics", "optimise", "joint_kinematics"],
    trial: Trial,
    arg: Optional[str] = None,
    f: float = 100.0,
    fc: Optional[float] = ...,
    repeats: int = 5,
) -> dict[str, float]: ...

def markersets() -> list[str]: ...
def trial_from_markers(
    labels: Iterable[str],
    positions: ArrayLike,
    rate: float,
    markerset: str,
    side: Literal["right", "left"] = ...,
    *,
    static: Optional[tuple[Iterable[str], ArrayLike]] = ...,
    mass: Optional[float] = ...,
    sex: Optional[Literal["male", "female"]] = ...,
    hip: Literal["harrington", "harrington-ll", "bell", "hara", "davis", "dumas", "plug-in-gait"] = ...,
    vertical: Optional[str] = ...,
    ics: bool = ...,
) -> tuple[Trial, dict[str, object]]: ...

_Hip = Literal["harrington", "harrington-ll", "bell", "hara", "davis", "dumas", "plug-in-gait"]

def guess_markerset(c3d: Union[_Path, "C3d"]) -> str: ...
@overload
def gait_cycles(
    c3d: Union[_Path, "C3d"],
    side: Literal["right", "left"],
    *,
    markerset: Optional[str] = ...,
    subject: Optional[str] = ...,
    mass: Optional[float] = ...,
    source: Literal[False] = ...,
) -> list[tuple[float, float, float]]: ...
@overload
def gait_cycles(
    c3d: Union[_Path, "C3d"],
    side: Literal["right", "left"],
    *,
    markerset: Optional[str] = ...,
    subject: Optional[str] = ...,
    mass: Optional[float] = ...,
    source: Literal[True],
) -> tuple[list[tuple[float, float, float]], Literal["file", "plates", "markers", "plates+markers"]]: ...
def analyse_gait(
    c3d: Union[_Path, "C3d"],
    *,
    markerset: Optional[str] = ...,
    side: Literal["right", "left", "both"] = ...,
    static: Optional[Union[_Path, "C3d"]] = ...,
    mass: Optional[float] = ...,
    subject: Optional[str] = ...,
    model: Literal["none", "NNN", "SSS", "UHS"] = ...,
    method: Literal["VE", "HM", "WQ", "GC"] = ...,
    fc: Optional[float] = ...,
    results_c3d: Optional[_Path] = ...,
) -> dict[str, Any]: ...
def normalise_cycles(
    values: ArrayLike,
    cycles: Iterable[tuple[float, ...]],
    points: int = ...,
) -> _F64: ...
@overload
def trial_from_c3d(
    c3d: Union[_Path, "C3d"],
    markerset: Optional[str] = ...,
    side: Literal["right", "left"] = ...,
    *,
    static: Optional[Union[_Path, "C3d"]] = ...,
    mass: Optional[float] = ...,
    sex: Optional[Literal["male", "female"]] = ...,
    hip: _Hip = ...,
    vertical: Optional[str] = ...,
    subject: Optional[str] = ...,
    ics: bool = ...,
    marker_diameter: Optional[float] = ...,
    forces: bool = ...,
) -> tuple[Trial, dict[str, object]]: ...
@overload
def trial_from_c3d(
    c3d: Union[_Path, "C3d"],
    markerset: Optional[str],
    side: Literal["both"],
    *,
    static: Optional[Union[_Path, "C3d"]] = ...,
    mass: Optional[float] = ...,
    sex: Optional[Literal["male", "female"]] = ...,
    hip: _Hip = ...,
    vertical: Optional[str] = ...,
    subject: Optional[str] = ...,
    ics: bool = ...,
    marker_diameter: Optional[float] = ...,
    forces: bool = ...,
) -> list[tuple[Trial, dict[str, object]]]: ...
@overload
def trial_from_c3d(
    c3d: Union[_Path, "C3d"],
    *,
    side: Literal["both"],
    static: Optional[Union[_Path, "C3d"]] = ...,
    mass: Optional[float] = ...,
    sex: Optional[Literal["male", "female"]] = ...,
    hip: _Hip = ...,
    vertical: Optional[str] = ...,
    subject: Optional[str] = ...,
    ics: bool = ...,
    marker_diameter: Optional[float] = ...,
    forces: bool = ...,
) -> list[tuple[Trial, dict[str, object]]]: ...

_PointKind = Literal["marker", "angle", "force", "moment", "power"]
_ParamValue = Union[str, list[str], float, int, NDArray[Any]]

@final
class C3dEvent:
    """An event: context, label, description, time (s), frame (file numbering), index."""

    @property
    def context(self) -> str: ...
    @property
    def label(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def time(self) -> float: ...
    @property
    def frame(self) -> int: ...
    @property
    def index(self) -> Optional[int]: ...

@final
class PlateSeries:
    """A force plate's load at one rate (N, N m about the surface centre, m, N m)."""

    @property
    def force(self) -> _F64: ...
    @property
    def moment(self) -> _F64: ...
    @property
    def cop(self) -> _F64: ...
    @property
    def free_moment(self) -> _F64: ...

@final
class ForcePlate:
    """A force platform in the laboratory frame, at the analog rate."""

    @property
    def type(self) -> int: ...
    @property
    def index(self) -> int: ...
    @property
    def corners(self) -> _F64: ...
    @property
    def origin(self) -> _F64: ...
    @property
    def centre(self) -> _F64: ...
    @property
    def axes(self) -> _F64: ...
    @property
    def channels(self) -> list[int]: ...
    @property
    def cal_matrix(self) -> Optional[_F64]: ...
    @property
    def zero(self) -> Optional[tuple[int, int]]: ...
    @property
    def force(self) -> _F64: ...
    @property
    def moment(self) -> _F64: ...
    @property
    def cop(self) -> _F64: ...
    @property
    def free_moment(self) -> _F64: ...
    def at_point_rate(self) -> PlateSeries: ...

@final
class C3d:
    """The content of a C3D file: C3d(point_rate, n_frames) makes an empty one."""

    def __new__(cls, point_rate: float, n_frames: int) -> "C3d": ...
    @property
    def point_rate(self) -> float: ...
    @property
    def first_frame(self) -> int: ...
    @property
    def n_frames(self) -> int: ...
    @property
    def n_points(self) -> int: ...
    @property
    def point_labels(self) -> list[str]: ...
    @property
    def point_descriptions(self) -> list[str]: ...
    @property
    def point_kinds(self) -> list[_PointKind]: ...
    @property
    def point_units(self) -> list[str]: ...
    @property
    def points(self) -> _F64: ...
    @property
    def missing(self) -> NDArray[np.bool_]: ...
    @property
    def residuals(self) -> _F64: ...
    @property
    def cameras(self) -> NDArray[np.uint8]: ...
    @property
    def analog_rate(self) -> float: ...
    @property
    def analog_samples_per_frame(self) -> int: ...
    @property
    def n_channels(self) -> int: ...
    @property
    def analog_labels(self) -> list[str]: ...
    @property
    def analog_descriptions(self) -> list[str]: ...
    @property
    def analog_units(self) -> list[str]: ...
    @property
    def analogs(self) -> _F64: ...
    @property
    def events(self) -> list[C3dEvent]: ...
    @property
    def force_plates(self) -> list[ForcePlate]: ...
    @property
    def warnings(self) -> list[tuple[str, str]]: ...
    @property
    def processor(self) -> Literal["Intel", "DEC", "MIPS"]: ...
    @property
    def parameters(self) -> dict[str, dict[str, _ParamValue]]: ...
    def parameter(self, group: str, name: str) -> Optional[_ParamValue]: ...
    def point(self, label: str) -> Optional[_F64]: ...
    def point_index(self, label: str) -> Optional[int]: ...
    def summary(self) -> str: ...
    def with_points(
        self, labels: list[str], values: ArrayLike, kind: _PointKind = "marker"
    ) -> "C3d": ...
    def without_events(self) -> "C3d": ...

def read_c3d(
    path: _Path, *, zero_baseline: bool = True, contact_threshold: float = 10.0
) -> C3d: ...
def write_c3d(path: _Path, c3d: C3d) -> None: ...

# the batch (kid3d.batch, kid3d.dask.batch; columns as kid3d._tables converts them)
_Column = tuple[str, Any]
_Tables = dict[str, dict[str, _Column]]

def generate_trials(
    dir: _Path,
    *,
    trials: int = 10,
    seed: int = 1,
    subjects: int = 1,
    noise: float = 0.0005,
    gap_every: int = 3,
    broken_every: int = 0,
) -> list[tuple[str, Literal["trial", "gap", "broken"]]]: ...
def _batch_run(
    paths: Union[_Path, Iterable[_Path]],
    out: Optional[_Path],
    jobs: Optional[int],
    force: bool,
    manifest: Optional[_Path],
    static_frames: int,
    markerset: Optional[str],
    model: str,
    method: str,
    fc: Optional[float],
) -> _Tables: ...
def _batch_plan(
    paths: Union[_Path, Iterable[_Path]], manifest: Optional[_Path], static_frames: int
) -> list[dict[str, Any]]: ...
def _batch_trial(
    entry: dict[str, Any],
    markerset: Optional[str],
    model: str,
    method: str,
    fc: Optional[float],
) -> _Tables: ...
