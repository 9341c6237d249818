"""Times kid3d.read_c3d (the allocating Python API users call) on the treadmill trial of
../shared/c3d (3.6 MB) and, for comparison, ezc3d when it is installed.

    python python/benchmarks/read_c3d.py [FILE] [--repeat N]

Prints the median and best times in ms and the throughput in MB/s.
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import time
import warnings

import kid3d

DEFAULT = pathlib.Path(__file__).resolve().parents[2].parent / "shared" / "c3d" / "gaitalytics_treadmill_events.c3d"


def timed(fn, repeat: int) -> list[float]:
    fn()  # warm the file cache and the import
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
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
    print(
        f"kid3d.read_c3d {path.name}: median {statistics.median(t) * 1e3:.2f} ms, best {min(t) * 1e3:.2f} ms "
        f"({size / statistics.median(t):.0f} MB/s)"
    )
    try:
        import ezc3d
    except ImportError:
        return
    t = timed(lambda: ezc3d.c3d(str(path)), max(3, args.repeat // 10))
    print(f"ezc3d.c3d      {path.name}: median {statistics.median(t) * 1e3:.1f} ms ({size / statistics.median(t):.0f} MB/s)")


if __name__ == "__main__":
    main()
