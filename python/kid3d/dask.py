"""``kid3d.dask.batch``: the batch of ``kid3d.batch`` on a Dask cluster, one task per trial.

The plan (files, names, static trials, content hashes) is made on the client, which reads
every file once; each motion trial is then one task calling the wheel's per-trial entry
point on a worker (which must see the files at the same paths: a shared file system), and
the per-trial tables are concatenated in the plan's order (files sorted by path). The
tables are those of ``kid3d.batch`` on the same paths, row for row, except the
``trials.seconds`` column (each trial's time). There is no skip on rerun here.

On a real cluster, e.g. SLURM through dask-jobqueue::

    from dask_jobqueue import SLURMCluster
    from dask.distributed import Client
    cluster = SLURMCluster(cores=8, processes=8, memory="16GB", walltime="02:00:00")
    cluster.scale(jobs=10)                 # 10 nodes of 8 single-threaded workers
    client = Client(cluster)
    tables = kid3d.dask.batch("/shared/lab/**/*.c3d", client)

(``pip install kid3d dask[distributed] dask-jobqueue`` on the nodes as on the client.)
"""

from __future__ import annotations

import os
from typing import Any, Iterable, Optional, Union

from . import _kid3d, _tables

_Path = Union[str, "os.PathLike[str]"]

__all__ = ["batch"]


def _trial(entry: dict[str, Any], settings: tuple[Any, ...]) -> _tables.RawTables:
    return _kid3d._batch_trial(entry, *settings)


def batch(
    paths: Union[_Path, Iterable[_Path]],
    client: Any,
    *,
    manifest: Optional[_Path] = None,
    static_frames: int = 10,
    markerset: Optional[str] = None,
    model: str = "SSS",
    method: str = "GC",
    fc: Optional[float] = 6.0,
    as_: Optional[_tables._As] = None,
) -> dict[str, Any]:
    """The tables of :func:`kid3d.batch` on ``paths``, each trial a task of the Dask
    ``client`` (a ``dask.distributed.Client``); the same arguments (no ``jobs``: the
    cluster's workers; no ``out``/``force``: write the tables yourself). Raises
    ImportError without ``dask.distributed``."""
    import dask.distributed  # type: ignore[import-untyped,import-not-found,unused-ignore]  # noqa: F401  (an ImportError says what is missing)

    plan = _kid3d._batch_plan(paths, None if manifest is None else os.fspath(manifest), static_frames)
    settings = (markerset, model, method, fc)
    futures = client.map(_trial, plan, settings=settings, pure=False)
    parts = client.gather(futures)
    return _tables.convert(_tables.concat(parts), as_ or _tables.default_as())
