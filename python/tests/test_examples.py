"""The examples of python/examples, shortened through their parameters."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

import wec_twin
from conftest import CASE, REPO, SHORT


def example(name: str):
    spec = importlib.util.spec_from_file_location(name, REPO / "python/examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_optimum_load_is_a_maximum_and_agrees_with_the_sweeps_optimum(tmp_path):
    scenario = wec_twin.Scenario.load(CASE).set(SHORT)
    best = example("optimum_load").optimum_load(scenario, bounds=(0.02, 1.0))
    assert best.success and 0.02 < best.x < 1.0

    def power(load):
        return wec_twin.run(scenario.set("pto.load_coefficient", load)).summary[
            "mean_generated_power_w"]

    assert -best.fun == pytest.approx(power(best.x), rel=1e-12)
    for step in (-0.05, 0.05):
        assert power(best.x + step) < -best.fun
    # wec sweep's own refinement (Brent between the grid's neighbours) finds it too.
    _, optima = wec_twin.sweep({"pto.load_coefficient": [0.05, 0.1, 0.2, 0.4, 0.7, 1.0]},
                               scenario=scenario, optima=True)
    assert optima["best_load_coefficient"].iloc[0] == pytest.approx(best.x, abs=0.01)


def test_performance_table_over_a_subset_of_the_thesis_grid():
    module = example("performance_table")
    scenario, axes = module.grid_axes()
    assert axes["buoy.mass_kg"] == [78.0, 178.0, 278.0]
    assert len(axes["pto.load_coefficient"]) == 11
    best, matrices = module.performance_table(
        masses=[78.0], periods=[2.0, 3.0], heights=[0.05, 0.1], loads=[0.1, 0.3, 0.6],
        set=SHORT, jobs=2)
    assert len(best) == 4 and set(best["buoy.mass_kg"]) == {78.0}
    np.testing.assert_allclose(best["capture_width_m"],
                               best["mean_generated_power_w"] / best["wave_power_w_per_m"])
    power = matrices[78.0]["power"]
    # Rows every 0.05 m, columns every 0.5 s from the first bin's: the periods without a
    # sea state are empty.
    assert list(power.index) == [0.05, 0.1]
    assert list(power.columns) == [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
    assert power[[0.5, 1.0, 1.5, 2.5]].isna().all().all()
    assert power[[2.0, 3.0]].notna().all().all()
    for _, row in best.iterrows():
        # One sea state per bin: the matrix's power is that run's, P = CW·J.
        cell = power.loc[row["wave.height_m"], row["wave.period_s"]]
        assert cell == pytest.approx(row["mean_generated_power_w"], rel=1e-12)
    # Each row is the best of its loads.
    one = wec_twin.run(scenario.set(SHORT).set({"buoy.mass_kg": 78.0, "wave.period_s": 2.0,
                                                 "wave.height_m": 0.1}))
    assert one.summary["wave_power_w_per_m"] == pytest.approx(
        best[(best["wave.period_s"] == 2.0) & (best["wave.height_m"] == 0.1)][
            "wave_power_w_per_m"].iloc[0], rel=1e-12)


def test_capytaine_round_trip_example(tmp_path):
    result = example("capytaine_round_trip").round_trip(tmp_path, scenario_set=SHORT)
    assert result["root"] == tmp_path / "cap_d0.2169"
    assert set(result["max_relative_difference"]) == {
        "omega_rad_s", "added_mass", "radiation_damping", "excitation", "added_mass_inf",
        "hydrostatic_stiffness"}
    assert max(result["max_relative_difference"].values()) < 1e-12
    power = result["mean_generated_power_w"]
    assert power["from_capytaine"] == power["shipped"] and math.isfinite(power["shipped"])
