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

__all__ = ["sweep", "sweep_differences"]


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
          replicates: Mapping[str, Sequence[Any]] | None = None,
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
    value) and ``replicates`` (one key: every run repeated at each of its values, e.g.
    ``{"buoy.initial_position_m": [0.0, 1e-6, 2e-6]}``; results.csv names its column
    ``replicate:<key>``). The sweep file of such a call is written as ``out/sweep.toml``.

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
                                  dict(set) if set is not None else None,
                                  dict(replicates) if replicates is not None else None)
        file = None
    else:
        if any(v is not None for v in (scenario, models, set, pairs, replicates)):
            raise TypeError("scenario=, models=, set=, pairs= and replicates= go with axes; a "
                            "sweep file names its own (model= replaces its models)")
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


def sweep_differences(results):
    """The lumped-vs-multibody table of a sweep over ``pto.backlash_m`` and
    ``frame.tilt_deg`` with both models (e.g. assets/sweeps/backlash-tilt.toml): the
    cells of ``wec plot``'s difference and impact-loss maps, by the same code, as a pandas
    DataFrame.

    ``results`` is a sweep folder, its results.csv, or the DataFrame :func:`sweep`
    returned. Each multibody run is paired with the lumped run of the same axis values
    (backlash, which the lumped model ignores, tilt, the case's keys and the replicate).
    One row per case (every other axis column: the sweep's pairings) × backlash × tilt,
    with the case's columns, ``pto.backlash_m``, ``frame.tilt_deg``, ``replicates`` (the
    pairs found), ``lumped_energy_j`` and ``multibody_energy_j`` (the window's generated
    energy, mean over the replicates), ``relative_difference`` (mean of
    (E_mb − E_l)/E_l) and ``relative_difference_spread`` (its max − min over the
    replicates: large where the runs are chaotic), ``impact_loss_j`` and
    ``impact_loss_spread_j`` (the multibody runs' figure named by
    ``.attrs["impact_loss_column"]``). Raises ``ValueError`` when the table has not both
    models over backlash and tilt; a results.csv that cannot be read raises
    ``WecError``."""
    import pandas as pd

    if isinstance(results, pd.DataFrame):
        with tempfile.TemporaryDirectory(prefix="wec-differences-") as tmp:
            path = pathlib.Path(tmp) / "results.csv"
            results.to_csv(path, index=False)
            rows = _native.sweep_differences(os.fspath(path))
        where = "the results"
    else:
        path = pathlib.Path(results)
        if path.is_dir():
            path = path / "results.csv"
        rows = _native.sweep_differences(os.fspath(path))
        where = str(path)
    if rows is None:
        raise ValueError(f"{where}: no lumped and multibody runs over pto.backlash_m and "
                         "frame.tilt_deg (a sweep with models = [\"lumped\", \"multibody\"] "
                         "and both axes)")
    table = pd.DataFrame(rows)
    fixed = {"pto.backlash_m", "frame.tilt_deg", "replicates", "lumped_energy_j",
             "multibody_energy_j", "relative_difference", "relative_difference_spread",
             "impact_loss_j", "impact_loss_spread_j"}
    for column in table.columns:
        if column not in fixed:
            try:
                table[column] = pd.to_numeric(table[column])
            except (ValueError, TypeError):
                pass
    table.attrs["impact_loss_column"] = _native.IMPACT_LOSS_COLUMN
    return table
