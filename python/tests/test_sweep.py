"""Sweeps from Python: `wec sweep`'s results as a DataFrame, whatever the jobs."""

from __future__ import annotations

import tomllib

import pandas as pd
import pytest

import wec_twin
from conftest import CASE, REPO, SHORT, wec

AXES = {"wave.period_s": [2.0, 2.4], "pto.load_coefficient": {"from": 0.1, "to": 0.3,
                                                                "step": 0.1}}


@pytest.fixture(scope="module")
def base():
    return wec_twin.Scenario.load(CASE).set(SHORT)


def test_an_axes_sweep_is_wec_sweep_of_its_file(wec_bin, tmp_path, base):
    out = tmp_path / "py"
    results, optima = wec_twin.sweep(AXES, 2, scenario=base, out=out, optima=True)
    assert list(results["run"]) == list(range(6))
    assert list(results["wave.period_s"]) == [2.0] * 3 + [2.4] * 3
    assert list(results["pto.load_coefficient"]) == pytest.approx([0.1, 0.2, 0.3] * 2)
    assert results.attrs["sweep"]["counts"]["runs"] == 6
    # The sweep file it wrote runs to the same results with `wec sweep`.
    cli = tmp_path / "cli"
    wec(wec_bin, "sweep", str(out / "sweep.toml"), "--out", str(cli), "--jobs", "1")
    expected = pd.read_csv(cli / "results.csv")
    pd.testing.assert_frame_equal(results,
                                  expected)
    pd.testing.assert_frame_equal(optima, pd.read_csv(cli / "optima.csv"))
    assert len(optima) == 2 and set(optima.columns) >= {"best_load_coefficient",
                                                         "best_power_w"}
    # Each row is the run of its scenario.
    one = wec_twin.run(base.set({"wave.period_s": 2.4, "pto.load_coefficient": 0.2}))
    row = results[(results["wave.period_s"] == 2.4) & (results["run"] == 4)].iloc[0]
    assert row["mean_generated_power_w"] == one.summary["mean_generated_power_w"]


def test_a_sweep_file_with_any_jobs_gives_the_same_table(tmp_path):
    sweep_file = tmp_path / "s.toml"
    sweep_file.write_text(
        'format = 1\nscenario = "builtin:scenarios/thesis/ch3-case2.toml"\n'
        'models = ["lumped", "multibody"]\n\n[set]\n"simulation.duration_s" = 12.0\n'
        '"simulation.window_s" = 4.0\n\n[axes]\n"buoy.mass_kg" = [78.0, 178.0]\n')
    one = wec_twin.sweep(sweep_file, 1)
    two = wec_twin.sweep(sweep_file, 2)
    pd.testing.assert_frame_equal(one,
                                  two)
    assert list(one["model"]) == ["lumped", "lumped", "multibody", "multibody"]
    only = wec_twin.sweep(sweep_file, 2, model="lumped")
    assert list(only["model"]) == ["lumped", "lumped"]
    assert one["mean_generated_power_w"].nunique() == 4


def test_sweep_errors_name_the_key(tmp_path, base):
    with pytest.raises(wec_twin.ScenarioError) as e:
        wec_twin.sweep({"pto.load_coef": [0.1]}, scenario=base, out=tmp_path / "a")
    assert e.value.key == "pto.load_coef"
    assert e.value.file == str(tmp_path / "a" / "sweep.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text('format = 1\nscenario = "builtin:scenarios/thesis/ch3-case2.toml"\n'
                   'modles = ["lumped"]\n[axes]\n"buoy.mass_kg" = [78.0]\n')
    with pytest.raises(wec_twin.SweepError) as e:
        wec_twin.sweep(bad)
    assert (e.value.file, e.value.line) == (str(bad), 3)
    with pytest.raises(TypeError, match="scenario="):
        wec_twin.sweep({"buoy.mass_kg": [78.0]})
    with pytest.raises(ValueError, match="jobs=0"):
        wec_twin.sweep(bad, 0)


def test_a_database_that_does_not_fit_a_run_is_a_hydro_error_before_any_run(tmp_path, base):
    # 178 kg floats deeper than the 78 kg database's draft.
    scenario = base.set("buoy.hydro_database",
                        str(REPO / "assets/hydro/buoy_r0.6_h1.2/cap_d0.2169"))
    with pytest.raises(wec_twin.HydroError, match="is for draft 0.2169 m"):
        wec_twin.sweep({"buoy.mass_kg": [78.0, 178.0]}, 1, scenario=scenario,
                       out=tmp_path / "f")
    assert not (tmp_path / "f" / "results.csv").exists()
    assert not (tmp_path / "f" / "rows").exists()


