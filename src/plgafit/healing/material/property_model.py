"""What the annealed states say about themselves: monotone or not, and which gap decides.

The coupled prediction (PHYSICS.md §4) moves the film through its measured states as it loses
solvent. Two things about those states decide whether it can be trusted, and this module says
them in words for ``heal`` and the report (issue 21 §2-3):

* Whether μ rises with the solvent lost, as a plasticiser's loss should make it. Where a state
  of lower X is more viscous than one of higher X by more than their combined stderr
  (:func:`non_monotone`), the coupled time need not lie between the ``none`` and ``full``
  extremes, and :func:`outside_extremes` says so when it does not.
* Which gap between measured states the answer hangs on (:func:`gap_to_measure`): the law
  between two states (μ, ln μ or 1/μ linear in X) is not measured, and its effect on ξ is
  largest where the film gathers its reduced time in a wide gap between very different states.
  The anneal that would put a state there is the measurement that closes the gap most.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import CardError, ExtrapolationWarning
from plgafit.models.between_states import INTERPOLATION_EXPONENTS, ln_mu_between

__all__ = ["NON_MONOTONE_Z", "gap_to_measure", "history_temperatures", "non_monotone",
           "outside_extremes"]

#: How many combined stderrs a state of lower X must exceed one of higher X in ln μ by for the
#: states to be called non-monotone beyond their errors (a two-sided 95 % test of one pair)
NON_MONOTONE_Z = 2.0
#: Points of the history at which the states are compared (and the gap's weight is summed)
_POINTS = 400


def non_monotone(material, T) -> list[dict]:
    """The pairs of states whose μ falls with X beyond their stated errors at any of ``T`` (K).

    Parameters
    ----------
    material : AnnealedMaterial
        The card's states (as measured, whatever its ``monotone`` flag).
    T : array_like
        Temperatures (K) to compare them at.

    Returns
    -------
    list of dict or None
        Per violating pair, at its worst temperature: ``lower``/``higher`` (the labels of the
        state of lower and of higher X), ``temperature_C``, ``ratio`` (μ_lower/μ_higher), ``z``
        (ln of the ratio over the combined stderr) and ``words``. Empty when the states are
        monotone within their errors; None when a state states no uncertainties (nothing to
        test against).
    """
    T = np.atleast_1d(np.asarray(T, dtype=float))
    as_measured = material.with_law(monotone=False)
    ln_mu = as_measured.ln_mu_states(T)
    try:
        sd = material.sd(T)
    except CardError:
        return None
    out = []
    K = ln_mu.shape[0]
    for i in range(K):
        for j in range(i + 1, K):
            z = (ln_mu[i] - ln_mu[j]) / np.hypot(sd[i], sd[j])
            worst = int(np.argmax(z))
            if z[worst] > NON_MONOTONE_Z:
                ratio = math.exp(ln_mu[i, worst] - ln_mu[j, worst])
                Tc = T[worst] - ZERO_CELSIUS
                lo, hi = material.labels[i], material.labels[j]
                out.append({"lower": lo, "higher": hi, "temperature_C": round(float(Tc), 6),
                            "ratio": ratio, "z": float(z[worst]),
                            "words": f"{lo} (X = {material.X[i]:.3f}) is {ratio:.3g}x as "
                                     f"viscous as {hi} (X = {material.X[j]:.3f}) at "
                                     f"{Tc:.1f} °C, {z[worst]:.1f} combined stderr"})
    return out


def history_temperatures(history) -> np.ndarray:
    """The temperatures (K) of ``history`` to compare states at: its breakpoints and, along
    its ramps, a grid of 1 K."""
    T = np.asarray(history.temperatures, dtype=float)
    lo, hi = float(T.min()), float(T.max())
    return np.unique(np.r_[T, np.linspace(lo, hi, max(2, math.ceil(hi - lo) + 1))])


def outside_extremes(coupled, none, full, violations: list[dict]) -> str | None:
    """Why the coupled times lie outside the ``none``-``full`` range, if any does.

    Parameters
    ----------
    coupled, none, full : array_like
        The times (s) of each fraction in each mode.
    violations : list of dict
        :func:`non_monotone` of the states along the history.
    """
    coupled, none, full = (np.asarray(x, dtype=float) for x in (coupled, none, full))
    lo, hi = np.minimum(none, full), np.maximum(none, full)
    # 1e-6: the quadratures of the three times agree far closer (tests/healing/test_annealing)
    out = (coupled < lo * (1 - 1e-6)) | (coupled > hi * (1 + 1e-6))
    if not out.any():
        return None
    k = int(np.argmax(out))
    side = "longer" if coupled[k] > hi[k] else "shorter"
    why = ("μ is not monotone in the solvent lost: " + "; ".join(v["words"] for v in violations)
           if violations else "γ/μ is not monotone in X between the states (within their "
           "stated errors)")
    passes = ("more viscous than its last" if side == "longer" else
              "more fluid than its first")
    return (f"the coupled time {coupled[k]:.4g} s is {side} than both extremes (none "
            f"{none[k]:.4g} s, full {full[k]:.4g} s): {why}, so the film passes through states "
            f"{passes}; the extremes bound the coupled time only for states monotone in X "
            "(PHYSICS.md §4)")


def gap_to_measure(material, history, t_end: float) -> dict | None:
    """The gap between measured states whose unmeasured law decides the coupled time to
    ``t_end`` (s) most, and the anneal that would put a state in it.

    Along the card's own path X(t) to ``t_end``, each instant's weight is the spread of ln μ
    between the μ-linear and 1/μ-linear laws there times the reduced time dξ gathered then:
    the first-order change of ln t_f between those laws is that weight's sum over ξ_f. The gap
    with the largest share is named; the state that would close it is at the weighted median X
    inside it, made by an anneal at the temperature of the state above the gap for
    h = −ln(1 − X)/A(T_a).

    Returns
    -------
    dict or None
        ``between`` (the two states' labels), ``share`` (of the total weight), ``X``,
        ``hours`` and ``temperature_C`` of the anneal; None when no gap carries a weight
        (the film stays at one state).
    """
    t = np.geomspace(t_end * 1e-6, t_end, _POINTS)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        X = np.clip(material.kinetics.lost(history, t), material.X[0], material.X[-1])
        T = history.temperature(t)
        rate = np.exp(material.ln_rate(T, X))
        ln_mu = material.ln_mu_states(T)
    k, w = material.interval(X)
    cols = np.arange(t.size)
    lo, hi = ln_mu[k, cols], ln_mu[k + 1, cols]
    spread = np.abs(ln_mu_between(lo, hi, w, INTERPOLATION_EXPONENTS["mu"])
                    - ln_mu_between(lo, hi, w, INTERPOLATION_EXPONENTS["inverse_mu"]))
    dxi = np.gradient(t) * rate
    weight = spread * dxi
    total = float(weight.sum())
    if not total > 0:
        return None
    per_gap = np.bincount(k, weights=weight, minlength=len(material.X) - 1)
    g = int(np.argmax(per_gap))
    inside = k == g
    order = np.argsort(X[inside])
    cum = np.cumsum(weight[inside][order])
    X_star = float(X[inside][order][np.searchsorted(cum, 0.5 * cum[-1])])
    T_a = material.anneal_T[g + 1]
    hours = float(-math.log1p(-X_star) / float(material.kinetics.rate(T_a)) / 3600.0)
    return {"between": [material.labels[g], material.labels[g + 1]],
            "share": float(per_gap[g] / total), "X": X_star, "hours": hours,
            "temperature_C": round(T_a - ZERO_CELSIUS, 6)}
