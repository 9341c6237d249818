"""The gait pipeline from Python on the treadmill trial of ``../shared/c3d`` (two belts,
contacts throughout, 43 events): ``trial_from_c3d(..., forces=True)`` against the pipeline
(``analyse_gait``, what ``kid3d run`` computes), the cycles without the file's events, and
the results C3D read by ezc3d."""

from __future__ import annotations

import pathlib
from typing import Any, Dict

import numpy as np
import pytest

import kid3d
from conftest import shared_dir

TREADMILL = "gaitalytics_treadmill_events.c3d"


def _treadmill() -> pathlib.Path:
    return shared_dir() / "c3d" / TREADMILL


@pytest.fixture(scope="module")
def pipeline(tmp_path_factory: pytest.TempPathFactory) -> Dict[str, Any]:
    out = tmp_path_factory.mktemp("gait") / "treadmill_kid3d.c3d"
    r = kid3d.analyse_gait(_treadmill(), results_c3d=out)
    r["results_c3d"] = out
    return r


def test_trial_from_c3d_with_forces_is_the_pipelines_trial(pipeline: Dict[str, Any]) -> None:
    pairs = kid3d.trial_from_c3d(_treadmill(), side="both", forces=True)
    assert [rep["side"] for _, rep in pairs] == ["right", "left"]
    for trial, rep in pairs:
        side = str(rep["side"])
        want = pipeline["sides"][side]
        forces = rep["forces"]
        assert isinstance(forces, dict)
        # the ground wrench and segment 0, bit for bit
        np.testing.assert_array_equal(trial.grf_force, want["grf_force"])
        np.testing.assert_array_equal(trial.grf_moment, want["grf_moment"])
        np.testing.assert_array_equal(trial.segments[0].Q, want["Q0"])
        np.testing.assert_array_equal(forces["flagged"], want["flagged"])
        np.testing.assert_array_equal(forces["contact"], want["contact"])
        # a load: the foot's stances, about body weight at mid-stance, up (the foot pushes
        # down on the plate: Joint(1) is the action on the plate)
        loaded = forces["contact"]
        assert 0.3 * trial.n_frames < loaded.sum() < 0.9 * trial.n_frames
        fy = trial.grf_force[loaded, 1]
        mass = float(rep["body_mass"])
        assert np.median(fy) < -0.5 * 9.81 * mass
        # flagged and unloaded frames hold zeros; the flags are reported as ranges too
        assert not (loaded & forces["flagged"]).any()
        assert (trial.grf_force[~loaded] == 0.0).all()
        for a, b in forces["flagged_frames"]:
            assert forces["flagged"][a:b].all()
        assert sum(b - a for a, b in forces["flagged_frames"]) == forces["flagged"].sum()
        assert all(src == "file" for _, _, src in forces["events"])
        assert len(forces["plates"]) == 2
    # one side asked for: the same wrench (both sides are built for the assignment)
    trial, rep = kid3d.trial_from_c3d(_treadmill(), side="left", forces=True)
    np.testing.assert_array_equal(trial.grf_force, pipeline["sides"]["left"]["grf_force"])
    # without forces, as before: segment 0 and the wrench zero
    trial, _ = kid3d.trial_from_c3d(_treadmill(), side="left")
    assert (trial.grf_force == 0.0).all()


def test_inverse_dynamics_of_the_trial_gives_the_pipelines_moments(pipeline: Dict[str, Any]) -> None:
    rate = kid3d.read_c3d(_treadmill()).point_rate
    for trial, rep in kid3d.trial_from_c3d(_treadmill(), side="both", forces=True):
        side = str(rep["side"])
        want = pipeline["sides"][side]
        # no gravity argument: the Trial is in the ICS, Y up
        optimised, _ = kid3d.optimise(trial, "SSS")
        dyn = kid3d.inverse_dynamics(optimised, "GC", f=rate, fc=6.0)
        valid = want["kinetics_valid"]
        assert valid.sum() > 0.5 * trial.n_frames
        for j in range(3):
            got = dyn.moment_jcs[j + 1]
            ref = want["moments"][:, j, :]
            both = valid & np.isfinite(got).all(axis=1) & np.isfinite(ref).all(axis=1)
            assert both.sum() > 0.5 * trial.n_frames, (side, j)
            err = np.abs(got[both] - ref[both]).max()
            assert err <= 1e-9, f"{side} joint {j + 1}: |Python - pipeline| = {err:.3e} N m"
            # the pipeline's NaN frames are exactly its flagged / unknown-load ones
            assert not np.isfinite(ref[~valid]).any()


