"""landmark_kinematics against Sommer's published lm2kin3d examples (shared/lm2kin3d) and on
exact screw motions, one instant and over a time axis."""

from __future__ import annotations

import json
from typing import Any, Optional

import numpy as np
import pytest

import kid3d
from conftest import shared_dir

COLUMNS = {
    "vel_test": ("omega", "isa_point", "isa_sliding_velocity"),
    "accel_test": ("alpha", "iap_point", "iap_acceleration"),
    "jerk_test": ("jerk", "ijp_point", "ijp_jerk"),
    "axode_test": ("second_order_axis", "central_point", "second_order_sliding_velocity"),
}


def examples() -> list[dict[str, Any]]:
    path = shared_dir() / "lm2kin3d" / "sommer_examples.json"
    return list(json.loads(path.read_text())["examples"])


def test_sommer_examples() -> None:
    for ex in examples():
        inp = ex["inputs"]
        args = [np.asarray(inp[k], dtype=float).T for k in ("r", "rd", "rdd", "rddd")]
        kin = kid3d.landmark_kinematics(np.asarray(inp["f"], dtype=float), *args)
        for test, attrs in COLUMNS.items():
            want = np.asarray(ex["expected"][test], dtype=float)
            tols = ex["abs_tol_per_column"][test]
            for col, (attr, tol) in enumerate(zip(attrs, tols)):
                got: Optional[np.ndarray] = getattr(kin, attr)
                assert got is not None, f"{ex['name']} {attr} is None"
                assert got.shape == (3,)
                np.testing.assert_allclose(
                    got, want[:, col], rtol=0, atol=tol, err_msg=f"{ex['name']} {test} {attr}"
                )
        # the same instant as a time series of one instant, and transposed (non-contiguous)
        batch = kid3d.landmark_kinematics(
            np.asarray(inp["f"], dtype=float)[None, :], *[a[None] for a in args]
        )
        np.testing.assert_allclose(batch.omega[0], kin.omega, rtol=1e-14, atol=1e-12)
        t = kid3d.landmark_kinematics(
            inp["f"], *[np.asarray(inp[k], dtype=float).T for k in ("r", "rd", "rdd", "rddd")]
        )
        np.testing.assert_array_equal(t.omega, kin.omega)


def screw(t: float, k: int = 5) -> tuple[np.ndarray, ...]:
    """Landmarks of a body rotating at omega(t) about the z line through (1, 2, 0) while
    sliding along it, with omega = (0, 0, 2 + t)."""
    rng = np.random.default_rng(3)
    body = rng.standard_normal((k, 3))
    w = np.array([0.0, 0.0, 2.0 + t])
    wd = np.array([0.0, 0.0, 1.0])
    c = np.array([1.0, 2.0, 0.0])
    p = body - c
    rd = np.cross(w, p) + [0, 0, 0.5]
    rdd = np.cross(wd, p) + np.cross(w, np.cross(w, p))
    return body, rd, rdd, np.zeros_like(body)


def test_exact_screw_motion_and_degenerate_outputs() -> None:
    r, rd, rdd, rddd = screw(0.0)
    kin = kid3d.landmark_kinematics(np.ones(5), r, rd, rdd, rddd)
    np.testing.assert_allclose(kin.omega, [0, 0, 2], atol=1e-12)
    np.testing.assert_allclose(kin.isa_point[:2], [1, 2], atol=1e-12)
    np.testing.assert_allclose(kin.isa_sliding_velocity, [0, 0, 0.5], atol=1e-12)
    # omega parallel to alpha: Omega is the zero vector, the axis line does not exist
    assert kin.second_order_axis is not None
    np.testing.assert_array_equal(kin.second_order_axis, [0.0, 0.0, 0.0])
    assert kin.central_point is None and kin.second_order_sliding_velocity is None
    assert "LandmarkKinematics" in repr(kin)


