"""Depth datum of the bounded healing levels (PHYSICS.md §5, issue 8 §2).

With a free-slip wall at S0 the liquid volume is conserved, so the far surface sinks by
V0/(π S0²) as the pore fills (and a capillary bump may first raise it). An unbounded film keeps
its far surface at H0. This script measures, for the Fig. 5a pore (a0/b0 = 5/14, H0/b0 = 25/7),
the 85 % healing time τ85 = ξ85/V0^(1/3) at S0 = 10, 20 and 40 a0 with the depth measured from

* ``wall``: the current free surface at the wall;
* ``initial``: the initial free surface z = H0,

by the nonlinear level (n = 16, rtol = 3e-4, the resolution of the master-curve table) and by
small-slope theory (exact Dini series; the unbounded Hankel solution as the S0 → ∞ limit).

    python benchmarks/healing_datum.py   ->  benchmarks/results/healing_datum.txt
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from plgafit.healing.levels import bounded, film
from plgafit.healing.levels import small_slope as linear

A0, B0, H0 = 5.0 / 14.0, 1.0, 25.0 / 7.0
WALLS = (10.0, 20.0, 40.0)
DATUMS = film.DATUMS
RES = film.Resolution(n=16, rtol=3e-4)


def main() -> None:
    V13 = (2.0 / 3.0 * math.pi * A0**2 * B0) ** (1.0 / 3.0)
    lines = [__doc__.strip().splitlines()[0], "",
             "Fig. 5a pore (a0/b0 = 5/14, H0/b0 = 25/7); tau85 = xi85 / V0^(1/3)", ""]
    lines.append("nonlinear level (n = 16, rtol = 3e-4)")
    lines.append(f"{'S0/a0':>6}  " + "  ".join(f"{d:>16}" for d in DATUMS) + "   time [s]")
    nl = {}
    for S in WALLS:
        row, t0 = [], time.perf_counter()
        for d in DATUMS:
            run = film.simulate(A0, B0, H0, S0=S * A0, fractions=(0.85,), resolution=RES,
                                datum=d)
            nl[S, d] = run.events[0] / V13
            row.append(f"{nl[S, d]:16.5f}")
        lines.append(f"{S:6g}  " + "  ".join(row) + f"   {time.perf_counter() - t0:8.1f}")
    lines.append("relative to S0 = 40 a0 (same datum):")
    for S in WALLS[:-1]:
        lines.append(f"{S:6g}  " + "  ".join(f"{100 * (nl[S, d] / nl[WALLS[-1], d] - 1):+15.3f}%"
                                             for d in DATUMS))
    H = H0 / A0
    free = linear.healing_times([0.85], H)[0] * A0 / V13
    lines += ["", f"small-slope theory (exact); unbounded film tau85 = {free:.5f}",
              f"{'S0/a0':>6}  " + "  ".join(f"{d:>16}" for d in DATUMS)]
    for S in WALLS:
        tau = [bounded.healing_times_bounded([0.85], H, S, datum=d)[0] * A0 / V13
               for d in DATUMS]
        lines.append(f"{S:6g}  " + "  ".join(f"{t:10.5f} ({100 * (t / free - 1):+.2f}%)"
                                             for t in tau))
    text = "\n".join(lines) + "\n"
    out = Path(__file__).parent / "results" / "healing_datum.txt"
    out.write_text(text, encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main()
