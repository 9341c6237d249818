"""Gait cycles from a C3D file's events and their time normalisation."""

import numpy as np
import pytest

import kid3d
from conftest import shared_dir


def test_normalise_cycles_is_exact_on_a_linear_series():
    frames = np.arange(300, dtype=float)
    values = np.stack([3.0 * frames - 7.0, -frames], axis=1)
    out = kid3d.normalise_cycles(values, [(12.4, 60.0, 131.9), (131.9, 250.5)], points=101)
    assert out.shape == (2, 101, 2)
    t = 12.4 + (131.9 - 12.4) * np.arange(101) / 100.0
    np.testing.assert_allclose(out[0, :, 0], 3.0 * t - 7.0, rtol=0, atol=1e-10)
    np.testing.assert_allclose(out[0, :, 1], -t, rtol=0, atol=1e-12)
    assert out[1, -1, 1] == pytest.approx(-250.5)


def test_normalise_cycles_names_the_bad_cycle():
    values = np.zeros((50, 3))
    with pytest.raises(ValueError, match="cycle 1"):
        kid3d.normalise_cycles(values, [(0.0, 20.0), (30.0, 80.0)])
    with pytest.raises(ValueError, match="cycle 0"):
        kid3d.normalise_cycles(values, [(1.0,)])


def test_gait_cycles_of_the_treadmill_trial():
    path = shared_dir() / "c3d" / "gaitalytics_treadmill_events.c3d"
    c3d = kid3d.read_c3d(path)
    for side in ("right", "left"):
        cycles = kid3d.gait_cycles(path, side)
        strikes = sorted(
            e.frame - c3d.first_frame
            for e in c3d.events
            if e.context.lower() == side and e.label == "Foot Strike"
        )
        assert len(cycles) == len(strikes) - 1
        for (start, foot_off, end), a, b in zip(cycles, strikes, strikes[1:]):
            assert abs(start - a) <= 0.5 and abs(end - b) <= 0.5
            assert start < foot_off < end
        # a knee-like curve per cycle
        series = np.arange(c3d.n_frames, dtype=float)
        curves = kid3d.normalise_cycles(series, cycles)
        assert curves.shape == (len(cycles), 101)
    with pytest.raises(ValueError, match="side"):
        kid3d.gait_cycles(path, "middle")
