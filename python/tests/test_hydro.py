"""Databases: read with the twin's readers; written from a Capytaine dataset, and back."""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
import pytest
import xarray

import wec_twin
from conftest import CASE, REPO

FOLDER = REPO / "assets/hydro/buoy_r0.6_h1.2"
ARRAYS = ("omega_rad_s", "added_mass", "radiation_damping", "excitation", "added_mass_inf",
          "hydrostatic_stiffness")


def meta_of(root: pathlib.Path) -> dict:
    return json.loads(pathlib.Path(f"{root}.json").read_text())


@pytest.mark.parametrize("draft", ["0.2169", "0.3414", "0.5600"])
def test_capytaine_round_trip_gives_the_shipped_database(tmp_path, draft):
    shipped = FOLDER / f"cap_d{draft}"
    meta = meta_of(shipped)
    with xarray.open_dataset(f"{shipped}.nc") as ds:
        assert "complex" in ds.dims  # the .nc stores complex values split in re/im
        root = wec_twin.hydro.from_capytaine(ds, tmp_path, radius_m=meta["radius_m"],
                                             draft_m=meta["draft_m"])
    assert root == tmp_path / f"cap_d{draft}"
    ours, theirs = wec_twin.hydro.load(root), wec_twin.hydro.load(shipped)
    for name in ARRAYS:
        np.testing.assert_allclose(getattr(ours, name), getattr(theirs, name), rtol=1e-12,
                                   atol=0, err_msg=name)
    # The writer is the one that wrote the shipped files: the same bytes.
    for ext in ("1", "3", "hst"):
        assert pathlib.Path(f"{root}.{ext}").read_bytes() == \
            pathlib.Path(f"{shipped}.{ext}").read_bytes(), ext
    ours_meta = meta_of(root)
    for key in ("format", "wamit_root", "radius_m", "draft_m", "depth_m", "density_kg_m3",
                "gravity_m_s2", "ulen_m", "n_omega", "omega_min_rad_s", "omega_max_rad_s",
                "solver"):
        assert ours_meta[key] == meta[key], key
    assert ours_meta["mass_kg"] == pytest.approx(meta["mass_kg"], rel=1e-8)


def test_the_round_trip_agrees_with_capytaines_dataset(tmp_path):
    """Independently of the shipped files: the coefficients read back are the dataset's,
    dimensional, in WAMIT's convention (excitation conjugated), to the files' 7 digits."""
    shipped = FOLDER / "cap_d0.3414"
    with xarray.open_dataset(f"{shipped}.nc") as ds:
        root = wec_twin.hydro.from_capytaine(ds, tmp_path, radius_m=0.6, draft_m=0.3414,
                                             name="hull")
        ds = ds.load()
    db = wec_twin.hydro.load(root)
    finite = ds.omega.values[np.isfinite(ds.omega.values)]
    np.testing.assert_allclose(db.omega_rad_s, finite, rtol=1e-9)
    dofs = ["Surge", "Heave", "Pitch"]
    a = ds.added_mass.sel(omega=finite, influenced_dof=dofs, radiating_dof=dofs)
    np.testing.assert_allclose(db.added_mass, a.transpose("omega", "influenced_dof",
                                                          "radiating_dof").values,
                               rtol=1e-6, atol=1e-6 * np.abs(a.values).max())
    x = ds.excitation_force.sel(complex="re") + 1j * ds.excitation_force.sel(complex="im")
    x = x.sel(omega=finite, wave_direction=0.0, influenced_dof=dofs).values
    np.testing.assert_allclose(db.excitation, np.conj(x), rtol=1e-5,
                               atol=1e-6 * np.abs(x).max())
    a_inf = ds.added_mass.sel(omega=math.inf, influenced_dof=dofs, radiating_dof=dofs).values
    np.testing.assert_allclose(db.added_mass_inf, a_inf, rtol=1e-6, atol=1e-3)
    # The cap's hydrostatics: C33 = rho g pi r_wl^2.
    r_wl2 = 0.3414 * (2 * 0.6 - 0.3414)
    assert db.hydrostatic_stiffness[1, 1] == pytest.approx(1000 * 9.81 * math.pi * r_wl2,
                                                          rel=1e-6)


