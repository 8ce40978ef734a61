"""Runs and comparisons: the twin's outputs as dicts and numpy arrays."""

from __future__ import annotations

import json
import os
import pathlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _native
from ._native import Scenario

__all__ = ["Run", "Comparison", "Signal", "SIGNALS", "MECHANISM_SIGNALS", "run", "compare"]

MODELS = ("lumped", "multibody")


@dataclass(frozen=True)
class Signal:
    """One signal of a run: its name (with its unit as a suffix), unit, kind
    (``"continuous"`` or ``"discrete"``: flags and modes, as integers) and meaning."""

    name: str
    unit: str
    kind: str
    description: str


_signals, _mechanism = _native.signal_tables()
#: The signals of every run (``Run.signals``, timeseries.csv), in column order.
SIGNALS: tuple[Signal, ...] = tuple(Signal(*s) for s in _signals)
#: The mechanism signals of the multibody model (``Run.mechanism``, mechanism.csv),
#: after ``time_s``.
MECHANISM_SIGNALS: tuple[Signal, ...] = tuple(Signal(*s) for s in _mechanism)
del _signals, _mechanism


def _columns(data: bytes, names: list[str], discrete: set[str]) -> dict[str, np.ndarray]:
    """Column-major little-endian f64 bytes as one array per name (discrete ones int64)."""
    table = np.frombuffer(data, dtype="<f8").reshape(len(names), -1)
    out = {}
    for name, column in zip(names, table):
        out[name] = column.astype(np.int64) if name in discrete else column.copy()
    return out


def _as_scenario(scenario: Scenario | str | os.PathLike) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, (str, os.PathLike)):
        return Scenario.load(scenario)
    raise TypeError(f"expected a wec_twin.Scenario or a scenario file, got {type(scenario).__name__}")


def _model(model: str) -> str:
    if not isinstance(model, str):
        raise TypeError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
    return model


