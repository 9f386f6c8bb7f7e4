"""The solvent state of a film along a temperature history (paper §4, Eq. 14; PHYSICS.md §4).

Residual solvent plasticises PLGA; above Tg it escapes by first-order kinetics, whose
isothermal solution is Eq. 14, w_loss(t) = C1 (1 − e^(−A t)), with the rate A(T) an Arrhenius
law (55 kJ/mol for the paper's films). Along any history T(t) the same kinetics,
dX/dt = A(T(t)) (1 − X), give the fraction of the escapable solvent lost

    X(t) = 1 − exp(−∫₀ᵗ A(T(t′)) dt′),

a quadrature over the same :class:`~plgafit.healing.history.TemperatureHistory` that healing
integrates γ/μ over (:meth:`~plgafit.healing.history.TemperatureHistory.integral`), in log
space. X is the state variable of the annealed-property model: an anneal of h hours at T_a
is the state X = 1 − exp(−A(T_a) h).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from plgafit.card.reader import read
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import ExtrapolationWarning, HealingError, UsageError
from plgafit.healing.history import TemperatureHistory, celsius_span
from plgafit.healing.material import coupled
from plgafit.healing.material.flow import LN_VISCOSITY_MAX, FlowLaw
from plgafit.healing.uncertainty.inputs import material_uncertainty
from plgafit.models.arrhenius import ln_tau
from plgafit.models.between_states import (
    INTERPOLATION_EXPONENTS,
    MONOTONE_SD_FLOOR,
    ln_mu_between,
    monotone_states,
)
from plgafit.models.solvent import fraction_lost

__all__ = ["AnnealedMaterial", "SolventKinetics", "annealing_mode"]


@dataclass(frozen=True)
class SolventKinetics:
    """Eq. 14 along a history: the escapable solvent C1 and its escape rate A(T).

    Parameters
    ----------
    C1
        Mass fraction of solvent that escapes (Eq. 14's plateau), 1.
    rate_law
        (signed Q [J/mol], ln A(T_ref) [ln 1/s], T_ref [K]) of A(T): Q enters with the sign −1
        of a rate (:meth:`plgafit.card.reader.Arrhenius.law`).
    T_range
        Temperatures (K) of the holds A was fitted to, if known.
    """

    C1: float
    rate_law: tuple[float, float, float]
    T_range: tuple[float, float] | None = None
    name: str = "solvent escape rate A"
    where: str = "the card's group /solvent/rate"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.C1) and 0.0 < self.C1 < 1.0):
            raise UsageError(f"C1 must be a mass fraction in (0, 1), not {self.C1!r}")
        if not all(math.isfinite(x) for x in self.rate_law) or self.rate_law[2] <= 0:
            raise UsageError(f"the rate law (Q, ln A(T_ref), T_ref) must be finite with "
                             f"T_ref > 0 K, not {self.rate_law!r}")

    @classmethod
    def from_card(cls, card) -> SolventKinetics:
        """C1 and the Arrhenius group of A from the card's ``solvent`` section (a card's JSON
        object or its :class:`plgafit.card.reader.Card` view)."""
        solvent = read(card).solvent("the solvent state (isothermal TGA)")
        return cls(C1=solvent.C1.value, rate_law=solvent.rate.law(),
                   T_range=solvent.rate.T_range)

    def rate(self, T) -> np.ndarray:
        """A(T), 1/s, in log space.

        Raises
        ------
        HealingError
            Where ln A lies beyond ±:data:`~plgafit.healing.material.flow.LN_VISCOSITY_MAX` (a law
            extrapolated so far that the rate leaves the range of a double).
        """
        T = np.asarray(T, dtype=float)
        ln_A = np.asarray(ln_tau(T, *self.rate_law), dtype=float)
        if np.any(~(np.abs(ln_A) <= LN_VISCOSITY_MAX)):
            raise HealingError(f"the solvent escape rate overflows at "
                               f"{float(np.ravel(T)[0]) - ZERO_CELSIUS:.4g} °C (check "
                               f"{self.where})")
        return np.exp(ln_A)

    def check_range(self, T) -> None:
        """Warn when T lies more than 0.5 K outside the hold temperatures A was fitted to."""
        if self.T_range is None:
            return
        T = np.atleast_1d(np.asarray(T, dtype=float))
        lo, hi = self.T_range
        if T.min() < lo - 0.5 or T.max() > hi + 0.5:
            warnings.warn(f"{self.name} evaluated at {celsius_span(T)}, outside its fitted "
                          f"range {celsius_span([lo, hi])}", ExtrapolationWarning,
                          stacklevel=3)

    def lost(self, history: TemperatureHistory, t) -> np.ndarray:
        """X(t): the fraction of the escapable solvent lost by time(s) t (s) along ``history``."""
        return fraction_lost(history.integral(self, t))

    def solvent_left(self, history: TemperatureHistory, t) -> np.ndarray:
        """C1 (1 − X(t)): the mass fraction of escapable solvent still in the film."""
        return self.C1 * np.exp(-history.integral(self, t))

    def state_of_anneal(self, hours: float, T: float) -> float:
        """X after an anneal of ``hours`` at ``T`` (K): 1 − exp(−A(T) · 3600 hours)."""
        if not (math.isfinite(hours) and hours >= 0):
            raise UsageError(f"an anneal lasts a finite time >= 0 h, not {hours!r}")
        self.check_range(T)
        return float(fraction_lost(float(self.rate(T)) * 3600.0 * hours))




@dataclass(frozen=True)
class AnnealedMaterial:
    """γ and μ(T) as functions of the solvent state X (issue 11 §1.3; PHYSICS.md §4).

    The states are the card itself (X = 0) and each of its ``annealed`` entries at
    X_k = 1 − exp(−A(T_a) h_k), the solvent its anneal of h_k hours at T_a removed by the
    card's own Eq. 14 kinetics. Between two states γ is linear in X and μ^p is, with the
    exponent p of the law ``between`` them
    (:data:`plgafit.models.between_states.INTERPOLATION_EXPONENTS`; by default ln μ linear); beyond
    the last state they are held at it (a film cannot be more annealed than its solvent
    allows, and nothing was measured there). With ``monotone`` the states'
    ln μ(T) are first replaced by their weighted fit non-decreasing in X
    (:func:`plgafit.models.between_states.monotone_states`, weights 1/σ² from ``sd``). Below
    the Tg of a state its Arrhenius laws, fitted above Tg, are extrapolated (:meth:`check`).
    """

    kinetics: SolventKinetics
    X: tuple[float, ...]
    laws: tuple[FlowLaw, ...]
    labels: tuple[str, ...]
    Tg: tuple[float | None, ...]
    between: str = "ln_mu"
    monotone: bool = False
    #: the anneal temperature (K) of each state, None for the unannealed card
    anneal_T: tuple[float | None, ...] = ()
    #: σ of each state's ln μ(T), first order from its card's uncertainties: T (K) → (K, T)
    sd: Callable | None = None

    @classmethod
    def from_card(cls, card, *, between: str = "ln_mu", monotone: bool = False
                  ) -> AnnealedMaterial:
        """The card's states, ordered by X, with the law ``between`` them and, with
        ``monotone``, the property model non-decreasing in X.

        Raises
        ------
        UsageError
            Without ``annealed`` states, or with two states at the same X.
        CardError
            Without the solvent kinetics that map hours to X, or a state without what healing
            needs (every pointer listed).
        """
        view = read(card)
        states = view.states()
        if not states:
            raise UsageError("the card holds no annealed states (plgafit card --annealed)")
        kinetics = SolventKinetics.from_card(view)
        # (X, law, label, Tg, anneal temperature, card) of each state
        rows = [(0.0, FlowLaw.from_card(view), "unannealed", _tg(view), None, view)]
        for s in states:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ExtrapolationWarning)  # the anneal T
                X = kinetics.state_of_anneal(s.hours, s.temperature)
            rows.append((X, FlowLaw.from_card(s.card), s.label, _tg(s.card), s.temperature,
                         s.card))
        rows.sort(key=lambda r: r[0])
        X, laws, labels, Tg, anneal_T, cards = zip(*rows, strict=True)
        if any(b - a <= 1e-9 for a, b in itertools.pairwise(X)):
            raise UsageError("two states of the card have the same solvent state X: "
                             "their anneals removed the same solvent")
        _check_between(between)
        return cls(kinetics, X, laws, labels, Tg, between=between, monotone=monotone,
                   anneal_T=anneal_T, sd=_StatesSd(cards))

    @property
    def exponent(self) -> float:
        """p of the law between the states: μ^p linear in X (0: ln μ)."""
        return INTERPOLATION_EXPONENTS[self.between]

    def with_law(self, between: str | None = None, monotone: bool | None = None
                 ) -> AnnealedMaterial:
        """The same states with another law between them, or the monotone property model."""
        if between is not None:
            _check_between(between)
        return dataclasses.replace(
            self, between=self.between if between is None else between,
            monotone=self.monotone if monotone is None else monotone)

    def ln_mu_states(self, T) -> np.ndarray:
        """ln μ_k(T), μ in Pa s, of every state in X order, (K, len(T)): as measured, or the
        monotone fit of them (``monotone``)."""
        T = np.atleast_1d(np.asarray(T, dtype=float))
        ln_mu = np.stack([law.ln_viscosity(T) for law in self.laws])
        if not self.monotone:
            return ln_mu
        return monotone_states(ln_mu, 1.0 / np.maximum(self.sd(T), MONOTONE_SD_FLOOR) ** 2)

    def law(self, mode: str) -> FlowLaw:
        """The fixed flow law of ``mode`` ``"none"`` (the card) or ``"full"`` (the last state)."""
        if mode not in ("none", "full"):
            raise UsageError(f"a fixed law is 'none' or 'full', not {mode!r}")
        return self.laws[0] if mode == "none" else self.laws[-1]

    def fully_annealed(self, card: dict) -> dict:
        """The card's state of highest X (``--annealing full``), as a card of its two
        sections: the material whose own uncertainties make the bands of that mode."""
        state = next(s for s in read(card).states() if s.label == self.labels[-1]).card.doc
        return {"surface": state.get("surface", {}),
                "viscoelastic": state.get("viscoelastic", {})}

    def ln_rate(self, T, X) -> np.ndarray:
        """ln(γ(X)/μ(T, X)), γ/μ in m/s: γ linear and μ^p linear in X between the states."""
        T, X = np.broadcast_arrays(np.asarray(T, dtype=float), np.asarray(X, dtype=float))
        shape, T = T.shape, T.ravel()
        k, w = self.interval(X.ravel())
        ln_mu = self.ln_mu_states(T)                                    # (states, points)
        gamma = np.array([law.gamma for law in self.laws])
        cols = np.arange(T.size)
        ln = ln_mu_between(ln_mu[k, cols], ln_mu[k + 1, cols], w, self.exponent)
        g = gamma[k] + (gamma[k + 1] - gamma[k]) * w
        return (np.log(g) - ln).reshape(shape)

    def interval(self, X) -> tuple[np.ndarray, np.ndarray]:
        """The interval k between states of each X (clipped to the states' range) and its
        weight w there, 0 at state k and 1 at state k + 1."""
        states = np.asarray(self.X)
        X = np.clip(np.asarray(X, dtype=float), states[0], states[-1])
        k = np.clip(np.searchsorted(states, X, side="right") - 1, 0, states.size - 2)
        return k, (X - states[k]) / (states[k + 1] - states[k])

    def held(self, which: str) -> _HeldState:
        """The film held at its first (``none``) or last (``full``) state, as a rate law of
        :meth:`~plgafit.healing.history.TemperatureHistory.time_at`: the extremes of this
        property model (for ``monotone``, the fitted end states)."""
        if which not in ("none", "full"):
            raise UsageError(f"an end state is 'none' or 'full', not {which!r}")
        return _HeldState(self, self.X[0] if which == "none" else self.X[-1])

    def check(self, history: TemperatureHistory) -> list[str]:
        """Where the coupled prediction is not trustworthy along ``history``, in words."""
        notes = []
        Tmin = min(history.temperatures)
        below = [f"{lab} (Tg {tg - ZERO_CELSIUS:.1f} °C)" for lab, tg in
                 zip(self.labels, self.Tg, strict=True) if tg is not None and Tmin < tg]
        if below:
            notes.append(f"the history reaches {Tmin - ZERO_CELSIUS:.1f} °C, below the Tg of "
                         f"{', '.join(below)}: those states' laws are extrapolated below Tg")
        return notes

    def time_at(self, history: TemperatureHistory, xi_target) -> np.ndarray:
        """Times (s) at which ξ(t) = ∫ γ(X)/μ(T, X) dt reaches each target (m), with X(t) the
        solvent state along ``history`` (Eq. 14 kinetics): the coupled prediction (§1.4).

        One row of the coupled integrator (:func:`plgafit.healing.material.coupled.times`),
        the one the bands' draws use, on pieces of ratio
        :data:`~plgafit.healing.material.coupled.RATIO_ONE` cut at every kink of the
        integrand: the history's breakpoints and the times X(t) passes a state (where the
        interpolation in X turns), so each piece is smooth.

        Raises
        ------
        HealingError
            Where a target is not reached within
            :data:`~plgafit.healing.material.coupled.T_MAX`.
        """
        targets = np.atleast_1d(np.asarray(xi_target, dtype=float))
        if not np.all(np.isfinite(targets) & (targets > 0)):
            raise UsageError("reduced times must be finite and > 0")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExtrapolationWarning)
            passes = history.time_at(self.kinetics, -np.log1p(-np.asarray(self.X[1:])))
            a, b = coupled.pieces(history, coupled.RATIO_ONE, passes)
            out = coupled.times(_OneMaterial(self), targets, history, a, b)[0]
        late = ~np.isfinite(out)
        if late.any():
            raise HealingError(f"the coupled prediction does not reach ξ = "
                               f"{targets[late][0]:.3g} m within {coupled.T_MAX:.0e} s")
        return out


@dataclass(frozen=True)
class _HeldState:
    """γ/μ(T) of an :class:`AnnealedMaterial` at a fixed X: a rate law with ``rate(T)``."""

    material: AnnealedMaterial
    X: float

    def rate(self, T) -> np.ndarray:
        return np.exp(self.material.ln_rate(T, self.X))

    def check_range(self, T) -> None:
        """The states' laws warn for themselves when the coupled prediction runs."""


