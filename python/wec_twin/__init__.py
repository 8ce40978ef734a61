"""wec_twin: the wave energy converter's digital twin from Python.

The physics is the Rust ``twin`` crate's, the files the ``wec`` command's: this package
runs them in-process and hands the results over as dicts, numpy arrays and pandas
tables.

* ``Scenario.load(path)``, ``.set("pto.load_coefficient", 0.2)``, ``.to_toml()``;
* ``run(scenario, model="lumped" | "multibody") -> Run`` (``.summary``, ``.signals``,
  ``.audit``, ``.mechanism``, ``.to_pandas()``, ``.save(dir)``);
* ``compare(scenario, against=None, model="lumped") -> Comparison``;
* ``sweep(sweep_file_or_axes, jobs=N) -> pandas.DataFrame``,
  ``sweep_differences(results)`` (lumped against multibody over backlash × tilt);
* ``hydro.load(path)``, ``hydro.from_capytaine(dataset, out_dir, ...)``;
* exceptions ``WecError`` and its ``ScenarioError``, ``HydroError``, ``SimulationError``,
  ``SweepError``, with ``.file``, ``.key`` and ``.line``.

Simulations release the GIL: runs in Python threads go side by side, and Ctrl-C stops a
run or a sweep with KeyboardInterrupt. See python/README.md.
"""

from . import errors
from ._native import Scenario, __version__
from ._runs import MECHANISM_SIGNALS, SIGNALS, Comparison, Run, Signal, compare, run
from ._sweep import sweep, sweep_differences
from . import hydro
from .errors import HydroError, ScenarioError, SimulationError, SweepError, WecError

__all__ = [
    "Scenario", "Run", "Comparison", "Signal", "SIGNALS", "MECHANISM_SIGNALS",
    "run", "compare", "sweep", "sweep_differences", "hydro", "errors",
    "WecError", "ScenarioError", "HydroError", "SimulationError", "SweepError",
    "__version__",
]
