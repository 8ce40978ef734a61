"""Runs in Python threads: the GIL is released while the twin simulates, and two runs
side by side give what two runs one after the other give, bit for bit."""

from __future__ import annotations

import threading
import time

import numpy as np

import wec_twin
from conftest import CASE, SHORT


def outputs(run: wec_twin.Run):
    summary = {k: v for k, v in run.summary.items() if k != "wall_time_s"}
    return summary, run.signals, run.mechanism


def assert_same(a, b):
    assert a[0] == b[0]
    for table_a, table_b in ((a[1], b[1]), (a[2], b[2])):
        if table_a is None:
            assert table_b is None
            continue
        assert list(table_a) == list(table_b)
        for name in table_a:
            # Bit for bit: the same bytes, not just close values.
            assert table_a[name].tobytes() == table_b[name].tobytes(), name


def test_two_threads_give_the_results_of_two_sequential_runs():
    first = wec_twin.Scenario.load(CASE).set(SHORT)
    second = first.set({"buoy.mass_kg": 178.0, "wave.height_m": 0.1})
    jobs = [(first, "multibody"), (second, "lumped"), (second, "multibody")]
    sequential = [outputs(wec_twin.run(s, m)) for s, m in jobs]
    results = [None] * len(jobs)
    errors = []

    def work(i):
        try:
            results[i] = outputs(wec_twin.run(*jobs[i]))
        except BaseException as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(jobs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    for got, expected in zip(results, sequential):
        assert_same(got, expected)
    # The two scenarios differ: the comparison above could have failed.
    assert sequential[0][0] != sequential[2][0]


def test_python_runs_while_the_twin_simulates():
    """While a run goes on in another thread, this thread keeps executing Python: the
    run holds no GIL. Counted on this thread's own clock samples taken strictly inside
    the run, none of which could be taken if the GIL were held."""
    scenario = wec_twin.Scenario.load(CASE).set("simulation.duration_s", 40.0)
    span = {}

    def work():
        span["start"] = time.perf_counter()
        wec_twin.run(scenario, "multibody")
        span["end"] = time.perf_counter()

    ticks = []
    t = threading.Thread(target=work)
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
    t.join()
    start, end = span["start"], span["end"]
    margin = 0.1 * (end - start)
    inside = [x for x in ticks if start + margin < x < end - margin]
    assert len(inside) > 100, (len(inside), end - start)
    assert np.all(np.diff(inside) >= 0)
