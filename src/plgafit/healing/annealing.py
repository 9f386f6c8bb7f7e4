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

import math
import warnings
from dataclasses import dataclass

import numpy as np

from plgafit.card import arrhenius_parameters
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import ExtrapolationWarning, HealingError, UsageError
from plgafit.healing.history import LN_VISCOSITY_MAX, TemperatureHistory
from plgafit.models.arrhenius import ln_tau

__all__ = ["SolventKinetics"]


@dataclass(frozen=True)
class SolventKinetics:
    """Eq. 14 along a history: the escapable solvent C1 and its escape rate A(T).

    Parameters
    ----------
    C1
        Mass fraction of solvent that escapes (Eq. 14's plateau), 1.
    rate_law
        (signed Q [J/mol], ln A(T_ref) [ln 1/s], T_ref [K]) of A(T): Q enters with the sign −1
        of a rate (:func:`plgafit.card.arrhenius_parameters`).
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
    def from_card(cls, card: dict) -> SolventKinetics:
        """C1 and the Arrhenius group of A from the card's ``solvent`` section."""
        try:
            solvent = card["solvent"]
            C1, group = solvent["C1"]["value"], solvent["rate"]
        except KeyError as exc:
            raise UsageError(f"the card lacks {exc.args[0]!r}: the solvent state needs "
                             "/solvent/C1 and /solvent/rate (isothermal TGA)") from None
        return cls(C1=C1, rate_law=arrhenius_parameters(group),
                   T_range=tuple(group.get("T_range") or ()) or None)

    def rate(self, T) -> np.ndarray:
        """A(T), 1/s, in log space.

        Raises
        ------
        HealingError
            Where ln A lies beyond ±:data:`~plgafit.healing.history.LN_VISCOSITY_MAX` (a law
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
            warnings.warn(f"{self.name} evaluated at {T.min() - ZERO_CELSIUS:.2f}-"
                          f"{T.max() - ZERO_CELSIUS:.2f} °C, outside its fitted range "
                          f"{lo - ZERO_CELSIUS:.2f}-{hi - ZERO_CELSIUS:.2f} °C",
                          ExtrapolationWarning, stacklevel=3)

    def lost(self, history: TemperatureHistory, t) -> np.ndarray:
        """X(t): the fraction of the escapable solvent lost by time(s) t (s) along ``history``."""
        return -np.expm1(-history.integral(self, t))

    def solvent_left(self, history: TemperatureHistory, t) -> np.ndarray:
        """C1 (1 − X(t)): the mass fraction of escapable solvent still in the film."""
        return self.C1 * np.exp(-history.integral(self, t))

    def state_of_anneal(self, hours: float, T: float) -> float:
        """X after an anneal of ``hours`` at ``T`` (K): 1 − exp(−A(T) · 3600 hours)."""
        if not (math.isfinite(hours) and hours >= 0):
            raise UsageError(f"an anneal lasts a finite time >= 0 h, not {hours!r}")
        self.check_range(T)
        return float(-math.expm1(-float(self.rate(T)) * 3600.0 * hours))
