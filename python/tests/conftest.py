"""What the package's tests share: the repository, a short scenario, the built `wec`."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
CASE = REPO / "assets/scenarios/thesis/ch3-case2.toml"
#: ch3-case2 shortened: 20 s with the last 8 s as the window.
SHORT = {"simulation.duration_s": 20.0, "simulation.window_s": 8.0}
SHORT_SET = [f"{k}={v}" for k, v in SHORT.items()]


@pytest.fixture(scope="session", autouse=True)
def fit_cache(tmp_path_factory):
    """One radiation fit cache for the session, for the package and `wec` alike."""
    previous = os.environ.get("WEC_CACHE_DIR")
    os.environ["WEC_CACHE_DIR"] = str(tmp_path_factory.mktemp("fit-cache"))
    yield
    if previous is None:
        os.environ.pop("WEC_CACHE_DIR", None)
    else:
        os.environ["WEC_CACHE_DIR"] = previous


@pytest.fixture(scope="session")
def wec_bin() -> str:
    """The `wec` binary: $WEC_BIN, else built now (release, as pip builds the package)."""
    given = os.environ.get("WEC_BIN")
    if given:
        return given
    out = subprocess.run(
        ["cargo", "build", "--release", "-p", "wec", "--message-format=json-render-diagnostics"],
        cwd=REPO, capture_output=True, text=True, check=True)
    for line in out.stdout.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg.get("executable") \
                and msg["target"]["name"] == "wec":
            return msg["executable"]
    raise RuntimeError("cargo built no `wec` executable:\n" + out.stderr)


def wec(wec_bin: str, *args: str) -> subprocess.CompletedProcess:
    """Runs `wec` in the repository root; fails the test on a non-zero exit."""
    p = subprocess.run([wec_bin, *args], cwd=REPO, capture_output=True, text=True)
    assert p.returncode == 0, f"wec {' '.join(args)}: exit {p.returncode}\n{p.stdout}\n{p.stderr}"
    return p


def without_wall_time(value):
    """A summary document without its wall-clock figures (nested ones too)."""
    if isinstance(value, dict):
        return {k: without_wall_time(v) for k, v in value.items() if k != "wall_time_s"}
    return value