def test_load_a_folder_for_a_buoy_and_the_database_of_a_scenario():
    scenario = wec_twin.Scenario.load(CASE).set("buoy.mass_kg", 100.0)
    of_scenario = wec_twin.hydro.load(scenario)
    draft = of_scenario.draft_m
    assert 0.2411 < draft < 0.2867  # interpolated between two drafts of the folder
    of_folder = wec_twin.hydro.load(FOLDER, radius_m=0.6, draft_m=draft, depth_m=1.2)
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(of_scenario, name), getattr(of_folder, name))
    assert "interpolated" in of_scenario.source
    low = wec_twin.hydro.load(FOLDER / "cap_d0.2411")
    high = wec_twin.hydro.load(FOLDER / "cap_d0.2867.1")
    h = of_folder.added_mass[:, 1, 1]
    assert np.all((h - low.added_mass[:, 1, 1]) * (h - high.added_mass[:, 1, 1]) <= 0)
    assert of_folder.excitation.dtype == np.complex128
    assert of_folder.added_mass.shape == (len(of_folder.omega_rad_s), 3, 3)
    with pytest.raises(ValueError, match="radius_m, draft_m and depth_m"):
        wec_twin.hydro.load(FOLDER, draft_m=0.3)


def test_a_dataset_without_what_the_twin_needs_is_a_hydro_error(tmp_path):
    with xarray.open_dataset(FOLDER / "cap_d0.2169.nc") as ds:
        ds = ds.load()
    cases = [
        (ds.drop_vars("added_mass"), "added_mass"),
        (ds.drop_vars(["excitation_force", "diffraction_force"]), "excitation_force"),
        (ds.sel(radiating_dof=["Heave", "Pitch"]), "radiating_dof"),
        (ds.assign_coords(wave_direction=[math.pi]), "wave_direction"),
        (ds.isel(omega=[0, -1]), "omega"),
    ]
    for bad, key in cases:
        with pytest.raises(wec_twin.HydroError) as e:
            wec_twin.hydro.from_capytaine(bad, tmp_path, radius_m=0.6, draft_m=0.2169)
        assert e.value.key == key
    nan = ds.copy(deep=True)
    nan["excitation_force"][0, 5, 0, 1] = np.nan
    with pytest.raises(wec_twin.HydroError) as e:
        wec_twin.hydro.from_capytaine(nan, tmp_path, radius_m=0.6, draft_m=0.2169)
    assert e.value.key == "excitation_force"
    with pytest.raises(wec_twin.HydroError) as e:
        wec_twin.hydro.from_capytaine(ds, tmp_path, radius_m=-1.0, draft_m=0.2169)
    assert e.value.key == "radius_m"
    assert list(tmp_path.iterdir()) == []  # nothing written by a refused dataset


def test_excitation_from_its_parts_and_pitch_optional(tmp_path):
    with xarray.open_dataset(FOLDER / "cap_d0.2169.nc") as ds:
        ds = ds.load()
    parts = wec_twin.hydro.from_capytaine(ds.drop_vars("excitation_force"), tmp_path / "a",
                                          radius_m=0.6, draft_m=0.2169)
    whole = wec_twin.hydro.from_capytaine(ds, tmp_path / "b", radius_m=0.6, draft_m=0.2169)
    np.testing.assert_allclose(wec_twin.hydro.load(parts).excitation,
                               wec_twin.hydro.load(whole).excitation, rtol=1e-6)
    no_pitch = ds.sel(radiating_dof=["Surge", "Heave"], influenced_dof=["Surge", "Heave"])
    root = wec_twin.hydro.from_capytaine(no_pitch, tmp_path / "c", radius_m=0.6,
                                         draft_m=0.2169)
    db = wec_twin.hydro.load(root)
    np.testing.assert_array_equal(db.added_mass[:, 2, :], 0.0)
    np.testing.assert_allclose(db.added_mass[:, :2, :2],
                               wec_twin.hydro.load(whole).added_mass[:, :2, :2])


def test_a_written_database_runs_as_the_shipped_one(tmp_path):
    with xarray.open_dataset(FOLDER / "cap_d0.2169.nc") as ds:
        root = wec_twin.hydro.from_capytaine(ds, tmp_path, radius_m=0.6, draft_m=0.2169103299)
    base = wec_twin.Scenario.load(CASE).set({"simulation.duration_s": 20.0,
                                             "simulation.window_s": 8.0})
    ours = wec_twin.run(base.set("buoy.hydro_database", str(root))).summary
    shipped = wec_twin.run(base).summary
    assert ours["hydro_database"] == str(root)
    for key in ("generated_energy_j", "mean_generated_power_w", "buoy_amplitude_m"):
        assert ours[key] == shipped[key], key
