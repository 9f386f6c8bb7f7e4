"""The correlated uncertainty of a card's material, for the bands and the process design.

:class:`MaterialUncertainty` holds the uncertain inputs of γ/μ(T) of one material state (γ, E_s,
E_r and the τ_m and τ_s Arrhenius groups of Eq. 2, each a block with its dof and correlation):
its Student-t draws, the analytic gradient of ln μ(T) − ln γ (Eq. 13) and the share of each
input. :class:`CoupledUncertainty` holds every annealed state's and the solvent kinetics' (Eq.
14) inputs, and integrates the coupled reduced time along X(t) for all draws at once.
:mod:`plgafit.healing.uncertainty.bands` turns both into bands of healing times.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from plgafit.card.reader import read
from plgafit.errors import HealingError, UsageError
from plgafit.healing.material import coupled
from plgafit.models.arrhenius import ln_tau, ln_tau_jacobian
from plgafit.models.between_states import MONOTONE_SD_FLOOR, monotone_states
from plgafit.models.solvent import fraction_lost
from plgafit.models.viscoelastic import ln_shear_viscosity, ln_shear_viscosity_jacobian

__all__ = ["CoupledUncertainty", "MaterialUncertainty", "SpectrumUncertainty",
           "material_uncertainty"]


@dataclass(frozen=True)
class MaterialUncertainty:
    """The uncertain inputs of γ/μ(T) from a card: values, unscaled covariance and dof.

    The parameter vector is ``names``: γ (N/m), E_r (Pa), ln τ_m(T_ref) and Q_m (J/mol), and,
    with the SLS arm, E_s (Pa), ln τ_s(T_ref) and Q_s. ``blocks`` are the index groups that are
    independent of one another, each with its dof (None: known exactly, infinite dof).
    """

    names: tuple[str, ...]
    mean: np.ndarray
    cov: np.ndarray
    blocks: tuple[tuple[tuple[int, ...], float | None], ...]
    T_ref_m: float
    T_ref_s: float | None = None
    #: JSON pointers of the inputs the card states without a stderr, taken as exact here;
    #: :meth:`exact_shares` says how much of γ/μ each makes up
    exact: tuple[str, ...] = ()

    @classmethod
    def from_card(cls, card) -> MaterialUncertainty:
        """γ, E_r, E_s and the τ_m, τ_s groups of a card, with their stated uncertainties.

        An input without a stderr (E_s from one DMA ramp; a group of two temperatures, 0 dof)
        is taken as exact, with its pointer in :attr:`exact`: whether a band may still be
        stated is decided by :func:`check_exact` at the temperatures asked. ``card`` is a card's
        JSON object or its :class:`plgafit.card.reader.Card` view (an annealed state's view
        names its inputs ``/annealed/0/...``).

        Raises
        ------
        CardError
            Listing every pointer a band needs that the card lacks.
        """
        m = read(card).material("a band")
        names, mean, sd, blocks, corr, exact = [], [], [], [], {}, []

        def scalar(name, q):
            se = q.sd
            if se is None:
                exact.append(q.pointer)
            blocks.append(((len(names),), q.dof if se is not None else None))
            names.append(name)
            mean.append(q.value)
            sd.append(0.0 if se is None else se)

        def group(tag, g):
            if g.sign != 1:
                raise UsageError(f"{g.pointer} is a rate, not a relaxation time")
            i = len(names)
            names.extend([f"ln_tau_{tag}_ref", f"Q_{tag}"])
            mean.extend([math.log(g.at_T_ref.value), g.Q.value])
            se_ln, se_Q = g.ln_sd, g.Q.sd
            exact.extend(f"{g.pointer}/{part}"
                         for se, part in ((se_ln, "at_T_ref"), (se_Q, "Q")) if se is None)
            sd.extend([se_ln or 0.0, se_Q or 0.0])
            corr[i] = (g.correlation or 0.0) if None not in (se_ln, se_Q) else 0.0
            blocks.append(((i, i + 1), g.Q.dof if se_Q is not None else
                           g.at_T_ref.dof if se_ln is not None else None))

        scalar("gamma", m.gamma)
        scalar("E_r", m.E_r)
        group("m", m.tau_m)
        if m.arm:
            scalar("E_s", m.E_s)
            group("s", m.tau_s)
        sd = np.asarray(sd)
        cov = np.diag(sd**2)
        for i, r in corr.items():
            cov[i, i + 1] = cov[i + 1, i] = r * sd[i] * sd[i + 1]
        return cls(tuple(names), np.asarray(mean, dtype=float), cov, tuple(blocks),
                   T_ref_m=m.tau_m.T_ref, T_ref_s=m.tau_s.T_ref if m.arm else None,
                   exact=tuple(exact))

    def exact_shares(self, T) -> dict[str, float]:
        """The largest share of γ/μ over the temperatures ``T`` (K) that each input of
        :attr:`exact` makes up: ∂ln(μ/γ)/∂ln x of a modulus or a time (Eq. 13), 1 for γ. For
        E_s that is the SLS arm's share of μ, E_s τ_1/(E_s τ_1 + E_r τ_m), which bounds the
        share of τ_s too (and so what any error in Q_s does there); E_r has the rest.
        """
        if not self.exact:
            return {}
        x = self.mean
        T = np.atleast_1d(np.asarray(T, dtype=float))
        arm = self._index("E_s") is not None
        d = ln_shear_viscosity_jacobian(
            x[4] if arm else 0.0, x[1], ln_tau(T, x[6], x[5], self.T_ref_s) if arm else None,
            ln_tau(T, x[3], x[2], self.T_ref_m))
        share_s = d[:, 0] * x[4] if arm else np.zeros(T.size)
        shares = {"/E_r": 1.0 - share_s, "/tau_m/": d[:, 3], "/E_s": share_s,
                  "/tau_s/": share_s, "/gamma": np.ones(T.size)}
        return {p: float(np.max(next(v for k, v in shares.items() if k in p)))
                for p in self.exact}

    def recentred(self, T_ref_m: float, T_ref_s: float | None = None, *,
                  correlated: bool = True) -> MaterialUncertainty:
        """The same uncertainty with the Arrhenius pairs at other reference temperatures.

        (ln τ(T_ref'), Q) = A (ln τ(T_ref), Q) with A = [[1, (1/T_ref' − 1/T_ref)/R], [0, 1]],
        and Σ' = A Σ Aᵀ: the law and its band are unchanged. ``correlated=False`` then drops
        the correlation of each pair, as a calculation that treats ln τ_ref and Q as independent
        does; away from the centre of the data that inflates the band (PHYSICS.md §1).
        """
        mean, cov = self.mean.copy(), self.cov.copy()
        refs = {2: (self.T_ref_m, T_ref_m)}
        if self._index("E_s") is not None:
            refs[5] = (self.T_ref_s, self.T_ref_s if T_ref_s is None else T_ref_s)
        A = np.eye(mean.size)
        for i, (old, new) in refs.items():
            A[i, i + 1] = float(ln_tau_jacobian([new], old)[0, 1])
        mean, cov = A @ mean, A @ cov @ A.T
        if not correlated:
            for i in refs:
                cov[i, i + 1] = cov[i + 1, i] = 0.0
        return MaterialUncertainty(self.names, mean, cov, self.blocks, T_ref_m=T_ref_m,
                                   T_ref_s=refs[5][1] if 5 in refs else None, exact=self.exact)

    def _index(self, name: str) -> int | None:
        return self.names.index(name) if name in self.names else None

    def ln_t_shift(self, params: np.ndarray, T) -> np.ndarray:
        """ln μ(T) − ln γ for parameter vectors ``params`` (..., p) at temperatures ``T`` (K).

        The log of a healing time less ln ξ_f; broadcasts ``params[..., None, :]`` against T.
        """
        T = np.asarray(T, dtype=float)
        p = np.asarray(params, dtype=float)[..., None, :]
        i_s = self._index("E_s")
        ln_m = ln_tau(T, p[..., 3], p[..., 2], self.T_ref_m)
        ln_s = None if i_s is None else ln_tau(T, p[..., 6], p[..., 5], self.T_ref_s)
        E_s = 0.0 if i_s is None else p[..., i_s]
        with np.errstate(invalid="ignore", divide="ignore"):
            return ln_shear_viscosity(E_s, p[..., 1], ln_s, ln_m) - np.log(p[..., 0])

    def gradient(self, T) -> np.ndarray:
        """∂(ln μ − ln γ)/∂params at the card's values, shape (len(T), p), analytic."""
        T = np.atleast_1d(np.asarray(T, dtype=float))
        x = self.mean
        g = np.zeros((T.size, x.size))
        g[:, 0] = -1.0 / x[0]
        arm = self._index("E_s") is not None
        ln_m = ln_tau(T, x[3], x[2], self.T_ref_m)
        ln_s = ln_tau(T, x[6], x[5], self.T_ref_s) if arm else None
        d = ln_shear_viscosity_jacobian(x[4] if arm else 0.0, x[1], ln_s, ln_m)
        g[:, 1] = d[:, 1]
        g[:, 2:4] = d[:, 3:4] * ln_tau_jacobian(T, self.T_ref_m)
        if arm:
            g[:, 4] = d[:, 0]
            g[:, 5:7] = d[:, 2:3] * ln_tau_jacobian(T, self.T_ref_s)
        return g

    def ln_mu_sd(self, T) -> np.ndarray:
        """σ of ln μ(T) at each T (K), first order: :meth:`gradient` without γ's column,
        through each independent block's covariance."""
        g = self.gradient(T)
        g[:, 0] = 0.0
        var = sum(np.einsum("ti,ij,tj->t", g[:, list(idx)],
                            self.cov[np.ix_(list(idx), list(idx))], g[:, list(idx)])
                  for idx, _ in self.blocks)
        return np.sqrt(var)

    def draws(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` parameter vectors: each block from a Student t with its dof (normal without).

        An Arrhenius pair is drawn as one bivariate t (one χ² per draw), so its correlation
        is kept.
        """
        out = np.tile(self.mean, (n, 1))
        for idx, dof in self.blocks:
            idx = list(idx)
            # a square root of the block by eigendecomposition: a stderr of 0 (exact data)
            # makes the block singular, which Cholesky refuses
            w, V = np.linalg.eigh(self.cov[np.ix_(idx, idx)])
            L = V * np.sqrt(np.clip(w, 0.0, None))
            z = rng.standard_normal((n, len(idx))) @ L.T
            if dof is not None and math.isfinite(dof):
                z /= np.sqrt(rng.chisquare(dof, n) / dof)[:, None]
            out[:, idx] += z
        return out

    def physical(self, params: np.ndarray) -> np.ndarray:
        """Which parameter rows are a material: γ and every modulus above 0."""
        cols = [self._index(x) for x in ("gamma", "E_r", "E_s") if x in self.names]
        return np.all(params[:, cols] > 0, axis=1)

    def linear(self, T) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ln t shift, σ of ln t, Welch-Satterthwaite dof) at each T, first order."""
        T = np.atleast_1d(np.asarray(T, dtype=float))
        g = self.gradient(T)
        parts = []
        for idx, dof in self.blocks:
            idx = list(idx)
            gb = g[:, idx]
            parts.append((np.einsum("ti,ij,tj->t", gb, self.cov[np.ix_(idx, idx)], gb), dof))
        var = sum(v for v, _ in parts)
        denom = sum(v * v / d for v, d in parts if d is not None and math.isfinite(d))
        with np.errstate(divide="ignore", invalid="ignore"):
            nu = np.where(denom > 0, var * var / np.where(denom > 0, denom, 1.0), np.inf)
        return self.ln_t_shift(self.mean, T), np.sqrt(var), nu




@dataclass(frozen=True)
class SpectrumUncertainty(MaterialUncertainty):
    """The uncertain inputs of γ/μ(T) of a card's general model: γ, ln μ(T_ref) and the shift
    law's parameters, μ(T) = a_T(T) μ(T_ref) (PHYSICS.md §6).

    Three independent blocks: γ (with its dof), ln μ(T_ref) (its stderr includes the
    spectrum's, the shift factors' and the law's offset, :mod:`plgafit.pipeline.tts`) and the
    law's parameters with their covariance. The correlation of μ(T_ref) with the law (both
    come from one master curve) is left out.
    """

    law: str = "WLF"
    Tg: float | None = None
    #: Lowest temperature (K) a drawn WLF law must stay finite at (its pole below it)
    T_low: float = 0.0

    @classmethod
    def from_card(cls, card) -> SpectrumUncertainty:
        """γ, μ(T_ref) and the shift law of a card whose model is ``spectrum``."""
        from plgafit.healing.material.flow import PLAUSIBLE_MARGIN

        g = read(card).general("a band")
        if g.mu is None:
            raise HealingError(f"{g.pointer or '/'}: the card's material is a solid: no "
                               "viscosity, no band of healing times")
        names = ("gamma", "ln_mu_ref", *g.shift_names)
        se_g, se_mu = g.gamma.sd, g.ln_mu_sd
        exact = [q for q, se in ((g.gamma.pointer, se_g),
                                 (g.mu.pointer, se_mu)) if se is None]
        k = len(g.shift_names)
        cov = np.zeros((k + 2, k + 2))
        cov[0, 0], cov[1, 1] = (se_g or 0.0) ** 2, (se_mu or 0.0) ** 2
        cov[2:, 2:] = np.asarray(g.shift_covariance, dtype=float)
        mean = np.array([g.gamma.value, math.log(g.mu.value),
                         *(g.shift.params[n] for n in g.shift_names)])
        blocks = (((0,), g.gamma.dof if se_g is not None else None), ((1,), None),
                  (tuple(range(2, k + 2)), None))
        return cls(names, mean, cov, blocks, T_ref_m=g.shift.T_ref, exact=tuple(exact),
                   law=g.shift.law, Tg=g.shift.Tg,
                   T_low=g.shift_T_range[0] - PLAUSIBLE_MARGIN)

    def exact_shares(self, T) -> dict[str, float]:
        """γ and μ(T_ref) each make up the whole of γ/μ: a share of 1 for each taken exact."""
        return {p: 1.0 for p in self.exact}

    def recentred(self, *args, **kwargs):
        raise UsageError("a band of the general model has no Arrhenius pairs to recentre")

    def ln_t_shift(self, params: np.ndarray, T) -> np.ndarray:
        """ln μ(T) − ln γ = ln μ(T_ref) + ln a_T(T) − ln γ, broadcast as the base class's."""
        from plgafit.models.shift import ln_aT_value

        T = np.asarray(T, dtype=float)
        p = np.asarray(params, dtype=float)[..., None, :]
        with np.errstate(invalid="ignore", divide="ignore"):
            return p[..., 1] + ln_aT_value(self.law, T, [p[..., i] for i in
                                                         range(2, self.mean.size)],
                                           self.T_ref_m, self.Tg) - np.log(p[..., 0])

    def gradient(self, T) -> np.ndarray:
        """∂(ln μ − ln γ)/∂params at the card's values, (len(T), p), analytic."""
        from plgafit.models.shift import ln_aT

        T = np.atleast_1d(np.asarray(T, dtype=float))
        g = np.zeros((T.size, self.mean.size))
        g[:, 0] = -1.0 / self.mean[0]
        g[:, 1] = 1.0
        g[:, 2:] = ln_aT(self.law, T, self.mean[2:], self.T_ref_m, self.Tg)[1]
        return g

    def physical(self, params: np.ndarray) -> np.ndarray:
        """γ > 0, and a WLF law without its pole at the temperatures a band may ask."""
        ok = params[:, 0] > 0
        if self.law != "Arrhenius":
            ok &= params[:, 3] + (self.T_low - self.T_ref_m) > 0
        return ok


def material_uncertainty(card) -> MaterialUncertainty:
    """The uncertain material of a card, by its viscoelastic model: the SLS groups of Eq. 13
    (:class:`MaterialUncertainty`) or the general model (:class:`SpectrumUncertainty`)."""
    if read(card).model == "spectrum":
        return SpectrumUncertainty.from_card(card)
    return MaterialUncertainty.from_card(card)


@dataclass(frozen=True)
class CoupledUncertainty:
    """The uncertain inputs of the coupled prediction (issue 11 §1.4): every material state's
    :class:`MaterialUncertainty` (the card's own, then each annealed state's, measured on
    films of their own and so independent) and the solvent escape rate A(T) of Eq. 14, whose
    correlated pair (ln A(T_ref), Q_A) maps each anneal's hours to its state X_k and drives
    X(t) along the history.
    """

    states: tuple[MaterialUncertainty, ...]
    anneals: tuple[tuple[float, float], ...]   # (hours, K) of each annealed state
    rate: MaterialUncertainty                  # names ("ln_A_ref", "Q_A"); sign −1
    offsets: tuple[int, ...]
    #: each draw's states replaced by their monotone fit in X (weights 1/σ² at the card's
    #: values), :func:`plgafit.models.between_states.monotone_states`
    monotone: bool = False

    @classmethod
    def from_card(cls, card: dict, *, monotone: bool = False) -> CoupledUncertainty:
        """The card's states and its ``/solvent/rate`` group, with their uncertainties; with
        ``monotone``, the property model non-decreasing in X.

        Raises
        ------
        UsageError
            Without annealed states or solvent kinetics.
        HealingError
            When the solvent rate has no stderr (the states' inputs without one are judged by
            :func:`check_exact`).
        """
        view = read(card)
        states = view.states()
        if not states:
            raise UsageError("the card holds no annealed states (plgafit card --annealed)")
        g = view.arrhenius("/solvent/rate", "the coupled bands")
        mus = [MaterialUncertainty.from_card(view)]
        mus += [MaterialUncertainty.from_card(s.card) for s in states]
        for part, se in (("at_T_ref", g.ln_at_T_ref_stderr), ("Q", g.Q.stderr)):
            if se is None:
                # X(t) and every X_k follow A: all of the coupled γ/μ hangs on it
                raise HealingError(f"/solvent/rate/{part} has no stderr: no coupled band can "
                                   "be stated; add an isothermal TGA hold to the card's data, "
                                   f"or state one with --assume-stderr /solvent/rate/{part}=REL")
        sd = np.array([g.ln_sd, g.Q.sd])
        r = g.correlation or 0.0
        cov = np.diag(sd**2)
        cov[0, 1] = cov[1, 0] = r * sd[0] * sd[1]
        rate = MaterialUncertainty(("ln_A_ref", "Q_A"),
                                   np.array([math.log(g.at_T_ref.value), g.Q.value]),
                                   cov, (((0, 1), g.Q.dof),), T_ref_m=g.T_ref)
        offsets = tuple(itertools.accumulate([0] + [m.mean.size for m in mus]))
        return cls(tuple(mus), tuple((s.hours, s.temperature) for s in states), rate, offsets,
                   monotone)

    @property
    def mean(self) -> np.ndarray:
        """Every state's parameters in order, then (ln A(T_ref), Q_A)."""
        return np.concatenate([m.mean for m in (*self.states, self.rate)])

    def blocks(self):
        """(parameter indices, covariance, dof) of each independent block of :attr:`mean`."""
        for m, off in zip((*self.states, self.rate), self.offsets, strict=True):
            for idx, dof in m.blocks:
                idx = list(idx)
                yield [off + i for i in idx], m.cov[np.ix_(idx, idx)], dof

    def draws(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` draws of :attr:`mean`, every block from its Student t, less the draws with a
        γ or a modulus at or below 0."""
        parts, keep = [], np.ones(n, dtype=bool)
        for m in (*self.states, self.rate):
            d = m.draws(n, rng)
            keep &= m.physical(d)
            parts.append(d)
        return np.concatenate(parts, axis=1)[keep]

    def _ln_A(self, p: np.ndarray, T) -> np.ndarray:
        """ln A(T), A in 1/s, for parameter rows ``p`` (d, P): at shared temperatures ``T``
        (u,), shape (d, u); at each row's own temperatures (d, m), shape (d, m)."""
        q = p[:, self.offsets[-1]:]
        T = np.asarray(T, dtype=float)
        T = T if T.ndim == 2 else np.atleast_1d(T)[None, :]
        return ln_tau(T, -q[:, 1:2], q[:, 0:1], self.rate.T_ref_m)

    def _states(self, p: np.ndarray):
        """Each row's states ordered by X: X_k (d, K), γ_k (d, K) and the order."""
        d = p.shape[0]
        Xk = np.stack([np.zeros(d)] + [fraction_lost(np.exp(self._ln_A(p, T_a)[:, 0]) * 3600.0 * h)
                                       for h, T_a in self.anneals], axis=1)
        order = np.argsort(Xk, axis=1)
        gam = np.stack([p[:, off] for off in self.offsets[:-1]], axis=1)
        return (np.take_along_axis(Xk, order, axis=1), np.take_along_axis(gam, order, axis=1),
                order)

    def _ln_mu(self, p: np.ndarray, T, order) -> np.ndarray:
        """ln μ_k(T), μ in Pa s, of every state in each row's X order: (d, K, u) at shared
        ``T`` (u,), (d, K, m) at each row's own (d, m)."""
        ln_mu = np.stack([m.ln_t_shift(p[:, off:off + m.mean.size], T)
                          + np.log(p[:, off])[:, None]
                          for m, off in zip(self.states, self.offsets[:-1], strict=True)], axis=1)
        ln_mu = np.take_along_axis(ln_mu, order[:, :, None], axis=1)
        if not self.monotone:
            return ln_mu
        T = np.asarray(T, dtype=float)
        sd = self.ln_mu_sd(T.ravel()).reshape(-1, *T.shape)       # (K, u) or (K, d, m)
        if T.ndim == 1:
            sd = sd[order]                                         # (d, K, u)
        else:
            sd = np.take_along_axis(np.moveaxis(sd, 0, 1), order[:, :, None], axis=1)
        return monotone_states(ln_mu, 1.0 / np.maximum(sd, MONOTONE_SD_FLOOR) ** 2)

    def times(self, p: np.ndarray, xi, history, exponent=0.0) -> np.ndarray:
        """Each parameter row's coupled time (s) to each ξ_f, shape (rows, fractions), by the
        one coupled integrator (:func:`plgafit.healing.material.coupled.times`) on pieces of
        ratio :data:`~plgafit.healing.material.coupled.RATIO_DRAWS`, shared by the rows: the
        kinks where a row's X passes a state fall inside pieces (they differ from row to row);
        the error this leaves, against the card's own solution cut at its kinks, is measured
        in tests/healing/test_annealing.py. ``exponent`` is the law between the states, μ^p
        linear in X (:func:`plgafit.models.between_states.ln_mu_between`): one p, or one per row.
        """
        a, b = coupled.pieces(history, coupled.RATIO_DRAWS)
        q = np.broadcast_to(np.asarray(exponent, dtype=float), (p.shape[0],))[:, None]
        return coupled.times(_Draws(self, p, q), xi, history, a, b)

    def ln_mu_sd(self, T) -> np.ndarray:
        """σ of every state's ln μ(T) at the card's values, in the card's order (K, len(T))."""
        return np.stack([m.ln_mu_sd(T) for m in self.states])


@dataclass
class _Draws:
    """Parameter rows of a :class:`CoupledUncertainty` as the materials of the coupled
    integrator (:class:`plgafit.healing.material.coupled.Rows`)."""

    model: CoupledUncertainty
    p: np.ndarray
    exponent: np.ndarray
    states: tuple | None = None

    def __post_init__(self) -> None:
        if self.states is None:
            self.states = self.model._states(self.p)
        self.Xk, self.gam, self.order = self.states

    def ln_A(self, T) -> np.ndarray:
        return self.model._ln_A(self.p, T)

    def ln_mu(self, T) -> np.ndarray:
        return self.model._ln_mu(self.p, T, self.order)

    def subset(self, rows) -> _Draws:
        return _Draws(self.model, self.p[rows], self.exponent[rows],
                      tuple(s[rows] for s in self.states))