def test_sweep_differences_pair_the_models_by_every_axis_and_replicate(wec_bin, tmp_path):
    """A small backlash × tilt sweep with replicates: its rows and columns, and the
    difference table against the rows of results.csv, paired here by hand."""
    base = wec_twin.Scenario.load(CASE).set({"simulation.duration_s": 12.0,
                                            "simulation.ramp_s": 4.0,
                                            "simulation.window_s": 4.8})
    out = tmp_path / "bt"
    results = wec_twin.sweep({"pto.backlash_m": [0.0, 0.001], "frame.tilt_deg": [0.0, 10.0]},
                             2, scenario=base, models=["lumped", "multibody"],
                             pairs={"wave.height_m": [0.084, 0.17],
                                    "wave.frequency_rad_s": [3.142, 2.618]},
                             replicates={"buoy.initial_position_m": [0.0, 1e-6, 2e-6]},
                             out=out)
    rep = "replicate:buoy.initial_position_m"
    assert len(results) == 2 * 2 * 2 * 2 * 3
    assert list(results.columns[:8]) == ["run", "model", "pto.backlash_m", "frame.tilt_deg",
                                         "wave.height_m", "wave.frequency_rad_s", rep,
                                         "amplitude_ratio"]
    assert list(results[rep][:4]) == [0.0, 1e-6, 2e-6, 0.0]
    assert results.attrs["sweep"]["replicates"]["key"] == "buoy.initial_position_m"
    # The sweep file written for the call has the table.
    written = tomllib.loads((out / "sweep.toml").read_text())
    assert written["replicates"] == {"buoy.initial_position_m": [0.0, 1e-6, 2e-6]}

    table = wec_twin.sweep_differences(results)
    pd.testing.assert_frame_equal(table, wec_twin.sweep_differences(out))
    pd.testing.assert_frame_equal(table, wec_twin.sweep_differences(out / "results.csv"))
    assert len(table) == 2 * 2 * 2
    assert list(table.columns) == [
        "wave.height_m", "wave.frequency_rad_s", "pto.backlash_m", "frame.tilt_deg",
        "replicates", "lumped_energy_j", "multibody_energy_j", "relative_difference",
        "relative_difference_spread", "impact_loss_j", "impact_loss_spread_j"]
    impact = table.attrs["impact_loss_column"]
    assert impact.startswith("multibody.")
    axes = ["wave.height_m", "wave.frequency_rad_s", "pto.backlash_m", "frame.tilt_deg", rep]
    lumped = results[results["model"] == "lumped"].set_index(axes)
    multibody = results[results["model"] == "multibody"].set_index(axes)
    relative = ((multibody["generated_energy_j"] - lumped["generated_energy_j"])
                / lumped["generated_energy_j"])
    cells = ["wave.height_m", "pto.backlash_m", "frame.tilt_deg"]
    by_cell = relative.groupby(level=cells)
    for _, row in table.iterrows():
        key = tuple(row[c] for c in cells)
        d = by_cell.get_group(key)
        assert row["replicates"] == 3
        assert row["relative_difference"] == pytest.approx(d.mean(), rel=1e-12, abs=1e-15)
        assert row["relative_difference_spread"] == pytest.approx(d.max() - d.min(), abs=1e-15)
        m = multibody.xs(key, level=cells)
        assert row["multibody_energy_j"] == pytest.approx(m["generated_energy_j"].mean(),
                                                          rel=1e-12)
        assert row["impact_loss_j"] == pytest.approx(m[impact].mean(), rel=1e-12, abs=1e-15)
        # The lumped runs keep their energy through the micrometre starts (7e-6 at
        # most in these short runs, whose start has not settled; 2e-8 in 30 s runs).
        lr = lumped.xs(key, level=cells)["generated_energy_j"]
        assert lr.max() - lr.min() <= 1e-4 * lr.mean()
    # Backlash costs the multibody runs energy against the lumped model.
    at = table.set_index(cells)["relative_difference"]
    for h in (0.084, 0.17):
        for t in (0.0, 10.0):
            assert at[(h, 0.001, t)] < at[(h, 0.0, t)]
    with pytest.raises(ValueError, match="no lumped and multibody runs"):
        wec_twin.sweep_differences(results[results["model"] == "lumped"])
    with pytest.raises(wec_twin.WecError, match="cannot read"):
        wec_twin.sweep_differences(tmp_path / "nowhere")
