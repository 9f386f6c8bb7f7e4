"""Generate the master curves of the ``table`` healing level (src/plgafit/healing/data).

Runs the nonlinear level (:func:`plgafit.healing.film.simulate`) for every a0/b0 and H0/b0 of
the grid below, inside the paper's free-slip wall at S0 = 10 a0, and stores τ = ξ/V0^(1/3) at
the healing fractions of ``FRACTIONS``, with the depth measured from the initial free
surface (the default datum of :func:`plgafit.healing.film.simulate`). It then runs fresh
nonlinear cases at the centres of every other cell in a0/b0 and every cell in H0/b0, and
stores the worst relative difference between the interpolated and the fresh τ as the table's
stated error. Two worker processes (this machine has 2 cores).

Usage: python scripts/make_healing_table.py [--quick]   (--quick: a 3 x 3 grid, for testing)
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from plgafit.atomic import write_text_atomic
from plgafit.healing import film

log = logging.getLogger("make_healing_table")

ASPECT = [0.35, 0.5, 0.7, 1.0, 1.5, 2.2, 3.3, 5.0, 7.5, 10.0]
THICKNESS = [1.5, 2.2, 3.5, 6.0, 9.0, 14.0, 20.0]
FRACTIONS = [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7,
             0.75, 0.8, 0.85, 0.9, 0.95, 0.97, 0.99]
RESOLUTION = film.Resolution(n=16, rtol=3e-4)
OUT = Path(__file__).resolve().parents[1] / "src/plgafit/healing/data/master_curves.json"


def run(case):
    """τ at FRACTIONS for one (a0/b0, H0/b0), None where the run stopped before them."""
    aspect, thickness = case
    t0 = time.perf_counter()
    res = film.simulate(aspect, 1.0, thickness, fractions=FRACTIONS, resolution=RESOLUTION,
                        partial=True)
    v13 = (2.0 / 3.0 * np.pi * aspect**2) ** (1.0 / 3.0)
    tau = [None if not np.isfinite(x) else float(x / v13) for x in res.events]
    return aspect, thickness, tau, res.stopped, time.perf_counter() - t0


def main() -> None:
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    aspect = [0.5, 1.0, 2.0] if args.quick else ASPECT
    thickness = [2.0, 5.0, 12.0] if args.quick else THICKNESS
    cases = [(a, h) for a in aspect for h in thickness]
    tau = {}
    stopped = {}
    with ProcessPoolExecutor(max_workers=2) as pool:
        for a, h, t, why, sec in pool.map(run, cases, chunksize=1):
            tau[a, h] = t
            if why:
                stopped[f"{a:g},{h:g}"] = why
            log.info("a0/b0 = %-5g H0/b0 = %-5g tau85 = %s  (%.1f s)%s", a, h,
                     t[FRACTIONS.index(0.85)], sec, f"  stopped: {why[:60]}" if why else "")
    data = {
        "schema": "plgafit.master-curves/1",
        "generator": "scripts/make_healing_table.py",
        "resolution": {"n": RESOLUTION.n, "rtol": RESOLUTION.rtol},
        "S0_over_a0": 10.0,
        "fillet": 0.03,
        "datum": "initial",
        "datum_text": "depth on the axis from the initial free surface z = H0",
        "aspect": aspect, "thickness": thickness, "fractions": FRACTIONS,
        "tau": [[tau[a, h] for h in thickness] for a in aspect],
        "stopped": stopped,
    }
    # the stated error: fresh runs at cell centres against the interpolant
    from plgafit.healing.table import MasterCurves

    data["interpolation_error"] = 0.0
    table = MasterCurves(data)
    la, lh = np.log(aspect), np.log(thickness)
    centres = [(float(np.exp(0.5 * (la[i] + la[i + 1]))), float(np.exp(0.5 * (lh[j] + lh[j + 1]))))
               for i in range(0, len(aspect) - 1, 2) for j in range(len(thickness) - 1)]
    checks = []
    with ProcessPoolExecutor(max_workers=2) as pool:
        for a, h, t, _, _ in pool.map(run, centres):
            for f, fresh in zip(FRACTIONS, t, strict=True):
                if fresh is None or f not in (0.15, 0.5, 0.85, 0.95):
                    continue
                if not table.covers(a, h, f):
                    continue
                err = float(table.tau_at(a, h, f) / fresh - 1.0)
                checks.append({"aspect": a, "thickness": h, "fraction": f, "rel_error": err})
    worst = max((abs(c["rel_error"]) for c in checks), default=float("nan"))
    # the stated error: the worst off-grid interpolation error plus the resolution's own
    # error (at n = 16, rtol = 3e-4: 3.5e-4 for the Fig. 5a pore, 6.3e-4 at a0/b0 = 1 and
    # 1.6e-3 at a0/b0 = 20, so about 1e-3 up to a0/b0 = 10; benchmarks/healing_work_precision.py)
    data["interpolation_error"] = float(worst + 1e-3)
    data["checks"] = checks
    log.info("worst off-grid interpolation error %.3g over %d checks", worst, len(checks))
    OUT.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(OUT, json.dumps(data, indent=1) + "\n")
    log.info("wrote %s", OUT)


if __name__ == "__main__":
    main()
