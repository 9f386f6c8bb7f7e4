"""The flow laws of healing: γ/μ(T), with μ the shear viscosity (PHYSICS.md §1, §5).

From a card, μ(T) = (E_s τ_1 + E_r τ_m)/3 of Eq. 13 (:class:`ShearViscosity`), not the card's
uniaxial η_m = E_m τ_m, which would make healing three times too slow against an FE code fed the
exported Prony series; given directly, an Arrhenius law (:class:`ArrheniusViscosity`, Eq. 2);
or a fixed rate γ/μ. Every law is evaluated in log space: ``eta0 exp(Q/RT)`` is never formed
from a 1e-32 prefactor and a 1e32 exponential. :mod:`plgafit.healing.history` integrates a law
along a temperature history.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from plgafit.card.reader import read
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import ExtrapolationWarning, HealingError, UsageError
from plgafit.healing.history import celsius_span
from plgafit.models.arrhenius import ln_tau, ln_tau_from_prefactor
from plgafit.models.viscoelastic import ln_shear_viscosity, viscous_weight

__all__ = ["GAMMA_RANGE", "LN_VISCOSITY_MAX", "Q_RANGE", "RATE_RANGE", "ArrheniusViscosity",
           "FlowLaw", "ShearViscosity", "ShiftedViscosity"]

#: Temperatures this far (K) outside the fitted range do not count as extrapolation.
_T_MARGIN = 0.5
#: Plausible temperatures of a law: its fitted range widened by this much (K); beyond it the
#: CLI refuses unless asked (BAD_INPUTS.md V12: 323 read as °C is not a PLGA temperature).
PLAUSIBLE_MARGIN = 20.0
#: Plausible temperatures (K) of a law without a fitted range: PLGA from −50 °C to 200 °C.
PLAUSIBLE_DEFAULT = (223.15, 473.15)
#: Largest |ln μ| (μ in Pa s) a healing time is computed from: e^±690 keeps μ, γ/μ and the
#: times within a double (up to e^709), with the margin of γ and of the geometry.
LN_VISCOSITY_MAX = 690.0


def _check_T(T) -> np.ndarray:
    T = np.asarray(T, dtype=float)
    if np.any(T <= 0) or not np.all(np.isfinite(T)):
        raise UsageError("temperatures must be finite and above 0 K")
    return T


@dataclass(frozen=True)
class ArrheniusViscosity:
    """A shear viscosity given directly: η(T) = η_ref exp((Q/R)(1/T − 1/T_ref)), Pa s.

    For a viscosity known from elsewhere (``--eta0 --Q``): it must be the shear (Stokes)
    viscosity of paper Eqs. 5 and 7, not the uniaxial η_m = E_m τ_m of Eq. 2, which is three
    times larger (PHYSICS.md §5).
    """

    ln_ref: float
    Q: float
    T_ref: float
    T_range: tuple[float, float] | None = None
    #: Where the law comes from, for messages.
    where: str = "the viscosity law given (eta0 and Q)"
    name: str = "eta"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.Q) and math.isfinite(self.ln_ref) and self.T_ref > 0):
            raise UsageError("the viscosity law needs finite Q, ln eta_ref and T_ref > 0")

    def ln(self, T) -> np.ndarray:
        """ln η(T), η in Pa s."""
        return ln_tau(_check_T(T), self.Q, self.ln_ref, self.T_ref)

    def describe(self) -> str:
        """What this viscosity is, for outputs."""
        return (f"shear viscosity eta = eta0 exp(Q/RT) as given, Q = {self.Q / 1e3:.4g} kJ/mol")


@dataclass(frozen=True)
class ShearViscosity:
    """μ(T) of the paper's material model (Eq. 13) from a material card, Pa s.

    μ = ∫₀^∞ G(t) dt = (E_s τ_1 + E_r τ_m)/3 with τ_1 = (1/τ_s + 1/τ_m)^-1: the shear viscosity
    of an incompressible film (ν = 1/2, G = E/3), the μ that an FE code computes from the
    exported Prony series (:func:`plgafit.models.viscoelastic.ln_shear_viscosity`). Without
    an SLS arm (``E_s`` = 0, a card with stress relaxation only) μ = E_r τ_m/3 = η_m/3, about
    1.4-3 % low between 37 and 50 °C.

    Parameters
    ----------
    E_s, E_r
        Moduli, Pa.
    tau_m, tau_s
        (Q [J/mol], ln τ(T_ref) [ln s], T_ref [K]) of each Arrhenius law; ``tau_s`` None
        without the arm.
    T_range
        Fitted range of τ_m, K (μ is τ_m's law but for the 1-3 % of the arm).
    """

    E_s: float
    E_r: float
    tau_m: tuple[float, float, float]
    tau_s: tuple[float, float, float] | None = None
    T_range: tuple[float, float] | None = None
    name: str = "mu"
    #: Where the law comes from, for messages (the card's JSON pointers).
    where: str = "the card's groups /viscoelastic/tau_m and /viscoelastic/tau_s"

    def ln(self, T) -> np.ndarray:
        """ln μ(T), μ in Pa s."""
        T = _check_T(T)
        ln_s = None if self.tau_s is None else ln_tau(T, *self.tau_s)
        return ln_shear_viscosity(self.E_s, self.E_r, ln_s, ln_tau(T, *self.tau_m))

    def arm_share(self, T) -> np.ndarray:
        """The SLS arm's share of μ(T), E_s τ_1/(E_s τ_1 + E_r τ_m) (0 without the arm)."""
        T = _check_T(T)
        if self.tau_s is None:
            return np.zeros(T.shape)
        weight = viscous_weight(self.E_s, self.E_r, ln_tau(T, *self.tau_s),
                                ln_tau(T, *self.tau_m))
        return 1.0 - self.E_r / weight

    def describe(self) -> str:
        """What this viscosity is, for outputs."""
        arm = ("E_s tau_1 + E_r tau_m" if self.tau_s is not None
               else "E_r tau_m (no SLS arm in the card: low by its share, 1-3 % for dry "
               "PLGA at 37-50 °C, more where the arm is slower)")
        return (f"mu = ({arm})/3, the shear viscosity of Eq. 13 with G = E/3 (incompressible, "
                "nu = 0.5), from the card's groups")


@dataclass(frozen=True)
class ShiftedViscosity:
    """μ(T) = a_T(T) μ(T_ref) of the card's general model (PHYSICS.md §6), Pa s.

    μ(T_ref) = f Σ M_i τ_i is the integral of the shear relaxation modulus of the card's Prony
    series (f = G/M); every time of a thermorheologically simple material scales by a_T, and
    so does μ. ``shift`` is a :class:`plgafit.models.shift.ShiftFunction`.
    """

    ln_ref: float
    shift: object
    T_range: tuple[float, float] | None = None
    name: str = "mu"
    where: str = "the card's /viscoelastic/mu and /viscoelastic/shift"

    def ln(self, T) -> np.ndarray:
        """ln μ(T), μ in Pa s."""
        return self.ln_ref + self.shift.ln_aT(_check_T(T))

    def describe(self) -> str:
        """What this viscosity is, for outputs."""
        return (f"mu = a_T(T) mu(T_ref): the shear viscosity of the card's Prony series at "
                f"{self.shift.T_ref:.2f} K, shifted by its {self.shift.law} law")


#: Plausible material values, one rule for the library and every command (BAD_INPUTS.md V12,
#: V15): a surface tension as the card schema bounds it (1 mN/m to 1 N/m), an activation energy
#: of 0-2000 kJ/mol, and a fixed rate γ/μ that gives healing times a float holds.
GAMMA_RANGE = (1e-3, 1.0)
Q_RANGE = (0.0, 2e6)
RATE_RANGE = (1e-200, 1e200)


def _check_range(value: float, span: tuple[float, float], what: str, unit: str) -> None:
    lo, hi = span
    if not (math.isfinite(value) and lo <= value <= hi):
        raise UsageError(f"{what} {value!r} is outside the plausible range {lo:g}-{hi:g} {unit}")


@dataclass(frozen=True)
class FlowLaw:
    """γ/μ(T): a surface tension and a shear viscosity law, or a fixed rate γ/μ.

    Parameters
    ----------
    gamma
        Surface tension, N/m (None for a fixed ``gamma_over_eta``).
    viscosity
        The shear viscosity law: :class:`ShearViscosity` (from a card) or
        :class:`ArrheniusViscosity` (given directly).
    gamma_over_eta
        A fixed γ/μ, m/s, for a rate known directly.
    """

    #: The plausible ranges it holds its inputs to, (low, high, SI unit), for the CLI's
    #: options too.
    RANGES: ClassVar[dict] = {"gamma": (*GAMMA_RANGE, "N/m"), "Q": (*Q_RANGE, "J/mol"),
                              "gamma_over_eta": (*RATE_RANGE, "m/s")}

    gamma: float | None = None
    viscosity: ArrheniusViscosity | ShearViscosity | ShiftedViscosity | None = None
    gamma_over_eta: float | None = None

    def __post_init__(self) -> None:
        if self.gamma_over_eta is not None:
            _check_range(self.gamma_over_eta, RATE_RANGE, "gamma/eta", "m/s")
            return
        if self.gamma is None or self.viscosity is None:
            raise UsageError("a flow law needs gamma and a viscosity (or a fixed gamma/eta)")
        _check_range(self.gamma, GAMMA_RANGE, "gamma", "N/m")

    @classmethod
    def from_prefactor(cls, gamma: float, eta0: float, Q: float) -> FlowLaw:
        """η = η0 exp(Q/RT) (paper Eq. 1), a shear viscosity, centred internally at 300 K."""
        if not (eta0 > 0 and math.isfinite(eta0)):
            raise UsageError(f"eta0 must be a positive viscosity in Pa s, not {eta0!r}")
        _check_range(Q, Q_RANGE, "Q", "J/mol")
        T_ref = 300.0
        return cls(gamma=gamma, viscosity=ArrheniusViscosity(
            ln_ref=ln_tau_from_prefactor(T_ref, Q, math.log(eta0)), Q=Q, T_ref=T_ref))

    @classmethod
    def from_rate_prefactor(cls, gamma_over_eta0: float, Q: float) -> FlowLaw:
        """γ/η = (γ/η0) exp(−Q/RT), η the shear viscosity: the paper's wet-film fit
        (γ/η0 = 7.9e21 m/s, §3.3, fitted through the normalised times of Fig. 4a)."""
        if not (gamma_over_eta0 > 0 and math.isfinite(gamma_over_eta0)):
            raise UsageError(f"gamma/eta0 must be positive, not {gamma_over_eta0!r}")
        _check_range(Q, Q_RANGE, "Q", "J/mol")
        T_ref = 300.0
        # γ = 1 N/m as a scale: only the ratio enters the flow.
        return cls(gamma=1.0, viscosity=ArrheniusViscosity(
            ln_ref=ln_tau_from_prefactor(T_ref, Q, -math.log(gamma_over_eta0)), Q=Q,
            T_ref=T_ref))

    @classmethod
    def from_card(cls, card) -> FlowLaw:
        """γ from ``surface.gamma`` and μ(T) from the card's E_s, E_r, τ_s and τ_m groups.

        μ is the shear viscosity (:class:`ShearViscosity`), not the card's uniaxial
        ``eta_m`` = 3 μ_m (PHYSICS.md §5). Without E_s or τ_s the SLS arm is left out.
        ``card`` is a card's JSON object or its :class:`plgafit.card.reader.Card` view.

        Raises
        ------
        CardError
            Listing every pointer healing needs that the card lacks.
        """
        view = read(card)
        if view.model == "spectrum":
            g = view.general("healing")
            if g.mu is None:
                raise HealingError(
                    f"{view.where}: the card's material is a solid (equilibrium modulus "
                    f"{g.E_inf:.4g} Pa > 0): a pore heals only down to the depth where it "
                    "balances the capillary stress (the plateau of PHYSICS.md §1), and it has "
                    "no viscosity to heal by")
            return cls(gamma=g.gamma.value, viscosity=ShiftedViscosity(
                math.log(g.mu.value), g.shift, T_range=g.shift_T_range))
        m = view.material("healing")
        return cls(gamma=m.gamma.value, viscosity=ShearViscosity(
            E_s=m.E_s.value if m.arm else 0.0, E_r=m.E_r.value, tau_m=m.tau_m.law(),
            tau_s=m.tau_s.law() if m.arm else None, T_range=m.tau_m.T_range))

    @property
    def T_range(self) -> tuple[float, float] | None:
        """Temperatures (K) of the data the viscosity was fitted to, if known."""
        return None if self.viscosity is None else self.viscosity.T_range

    def plausible_range(self) -> tuple[float, float] | None:
        """Temperatures (K) at which this law may be evaluated without ``--extrapolate``.

        The fitted range widened by :data:`PLAUSIBLE_MARGIN`, or :data:`PLAUSIBLE_DEFAULT`
        without one; None for a fixed rate (no temperature dependence).
        """
        if self.viscosity is None:
            return None
        if self.T_range is None:
            return PLAUSIBLE_DEFAULT
        lo, hi = self.T_range
        return lo - PLAUSIBLE_MARGIN, hi + PLAUSIBLE_MARGIN

    def plausible_range_text(self) -> str:
        """Where :meth:`plausible_range` comes from, in words."""
        if self.T_range is None:
            return "PLGA between -50 and 200 °C: no fitted range given"
        return f"the fitted range widened by {PLAUSIBLE_MARGIN:g} K"

    def ln_viscosity(self, T) -> np.ndarray:
        """ln of the shear viscosity (Pa s) at T (K); for a fixed rate, ln(1/rate) with γ = 1."""
        if self.viscosity is None:
            return np.full_like(_check_T(T), -math.log(self.gamma_over_eta))
        return self.viscosity.ln(T)

    def rate(self, T) -> np.ndarray:
        """γ/μ at temperature(s) T (K), m/s, in log space.

        Raises
        ------
        HealingError
            Where ln μ lies beyond ±:data:`LN_VISCOSITY_MAX`: a viscosity law extrapolated so
            far that μ, and the healing time, leave the range of a double (0 s or infinity).
        """
        T = _check_T(T)
        if self.gamma_over_eta is not None:
            return np.full_like(T, self.gamma_over_eta)
        ln_mu = np.asarray(self.viscosity.ln(T), dtype=float)
        bad = ~(np.abs(ln_mu) <= LN_VISCOSITY_MAX)
        if np.any(bad):
            i = np.flatnonzero(np.broadcast_to(bad, np.shape(T)))[0]
            T_bad, ln_bad = np.ravel(T)[i], np.ravel(np.broadcast_to(ln_mu, np.shape(T)))[i]
            raise HealingError(
                f"the shear viscosity at {T_bad - ZERO_CELSIUS:.4g} °C is e^{ln_bad:.4g} Pa s, "
                f"beyond e^±{LN_VISCOSITY_MAX:g}: the viscosity law overflows there, and no "
                f"healing time can be computed (check {self.viscosity.where})")
        return np.exp(math.log(self.gamma) - ln_mu)

    def describe(self) -> dict:
        """The material of the run, for outputs (JSON-safe)."""
        if self.viscosity is None:
            return {"gamma_over_viscosity_m_per_s": self.gamma_over_eta,
                    "viscosity": "shear viscosity (a fixed gamma/eta given)"}
        return {"viscosity": self.viscosity.name, "definition": self.viscosity.describe(),
                "gamma_N_per_m": self.gamma}

    def check_range(self, T) -> None:
        """Warn when T lies outside the temperatures the viscosity law was fitted to.

        The range is that of the measured temperatures; a margin of 0.5 K (the step to which
        the loaders round a hold's nominal temperature) keeps a set point such as 65 °C from
        warning against a hold measured at 64.96 °C.
        """
        if not self.extrapolated(T):
            return
        import warnings

        lo, hi = self.T_range
        warnings.warn(f"{self.viscosity.name} evaluated at {celsius_span(T)}, outside its "
                      f"fitted range {celsius_span([lo, hi])}", ExtrapolationWarning,
                      stacklevel=3)

    def extrapolated(self, T) -> bool:
        """Whether any of T (K) lies more than 0.5 K outside the law's fitted range."""
        if self.T_range is None:
            return False
        T = np.atleast_1d(np.asarray(T, dtype=float))
        lo, hi = self.T_range
        return bool(T.min() < lo - _T_MARGIN or T.max() > hi + _T_MARGIN)
