"""Uncertainty bands on healing times: a card's correlated uncertainties through γ/μ(T).

At a constant temperature a healing time is t_f = ξ_f μ(T)/γ (PHYSICS.md §3, reduced time):
the geometry and the healing fraction fix ξ_f, and the material only rescales time. The band
of ln t_f at T is therefore the band of ln μ(T) − ln γ, whatever the healing level, and no
draw needs a new integration.

The uncertain inputs are the card's γ (``surface.gamma``), E_s and E_r, and the τ_m and τ_s
Arrhenius groups, each a correlated pair (ln τ(T_ref), Q) (PHYSICS.md §1). μ(T) is the shear
viscosity of Eq. 13, μ = (E_s τ_1 + E_r τ_m)/3 (PHYSICS.md §5), evaluated in log space by
:func:`plgafit.models.viscoelastic.ln_shear_viscosity`. The card stores each stderr scaled by
its coverage factor t(dof)/z (CARD.md); here the unscaled standard errors are used with the
dof, and the groups are independent of one another, as the card states them.

Two propagations, which agree on the band width to within 5 % when the relative
uncertainties are small (tests/healing/test_bands.py):

``linear``
    First order: var(ln t) = g Σ gᵀ with the analytic gradient g of ln μ(T) − ln γ and the
    block-diagonal covariance Σ; the band is ln t ± t_p(ν) σ, ν by Welch-Satterthwaite over
    the blocks.
``mc``
    Monte Carlo: each block drawn from a Student t distribution with its dof (a bivariate one,
    with its correlation, for an Arrhenius group), all temperatures from the same draws; the
    median and the quantiles of t. 10,000 draws at 7 temperatures take a few milliseconds.

The uncertain inputs and their draws are :mod:`plgafit.healing.uncertainty.inputs`'s.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from plgafit.errors import HealingError, UsageError
from plgafit.healing.material.coupled import GL8, PIECE_K
from plgafit.healing.material.coupled import T_MAX as COUPLED_T_MAX
from plgafit.healing.uncertainty.inputs import (
    CoupledUncertainty,
    MaterialUncertainty,
    material_uncertainty,
)

__all__ = ["BANDS", "MAX_EXACT_SHARE", "assume_stderrs", "check_exact", "coupled_time_bands",
           "healing_time_bands", "history_time_bands"]

#: The central probabilities of the bands reported, percent.
BANDS = (68.0, 95.0)


#: The largest share of γ/μ an input without a stderr may make up for a band to be stated
#: with it taken as exact: an error in it as large as the input itself would then move the
#: healing time by under 5 %, a third of the narrowest 95 % half-width of the shipped cards.
MAX_EXACT_SHARE = 0.05


def check_exact(models, T) -> list[dict]:
    """The inputs without a stderr of ``models`` (:class:`MaterialUncertainty`), each with
    the largest share of γ/μ it makes up over the temperatures ``T`` (K).

    Returns
    -------
    list of dict
        ``{"pointer", "share"}`` for each input taken as exact.

    Raises
    ------
    HealingError
        When one makes up more than :data:`MAX_EXACT_SHARE`: a band that leaves it out would
        promise too much. The message names the ways out.
    """
    out = []
    for m in models:
        for pointer, share in m.exact_shares(T).items():
            if share > MAX_EXACT_SHARE:
                what = ("a second DMA temperature ramp" if pointer.endswith("/E_s") else
                        "a second contact-angle film" if pointer.endswith("/gamma") else
                        "a stress-relaxation test" if pointer.endswith("/E_r") else
                        "a test at another temperature")
                raise HealingError(
                    f"{pointer} has no stderr and makes up {100 * share:.3g} % of the healing "
                    f"time's gamma/mu at the temperatures asked (a band may leave out at most "
                    f"{100 * MAX_EXACT_SHARE:g} %): no band can be stated; add {what} to the "
                    f"card's data, or state one with --assume-stderr {pointer}=REL (a relative "
                    "standard error)")
            out.append({"pointer": pointer, "share": share})
    return out


def exact_note(exact: list[dict]) -> str | None:
    """One sentence on the inputs a band takes as exact, or None when there are none."""
    if not exact:
        return None
    parts = ", ".join(f"{e['pointer']} (at most {100 * e['share']:.2g} % of mu)" for e in exact)
    return (f"no stderr on the card, taken as exact: {parts}; an error as large as one of "
            "them would move the times by at most that share")


def assume_stderrs(card: dict, assumed: dict[str, float] | None) -> dict:
    """A copy of ``card`` with relative standard errors stated for quantities it gives
    without one (``--assume-stderr POINTER=REL``), each with infinite dof (a normal draw).

    A pointer names a quantity (``/viscoelastic/E_s``) or an Arrhenius group's
    ``at_T_ref`` or ``Q`` (``/viscoelastic/tau_s/Q``); REL lies in (0, 10].

    Raises
    ------
    UsageError
        For a pointer that names no such quantity, one that has a stderr of its own, or a REL
        outside (0, 10].
    """
    if not assumed:
        return card
    import copy

    card = copy.deepcopy(card)
    for pointer, rel in assumed.items():
        if not (isinstance(rel, float | int) and 0.0 < rel <= 10.0):
            raise UsageError(f"--assume-stderr {pointer}: a relative standard error in (0, 10] "
                             f"is expected, not {rel!r}")
        node, parent = card, None
        for key in pointer.strip("/").split("/"):
            parent = node
            node = (node[int(key)] if isinstance(node, list) and key.isdigit()
                    and int(key) < len(node) else
                    node.get(key) if isinstance(node, dict) else None)
            if node is None:
                raise UsageError(f"--assume-stderr {pointer}: the card has no such quantity")
        if not (isinstance(node, dict) and "value" in node):
            raise UsageError(f"--assume-stderr {pointer}: not a quantity with a value (name "
                             "an Arrhenius group's at_T_ref or Q)")
        if node.get("stderr") is not None:
            raise UsageError(f"--assume-stderr {pointer}: the card states a stderr of its own "
                             f"({node['stderr']:.6g})")
        node["stderr"], node["dof"] = abs(node["value"]) * rel, None
        if pointer.endswith("/at_T_ref"):
            parent["ln_at_T_ref_stderr"] = rel
    return card


def _check_arrays(xi, T=None) -> tuple[np.ndarray, np.ndarray | None]:
    """``xi`` (reduced times, m) and ``T`` (temperatures, K) as 1-D float arrays, refused by
    name when they are not finite, positive and 1-D (a NaN temperature gave NaN bands)."""
    from plgafit.card import TEMPERATURE_RANGE

    xi = np.atleast_1d(np.asarray(xi, dtype=float))
    if xi.ndim != 1 or not np.all(np.isfinite(xi) & (xi > 0)):
        raise UsageError(f"xi: reduced times in m, 1-D, finite and > 0 were expected, not "
                         f"{np.array2string(xi, threshold=6)}")
    if T is None:
        return xi, None
    T = np.atleast_1d(np.asarray(T, dtype=float))
    lo, hi = TEMPERATURE_RANGE
    if T.ndim != 1 or not np.all(np.isfinite(T) & (T >= lo) & (T <= hi)):
        raise UsageError(f"T: temperatures in K, 1-D, within {lo:g}-{hi:g} K were expected, "
                         f"not {np.array2string(T, threshold=6)}")
    return xi, T


def _request(method: str, bands, n, n_max: int) -> tuple[float, ...]:
    """The bands asked for, after checking the method, the bands and the number of draws."""
    if method not in ("mc", "linear"):
        raise UsageError(f"method must be 'mc' or 'linear', not {method!r}")
    bands = tuple(float(b) for b in bands)
    if not all(0.0 < b < 100.0 for b in bands):
        raise UsageError(f"bands are central probabilities in percent in (0, 100), not {bands}")
    if not (isinstance(n, int) and 100 <= n <= n_max):
        raise UsageError(f"n must be a number of draws from 100 to {n_max:.0e}, not {n!r}")
    return bands


def _result(method, asked, kept, bands, median, low, high, exact) -> dict:
    """The dict every band function returns (see :func:`healing_time_bands`)."""
    out = {"method": method, "n": kept, "bands": list(bands), "median_s": median.tolist(),
           "low_s": {f"{b:g}": low[b].tolist() for b in bands},
           "high_s": {f"{b:g}": high[b].tolist() for b in bands}, "exact": exact,
           "notes": [n for n in [exact_note(exact)] if n]}
    if kept is not None and kept < asked:
        out["notes"].append(
            f"{asked - kept} of {asked} draws gave a surface tension or a modulus at or "
            "below 0 (the tail of a Student t draw with few dof), which is no material; the "
            f"quantiles are of the other {kept}")
    return out


def _material_draws(mu: MaterialUncertainty, n: int, seed) -> np.ndarray:
    """``n`` draws of the material, less those with γ or a modulus at or below 0 (not a
    material)."""
    draws = mu.draws(n, np.random.default_rng(seed))
    return draws[mu.physical(draws)]


def _quantiles(values: np.ndarray, bands) -> tuple[np.ndarray, dict, dict]:
    """Median and each band's lower and upper quantile of ``values`` over its first axis."""
    qs = [50.0] + [q for b in bands for q in (50.0 - b / 2.0, 50.0 + b / 2.0)]
    pct = np.percentile(values, qs, axis=0)
    return (pct[0], {b: pct[1 + 2 * j] for j, b in enumerate(bands)},
            {b: pct[2 + 2 * j] for j, b in enumerate(bands)})


