"""A typed use of kid3d, checked by ``mypy --strict`` against the package's stubs
(tests/test_typing.py). Run as a script it does the README's example on the gait data."""

from __future__ import annotations

import pathlib
import sys
from typing import Optional

import numpy as np
from numpy.typing import NDArray

import kid3d


def peak_knee_flexion_moment(data: pathlib.Path) -> float:
    trial = kid3d.load_mat(data / "Segment.mat", data / "Joint.mat")
    trial, report = kid3d.optimise(trial, "SSS", max_iterations=20)
    assert report.converged, report.status
    angles: NDArray[np.float64] = kid3d.joint_kinematics(trial).angles  # (4, n, 3), rad
    knee_flexion_deg = np.degrees(angles[2, :, 0])
    dyn = kid3d.inverse_dynamics(trial, "GC", f=100.0, fc=6.0)
    knee_moment: NDArray[np.float64] = dyn.moment_jcs[2, :, 0]  # N m, about e1
    print(f"peak knee flexion {knee_flexion_deg.max():.1f} deg")
    return float(np.max(np.abs(knee_moment)))


def everything(trial: kid3d.Trial) -> None:
    q: NDArray[np.float64] = trial.segments[2].Q
    t: NDArray[np.float64] = kid3d.q2tuv(q)
    kid3d.q2tuw(q, check=False)
    kid3d.q2twu(np.asfortranarray(q))
    frames = kid3d.segment_frames(trial, compat="toolbox")
    rp: NDArray[np.float64] = frames.rP
    jk = kid3d.joint_kinematics(trial)
    d = kid3d.inverse_dynamics(trial, "HM", 100.0, None, "toolbox", gravity=[0.0, -9.81, 0.0])
    omega: Optional[NDArray[np.float64]] = d.omega
    f, m = d.express(3, "proximal")
    t2 = trial.with_Q(2, q + 0.0)
    opt, report = kid3d.optimise(t2, "UHS", linear_solver="sparse_lu", parallel=False)
    rms: NDArray[np.float64] = report.marker_rms
    status: list[str] = report.status
    rc, rc_i, rc_j = kid3d.score(kid3d.q2tuv(trial.segments[4].Q), kid3d.q2tuv(trial.segments[3].Q))
    a, a_i, a_j, ra, ra_i, ra_j = kid3d.sara(t, t, direction_ics=[0.0, 0.0, 1.0])
    lk = kid3d.landmark_kinematics(np.ones(3), np.eye(3), np.zeros((3, 3)))
    isa: NDArray[np.float64] = lk.isa_point
    axis: Optional[NDArray[np.float64]] = lk.second_order_axis
    y: NDArray[np.float64] = kid3d.lowpass(q, 100.0, 6.0)
    dy: NDArray[np.float64] = kid3d.derivative(q, 0.01)
    mat: NDArray[np.float64] = kid3d.to_matlab(kid3d.from_matlab(np.zeros((3, 1, 5))))
    seg = kid3d.Segment(q, markers=None, mass=1.0, com=[0.0, 0.0, 0.0], inertia=np.eye(3))
    new = kid3d.Trial([*trial.segments[:2], seg, *trial.segments[3:]], trial.grf_force, trial.grf_moment)
    n: int = new.n_frames
    arrays: dict[str, NDArray[np.float64]] = kid3d.read_mat_arrays("x.mat") if n < 0 else {}
    try:
        kid3d.q2tuv(np.zeros((3, 11)))
    except kid3d.ShapeError as e:
        msg: str = str(e)
        del msg
    del rp, jk, omega, f, m, opt, rms, status, rc, rc_i, rc_j, a, a_i, a_j, ra, ra_i, ra_j
    del isa, y, dy, mat, arrays


def from_markers(labels: list[str], positions: NDArray[np.float64]) -> kid3d.Trial:
    assert "hbm2" in kid3d.markersets()
    trial, report = kid3d.trial_from_markers(
        labels, positions, 100.0, "toolbox-gait", "right", mass=90.0, sex="male", hip="bell", ics=True
    )
    missing = report["missing"]
    assert isinstance(missing, list)
    return trial


if __name__ == "__main__":
    root = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path("../shared/data/gait")
    print(f"peak knee flexion moment {peak_knee_flexion_moment(root):.1f} N m")
