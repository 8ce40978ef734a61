#!/usr/bin/env python3
"""The cost of a run from Python against `wec run --no-record`, same scenario and model:
median wall time of each over N repetitions, and the simulation's own wall time
(summary's wall_time_s), so the overhead outside the simulation is their difference.

    python3 python/benches/overhead.py [N] [--wec target/release/wec]
"""

from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import subprocess
import tempfile
import time

import wec_twin

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENARIO = REPO / "assets/scenarios/thesis/ch3-case2.toml"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("n", nargs="?", type=int, default=20)
    parser.add_argument("--wec", default=str(REPO / "target/release/wec"))
    args = parser.parse_args()
    ms = lambda xs: statistics.median(xs) * 1e3  # noqa: E731
    for model in ("lumped", "multibody"):
        wec_twin.run(SCENARIO, model)  # the fit cache and the page cache warm
        t_cli, s_cli, t_py, s_py, t_signals, t_save = [], [], [], [], [], []
        with tempfile.TemporaryDirectory() as tmp:
            for _ in range(args.n):
                t = time.perf_counter()
                subprocess.run([args.wec, "run", str(SCENARIO), "--model", model, "--no-record",
                                "--out", tmp], check=True, capture_output=True)
                t_cli.append(time.perf_counter() - t)
                s_cli.append(json.loads(pathlib.Path(tmp, "summary.json").read_text())[
                    "wall_time_s"])
                t = time.perf_counter()
                run = wec_twin.run(wec_twin.Scenario.load(SCENARIO), model)
                summary = run.summary
                t_py.append(time.perf_counter() - t)
                s_py.append(summary["wall_time_s"])
                t = time.perf_counter()
                run.signals
                t_signals.append(time.perf_counter() - t)
                t = time.perf_counter()
                run.save(pathlib.Path(tmp, "py"), record=False)
                t_save.append(time.perf_counter() - t)
        print(f"{model}: wec run --no-record {ms(t_cli):.1f} ms (simulating {ms(s_cli):.1f}, "
              f"overhead {ms(t_cli) - ms(s_cli):.1f}); wec_twin.run {ms(t_py):.1f} ms "
              f"(simulating {ms(s_py):.1f}, overhead {ms(t_py) - ms(s_py):.1f}); "
              f".signals {ms(t_signals):.1f} ms; .save(record=False) {ms(t_save):.1f} ms "
              f"[median of {args.n}]")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
