"""python/README.md's examples run, in order, as written (from the repository root)."""

from __future__ import annotations

import os
import re

from conftest import REPO

README = REPO / "python/README.md"


def blocks() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", README.read_text(), flags=re.S | re.M)


def test_the_readme_examples_run(tmp_path):
    code = blocks()
    assert len(code) >= 5, "the README's python examples were not found"
    cwd = os.getcwd()
    os.chdir(REPO)
    namespace = {"__name__": "readme", "OUT": tmp_path}
    try:
        for i, block in enumerate(code):
            exec(compile(block, f"{README}:python block {i + 1}", "exec"), namespace)
    finally:
        os.chdir(cwd)