class Run:
    """A finished run of the twin.

    * ``summary`` — summary.json of ``wec run`` as a dict (energies, powers, efficiencies,
      amplitudes, the window, ``energy_audit``, ``window_energy``, provenance);
    * ``audit`` — the energy audit of the whole run (``summary["energy_audit"]``);
    * ``signals`` — a dict of numpy arrays, one per signal of ``wec_twin.SIGNALS``, named
      with their units (``time_s``, ``buoy_position_m``, ``flywheel_speed_rad_s``, …), one
      value per output sample; ``units`` maps each name to its unit;
    * ``mechanism`` — the multibody model's mesh forces, backlash gaps and clutch torques
      (``time_s`` and ``wec_twin.MECHANISM_SIGNALS``), ``None`` for the lumped model;
    * ``to_pandas()`` — the signals (or the mechanism) as a DataFrame, the columns of
      timeseries.csv (mechanism.csv);
    * ``save(dir)`` — the files of ``wec run --out dir``.
    """

    def __init__(self, native: Any, scenario: Scenario) -> None:
        self._native = native
        self.scenario = scenario
        self.model: str = native.model
        self._summary: dict | None = None
        self._signals: dict[str, np.ndarray] | None = None
        self._mechanism: dict[str, np.ndarray] | None = None

    def __repr__(self) -> str:
        s = self.summary
        return (f"<wec_twin.Run {self.model} of {self.scenario!r}: {len(self)} samples, "
                f"mean generated power {s['mean_generated_power_w']:.4g} W>")

    def __len__(self) -> int:
        return len(self._native)

    @property
    def summary(self) -> dict:
        """summary.json as a dict (a copy each time is not made: treat it as read-only)."""
        if self._summary is None:
            self._summary = json.loads(self._native.summary_json())
        return self._summary

    @property
    def audit(self) -> dict:
        """The energy audit of the whole run: excitation and control work in, every loss,
        the generated energy and the change of stored energy out, and the residual."""
        return self.summary["energy_audit"]

    @property
    def signals(self) -> dict[str, np.ndarray]:
        """One numpy array per signal (float64; the discrete flags and modes int64)."""
        if self._signals is None:
            discrete = {s.name for s in SIGNALS if s.kind == "discrete"}
            self._signals = _columns(self._native.signal_bytes(), [s.name for s in SIGNALS],
                                     discrete)
        return self._signals

    @property
    def units(self) -> dict[str, str]:
        """The unit of every signal (and mechanism signal) by name."""
        units = {s.name: s.unit for s in SIGNALS}
        units.update({s.name: s.unit for s in MECHANISM_SIGNALS})
        return units

    @property
    def mechanism(self) -> dict[str, np.ndarray] | None:
        """The mechanism signals of the multibody model, ``None`` for the lumped model."""
        if self._mechanism is None:
            data = self._native.mechanism_bytes()
            if data is None:
                return None
            names = ["time_s"] + [s.name for s in MECHANISM_SIGNALS]
            self._mechanism = _columns(data, names, set())
        return self._mechanism

    def events(self):
        """The steady-state window's backlash impacts and clutch engagements priced one
        by one (the multibody model; ``None`` for the lumped model), as events.csv has
        them: a pandas DataFrame with ``time_s`` (when each began), ``kind`` (``impact``,
        ``engagement``, or ``continuous`` for a branch's losses before its first event),
        ``element`` (the mesh or clutch), ``energy_j`` (the coupling damping of its
        episode in the window) and ``continued`` (it began before the window). The
        energies sum to the window's coupling loss, ``summary["window_energy"]["coupling_j"]``."""
        import pandas as pd

        text = self._native.priced_events_json()
        if text is None:
            return None
        columns = ["time_s", "kind", "element", "energy_j", "continued"]
        return pd.DataFrame(json.loads(text), columns=columns)

    def to_pandas(self, table: str = "signals"):
        """The signals (``table="signals"``) or the mechanism signals (``"mechanism"``) as a
        pandas DataFrame with the columns of timeseries.csv (mechanism.csv)."""
        import pandas as pd

        if table == "signals":
            return pd.DataFrame(self.signals)
        if table == "mechanism":
            if self.mechanism is None:
                raise ValueError(f"the {self.model} model has no mechanism signals")
            return pd.DataFrame(self.mechanism)
        raise ValueError(f"table must be 'signals' or 'mechanism', got {table!r}")

    def save(self, out_dir: str | os.PathLike, *, record: bool = True) -> pathlib.Path:
        """Writes the run into ``out_dir`` as ``wec run --out out_dir`` does:
        timeseries.csv, mechanism.csv (multibody), run.mcap (unless ``record=False``) and
        summary.json (last). Returns the folder."""
        self._native.save(os.fspath(out_dir), record)
        return pathlib.Path(out_dir)


def run(scenario: Scenario | str | os.PathLike, model: str = "lumped") -> Run:
    """Runs a scenario through a model (``"lumped"`` or ``"multibody"``) as ``wec run``
    does, with the controllers the scenario enables. The GIL is released while it
    simulates; Ctrl-C stops it (KeyboardInterrupt).

    Raises ``ScenarioError``, ``HydroError`` (its database) or ``SimulationError`` (an
    unstable run, an audit that does not close)."""
    scn = _as_scenario(scenario)
    return Run(_native.run(scn, _model(model)), scn)


