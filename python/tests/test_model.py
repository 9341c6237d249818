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


# --- trial_from_c3d -------------------------------------------------------------------------


def gait_c3d() -> tuple[kid3d.C3d, np.ndarray]:
    """The gait dataset's markers as an in-memory C3d (its Y is up: the build is told)."""
    t, m = gait_markers()
    c = kid3d.C3d(100.0, t.n_frames).with_points(GAIT_LABELS, m)
    return c, m


def test_trial_from_c3d_builds_what_trial_from_markers_builds(tmp_path):
    c, m = gait_c3d()
    want, want_rep = kid3d.trial_from_markers(GAIT_LABELS, m, 100.0, "toolbox-gait", mass=90.0, vertical="+Y")
    got, rep = kid3d.trial_from_c3d(c, "toolbox-gait", mass=90.0, vertical="+Y")
    for i in range(5):
        np.testing.assert_array_equal(got.segments[i].Q, want.segments[i].Q)
        np.testing.assert_array_equal(got.segments[i].markers, want.segments[i].markers)
    assert rep["segment_length"] == want_rep["segment_length"]
    assert set(rep["centres"]) == {"hip", "knee", "ankle", "lumbar", "contralateral hip"}
    # the knee centre is the thigh's rD
    np.testing.assert_array_equal(rep["centres"]["knee"], got.segments[3].Q[:, 6:9])
    # from a file written by kid3d: the same within float32 storage; the set guessed
    path = tmp_path / "gait.c3d"
    kid3d.write_c3d(path, c)
    from_file, rep2 = kid3d.trial_from_c3d(path, mass=90.0, vertical="+Y")
    assert rep2["marker_set"] == "toolbox-gait"
    assert rep2["notes"][0].startswith("marker set guessed from the labels: toolbox-gait")
    assert kid3d.guess_markerset(path) == "toolbox-gait"
    for i in range(1, 5):
        np.testing.assert_allclose(from_file.segments[i].Q, want.segments[i].Q, rtol=0, atol=1e-5)


def test_trial_from_c3d_both_sides_and_bad_input():
    c, m = gait_c3d()
    # the dataset has a right leg only: "both" fails on the left, naming it
    with pytest.raises(kid3d.InvalidValueError, match="left side"):
        kid3d.trial_from_c3d(c, "toolbox-gait", "both", mass=90.0, vertical="+Y")
    # a left leg made by mirroring: both sides, right first, identical segments
    left_labels = ["L" + s[1:] for s in GAIT_LABELS[:10]]
    mirrored = m[:, :10] * np.array([1.0, 1.0, -1.0])
    two = c.with_points(left_labels, mirrored)
    pairs = kid3d.trial_from_c3d(two, "toolbox-gait", "both", mass=90.0, ics=True)
    assert isinstance(pairs, list) and [r["side"] for _, r in pairs] == ["right", "left"]
    assert [r["mirrored"] for _, r in pairs] == [False, True]
    # the pelvis is not symmetric, so the hips differ; the foot and shank, which do not
    # depend on the hip, are the right side's
    for i in (1, 2):
        np.testing.assert_allclose(pairs[1][0].segments[i].Q, pairs[0][0].segments[i].Q, rtol=0, atol=1e-12)
    with pytest.raises(kid3d.InvalidValueError, match="side"):
        kid3d.trial_from_c3d(c, "toolbox-gait", "up", mass=90.0)
    with pytest.raises(kid3d.InvalidValueError, match="body mass"):
        kid3d.trial_from_c3d(c, "toolbox-gait", vertical="+Y")
    with pytest.raises(kid3d.C3dFileNotFoundError):
        kid3d.trial_from_c3d("no/such/file.c3d", "toolbox-gait", mass=90.0)
    with pytest.raises(kid3d.DTypeError):
        kid3d.trial_from_c3d(3.0, "toolbox-gait", mass=90.0)  # type: ignore[arg-type]
    with pytest.raises(kid3d.InvalidValueError, match="no bundled marker set matches"):
        kid3d.guess_markerset(kid3d.C3d(100.0, 2).with_points(["A"], np.zeros((2, 1, 3))))


def test_trial_from_c3d_on_the_treadmill_trial():
    from conftest import shared_dir

    path = shared_dir() / "c3d" / "gaitalytics_treadmill_events.c3d"
    with pytest.warns(kid3d.C3dWarning):
        c = kid3d.read_c3d(path)
    pairs = kid3d.trial_from_c3d(c, side="both")
    for t, rep in pairs:
        assert rep["marker_set"] == "hbm2" and t.n_frames == c.n_frames
        assert rep["body_mass"] == float(np.asarray(c.parameter("PROCESSING", "Bodymass")).ravel()[0])
        assert rep["missing"] == [] and rep["incomplete"] == []
        # the lab's Z is up (POINT:Y_SCREEN): the ICS Y is the lab's Z
        np.testing.assert_allclose(rep["rotation"][1], [0.0, 0.0, 1.0], atol=1e-12)
        kid3d.joint_kinematics(t)


def test_trial_from_c3d_plug_in_gait_gives_vicons_knee_centre_and_hip_angles():
    """Plug-in Gait's chord and hip (hip="plug-in-gait", the marker diameter given: the file
    has none) on a Plug-in Gait file: the knee centre is Vicon's femur origin (RFEO) within
    float32 storage and the hip angles Vicon's RHipAngles within 0.01 degrees; the paper's
    Davis angles move the hip, and a bad diameter is a ValueError naming it."""
    from conftest import shared_dir

    path = shared_dir() / "c3d" / "btk_PiG_Motion3_FF.c3d"
    with pytest.warns(kid3d.C3dWarning):  # its plates' origins
        c = kid3d.read_c3d(path)
    pairs = kid3d.trial_from_c3d(c, "plug-in-gait", "both", hip="plug-in-gait", marker_diameter=0.014)
    for (t, rep), s in zip(pairs, "RL"):
        rotation = rep["rotation"]
        knee = rep["centres"]["knee"]
        if rep["mirrored"]:
            knee = knee * np.array([1.0, 1.0, -1.0])
        knee_lab = knee @ rotation  # p_lab = R^T p_ics, frames first
        np.testing.assert_allclose(knee_lab, c.point(s + "FEO"), rtol=0, atol=1e-5)
        vicon = c.point(s + "HipAngles") if c.point_index(s + "HipAngles") is not None else c.point(s + "HipAnglesV")
        hip = kid3d.joint_kinematics(t).angles[3]
        np.testing.assert_allclose(np.degrees(hip), np.degrees(vicon), rtol=0, atol=0.01)
    _, davis = kid3d.trial_from_c3d(c, "plug-in-gait", hip="davis", marker_diameter=0.014)
    shift = np.linalg.norm(davis["centres"]["hip"] - pairs[0][1]["centres"]["hip"], axis=1)
    assert np.all((shift > 1e-4) & (shift < 1e-3))
    with pytest.raises(kid3d.InvalidValueError, match="marker_diameter"):
        kid3d.trial_from_c3d(c, "plug-in-gait", marker_diameter=-1.0)
