"""The package's public namespace: what ``dir(kid3d)`` shows is what ``__all__`` lists, every
name in it resolves, and ``from kid3d import *`` brings exactly those names."""

from __future__ import annotations

import kid3d


def test_dir_shows_only_the_public_api() -> None:
    public = {name for name in dir(kid3d) if not name.startswith("_")}
    listed = {name for name in kid3d.__all__ if not name.startswith("_")}
    assert "annotations" not in public
    assert public == listed, f"not in __all__: {sorted(public - listed)}; missing: {sorted(listed - public)}"


def test_all_names_resolve_and_star_import_brings_them() -> None:
    assert len(set(kid3d.__all__)) == len(kid3d.__all__), "duplicates in __all__"
    for name in kid3d.__all__:
        assert hasattr(kid3d, name), name
    namespace: dict[str, object] = {}
    exec("from kid3d import *", namespace)
    assert set(namespace) - {"__builtins__"} == set(kid3d.__all__)
