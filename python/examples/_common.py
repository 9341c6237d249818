"""Shared support of the Main_Question_* demonstrations: options, loading, plotting.

Every demonstration script has ``main(argv=None)`` with the options

* ``--data DIR``: a folder holding ``Segment.mat`` and ``Joint.mat`` (default: kid3d's
  embedded synthetic gait trial, ``<repo>/data/synthetic_gait``);
* ``--out DIR``: where the PNG figures go (default ``./kid3d-out/figures``);
* ``--f HZ`` / ``--fc HZ``: sampling and derivative cut-off frequencies (inverse dynamics).

Indices are kid3d's (MATLAB's minus one): segment 0 = force plate, 1 = foot, 2 = shank,
3 = thigh, 4 = pelvis; joint 1 = ankle, 2 = knee, 3 = hip (joint i links distal segment i to
proximal segment i + 1).
"""

from __future__ import annotations

import argparse
import pathlib
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

import kid3d

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[1]
DEFAULT_DATA = REPO / "data" / "synthetic_gait"
DEFAULT_OUT = pathlib.Path("kid3d-out") / "figures"

SEGMENT_NAMES = ("force plate", "foot", "shank", "thigh", "pelvis")
JOINT_NAMES = {1: "ankle", 2: "knee", 3: "hip"}
JOINTS = (1, 2, 3)

# JCS components [e1, e2, e3]: ankle ZYX (e1 = Z of the shank, e2 floating, e3 = X of the
# foot), knee and hip ZXY (e1 = Z of the proximal segment, e2 floating, e3 = Y of the distal).
ANGLE_COMPONENTS = {
    1: ("dorsiflexion / plantarflexion", "internal / external rotation", "inversion / eversion"),
    2: ("flexion / extension", "adduction / abduction", "internal / external rotation"),
    3: ("flexion / extension", "adduction / abduction", "internal / external rotation"),
}
AXIS_COMPONENTS = {
    1: ("e1 = Z shank", "e2 = floating axis", "e3 = X foot"),
    2: ("e1 = Z thigh", "e2 = floating axis", "e3 = Y shank"),
    3: ("e1 = Z pelvis", "e2 = floating axis", "e3 = Y thigh"),
}
DISPLACEMENT_COMPONENTS = {
    1: ("along e1 (medio-lateral)", "along e2 (floating)", "along e3 (antero-posterior)"),
    2: ("along e1 (medio-lateral)", "along e2 (floating)", "along e3 (proximo-distal)"),
    3: ("along e1 (medio-lateral)", "along e2 (floating)", "along e3 (proximo-distal)"),
}


def parser(description: str) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=description)
    p.add_argument(
        "--data",
        type=pathlib.Path,
        default=DEFAULT_DATA,
        help="folder with Segment.mat and Joint.mat (default: %(default)s)",
    )
    p.add_argument(
        "--out",
        type=pathlib.Path,
        default=DEFAULT_OUT,
        help="folder of the PNG figures (default: %(default)s)",
    )
    p.add_argument("--f", type=float, default=100.0, help="sampling frequency, Hz (default 100)")
    p.add_argument(
        "--fc", type=float, default=6.0, help="cut-off frequency of the derivatives, Hz (default 6)"
    )
    return p


def load(data: pathlib.Path) -> kid3d.Trial:
    data = pathlib.Path(data)
    seg, joint = data / "Segment.mat", data / "Joint.mat"
    if not seg.is_file() or not joint.is_file():
        raise SystemExit(f"{data}: Segment.mat and Joint.mat expected")
    trial = kid3d.load_mat(seg, joint)
    print(f"loaded {data} ({trial.n_frames} frames)")
    return trial