def _t_quantile(nu, p: float) -> np.ndarray:
    """The Student t quantile at p with ``nu`` dof (the normal one where ν is infinite)."""
    from scipy.special import ndtri, stdtrit

    nu = np.asarray(nu, dtype=float)
    finite = np.isfinite(nu)
    return np.where(finite, stdtrit(np.where(finite, nu, 1.0), p), ndtri(p))


def healing_time_bands(card: dict, xi, T, *, method: str = "mc", n: int = 10_000,
                       seed: int | None = 0, bands=BANDS, assume=None) -> dict:
    """Median and central bands of the healing times t = ξ μ(T)/γ at temperatures T.

    Parameters
    ----------
    card
        A material card (its γ, E_r, E_s and τ_m, τ_s groups with their uncertainties).
    xi
        Reduced times ξ_f (m) of the healing fractions, from :func:`plgafit.healing.heal`
        (``HealingResult.xi``); shape (f,).
    T
        Temperatures, K; shape (k,).
    method
        ``"mc"`` (Monte Carlo, ``n`` draws, ``seed``) or ``"linear"`` (first order).
    bands
        Central probabilities, percent (default 68 and 95).

    assume
        ``{pointer: relative stderr}`` for inputs the card states without one
        (:func:`assume_stderrs`).

    Returns
    -------
    dict
        ``{"method", "n", "bands", "median_s" (k, f), "low_s"/"high_s": {band: (k, f)},
        "exact", "notes"}``, times in s, as nested lists; ``n`` the draws kept, ``exact`` the
        inputs taken as exact with their share (:func:`check_exact`), ``notes`` what a reader
        of the band must know.

    Raises
    ------
    HealingError
        When an input without a stderr makes up more than :data:`MAX_EXACT_SHARE` of γ/μ.
    """
    bands, asked = _request(method, bands, n, 10_000_000), n
    mu = material_uncertainty(assume_stderrs(card, assume))
    xi, T = _check_arrays(xi, T)
    ln_xi = np.log(xi)
    exact = check_exact([mu], T)
    low, high = {}, {}
    if method == "linear":
        shift, sd, nu = mu.linear(T)
        centre = shift[:, None] + ln_xi[None, :]
        median = np.exp(centre)
        for b in bands:
            p = 0.5 + b / 200.0
            k = _t_quantile(nu, p)
            low[b] = np.exp(centre - (k * sd)[:, None])
            high[b] = np.exp(centre + (k * sd)[:, None])
    else:
        draws = _material_draws(mu, n, seed)
        shift = mu.ln_t_shift(draws, T)                          # (draws, k)
        med, lo, hi = _quantiles(shift, bands)                   # each (k,)
        median = np.exp(med[:, None] + ln_xi[None, :])
        for b in bands:
            low[b] = np.exp(lo[b][:, None] + ln_xi[None, :])
            high[b] = np.exp(hi[b][:, None] + ln_xi[None, :])
        n = int(draws.shape[0])
    return _result(method, asked, n if method == "mc" else None, bands, median, low, high,
                   exact)




