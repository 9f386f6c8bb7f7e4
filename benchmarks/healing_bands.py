"""Uncertainty bands on healing times: Monte Carlo against first-order propagation, time and error.

The card of the shipped example (data/plga-dry) with its stated uncertainties, healing times
at 40-70 °C in steps of 5 °C (7 temperatures). For Monte Carlo the reference is a run of
10^6 draws; for each smaller number of draws the table gives the wall time (best of 5) and the
error of the 95 % band's upper edge against that reference. First-order propagation is timed
beside it, with its own difference from the reference (a model difference, not a sampling
error: it uses Welch-Satterthwaite dof where Monte Carlo draws each input's own t).

Targets (issue 11 §3): 10,000 draws per temperature well under a second.

Run: ``python benchmarks/healing_bands.py [--quick]``.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import PlgafitWarning
from plgafit.healing.bands import healing_time_bands
from plgafit.pipeline import characterize

ROOT = Path(__file__).resolve().parents[1]
T = ZERO_CELSIUS + np.arange(40.0, 71.0, 5.0)


def _best(fn, repeat: int = 5) -> tuple[float, dict]:
    """Best wall time of ``fn()`` over ``repeat`` runs, and its (last) result."""
    best, out = float("inf"), {}
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        card = characterize([ROOT / "data" / "plga-dry"])[0]
    n_ref = 200_000 if args.quick else 1_000_000
    ref = np.array(healing_time_bands(card, [1.0], T, n=n_ref, seed=99)["high_s"]["95"])[:, 0]
    rows = ["| method | draws | wall time, ms (7 temperatures) | "
            "max error of the 95 % upper edge |", "|---|---|---|---|"]
    for n in (1_000, 10_000, 100_000):
        s, out = _best(lambda n=n: healing_time_bands(card, [1.0], T, n=n, seed=1))
        err = np.max(np.abs(np.array(out["high_s"]["95"])[:, 0] / ref - 1.0))
        rows.append(f"| Monte Carlo | {n:,} | {1e3 * s:.2f} | {err:.2e} |")
    s, out = _best(lambda: healing_time_bands(card, [1.0], T, method="linear"))
    err = np.max(np.abs(np.array(out["high_s"]["95"])[:, 0] / ref - 1.0))
    rows.append(f"| first order (Welch-Satterthwaite) | - | {1e3 * s:.2f} | {err:.2e} |")
    t10k, _ = _best(lambda: healing_time_bands(card, [1.0], T, n=10_000, seed=1))
    rows += ["", f"Reference: Monte Carlo with {n_ref:,} draws. Target: 10,000 draws per "
             f"temperature well under 1 s: {1e3 * t10k:.1f} ms for 7 temperatures, "
             f"{'met' if t10k < 0.1 else 'missed'}."]
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