class _OneMaterial:
    """An :class:`AnnealedMaterial` as one row of the coupled integrator
    (:class:`plgafit.healing.material.coupled.Rows`)."""

    def __init__(self, material: AnnealedMaterial) -> None:
        self.material = material
        self.Xk = np.asarray([material.X], dtype=float)
        self.gam = np.asarray([[law.gamma for law in material.laws]], dtype=float)
        self.exponent = np.asarray([[material.exponent]])

    def ln_A(self, T) -> np.ndarray:
        T = np.asarray(T, dtype=float)
        return np.atleast_2d(ln_tau(T, *self.material.kinetics.rate_law))

    def ln_mu(self, T) -> np.ndarray:
        T = np.asarray(T, dtype=float)
        if T.ndim == 1:
            return self.material.ln_mu_states(T)[None]
        return self.material.ln_mu_states(T.ravel()).reshape(-1, *T.shape).swapaxes(0, 1)

    def exposure(self, history, t) -> np.ndarray:
        """∫A dt from 0 to each time ``t``, exact for holds and by the history's own quadrature
        of ramps (:meth:`~plgafit.healing.history.TemperatureHistory.integral`)."""
        return np.atleast_2d(history.integral(self.material.kinetics, t))

    def subset(self, rows) -> _OneMaterial:
        return self


