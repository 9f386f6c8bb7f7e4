"""Material laws and temperature histories, reduced to one number: ξ(t) = ∫ γ/μ dt.

Stokes flow is quasi-static and linear in γ/μ, so the shape of a healing pore depends on time
only through the reduced time ξ(t) = ∫₀ᵗ γ(t′)/μ(T(t′)) dt′ (a length, m; PHYSICS.md §3). One
dimensionless solution per geometry serves every temperature and every history: this module
computes ξ(t) and its inverse t(ξ) for isothermal holds, steps, ramps and tabulated histories.

μ is the **shear** viscosity (PHYSICS.md §1, §5): from a card, μ(T) = (E_s τ_1 + E_r τ_m)/3 of
Eq. 13 (:class:`ShearViscosity`), not the card's uniaxial η_m = E_m τ_m, which would make
healing three times too slow against an FE code fed the exported Prony series. Every law is
evaluated in log space: ``eta0 exp(Q/RT)`` is never formed from a 1e-32 prefactor and a 1e32
exponential.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from plgafit.card.reader import read
from plgafit.constants import MAX_TIME, ZERO_CELSIUS
from plgafit.errors import ExtrapolationWarning, HealingError, LoaderError, UsageError
from plgafit.io.history import read_history
from plgafit.models.arrhenius import ln_tau, ln_tau_from_prefactor
from plgafit.models.viscoelastic import ln_shear_viscosity

__all__ = ["ArrheniusViscosity", "FlowLaw", "ShearViscosity", "TemperatureHistory"]

#: Temperatures this far (K) outside the fitted range do not count as extrapolation.
_T_MARGIN = 0.5
#: Plausible temperatures of a law: its fitted range widened by this much (K); beyond it the
#: CLI refuses unless asked (BAD_INPUTS.md V12: 323 read as °C is not a PLGA temperature).
PLAUSIBLE_MARGIN = 20.0
#: Plausible temperatures (K) of a law without a fitted range: PLGA from −50 °C to 200 °C.
PLAUSIBLE_DEFAULT = (223.15, 473.15)
# Gauss-Legendre nodes for the quadrature of ramps (see _partial).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


#: Hottest breakpoint a history may have, K: a polymer film is ash long before 2000 K, and the
#: bound keeps 1/T and the ramp quadrature away from overflow.
MAX_TEMPERATURE = 2000.0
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

    def describe(self) -> str:
        """What this viscosity is, for outputs."""
        arm = ("E_s tau_1 + E_r tau_m" if self.tau_s is not None
               else "E_r tau_m (no SLS arm in the card: 1-3 % low)")
        return (f"mu = ({arm})/3, the shear viscosity of Eq. 13 with G = E/3 (incompressible, "
                "nu = 0.5), from the card's groups")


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
    viscosity: ArrheniusViscosity | ShearViscosity | None = None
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
        m = read(card).material("healing")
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


def celsius_span(T) -> str:
    """Temperatures (K) as "40.00 °C" or "40.00-70.00 °C" (never "40.00-40.00 °C")."""
    T = np.atleast_1d(np.asarray(T, dtype=float)) - ZERO_CELSIUS
    lo, hi = float(T.min()), float(T.max())
    return f"{lo:.2f} °C" if f"{lo:.2f}" == f"{hi:.2f}" else f"{lo:.2f}-{hi:.2f} °C"


@dataclass(frozen=True)
class TemperatureHistory:
    """T(t) as a piecewise-linear function of time: holds, steps, ramps or a table.

    ``times`` (s, starting at 0, increasing) and ``temperatures`` (K) are the breakpoints; after
    the last one the temperature stays at its last value. A step is two breakpoints at the same
    time.
    """

    times: tuple[float, ...]
    temperatures: tuple[float, ...]

    def __post_init__(self) -> None:
        try:
            t = np.asarray(self.times, dtype=float)
            T = np.asarray(self.temperatures, dtype=float)
        except (TypeError, ValueError):
            raise UsageError("history times and temperatures must be numbers (s and K), not "
                             f"{type(self.times).__name__} and "
                             f"{type(self.temperatures).__name__}") from None
        if t.ndim != 1 or T.ndim != 1:
            raise UsageError(f"history times and temperatures are sequences of breakpoints, "
                             f"not arrays of shape {t.shape} and {T.shape}")
        if t.size == 0 or t.size != T.size:
            raise UsageError("a temperature history needs as many times as temperatures")
        if t[0] != 0.0 or np.any(np.diff(t) < 0) or not np.all(np.isfinite(t)):
            raise UsageError("history times must start at 0 s and never decrease")
        if t[-1] > MAX_TIME:
            raise UsageError(f"history times must be at most {MAX_TIME:g} s (about 30,000 "
                             f"years); found {t[-1]:.4g} s")
        bad = ~((T > 0) & (T <= MAX_TEMPERATURE))
        if np.any(bad):
            raise UsageError(f"history temperatures must be finite and in (0, "
                             f"{MAX_TEMPERATURE:g}] K; found {T[bad][0]:.4g} K")

    @classmethod
    def read(cls, path) -> TemperatureHistory:
        """The history in a CSV of ``time [unit]``, ``temperature [unit]`` breakpoints.

        Raises
        ------
        LoaderError
            For a file :func:`plgafit.io.history.read_history` refuses, or breakpoints that are
            not a history (times not starting at 0 or decreasing, temperatures at or below 0 K).
        """
        times, temperatures = read_history(path)
        try:
            return cls(tuple(times.tolist()), tuple(temperatures.tolist()))
        except UsageError as exc:
            raise LoaderError(path, str(exc)) from None

    @classmethod
    def isothermal(cls, T: float) -> TemperatureHistory:
        """A hold at T (K) for ever."""
        return cls((0.0,), (float(T),))

    @classmethod
    def steps(cls, segments: list[tuple[float, float]]) -> TemperatureHistory:
        """Holds ``[(duration_s, T_K), ...]``, the last held for ever."""
        if len(segments) == 0:
            raise UsageError("TemperatureHistory.steps: segments is empty; give at least one "
                             "(duration_s, T_K) hold")
        times, temps, t = [], [], 0.0
        for duration, T in segments:
            times += [t, t + duration]
            temps += [T, T]
            t += duration
        return cls(tuple(times[:-1]), tuple(temps[:-1])) if len(segments) > 1 else \
            cls.isothermal(segments[0][1])

    @classmethod
    def ramp(cls, T0: float, rate: float, T1: float) -> TemperatureHistory:
        """From T0 at ``rate`` (K/s) to T1 (K), then held."""
        if rate == 0 or (T1 - T0) / rate < 0:
            raise UsageError("the ramp rate must take T0 to T1")
        return cls((0.0, (T1 - T0) / rate), (float(T0), float(T1)))

    def temperature(self, t) -> np.ndarray:
        """T(t), K."""
        return np.interp(np.asarray(t, dtype=float), self.times, self.temperatures)

    def _segment_integrals(self, law: FlowLaw) -> np.ndarray:
        """∫ γ/μ dt over each breakpoint interval (see :func:`_partial`).

        Segments spanning at most 1 K (holds, and the small steps of a logged history) are
        integrated together, by the same 16-point rule as :func:`_partial`; only wider ramps
        are cut into pieces one at a time, so a logged history of 10⁶ breakpoints costs one
        vectorised pass.
        """
        t = np.asarray(self.times, dtype=float)
        T = np.asarray(self.temperatures, dtype=float)
        if t.size < 2:
            return np.zeros(0)
        a, b, Ta, Tb = t[:-1], t[1:], T[:-1], T[1:]
        half = 0.5 * (b - a)
        T_nodes = 0.5 * (Ta + Tb)[:, None] + 0.5 * (Tb - Ta)[:, None] * _GL_X[None, :]
        out = half * (law.rate(T_nodes) @ _GL_W)
        for k in np.flatnonzero(np.abs(Tb - Ta) > 1.0):
            out[k] = _partial(law, a[k], Ta[k], b[k], Tb[k], b[k])
        return out

    def _cumulative(self, law: FlowLaw) -> tuple[np.ndarray, np.ndarray]:
        """Breakpoint times and ξ at each breakpoint (warning if η is extrapolated)."""
        law.check_range(self.temperatures)
        cum = np.concatenate([[0.0], np.cumsum(self._segment_integrals(law))])
        return np.asarray(self.times), cum

    def xi(self, law: FlowLaw, t) -> np.ndarray:
        """ξ(t) = ∫₀ᵗ γ/μ dt, m."""
        return self.integral(law, t)

    def integral(self, law, t) -> np.ndarray:
        """∫₀ᵗ r(T(t′)) dt′ of any rate law with ``rate(T)`` and ``check_range(T)``: γ/μ of a
        :class:`FlowLaw` (ξ, m), or the solvent escape rate A(T) of Eq. 14
        (:class:`plgafit.healing.annealing.SolventKinetics`, dimensionless)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        knots, cum = self._cumulative(law)
        out = np.empty_like(t)
        for i, ti in enumerate(t):
            k = int(np.searchsorted(knots, ti, side="right")) - 1
            k = max(k, 0)
            if k >= knots.size - 1:
                out[i] = cum[-1] + law.rate(self.temperatures[-1]) * (ti - knots[-1])
            else:
                out[i] = cum[k] + _partial(law, knots[k], self.temperatures[k],
                                           knots[k + 1], self.temperatures[k + 1], ti)
        return out

    def time_at(self, law: FlowLaw, xi_target) -> np.ndarray:
        """Inverse of :meth:`xi`: the time (s) at which ξ reaches each target (m).

        Targets past the last breakpoint, where the temperature is held, and targets inside a
        hold are solved in closed form; targets inside a ramp by :func:`_solve_in_ramp`,
        vectorised over all the targets of the ramp (a population's pores share one pass).
        """
        targets = np.atleast_1d(np.asarray(xi_target, dtype=float))
        knots, cum = self._cumulative(law)
        temps = np.asarray(self.temperatures, dtype=float)
        out = np.zeros_like(targets)
        tail = targets > cum[-1]
        if np.any(tail):
            out[tail] = knots[-1] + (targets[tail] - cum[-1]) / float(law.rate(temps[-1]))
        inside = np.flatnonzero((targets > 0) & ~tail)
        seg = np.searchsorted(cum, targets[inside]) - 1
        for k in np.unique(seg):
            rows = inside[seg == k]
            a, b, Ta, Tb = knots[k], knots[k + 1], temps[k], temps[k + 1]
            need = targets[rows] - cum[k]
            if Ta == Tb:
                out[rows] = a + need / float(law.rate(Ta))
            else:
                out[rows] = _solve_in_ramp(law, a, Ta, b, Tb, need)
        return out