def _pieces(history) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Piece ends (s), and Gauss-Legendre nodes (K) and weights (s) of each piece, of the
    history up to its last breakpoint: holds whole, ramps cut into :data:`PIECE_K` steps."""
    x, w = GL8
    t = np.asarray(history.times, dtype=float)
    T = np.asarray(history.temperatures, dtype=float)
    edges, nodes, weights = [], [], []
    for a, b, Ta, Tb in zip(t[:-1], t[1:], T[:-1], T[1:], strict=True):
        if b <= a:
            continue  # a step: no time passes
        m = max(1, math.ceil(abs(Tb - Ta) / PIECE_K))
        cuts = np.linspace(a, b, m + 1)
        for c0, c1 in itertools.pairwise(cuts):
            half = 0.5 * (c1 - c0)
            s = 0.5 * (c0 + c1) + half * x
            edges.append(c1)
            nodes.append(Ta + (Tb - Ta) * (s - a) / (b - a))
            weights.append(half * w)
    if not edges:
        return np.zeros(0), np.zeros((0, 8)), np.zeros((0, 8))
    return np.asarray(edges), np.asarray(nodes), np.asarray(weights)


def history_time_bands(card: dict, xi, history, *, method: str = "mc", n: int = 10_000,
                       seed: int | None = 0, bands=BANDS, assume=None) -> dict:
    """Median and central bands of the healing times along a temperature history.

    Along a history the material no longer rescales time by one factor (each draw's Q changes
    γ/μ differently at each temperature), so each draw's ξ_d(t) = ∫ γ_d/μ_d(T(t)) dt is
    integrated over the history's pieces (8-point Gauss-Legendre, ramps cut every
    :data:`PIECE_K` K), and its time to each ξ_f is found inside its piece, or in closed
    form after the last breakpoint, where T is held. ``method="linear"`` differentiates the
    time instead: ∂t_f/∂p = ∫₀^t_f (γ/μ) ∂ln(μ/γ)/∂p dt / (γ/μ)(T(t_f)).

    Parameters and returns as :func:`healing_time_bands`, with one history instead of a list
    of temperatures: ``median_s`` etc. are lists over the fractions.
    """
    bands, asked = _request(method, bands, n, 1_000_000), n
    mu = material_uncertainty(assume_stderrs(card, assume))
    xi, _ = _check_arrays(xi)
    edges, nodes, weights = _pieces(history)
    T_end = float(history.temperatures[-1])
    exact = check_exact([mu], np.r_[nodes.ravel(), T_end])
    if method == "mc":
        draws = _material_draws(mu, n, seed)
    else:
        draws = mu.mean[None, :]
    # draws a block at a time: the rates of one block at every node stay under 2e7 numbers
    size = max(1, int(2e7 // max(1, nodes.size)))
    times = np.concatenate([_times_along(mu, draws[i:i + size], xi, edges, nodes, weights,
                                         history, T_end)
                            for i in range(0, draws.shape[0], size)])          # (d, f)
    low, high = {}, {}
    if method == "mc":
        med, lo, hi = _quantiles(np.log(times), bands)
        median = np.exp(med)
        for b in bands:
            low[b], high[b] = np.exp(lo[b]), np.exp(hi[b])
    else:
        median = times[0]
        sd, nu = _linear_along(mu, median, edges, nodes, weights, history, T_end)
        for b in bands:
            p = 0.5 + b / 200.0
            k = _t_quantile(nu, p)
            low[b], high[b] = median * np.exp(-k * sd), median * np.exp(k * sd)
    return _result(method, asked, int(draws.shape[0]) if method == "mc" else None, bands,
                   median, low, high, exact)


def _times_along(mu, draws, xi, edges, nodes, weights, history, T_end) -> np.ndarray:
    """Each draw's time (s) to each ξ_f along the history, shape (draws, fractions)."""
    rate_end = np.exp(-mu.ln_t_shift(draws, [T_end])[:, 0])                      # (d,)
    if edges.size:
        rates = np.exp(-mu.ln_t_shift(draws, nodes.ravel())).reshape(
            draws.shape[0], *nodes.shape)                                          # (d, p, 8)
        cum = np.cumsum(np.einsum("dpk,pk->dp", rates, weights), axis=1)         # (d, p)
    else:
        cum = np.zeros((draws.shape[0], 0))
    starts = np.r_[float(history.times[0]), edges[:-1]] if edges.size else np.zeros(0)
    out = np.empty((draws.shape[0], xi.size))
    total = cum[:, -1] if cum.shape[1] else np.zeros(draws.shape[0])
    t_last = float(edges[-1]) if edges.size else 0.0
    if edges.size:
        # ln(γ/μ) at every piece boundary, for the solve inside a piece
        bounds = history.temperature(np.r_[starts[0], edges])
        ln_r = -mu.ln_t_shift(draws, bounds)                                      # (d, p+1)
    for j, x in enumerate(xi):
        tail = total < x
        out[tail, j] = t_last + (x - total[tail]) / rate_end[tail]
        if np.any(~tail):
            rows = np.flatnonzero(~tail)
            k = np.array([int(np.searchsorted(cum[r], x)) for r in rows])
            prev = np.where(k > 0, cum[rows, np.maximum(k - 1, 0)], 0.0)
            # inside the piece ln(γ/μ) is linear in t to O((ΔT/T)²): ∫ r dt = (r(s) − r_a)/β,
            # β = d ln r/dt, solved for s in closed form (a hold, β = 0, is the limit)
            dt = edges[k] - starts[k]
            r_a = np.exp(ln_r[rows, k])
            beta = (ln_r[rows, k + 1] - ln_r[rows, k]) / dt
            need = x - prev
            with np.errstate(divide="ignore", invalid="ignore"):
                step = np.where(np.abs(beta * dt) > 1e-9,
                                np.log1p(beta * need / r_a) / beta, need / r_a)
            out[rows, j] = starts[k] + np.clip(step, 0.0, dt)
    return out


