"""The batch's tables as pandas DataFrames, pyarrow Tables or dicts of NumPy arrays, from the
columns the native module hands over, and their concatenation (the Dask helper's).

Columns arrive as ``(tag, payload)``: ``"f64"``, ``"u32"``, ``"bool"`` NumPy arrays;
``"f64?"`` and ``"u64?"`` ``(values, valid)`` pairs (null where not valid); ``"text"`` and
``"text?"`` lists of str (or None); ``"cat"`` ``(codes, levels)``, dictionary-encoded text.

Types: pandas ``category`` for categorical text, ``object`` str for text (None where null),
``Float64``/``UInt64`` (nullable) for the nullable numbers; Arrow ``dictionary<uint32,
utf8>``, ``utf8``, ``uint32``, ``uint64``, ``float64``, ``bool`` (the schema of the Parquet
files of ``kid3d batch``); NumPy: object arrays of str for text (None where null), float64
with NaN for a null float, and a ``"<name>_valid"`` companion boolean array for the
nullable integers.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal, Sequence

import numpy as np

Column = tuple[str, Any]
RawTables = dict[str, dict[str, Column]]
if TYPE_CHECKING:  # a type alias for the checkers only (stubtest reads Literal as a callable)
    _As = Literal["pandas", "arrow", "numpy"]

TABLES = ("trials", "cycles", "scalars", "peaks")


def _factorize(values: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Codes and levels in order of first appearance (as the Rust tables keep them)."""
    if len(values) == 0:
        return np.zeros(0, dtype=np.uint32), []
    uniq, first, inverse = np.unique(values, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty(len(order), dtype=np.uint32)
    rank[order] = np.arange(len(order), dtype=np.uint32)
    return rank[inverse.reshape(-1)], [str(u) for u in uniq[order]]


def concat(parts: Sequence[RawTables]) -> RawTables:
    """The tables of several batches (e.g. one trial each), one after the other."""
    out: RawTables = {}
    for name in TABLES:
        columns = list(parts[0][name]) if parts else []
        table: dict[str, Column] = {}
        for col in columns:
            tag = parts[0][name][col][0]
            chunks = [p[name][col][1] for p in parts]
            if tag in ("f64", "u32", "bool"):
                table[col] = (tag, np.concatenate(chunks))
            elif tag in ("f64?", "u64?"):
                table[col] = (
                    tag,
                    (np.concatenate([c[0] for c in chunks]), np.concatenate([c[1] for c in chunks])),
                )
            elif tag in ("text", "text?"):
                table[col] = (tag, [x for c in chunks for x in c])
            elif tag == "cat":
                pieces = [
                    np.asarray(levels, dtype=object)[np.asarray(codes, dtype=np.intp)]
                    for codes, levels in chunks
                    if len(codes)
                ]
                values = np.concatenate(pieces) if pieces else np.zeros(0, dtype=object)
                table[col] = (tag, _factorize(values))
            else:  # pragma: no cover - the native module's tags are the ones above
                raise ValueError(f"unknown column type {tag!r}")
        out[name] = table
    return out


def _numpy_column(tag: str, payload: Any) -> np.ndarray:
    if tag in ("f64", "u32", "bool"):
        return np.asarray(payload)
    if tag == "f64?":
        values, valid = payload
        return np.where(valid, values, np.nan)
    if tag == "u64?":
        return np.asarray(payload[0])
    if tag in ("text", "text?"):
        return np.array(payload, dtype=object)
    codes, levels = payload
    if len(codes) == 0:
        return np.zeros(0, dtype=object)
    return np.asarray(levels, dtype=object)[np.asarray(codes, dtype=np.intp)]


def to_numpy(raw: RawTables) -> dict[str, dict[str, np.ndarray]]:
    out: dict[str, dict[str, np.ndarray]] = {}
    for name, table in raw.items():
        cols: dict[str, np.ndarray] = {}
        for col, (tag, payload) in table.items():
            cols[col] = _numpy_column(tag, payload)
            if tag == "u64?":
                cols[col + "_valid"] = np.asarray(payload[1])
        out[name] = cols
    return out


def to_pandas(raw: RawTables) -> dict[str, Any]:
    import pandas as pd  # type: ignore[import-untyped,import-not-found,unused-ignore]

    out: dict[str, Any] = {}
    for name, table in raw.items():
        cols: dict[str, Any] = {}
        for col, (tag, payload) in table.items():
            if tag == "cat":
                codes, levels = payload
                cols[col] = pd.Categorical.from_codes(np.asarray(codes, dtype=np.int64), categories=levels)
            elif tag == "f64?":
                values, valid = payload
                cols[col] = pd.array(np.where(valid, values, 0.0), dtype="Float64")
                cols[col][~np.asarray(valid)] = pd.NA
            elif tag == "u64?":
                values, valid = payload
                arr = pd.array(np.asarray(values), dtype="UInt64")
                arr[~np.asarray(valid)] = pd.NA
                cols[col] = arr
            else:
                cols[col] = _numpy_column(tag, payload)
        out[name] = pd.DataFrame(cols)
    return out


def to_arrow(raw: RawTables) -> dict[str, Any]:
    import pyarrow as pa  # type: ignore[import-untyped,import-not-found,unused-ignore]

    out: dict[str, Any] = {}
    for name, table in raw.items():
        arrays = []
        names = []
        for col, (tag, payload) in table.items():
            names.append(col)
            if tag == "cat":
                codes, levels = payload
                arrays.append(
                    pa.DictionaryArray.from_arrays(
                        pa.array(np.asarray(codes, dtype=np.uint32), type=pa.uint32()),
                        pa.array(list(levels), type=pa.string()),
                    )
                )
            elif tag == "f64?":
                values, valid = payload
                arrays.append(pa.array(values, type=pa.float64(), mask=~np.asarray(valid)))
            elif tag == "u64?":
                values, valid = payload
                arrays.append(pa.array(values, type=pa.uint64(), mask=~np.asarray(valid)))
            elif tag in ("text", "text?"):
                arrays.append(pa.array(payload, type=pa.string()))
            elif tag == "f64":
                arrays.append(pa.array(payload, type=pa.float64()))
            elif tag == "u32":
                arrays.append(pa.array(payload, type=pa.uint32()))
            else:
                arrays.append(pa.array(payload, type=pa.bool_()))
        out[name] = pa.Table.from_arrays(arrays, names=names)
    return out


def convert(raw: RawTables, as_: _As) -> dict[str, Any]:
    """The tables in the form asked for."""
    if as_ == "pandas":
        return to_pandas(raw)
    if as_ == "arrow":
        return to_arrow(raw)
    if as_ == "numpy":
        return to_numpy(raw)
    raise ValueError(f'as_: expected "pandas", "arrow" or "numpy", got {as_!r}')


def default_as() -> _As:
    """pandas when it is installed, else pyarrow when it is, else NumPy."""
    import importlib.util

    if importlib.util.find_spec("pandas") is not None:
        return "pandas"
    if importlib.util.find_spec("pyarrow") is not None:
        return "arrow"
    return "numpy"


def write_parquet(raw: RawTables, out: Any) -> bool:
    """Writes the tables as ``out/<name>.parquet`` with pyarrow (when installed, else False)."""
    import importlib.util
    import os

    if importlib.util.find_spec("pyarrow") is None:
        return False
    import pyarrow.parquet as pq  # type: ignore[import-untyped,import-not-found,unused-ignore]

    for name, table in to_arrow(raw).items():
        pq.write_table(table, os.path.join(os.fspath(out), f"{name}.parquet"), compression="snappy")
    return True
