"""The exceptions of wec_twin.

Every error of the twin is raised as one of these, never as a crash of the interpreter:

* ``ScenarioError`` — a scenario file, key or value (unknown key, key without its unit,
  value out of range, a sinking buoy, a missing file);
* ``HydroError`` — a hydrodynamic database (a file that does not parse, a folder without
  the buoy's draft, a Capytaine dataset without the needed variables);
* ``SimulationError`` — a run that went unstable, or whose energy audit did not close;
* ``SweepError`` — a sweep file or its axes;

all subclasses of ``WecError``. Each carries ``file``, ``key`` and ``line`` (``None``
where the error does not point at one): ``line`` is 1-based in ``file``.
"""

from __future__ import annotations

__all__ = ["WecError", "ScenarioError", "HydroError", "SimulationError", "SweepError"]


class WecError(Exception):
    """An error of the twin, with the file, key and line it is about (or ``None``)."""

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None,
                 line: int | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.file = file
        self.key = key
        self.line = line

    def __reduce__(self):
        return (_rebuild, (type(self), self.message, self.file, self.key, self.line))


def _rebuild(cls, message, file, key, line):
    return cls(message, file=file, key=key, line=line)


class ScenarioError(WecError):
    """A scenario file, key or value is wrong (``key`` is the dotted key)."""


class HydroError(WecError):
    """A hydrodynamic database is wrong or does not fit the buoy."""


class SimulationError(WecError):
    """A run failed: it went unstable, or its energy audit does not close."""


class SweepError(WecError):
    """A sweep file or its axes are wrong (``key`` as the sweep file spells it)."""