def _solve_in_ramp(law: FlowLaw, a: float, Ta: float, b: float, Tb: float,
                   need: np.ndarray) -> np.ndarray:
    """The times s in [a, b] at which ∫_a^s γ/μ dt = need, on the linear ramp (a, Ta)-(b, Tb).

    The ramp is cut into the 1 K pieces of :func:`_partial`, each integrated by 16-point
    Gauss-Legendre; a target is bracketed by its piece and solved there by Newton steps on the
    16-point integral of the piece's part (γ/μ changes by under 1.3x over a piece, so each step
    gains digits quadratically), all targets at once.
    """
    m = max(1, math.ceil(abs(Tb - Ta) / 1.0))
    edges = np.linspace(a, b, m + 1)
    half = 0.5 * np.diff(edges)
    nodes = (edges[:-1] + half)[:, None] + half[:, None] * _GL_X[None, :]
    slope = (Tb - Ta) / (b - a)
    pieces = half * (law.rate(Ta + slope * (nodes - a)) @ _GL_W)
    cum = np.concatenate([[0.0], np.cumsum(pieces)])
    p = np.clip(np.searchsorted(cum, need) - 1, 0, m - 1)
    start, left = edges[p], need - cum[p]
    s = start + left / law.rate(Ta + slope * (start - a))
    for _ in range(_NEWTON_STEPS):
        s = np.clip(s, start, edges[p + 1])
        h = 0.5 * (s - start)
        x = (start + h)[:, None] + h[:, None] * _GL_X[None, :]
        F = h * (law.rate(Ta + slope * (x - a)) @ _GL_W) - left
        s = s - F / law.rate(Ta + slope * (s - a))
    return np.clip(s, edges[p], edges[p + 1])


#: Newton steps of :func:`_solve_in_ramp`: from a start within a factor 1.3 of the rate, six
#: steps reach rounding.
_NEWTON_STEPS = 6


def _partial(law: FlowLaw, a: float, Ta: float, b: float, Tb: float, t: float) -> float:
    """∫_a^t γ/μ dt on the linear segment from (a, Ta) to (b, Tb).

    Ramps are cut into pieces of at most 1 K, each integrated by 16-point Gauss-Legendre: over
    1 K, γ/μ changes by a factor e^(Q/RT²) ≈ 1.3 at most, which 16 points integrate to rounding.
    """
    if t <= a:
        return 0.0
    if b == a or Ta == Tb:
        return float(law.rate(Ta)) * (t - a)
    T_end = Ta + (Tb - Ta) * (t - a) / (b - a)
    m = max(1, math.ceil(abs(T_end - Ta) / 1.0))
    edges = np.linspace(a, t, m + 1)
    half = 0.5 * np.diff(edges)
    nodes = (edges[:-1] + half)[:, None] + half[:, None] * _GL_X[None, :]
    T = Ta + (Tb - Ta) * (nodes - a) / (b - a)
    return float(np.sum(half * (law.rate(T) @ _GL_W)))