def pyplot() -> Any:
    """matplotlib.pyplot with the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def trial_axis(n: int) -> np.ndarray:
    """The x axis: % of the trial (the toolbox's trials hold one gait cycle, kid3d's
    embedded trial four)."""
    return np.linspace(0.0, 100.0, n)


def save(fig: Any, out: pathlib.Path, name: str, written: List[pathlib.Path]) -> pathlib.Path:
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
    written.append(path)
    print(f"wrote {path}")
    return path


def compare_joints(
    curves: Mapping[str, np.ndarray],
    *,
    quantity: str,
    unit: str,
    components: Mapping[int, Sequence[str]],
    title: str,
    out: pathlib.Path,
    name: str,
    written: List[pathlib.Path],
    scale: float = 1.0,
    joints: Sequence[int] = JOINTS,
    styles: Optional[Mapping[str, Dict[str, Any]]] = None,
) -> pathlib.Path:
    """One figure: rows = joints, columns = the 3 components; one curve per entry of
    ``curves`` (label -> (4, n, 3) array indexed by joint), multiplied by ``scale``."""
    plt = pyplot()
    fig, axes = plt.subplots(
        len(joints), 3, figsize=(15, 3.6 * len(joints)), squeeze=False, sharex=True
    )
    for r, j in enumerate(joints):
        for c in range(3):
            ax = axes[r, c]
            for label, y in curves.items():
                y = np.asarray(y)
                style = dict(styles.get(label, {})) if styles else {}
                ax.plot(trial_axis(y.shape[1]), scale * y[j, :, c], label=label, **style)
            ax.set_title(f"{JOINT_NAMES[j].capitalize()} {quantity}: {components[j][c]}", fontsize=10)
            ax.set_ylabel(f"{JOINT_NAMES[j]} {quantity} ({unit})")
            ax.grid(True, alpha=0.3)
            if r == len(joints) - 1:
                ax.set_xlabel("% of the trial")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.suptitle(title, fontsize=13)
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=10, bbox_to_anchor=(0.5, 0.965))
    fig.tight_layout(rect=(0, 0, 1, 0.935))
    return save(fig, out, name, written)


def print_differences(curves: Mapping[str, np.ndarray], what: str, unit: str, scale: float = 1.0) -> None:
    """Max |difference| of every curve set against the first one, per joint and component."""
    labels = list(curves)
    ref = np.asarray(curves[labels[0]])
    for label in labels[1:]:
        d = scale * np.nanmax(np.abs(np.asarray(curves[label])[1:] - ref[1:]), axis=1)
        rows = ", ".join(
            f"{JOINT_NAMES[j]} [{' '.join(f'{v:.3g}' for v in d[j - 1])}]" for j in JOINTS
        )
        print(f"  {what}: max |{label} - {labels[0]}| ({unit}) per component: {rows}")


# --- joint kinematics from homogeneous matrices, in NumPy (for Main_Question_1) -------------


def euler_mobile(R: np.ndarray, sequence: str) -> np.ndarray:
    """Angles (n, 3) (rad) of the mobile (intrinsic) sequence "ZYX", "ZXY" or "XZY":
    R = R_a(t1) R_b(t2) R_c(t3); returned in the order of the sequence."""
    if sequence == "ZXY":
        t1 = np.arctan2(-R[:, 0, 1], R[:, 1, 1])
        t2 = np.arcsin(np.clip(R[:, 2, 1], -1, 1))
        t3 = np.arctan2(-R[:, 2, 0], R[:, 2, 2])
    elif sequence == "ZYX":
        t1 = np.arctan2(R[:, 1, 0], R[:, 0, 0])
        t2 = np.arcsin(np.clip(-R[:, 2, 0], -1, 1))
        t3 = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    elif sequence == "XZY":
        t1 = np.arctan2(R[:, 2, 1], R[:, 1, 1])
        t2 = np.arcsin(np.clip(-R[:, 0, 1], -1, 1))
        t3 = np.arctan2(R[:, 0, 2], R[:, 0, 0])
    else:
        raise ValueError(sequence)
    return np.stack([t1, t2, t3], axis=1)


def jcs_displacements(T: np.ndarray, distal_axis: int) -> np.ndarray:
    """Non-orthogonal projection (n, 3) of the joint translation T[:, :3, 3] on
    (e1 = Z of the proximal frame, e2 = floating axis, e3 = column ``distal_axis`` of the
    distal frame), all expressed in the proximal frame."""
    n = T.shape[0]
    e1 = np.tile([0.0, 0.0, 1.0], (n, 1))
    e3 = T[:, :3, distal_axis]
    e2 = np.cross(e1, e3) if distal_axis == 0 else np.cross(e3, e1)
    e2 /= np.linalg.norm(e2, axis=1, keepdims=True)
    B = np.stack([e1, e2, e3], axis=2)  # columns
    return np.linalg.solve(B, T[:, :3, 3][:, :, None])[:, :, 0]


def joint_matrices(trial: kid3d.Trial, proximal: str = "twu", distal: Optional[Dict[int, str]] = None) -> np.ndarray:
    """Joint matrices (4, n, 4, 4) (row 0 NaN): inv(T_proximal) @ T_distal. ``proximal``:
    "twu" (the toolbox's, origin rD, Z = w) or "tuv_rd" (Tuv moved to rD). ``distal``: joint
    -> "tuw" or "tuv" (default: Tuw at the ankle, Tuv at knee and hip, as Joint_Kinematics).
    The hip's translation is centred on its mean over frames, as Joint_Kinematics does."""
    distal = distal or {1: "tuw", 2: "tuv", 3: "tuv"}
    segs = trial.segments
    n = trial.n_frames
    out = np.full((4, n, 4, 4), np.nan)
    for j in JOINTS:
        Qp, Qd = segs[j + 1].Q, segs[j].Q
        if proximal == "twu":
            Tp = kid3d.q2twu(Qp)
        else:
            Tp = kid3d.q2tuv(Qp).copy()
            Tp[:, :3, 3] = Qp[:, 6:9]
        Td = kid3d.q2tuw(Qd) if distal[j] == "tuw" else kid3d.q2tuv(Qd)
        T = np.linalg.solve(Tp, Td)
        if j == 3:
            T[:, :3, 3] -= T[:, :3, 3].mean(axis=0)
        out[j] = T
    return out


def kinematics_from_T(T: np.ndarray, sequences: Optional[Dict[int, str]] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Angles and displacements (4, n, 3) from joint matrices, in the toolbox's component
    order [e1, e2, e3]; ``sequences``: joint -> "ZYX" / "ZXY" / "XZY" (default: ZYX ankle,
    ZXY knee and hip). Alternative sequences are reordered to the toolbox's components:
    ZXY ankle -> [Z, Y, X] (as Main_Question_1's [1, 3, 2]), XZY hip -> [Z, X, Y] ([2, 1, 3])."""
    sequences = sequences or {1: "ZYX", 2: "ZXY", 3: "ZXY"}
    n = T.shape[1]
    ang = np.full((4, n, 3), np.nan)
    disp = np.full((4, n, 3), np.nan)
    for j in JOINTS:
        seq = sequences[j]
        a = euler_mobile(T[j][:, :3, :3], seq)
        if j == 1 and seq == "ZXY":
            a = a[:, [0, 2, 1]]
        elif j != 1 and seq == "XZY":
            a = a[:, [1, 0, 2]]
        ang[j] = a
        disp[j] = jcs_displacements(T[j], 0 if j == 1 else 1)
    return ang, disp


# Components of joint moments and forces (JCS order [e1, e2, e3]; the proximal / distal SCS
# expressions of Main_Question_4 are reordered to the same anatomical meaning).
MOMENT_COMPONENTS = {
    1: ("e1 / Z (dorsi-plantar flexion)", "e2 / Y (internal-external rotation)", "e3 / X (inversion-eversion)"),
    2: ("e1 / Z (flexion-extension)", "e2 / X (adduction-abduction)", "e3 / Y (internal-external rotation)"),
    3: ("e1 / Z (flexion-extension)", "e2 / X (adduction-abduction)", "e3 / Y (internal-external rotation)"),
}
FORCE_COMPONENTS = {
    1: ("e1 / Z (medio-lateral)", "e2 / Y (proximo-distal)", "e3 / X (antero-posterior)"),
    2: ("e1 / Z (medio-lateral)", "e2 / X (antero-posterior)", "e3 / Y (proximo-distal)"),
    3: ("e1 / Z (medio-lateral)", "e2 / X (antero-posterior)", "e3 / Y (proximo-distal)"),
}


def jcs_wrenches(
    trials: Mapping[str, kid3d.Trial], method: Any, f: float, fc: Optional[float], compat: Any = None
) -> Tuple[Dict[str, np.ndarray], Dict[str, np.ndarray]]:
    """JCS forces and moments, (4, n, 3) each, of every labelled trial by one method."""
    forces: Dict[str, np.ndarray] = {}
    moments: Dict[str, np.ndarray] = {}
    for label, t in trials.items():
        dyn = kid3d.inverse_dynamics(t, method, f, fc, compat)
        forces[label] = dyn.force_jcs
        moments[label] = dyn.moment_jcs
    return forces, moments


def plot_wrenches(
    forces: Mapping[str, np.ndarray],
    moments: Mapping[str, np.ndarray],
    *,
    question: str,
    what: str,
    out: pathlib.Path,
    prefix: str,
    written: List[pathlib.Path],
    styles: Optional[Mapping[str, Dict[str, Any]]] = None,
) -> None:
    """The joint moments and forces figures of a Main_Question (3 to 6), with the printed
    maximal differences against the first entry."""
    print_differences(moments, "moments", "N m")
    print_differences(forces, "forces", "N")
    compare_joints(
        moments,
        quantity="moment",
        unit="N m",
        components=MOMENT_COMPONENTS,
        title=f"{question} - impact of {what} on joint moments (proximal on distal segment)",
        out=out,
        name=f"{prefix}_joint_moments.png",
        written=written,
        styles=styles,
    )
    compare_joints(
        forces,
        quantity="force",
        unit="N",
        components=FORCE_COMPONENTS,
        title=f"{question} - impact of {what} on joint forces (proximal on distal segment)",
        out=out,
        name=f"{prefix}_joint_forces.png",
        written=written,
        styles=styles,
    )


def default_styles(labels: Sequence[str]) -> Dict[str, Dict[str, Any]]:
    """Black thick line for the first (reference) entry, then coloured / dashed."""
    cycle_styles = (
        {"color": "tab:blue"},
        {"color": "tab:orange", "ls": "--"},
        {"color": "tab:green", "ls": "-."},
        {"color": "tab:red", "ls": ":"},
    )
    out: Dict[str, Dict[str, Any]] = {}
    for k, label in enumerate(labels):
        out[label] = {"color": "k", "lw": 2.2} if k == 0 else dict(cycle_styles[(k - 1) % len(cycle_styles)])
    return out