class Comparison:
    """Two runs side by side, as ``wec compare`` makes them: ``runs`` by label
    (``lumped``/``multibody``, or ``base``/``against``), ``summary`` (compare.json as a dict:
    both summaries, their loss breakdowns, the priced events and the relative
    differences), ``to_pandas()`` (the figures side by side), ``breakdown()`` (where the
    energy goes, element × run), ``save(dir)`` (the files of ``wec compare --out dir``)."""

    def __init__(self, labels: tuple[str, str], first: Run, second: Run, paired: bool) -> None:
        self.labels = labels
        self.runs = {labels[0]: first, labels[1]: second}
        self._paired = paired
        self._summary: dict | None = None

    def __repr__(self) -> str:
        return f"<wec_twin.Comparison {self.labels[0]} / {self.labels[1]}>"

    def __getitem__(self, label: str) -> Run:
        return self.runs[label]

    @property
    def summary(self) -> dict:
        """compare.json's content: the scenario, each run's summary under its label, and
        the relative differences of the second from the first."""
        if self._summary is None:
            first, second = (self.runs[k] for k in self.labels)
            self._summary = json.loads(
                _native.compare_json(self.labels, first._native, second._native))
        return self._summary

    def to_pandas(self):
        """The numeric figures of both summaries side by side (rows: figures, nested ones
        as ``energy_audit.residual_j``; columns: the labels and ``rel_diff``)."""
        import pandas as pd

        frames = {label: pd.json_normalize(self.runs[label].summary).iloc[0]
                  for label in self.labels}
        table = pd.DataFrame(frames)
        numeric = table.apply(pd.to_numeric, errors="coerce").dropna(how="all")
        numeric = numeric.astype(float)
        first, second = numeric[self.labels[0]], numeric[self.labels[1]]
        numeric["rel_diff"] = (second - first) / first.where(first != 0)
        return numeric

    def breakdown(self):
        """Where the excitation work of each run's steady-state window goes, as
        compare.svg's waterfall draws it: a pandas DataFrame with one row per element of
        the ledger (``excitation``, then every sink — radiated, drag, frictions, mesh,
        clutch drag, bearings, coupling damping, end-stops, the brake's Coulomb part, the
        generated load R_u·θ̇², the stored change, the control's work in as a negative
        sink, the residual) and one column per run (J), then ``difference_j`` (the second
        run's minus the first's) and each run's share of its excitation work
        (``<label>_share_pct``). The sinks sum to the excitation work (the residual closes
        it)."""
        import pandas as pd

        losses = self.summary["loss_breakdown"]
        rows = {}
        for label in self.labels:
            b = losses[label]
            column = {"excitation": b["excitation_j"]}
            column.update({item["name"]: item["energy_j"] for item in b["items"]})
            rows[label] = column
        table = pd.DataFrame(rows)
        table.index.name = "element"
        first, second = self.labels
        table["difference_j"] = table[second] - table[first]
        for label in self.labels:
            table[f"{label}_share_pct"] = 100.0 * table[label] / table.loc["excitation", label]
        return table

    def save(self, out_dir: str | os.PathLike) -> pathlib.Path:
        """Writes the comparison into ``out_dir`` as ``wec compare --out out_dir`` does:
        each run's folder, compare.svg/png (motion, energy and the ledger's waterfall), control.svg/png (with controllers) and compare.json
        (last). Returns the folder."""
        first, second = (self.runs[k] for k in self.labels)
        _native.save_comparison(os.fspath(out_dir), _native.scenario_stem(first.scenario),
                                self.labels, first._native, second._native, self._paired)
        return pathlib.Path(out_dir)


def compare(scenario: Scenario | str | os.PathLike,
            against: Scenario | Mapping[str, Any] | None = None,
            model: str = "lumped") -> Comparison:
    """Compares as ``wec compare`` does: without ``against``, the scenario through both
    models (labels ``lumped`` and ``multibody``); with ``against`` — a mapping of
    overrides such as ``{"control.inertia.enabled": False}``, or another Scenario — one
    ``model`` on the scenario and on the other (labels ``base`` and ``against``)."""
    scn = _as_scenario(scenario)
    other = None
    if against is not None:
        other = against if isinstance(against, Scenario) else scn.set(dict(against))
    labels, first, second = _native.compare(scn, other, _model(model))
    return Comparison(tuple(labels), Run(first, scn), Run(second, other or scn),
                      other is not None)
