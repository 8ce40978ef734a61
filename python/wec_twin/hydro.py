"""Hydrodynamic databases: read by the twin's own readers (``load``), and written from a
Capytaine result (``from_capytaine``), so that a hull goes from Capytaine to the twin in
Python."""

from __future__ import annotations

import math
import os
import pathlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _native, _wamit
from ._native import Scenario
from .errors import HydroError

__all__ = ["HydroDatabase", "load", "from_capytaine", "DOFS"]

#: The degrees of freedom of every coefficient array, in order (WAMIT modes 1, 3, 5).
DOFS = ("surge", "heave", "pitch")


@dataclass(frozen=True)
class HydroDatabase:
    """The dimensional coefficients of one buoy as the twin uses them, DOF order
    ``DOFS`` = (surge, heave, pitch) about the origin on the buoy's axis at the still
    waterline.

    ``omega_rad_s`` (n,) finite frequencies, increasing; ``added_mass`` and
    ``radiation_damping`` (n, 3, 3) — kg, kg·m, kg·m² and N·s/m, N·s, N·m·s by DOF;
    ``excitation`` (n, 3) complex, per metre of wave amplitude for waves along +x, in
    WAMIT's convention (force = Re(X·A·e^{iωt}) for η = Re(A·e^{iωt}) at the origin: the
    complex conjugate of Capytaine's); ``added_mass_inf`` (3, 3) A(∞);
    ``hydrostatic_stiffness`` (3, 3) C. ``source`` names the files (and the drafts
    interpolated between)."""

    source: str
    omega_rad_s: np.ndarray
    added_mass: np.ndarray
    radiation_damping: np.ndarray
    excitation: np.ndarray
    added_mass_inf: np.ndarray
    hydrostatic_stiffness: np.ndarray
    added_mass_inf_estimated: bool
    density_kg_m3: float
    gravity_m_s2: float
    radius_m: float | None
    draft_m: float | None
    depth_m: float | None
    displaced_volume_m3: float | None

    @classmethod
    def _from_native(cls, d: dict) -> "HydroDatabase":
        f8 = lambda name: np.frombuffer(d[name], dtype="<f8").copy()  # noqa: E731
        omega = f8("omega_rad_s")
        n = len(omega)
        return cls(
            source=d["source"],
            omega_rad_s=omega,
            added_mass=f8("added_mass").reshape(n, 3, 3),
            radiation_damping=f8("radiation_damping").reshape(n, 3, 3),
            excitation=(f8("excitation_re") + 1j * f8("excitation_im")).reshape(n, 3),
            added_mass_inf=f8("added_mass_inf").reshape(3, 3),
            hydrostatic_stiffness=f8("hydrostatic_stiffness").reshape(3, 3),
            added_mass_inf_estimated=d["added_mass_inf_estimated"],
            density_kg_m3=d["density_kg_m3"],
            gravity_m_s2=d["gravity_m_s2"],
            radius_m=d["radius_m"],
            draft_m=d["draft_m"],
            depth_m=d["depth_m"],
            displaced_volume_m3=d["displaced_volume_m3"],
        )

    def __repr__(self) -> str:
        return (f"<wec_twin.hydro.HydroDatabase {self.source}: {len(self.omega_rad_s)} "
                f"frequencies {self.omega_rad_s[0]:g}–{self.omega_rad_s[-1]:g} rad/s>")


def load(path: str | os.PathLike | Scenario, *, density_kg_m3: float = 1000.0,
         radius_m: float | None = None, draft_m: float | None = None,
         depth_m: float | None = None) -> HydroDatabase:
    """Reads a database with the twin's readers and returns its coefficients as numpy
    arrays.

    ``path`` is a WAMIT file root (``ROOT`` of ``ROOT.1``, ``ROOT.3``, ``ROOT.hst`` and the
    ``ROOT.json`` metadata), any one of those files, or a WAMIT ``.out`` report,
    dimensioned with ``density_kg_m3``; or a folder of databases over drafts with the
    buoy's ``radius_m``, ``draft_m`` and ``depth_m`` (``math.inf`` for deep water), which
    is interpolated for that draft as a run does; or a Scenario, for the database its
    runs use. Raises ``HydroError`` naming the file and line at fault."""
    if isinstance(path, Scenario):
        if any(v is not None for v in (radius_m, draft_m, depth_m)):
            raise TypeError("a scenario names its buoy: give no radius_m, draft_m or depth_m")
        return HydroDatabase._from_native(_native.scenario_database(path))
    return HydroDatabase._from_native(
        _native.load_database(os.fspath(path), density_kg_m3, radius_m, draft_m, depth_m))


