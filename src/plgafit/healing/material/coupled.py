"""The coupled reduced time along the solvent state: one integrator for one material or many.

Along a history T(t) the film loses solvent, X(t) = 1 − exp(−∫A dt) (Eq. 14), and γ and
μ(T) follow X between the material's states: γ linear in X, μ^p linear in X with each row's
own exponent p (ln μ linear for p = 0; :func:`plgafit.models.between_states.ln_mu_between`). The
reduced time is ξ(t) = ∫ γ(X)/μ(T, X) dt (PHYSICS.md §3), and a healing fraction is reached
when ξ(t) is its ξ_f. :func:`times` finds those times for many materials at once, one per row:
the card's own values (:meth:`plgafit.healing.material.annealing.AnnealedMaterial.time_at`, one
row) or the Monte Carlo draws of its uncertainties
(:meth:`plgafit.healing.uncertainty.inputs.CoupledUncertainty.times`).

The time axis is cut into pieces (:func:`pieces`): geometric from 1e-3 s, cut at the history's
breakpoints, every :data:`PIECE_K` of a ramp, and at the given kinks (for one material, the
times its X passes each state, where the interpolation in X turns). In each piece ξ is an
8-point Gauss-Legendre sum, ∫A dt is exact for A exponential in t, and a target is bracketed
by its piece, started with ln(γ/μ) linear in t there and refined by Newton steps.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from plgafit.models.between_states import ln_mu_between
from plgafit.models.solvent import fraction_lost

__all__ = ["GL8", "PIECE_K", "RATIO_DRAWS", "RATIO_ONE", "T_MAX", "Rows", "pieces", "times"]

#: Widest temperature step (K) of one piece of a ramp: γ/μ changes by e^(Q/RT² · 0.25 K) ≈ 1.06
#: at most across it, so ξ interpolated linearly in time inside a piece is off by under 1 % of
#: that piece's own share.
PIECE_K = 0.25
#: The 8-point Gauss-Legendre rule of every piece (nodes on [-1, 1], weights).
GL8 = np.polynomial.legendre.leggauss(8)
#: Longest healing time followed, s (about 300 years).
T_MAX = 1e10
#: Geometric ratio of the pieces for many rows, whose kinks differ from row to row and fall
#: inside pieces: γ/μ and X are smooth over a factor 1.25 in time, which 8 points integrate to
#: ~1e-6 away from a kink (measured in tests/healing/test_annealing.py).
RATIO_DRAWS = 1.25
#: Geometric ratio of the pieces for one material, cut at its own kinks: smooth pieces at most
#: 5 % wide, integrated to far below 1e-9 (against adaptive quadrature in the same test).
RATIO_ONE = 1.05
#: Time pieces evaluated at once.
_PIECES_AT_ONCE = 16
#: Newton steps that refine each time inside its piece (from a start within ~1e-3).
_NEWTON_STEPS = 3
#: Most numbers one block of rows holds in its arrays.
_BLOCK_NUMBERS = 4e6


class Rows(Protocol):
    """Materials along X, one per row: their states' X_k and γ_k (rows, states), in order of X,
    the exponent p (rows, 1) of each row's law between the states, ln A(T) of the solvent
    escape rate, and ln μ_k(T) of every state."""

    Xk: np.ndarray
    gam: np.ndarray
    exponent: np.ndarray

    def ln_A(self, T) -> np.ndarray:
        """ln A, A in 1/s: at shared temperatures (u,) shape (rows, u); at each row's own
        (rows, m), shape (rows, m)."""

    def ln_mu(self, T) -> np.ndarray:
        """ln μ_k, μ in Pa s, in X order: (rows, states, u) at shared (u,), (rows, states, m) at
        each row's own (rows, m)."""

    def subset(self, rows) -> Rows:
        """The same materials for ``rows`` (an index or a slice) only."""

    # optional: ``exposure(history, t)``, ∫A dt from 0 to each time t (P,) as (rows, P), exact;
    # without it ∫A dt is summed piece by piece with A exponential in t inside each


