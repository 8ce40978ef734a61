"""Errors are exceptions of wec_twin.errors carrying the file, key and line."""

from __future__ import annotations

import pickle

import pytest

import wec_twin
from conftest import CASE, REPO, SHORT


def test_an_unknown_key_set_names_the_key_and_the_file():
    with pytest.raises(wec_twin.ScenarioError) as e:
        wec_twin.Scenario.load(CASE).set("pto.load_coef", 0.2)
    assert e.value.key == "pto.load_coef"
    assert e.value.file == str(CASE)
    assert e.value.line is None  # it came from set(), not from a line of the file
    assert "load_coefficient" in str(e.value)
    assert isinstance(e.value, wec_twin.WecError)


def test_a_bad_key_in_a_file_names_its_line(tmp_path):
    lines = CASE.read_text().splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith("height_m"))
    lines[at] = "height = 0.17"  # no unit
    bad = tmp_path / "bad.toml"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(wec_twin.ScenarioError) as e:
        wec_twin.Scenario.load(bad)
    assert (e.value.file, e.value.key, e.value.line) == (str(bad), "wave.height", at + 1)


def test_an_out_of_range_value_and_a_missing_file():
    with pytest.raises(wec_twin.ScenarioError) as e:
        wec_twin.Scenario.load(CASE).set("wave.height_m", -1.0)
    assert e.value.key == "wave.height_m"
    with pytest.raises(wec_twin.ScenarioError) as e:
        wec_twin.Scenario.load(REPO / "no-such-scenario.toml")
    assert e.value.file == str(REPO / "no-such-scenario.toml")
    with pytest.raises(wec_twin.ScenarioError) as e:
        wec_twin.Scenario.from_toml("[simulation]\nduration_s = \n")
    assert e.value.line == 2 and e.value.file is None


def test_a_bad_database_file_names_its_file_and_line(tmp_path):
    shipped = REPO / "assets/hydro/buoy_r0.6_h1.2/cap_d0.2169"
    for ext in ("1", "3", "hst", "json"):
        (tmp_path / f"db.{ext}").write_text((shipped.parent / f"cap_d0.2169.{ext}").read_text())
    lines = (tmp_path / "db.3").read_text().splitlines()
    lines[4] = lines[4].replace("E", "X", 1)
    (tmp_path / "db.3").write_text("\n".join(lines) + "\n")
    (tmp_path / "db.json").write_text(
        (tmp_path / "db.json").read_text().replace('"cap_d0.2169"', '"db"'))
    with pytest.raises(wec_twin.HydroError) as e:
        wec_twin.hydro.load(tmp_path / "db")
    assert e.value.file == str(tmp_path / "db.3") and e.value.line == 5
    # The same database through a run: the scenario's database is the one at fault.
    scenario = wec_twin.Scenario.load(CASE).set(SHORT).set("buoy.hydro_database",
                                                          str(tmp_path / "db"))
    with pytest.raises(wec_twin.HydroError) as e:
        wec_twin.run(scenario)
    assert e.value.file == str(tmp_path / "db.3") and e.value.line == 5
    with pytest.raises(wec_twin.HydroError) as e:
        wec_twin.hydro.load(tmp_path / "missing")
    assert "no WAMIT database" in str(e.value)


def test_bad_arguments_are_python_errors():
    scenario = wec_twin.Scenario.load(CASE).set(SHORT)
    with pytest.raises(ValueError, match="unknown model"):
        wec_twin.run(scenario, "lumpy")
    with pytest.raises(TypeError, match="a value of type"):
        scenario.set("buoy.mass_kg", object())
    with pytest.raises(TypeError):
        wec_twin.run(42)


def test_a_step_the_model_cannot_take_names_simulation_dt_s():
    # The lumped model needs dt below what its radiation memory's fastest pole and its
    # end-stops' contact allow: the run refuses 0.05 s before it steps.
    scenario = wec_twin.Scenario.load(CASE).set(SHORT).set(
        {"simulation.dt_s": 0.05, "simulation.output_interval_s": 0.05})
    with pytest.raises(wec_twin.ScenarioError) as e:
        wec_twin.run(scenario, "lumped")
    assert e.value.key == "simulation.dt_s" and "is too large for" in str(e.value)
    assert "the step must be at most" in str(e.value)
    assert not isinstance(e.value, wec_twin.SimulationError)


def test_exceptions_pickle_with_their_fields():
    e = wec_twin.ScenarioError("x.toml:3: a: bad", file="x.toml", key="a", line=3)
    back = pickle.loads(pickle.dumps(e))
    assert type(back) is wec_twin.ScenarioError
    assert (back.file, back.key, back.line, str(back)) == ("x.toml", "a", 3, "x.toml:3: a: bad")
