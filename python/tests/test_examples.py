"""The Main_Question_* demonstrations (python/examples): each script's ``main`` runs on the
embedded synthetic trial and on the toolbox's gait data (``<repo>/../shared/data/gait``;
skipped when missing, failing with KID3D_REQUIRE_SHARED=1) and writes non-trivial PNGs."""

from __future__ import annotations

import importlib
import os
import pathlib
import sys
from types import ModuleType
from typing import List

import pytest

pytest.importorskip("matplotlib", reason="matplotlib is not installed (needed by python/examples)")

REPO = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "python" / "examples"
SYNTHETIC = REPO / "data" / "synthetic_gait"
SHARED_GAIT = REPO.parent / "shared" / "data" / "gait"

EXPECTED = {
    0: ["MQ0_segment_Q.png", "MQ0_markers.png", "MQ0_ground_wrench.png"],
    1: ["MQ1_joint_angles.png", "MQ1_joint_displacements.png"],
    2: ["MQ2_joint_angles.png", "MQ2_joint_displacements.png"],
    3: ["MQ3_joint_moments.png", "MQ3_joint_forces.png"],
    4: ["MQ4_joint_moments.png", "MQ4_joint_forces.png"],
    5: ["MQ5_joint_moments.png", "MQ5_joint_forces.png"],
    6: ["MQ6_joint_moments.png", "MQ6_joint_forces.png"],
}


def _script(k: int) -> ModuleType:
    if str(EXAMPLES) not in sys.path:
        sys.path.insert(0, str(EXAMPLES))
    return importlib.import_module(f"main_question_{k}")


def _data_dir(which: str) -> pathlib.Path:
    if which == "synthetic":
        return SYNTHETIC
    if (SHARED_GAIT / "Segment.mat").is_file() and (SHARED_GAIT / "Joint.mat").is_file():
        return SHARED_GAIT
    msg = f"{SHARED_GAIT} not found (the toolbox's gait data)"
    if os.environ.get("KID3D_REQUIRE_SHARED") == "1":
        pytest.fail(f"KID3D_REQUIRE_SHARED=1 but {msg}")
    pytest.skip(msg)


@pytest.mark.parametrize("which", ["synthetic", "shared_gait"])
@pytest.mark.parametrize("k", sorted(EXPECTED))
def test_main_question(k: int, which: str, tmp_path: pathlib.Path, capsys: "pytest.CaptureFixture[str]") -> None:
    data = _data_dir(which)
    out = tmp_path / "figures"
    written: List[pathlib.Path] = _script(k).main(["--data", str(data), "--out", str(out)])
    printed = capsys.readouterr().out
    assert sorted(p.name for p in written) == sorted(EXPECTED[k])
    for name in EXPECTED[k]:
        png = out / name
        assert png.is_file(), f"{png} not written"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f"{png} is not a PNG"
        assert png.stat().st_size > 10_000, f"{png} is only {png.stat().st_size} bytes"
        assert f"wrote {png}" in printed


def test_default_data_is_the_embedded_trial(
    tmp_path: pathlib.Path, monkeypatch: "pytest.MonkeyPatch", capsys: "pytest.CaptureFixture[str]"
) -> None:
    """Without ``--data``, from any working directory, a script loads the committed trial
    (the one ``truth.mat`` describes) and writes its figures under ``./kid3d-out/figures``."""
    import kid3d

    monkeypatch.chdir(tmp_path)
    written: List[pathlib.Path] = _script(1).main([])
    printed = capsys.readouterr().out
    assert sorted(p.name for p in written) == sorted(EXPECTED[1])
    for p in written:
        assert p.resolve().parent == (tmp_path / "kid3d-out" / "figures").resolve(), p
        assert p.is_file()
    n = kid3d.read_mat_arrays(SYNTHETIC / "truth.mat")["t"].size
    loaded = [line for line in printed.splitlines() if line.startswith("loaded ")]
    assert loaded == [f"loaded {SYNTHETIC} ({n} frames)"], printed


def test_numpy_joint_kinematics_matches_kid3d() -> None:
    """The NumPy decomposition used by Main_Question_1 reproduces joint_kinematics."""
    import numpy as np

    import kid3d

    common = _script(1).c
    trial = kid3d.load_mat(SYNTHETIC / "Segment.mat", SYNTHETIC / "Joint.mat")
    jk = kid3d.joint_kinematics(trial)
    T = common.joint_matrices(trial)
    angles, disps = common.kinematics_from_T(T)
    np.testing.assert_allclose(T[1:], jk.T[1:], atol=1e-12)
    np.testing.assert_allclose(angles[1:], jk.angles[1:], atol=1e-12)
    np.testing.assert_allclose(disps[1:], jk.displacements[1:], atol=1e-12)
