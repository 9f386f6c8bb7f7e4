"""The viscosity of a film between its measured solvent states, as equations (PHYSICS.md §4).

An annealed film is measured at a few solvent states X_k (the fraction of the escapable solvent
an anneal removed, Eq. 14); between them the viscosity is a law the data do not fix. The laws
here are the power means of the neighbouring states, μ^p linear in X:

    μ(X)^p = (1 − w) μ_k^p + w μ_(k+1)^p,   w = (X − X_k)/(X_(k+1) − X_k),

with p = 0 read as its limit, ln μ linear in X (the default), p = 1 μ linear and p = −1 1/μ
(the fluidity) linear: :data:`INTERPOLATION_EXPONENTS`. Every p in [−1, 1] passes through the
states and lies between the two neighbours, so the family is the interpolation's model-form
uncertainty (issue 21 §3).

Solvent plasticises, so a film that has lost more of it should be at least as viscous. Where
measured states contradict that, :func:`monotone_states` gives the weighted least-squares fit
that is non-decreasing in X (isotonic regression, each state weighted by 1/σ² of its ln μ):
the property model that does not take a non-monotone table literally.
"""

from __future__ import annotations

import numpy as np

__all__ = ["INTERPOLATION_EXPONENTS", "MONOTONE_SD_FLOOR", "ln_mu_between", "monotone_states"]

#: The exponent p of each named law: μ^p linear in X, p = 0 meaning ln μ linear.
INTERPOLATION_EXPONENTS = {"ln_mu": 0.0, "mu": 1.0, "inverse_mu": -1.0}
#: Smallest σ of a state's ln μ that weights the monotone fit (a state stated without any
#: uncertainty would otherwise carry an infinite weight)
MONOTONE_SD_FLOOR = 1e-6
#: |p| below which the power mean is its p → 0 limit, ln μ linear in X (the first neglected
#: term is p (Δ ln μ)² w (1 − w)/2, under 1e-6 for |Δ ln μ| < 10)
_P_SMALL = 1e-8


def ln_mu_between(ln_lo, ln_hi, w, p=0.0):
    """ln μ at weight ``w`` between two states, with μ^p linear in X (the power mean).

    Parameters
    ----------
    ln_lo, ln_hi : array_like
        ln μ (any unit) of the states below and above, broadcast together.
    w : array_like
        Position between them, 0 at the lower state and 1 at the upper, in [0, 1].
    p : float or array_like
        The law's exponent (:data:`INTERPOLATION_EXPONENTS`), broadcast against the others.

    Returns
    -------
    ndarray
        ln μ = ln_lo + ln(1 + w (e^(p Δ) − 1))/p with Δ = ln_hi − ln_lo, evaluated as a
        log-sum-exp so that no Δ overflows; ln_lo + w Δ where |p| < 1e-8.
    """
    p = np.asarray(p, dtype=float)
    if np.all(np.abs(p) < _P_SMALL):    # ln mu linear throughout: no log-sum-exp to form
        return np.asarray(ln_lo + (np.asarray(ln_hi) - ln_lo) * np.asarray(w), dtype=float) \
            + np.zeros(p.shape)
    ln_lo, ln_hi, w, p = np.broadcast_arrays(*(np.asarray(x, dtype=float)
                                               for x in (ln_lo, ln_hi, w, p)))
    delta = ln_hi - ln_lo
    small = np.abs(p) < _P_SMALL
    q = np.where(small, 1.0, p)
    with np.errstate(divide="ignore"):
        mean = np.logaddexp(np.log1p(-w), np.log(w) + q * delta) / q
    return ln_lo + np.where(small, w * delta, mean)


def monotone_states(ln_mu, weight):
    """The weighted isotonic fit of the states' ln μ: non-decreasing along the states' axis.

    Parameters
    ----------
    ln_mu : array_like
        ln μ of each state in order of X along axis −2, (..., K, u): K states at u points.
    weight : array_like
        Each state's weight 1/σ² of its ln μ, broadcast against ``ln_mu``.

    Returns
    -------
    ndarray
        The fit, shape of ``ln_mu``: at state k, max over i ≤ k of min over j ≥ k of the
        weighted mean of states i..j (the min-max formula of isotonic regression). States that
        are already in order are returned as they are; a violating run is pooled into its
        weighted mean.
    """
    y = np.asarray(ln_mu, dtype=float)
    wt = np.broadcast_to(np.asarray(weight, dtype=float), y.shape)
    K = y.shape[-2]
    # cumulative weighted sums along the states: mean(i..j) = (S[j+1] − S[i])/(W[j+1] − W[i])
    zero = np.zeros((*y.shape[:-2], 1, y.shape[-1]))
    S = np.concatenate([zero, np.cumsum(wt * y, axis=-2)], axis=-2)
    W = np.concatenate([zero, np.cumsum(wt, axis=-2)], axis=-2)
    out = np.empty_like(y)
    for k in range(K):
        best = None
        for i in range(k + 1):
            means = [(S[..., j + 1, :] - S[..., i, :]) / (W[..., j + 1, :] - W[..., i, :])
                     for j in range(k, K)]
            low = np.min(np.stack(means), axis=0)
            best = low if best is None else np.maximum(best, low)
        out[..., k, :] = best
    return out
