"""kid3d.batch on generated trials: the tables (row counts that hold together, the broken
file reported), as pandas, pyarrow and NumPy alike; the CSV and Parquet files read back by
pandas and pyarrow with the documented schema; reruns; the GIL released; bad input; and
kid3d.dask.batch on a LocalCluster of two worker processes, identical row for row."""

from __future__ import annotations

import importlib.util
import pathlib
import threading
from typing import Any

import numpy as np
import pytest

import kid3d

KEYS = ["subject", "session", "trial", "side", "cycle"]


def have(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


@pytest.fixture(scope="module")
def trials(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    d = tmp_path_factory.mktemp("trials")
    made = kid3d.generate_trials(d, trials=4, subjects=2, gap_every=2, broken_every=3)
    assert [kind for _, kind in made] == ["trial", "gap", "broken", "gap"]
    return d


@pytest.fixture(scope="module")
def local(trials: pathlib.Path) -> dict[str, Any]:
    return kid3d.batch(trials, jobs=2, as_="numpy")


def equal(a: np.ndarray, b: np.ndarray) -> bool:
    if a.dtype.kind == "f":
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


def norm(values: Any) -> list[Any]:
    """Values as plain Python objects, None for a null (NaN, NA, None)."""
    import math

    out: list[Any] = []
    for x in list(values):
        if x is None or (isinstance(x, float) and math.isnan(x)) or repr(x) == "<NA>":
            out.append(None)
        else:
            out.append(x.item() if hasattr(x, "item") else x)
    return out


def assert_same(x: dict[str, Any], y: dict[str, Any], skip: tuple[str, ...] = ("seconds",)) -> None:
    for name in ("trials", "cycles", "scalars", "peaks"):
        assert list(x[name]) == list(y[name]), name
        for col in x[name]:
            if col in skip:
                continue
            assert equal(np.asarray(x[name][col]), np.asarray(y[name][col])), f"{name}.{col}"


def test_the_tables_hold_every_cycle_and_report_the_broken_file(local: dict[str, Any]) -> None:
    t = local["trials"]
    assert list(t["status"]) == ["ok", "ok", "ok", "failed"] or sorted(t["status"]) == ["failed", "ok", "ok", "ok"]
    broken = int(np.flatnonzero(t["status"] == "failed")[0])
    assert t["error_kind"][broken] == "read"
    assert "walk0003.c3d" in t["path"][broken]
    assert t["hash"][broken] != ""
    # one scalar row per cycle kept, one peak row per curve, 101 long rows per curve
    s, p, c = local["scalars"], local["peaks"], local["cycles"]
    assert len(s["cycle"]) == int(t["cycles_kept"].sum()) > 0
    assert len(c["value"]) == 101 * len(p["max"])
    keys = {tuple(s[k][i] for k in KEYS) for i in range(len(s["cycle"]))}
    assert {tuple(p[k][i] for k in KEYS) for i in range(len(p["max"]))} == keys
    # peaks are the extremes of the long table's curves
    i = 0
    for j in range(len(p["max"])):
        curve = c["value"][i : i + 101]
        assert p["max"][j] == curve.max() and p["min"][j] == curve.min()
        assert c["joint"][i] == p["joint"][j] and c["quantity"][i] == p["quantity"][j]
        i += 101
    assert np.array_equal(c["percent"][:101], np.arange(101.0))
    assert set(c["quantity"]) == {"angle", "moment", "force", "power"}
    assert np.all(np.isfinite(c["value"]))
    # a walk over ground at about 1.15 m/s
    assert np.all(np.abs(s["speed"] - 1.15) < 0.1)


@pytest.mark.skipif(not (have("pandas") and have("pyarrow")), reason="pandas and pyarrow")
def test_pandas_arrow_and_numpy_give_the_same_tables(trials: pathlib.Path, local: dict[str, Any]) -> None:
    import pandas as pd

    df = kid3d.batch(trials, jobs=1, as_="pandas")
    at = kid3d.batch(trials, jobs=1, as_="arrow")
    assert isinstance(df["cycles"], pd.DataFrame)
    assert isinstance(df["cycles"]["joint"].dtype, pd.CategoricalDtype)
    assert str(at["cycles"].schema.field("joint").type) == "dictionary<values=string, indices=uint32, ordered=0>"
    for name in ("trials", "cycles", "scalars", "peaks"):
        assert len(df[name]) == len(local[name]["path" if name == "trials" else "cycle"]) == at[name].num_rows
        for col in local[name]:
            if col == "seconds" or col.endswith("_valid"):
                continue
            want = norm(local[name][col])
            if col == "frames":
                want = [w if v else None for w, v in zip(want, local[name]["frames_valid"])]
            assert norm(df[name][col]) == want, f"pandas {name}.{col}"
            assert norm(at[name].column(col).to_pandas()) == want, f"arrow {name}.{col}"


@pytest.mark.skipif(not (have("pandas") and have("pyarrow")), reason="pandas and pyarrow")
def test_the_files_open_in_pandas_and_pyarrow_with_the_documented_schema(
    trials: pathlib.Path, tmp_path: pathlib.Path, local: dict[str, Any]
) -> None:
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = tmp_path / "out"
    first = kid3d.batch(trials, out=out, jobs=2, as_="numpy")
    assert_same(first, local)
    schema = {
        "trials": {"path": pa.string(), "is_static": pa.bool_(), "frames": pa.uint64(), "cycles_kept": pa.uint32(), "seconds": pa.float64()},
        "cycles": {
            **{k: pa.dictionary(pa.uint32(), pa.string()) for k in ["subject", "session", "trial", "side", "joint", "quantity", "plane"]},
            "cycle": pa.uint32(),
            "percent": pa.float64(),
            "value": pa.float64(),
        },
        "scalars": {"start": pa.float64(), "speed": pa.float64(), "kinetics": pa.bool_()},
        "peaks": {"max": pa.float64(), "percent_at_min": pa.float64()},
    }
    for name, fields in schema.items():
        table = pq.read_table(out / f"{name}.parquet")
        for col, ty in fields.items():
            assert table.schema.field(col).type == ty, f"{name}.{col}: {table.schema.field(col).type}"
        assert table.num_rows == len(next(iter(local[name].values())))
        csv = pd.read_csv(out / f"{name}.csv", keep_default_na=False)
        assert list(csv.columns) == [c for c in local[name] if not c.endswith("_valid")]
        assert len(csv) == table.num_rows
    cycles_csv = pd.read_csv(out / "cycles.csv")
    cycles_pq = pd.read_parquet(out / "cycles.parquet")
    assert np.array_equal(cycles_csv["value"].to_numpy(), local["cycles"]["value"])
    assert np.array_equal(cycles_pq["value"].to_numpy(), local["cycles"]["value"])
    assert list(cycles_pq["joint"].astype(str)) == list(local["cycles"]["joint"])
    # a rerun skips the trials done, and gives the same tables
    again = kid3d.batch(trials, out=out, as_="numpy")
    assert sorted(again["trials"]["status"]) == ["failed", "skipped", "skipped", "skipped"]
    assert_same(again, local, skip=("seconds", "status"))
    forced = kid3d.batch(trials, out=out, force=True, as_="numpy")
    assert sorted(forced["trials"]["status"]) == ["failed", "ok", "ok", "ok"]


def test_the_gil_is_released_during_the_batch(trials: pathlib.Path) -> None:
    done = threading.Event()
    result: dict[str, Any] = {}

    def run() -> None:
        result["t"] = kid3d.batch(trials, jobs=1, force=True, as_="numpy")
        done.set()

    thread = threading.Thread(target=run)
    thread.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        done.wait(0.001)
    thread.join()
    assert len(result["t"]["trials"]["path"]) == 4
    assert ticks > 20, f"the main thread ran {ticks} times while the batch ran"


def test_bad_input_is_named(tmp_path: pathlib.Path, trials: pathlib.Path) -> None:
    with pytest.raises(kid3d.InvalidValueError, match="nowhere.*no such file or directory"):
        kid3d.batch(tmp_path / "nowhere")
    with pytest.raises(kid3d.InvalidValueError, match="matched no C3D file"):
        kid3d.batch(tmp_path)
    with pytest.raises(kid3d.InvalidValueError, match="model"):
        kid3d.batch(trials, model="XYZ")
    with pytest.raises(kid3d.InvalidValueError, match="jobs"):
        kid3d.batch(trials, jobs=0)
    with pytest.raises(ValueError, match="as_"):
        kid3d.batch(trials, as_="excel")  # type: ignore[arg-type]
    with pytest.raises(kid3d.DTypeError):
        kid3d.batch(3.5)  # type: ignore[arg-type]


@pytest.mark.skipif(not have("distributed"), reason="dask.distributed is not installed")
def test_dask_gives_the_local_tables_row_for_row(trials: pathlib.Path, local: dict[str, Any]) -> None:
    from dask.distributed import Client, LocalCluster

    import kid3d.dask

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            remote = kid3d.dask.batch(trials, client, as_="numpy")
    assert_same(remote, local)
