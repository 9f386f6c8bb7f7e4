"""Sealed fraction of a pore population: 100,000 pores at 30 temperatures.

A batch mixing the three levels a population uses: 80,000 surface pores of the Fig. 9 kind
(log-normal a0, median 2.5 µm, GSD 1.4; a0/b0 median 0.7, GSD 1.2, in a 25 µm film: the
master-curve table), 10,000 shallow, wide pores (a0/b0 ≈ 25: the small-slope level) and 10,000
internal voids (Eq. 7), with the card of data/plga-dry. Each phase is timed alone (best of
``--repeat``): making the population, each pore's level and reduced time ξ (once), and the
healing times and sealed-fraction curves at 30 temperatures.

Target (issue 12 §1): the whole in under 2 s on this machine.

Run: ``python benchmarks/population.py [--quick]``.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np

from _timing import best_of
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import PlgafitWarning
from plgafit.healing import FlowLaw, TemperatureHistory
from plgafit.healing.process.population import LEVEL_NAMES, PorePopulation, reduced_times
from plgafit.pipeline import characterize

ROOT = Path(__file__).resolve().parents[1]


def _batch(n: int) -> PorePopulation:
    film = PorePopulation.lognormal(2.5e-6, 1.4, aspect=0.7, aspect_gsd=1.2, H0=25e-6,
                                    n=8 * n // 10, seed=1)
    rng = np.random.default_rng(2)
    k = n // 10
    wide_a = 40e-6 * np.exp(0.2 * rng.standard_normal(k))
    void_a = 1e-6 * np.exp(0.3 * rng.standard_normal(k))
    a0 = np.r_[film.a0, wide_a, void_a]
    b0 = np.r_[film.b0, wide_a / 25.0, void_a]
    H0 = np.r_[film.H0, np.full(k, 400e-6), 2 * void_a]
    void = np.r_[np.zeros(film.n + k, bool), np.ones(k, bool)]
    return PorePopulation(a0, b0, H0, np.ones(a0.size), void, np.zeros(a0.size, bool))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    repeat = 2 if args.quick else args.repeat
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        law = FlowLaw.from_card(characterize([ROOT / "data" / "plga-dry"])[0])
    n = 100_000
    temps = ZERO_CELSIUS + np.linspace(40.0, 70.0, 30)
    times = np.geomspace(60.0, 1e7, 200)
    t_make, pop = best_of(lambda: _batch(n), repeat)
    # the first call also builds the small-slope level's spline of τ against H/a0 (33 roots)
    t_cold, _ = best_of(lambda: reduced_times(pop), 1)
    t_xi, rt = best_of(lambda: reduced_times(pop), repeat)

    def curves():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlgafitWarning)  # 70 °C is past the fitted laws
            out = []
            for T in temps:
                res = rt.along(law, TemperatureHistory.isothermal(T))
                out.append((res.sealed(times), res.sealed(times, by="volume"),
                            res.time_to_seal([0.5, 0.9, 0.95])))
        return out

    t_T, _ = best_of(curves, repeat)
    counts = np.bincount(rt.level, minlength=4)
    total = t_make + t_cold + t_T
    print("| phase | wall time, ms |")
    print("|---|---|")
    print(f"| make the population ({n:,} pores) | {1e3 * t_make:.0f} |")
    print(f"| each pore's level and ξ85, once: first call | {1e3 * t_cold:.0f} |")
    print(f"| the same, again (the small-slope spline cached) | {1e3 * t_xi:.0f} |")
    print(f"| 30 temperatures: times, sealed fraction by number and volume at 200 times, "
          f"3 quantiles | {1e3 * t_T:.0f} |")
    print(f"| **all, with the first call** | **{1e3 * total:.0f}** |")
    print("\nPores per level: " + ", ".join(f"{name} {c:,}" for name, c in
                                            zip(LEVEL_NAMES, counts, strict=True))
          + f". Target: under 2 s: {total:.2f} s, {'met' if total < 2 else 'missed'}. "
          "The first call's time goes into the small-slope level's 33 root searches; after "
          "it, into the table's tricubic lookups (one per pore). Per temperature a pore's "
          "time is ξ over one rate, and the pores are sorted once, by ξ, for every "
          "temperature.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
