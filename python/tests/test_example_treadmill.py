"""python/examples/treadmill_gait.py on the treadmill trial of ``../shared/c3d`` (skipped
without it, failing with KID3D_REQUIRE_SHARED=1): the chain of kid3d's functions runs end to
end and draws both legs' cycles, left red and right green, with the Agg backend."""

from __future__ import annotations

import importlib
import pathlib
import sys

import numpy as np
import pytest

from conftest import shared_dir

pytest.importorskip("matplotlib", reason="matplotlib is not installed (needed by python/examples)")

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "python" / "examples"


def test_treadmill_example(tmp_path: pathlib.Path, capsys: "pytest.CaptureFixture[str]") -> None:
    path = shared_dir() / "c3d" / "gaitalytics_treadmill_events.c3d"
    if str(EXAMPLES) not in sys.path:
        sys.path.insert(0, str(EXAMPLES))
    example = importlib.import_module("treadmill_gait")
    written = example.main(["--c3d", str(path), "--out", str(tmp_path)])
    printed = capsys.readouterr().out
    assert [p.name for p in written] == ["treadmill_gait_cycles.png"]
    # every cycle between the file's events (43 events: 10 cycles a side)
    for side in ("left", "right"):
        assert f"{side}: 10 cycles" in printed, printed
    # the knee's sagittal angle: a gait curve (swing flexion well beyond stance's), both legs
    s = example.side_cycles(path, "right", 6.0)
    knee = np.nanmean(s["angle"][2], axis=0)
    assert np.ptp(knee) > 40.0, np.ptp(knee)
    assert 55.0 < s["foot_off"] < 70.0, s["foot_off"]
    # the figure: both colours (matplotlib's tab:red and tab:green) in the panels
    import matplotlib.image

    img = (matplotlib.image.imread(str(written[0]))[..., :3] * 255).round().astype(int)
    red = np.all(np.abs(img - [214, 39, 40]) <= 2, axis=-1).sum()
    green = np.all(np.abs(img - [44, 160, 44]) <= 2, axis=-1).sum()
    assert red > 2000 and green > 2000, (red, green)
