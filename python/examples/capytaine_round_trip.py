#!/usr/bin/env python3
"""Capytaine → twin: the hemisphere's Capytaine result (the dataset saved next to the
shipped database, read with xarray; capytaine itself is not needed) written as a twin
database with wec_twin.hydro.from_capytaine, read back with wec_twin.hydro.load, compared
with the shipped database, and run.

    python3 python/examples/capytaine_round_trip.py [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import pathlib
import tempfile

import numpy as np
import xarray

import wec_twin

REPO = pathlib.Path(__file__).resolve().parents[2]
SHIPPED = REPO / "assets/hydro/buoy_r0.6_h1.2/cap_d0.2169"   # the 78 kg buoy
SCENARIO = REPO / "assets/scenarios/thesis/ch3-case2.toml"     # a 78 kg buoy too
ARRAYS = ("omega_rad_s", "added_mass", "radiation_damping", "excitation", "added_mass_inf",
          "hydrostatic_stiffness")


def round_trip(out_dir: pathlib.Path, shipped: pathlib.Path = SHIPPED,
               scenario_set: dict | None = None) -> dict:
    """Writes the database of ``shipped``'s Capytaine dataset into ``out_dir`` and returns
    the largest relative difference of each coefficient array from the shipped one, and
    the mean generated power of the scenario run on each database."""
    meta = json.loads(pathlib.Path(f"{shipped}.json").read_text())
    with xarray.open_dataset(pathlib.Path(f"{shipped}.nc")) as dataset:
        root = wec_twin.hydro.from_capytaine(dataset, out_dir, radius_m=meta["radius_m"],
                                             draft_m=meta["draft_m"])
    ours, theirs = wec_twin.hydro.load(root), wec_twin.hydro.load(shipped)
    differences = {}
    for name in ARRAYS:
        a, b = getattr(ours, name), getattr(theirs, name)
        scale = np.max(np.abs(b))
        differences[name] = float(np.max(np.abs(a - b)) / scale) if scale else 0.0
    base = wec_twin.Scenario.load(SCENARIO).set(scenario_set or {})
    power = {}
    for label, database in (("shipped", shipped), ("from_capytaine", root)):
        run = wec_twin.run(base.set("buoy.hydro_database", str(database)))
        power[label] = run.summary["mean_generated_power_w"]
    return {"root": root, "max_relative_difference": differences,
            "mean_generated_power_w": power}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=pathlib.Path, default=None)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        result = round_trip(args.out or pathlib.Path(tmp))
        print(f"wrote {result['root']}")
        for name, d in result["max_relative_difference"].items():
            print(f"  {name:<24} largest relative difference {d:.2e}")
        for label, p in result["mean_generated_power_w"].items():
            print(f"  ch3-case2 on the {label} database: mean generated power {p:.6f} W")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