def _linear_along(mu, t_f, edges, nodes, weights, history, T_end):
    """σ of ln t_f and its Welch-Satterthwaite dof, first order along the history."""
    out_sd, out_nu = [], []
    x = mu.mean
    for t in np.atleast_1d(t_f):
        # ∫₀^t r(T) g(T) dt over the pieces up to t (the last one cut at t), plus the hold
        # after the last breakpoint; g = ∂ ln(μ/γ)/∂p, r = γ/μ at the card's values
        grad_int = np.zeros(x.size)
        start = float(history.times[0])
        gl_x, gl_w = GL8
        for e, Tn, wn in zip(edges, nodes, weights, strict=True):
            if start >= t:
                break
            if e > t:  # the piece t falls in: its own nodes on [start, t]
                half = 0.5 * (t - start)
                Tn = history.temperature(0.5 * (start + t) + half * gl_x)
                wn = half * gl_w
            r = np.exp(-mu.ln_t_shift(x, Tn))             # (nodes,): x is one vector
            grad_int += (r * wn) @ mu.gradient(Tn)
            start = min(e, t)
        if t > start:
            r_end = float(np.exp(-mu.ln_t_shift(x, [T_end])[0]))
            grad_int += r_end * (t - start) * mu.gradient([T_end])[0]
        T_f = float(history.temperature(t))
        r_f = float(np.exp(-mu.ln_t_shift(x, [T_f])[0]))
        dlnt = grad_int / r_f / t                                   # ∂ ln t_f/∂p
        parts = []
        for idx, dof in mu.blocks:
            idx = list(idx)
            parts.append((float(dlnt[idx] @ mu.cov[np.ix_(idx, idx)] @ dlnt[idx]), dof))
        var = sum(v for v, _ in parts)
        denom = sum(v * v / d for v, d in parts if d is not None and math.isfinite(d))
        out_sd.append(math.sqrt(var))
        out_nu.append(var * var / denom if denom > 0 else math.inf)
    return np.asarray(out_sd), np.asarray(out_nu)


