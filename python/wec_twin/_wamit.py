"""The hydrodynamic database files of wec-twin, written from a Capytaine dataset.

The one writer of the files the twin reads (WAMIT's ``.1``, ``.3``, ``.hst`` in
non-dimensional form with ULEN = 1 m, and the ``wec-twin-hydro-1`` JSON sidecar; see
assets/hydro/README.md for the conventions): used by ``wec_twin.hydro.from_capytaine``
and by assets/hydro/generate.py, which loads this file from the source tree, so it
imports nothing but the standard library and numpy.

Capytaine's conventions: coefficients on ``omega`` (0 and inf allowed), ``added_mass``
and ``radiation_damping`` on (``radiating_dof``, ``influenced_dof``), the force in
influenced DOF i of a unit motion of radiating DOF j being WAMIT's A_ij; excitation on
``wave_direction`` (radians) and ``influenced_dof`` with time dependence e^{-iwt}, so the
``.3`` file holds its complex conjugate. Complex values stored as a ``complex`` dimension
of ``re``/``im`` (as the ``.nc`` files are) are merged first.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass

import numpy as np

# WAMIT mode numbers of the solved degrees of freedom.
DOF_WAMIT_INDEX = {"Surge": 1, "Heave": 3, "Pitch": 5}
DOF_IS_ROTATION = {"Surge": False, "Heave": False, "Pitch": True}

FORMAT_TAG = "wec-twin-hydro-1"
ULEN_M = 1.0


# --------------------------------------------------------------------------
# Geometry of the spherical cap
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class CapGeometry:
    """Analytic geometry of the submerged spherical cap (SI units)."""

    radius_m: float
    draft_m: float

    @property
    def centre_z_m(self) -> float:
        """Height of the sphere centre above the still water level."""
        return self.radius_m - self.draft_m

    @property
    def waterplane_radius_m(self) -> float:
        """Radius of the waterline circle."""
        a, d = self.radius_m, self.draft_m
        return math.sqrt(max(d * (2.0 * a - d), 0.0))

    @property
    def displaced_volume_m3(self) -> float:
        """Submerged volume pi d^2 (3a - d) / 3."""
        a, d = self.radius_m, self.draft_m
        return math.pi * d * d * (3.0 * a - d) / 3.0

    @property
    def centre_of_buoyancy_z_m(self) -> float:
        """Vertical position (z, negative) of the centroid of the cap."""
        a, d = self.radius_m, self.draft_m
        return self.centre_z_m - 3.0 * (2.0 * a - d) ** 2 / (4.0 * (3.0 * a - d))

    @property
    def waterplane_area_m2(self) -> float:
        return math.pi * self.waterplane_radius_m ** 2

    @property
    def waterplane_inertia_m4(self) -> float:
        """Second moment of the waterplane disk about a diameter."""
        return math.pi * self.waterplane_radius_m ** 4 / 4.0


def draft_from_volume(radius_m: float, volume_m3: float) -> float:
    """Solve pi d^2 (3a - d) / 3 = V for the draft d in (0, 2a) by bisection."""
    full_m3 = 4.0 / 3.0 * math.pi * radius_m ** 3
    if not 0.0 < volume_m3 < full_m3:
        raise ValueError(f"displaced volume {volume_m3} m^3 is outside (0, {full_m3:.6g}) m^3")
    lo, hi = 0.0, 2.0 * radius_m
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if CapGeometry(radius_m, mid).displaced_volume_m3 < volume_m3:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)



# --------------------------------------------------------------------------
# Hydrostatics
# --------------------------------------------------------------------------
def hydrostatic_stiffness(geometry: CapGeometry, rho: float, g: float) -> dict:
    """Analytic restoring coefficients about the origin, centre of gravity at the origin.

    C33 = rho g Awp; C35 = C15 = C11 = 0 (axisymmetric, centred);
    C55 = rho g (Iwp + V zB), which for a sphere equals rho g V (a - d).
    A centre of gravity at z_G adds -m g z_G to C55 (not included).
    """
    c33 = rho * g * geometry.waterplane_area_m2
    c55 = rho * g * (geometry.waterplane_inertia_m4
                     + geometry.displaced_volume_m3 * geometry.centre_of_buoyancy_z_m)
    stiffness = {(i, j): 0.0 for i in DOF_WAMIT_INDEX.values() for j in DOF_WAMIT_INDEX.values()}
    stiffness[(3, 3)] = c33
    stiffness[(5, 5)] = c55
    return stiffness


# --------------------------------------------------------------------------
# WAMIT writers
# --------------------------------------------------------------------------
def merge_complex_values(dataset):
    """Complex variables stored as a ``complex`` dimension (``re``, ``im``), as
    ``capytaine.io.xarray.separate_complex_values`` writes them to NetCDF, merged back
    into complex values (what ``capytaine.io.xarray.merge_complex_values`` does)."""
    if "complex" not in dataset.dims:
        return dataset
    dataset = dataset.copy()
    for name in list(dataset.data_vars):
        da = dataset[name]
        if "complex" in da.dims:
            merged = da.sel(complex="re") + 1j * da.sel(complex="im")
            merged.attrs = da.attrs
            dataset[name] = merged
    return dataset.drop_vars("complex", errors="ignore")


def _k_radiation(dof_i: str, dof_j: str) -> int:
    """Length exponent of the added-mass scale: 3, 4 or 5."""
    return 3 + int(DOF_IS_ROTATION[dof_i]) + int(DOF_IS_ROTATION[dof_j])


def period_s(omega_rad_s: float) -> float:
    """WAMIT PER: 2 pi / omega, with 0 for omega = inf and -1 for omega = 0."""
    if math.isinf(omega_rad_s):
        return 0.0
    if omega_rad_s == 0.0:
        return -1.0
    return 2.0 * math.pi / omega_rad_s


def ordered_omegas(dataset) -> list:
    """Frequencies in WAMIT file order: 0 (PER=-1), inf (PER=0), then increasing."""
    omegas = [float(w) for w in dataset.omega.values]
    specials = [w for w in (0.0, math.inf) if w in omegas]
    return specials + sorted(w for w in omegas if 0.0 < w < math.inf)


def _by_omega(da, dofs, dims):
    """A variable's values as {omega: numpy array over ``dims`` (each a DOF axis)}."""
    da = da.sel({d: list(dofs) for d in dims}).transpose("omega", *dims)
    return {float(w): v for w, v in zip(da.omega.values, da.values)}


