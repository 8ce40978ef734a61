"""Sweeps: grids of runs by ``wec sweep``'s own code, their results as pandas tables."""

from __future__ import annotations

import json
import os
import pathlib
import tempfile
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

from . import _native
from ._native import Scenario
from ._runs import _as_scenario

__all__ = ["sweep"]


def _read(out: pathlib.Path, optima: bool):
    import pandas as pd

    results = pd.read_csv(out / "results.csv")
    summary_path = out / "summary.json"
    if summary_path.exists():
        results.attrs["sweep"] = json.loads(summary_path.read_text())
    if not optima:
        return results
    optima_path = out / "optima.csv"
    best = pd.read_csv(optima_path) if optima_path.exists() else None
    return results, best


def sweep(sweep_or_axes: str | os.PathLike | Mapping[str, Any], jobs: int | None = None, *,
          scenario: Scenario | str | os.PathLike | None = None,
          models: Sequence[str] | None = None, model: str | None = None,
          set: Mapping[str, Any] | None = None, pairs: Mapping[str, Sequence[Any]] | None = None,
          out: str | os.PathLike | None = None, optima: bool = False):
    """Runs a grid of scenarios in parallel (``jobs`` at a time, default every core) as
    ``wec sweep`` does, and returns results.csv as a pandas DataFrame: one row per run in
    the sweep's order, columns ``run``, ``model``, the axis keys and every summary figure
    (nested ones as ``energy_audit.residual_j``). The results do not depend on ``jobs``.

    ``sweep_or_axes`` is either a sweep file (e.g. ``"assets/sweeps/thesis-grid.toml"``;
    ``model`` replaces its models), or a mapping of dotted scenario keys to their values
    (a list, or ``{"from": a, "to": b, "step": s}`` / ``{"from": a, "to": b, "count":
    n}``), in order, the last varying fastest, over ``scenario`` (its overrides and
    ``set`` applied to every run) for ``models`` (default ``["lumped"]``), optionally
    with ``pairs`` (each grid point run once per pairing: every pair key at its j-th
    value). The sweep file of such a call is written as ``out/sweep.toml``.

    ``out`` keeps the sweep's folder (results.csv, optima.csv, summary.json, and the rows
    that let the same call resume after an interruption); without it a temporary folder
    is used and removed. With ``optima=True`` the result is ``(results, optima)``,
    optima.csv as a DataFrame (the best ``pto.load_coefficient`` of each combination,
    refined; ``None`` without a load axis). ``results.attrs["sweep"]`` is summary.json.

    Runs that fail keep their row with empty figures and give a ``RuntimeWarning``;
    errors of the sweep file or its keys raise ``SweepError`` / ``ScenarioError`` before
    anything runs. Ctrl-C stops the sweep (KeyboardInterrupt); finished rows stay in
    ``out``."""
    if isinstance(sweep_or_axes, Mapping):
        if scenario is None:
            raise TypeError("a sweep over axes needs scenario= (a Scenario or a scenario file)")
        if model is not None:
            raise TypeError("give models=[...] with axes (model= replaces a sweep file's models)")
        text = _native.sweep_toml(_as_scenario(scenario), dict(sweep_or_axes),
                                  dict(pairs) if pairs is not None else None,
                                  list(models) if models is not None else None,
                                  dict(set) if set is not None else None)
        file = None
    else:
        if any(v is not None for v in (scenario, models, set, pairs)):
            raise TypeError("scenario=, models=, set= and pairs= go with axes; a sweep file "
                            "names its own (model= replaces its models)")
        text = None
        file = os.fspath(sweep_or_axes)

    def go(folder: pathlib.Path):
        path = file
        if text is not None:
            folder.mkdir(parents=True, exist_ok=True)
            sweep_file = folder / "sweep.toml"
            partial = folder / "sweep.toml.partial"
            partial.write_text(text)
            partial.replace(sweep_file)
            path = os.fspath(sweep_file)
        warning = _native.sweep(path, os.fspath(folder), jobs, model)
        if warning:
            warnings.warn(warning, RuntimeWarning, stacklevel=3)
        return _read(folder, optima)

    if out is not None:
        return go(pathlib.Path(out))
    with tempfile.TemporaryDirectory(prefix="wec-sweep-") as tmp:
        return go(pathlib.Path(tmp) / "sweep")
