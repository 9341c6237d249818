#!/usr/bin/env python3
"""No module of a crate imports one that imports it (directly or through others).

For every crate root of the workspace (each `src/lib.rs` and `src/main.rs` under the root,
`crates/*` and `python/`), the modules are found by following `mod name;` declarations
from the root file. An edge `a -> b` is a path in module `a`'s code that names module `b`:
`crate::b::...`, `super::...` resolved from `a`, or a path starting with a module in scope
by a `use` of those. A path `crate::Item` that names an item the crate root re-exports
(`pub use b::Item`) is an edge to `b`; other paths into the crate root are not edges (the
root is the crate's table of contents). Comments, strings and `#[cfg(test)]` modules are
left out: tests may read any module. A module's path into its own submodules is not an
edge either (a parent owns its children). Any cycle fails, printed as `a -> b -> a`.

Usage: python3 tools/check_cycles.py [ROOT]   (exit status 1 on a cycle)
"""

import os
import re
import sys


def strip_code(text):
    """The code without comments, string and char literals (replaced by spaces)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            i = j
        elif text.startswith("/*", i):
            depth, i = 1, i + 2
            while i < n and depth:
                if text.startswith("/*", i):
                    depth, i = depth + 1, i + 2
                elif text.startswith("*/", i):
                    depth, i = depth - 1, i + 2
                else:
                    i += 1
        elif c == "r" and re.match(r'r#*"', text[i:i + 10]) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            m = re.match(r'r(#*)"', text[i:])
            end = '"' + m.group(1)
            j = text.find(end, i + len(m.group(0)))
            i = n if j < 0 else j + len(end)
            out.append('""')
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            i = j + 1
            out.append('""')
        elif c == "'" and re.match(r"'(\\.|[^\\'])'", text[i:i + 12]):
            m = re.match(r"'(\\[^']*|[^\\'])'", text[i:])
            i += len(m.group(0)) if m else 1
            out.append("' '")
        else:
            out.append(c)
            i += 1
    return "".join(out)


def drop_test_modules(code):
    """The code without `#[cfg(test)] mod name { ... }` blocks."""
    out, pos = [], 0
    for m in re.finditer(r"#\[cfg\(test\)\]\s*(pub(\([^)]*\))?\s+)?mod\s+\w+\s*\{", code):
        if m.start() < pos:
            continue
        out.append(code[pos:m.start()])
        depth, i = 1, m.end()
        while i < len(code) and depth:
            depth += {"{": 1, "}": -1}.get(code[i], 0)
            i += 1
        pos = i
    out.append(code[pos:])
    return "".join(out)


MOD_DECL = re.compile(r"^\s*(?:#\[[^\]]*\]\s*)*(?:pub(?:\([^)]*\))?\s+)?mod\s+(\w+)\s*;", re.M)


def modules(root_file):
    """{module path (tuple): (file, code)} of the crate whose root is `root_file`."""
    found = {}

    def visit(path, file, child_dir):
        with open(file, encoding="utf-8") as f:
            code = drop_test_modules(strip_code(f.read()))
        found[path] = (file, code)
        for name in MOD_DECL.findall(code):
            for cand in (os.path.join(child_dir, name + ".rs"), os.path.join(child_dir, name, "mod.rs")):
                if os.path.isfile(cand):
                    sub_dir = os.path.join(child_dir, name)
                    visit(path + (name,), cand, sub_dir)
                    break

    visit((), root_file, os.path.dirname(root_file))
    return found


def reexports(code, mods):
    """{item: module} for the root's `pub use module::...::{items}` lines."""
    out = {}
    for m in re.finditer(r"pub\s+use\s+([\w:]+?)::(\{[^}]*\}|\w+)\s*;", code):
        target = tuple(m.group(1).split("::"))
        items = re.findall(r"\w+", m.group(2))
        for k in range(len(target), 0, -1):
            if target[:k] in mods:
                for it in items:
                    out[it] = target[:k]
                break
    return out


PATH = re.compile(r"(?<![\w:])((?:crate|super|self)(?:::\w+)+|\w+(?:::\w+)+)")


