"""Times kid3d.read_c3d (the allocating Python API users call) on the treadmill trial of
../shared/c3d (3.6 MB) and, for comparison, ezc3d when it is installed.

    python python/benchmarks/read_c3d.py [FILE] [--repeat N]

Prints the median and best times in ms, the throughput in MB/s, and the calling thread's CPU
time (the read runs on it, GIL released): on a machine shared with other work the wall time
grows, the CPU time hardly.
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import time
import warnings

import kid3d

DEFAULT = pathlib.Path(__file__).resolve().parents[2].parent / "shared" / "c3d" / "gaitalytics_treadmill_events.c3d"


def timed(fn, repeat: int, clock=time.perf_counter) -> list[float]:
    """Times of `fn()`; the result is kept alive until the clock has stopped (freeing it is
    not part of reading)."""
    fn()  # warm the file cache and the import
    out = []
    for _ in range(repeat):
        t0 = clock()
        r = fn()
        out.append(clock() - t0)
        del r
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("file", nargs="?", default=str(DEFAULT))
    ap.add_argument("--repeat", type=int, default=30)
    args = ap.parse_args()
    path = pathlib.Path(args.file)
    size = path.stat().st_size / 1e6
    warnings.simplefilter("ignore", kid3d.C3dWarning)
    t = timed(lambda: kid3d.read_c3d(path), args.repeat)
    cpu = timed(lambda: kid3d.read_c3d(path), args.repeat, time.thread_time)
    print(
        f"kid3d.read_c3d {path.name}: median {statistics.median(t) * 1e3:.2f} ms, best {min(t) * 1e3:.2f} ms "
        f"({size / statistics.median(t):.0f} MB/s); this thread's CPU time median "
        f"{statistics.median(cpu) * 1e3:.2f} ms (the same on a loaded machine)"
    )
    try:
        import ezc3d
    except ImportError:
        return
    t = timed(lambda: ezc3d.c3d(str(path)), max(3, args.repeat // 10))
    print(f"ezc3d.c3d      {path.name}: median {statistics.median(t) * 1e3:.1f} ms ({size / statistics.median(t):.0f} MB/s)")


if __name__ == "__main__":
    main()