def pieces(history, ratio: float = RATIO_DRAWS, kinks=()) -> tuple[np.ndarray, np.ndarray]:
    """Starts and ends (s) of the pieces up to :data:`T_MAX`: geometric with ``ratio`` from
    1e-3 s, cut at the history's breakpoints, every :data:`PIECE_K` of a ramp, and ``kinks``."""
    t = np.asarray(history.times, dtype=float)
    T = np.asarray(history.temperatures, dtype=float)
    n = math.ceil(math.log(T_MAX / 1e-3) / math.log(ratio))
    cuts = [np.r_[0.0, 1e-3 * ratio ** np.arange(n + 1)], t,
            np.asarray([k for k in kinks if 0.0 < k < T_MAX], dtype=float)]
    for a, b, Ta, Tb in zip(t[:-1], t[1:], T[:-1], T[1:], strict=True):
        if b > a and Tb != Ta:
            cuts.append(np.linspace(a, b, max(2, math.ceil(abs(Tb - Ta) / PIECE_K) + 1)))
    edges = np.unique(np.concatenate(cuts))
    return edges[:-1], edges[1:]


def times(rows: Rows, xi, history, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Each row's time (s) to each reduced time ``xi`` (m) along ``history``, shape (rows,
    targets), over the pieces ``a``-``b`` (:func:`pieces`); inf where a row does not reach a
    target by the last piece."""
    xi = np.atleast_1d(np.asarray(xi, dtype=float))
    d = rows.Xk.shape[0]
    out = np.empty((d, xi.size))
    size = max(1, int(_BLOCK_NUMBERS // (10 * _PIECES_AT_ONCE)))
    for i in range(0, d, size):
        out[i:i + size] = _block_times(rows.subset(slice(i, i + size)), xi, a, b, history)
    return out


def _interval(Xk: np.ndarray, gam: np.ndarray, X: np.ndarray):
    """The interval k of each X (d, m) between the row's states, its weight w there and γ
    interpolated linearly in X; beyond the last state X is held there."""
    Xc = np.clip(X, Xk[:, :1], Xk[:, -1:])
    k = np.zeros(X.shape, dtype=np.intp)
    for j in range(1, Xk.shape[1] - 1):
        k += Xc >= Xk[:, j:j + 1]
    # per interval: its start, 1/width, γ at its start and γ's rise, by flat index
    flat = k + (Xk.shape[1] - 1) * np.arange(X.shape[0])[:, None]
    width = np.diff(Xk, axis=1)
    # two states a draw puts at the same X (both anneals saturated): the later one holds
    inv = np.divide(1.0, width, out=np.zeros_like(width), where=width > 0)
    w = (Xc - np.take(Xk[:, :-1], flat)) * np.take(inv, flat)
    return k, w, np.take(gam[:, :-1], flat) + np.take(np.diff(gam, axis=1), flat) * w


def _solvent_partial(ln_A_a, ln_A, dt):
    """∫ A dt over dt from a, A exponential in t between ln A(a) and ln A (exact for a hold)."""
    dln = ln_A - ln_A_a
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.exp(ln_A_a) * np.where(np.abs(dln) > 1e-12, np.expm1(dln) / dln, 1.0) * dt


def _ln_rate_at(rows: Rows, t, t_a, S_a, history) -> np.ndarray:
    """ln(γ/μ) at each row's own times ``t`` (d, m), inside the piece starting at t_a (d,)
    where ∫A dt is S_a (d,)."""
    T = history.temperature(t)
    ln_A = rows.ln_A(T)
    ln_A_a = rows.ln_A(history.temperature(t_a)[:, None])
    X = fraction_lost(S_a[:, None] + _solvent_partial(ln_A_a, ln_A, t - t_a[:, None]))
    k, w, g = _interval(rows.Xk, rows.gam, X)
    ln_mu = rows.ln_mu(T)
    mu_lo = np.take_along_axis(ln_mu, k[:, None], axis=1)[:, 0]
    mu_hi = np.take_along_axis(ln_mu, k[:, None] + 1, axis=1)[:, 0]
    return np.log(g) - ln_mu_between(mu_lo, mu_hi, w, rows.exponent)


def _block_times(rows: Rows, xi, a_all, b_all, history) -> np.ndarray:
    d = rows.Xk.shape[0]
    gx, gw = GL8
    r = np.arange(d)
    out = np.full((d, xi.size), np.nan)
    S_end, cum_end = np.zeros(d), np.zeros(d)
    for c in range(0, a_all.size, _PIECES_AT_ONCE):
        a, b = a_all[c:c + _PIECES_AT_ONCE], b_all[c:c + _PIECES_AT_ONCE]
        P, half = a.size, 0.5 * (b - a)
        # per piece: its start, the 8 nodes and its end (the ends carry no weight)
        tp = np.concatenate([a[:, None], 0.5 * (a + b)[:, None] + half[:, None] * gx,
                             b[:, None]], axis=1)                                  # (P, 10)
        wp = np.concatenate([np.zeros((P, 1)), half[:, None] * gw, np.zeros((P, 1))], axis=1)
        T_u, inv = np.unique(history.temperature(tp), return_inverse=True)
        inv = inv.ravel()
        # ∫A dt to every point, piece by piece
        ln_A = rows.ln_A(T_u)[:, inv].reshape(d, P, -1)
        part = _solvent_partial(ln_A[:, :, :1], ln_A, tp - tp[:, :1])
        exposure = getattr(rows, "exposure", None)
        if exposure is not None:   # ∫A dt at each piece's start, exact for one material
            S0 = exposure(history, a)
        else:                      # summed piece by piece, for the draws
            S0 = S_end[:, None] + np.concatenate(
                [np.zeros((d, 1)), np.cumsum(part[:, :, -1], axis=1)[:, :-1]], axis=1)
        X = fraction_lost(S0[:, :, None] + part).reshape(d, -1)
        k, w, g = _interval(rows.Xk, rows.gam, X)
        ln_mu = rows.ln_mu(T_u)                                                   # (d, K, u)
        mu_lo, mu_hi = ln_mu[r[:, None], k, inv[None, :]], ln_mu[r[:, None], k + 1, inv]
        ln_r = (np.log(g) - ln_mu_between(mu_lo, mu_hi, w, rows.exponent)).reshape(d, P, -1)
        cum = cum_end[:, None] + np.cumsum(np.einsum("dpk,pk->dp", np.exp(ln_r), wp), axis=1)
        for j, x in enumerate(xi):
            sel = np.flatnonzero(np.isnan(out[:, j]) & (cum[:, -1] >= x))
            if sel.size:
                out[sel, j] = _solve_in_piece(rows.subset(sel), x, cum[sel], cum_end[sel],
                                              ln_r[sel], tp, S0[sel], history)
        S_end, cum_end = S0[:, -1] + part[:, -1, -1], cum[:, -1]
        if not np.isnan(out).any():
            return out
    # a row slower than T_MAX (a tail of Student t draws): its time is beyond every band
    return np.where(np.isnan(out), np.inf, out)


def _solve_in_piece(rows: Rows, x, cum, cum_before, ln_r, tp, S0, history):
    """The time each row's ξ reaches ``x`` inside the chunk of pieces where it does."""
    gx, gw = GL8
    r = np.arange(rows.Xk.shape[0])
    kp = np.argmax(cum >= x, axis=1)
    prev = np.where(kp > 0, cum[r, np.maximum(kp - 1, 0)], cum_before)
    t0, t1 = tp[kp, 0], tp[kp, -1]
    ln_ra, ln_rb = ln_r[r, kp, 0], ln_r[r, kp, -1]
    need = x - prev
    beta = (ln_rb - ln_ra) / (t1 - t0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s = t0 + np.where(np.abs(beta * (t1 - t0)) > 1e-9,
                          np.log1p(beta * need / np.exp(ln_ra)) / beta,
                          need / np.exp(ln_ra))
    s = np.clip(np.nan_to_num(s, nan=t1), t0, t1)
    for _ in range(_NEWTON_STEPS):
        # ξ over [t0, s] by 8-point Gauss-Legendre, and the rate at s
        h = 0.5 * (s - t0)
        nodes = np.concatenate([(t0 + h)[:, None] + h[:, None] * gx, s[:, None]], axis=1)
        lr = _ln_rate_at(rows, nodes, t0, S0[r, kp], history)
        F = h * (np.exp(lr[:, :-1]) @ gw) - need
        s = np.clip(s - F / np.exp(lr[:, -1]), t0, t1)
    return s
