"""The Dask helper's overhead per trial: generated trials through kid3d.batch (local, rayon,
`--workers` threads) and through kid3d.dask.batch on a LocalCluster of `--workers`
single-threaded worker processes, both timed end to end (tables as NumPy dicts).

    python python/benchmarks/batch_dask.py [--trials N] [--workers W]

Prints both wall times, their difference per trial (the overhead: planning on the client,
task scheduling, shipping the per-trial tables back, concatenation) and checks that the
tables agree.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

import kid3d
import kid3d.dask


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    from dask.distributed import Client, LocalCluster

    with tempfile.TemporaryDirectory() as d:
        kid3d.generate_trials(d, trials=a.trials, subjects=10, broken_every=50)
        kid3d.batch(d, jobs=1, as_="numpy")  # warm the file cache
        t0 = time.perf_counter()
        local = kid3d.batch(d, jobs=a.workers, as_="numpy")
        t_local = time.perf_counter() - t0
        with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            with Client(cluster) as client:
                kid3d.dask.batch(d, client, as_="numpy")  # warm the workers' imports
                t0 = time.perf_counter()
                remote = kid3d.dask.batch(d, client, as_="numpy")
                t_dask = time.perf_counter() - t0
    same = all(
        np.array_equal(local[n][c], remote[n][c], equal_nan=local[n][c].dtype.kind == "f")
        for n in local
        for c in local[n]
        if c != "seconds"
    )
    print(f"{a.trials} trials, {a.workers} workers: local {t_local:.2f} s ({1e3 * t_local / a.trials:.1f} ms/trial), "
          f"dask {t_dask:.2f} s ({1e3 * t_dask / a.trials:.1f} ms/trial); overhead {1e3 * (t_dask - t_local) / a.trials:.1f} ms/trial; "
          f"tables identical: {same}")


if __name__ == "__main__":
    main()
