"""Uncertainty bands on healing times: Monte Carlo against first-order propagation, time and error.

The card of the shipped example (data/plga-dry) with its stated uncertainties, healing times
at 40-70 °C in steps of 5 °C (7 temperatures). For Monte Carlo the reference is a run of
10^6 draws; for each smaller number of draws the table gives the wall time (best of 5) and the
error of the 95 % band's upper edge against that reference. First-order propagation is timed
beside it, with its own difference from the reference (a model difference, not a sampling
error: it uses Welch-Satterthwaite dof where Monte Carlo draws each input's own t).

Targets (issue 11 §3): 10,000 draws per temperature well under a second.

The coupled mode (``--annealing coupled``, the card with data/plga-annealed's three states) is
timed beside it: there each draw is an integration along X(t), not a rescaling. Its error is
that of the card's own coupled time against the scalar solver
:meth:`~plgafit.healing.material.annealing.AnnealedMaterial.time_at` (kinks cut exactly). Each
row is given with the law between the states held at ln μ and drawn (``spread``, the default:
μ^p linear in X, p uniform in [−1, 1]), with the band and the law's share of its variance.

Run: ``python benchmarks/healing_bands.py [--quick]``.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np

from _timing import best_of
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import PlgafitWarning
from plgafit.healing import TemperatureHistory
from plgafit.healing.material.annealing import AnnealedMaterial
from plgafit.healing.uncertainty.bands import coupled_time_bands, healing_time_bands
from plgafit.healing.uncertainty.inputs import CoupledUncertainty
from plgafit.pipeline import Anneal, characterize

ROOT = Path(__file__).resolve().parents[1]
T = ZERO_CELSIUS + np.arange(40.0, 71.0, 5.0)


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
        s, out = best_of(lambda n=n: healing_time_bands(card, [1.0], T, n=n, seed=1))
        err = np.max(np.abs(np.array(out["high_s"]["95"])[:, 0] / ref - 1.0))
        rows.append(f"| Monte Carlo | {n:,} | {1e3 * s:.2f} | {err:.2e} |")
    s, out = best_of(lambda: healing_time_bands(card, [1.0], T, method="linear"))
    err = np.max(np.abs(np.array(out["high_s"]["95"])[:, 0] / ref - 1.0))
    rows.append(f"| first order (Welch-Satterthwaite) | - | {1e3 * s:.2f} | {err:.2e} |")
    t10k, _ = best_of(lambda: healing_time_bands(card, [1.0], T, n=10_000, seed=1))
    rows += ["", f"Reference: Monte Carlo with {n_ref:,} draws. Target: 10,000 draws per "
             f"temperature well under 1 s: {1e3 * t10k:.1f} ms for 7 temperatures, "
             f"{'met' if t10k < 0.1 else 'missed'}."]
    rows += ["", _coupled_table(args.quick)]
    print("\n".join(rows))
    return 0


def _coupled_table(quick: bool) -> str:
    """Wall time of the coupled bands at 40 and 65 °C, and the quadrature's error."""
    states = [Anneal(h, ZERO_CELSIUS + 65.0, (ROOT / "data" / "plga-annealed" / f"{h:g}h_65C",))
              for h in (0.5, 1, 2)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        card = characterize([ROOT / "data" / "plga-dry"], annealed=states)[0]
        model = CoupledUncertainty.from_card(card)
        material = AnnealedMaterial.from_card(card)
        xi = [7.66e-6]  # the Fig. 9 pore at 85 % (table level)
        rows = ["| coupled mode, T | law between states | draws | wall time, ms | error of the "
                "card's own time | 95 % band (s) | law's share of var ln t |",
                "|---|---|---|---|---|---|---|"]
        for T in (40.0, 65.0):
            h = TemperatureHistory.isothermal(ZERO_CELSIUS + T)
            err = abs(model.times(model.mean[None], xi, h)[0, 0] / material.time_at(h, xi)[0]
                      - 1.0)
            for n in (1_000,) if quick else (1_000, 10_000):
                for law in ("ln_mu", "spread"):
                    s, b = best_of(lambda n=n, h=h, law=law: coupled_time_bands(
                        card, xi, h, n=n, seed=1, between=law), repeat=2 if quick else 3)
                    share = b["interpolation"]["share_of_variance"]
                    rows.append(f"| {T:.0f} °C | {law} | {n:,} | {1e3 * s:.0f} | {err:.1e} | "
                                f"{b['low_s']['95'][0]:.4g}-{b['high_s']['95'][0]:.4g} | "
                                f"{'-' if share is None else format(share[0], '.2f')} |")
    return "\n".join(rows)


if __name__ == "__main__":
    raise SystemExit(main())
