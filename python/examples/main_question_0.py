"""Main_Question_0: which data format?

The toolbox's input: ``Segment(i).Q`` (natural coordinates [u; rP; rD; w] of the force
plate, foot, shank, thigh, pelvis), ``Segment(i).rM`` (skin markers), the inertial
parameters (m, rCs, Is) and ``Joint(1).F`` / ``.M`` (the ground wrench at the centre of
pressure). This script prints them and plots the natural coordinates, the markers and the
ground wrench over the trial.
"""

from __future__ import annotations

import pathlib
import sys
from typing import List, Optional

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _common as c  # noqa: E402

Q_PARTS = (("u", 0, "-"), ("rP", 3, "m"), ("rD", 6, "m"), ("w", 9, "-"))
XYZ = ("X (progression)", "Y (vertical)", "Z (right)")


def main(argv: Optional[List[str]] = None) -> List[pathlib.Path]:
    args = c.parser(__doc__.splitlines()[0]).parse_args(argv)
    trial = c.load(args.data)
    plt = c.pyplot()
    written: List[pathlib.Path] = []
    n = trial.n_frames
    x = c.trial_axis(n)

    print(f"Trial: {n} frames, {len(trial.segments)} segments")
    for i, s in enumerate(trial.segments):
        line = f"  Segment {i} ({c.SEGMENT_NAMES[i]}): Q {s.Q.shape}, markers {s.markers.shape}"
        if s.mass is not None and s.com is not None and s.inertia is not None:
            line += f", m = {s.mass:.3f} kg, rCs = {np.round(s.com, 4)} m, diag(Is) = {np.round(np.diag(s.inertia), 4)} kg m^2"
        print(line)
    print(f"  Joint 0 (ground): F {trial.grf_force.shape} N, M {trial.grf_moment.shape} N m at the centre of pressure")

    # Natural coordinates: rows = segments, columns = u, rP, rD, w.
    fig, axes = plt.subplots(5, 4, figsize=(17, 16), sharex=True)
    for i, s in enumerate(trial.segments):
        for k, (name, off, unit) in enumerate(Q_PARTS):
            ax = axes[i, k]
            for d in range(3):
                ax.plot(x, s.Q[:, off + d], label=XYZ[d])
            ax.set_title(f"Segment {i} ({c.SEGMENT_NAMES[i]}): {name}", fontsize=10)
            ax.set_ylabel(f"{name} ({unit})")
            ax.grid(True, alpha=0.3)
            if i == 4:
                ax.set_xlabel("% of the trial")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Main_Question_0 - natural coordinates Q = [u; rP; rD; w] of each segment (ICS)")
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    c.save(fig, args.out, "MQ0_segment_Q.png", written)

    # Markers: per segment, the three coordinates of every marker.
    fig, axes = plt.subplots(4, 3, figsize=(15, 13), sharex=True)
    for r, i in enumerate(range(1, 5)):
        m = trial.segments[i].markers
        for d in range(3):
            ax = axes[r, d]
            for k in range(m.shape[1]):
                ax.plot(x, m[:, k, d], label=f"marker {k + 1}")
            ax.set_title(f"Segment {i} ({c.SEGMENT_NAMES[i]}) markers: {XYZ[d]}", fontsize=10)
            ax.set_ylabel(f"{XYZ[d].split()[0]} (m)")
            ax.grid(True, alpha=0.3)
            if r == 3:
                ax.set_xlabel("% of the trial")
        axes[r, 0].legend(fontsize=8)
    fig.suptitle("Main_Question_0 - skin markers rM of each segment (ICS)")
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    c.save(fig, args.out, "MQ0_markers.png", written)

    # Ground wrench and centre of pressure.
    cop = trial.segments[0].Q[:, 3:6]
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    for ax, y, name, ylabel in (
        (axes[0], trial.grf_force, "force of the foot on the plate", "force (N)"),
        (axes[1], trial.grf_moment, "moment at the centre of pressure", "moment (N m)"),
        (axes[2], cop, "centre of pressure (Segment 0 rP)", "position (m)"),
    ):
        for d in range(3):
            ax.plot(x, y[:, d], label=XYZ[d])
        ax.set_title(f"Joint 0 (ground): {name}", fontsize=10)
        ax.set_xlabel("% of the trial")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Main_Question_0 - ground wrench Joint(1).F, Joint(1).M (ICS)")
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    c.save(fig, args.out, "MQ0_ground_wrench.png", written)
    return written


if __name__ == "__main__":
    main()