def coupled_time_bands(card: dict, xi, history, *, method: str = "mc", n: int = 10_000,
                       seed: int | None = 0, bands=BANDS, assume=None,
                       between: str = "spread", monotone: bool = False) -> dict:
    """Median and central bands of the coupled healing times (``--annealing coupled``).

    Every draw of :class:`CoupledUncertainty` (all material states and the solvent kinetics)
    is integrated along the history by :meth:`CoupledUncertainty.times`: in the coupled mode
    the material does not only rescale time, because X(t) and the states' X_k move with the
    draw of A. ``method="linear"`` propagates to first order with the gradient of ln t_f taken
    by central differences of the same quadrature (steps of 1e-3 standard errors).

    The law between the measured states is an uncertain input too (issue 21 §3): with
    ``between="spread"`` each draw takes μ^p linear in X with p uniform in [−1, 1], the family
    from 1/μ linear through ln μ linear to μ linear
    (:func:`plgafit.models.between_states.ln_mu_between`); to first order p adds the variance
    (Δ/2)²/3 of a uniform law, Δ = ln t(p = 1) − ln t(p = −1). A named law (``ln_mu``, ``mu``,
    ``inverse_mu``) holds p fixed: the band of the parameters alone. ``monotone`` takes the
    property model non-decreasing in X instead of the states as measured.

    Parameters and returns as :func:`history_time_bands`, and ``interpolation``: the law, the
    time of each named law at the card's values (``times_s``) and, for ``spread``, the share
    of the variance of ln t the law makes up at each fraction (``share_of_variance``: by a
    cubic regression of ln t on p over the draws for ``mc``, the first-order ratio for
    ``linear``).
    """
    from plgafit.models.between_states import INTERPOLATION_EXPONENTS

    if between != "spread" and between not in INTERPOLATION_EXPONENTS:
        raise UsageError(f"the law between states is spread or one of "
                         f"{', '.join(INTERPOLATION_EXPONENTS)}, not {between!r}")
    bands, asked = _request(method, bands, n, 1_000_000), n
    model = CoupledUncertainty.from_card(assume_stderrs(card, assume), monotone=monotone)
    xi, _ = _check_arrays(xi)
    exact = check_exact(model.states, np.asarray(history.temperatures, dtype=float))
    named = {name: model.times(model.mean[None], xi, history, p)[0]
             for name, p in INTERPOLATION_EXPONENTS.items()}
    ln_named = {k: np.log(v) for k, v in named.items()}
    p_fixed = INTERPOLATION_EXPONENTS.get(between, 0.0)
    if method == "mc":
        rng = np.random.default_rng(seed)
        draws = model.draws(n, rng)   # first, so a fixed law's band has the same draws
        q = rng.uniform(-1.0, 1.0, draws.shape[0]) if between == "spread" else p_fixed
        ln_t = np.log(model.times(draws, xi, history, q))
        median, low, high = _mc_bands(ln_t, bands)
        n = int(draws.shape[0])
        share = _law_share(ln_t, q) if between == "spread" else None
    else:
        law_var = ((ln_named["mu"] - ln_named["inverse_mu"]) / 2.0) ** 2 / 3.0
        median, low, high, share = _linear_coupled(model, xi, history, bands, p_fixed,
                                                   law_var if between == "spread" else None)
    out = _result(method, asked, n if method == "mc" else None, bands, median, low, high,
                  exact)
    out["interpolation"] = {"between": between, "monotone": monotone,
                            "times_s": {k: v.tolist() for k, v in named.items()},
                            "share_of_variance": None if share is None else share.tolist()}
    return out


