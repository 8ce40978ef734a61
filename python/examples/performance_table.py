#!/usr/bin/env python3
"""An MHKiT-style performance table of the buoy over the thesis grid
(assets/sweeps/thesis-grid.toml): for each buoy mass, the capture length of every sea
state at its best load, binned by wave height and period into MHKiT's capture-width
(capture length, P/J), wave-energy-flux and power matrices.

    python3 python/examples/performance_table.py [--jobs N]

The grid's 660 runs take about a minute on two cores; the parameters subset it.
"""

from __future__ import annotations

import argparse
import pathlib
import tomllib

import mhkit.wave.performance as performance
import numpy as np

import wec_twin

REPO = pathlib.Path(__file__).resolve().parents[2]
GRID = REPO / "assets/sweeps/thesis-grid.toml"
POWER = "mean_generated_power_w"
#: Bin widths of the matrices (the grid's height step; half a second of period).
H_BIN_M = 0.05
T_BIN_S = 0.5


def grid_axes(grid: pathlib.Path = GRID) -> tuple[wec_twin.Scenario, dict]:
    """The grid's base scenario and axes, as the sweep file gives them."""
    spec = tomllib.loads(grid.read_text())
    scenario = spec["scenario"]
    if not scenario.startswith("builtin:"):
        scenario = str((grid.parent / scenario).resolve())
    return wec_twin.Scenario.load(scenario).set(spec.get("set", {})), spec["axes"]


def performance_table(masses=None, periods=None, heights=None, loads=None,
                      set: dict | None = None, jobs: int | None = None,
                      grid: pathlib.Path = GRID):
    """Runs the grid (its axes replaced by any of ``masses``, ``periods``, ``heights``,
    ``loads`` given; ``set`` overrides every run) and returns ``(best, matrices)``:
    ``best`` a DataFrame with one row per (mass, height, period) at its best load (mean
    generated power, wave energy flux J and capture width P/J), and ``matrices`` a
    dict by mass of MHKiT's ``capture_width``, ``wave_energy_flux`` and ``power``
    matrices (mean per bin, rows wave height every ``H_BIN_M``, columns period every
    ``T_BIN_S``; bins without a sea state are NaN)."""
    scenario, axes = grid_axes(grid)
    for key, values in (("buoy.mass_kg", masses), ("wave.period_s", periods),
                        ("wave.height_m", heights), ("pto.load_coefficient", loads)):
        if values is not None:
            axes[key] = [float(v) for v in values]
    results = wec_twin.sweep(axes, jobs, scenario=scenario, set=set)
    keys = ["buoy.mass_kg", "wave.height_m", "wave.period_s"]
    best = results.loc[results.groupby(keys)[POWER].idxmax()].reset_index(drop=True)
    # IEC TS 62600-100 Ed. 2 calls the capture length P/J the capture width.
    best["capture_width_m"] = np.asarray(
        performance.capture_width(best[POWER], best["wave_power_w_per_m"]))
    matrices = {}
    for mass, rows in best.groupby("buoy.mass_kg"):
        hm0, te = rows["wave.height_m"], rows["wave.period_s"]
        h_bins, t_bins = _bins(hm0, H_BIN_M), _bins(te, T_BIN_S)
        cw = performance.capture_width_matrix(hm0, te, rows["capture_width_m"], "mean",
                                              h_bins, t_bins)
        jm = performance.wave_energy_flux_matrix(hm0, te, rows["wave_power_w_per_m"], "mean",
                                                 h_bins, t_bins)
        matrices[float(mass)] = {"capture_width": cw, "wave_energy_flux": jm,
                                 "power": performance.power_matrix(cw, jm)}
    return best, matrices


def _bins(values, step: float) -> np.ndarray:
    """MHKiT's bin centres: every ``step`` up to the largest value (MHKiT's first bin
    starts at 0; the grid's values fall on centres; IEC TS 62600-100 bins are at most
    0.5 m by 1 s)."""
    v = np.asarray(values, dtype=float)
    return np.round(np.arange(step, v.max() + step / 2, step), 10)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, default=None)
    args = parser.parse_args(argv)
    best, matrices = performance_table(jobs=args.jobs)
    for mass, m in matrices.items():
        print(f"\nbuoy {mass:g} kg: mean generated power (W) at the best load, "
              "rows H (m), columns T (s)")
        print(m["power"].round(2).to_string())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
