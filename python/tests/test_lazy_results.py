"""The results' series converted on first access are, bit for bit, what the eager
conversion of every series gave (``kid3d._kid3d._eager_reference``, the conversion as it was
before it became lazy), for every method, both compatibility modes and both trials; each is
made once (the same object on a second access)."""

from __future__ import annotations

from typing import Optional

import numpy as np
import pytest

import kid3d
from kid3d import _kid3d

ATTRS = [
    "force",
    "moment",
    "force_jcs",
    "moment_jcs",
    "omega",
    "alpha",
    "v",
    "a",
    "rP",
    "R",
    "euler",
    "quaternions",
    "W",
    "H",
    "phi",
    "Js",
    "qdd",
]


def same_bits(got: Optional[np.ndarray], want: Optional[np.ndarray]) -> bool:
    if got is None or want is None:
        return got is None and want is None
    return (
        got.dtype == want.dtype == np.float64
        and got.shape == want.shape
        and got.flags.c_contiguous
        and np.array_equal(got.view(np.uint64), want.view(np.uint64))
    )


@pytest.mark.parametrize("name", ["gait", "wheelchair"])
@pytest.mark.parametrize("compat", [None, "toolbox"])
@pytest.mark.parametrize("method", ["VE", "HM", "WQ", "GC"])
def test_lazy_attributes_are_the_eager_ones_bit_for_bit(
    name: str, compat: Optional[str], method: str
) -> None:
    from conftest import trial

    t = trial(name)
    d = kid3d.inverse_dynamics(t, method, 100.0, 6.0, compat)  # type: ignore[arg-type]
    # the lazy attributes first (in two orders over two results), then the reference
    d2 = kid3d.inverse_dynamics(t, method, 100.0, 6.0, compat)  # type: ignore[arg-type]
    got = {a: getattr(d, a) for a in ATTRS}
    got2 = {a: getattr(d2, a) for a in reversed(ATTRS)}
    want = _kid3d._eager_reference(d)
    assert sorted(want) == sorted(ATTRS)
    bad = [a for a in ATTRS if not (same_bits(got[a], want[a]) and same_bits(got2[a], want[a]))]
    assert not bad, f"{method} {compat} {name}: differ from the eager conversion: {bad}"
    # made once: a second access is the same array
    for a in ATTRS:
        if got[a] is not None:
            assert getattr(d, a) is got[a], a
    # what each method has
    present = {a for a in ATTRS if got[a] is not None}
    assert {"force", "moment", "force_jcs", "moment_jcs", "R", "rP", "alpha", "a"} <= present
    assert ("euler" in present) == (method == "VE")
    assert ("quaternions" in present) == (method == "WQ")
    assert ({"W", "H", "phi", "Js"} <= present) == (method == "HM")
    assert ("qdd" in present) == (method == "GC")