def test_pure_translation_has_sommers_answers() -> None:
    # omega = alpha = 0: the ISA point at the centroid sliding with the mean velocity, the
    # IAP at the centroid with the mean acceleration (lm2kin3d's special cases); no Omega
    r = screw(0.0)[0]
    v, a = np.array([1.0, -0.5, 0.25]), np.array([0.0, 2.0, -1.0])
    kin = kid3d.landmark_kinematics(np.ones(5), r, np.tile(v, (5, 1)), np.tile(a, (5, 1)))
    np.testing.assert_allclose(kin.omega, 0, atol=1e-14)
    np.testing.assert_allclose(kin.isa_point, r.mean(axis=0), rtol=0, atol=1e-14)
    np.testing.assert_allclose(kin.isa_sliding_velocity, v, rtol=0, atol=1e-14)
    assert kin.isa_direction is not None
    np.testing.assert_allclose(kin.isa_direction, v / np.linalg.norm(v), rtol=0, atol=1e-14)
    np.testing.assert_allclose(kin.iap_point, r.mean(axis=0), rtol=0, atol=1e-14)
    np.testing.assert_allclose(kin.iap_acceleration, a, rtol=0, atol=1e-14)
    assert kin.second_order_axis is None and kin.central_point is None
    # at rest: no direction, everything else defined
    still = kid3d.landmark_kinematics(np.ones(5), r)
    assert still.isa_direction is None
    np.testing.assert_array_equal(still.isa_sliding_velocity, [0.0, 0.0, 0.0])
    # omega = 0, alpha != 0 (listing case 2): the IAP at r + alpha x a / |alpha|^2
    wd = np.array([0.0, 0.0, 3.0])
    rm = r.mean(axis=0)
    acc = a + np.cross(wd, r - rm)
    kin = kid3d.landmark_kinematics(np.ones(5), r, np.tile(v, (5, 1)), acc)
    np.testing.assert_allclose(kin.alpha, wd, atol=1e-13)
    np.testing.assert_allclose(kin.iap_point, rm + np.cross(wd, a) / 9.0, atol=1e-13)
    np.testing.assert_allclose(kin.iap_acceleration, [0.0, 0.0, a[2]], atol=1e-13)
    np.testing.assert_allclose(kin.isa_point, rm, atol=1e-14)


def test_time_series_with_missing_landmarks() -> None:
    frames = [screw(0.1 * i) for i in range(6)]
    r, rd, rdd, rddd = (np.stack([f[j] for f in frames]) for j in range(4))
    w = np.ones((6, 5))
    w[2, 1] = 0.0
    r[2, 1] = np.nan  # a missing landmark's data are never read
    kin = kid3d.landmark_kinematics(w, r, rd, rdd, rddd)
    assert kin.omega.shape == (6, 3)
    np.testing.assert_allclose(kin.omega[:, 2], 2.0 + 0.1 * np.arange(6), atol=1e-12)
    # omega parallel to alpha: Omega zero at every instant, its undefined axis NaN rows
    assert kin.second_order_axis is not None
    np.testing.assert_array_equal(kin.second_order_axis, np.zeros((6, 3)))
    assert kin.central_point is not None and np.all(np.isnan(kin.central_point))
    # weights per landmark, shared by every instant
    r2 = r.copy()
    r2[2, 1] = r[1, 1]
    shared = kid3d.landmark_kinematics(np.ones(5), r2, rd, rdd, rddd)
    np.testing.assert_allclose(shared.omega[[0, 1, 3, 4, 5]], kin.omega[[0, 1, 3, 4, 5]], atol=1e-12)
    # only the velocities given: the accelerations and jerks are taken as zero
    kin2 = kid3d.landmark_kinematics(np.ones(5), r2, rd)
    zero = np.zeros_like(rd)
    kin3 = kid3d.landmark_kinematics(np.ones(5), r2, rd, zero, zero)
    np.testing.assert_array_equal(kin2.alpha, kin3.alpha)


def test_landmark_errors() -> None:
    r, rd, rdd, rddd = screw(0.0)
    with pytest.raises(kid3d.DegenerateGeometryError, match="at least 3"):
        kid3d.landmark_kinematics([1, 1, 0, 0, 0], r, rd)
    with pytest.raises(kid3d.DegenerateGeometryError, match="collinear"):
        kid3d.landmark_kinematics(np.ones(3), [[0, 0, 0], [1, 0, 0], [2, 0, 0]])
    with pytest.raises(kid3d.InvalidValueError, match="weight"):
        kid3d.landmark_kinematics([1, 1, 1, 1, -1], r, rd)
    with pytest.raises(kid3d.NonFiniteError):
        kid3d.landmark_kinematics(np.ones(5), np.where(np.eye(5, 3) > 0, np.nan, r))
    with pytest.raises(kid3d.ShapeError, match="rd"):
        kid3d.landmark_kinematics(np.ones(5), r, rd[:4])
    with pytest.raises(kid3d.ShapeError, match="f"):
        kid3d.landmark_kinematics(np.ones(4), r)
    with pytest.raises(kid3d.ShapeError, match="f"):
        kid3d.landmark_kinematics(np.ones((2, 5)), r)
    with pytest.raises(kid3d.InvalidValueError, match="min_isotropy"):
        kid3d.landmark_kinematics(np.ones(5), r, min_isotropy=2.0)
    with pytest.raises(kid3d.InvalidValueError, match="zero_rate"):
        kid3d.landmark_kinematics(np.ones(5), r, zero_rate=-1.0)
    rs = np.stack([r, r])
    rs[1, :, 1] = 0.0
    rs[1, :, 2] = 0.0  # collinear at instant 1
    with pytest.raises(kid3d.DegenerateGeometryError, match="instant 1"):
        kid3d.landmark_kinematics(np.ones(5), rs)