def write_wamit_1(dataset, path: str, rho: float, dofs=tuple(DOF_WAMIT_INDEX)) -> None:
    """Write ``PER I J Abar [Bbar]``; Abar = A/(rho L^k), Bbar = B/(rho L^k omega)."""
    dims = ("influenced_dof", "radiating_dof")
    added_mass = _by_omega(dataset.added_mass, dofs, dims)
    damping = _by_omega(dataset.radiation_damping, dofs, dims)
    with open(path, "w") as out:
        for omega in ordered_omegas(dataset):
            per = period_s(omega)
            for a, dof_i in enumerate(dofs):
                for b, dof_j in enumerate(dofs):
                    norm = rho * ULEN_M ** _k_radiation(dof_i, dof_j)
                    a_ij = float(added_mass[omega][a, b])
                    i, j = DOF_WAMIT_INDEX[dof_i], DOF_WAMIT_INDEX[dof_j]
                    if not np.isfinite(a_ij):
                        raise RuntimeError(f"non-finite added mass at omega={omega}")
                    if per <= 0.0:
                        out.write(f"{per:17.9E}{i:6d}{j:6d}{a_ij / norm:15.6E}\n")
                    else:
                        b_ij = float(damping[omega][a, b])
                        out.write(f"{per:17.9E}{i:6d}{j:6d}{a_ij / norm:15.6E}"
                                  f"{b_ij / (norm * omega):15.6E}\n")


def wamit_excitation(dataset, omega: float, dof: str, rho: float, g: float) -> complex:
    """Non-dimensional excitation in WAMIT's e^{+i omega t} convention.

    Capytaine writes F(t) = Re(X e^{-i omega t}) for the wave whose elevation at
    the origin is Re(A e^{-i omega t}), A real; WAMIT writes
    F(t) = Re(X_w e^{+i omega t}) for Re(A e^{+i omega t}): X_w = conj(X).
    Xbar = X_w / (rho g A L^m), m = 2 forces, 3 moments, A = 1 m.
    """
    x = complex(dataset.excitation_force.sel(omega=omega, wave_direction=0.0, influenced_dof=dof))
    return _wamit_bar(x, dof, rho, g)


