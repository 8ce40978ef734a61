#!/usr/bin/env python3
"""The load coefficient R_u that maximises the mean generated power of a scenario,
found with scipy.optimize.minimize_scalar (bounded Brent) over wec_twin runs.

    python3 python/examples/optimum_load.py [SCENARIO] [--model lumped|multibody]
        [--set key=value]... [--bounds 0.02 1.0]
"""

from __future__ import annotations

import argparse
import pathlib
import tomllib

import scipy.optimize

import wec_twin

REPO = pathlib.Path(__file__).resolve().parents[2]
DEFAULT_SCENARIO = REPO / "assets/scenarios/thesis/ch3-case2.toml"
LOAD_KEY = "pto.load_coefficient"


def optimum_load(scenario: wec_twin.Scenario, model: str = "lumped",
                 bounds: tuple[float, float] = (0.02, 1.0), xatol: float = 1e-3):
    """Maximises the mean generated power over ``pto.load_coefficient`` in ``bounds``.
    Returns scipy's OptimizeResult: ``x`` the best R_u (N·m·s/rad), ``-fun`` its mean
    generated power (W), ``nfev`` the runs made."""

    def negative_power(load: float) -> float:
        run = wec_twin.run(scenario.set(LOAD_KEY, float(load)), model)
        return -run.summary["mean_generated_power_w"]

    return scipy.optimize.minimize_scalar(negative_power, bounds=bounds, method="bounded",
                                          options={"xatol": xatol})


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", default=str(DEFAULT_SCENARIO))
    parser.add_argument("--model", default="lumped")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a scenario override (the value as TOML: 0.1, true, \"text\")")
    parser.add_argument("--bounds", nargs=2, type=float, default=(0.02, 1.0))
    args = parser.parse_args(argv)
    scenario = wec_twin.Scenario.load(args.scenario)
    for item in args.set:
        key, _, value = item.partition("=")
        scenario = scenario.set(key, tomllib.loads(f"v = {value}")["v"])
    best = optimum_load(scenario, args.model, tuple(args.bounds))
    print(f"optimum R_u = {best.x:.4f} N·m·s/rad: mean generated power {-best.fun:.3f} W "
          f"({best.nfev} runs of the {args.model} model)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