def _mc_bands(ln_t: np.ndarray, bands):
    """Median and bands of the times whose logs are ``ln_t`` (draws, fractions)."""
    med, lo, hi = _quantiles(ln_t, bands)
    if not all(np.all(np.isfinite(q)) for q in (med, *hi.values())):
        slow = float(np.mean(~np.isfinite(ln_t)))
        raise HealingError(f"{100 * slow:.2g} % of the draws take longer than "
                           f"{COUPLED_T_MAX:.0e} s to heal: a band this wide states "
                           "nothing; ask a narrower band or a higher temperature")
    return (np.exp(med), {b: np.exp(lo[b]) for b in bands}, {b: np.exp(hi[b]) for b in bands})


def _law_share(ln_t: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The share of var(ln t) that the law's exponent p explains at each fraction: the
    variance of a cubic in p fitted to the draws over theirs (the first-order index of p; p
    is drawn independently of the parameters, whose effect averages out of the fit)."""
    V = np.polynomial.legendre.legvander(q, 3)
    coef, *_ = np.linalg.lstsq(V, ln_t, rcond=None)
    return np.clip(np.var(V @ coef, axis=0) / np.var(ln_t, axis=0), 0.0, 1.0)


def _linear_coupled(model: CoupledUncertainty, xi, history, bands, p: float, law_var):
    """First-order median, bands and law share: the gradient of ln t by central differences
    (steps of 1e-3 stderr) at the law ``p``, and the law's own variance ``law_var`` (None:
    the law held fixed)."""
    x0 = model.mean
    blocks = list(model.blocks())
    cols = [i for idx, _, _ in blocks for i in idx]
    h = np.zeros(x0.size)
    for idx, cov, _ in blocks:
        h[idx] = 1e-3 * np.sqrt(np.diag(cov))
    rows = [x0]
    for i in cols:
        e = np.zeros(x0.size)
        e[i] = h[i]
        rows += [x0 + e, x0 - e]
    ln_t = np.log(model.times(np.asarray(rows), xi, history, p))
    median = np.exp(ln_t[0])
    grad = np.zeros((xi.size, x0.size))
    for j, i in enumerate(cols):
        if h[i] > 0:
            grad[:, i] = (ln_t[1 + 2 * j] - ln_t[2 + 2 * j]) / (2 * h[i])
    parts = [(np.einsum("fi,ij,fj->f", grad[:, idx], cov, grad[:, idx]), dof)
             for idx, cov, dof in blocks]
    if law_var is not None:
        parts.append((law_var, None))
    var = sum(v for v, _ in parts)
    denom = sum(v * v / d for v, d in parts if d is not None and math.isfinite(d))
    with np.errstate(divide="ignore", invalid="ignore"):
        nu = np.where(denom > 0, var * var / np.where(denom > 0, denom, 1.0), np.inf)
        share = None if law_var is None else np.where(var > 0, law_var / var, 0.0)
    low, high = {}, {}
    for b in bands:
        k = _t_quantile(nu, 0.5 + b / 200.0)
        low[b], high[b] = median * np.exp(-k * np.sqrt(var)), median * np.exp(k * np.sqrt(var))
    return median, low, high, share