def _coordinate(dataset, name: str, given: float | None, what: str) -> float:
    if given is not None:
        return float(given)
    if name in dataset.coords and dataset[name].size == 1:
        return float(dataset[name].values)
    raise HydroError(f"the dataset has no scalar coordinate {name!r} ({what}): give "
                     f"{what}=", key=name)


def _check(dataset) -> tuple[Any, tuple[str, ...]]:
    """The dataset with merged complex values and an ``excitation_force``, and the DOFs to
    write; a HydroError naming the variable or coordinate at fault otherwise."""
    if not hasattr(dataset, "data_vars") or not hasattr(dataset, "coords"):
        raise HydroError(f"expected a Capytaine result as an xarray.Dataset, got "
                         f"{type(dataset).__name__}")
    ds = _wamit.merge_complex_values(dataset)
    for name in ("added_mass", "radiation_damping"):
        if name not in ds.data_vars:
            raise HydroError(f"the dataset has no {name!r}: expected a Capytaine result of "
                             "radiation problems (capytaine.assemble_dataset)", key=name)
    if "excitation_force" not in ds.data_vars:
        if "diffraction_force" in ds.data_vars and "Froude_Krylov_force" in ds.data_vars:
            ds = ds.assign(excitation_force=ds["diffraction_force"] + ds["Froude_Krylov_force"])
        else:
            raise HydroError("the dataset has no 'excitation_force' (nor 'diffraction_force' "
                             "and 'Froude_Krylov_force'): expected the diffraction problems too",
                             key="excitation_force")
    for coord in ("omega", "radiating_dof", "influenced_dof", "wave_direction"):
        if coord not in ds.coords:
            raise HydroError(f"the dataset has no coordinate {coord!r}", key=coord)
    for coord in ("radiating_dof", "influenced_dof"):
        names = {str(v) for v in ds[coord].values}
        missing = [d for d in ("Surge", "Heave") if d not in names]
        if missing:
            raise HydroError(f"{coord} has {sorted(names)}, missing {missing}: the twin needs "
                             "the rigid-body modes Surge and Heave (and Pitch about the origin "
                             "when there is one)", key=coord)
    dofs = tuple(d for d in _wamit.DOF_WAMIT_INDEX
                 if d in {str(v) for v in ds["radiating_dof"].values}
                 and d in {str(v) for v in ds["influenced_dof"].values})
    headings = np.asarray(ds["wave_direction"].values, dtype=float)
    if not np.any(headings == 0.0):
        raise HydroError(f"wave_direction has {headings.tolist()} rad: the twin needs waves "
                         "along +x (wave_direction 0)", key="wave_direction")
    omegas = np.asarray(ds["omega"].values, dtype=float)
    finite = omegas[(omegas > 0) & np.isfinite(omegas)]
    if len(finite) < 2 or len(np.unique(finite)) != len(finite):
        raise HydroError(f"omega has {len(finite)} finite frequencies"
                         f"{' (some repeated)' if len(finite) > len(np.unique(finite)) else ''}: "
                         "expected at least two distinct ones", key="omega")
    sel = dict(radiating_dof=list(dofs), influenced_dof=list(dofs))
    for name in ("added_mass", "radiation_damping"):
        values = ds[name].sel(**sel)
        if name == "radiation_damping":
            values = values.sel(omega=finite)
        if not np.all(np.isfinite(values.values)):
            raise HydroError(f"{name} has non-finite values", key=name)
    x = ds["excitation_force"].sel(wave_direction=0.0, omega=finite,
                                   influenced_dof=list(dofs))
    if not np.all(np.isfinite(x.values)):
        raise HydroError("excitation_force has non-finite values", key="excitation_force")
    return ds, dofs


