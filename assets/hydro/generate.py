#!/usr/bin/env python3
"""Generate a WAMIT-format hydrodynamic database for a floating spherical cap.

The body is the part below the still water level (z = 0) of a sphere of radius
``a`` whose centre sits at ``z = a - d`` (``d`` = draft).  For ``d <= a`` this is
the curved bottom of a hemisphere floating flat face up, with the flat face dry.
Capytaine 2.3.1 solves the radiation problems (Surge, Heave, Pitch about the
origin, which is on the buoy axis at the still waterline) and the diffraction
problem for waves travelling along +x.  Irregular frequencies are removed with
a lid on the interior waterplane.

Outputs (``ROOT`` = ``--name``):

* ``ROOT.1``   added mass and damping, WAMIT non-dimensional form, ULEN = 1 m
* ``ROOT.3``   total excitation (diffraction + Froude-Krylov), WAMIT form
* ``ROOT.hst`` hydrostatic stiffness, WAMIT form
* ``ROOT.nc``  the Capytaine dataset (complex values split in two)
* ``ROOT.json`` metadata (format ``wec-twin-hydro-1``)

See README.md in this folder for the conventions.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import logging
import math
import os
import pathlib
import shlex
import sys
import time

import numpy as np

# The buoy's three test frequencies (MODEL.md section 4); always solved exactly.
TEST_OMEGAS_RAD_S = (2.244, 2.618, 3.142)


def _load_writers():
    """The database writers and the cap's geometry: python/wec_twin/_wamit.py, the one
    writer of the twin's database files (also behind wec_twin.hydro.from_capytaine),
    loaded from the source tree so that generating needs no build of the package."""
    path = pathlib.Path(__file__).resolve().parents[2] / "python" / "wec_twin" / "_wamit.py"
    spec = importlib.util.spec_from_file_location("wec_twin_wamit", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


_wamit = _load_writers()
DOF_WAMIT_INDEX = _wamit.DOF_WAMIT_INDEX
DOF_IS_ROTATION = _wamit.DOF_IS_ROTATION
FORMAT_TAG = _wamit.FORMAT_TAG
ULEN_M = _wamit.ULEN_M
CapGeometry = _wamit.CapGeometry
draft_from_volume = _wamit.draft_from_volume
hydrostatic_stiffness = _wamit.hydrostatic_stiffness
wamit_excitation = _wamit.wamit_excitation


def lid_depth_m(panel_size_m: float) -> float:
    """Depth below z = 0 of the irregular-frequency lid (a quarter panel).

    A lid exactly at z = 0 forces Capytaine onto its low-frequency treatment of
    the Green function singularities, which is inaccurate at high frequency;
    a lid slightly submerged, meeting the hull on a ring of hull vertices,
    avoids this.
    """
    return 0.25 * panel_size_m


def build_meshes(geometry: CapGeometry, panel_size_m: float):
    """Return (hull_mesh, lid_mesh) as axisymmetric Capytaine meshes.

    The hull is a structured mesh of the cap: uniform in polar angle from the
    bottom to the lid ring, then one thin ring from the lid depth up to the
    waterline.  The lid is a disk at the lid depth with the same number of
    sectors, so that both meshes share the rotational symmetry (Capytaine then
    uses block-circulant matrices).  Normals: hull outward (into the fluid),
    lid downward.
    """
    from capytaine.meshes.geometry import Axis
    from capytaine.meshes.symmetric import AxialSymmetricMesh

    a = geometry.radius_m
    zc = geometry.centre_z_m
    r_wl = geometry.waterplane_radius_m
    z_lid = -lid_depth_m(panel_size_m)
    if geometry.draft_m <= 2.0 * lid_depth_m(panel_size_m):
        raise ValueError("draft is too small for the requested panel size")
    # polar angle measured from the bottom point of the sphere
    theta_wl = math.acos(max(-1.0, min(1.0, zc / a)))
    theta_lid = math.acos(max(-1.0, min(1.0, (zc - z_lid) / a)))
    n_theta = max(2, math.ceil(a * theta_lid / panel_size_m))
    n_phi = max(8, math.ceil(2.0 * math.pi * r_wl / panel_size_m))

    theta = np.append(np.linspace(0.0, theta_lid, n_theta + 1), theta_wl)
    profile = np.stack([a * np.sin(theta), np.zeros_like(theta), zc - a * np.cos(theta)], axis=1)
    profile[-2, 2] = z_lid  # exact lid ring
    profile[-1, 2] = 0.0    # exact waterline
    axis = Axis(vector=(0.0, 0.0, 1.0), point=(0.0, 0.0, 0.0))
    hull = AxialSymmetricMesh.from_profile(profile, axis=axis, nphi=n_phi, name="hull")

    r_lid = a * math.sin(theta_lid)
    n_r = max(1, math.ceil(r_lid / panel_size_m))
    radii = np.linspace(0.0, r_lid, n_r + 1)
    lid_profile = np.stack([radii, np.zeros_like(radii), np.full_like(radii, z_lid)], axis=1)
    lid = AxialSymmetricMesh.from_profile(lid_profile, axis=axis, nphi=n_phi, name="lid")

    if np.mean(hull.merged().faces_normals[:, 2]) > 0.0:
        raise RuntimeError("hull normals point into the body")
    if np.any(lid.merged().faces_normals[:, 2] > 0.0):
        raise RuntimeError("lid normals must point down")
    return hull, lid


def build_body(geometry: CapGeometry, panel_size_m: float):
    """Capytaine FloatingBody with Surge, Heave, Pitch about the origin."""
    import capytaine as cpt
    from capytaine.meshes.geometry import Axis

    hull, lid = build_meshes(geometry, panel_size_m)
    body = cpt.FloatingBody(mesh=hull, lid_mesh=lid, center_of_mass=(0.0, 0.0, 0.0), name="cap")
    body.add_translation_dof(name="Surge", direction=(1.0, 0.0, 0.0))
    body.add_translation_dof(name="Heave", direction=(0.0, 0.0, 1.0))
    body.add_rotation_dof(name="Pitch", axis=Axis(vector=(0.0, 1.0, 0.0), point=(0.0, 0.0, 0.0)))
    return body


# --------------------------------------------------------------------------
# Frequencies
# --------------------------------------------------------------------------
def default_omegas_rad_s() -> np.ndarray:
    """Finite frequencies of the buoy databases (rad/s), sorted, unique.

    0.1..5 step 0.05, 5.1..8 step 0.1, 8.25..15 step 0.25, plus the three test
    frequencies exactly.
    """
    parts = [
        np.round(np.arange(0.10, 5.0 + 1e-9, 0.05), 6),
        np.round(np.arange(5.1, 8.0 + 1e-9, 0.1), 6),
        np.round(np.arange(8.25, 15.0 + 1e-9, 0.25), 6),
        np.array(TEST_OMEGAS_RAD_S),
    ]
    return np.unique(np.concatenate(parts))


def hulme_omegas_rad_s(csv_path: str, radius_m: float, g_m_s2: float) -> np.ndarray:
    """omega = sqrt(ka g / a) for every finite, non-zero ka of the Hulme table."""
    ka_values = set()
    with open(csv_path, newline="") as handle:
        rows = (line for line in handle if not line.startswith("#"))
        for row in csv.DictReader(rows):
            ka = float(row["ka"])
            if 0.0 < ka < math.inf:
                ka_values.add(ka)
    return np.unique(np.round(np.sqrt(np.array(sorted(ka_values)) * g_m_s2 / radius_m), 12))


# --------------------------------------------------------------------------
# Solving
# --------------------------------------------------------------------------
def _deep_water_limit_gf():
    """Delhommeau Green function evaluated in infinite depth whatever the problem's depth.

    Used only for omega = inf in finite depth: Capytaine 2.3.1's finite-depth
    Green function at infinite frequency (fitted exponential asymptote) gives
    heave added masses about 10 % below the infinite-depth value and below the
    FinGreen3D trend at 10-15 rad/s, whereas FinGreen3D and the infinite-depth
    function agree within 1 % at 10-15 rad/s for this buoy.  The rigid
    bottom's effect on A(inf) is therefore neglected (estimated < 1 %).
    """
    import capytaine as cpt

    class DeepWaterLimitGF(cpt.Delhommeau):
        def evaluate(self, mesh1, mesh2, free_surface=0.0, water_depth=math.inf, wavenumber=1.0,
                     *args, **kwargs):
            return super().evaluate(mesh1, mesh2, free_surface, math.inf, wavenumber, *args, **kwargs)

    return DeepWaterLimitGF()


def solve(body, omegas_rad_s, depth_m, rho, g, with_zero=False, with_infinite=True, log=print):
    """Solve radiation (all dofs) and diffraction (heading 0) problems.

    Finite depth uses Capytaine's FinGreen3D (eigenfunction expansion, HAMS)
    at finite frequencies and the infinite-depth Delhommeau function for
    omega = inf (see _deep_water_limit_gf); infinite depth uses the default
    Delhommeau Green function throughout.  Returns the list of
    Capytaine results.
    """
    import capytaine as cpt

    engine = cpt.HierarchicalToeplitzMatrixEngine()
    if math.isinf(depth_m):
        wave_solver = limit_solver = cpt.BEMSolver(engine=engine, green_function=cpt.Delhommeau())
    else:
        wave_solver = cpt.BEMSolver(engine=engine, green_function=cpt.FinGreen3D())
        limit_solver = cpt.BEMSolver(engine=engine, green_function=_deep_water_limit_gf())

    results = []
    special = ([0.0] if with_zero else []) + ([math.inf] if with_infinite else [])
    for omega in special:
        for dof in body.dofs:
            problem = cpt.RadiationProblem(body=body, radiating_dof=dof, omega=omega,
                                           water_depth=depth_m, rho=rho, g=g)
            results.append(limit_solver.solve(problem))
    t0 = time.time()
    for i, omega in enumerate(omegas_rad_s):
        problems = [cpt.RadiationProblem(body=body, radiating_dof=dof, omega=float(omega),
                                         water_depth=depth_m, rho=rho, g=g) for dof in body.dofs]
        problems.append(cpt.DiffractionProblem(body=body, wave_direction=0.0, omega=float(omega),
                                               water_depth=depth_m, rho=rho, g=g))
        results.extend(wave_solver.solve_all(problems, progress_bar=False))
        if (i + 1) % 20 == 0 or i + 1 == len(omegas_rad_s):
            log(f"  solved {i + 1}/{len(omegas_rad_s)} frequencies ({time.time() - t0:.1f} s)")
    return results


def assemble(results):
    """Capytaine dataset (radiation + excitation), without hydrostatics."""
    import capytaine as cpt

    return cpt.assemble_dataset(results, hydrostatics=False)


def write_netcdf(dataset, path: str) -> None:
    """Capytaine dataset to NetCDF with complex values split in real/imag."""
    import capytaine as cpt

    dataset = cpt.io.xarray.separate_complex_values(dataset)
    # pandas categorical coordinates (the dof names) are not NetCDF types
    plain = {name: (dataset[name].dims, np.asarray(dataset[name].values).astype(str))
             for name in dataset.coords
             if not np.issubdtype(np.asarray(dataset[name].values).dtype, np.number)}
    dataset.assign_coords(plain).to_netcdf(path)


# --------------------------------------------------------------------------
# Sanity checks of the conventions
# --------------------------------------------------------------------------
def check_conventions(dataset, geometry: CapGeometry, rho: float, g: float, log=print) -> None:
    """Check low-frequency excitation limits and basic properties; raise on failure."""
    finite = sorted(float(w) for w in dataset.omega.values if 0.0 < w < math.inf)
    if len(set(finite)) != len(finite):
        raise RuntimeError("duplicate frequencies")
    omega_low = finite[0]
    x3 = wamit_excitation(dataset, omega_low, "Heave", rho, g)
    x1 = wamit_excitation(dataset, omega_low, "Surge", rho, g)
    awp = geometry.waterplane_area_m2 / ULEN_M ** 2
    log(f"  check at omega={omega_low:g}: |X3bar|={abs(x3):.4f} (waterplane area {awp:.4f}), "
        f"phase X3={math.degrees(np.angle(x3)):.2f} deg, phase X1={math.degrees(np.angle(x1)):.2f} deg")
    if abs(abs(x3) / awp - 1.0) > 0.1 or abs(math.degrees(np.angle(x3))) > 10.0:
        raise RuntimeError("low-frequency heave excitation does not tend to rho g Awp with phase 0")
    if abs(math.degrees(np.angle(x1)) - 90.0) > 15.0:
        raise RuntimeError("low-frequency surge excitation phase is not +90 deg")
    b = dataset.radiation_damping.sel(omega=finite)
    for dof in DOF_WAMIT_INDEX:
        if float(b.sel(influenced_dof=dof, radiating_dof=dof).min()) < -1e-6 * float(
                abs(b.sel(influenced_dof=dof, radiating_dof=dof)).max()):
            raise RuntimeError(f"negative damping in {dof}")


# --------------------------------------------------------------------------
# CLI
# --------------------------------------------------------------------------
def positive_float(text: str) -> float:
    value = float(text)
    if not (value > 0.0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text!r}")
    return value


def depth_value(text: str) -> float:
    if text.strip().lower() in ("inf", "infinite", "infinity"):
        return math.inf
    return positive_float(text)


def omega_value(text: str) -> float:
    if text.strip().lower() in ("inf", "infinite", "infinity"):
        return math.inf
    value = float(text)
    if not value >= 0.0:
        raise argparse.ArgumentTypeError(f"omega must be >= 0, got {text!r}")
    return value


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--radius-m", type=positive_float, required=True, help="sphere radius a")
    size = parser.add_mutually_exclusive_group(required=True)
    size.add_argument("--mass-kg", type=positive_float, help="floating mass; draft from rho V = m")
    size.add_argument("--draft-m", type=positive_float, help="draft d (depth of the lowest point)")
    parser.add_argument("--depth-m", type=depth_value, required=True, help="water depth, number or 'inf'")
    parser.add_argument("--rho", type=positive_float, default=1000.0, help="water density, kg/m^3")
    parser.add_argument("--g", type=positive_float, default=9.81, help="gravity, m/s^2")
    parser.add_argument("--resolution", type=positive_float, default=0.04,
                        help="mesh fineness: target panel edge length in metres")
    parser.add_argument("--out", required=True, help="output directory (created if missing)")
    parser.add_argument("--name", help="file root; default cap_dX.XXXX from the draft")
    freq = parser.add_mutually_exclusive_group()
    freq.add_argument("--omegas", type=omega_value, nargs="+", metavar="OMEGA",
                      help="explicit finite frequencies (rad/s) instead of the default grid; "
                           "0 and inf are taken as the special limits")
    freq.add_argument("--hulme-csv", help="frequencies omega = sqrt(ka g / a) from a Hulme table")
    parser.add_argument("--zero-frequency", choices=("auto", "yes", "no"), default="auto",
                        help="solve omega = 0 (auto: only in infinite depth, where Capytaine supports it)")
    parser.add_argument("--no-infinite-frequency", action="store_true", help="skip omega = inf")
    args = parser.parse_args(argv)

    if args.mass_kg is not None:
        volume = args.mass_kg / args.rho
        if volume >= 4.0 / 3.0 * math.pi * args.radius_m ** 3:
            parser.error("the mass is too large: the sphere would sink")
        args.draft_m = draft_from_volume(args.radius_m, volume)
    if args.draft_m >= 2.0 * args.radius_m:
        parser.error("draft must be smaller than the sphere diameter")
    if math.isfinite(args.depth_m) and args.depth_m <= args.draft_m:
        parser.error("water depth must exceed the draft")
    if args.resolution > args.draft_m / 2.0:
        parser.error("--resolution (panel size) must be at most half the draft")
    if args.name is None:
        args.name = f"cap_d{args.draft_m:.4f}"
    if os.sep in args.name:
        parser.error("--name is a file root, not a path")
    return args


def main(argv=None) -> int:
    started = time.time()
    args = parse_args(argv)
    logging.getLogger("capytaine").setLevel(logging.ERROR)
    geometry = CapGeometry(args.radius_m, args.draft_m)

    special_zero = {"yes": True, "no": False, "auto": math.isinf(args.depth_m)}[args.zero_frequency]
    special_inf = not args.no_infinite_frequency
    if args.hulme_csv:
        omegas = hulme_omegas_rad_s(args.hulme_csv, args.radius_m, args.g)
    elif args.omegas:
        special_zero = special_zero or 0.0 in args.omegas
        omegas = np.unique([w for w in args.omegas if 0.0 < w < math.inf])
    else:
        omegas = default_omegas_rad_s()
    if math.isfinite(args.depth_m) and special_zero:
        print("warning: Capytaine 2.3.1 returns NaN at omega = 0 in finite depth; skipping it")
        special_zero = False

    body = build_body(geometry, args.resolution)
    n_body = body.mesh.nb_faces
    n_lid = body.lid_mesh.nb_faces
    print(f"{args.name}: a={args.radius_m} m, d={args.draft_m:.6f} m, depth={args.depth_m} m, "
          f"V={geometry.displaced_volume_m3:.6f} m^3, r_wl={geometry.waterplane_radius_m:.6f} m, "
          f"{n_body} hull + {n_lid} lid panels, {len(omegas)} finite frequencies", flush=True)

    results = solve(body, omegas, args.depth_m, args.rho, args.g,
                    with_zero=special_zero, with_infinite=special_inf,
                    log=lambda s: print(s, flush=True))
    dataset = assemble(results)
    check_conventions(dataset, geometry, args.rho, args.g)

    provenance = {
        "body_panels": int(n_body),
        "lid_panels": int(n_lid),
        "solver": "capytaine 2.3.1",
        "command": " ".join(shlex.quote(a) for a in ["python3"] + sys.argv),
    }
    os.makedirs(args.out, exist_ok=True)
    root = os.path.join(args.out, args.name)
    write_netcdf(dataset, root + ".nc")
    provenance["generated_s"] = round(time.time() - started, 1)
    _wamit.write_database(dataset, args.out, args.name, args.radius_m, args.draft_m,
                          hydrostatic_stiffness(geometry, args.rho, args.g), args.rho, args.g,
                          args.depth_m, provenance=provenance)
    print(f"wrote {root}.{{1,3,hst,nc,json}} in {provenance['generated_s']} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
