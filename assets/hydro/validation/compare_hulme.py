#!/usr/bin/env python3
"""Compare the generated hemisphere database with Hulme (1982).

Reads the WAMIT ``.1`` file and the metadata of ``hemisphere_deep/hemisphere_a1``
(or the root given with ``--root``) and the Hulme table, and prints, for heave
and surge, mu = A / (rho 2/3 pi a^3) and lambda = B / (rho 2/3 pi a^3 omega)
with absolute and relative differences.  Exit status 1 if a row that is not
flagged in the table exceeds the tolerance.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
MODE_INDEX = {"heave": 3, "surge": 1}
# Rows known to be unreliable in the published transcription (see the CSV header).
DOUBTFUL_ROWS = {("surge", 0.7)}
# Relative errors of small damping values are meaningless; below this lambda the
# row is judged on its absolute difference instead.
SMALL_LAMBDA = 0.05
ABS_TOLERANCE = 0.003


def read_hulme(path: str) -> list:
    """Rows (mode, ka, mu, lambda) of the Hulme table; ka may be inf."""
    with open(path, newline="") as handle:
        rows = csv.DictReader(line for line in handle if not line.startswith("#"))
        return [(r["mode"], float(r["ka"]), float(r["mu"]), float(r["lambda"])) for r in rows]


def read_wamit_1(path: str) -> dict:
    """{(PER, i, j): (Abar, Bbar or None)} from a WAMIT .1 file."""
    table = {}
    with open(path) as handle:
        for line in handle:
            fields = line.split()
            if not fields:
                continue
            per, i, j = float(fields[0]), int(fields[1]), int(fields[2])
            a_bar = float(fields[3])
            b_bar = float(fields[4]) if len(fields) > 4 else None
            table[(per, i, j)] = (a_bar, b_bar)
    return table


def ka_of_period(period_s: float, radius_m: float, g: float) -> float:
    """ka = omega^2 a / g; PER = -1 is omega = 0, PER = 0 is omega = inf."""
    if period_s == -1.0:
        return 0.0
    if period_s == 0.0:
        return math.inf
    omega = 2.0 * math.pi / period_s
    return omega * omega * radius_m / g


def relative(value: float, reference: float) -> float:
    return math.nan if reference == 0.0 else (value - reference) / reference


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--root", default=os.path.join(HERE, "hemisphere_deep", "hemisphere_a1"),
                        help="path of the database without extension")
    parser.add_argument("--hulme-csv", default=os.path.join(HERE, "hulme1982_hemisphere.csv"))
    parser.add_argument("--tolerance", type=float, default=0.03, help="relative tolerance")
    args = parser.parse_args(argv)

    with open(args.root + ".json") as handle:
        meta = json.load(handle)
    if meta["ulen_m"] != 1.0:
        parser.error("this script assumes ULEN = 1 m")
    radius_m, g = meta["radius_m"], meta["gravity_m_s2"]
    volume_scale = 2.0 / 3.0 * math.pi * radius_m ** 3  # Abar is A / rho with ULEN = 1
    wamit = read_wamit_1(args.root + ".1")
    solved = {per: ka_of_period(per, radius_m, g) for (per, _i, _j) in wamit}

    print(f"{'mode':6} {'ka':>5} | {'mu Hulme':>9} {'mu BEM':>9} {'d mu':>8} {'rel':>7} | "
          f"{'lam Hulme':>9} {'lam BEM':>9} {'d lam':>8} {'rel':>7} | note")
    failures, worst = [], (0.0, None)
    for mode, ka, mu_ref, lam_ref in read_hulme(args.hulme_csv):
        per = next((p for p, k in solved.items()
                    if k == ka or (math.isfinite(k) and math.isfinite(ka) and abs(k - ka) <= 1e-6 * max(ka, 1.0))), None)
        if per is None:
            print(f"{mode:6} {ka:5g} | not solved")
            continue
        i = MODE_INDEX[mode]
        a_bar, b_bar = wamit[(per, i, i)]
        mu = a_bar / volume_scale
        lam = (b_bar / volume_scale) if b_bar is not None else 0.0
        rel_mu, rel_lam = relative(mu, mu_ref), relative(lam, lam_ref)
        notes = []
        ok_mu = abs(rel_mu) <= args.tolerance
        if lam_ref < SMALL_LAMBDA:
            ok_lam = abs(lam - lam_ref) <= ABS_TOLERANCE
            if b_bar is not None:
                notes.append("small lambda: judged on |d lam|")
        else:
            ok_lam = abs(rel_lam) <= args.tolerance
        if (mode, ka) in DOUBTFUL_ROWS:
            notes.append("doubtful reference row")
        elif not (ok_mu and ok_lam):
            failures.append((mode, ka))
            notes.append("OUTSIDE TOLERANCE")
        if (mode, ka) not in DOUBTFUL_ROWS:
            for rel, ref in ((rel_mu, mu_ref), (rel_lam if lam_ref >= SMALL_LAMBDA else 0.0, lam_ref)):
                if math.isfinite(rel) and abs(rel) > worst[0]:
                    worst = (abs(rel), (mode, ka))
        fmt = lambda x: "    -  " if not math.isfinite(x) else f"{100 * x:+6.2f}%"
        print(f"{mode:6} {ka:5g} | {mu_ref:9.4f} {mu:9.4f} {mu - mu_ref:+8.4f} {fmt(rel_mu)} | "
              f"{lam_ref:9.4f} {lam:9.4f} {lam - lam_ref:+8.4f} {fmt(rel_lam)} | {'; '.join(notes)}")
    print(f"worst relative difference (trusted rows, lambda >= {SMALL_LAMBDA}): "
          f"{100 * worst[0]:.2f}% at {worst[1]}")
    if failures:
        print("rows outside tolerance:", failures)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