def from_capytaine(dataset, out_dir: str | os.PathLike, *, radius_m: float, draft_m: float,
                   name: str | None = None, hydrostatic_stiffness=None,
                   rho: float | None = None, g: float | None = None,
                   depth_m: float | None = None,
                   provenance: dict | None = None) -> pathlib.Path:
    """Writes the twin's database files ``out_dir/NAME.{1,3,hst,json}`` from a Capytaine
    result and returns the file root (give it to ``load`` or as a scenario's
    ``buoy.hydro_database``, or the folder for a set of drafts).

    ``dataset`` is what ``capytaine.assemble_dataset`` returns (radiation problems of
    ``Surge``, ``Heave`` and ``Pitch`` about the origin at the still waterline, and the
    diffraction problem at ``wave_direction`` 0), or the same read back from NetCDF
    (``xarray.open_dataset``: complex values as a ``complex`` dimension are merged).
    capytaine itself is not needed. ``radius_m`` and ``draft_m`` are the buoy the
    database is for (a run checks them against its scenario); ``rho``, ``g`` and
    ``depth_m`` default to the dataset's ``rho``, ``g`` and ``water_depth``. The
    hydrostatic stiffness is the dataset's ``hydrostatic_stiffness`` when it has one,
    else ``hydrostatic_stiffness`` (a 3 × 3 array in DOFS order, SI units), else the
    spherical cap's of ``radius_m`` and ``draft_m`` (centre of gravity at the origin).
    ``name`` defaults to ``cap_d`` and the draft to four decimals, as
    assets/hydro/generate.py names them; ``provenance`` adds keys to the JSON.

    Files already there are replaced whole, or left as they were when anything fails.
    Raises ``HydroError`` naming the variable (``key``) the dataset lacks."""
    ds, dofs = _check(dataset)
    for what, v in (("radius_m", radius_m), ("draft_m", draft_m)):
        if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v) and v > 0):
            raise HydroError(f"{what} must be a positive number, got {v!r}", key=what)
    rho = _coordinate(ds, "rho", rho, "rho")
    g = _coordinate(ds, "g", g, "g")
    depth = _coordinate(ds, "water_depth", depth_m, "depth_m")
    if name is None:
        name = f"cap_d{draft_m:.4f}"
    if os.sep in name or not name:
        raise HydroError(f"name {name!r} is a file root, not a path", key="name")
    index = _wamit.DOF_WAMIT_INDEX
    if "hydrostatic_stiffness" in ds.data_vars and hydrostatic_stiffness is None:
        c = ds["hydrostatic_stiffness"]
        stiffness = {(index[i], index[j]): float(c.sel(influenced_dof=i, radiating_dof=j))
                     for i in dofs for j in dofs}
    elif hydrostatic_stiffness is not None:
        c = np.asarray(hydrostatic_stiffness, dtype=float)
        if c.shape != (3, 3) or not np.all(np.isfinite(c)):
            raise HydroError(f"hydrostatic_stiffness must be a finite 3 × 3 array in DOFS "
                             f"order, got shape {c.shape}", key="hydrostatic_stiffness")
        modes = list(index)
        stiffness = {(index[i], index[j]): float(c[modes.index(i), modes.index(j)])
                     for i in dofs for j in dofs}
    else:
        cap = _wamit.hydrostatic_stiffness(_wamit.CapGeometry(float(radius_m), float(draft_m)),
                                           rho, g)
        stiffness = {(i, j): v for (i, j), v in cap.items()
                     if i in {index[d] for d in dofs} and j in {index[d] for d in dofs}}
    meta = {"solver": f"capytaine {ds.attrs['capytaine_version']}"
            if "capytaine_version" in ds.attrs else "capytaine"}
    meta.update(provenance or {})
    root = _wamit.write_database(ds, os.fspath(out_dir), name, float(radius_m), float(draft_m),
                                 stiffness, rho, g, depth, dofs, meta)
    return pathlib.Path(root)
