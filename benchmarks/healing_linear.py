"""Timing of the small-slope (linear) healing level, and its error where a closed form exists.

For the half-ellipsoid on an infinitely deep film the depth ratio is D = 1 − p arctan(1/p),
p = γt/(2μa0) (PHYSICS.md §3), and the error against it is printed. Finite films have no closed
form; their accuracy (2e-15 against an unsplit adaptive quadrature) is checked in
tests/healing/test_linear.py, and only their timing is measured here. H0/a0 = 10 is the paper's
Fig. 5a geometry (a0/b0 = 5/14, H0/b0 = 25/7), 6.4 the Fig. 9 pore on a 16 µm film.

The second table is what a user waits for: ``heal(..., level="linear")`` (two healing times,
the 200-point curve and the conversion to seconds) for pores from a0/b0 = 0.3 to 100 on a film
of H0 = 40 b0, i.e. H0/a0 from 133 down to 0.4.

Run: ``python benchmarks/healing_linear.py``. Target (issues 4 and 10): a curve within 10 ms at
every aspect.
"""

from __future__ import annotations

import math
import time

import numpy as np

from plgafit.healing import FlowLaw, PoreGeometry, TemperatureHistory, heal
from plgafit.healing.levels import small_slope as linear


def best(fn, repeat=20):
    """Best wall time of ``fn()`` over ``repeat`` calls, after one warm-up call."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> int:
    tau = np.linspace(0.01, 6.0, 200)
    exact = 1 - (tau / 2) * np.arctan(2 / tau)
    out = ["| H0/a0 | 200-point curve, ms | t50 and t85, ms | max abs(D − exact) |",
           "|---|---|---|---|"]
    for h in (math.inf, 25 / 7 * 14 / 5, 6.4, 1.0):
        d = linear.depth_ratio(tau, h)
        err = f"{float(np.max(np.abs(d - exact))):.2e}" if math.isinf(h) else "no closed form"
        t_curve = best(lambda h=h: linear.depth_ratio(tau, h))
        t_heal = best(lambda h=h: linear.healing_times([0.5, 0.85], h), repeat=5)
        out.append(f"| {h:.3g} | {1e3 * t_curve:.3f} | {1e3 * t_heal:.2f} | {err} |")
    law = FlowLaw.from_prefactor(gamma=31e-3, eta0=1.5e6 * 6.4e-32 / 3, Q=206e3)
    hold = TemperatureHistory.isothermal(323.15)
    out += ["", "| a0/b0 | H0/a0 | heal(level='linear'), ms |", "|---|---|---|"]
    slowest = 0.0
    for aspect in (0.3, 1.0, 5.0, 20.0, 100.0):
        pore = PoreGeometry(aspect * 1e-6, 1e-6, 40e-6)
        t = best(lambda pore=pore: heal(pore, law, hold, level="linear"), repeat=10)
        slowest = max(slowest, t)
        out.append(f"| {aspect:g} | {40 / aspect:.3g} | {1e3 * t:.2f} |")
    verdict = "met" if slowest <= 0.010 else "missed"
    out += ["", "| slowest curve at any aspect, ms | target ≤ 10 ms |", "|---|---|",
            f"| {1e3 * slowest:.2f} | {verdict} |"]
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
