"""The README's Python example runs as written, from the repository's root, on the embedded
trial, and prints what it says it prints."""

from __future__ import annotations

import os
import pathlib
import re
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[2]


def python_example() -> str:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split("## A short Python example", 1)[1]
    match = re.search(r"```python\n(.*?)```", section, re.S)
    assert match, "no python block in the README's Python example"
    return match.group(1)


def test_readme_python_example_runs_on_the_embedded_trial() -> None:
    code = python_example()
    assert "data/synthetic_gait" in code and "../shared" in code
    env = dict(os.environ)
    run = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0, run.stderr
    assert re.search(r"peak knee flexion moment -?\d+\.\d N m at frame \d+", run.stdout), run.stdout
