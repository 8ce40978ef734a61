"""Runs from Python against `wec run`: the same summary, the same files, signals with
their units, and the scenario's overrides."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pandas as pd
import pytest

import wec_twin
from conftest import CASE, SHORT, SHORT_SET, wec, without_wall_time


@pytest.fixture(scope="module")
def short():
    return wec_twin.Scenario.load(CASE).set(SHORT)


@pytest.mark.parametrize("model", ["lumped", "multibody"])
def test_summary_is_wec_runs_summary_json(wec_bin, tmp_path, short, model):
    wec(wec_bin, "run", str(CASE), "--model", model, "--no-record", "--out", str(tmp_path),
        *[a for s in SHORT_SET for a in ("--set", s)])
    cli = json.loads((tmp_path / "summary.json").read_text())
    run = wec_twin.run(short, model)
    assert run.model == model
    assert without_wall_time(run.summary) == without_wall_time(cli)
    assert run.summary["model"] == model and run.summary["complete"] is True
    assert run.audit == cli["energy_audit"]
    assert run.summary["wall_time_s"] > 0


def test_save_writes_the_files_of_wec_run(wec_bin, tmp_path, short):
    cli_dir, py_dir = tmp_path / "cli", tmp_path / "py"
    wec(wec_bin, "run", str(CASE), "--model", "multibody", "--out", str(cli_dir),
        *[a for s in SHORT_SET for a in ("--set", s)])
    run = wec_twin.run(short, "multibody")
    assert run.save(py_dir) == py_dir
    names = sorted(p.name for p in cli_dir.iterdir())
    assert names == ["events.csv", "mechanism.csv", "run.mcap", "summary.json", "timeseries.csv"]
    assert sorted(p.name for p in py_dir.iterdir()) == names
    for name in ("timeseries.csv", "mechanism.csv", "events.csv", "run.mcap"):
        assert (py_dir / name).read_bytes() == (cli_dir / name).read_bytes(), name
    assert without_wall_time(json.loads((py_dir / "summary.json").read_text())) == \
        without_wall_time(json.loads((cli_dir / "summary.json").read_text()))
    # The tables are the files' columns, value for value (a column of zeros reads as int).
    pd.testing.assert_frame_equal(run.to_pandas(), pd.read_csv(py_dir / "timeseries.csv"),
                                  check_dtype=False)
    pd.testing.assert_frame_equal(run.to_pandas("mechanism"),
                                  pd.read_csv(py_dir / "mechanism.csv"), check_dtype=False)


def test_save_without_recording_replaces_an_old_one(tmp_path, short):
    run = wec_twin.run(short)
    run.save(tmp_path)
    assert (tmp_path / "run.mcap").exists()
    run.save(tmp_path, record=False)
    assert not (tmp_path / "run.mcap").exists()
    assert (tmp_path / "summary.json").exists()


def unit_suffix(unit: str) -> str:
    return "_" + unit.lower().replace("/", "_").replace("·", "_")


def test_signals_have_one_value_per_sample_and_units_in_their_names(short):
    run = wec_twin.run(short)
    names = [s.name for s in wec_twin.SIGNALS]
    assert list(run.signals) == names
    samples = round(SHORT["simulation.duration_s"] / 0.01) + 1  # output_interval_s = 0.01
    assert len(run) == samples
    for name, values in run.signals.items():
        assert values.shape == (samples,), name
    assert np.allclose(np.diff(run.signals["time_s"]), 0.01)
    for s in wec_twin.SIGNALS:
        assert run.units[s.name] == s.unit
        if s.unit != "1":
            assert s.name.endswith(unit_suffix(s.unit)), (s.name, s.unit)
        dtype = np.int64 if s.kind == "discrete" else np.float64
        assert run.signals[s.name].dtype == dtype, s.name
    assert set(np.unique(run.signals["clutch_engaged"])) <= {0, 1}
    # The generated energy grows as the power integrates: a real signal, not zeros.
    energy = run.signals["generated_energy_j"]
    assert energy[-1] > 0 and np.all(np.diff(energy) >= -1e-9)
    assert run.mechanism is None
    with pytest.raises(ValueError, match="no mechanism"):
        run.to_pandas("mechanism")


def test_multibody_mechanism_signals(short):
    run = wec_twin.run(short, "multibody")
    mech = run.mechanism
    assert list(mech) == ["time_s"] + [s.name for s in wec_twin.MECHANISM_SIGNALS]
    assert all(len(v) == len(run) for v in mech.values())
    np.testing.assert_array_equal(mech["time_s"], run.signals["time_s"])
    assert np.max(np.abs(mech["rack_mesh_up_force_n"])) > 10.0
    for s in wec_twin.MECHANISM_SIGNALS:
        assert s.name.endswith(unit_suffix(s.unit)), (s.name, s.unit)


def test_set_returns_a_new_scenario_and_the_text_names_the_overrides():
    base = wec_twin.Scenario.load(CASE)
    heavier = base.set("buoy.mass_kg", 178.0).set({"pto.load_coefficient": 0.2,
                                                   "control.inertia.enabled": False})
    assert base.overrides == []
    assert heavier.overrides == ["buoy.mass_kg=178.0", "pto.load_coefficient=0.2",
                                 "control.inertia.enabled=false"]
    assert heavier.set("buoy.mass_kg", 278).overrides[-1] == "buoy.mass_kg=278"
    assert len(heavier.set("buoy.mass_kg", 278).overrides) == 3
    text = heavier.to_toml()
    assert "# --set pto.load_coefficient=0.2" in text and "mass_kg = 178.0" in text
    assert heavier.to_dict()["buoy"]["mass_kg"] == 178.0
    assert base.to_dict()["buoy"]["mass_kg"] == 78.0
    assert heavier.path == str(CASE) and heavier != base
    assert pickle.loads(pickle.dumps(heavier)) == heavier
    text_scenario = wec_twin.Scenario.from_toml(CASE.read_text(), CASE)
    assert text_scenario.path is None
    assert text_scenario.to_dict() == base.to_dict()


def test_runs_take_a_path_and_the_set_changes_the_physics(short):
    light = wec_twin.run(short)
    heavy = wec_twin.run(short.set("buoy.mass_kg", 178.0))
    assert heavy.summary["mean_generated_power_w"] != light.summary["mean_generated_power_w"]
    from_path = wec_twin.run(CASE)
    assert from_path.summary["sim_time_s"] == 60.0


def test_compare_is_wec_compare(wec_bin, tmp_path, short):
    cli_dir, py_dir = tmp_path / "cli", tmp_path / "py"
    wec(wec_bin, "compare", str(CASE), "--out", str(cli_dir),
        *[a for s in SHORT_SET for a in ("--set", s)],
        "--against", "pto.load_coefficient=0.3")
    comparison = wec_twin.compare(short, {"pto.load_coefficient": 0.3})
    assert comparison.labels == ("base", "against")
    cli = json.loads((cli_dir / "compare.json").read_text())
    assert without_wall_time(comparison.summary) == without_wall_time(cli)
    table = comparison.to_pandas()
    assert table.loc["generated_energy_j", "base"] == comparison["base"].summary[
        "generated_energy_j"]
    assert table.loc["generated_energy_j", "rel_diff"] == pytest.approx(
        cli["generated_energy_rel_diff"], rel=1e-12)
    comparison.save(py_dir)
    assert sorted(p.name for p in py_dir.iterdir()) == sorted(p.name for p in cli_dir.iterdir())
    for label in comparison.labels:
        assert (py_dir / label / "timeseries.csv").read_bytes() == \
            (cli_dir / label / "timeseries.csv").read_bytes()
    both = wec_twin.compare(short)
    assert both.labels == ("lumped", "multibody")
    assert both["multibody"].model == "multibody" and both["lumped"].mechanism is None


def test_breakdown_is_the_ledger_and_the_events_are_its_coupling_loss(wec_bin, tmp_path, short):
    backlash = short.set({"pto.backlash_m": 0.001})
    both = wec_twin.compare(backlash)
    table = both.breakdown()
    assert list(table.columns[:3]) == ["lumped", "multibody", "difference_j"]
    assert table.index[0] == "excitation"
    for label in both.labels:
        # The sinks (the residual and the control's work in among them) close the ledger.
        sinks = table[label].drop("excitation").sum()
        assert sinks == pytest.approx(table.loc["excitation", label], rel=1e-9)
        assert table.loc["excitation", f"{label}_share_pct"] == pytest.approx(100.0)
        window = both[label].summary["window_energy"]
        assert table.loc["radiated", label] == window["radiated_j"]
        assert table.loc["coupling damping", label] == window["coupling_j"]
    assert table.loc["generated load R_u·θ̇²", "difference_j"] == pytest.approx(
        table.loc["generated load R_u·θ̇²", "multibody"]
        - table.loc["generated load R_u·θ̇²", "lumped"])
    # The multibody run's impacts and engagements, one by one, hold its coupling loss.
    events = both["multibody"].events()
    assert both["lumped"].events() is None
    coupling = both["multibody"].summary["window_energy"]["coupling_j"]
    assert coupling > 0.5
    # The window starts inside a step (its ledger interpolated there), the events from
    # that step's start: they differ by that part of one step's coupling loss.
    assert events["energy_j"].sum() == pytest.approx(coupling, rel=1e-6)
    began = events[~events["continued"]]
    assert (began["kind"] == "impact").sum() == both["multibody"].summary["multibody"]["mesh_impacts"]
    assert set(events["kind"]) <= {"impact", "engagement", "continuous"}
    # The same as `wec compare` writes.
    cli_dir = tmp_path / "cli"
    wec(wec_bin, "compare", str(CASE), "--out", str(cli_dir),
        *[a for s in SHORT_SET for a in ("--set", s)], "--set", "pto.backlash_m=0.001")
    cli = json.loads((cli_dir / "compare.json").read_text())
    assert cli["loss_breakdown"] == both.summary["loss_breakdown"]
    written = pd.read_csv(cli_dir / "multibody" / "events.csv")
    assert written["energy_j"].sum() == pytest.approx(events["energy_j"].sum(), rel=1e-12)


def test_save_writes_the_changes_of_a_scenario_as_wec_run_does(wec_bin, tmp_path):
    """A scenario with `[[changes]]` (the load and the wave's height): Run.save's
    summary.json carries the same `changes` line as `wec run`'s, and the same figures."""
    text = CASE.read_text().replace('"../../hydro/', f'"{(CASE.parent / "../../hydro").resolve()}/')
    text += ('\n[[changes]]\nat_s = 5.0\nset = { "pto.load_coefficient" = 0.3 }\n\n'
             '[[changes]]\nat_s = 8.0\nset = { "wave.height_m" = 0.2 }\n')
    scenario = tmp_path / "changes.toml"
    scenario.write_text(text)
    cli_dir, py_dir = tmp_path / "cli", tmp_path / "py"
    wec(wec_bin, "run", str(scenario), "--out", str(cli_dir),
        *[a for s in SHORT_SET for a in ("--set", s)])
    run = wec_twin.run(wec_twin.Scenario.load(scenario).set(SHORT))
    run.save(py_dir)
    cli = json.loads((cli_dir / "summary.json").read_text())
    saved = json.loads((py_dir / "summary.json").read_text())
    assert cli["changes"] == [
        {"at_s": 5.0, "set": {"pto.load_coefficient": 0.3}},
        {"at_s": 8.0, "set": {"wave.height_m": 0.2}},
    ]
    assert saved["changes"] == cli["changes"]
    assert run.summary["changes"] == cli["changes"]
    assert without_wall_time(saved) == without_wall_time(cli)
    for name in ("timeseries.csv", "run.mcap"):
        assert (py_dir / name).read_bytes() == (cli_dir / name).read_bytes(), name
