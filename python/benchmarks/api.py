"""Times the Python API users call -- ``inverse_dynamics`` (four methods), ``optimise``
("SSS"), ``joint_kinematics`` and ``landmark_kinematics`` -- on the gait trial of
../shared/data/gait tiled to 131, 10,000 and 100,000 frames, and prints ns/frame beside the
Rust API of the same build (``kid3d._kid3d._bench``, timed inside the wheel with the GIL
released): the allocating call and, for the inverse dynamics, the reused outputs (``_into``).

    python python/benchmarks/api.py [--frames 131,10000,100000] [--repeat 5] [--read]

Rounds alternate the Rust and the Python runs in one process (each round: the Rust API
best of two, then the Python call best of two); the columns are the best over ``--repeat``
rounds and ``median Py/alloc`` the median over the rounds of each round's ratio, which a
shared machine's load disturbs least. ``--read``
also reads every attribute of each result (what a user who looks at all of them pays);
without it a Python figure is the call and the joint forces and moments (made with the
result). Run by hand, not in CI; on a shared machine note the load (printed).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import time
from typing import Callable

import numpy as np

import kid3d
from kid3d import _kid3d

SHARED = pathlib.Path(__file__).resolve().parents[2].parent / "shared" / "data" / "gait"
ATTRS = ["omega", "alpha", "v", "a", "R", "rP", "euler", "quaternions", "W", "H", "phi", "Js", "qdd"]


def tiled(t: kid3d.Trial, n: int) -> kid3d.Trial:
    """The trial's frames repeated to ``n`` frames (as the Rust benches' ``repeat_frames``)."""
    idx = np.arange(n) % t.n_frames
    segs = []
    for s in t.segments:
        markers = s.markers[idx] if s.n_markers else None
        segs.append(kid3d.Segment(s.Q[idx], markers, s.mass, s.com, s.inertia))
    return kid3d.Trial(segs, t.grf_force[idx], t.grf_moment[idx])


def best(fn: Callable[[], object], repeat: int) -> float:
    """Best wall time of ``fn()`` in seconds; its result is freed outside the clock."""
    out = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = fn()
        out = min(out, time.perf_counter() - t0)
        del r
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--frames", default="131,10000,100000")
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--read", action="store_true", help="read every attribute of each result")
    p.add_argument("--skip-optimise", action="store_true")
    a = p.parse_args()
    gait = kid3d.load_mat(SHARED / "Segment.mat", SHARED / "Joint.mat")
    print(f"kid3d {kid3d.__version__}, load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print(f"{'work':<28}{'frames':>8}{'Python':>10}{'Rust alloc':>12}{'Rust _into':>12}{'Py/alloc':>10}{'alloc/into':>12}{'median Py/alloc':>18}")

    def row(work: str, n: int, py: float, rust: dict, median: float | None = None) -> None:
        alloc = rust["allocating"]
        into = rust.get("into")
        k = 1e9 / n
        cols = f"{py * k:>10.0f}{alloc * k:>12.0f}" + (f"{into * k:>12.0f}" if into else f"{'':>12}")
        cols += f"{py / alloc:>10.2f}" + (f"{alloc / into:>12.2f}" if into else f"{'':>12}")
        if median is not None:
            cols += f"{median:>18.2f}"
        print(f"{work:<28}{n:>8}{cols}", flush=True)

    def rounds(
        rust_fn: Callable[[], dict], py_fn: Callable[[], object], k: int
    ) -> tuple[float, dict, float]:
        """``k`` rounds of (Rust best of two, Python best of two): the best of each and the
        median of the rounds' Python / Rust-allocating ratios."""
        pys: list[float] = []
        rusts: list[dict] = []
        for _ in range(k):
            rusts.append(rust_fn())
            pys.append(best(py_fn, 2))
        rust = {key: min(r[key] for r in rusts) for key in rusts[0]}
        ratios = sorted(p / r["allocating"] for p, r in zip(pys, rusts))
        return min(pys), rust, float(np.median(ratios))

    for n in [int(x) for x in a.frames.split(",")]:
        t = tiled(gait, n)
        r = a.repeat if n > 1000 else 20 * a.repeat
        for m in ["VE", "HM", "WQ", "GC"]:

            def call() -> object:
                d = kid3d.inverse_dynamics(t, m, 100.0, 6.0)
                if a.read:
                    for attr in ATTRS:
                        getattr(d, attr)
                return d

            py, rust, med = rounds(
                lambda: _kid3d._bench("inverse_dynamics", t, m, 100.0, 6.0, 2), call, r
            )
            row(f"inverse_dynamics {m}", n, py, rust, med)
        py, rust, med = rounds(
            lambda: _kid3d._bench("joint_kinematics", t, None, 100.0, 6.0, 2),
            lambda: kid3d.joint_kinematics(t),
            r,
        )
        row("joint_kinematics", n, py, rust, med)
        if not a.skip_optimise and n <= 10_000:
            ro = max(1, r // 5)
            py, rust, med = rounds(
                lambda: _kid3d._bench("optimise", t, "SSS", 100.0, 6.0, 2),
                lambda: kid3d.optimise(t, "SSS"),
                ro,
            )
            row("optimise SSS", n, py, rust, med)
        # landmark kinematics: the four markers of segment 1 as landmarks, equal weights
        s = t.segments[1]
        if s.n_markers >= 3:
            rr = np.ascontiguousarray(s.markers)
            w = np.ones(s.n_markers)
            tl = best(lambda: kid3d.landmark_kinematics(w, rr), r)
            print(f"{'landmark_kinematics':<28}{n:>8}{tl * 1e9 / n:>10.0f}", flush=True)


if __name__ == "__main__":
    main()
