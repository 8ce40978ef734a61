"""Ctrl-C stops a sweep from Python with KeyboardInterrupt, keeping its finished rows."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
import time

from conftest import CASE

RUNS = 40


def test_sigint_stops_a_sweep_with_keyboard_interrupt(tmp_path):
    out = tmp_path / "sweep"
    # Python's own Ctrl-C handler in the child, whatever it inherited (a suite started
    # in the background from a non-interactive shell passes SIGINT on as ignored, and
    # Python then installs no handler).
    child = textwrap.dedent(f"""
        import signal, sys, wec_twin
        signal.signal(signal.SIGINT, signal.default_int_handler)
        scenario = wec_twin.Scenario.load({str(CASE)!r})
        try:
            wec_twin.sweep({{"pto.load_coefficient": {{"from": 0.05, "to": 1.0, "count": {RUNS}}}}},
                           1, scenario=scenario, models=["multibody"], out={str(out)!r})
        except KeyboardInterrupt:
            print("KeyboardInterrupt", flush=True)
            sys.exit(3)
        print("finished", flush=True)
    """)
    p = subprocess.Popen([sys.executable, "-c", child], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    rows = out / "rows"
    # Once the first run's row is written the sweep is simulating: interrupt it then.
    while p.poll() is None and not (rows.exists() and any(rows.glob("*.json"))):
        time.sleep(0.02)
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate()
    assert p.returncode == 3, (p.returncode, stdout, stderr)
    assert stdout.strip() == "KeyboardInterrupt"
    finished = len(list(rows.glob("*.json")))
    assert 1 <= finished < RUNS
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["counts"]["finished"] == finished
    assert not (out / "results.csv").exists()
