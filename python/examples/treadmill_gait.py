"""A treadmill trial end to end: from the C3D file to joint angles and moments per gait cycle.

The trial (default: ``<repo>/../shared/c3d/gaitalytics_treadmill_events.c3d``, two belts,
both legs, 43 events) goes through kid3d's functions one by one, as a user would chain them:

1. ``trial_from_c3d(..., forces=True)``: each side's segments from the markers, and its
   segment 0 and ground wrench from the force plates, given to the foot over them (the
   report's ``"forces"`` flags the frames where two feet load one plate);
2. ``optimise`` (SSS) and ``joint_kinematics``: the JCS angles;
3. ``inverse_dynamics`` (GC, 6 Hz): the JCS moments, discarded where the load is unknown;
4. ``gait_cycles`` (the file's events; the plates' or the markers' without them) and
   ``normalise_cycles``: 101 points per cycle, mean ± SD over the cycles;
5. matplotlib: sagittal angles (deg) and moments (N m/kg) of the ankle, knee and hip, left
   red, right green, the mean foot off marked.

``--out DIR``: where the PNG goes (default ``./kid3d-out/figures``).
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import warnings
from typing import Any, Dict, List, Literal, Optional

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _common as c  # noqa: E402

import kid3d  # noqa: E402

DEFAULT_C3D = c.REPO.parent / "shared" / "c3d" / "gaitalytics_treadmill_events.c3d"
COLOURS = {"left": "tab:red", "right": "tab:green"}


def side_cycles(path: pathlib.Path, side: Literal["left", "right"], fc: float) -> Dict[str, Any]:
    """One side through the chain: normalised sagittal angles (deg) and moments (N m/kg)
    per cycle, the cycles and the foot offs (% of the cycle)."""
    trial, report = kid3d.trial_from_c3d(path, side=side, forces=True)
    rate = kid3d.read_c3d(path).point_rate
    forces = report["forces"]
    optimised, _ = kid3d.optimise(trial, "SSS")
    angles = kid3d.joint_kinematics(optimised).angles  # (4, n, 3), joints 1..3 used
    dyn = kid3d.inverse_dynamics(optimised, "GC", f=rate, fc=fc)  # ICS Y up: gravity implied
    moments = dyn.moment_jcs.copy()  # (4, n, 3)
    unknown = forces["flagged"] | forces["lost"]
    moments[:, unknown, :] = np.nan  # a plate under both feet: the load is unknown there
    cycles = kid3d.gait_cycles(path, side)
    mass = float(report["body_mass"])
    out: Dict[str, Any] = {"cycles": cycles, "flagged": int(forces["flagged"].sum())}
    # sagittal: the first JCS component at every joint (flexion / extension)
    out["angle"] = {j: np.degrees(kid3d.normalise_cycles(angles[j][:, 0], cycles)) for j in c.JOINTS}
    out["moment"] = {j: kid3d.normalise_cycles(moments[j][:, 0], cycles) / mass for j in c.JOINTS}
    out["foot_off"] = float(np.mean([100.0 * (fo - a) / (b - a) for a, fo, b in cycles]))
    return out


def main(argv: Optional[List[str]] = None) -> List[pathlib.Path]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--c3d", type=pathlib.Path, default=DEFAULT_C3D, help="the trial (default: %(default)s)")
    p.add_argument("--out", type=pathlib.Path, default=c.DEFAULT_OUT, help="folder of the PNG (default: %(default)s)")
    p.add_argument("--fc", type=float, default=6.0, help="cut-off frequency of the inverse dynamics (Hz)")
    args = p.parse_args(argv)
    order: List[Literal["left", "right"]] = ["left", "right"]
    sides = {side: side_cycles(args.c3d, side, args.fc) for side in order}
    for side, s in sides.items():
        print(f"{side}: {len(s['cycles'])} cycles, foot off at {s['foot_off']:.1f} % on average, {s['flagged']} frames flagged (two feet on one plate)")

    plt = c.pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5), sharex=True)
    pct = np.linspace(0.0, 100.0, 101)
    for row, (quantity, unit) in enumerate((("angle", "deg"), ("moment", "N m/kg"))):
        for col, j in enumerate(c.JOINTS):
            ax = axes[row][col]
            for side, s in sides.items():
                curves = s[quantity][j]
                with warnings.catch_warnings():  # points where every cycle's load is unknown
                    warnings.simplefilter("ignore", RuntimeWarning)
                    mean = np.nanmean(curves, axis=0)
                    sd = np.nanstd(curves, axis=0, ddof=1)
                colour = COLOURS[side]
                ax.fill_between(pct, mean - sd, mean + sd, color=colour, alpha=0.25, linewidth=0)
                ax.plot(pct, mean, color=colour, linewidth=2, label=f"{side} ({len(curves)} cycles)")
                ax.axvline(s["foot_off"], color=colour, linestyle="--", linewidth=1)
            ax.axhline(0.0, color="0.6", linewidth=0.8)
            ax.set_title(f"{c.JOINT_NAMES[j]} sagittal {quantity}")
            ax.set_ylabel(unit)
            if row == 1:
                ax.set_xlabel("gait cycle (%)")
    axes[0][0].legend(loc="best", fontsize=8)
    fig.suptitle(f"{args.c3d.name}: mean ± SD per gait cycle (kid3d's JCS signs; dashed: foot off)")
    fig.tight_layout()
    written: List[pathlib.Path] = []
    c.save(fig, args.out, "treadmill_gait_cycles.png", written)
    return written


if __name__ == "__main__":
    main()
