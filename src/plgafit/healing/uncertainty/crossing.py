"""Where the two extremes of Fig. 10 cross, with the uncertainty of the crossing.

The paper bounds an annealed film's healing by two extremes: the film as made (``none``) and
its last annealed state (``full``). At a constant temperature each time is ξ_f μ(T)/γ
(PHYSICS.md §3), so whether and where the two cross is a property of the two materials alone:
the temperatures where ln μ_none − ln γ_none = ln μ_full − ln γ_full. Each Monte Carlo draw of
the two cards' independent uncertainties (:class:`MaterialUncertainty`, measured on films of
their own) gives its own crossing, or none inside the range asked; the result is the share of
draws that cross and the median and 95 % interval of where they do.
"""

from __future__ import annotations

import numpy as np

from plgafit.card.reader import read
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import UsageError
from plgafit.healing.uncertainty.inputs import material_uncertainty

__all__ = ["crossing_words", "extremes_crossing"]


def extremes_crossing(card: dict, T, *, n: int = 10_000, seed: int | None = 0) -> dict:
    """The temperature at which the ``none`` and ``full`` healing times are equal.

    Parameters
    ----------
    card
        A card with annealed states; ``full`` is its state of the highest solvent state X.
    T : array_like
        Temperatures (K) searched, in increasing order (a grid; the crossing is interpolated
        linearly in T between its points, which for laws smooth over 1 K is exact to far
        below the crossing's own uncertainty).
    n, seed
        Monte Carlo draws of both materials.

    Returns
    -------
    dict
        ``card_C`` (the card's own crossing, °C, or None), ``share`` (of the draws that cross
        inside the grid), ``median_C`` and ``interval_95_C`` (of those that do; None when under
        1 % do), ``range_C`` and ``draws``.
    """
    T = np.asarray(T, dtype=float)
    if T.ndim != 1 or T.size < 2 or np.any(np.diff(T) <= 0):
        raise UsageError("the crossing is searched on at least two increasing temperatures")
    view = read(card)
    states = view.states()
    if not states:
        raise UsageError("the card holds no annealed states (plgafit card --annealed)")
    from plgafit.healing.material.annealing import AnnealedMaterial

    # the full mode's state: the highest solvent state X, as annealing_mode orders them
    last_label = AnnealedMaterial.from_card(card).labels[-1]
    last = next(s for s in states if s.label == last_label)
    a, b = material_uncertainty(view), material_uncertainty(last.card)
    rng = np.random.default_rng(seed)
    da, db = a.draws(n, rng), b.draws(n, rng)
    keep = a.physical(da) & b.physical(db)
    diff = a.ln_t_shift(da[keep], T) - b.ln_t_shift(db[keep], T)            # (draws, T)
    own = _first_root(a.ln_t_shift(a.mean, T) - b.ln_t_shift(b.mean, T), T)
    roots = _first_root(diff, T)
    found = roots[np.isfinite(roots)]
    out = {"card_C": None if not np.isfinite(own) else float(own - ZERO_CELSIUS),
           "share": float(found.size / roots.size), "median_C": None, "interval_95_C": None,
           "range_C": [float(T[0] - ZERO_CELSIUS), float(T[-1] - ZERO_CELSIUS)],
           "draws": int(roots.size)}
    if found.size >= 0.01 * roots.size:
        lo, med, hi = np.percentile(found, [2.5, 50.0, 97.5]) - ZERO_CELSIUS
        out["median_C"], out["interval_95_C"] = float(med), [float(lo), float(hi)]
    return out


def _first_root(diff: np.ndarray, T: np.ndarray) -> np.ndarray:
    """The lowest T where each row of ``diff`` changes sign, linearly interpolated; NaN where
    it keeps one sign."""
    d = np.atleast_2d(diff)
    change = np.signbit(d[:, :-1]) != np.signbit(d[:, 1:])
    has = change.any(axis=1)
    k = np.argmax(change, axis=1)
    r = np.arange(d.shape[0])
    d0, d1 = d[r, k], d[r, k + 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        root = T[k] + (T[k + 1] - T[k]) * d0 / (d0 - d1)
    out = np.where(has, root, np.nan)
    return out if np.ndim(diff) > 1 else out[0]


def crossing_words(crossing: dict) -> str:
    """One sentence of :func:`extremes_crossing`'s result, for the report and the notebook."""
    lo, hi = crossing["range_C"]
    share = f"{100 * crossing['share']:.2g} % of {crossing['draws']} draws"
    if crossing["interval_95_C"] is None:
        own = ("" if crossing["card_C"] is None else
               f"; the card's own values cross at {crossing['card_C']:.1f} °C")
        return (f"The unannealed and fully annealed times do not cross between {lo:g} and "
                f"{hi:g} °C (they do in {share}{own}).")
    a, b = crossing["interval_95_C"]
    own = "none" if crossing["card_C"] is None else f"{crossing['card_C']:.1f} °C"
    return (f"The unannealed and fully annealed times cross at {crossing['median_C']:.1f} °C "
            f"(95 %: {a:.1f}-{b:.1f} °C; card values {own}) in {share} between {lo:g} and "
            f"{hi:g} °C.")
