"""Segments from markers (kid3d.markersets, kid3d.trial_from_markers): the toolbox's gait
dataset rebuilt from its own markers, both sides by mirroring, the report, bad input."""

from __future__ import annotations

import numpy as np
import pytest

import kid3d
from conftest import trial

GAIT_LABELS = [
    "RCAL", "RMH1", "RMH5", "RTT", "RFH", "RLM", "RMM", "RGT", "RLE", "RME",
    "RASIS", "LASIS", "RPSIS", "LPSIS",
]


def gait_markers() -> tuple[kid3d.Trial, np.ndarray]:
    t = trial("gait")
    m = np.concatenate([t.segments[i].markers for i in range(1, 5)], axis=1)
    return t, m


def test_markersets_lists_the_bundled_sets():
    names = kid3d.markersets()
    assert {"hbm2", "plug-in-gait", "toolbox-gait", "toolbox-wheelchair"} <= set(names)


def test_gait_foot_and_shank_are_the_datasets():
    t, m = gait_markers()
    assert m.shape == (t.n_frames, 14, 3)
    built, report = kid3d.trial_from_markers(GAIT_LABELS, m, 100.0, "toolbox-gait", ics=True, mass=90.0)
    assert isinstance(built, kid3d.Trial) and built.n_frames == t.n_frames
    for i in (1, 2):
        np.testing.assert_allclose(built.segments[i].Q, t.segments[i].Q, rtol=0, atol=1e-12)
    # masses after Dumas et al. 2007 (men, 90 kg)
    for i in range(1, 5):
        assert abs(built.segments[i].mass - t.segments[i].mass) < 1e-12
    assert report["missing"] == [] and report["incomplete"] == []
    assert report["side"] == "right" and not report["mirrored"]
    np.testing.assert_array_equal(report["rotation"], np.eye(3))
    # the built trial goes through the joint kinematics and the inverse dynamics
    kid3d.joint_kinematics(built)
    kid3d.inverse_dynamics(built, "GC", f=100.0, fc=6.0)


def test_missing_markers_are_reported_by_label_and_frames():
    t, m = gait_markers()
    m = m.copy()
    m[20:25, GAIT_LABELS.index("RLE")] = np.nan
    built, report = kid3d.trial_from_markers(GAIT_LABELS, m, 100.0, "toolbox-gait", ics=True, mass=90.0)
    assert report["missing"] == [("RLE", [(20, 25)])]
    assert (2, [(20, 25)]) in report["incomplete"] and (3, [(20, 25)]) in report["incomplete"]
    q = built.segments[3].Q
    # the knee centre is lost on those frames: rD (and u, w) are NaN, rP (the hip) is not
    assert np.isnan(q[20:25, 6:9]).all() and np.isfinite(q[20:25, 3:6]).all()
    assert np.isfinite(q[:20]).all() and np.isfinite(q[25:]).all()


def test_bad_input_raises_named_errors():
    t, m = gait_markers()
    with pytest.raises(kid3d.InvalidValueError, match="RMH5"):
        labels = list(GAIT_LABELS)
        labels[2] = "XXX"
        kid3d.trial_from_markers(labels, m, 100.0, "toolbox-gait", ics=True, mass=90.0)
    with pytest.raises(kid3d.InvalidValueError, match="left side"):
        kid3d.trial_from_markers(GAIT_LABELS, m, 100.0, "toolbox-gait", "left", ics=True, mass=90.0)
    with pytest.raises(kid3d.InvalidValueError, match="body mass"):
        kid3d.trial_from_markers(GAIT_LABELS, m, 100.0, "toolbox-gait", ics=True)
    with pytest.raises(kid3d.InvalidValueError, match="body mass"):
        kid3d.trial_from_markers(GAIT_LABELS, m, 100.0, "toolbox-gait", ics=True, mass=-3.0)
    with pytest.raises(kid3d.InvalidValueError, match="no bundled marker set"):
        kid3d.trial_from_markers(GAIT_LABELS, m, 100.0, "nope", ics=True, mass=90.0)
    with pytest.raises(kid3d.ShapeError):
        kid3d.trial_from_markers(GAIT_LABELS[:-1], m, 100.0, "toolbox-gait", ics=True, mass=90.0)
    with pytest.raises(kid3d.InvalidValueError, match="hip"):
        kid3d.trial_from_markers(GAIT_LABELS, m, 100.0, "toolbox-gait", ics=True, mass=90.0, hip="nope")
    m2 = m.copy()
    m2[7, GAIT_LABELS.index("RMH1")] = m2[7, GAIT_LABELS.index("RCAL")]
    m2[7, GAIT_LABELS.index("RMH5")] = m2[7, GAIT_LABELS.index("RCAL")]
    with pytest.raises(kid3d.DegenerateGeometryError, match="foot, frame 7"):
        kid3d.trial_from_markers(GAIT_LABELS, m2, 100.0, "toolbox-gait", ics=True, mass=90.0)


def test_a_mirror_image_left_side_builds_like_the_right(tmp_path):
    t, m = gait_markers()
    # a left limb that mirrors the dataset's right limb (ICS Z -> -Z), with the pelvis
    mirrored = m * np.array([1.0, 1.0, -1.0])
    labels = ["L" + s[1:] for s in GAIT_LABELS[:10]] + ["LASIS", "RASIS", "LPSIS", "RPSIS"]
    right, _ = kid3d.trial_from_markers(GAIT_LABELS, m, 100.0, "toolbox-gait", ics=True, mass=90.0)
    left, rep = kid3d.trial_from_markers(labels, mirrored, 100.0, "toolbox-gait", "left", ics=True, mass=90.0)
    assert rep["mirrored"]
    for i in range(1, 5):
        np.testing.assert_allclose(left.segments[i].Q, right.segments[i].Q, rtol=0, atol=1e-12)
    # a marker set read from a file
    path = tmp_path / "set.toml"
    path.write_text('name = "mine"\nlimb = "lower"\n[points]\ncalcaneus = "{side}CAL"\n')
    with pytest.raises(kid3d.InvalidValueError, match="needs the point"):
        kid3d.trial_from_markers(GAIT_LABELS, m, 100.0, str(path), ics=True, mass=90.0)