def annealing_mode(card: dict | None, mode: str | None = None
                   ) -> tuple[str, AnnealedMaterial | None]:
    """The annealing mode of a prediction and the card's annealed material (None without
    states): ``mode`` as asked, by default ``coupled`` for a card with annealed states and
    ``none`` otherwise. The one dispatch that heal, the bands, the report and design share.

    Raises
    ------
    UsageError
        For a mode other than none, full and coupled, or full or coupled without states.
    """
    from plgafit.vocabulary import ANNEALING_MODES

    if mode is not None and mode not in ANNEALING_MODES:
        raise UsageError(f"--annealing is {', '.join(ANNEALING_MODES)}, not {mode!r}")
    if card is None or not read(card).states():
        if mode not in (None, "none"):
            raise UsageError(f"--annealing {mode}: " + (
                "it needs a --card with annealed states" if card is None else
                "the card holds no annealed states (plgafit card --annealed)"))
        return "none", None
    return mode or "coupled", AnnealedMaterial.from_card(card)


class _StatesSd:
    """σ of each state's ln μ(T), first order from its card's stated uncertainties
    (:meth:`~plgafit.healing.uncertainty.inputs.MaterialUncertainty.ln_mu_sd`), read when
    first asked: a card without them still heals, and only the monotone model and the
    monotonicity check need them.

    Raises
    ------
    CardError
        When asked, for a state whose card lacks what an uncertainty needs.
    """

    def __init__(self, cards: tuple) -> None:
        self.cards, self._models = cards, None

    def __call__(self, T) -> np.ndarray:
        if self._models is None:
            self._models = tuple(material_uncertainty(c) for c in self.cards)
        return np.stack([m.ln_mu_sd(T) for m in self._models])


def _check_between(between: str) -> None:
    if between not in INTERPOLATION_EXPONENTS:
        raise UsageError(f"the law between states is one of "
                         f"{', '.join(INTERPOLATION_EXPONENTS)}, not {between!r}")


def _tg(view) -> float | None:
    """The E'' peak Tg (K) of a card or state, if measured."""
    q = view.find("/thermal/Tg/loss_modulus_peak")
    return None if q is None else q.value
