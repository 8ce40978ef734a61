#!/usr/bin/env python3
"""Mesh-convergence check of the buoy databases at the three test frequencies.

For each mass, solves the spherical cap at the committed panel size and at a
finer one, at 2.244, 2.618 and 3.142 rad/s only, and prints a Markdown table of
A33, B33 and |X3| with their relative differences.  Exit status 1 if any
relative difference reaches the tolerance.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import generate  # noqa: E402  (same folder)


def heave_coefficients(mass_kg, radius_m, depth_m, rho, g, panel_size_m):
    """{omega: (A33 kg, B33 kg/s, |X3| N/m)} at the test frequencies, and the panel count."""
    draft_m = generate.draft_from_volume(radius_m, mass_kg / rho)
    body = generate.build_body(generate.CapGeometry(radius_m, draft_m), panel_size_m)
    results = generate.solve(body, generate.TEST_OMEGAS_RAD_S, depth_m, rho, g,
                             with_zero=False, with_infinite=False, log=lambda s: None)
    ds = generate.assemble(results)
    table = {}
    for omega in generate.TEST_OMEGAS_RAD_S:
        sel = ds.sel(omega=omega, radiating_dof="Heave", influenced_dof="Heave")
        x3 = complex(ds.excitation_force.sel(omega=omega, wave_direction=0.0, influenced_dof="Heave"))
        table[omega] = (float(sel.added_mass), float(sel.radiation_damping), abs(x3))
    return table, body.mesh.nb_faces + body.lid_mesh.nb_faces, draft_m


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--masses-kg", type=float, nargs="+", default=[78.0, 178.0, 278.0])
    parser.add_argument("--radius-m", type=float, default=0.6)
    parser.add_argument("--depth-m", type=generate.depth_value, default=1.2)
    parser.add_argument("--rho", type=float, default=1000.0)
    parser.add_argument("--g", type=float, default=9.81)
    parser.add_argument("--resolutions", type=float, nargs=2, default=[0.04, 0.028],
                        metavar=("COMMITTED", "FINER"), help="panel sizes (m)")
    parser.add_argument("--tolerance", type=float, default=0.02)
    args = parser.parse_args(argv)
    logging.getLogger("capytaine").setLevel(logging.ERROR)

    coarse_h, fine_h = args.resolutions
    print(f"| mass kg | draft m | omega rad/s | A33 h={coarse_h} | A33 h={fine_h} | rel | "
          f"B33 h={coarse_h} | B33 h={fine_h} | rel | abs X3 h={coarse_h} | abs X3 h={fine_h} | rel |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    worst = 0.0
    panels = []
    for mass_kg in args.masses_kg:
        t0 = time.time()
        coarse, n_coarse, draft_m = heave_coefficients(mass_kg, args.radius_m, args.depth_m,
                                                       args.rho, args.g, coarse_h)
        t1 = time.time()
        fine, n_fine, _ = heave_coefficients(mass_kg, args.radius_m, args.depth_m,
                                             args.rho, args.g, fine_h)
        panels.append((mass_kg, n_coarse, n_fine, t1 - t0, time.time() - t1))
        for omega in generate.TEST_OMEGAS_RAD_S:
            cells = []
            for k in range(3):
                c, f = coarse[omega][k], fine[omega][k]
                rel = (c - f) / f
                worst = max(worst, abs(rel))
                cells.append(f"{c:.2f} | {f:.2f} | {100 * rel:+.2f}%")
            print(f"| {mass_kg:g} | {draft_m:.4f} | {omega} | " + " | ".join(cells) + " |", flush=True)
    print()
    for mass_kg, n_coarse, n_fine, t_coarse, t_fine in panels:
        print(f"mass {mass_kg:g} kg: {n_coarse} panels (hull+lid) at h={coarse_h} m ({t_coarse:.1f} s), "
              f"{n_fine} at h={fine_h} m ({t_fine:.1f} s) for 3 frequencies")
    print(f"largest relative difference: {100 * worst:.2f}% (tolerance {100 * args.tolerance:.1f}%)")
    return 0 if worst < args.tolerance else 1


if __name__ == "__main__":
    sys.exit(main())