def test_gait_cycles_without_the_files_events(tmp_path: pathlib.Path) -> None:
    path = _treadmill()
    bare = tmp_path / "treadmill_no_events.c3d"
    kid3d.write_c3d(bare, kid3d.read_c3d(path).without_events())
    assert kid3d.read_c3d(bare).events == []
    for side in ("right", "left"):
        with_file, source = kid3d.gait_cycles(path, side, source=True)
        assert source == "file"
        from_plates, source = kid3d.gait_cycles(bare, side, source=True)
        assert source in ("plates", "plates+markers"), source
        assert kid3d.gait_cycles(bare, side) == from_plates
        # the same cycles, within 3.5 frames (35 ms) at each event (measured: the plates'
        # foot strikes 1 to 3 frames before the file's, their foot offs 0 to 3 after: the
        # 10 N threshold against the lab's own detection); a cycle at either end of the
        # trial may be missing from one of them (a load that touches the trial's end is not
        # an event)
        matched = 0
        for start, foot_off, end in from_plates:
            near = [c for c in with_file if abs(c[0] - start) <= 3.5]
            if not near:
                continue
            c = near[0]
            assert abs(c[2] - end) <= 3.5, (side, c, (start, end))
            assert abs(c[1] - foot_off) <= 3.5, (side, c, foot_off)
            matched += 1
        assert matched >= len(with_file) - 2, (side, with_file, from_plates)


def test_the_results_c3d_in_ezc3d(pipeline: Dict[str, Any]) -> None:
    ezc3d = pytest.importorskip("ezc3d", reason="ezc3d is not installed")
    path = pipeline["results_c3d"]
    ours = kid3d.read_c3d(path)
    theirs = ezc3d.c3d(str(path))
    original = ezc3d.c3d(str(_treadmill()))["parameters"]["POINT"]
    params = theirs["parameters"]["POINT"]
    labels = [str(x).strip() for x in params["LABELS"]["value"]]
    for extra in ("LABELS2", "LABELS3"):
        if extra in params:
            labels += [str(x).strip() for x in params[extra]["value"]]
    # every channel kid3d added, under the same labels for ezc3d: joint centres, angles,
    # forces, moments, powers of both sides
    kid3d_labels = [l for l in ours.point_labels if l.endswith("_kid3d")]
    assert len(kid3d_labels) == 30, kid3d_labels
    assert [l for l in labels if l.endswith("_kid3d")] == kid3d_labels
    for p in ("R", "L"):
        for joint in ("Ankle", "Knee", "Hip"):
            for what in ("Angles", "Force", "Moment", "Power"):
                assert f"{p}{joint}{what}_kid3d" in kid3d_labels
        for jc in ("AJC", "KJC", "HJC"):
            assert f"{p}{jc}_kid3d" in kid3d_labels
    # each kind in its group, in the unit the lab software stores it (the original file's
    # POINT:*_UNITS, kept), values equal to kid3d's reader's (SI) to float32 rounding
    groups = {"angle": "ANGLES", "force": "FORCES", "moment": "MOMENTS", "power": "POWERS"}
    to_si = {"mm": 1e-3, "m": 1.0, "deg": np.pi / 180.0, "N": 1.0, "Nmm": 1e-3, "Nm": 1.0, "W": 1.0}
    data = theirs["data"]["points"]  # (4, n_points, n_frames), in the file's units
    for label in kid3d_labels:
        k = ours.point_index(label)
        assert k is not None
        kind = ours.point_kinds[k]
        if kind == "marker":
            unit_param = "UNITS"
        else:
            group = groups[kind]
            listed = [str(x).strip() for x in params[group]["value"]]
            assert label in listed, (label, group)
            unit_param = group[:-1] + "_UNITS"
        unit = str(params[unit_param]["value"][0]).strip()
        assert unit == str(original[unit_param]["value"][0]).strip(), (label, unit)
        assert unit in to_si, (label, unit)
        got = data[:3, labels.index(label), :].T * to_si[unit]
        want = ours.points[:, k, :]
        finite = np.isfinite(want).all(axis=1)
        assert finite.sum() > 0.5 * ours.n_frames, label
        # missing where kid3d has no value (ezc3d: NaN)
        assert np.isnan(got[~finite]).all(), label
        scale = float(np.abs(want[finite]).max())
        np.testing.assert_allclose(got[finite], want[finite], rtol=1e-6, atol=1e-6 * scale, err_msg=label)
    assert (str(params["MOMENT_UNITS"]["value"][0]).strip(), str(params["ANGLE_UNITS"]["value"][0]).strip()) == ("Nmm", "deg")


def test_bad_input_is_named(tmp_path: pathlib.Path) -> None:
    path = _treadmill()
    with pytest.raises(ValueError, match="side"):
        kid3d.analyse_gait(path, side="middle")
    with pytest.raises(ValueError, match="model"):
        kid3d.analyse_gait(path, model="XYZ")
    with pytest.raises(ValueError, match="fc"):
        kid3d.analyse_gait(path, fc=-1.0)
    # no events, no plates and no markers: nothing to find the cycles from
    empty = tmp_path / "empty.c3d"
    kid3d.write_c3d(empty, kid3d.C3d(100.0, 50))
    with pytest.raises(kid3d.Kid3dError):
        kid3d.gait_cycles(empty, "right")