def _wamit_bar(x: complex, dof: str, rho: float, g: float) -> complex:
    m = 3 if DOF_IS_ROTATION[dof] else 2
    return np.conj(x) / (rho * g * ULEN_M ** m)


def write_wamit_3(dataset, path: str, rho: float, g: float, dofs=tuple(DOF_WAMIT_INDEX)) -> None:
    """Write ``PER BETA I Mod Pha[deg] Re Im`` for heading 0, finite frequencies only."""
    excitation = _by_omega(dataset.excitation_force.sel(wave_direction=0.0), dofs,
                           ("influenced_dof",))
    with open(path, "w") as out:
        for omega in ordered_omegas(dataset):
            if not 0.0 < omega < math.inf:
                continue
            per = period_s(omega)
            for k, dof in enumerate(dofs):
                i = DOF_WAMIT_INDEX[dof]
                x = _wamit_bar(complex(excitation[omega][k]), dof, rho, g)
                if not np.isfinite(x):
                    raise RuntimeError(f"non-finite excitation at omega={omega}")
                out.write(f"{per:17.9E}{0.0:10.3f}{i:6d}{abs(x):15.6E}{math.degrees(np.angle(x)):11.4f}"
                          f"{x.real:15.6E}{x.imag:15.6E}\n")


def write_wamit_hst(stiffness: dict, path: str, rho: float, g: float) -> None:
    """Write ``I J Cbar``; Cbar = C/(rho g L^m), m = 2, 3, 4 (trans-trans, trans-rot, rot-rot)."""
    rotation = {1: False, 3: False, 5: True}
    with open(path, "w") as out:
        for (i, j), c_ij in sorted(stiffness.items()):
            m = 2 + int(rotation[i]) + int(rotation[j])
            out.write(f"{i:6d}{j:6d}{c_ij / (rho * g * ULEN_M ** m):15.6E}\n")


def write_database(dataset, out_dir: str, name: str, radius_m: float, draft_m: float,
                   stiffness: dict, rho: float, g: float, depth_m: float,
                   dofs=tuple(DOF_WAMIT_INDEX), provenance: dict | None = None) -> str:
    """Writes ``out_dir/name.{1,3,hst,json}`` from a Capytaine dataset (complex values
    merged): each file to a temporary name first, renamed once all four are written, so
    files already there are replaced whole or not at all. ``stiffness`` maps WAMIT
    index pairs (i, j) to C_ij in SI units. Returns the file root."""
    os.makedirs(out_dir, exist_ok=True)
    root = os.path.join(out_dir, name)
    geometry = CapGeometry(radius_m, draft_m)
    finite = sorted(float(w) for w in dataset.omega.values if 0.0 < w < math.inf)
    metadata = {
        "format": FORMAT_TAG,
        "wamit_root": name,
        "radius_m": radius_m,
        "draft_m": round(draft_m, 10),
        "depth_m": "inf" if math.isinf(depth_m) else depth_m,
        "density_kg_m3": rho,
        "gravity_m_s2": g,
        "ulen_m": ULEN_M,
        "mass_kg": round(rho * geometry.displaced_volume_m3, 8),
        "waterplane_radius_m": round(geometry.waterplane_radius_m, 10),
        "displaced_volume_m3": round(geometry.displaced_volume_m3, 10),
        "omega_min_rad_s": finite[0],
        "omega_max_rad_s": finite[-1],
        "n_omega": len(finite),
    }
    metadata.update(provenance or {})
    partial = {ext: f"{root}.{ext}.partial" for ext in ("1", "3", "hst", "json")}
    try:
        write_wamit_1(dataset, partial["1"], rho, dofs)
        write_wamit_3(dataset, partial["3"], rho, g, dofs)
        write_wamit_hst(stiffness, partial["hst"], rho, g)
        with open(partial["json"], "w") as out:
            json.dump(metadata, out, indent=2)
            out.write("\n")
    except BaseException:
        for p in partial.values():
            if os.path.exists(p):
                os.remove(p)
        raise
    for ext, p in partial.items():
        os.replace(p, f"{root}.{ext}")
    return root