def edges(mods):
    root_items = reexports(mods[()][1], mods)
    result = {m: set() for m in mods}
    for mod, (_, code) in mods.items():
        # names brought in scope by `use crate::x` / `use super::x` (a module alias)
        aliases = {}

        def add(target):
            if target is None or target == mod or target == ():
                return
            if target[: len(mod)] == mod:
                return  # into its own submodule
            result[mod].add(target)

        for um in re.finditer(r"\buse\s+([^;]+);", code):
            for p in expand_use(um.group(1)):
                target = resolve(mod, p, mods)
                if target is not None and target != ():
                    aliases[p[-1]] = target
                add(resolve(mod, p, mods, root_items))
        for m in PATH.finditer(code):
            parts = m.group(1).split("::")
            if parts[0] in ("crate", "super", "self"):
                add(resolve(mod, parts, mods, root_items))
            elif parts[0] in aliases:
                add(deepest(aliases[parts[0]] + tuple(parts[1:]), mods))
    return result


def expand_use(tree):
    """The paths of a `use` tree (`a::{b, c::d as e}` -> a::b, a::c::d), as lists whose
    last entry is the name the path is known by in the module."""
    tree = re.sub(r"\s+", "", re.sub(r"\s+as\s+", "@", tree))

    def go(prefix, t):
        if t.startswith("{") and t.endswith("}"):
            depth, start, out = 0, 1, []
            for i, ch in enumerate(t[1:-1], 1):
                if ch == "{":
                    depth += 1
                elif ch == "}":
                    depth -= 1
                elif ch == "," and depth == 0:
                    out += go(prefix, t[start:i])
                    start = i + 1
            out += go(prefix, t[start:-1])
            return out
        if t.startswith("{"):
            return []
        if "::" in t:
            head, rest = t.split("::", 1)
            return go(prefix + [head], rest)
        if not t or t == "*":
            return []
        if t == "self":
            return [prefix] if prefix else []
        path, _, alias = t.partition("@")
        return [prefix + [path] + ([alias] if alias else [])]

    return [p for p in go([], tree) if p]


def resolve(mod, parts, mods, root_items=None):
    """The deepest module that the path `parts`, read in module `mod`, names."""
    if parts[0] == "crate":
        base, rest = (), parts[1:]
    elif parts[0] in ("super", "self"):
        base, rest = mod, parts
        while rest and rest[0] in ("super", "self"):
            if rest[0] == "super":
                base = base[:-1]
            rest = rest[1:]
    else:
        return None
    target = deepest(base + tuple(rest), mods)
    if target == () and rest and root_items and rest[0] in root_items:
        return root_items[rest[0]]
    return target


def deepest(path, mods):
    for k in range(len(path), -1, -1):
        if tuple(path[:k]) in mods:
            return tuple(path[:k])
    return None


def cycles(graph):
    """Every elementary cycle found by a depth-first search (one per back edge)."""
    found, state, stack = [], {}, []

    def dfs(v):
        state[v] = 1
        stack.append(v)
        for w in sorted(graph[v]):
            if state.get(w) == 1:
                found.append(stack[stack.index(w):] + [w])
            elif w not in state:
                dfs(w)
        stack.pop()
        state[v] = 2

    for v in sorted(graph):
        if v not in state:
            dfs(v)
    return found


def crate_roots(root):
    roots = []
    for base in [root, os.path.join(root, "python")] + sorted(
        os.path.join(root, "crates", d) for d in os.listdir(os.path.join(root, "crates"))
    ):
        for name in ("lib.rs", "main.rs"):
            f = os.path.join(base, "src", name)
            if os.path.isfile(f):
                roots.append(f)
    return roots


def name(mod):
    return "::".join(mod) if mod else "crate"


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..")
    bad = 0
    total = 0
    for f in crate_roots(root):
        mods = modules(f)
        graph = edges(mods)
        total += len(mods)
        for c in cycles(graph):
            bad += 1
            print(f"{os.path.relpath(f, root)}: import cycle {' -> '.join(map(name, c))}")
    if bad:
        print(f"{bad} import cycle(s)")
        return 1
    print(f"no import cycle between the {total} modules of {len(crate_roots(root))} crate roots")
    return 0


if __name__ == "__main__":
    sys.exit(main())
