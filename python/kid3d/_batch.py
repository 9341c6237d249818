"""``kid3d.batch``: the gait pipeline over many C3D trials, its tables as DataFrames."""

from __future__ import annotations

import os
from typing import Any, Iterable, Optional, Union

from . import _kid3d, _tables

_Path = Union[str, "os.PathLike[str]"]


def batch(
    paths: Union[_Path, Iterable[_Path]],
    *,
    out: Optional[_Path] = None,
    jobs: Optional[int] = None,
    force: bool = False,
    manifest: Optional[_Path] = None,
    static_frames: int = 10,
    markerset: Optional[str] = None,
    model: str = "SSS",
    method: str = "GC",
    fc: Optional[float] = 6.0,
    as_: Optional[_tables._As] = None,
) -> dict[str, Any]:
    """The gait pipeline on every C3D trial of ``paths`` (directories, files, glob patterns),
    in parallel, as ``kid3d batch`` does: a dict of four tables, ``"trials"`` (one row per
    file: status ok/failed/skipped/static, error kind and text, cycles kept and left out and
    why), ``"cycles"`` (long format: subject, session, trial, side, cycle, joint, quantity,
    plane, percent, value in SI units), ``"scalars"`` (per cycle: start, duration, stance %,
    speed) and ``"peaks"`` (per cycle and curve: max, min and where).

    The GIL is released for the whole run. ``jobs`` trials at once (default: one per core).
    With ``out``, the tables are written there as CSV (and Parquet when pyarrow is
    installed), and the trials a previous run in ``out`` has done (same content, static
    trial and settings) are skipped, their rows carried over, unless ``force``.
    ``manifest``: a CSV file with columns path, kind (motion/static), static, subject,
    session. ``markerset``: a bundled name or a TOML file (default: guessed per file);
    ``model``: "none", "NNN", "SSS", "UHS"; ``method``: "VE", "HM", "WQ", "GC"; ``fc`` the
    cut-off frequency (Hz, None: no filter).

    ``as_``: ``"pandas"`` (DataFrames; the default when pandas is installed), ``"arrow"``
    (pyarrow Tables; the default without pandas when pyarrow is installed) or ``"numpy"``
    (dicts of NumPy arrays). Errors: :class:`kid3d.InvalidValueError` for inputs that match
    no file, a malformed manifest or bad options; a trial that fails is a row of
    ``"trials"``, not an exception.
    """
    raw = _kid3d._batch_run(
        paths,
        None if out is None else os.fspath(out),
        jobs,
        force,
        None if manifest is None else os.fspath(manifest),
        static_frames,
        markerset,
        model,
        method,
        fc,
    )
    if out is not None:
        _tables.write_parquet(raw, out)
    return _tables.convert(raw, as_ or _tables.default_as())
