"""Material laws and temperature histories, reduced to one number: ξ(t) = ∫ γ/η dt.

Stokes flow is quasi-static and linear in γ/η, so the shape of a healing pore depends on time
only through the reduced time ξ(t) = ∫₀ᵗ γ(t′)/η(T(t′)) dt′ (a length, m; PHYSICS.md §3). One
dimensionless solution per geometry serves every temperature and every history: this module
computes ξ(t) and its inverse t(ξ) for isothermal holds, steps, ramps and tabulated histories.

η(T) is an Arrhenius law, always evaluated in log space (η = η_ref exp(Q/R (1/T − 1/T_ref))):
``eta0 exp(Q/RT)`` is never formed from a 1e-32 prefactor and a 1e32 exponential.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from plgafit.constants import R
from plgafit.errors import ExtrapolationWarning, UsageError

__all__ = ["FlowLaw", "TemperatureHistory"]

#: Temperatures this far (K) outside the fitted range do not count as extrapolation.
_T_MARGIN = 0.5
# Gauss-Legendre nodes for the quadrature of ramps (see _partial).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


@dataclass(frozen=True)
class FlowLaw:
    """γ/η(T): a surface tension and an Arrhenius viscosity, or a fixed rate γ/η.

    Parameters
    ----------
    gamma
        Surface tension, N/m (None for a fixed ``gamma_over_eta``).
    ln_eta_ref, Q, T_ref
        ln of η (Pa s) at ``T_ref`` (K), and the activation energy (J/mol).
    gamma_over_eta
        A fixed γ/η, m/s, for a rate known directly (then Q is ignored).
    T_range
        Temperatures of the data the law was fitted to, K; evaluating outside warns.
    """

    gamma: float | None = None
    ln_eta_ref: float | None = None
    Q: float = 0.0
    T_ref: float = 1.0
    gamma_over_eta: float | None = None
    T_range: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.gamma_over_eta is not None:
            if not (math.isfinite(self.gamma_over_eta) and self.gamma_over_eta > 0):
                raise UsageError(f"gamma/eta must be a positive rate in m/s, not "
                                 f"{self.gamma_over_eta!r}")
            return
        if self.gamma is None or self.ln_eta_ref is None:
            raise UsageError("a flow law needs gamma and eta (or a fixed gamma/eta)")
        if not (math.isfinite(self.gamma) and self.gamma > 0):
            raise UsageError(f"gamma must be a positive surface tension in N/m, not "
                             f"{self.gamma!r}")
        if not (math.isfinite(self.Q) and math.isfinite(self.ln_eta_ref)
                and self.T_ref > 0):
            raise UsageError("the viscosity law needs finite Q, ln eta_ref and T_ref > 0")

    @classmethod
    def from_prefactor(cls, gamma: float, eta0: float, Q: float) -> FlowLaw:
        """η = η0 exp(Q/RT) (paper Eq. 1), centred internally at 300 K."""
        if not (eta0 > 0 and math.isfinite(eta0)):
            raise UsageError(f"eta0 must be a positive viscosity in Pa s, not {eta0!r}")
        T_ref = 300.0
        return cls(gamma=gamma, ln_eta_ref=math.log(eta0) + Q / (R * T_ref), Q=Q, T_ref=T_ref)

    @classmethod
    def from_rate_prefactor(cls, gamma_over_eta0: float, Q: float) -> FlowLaw:
        """γ/η = (γ/η0) exp(−Q/RT): the paper's wet-film fit (γ/η0 = 7.9e21 m/s, §3.3)."""
        if not (gamma_over_eta0 > 0 and math.isfinite(gamma_over_eta0)):
            raise UsageError(f"gamma/eta0 must be positive, not {gamma_over_eta0!r}")
        T_ref = 300.0
        # γ = 1 N/m as a scale: only the ratio enters the flow.
        return cls(gamma=1.0, ln_eta_ref=-math.log(gamma_over_eta0) + Q / (R * T_ref), Q=Q,
                   T_ref=T_ref)

    @classmethod
    def from_card(cls, card: dict) -> FlowLaw:
        """γ from ``surface.gamma`` and η_m(T) from ``viscoelastic.eta_m`` of a material card."""
        try:
            gamma = card["surface"]["gamma"]["value"]
            g = card["viscoelastic"]["eta_m"]
        except KeyError as exc:
            raise UsageError(f"the card lacks {exc.args[0]!r}: healing needs /surface/gamma and "
                             "/viscoelastic/eta_m") from None
        return cls(gamma=gamma, ln_eta_ref=math.log(g["at_T_ref"]["value"]), Q=g["Q"]["value"],
                   T_ref=g["T_ref"]["value"], T_range=tuple(g.get("T_range") or ()) or None)

    def rate(self, T) -> np.ndarray:
        """γ/η at temperature(s) T (K), m/s, in log space."""
        T = np.asarray(T, dtype=float)
        if self.gamma_over_eta is not None:
            return np.full_like(T, self.gamma_over_eta)
        if np.any(T <= 0) or not np.all(np.isfinite(T)):
            raise UsageError("temperatures must be finite and above 0 K")
        ln = math.log(self.gamma) - self.ln_eta_ref - self.Q / R * (1.0 / T - 1.0 / self.T_ref)
        return np.exp(ln)

    def check_range(self, T) -> None:
        """Warn when T lies outside the temperatures the viscosity law was fitted to.

        The range is that of the measured temperatures; a margin of 0.5 K (the step to which
        the loaders round a hold's nominal temperature) keeps a set point such as 65 °C from
        warning against a hold measured at 64.96 °C.
        """
        if self.T_range is None:
            return
        import warnings

        T = np.atleast_1d(np.asarray(T, dtype=float))
        lo, hi = self.T_range
        if T.min() < lo - _T_MARGIN or T.max() > hi + _T_MARGIN:
            warnings.warn(f"eta_m evaluated at {T.min() - 273.15:.2f}-{T.max() - 273.15:.2f} "
                          f"°C, outside its fitted range {lo - 273.15:.2f}-{hi - 273.15:.2f} °C",
                          ExtrapolationWarning, stacklevel=3)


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
        t = np.asarray(self.times, dtype=float)
        T = np.asarray(self.temperatures, dtype=float)
        if t.size == 0 or t.size != T.size:
            raise UsageError("a temperature history needs as many times as temperatures")
        if t[0] != 0.0 or np.any(np.diff(t) < 0) or not np.all(np.isfinite(t)):
            raise UsageError("history times must start at 0 s and never decrease")
        if np.any(T <= 0) or not np.all(np.isfinite(T)):
            raise UsageError("history temperatures must be finite and above 0 K")

    @classmethod
    def isothermal(cls, T: float) -> TemperatureHistory:
        """A hold at T (K) for ever."""
        return cls((0.0,), (float(T),))

    @classmethod
    def steps(cls, segments: list[tuple[float, float]]) -> TemperatureHistory:
        """Holds ``[(duration_s, T_K), ...]``, the last held for ever."""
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
        """∫ γ/η dt over each breakpoint interval (see :func:`_partial`)."""
        t, T = self.times, self.temperatures
        return np.array([_partial(law, t[k], T[k], t[k + 1], T[k + 1], t[k + 1])
                         for k in range(len(t) - 1)])

    def _cumulative(self, law: FlowLaw) -> tuple[np.ndarray, np.ndarray]:
        """Breakpoint times and ξ at each breakpoint (warning if η is extrapolated)."""
        law.check_range(self.temperatures)
        cum = np.concatenate([[0.0], np.cumsum(self._segment_integrals(law))])
        return np.asarray(self.times), cum

    def xi(self, law: FlowLaw, t) -> np.ndarray:
        """ξ(t) = ∫₀ᵗ γ/η dt, m."""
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
        """Inverse of :meth:`xi`: the time (s) at which ξ reaches each target (m)."""
        from scipy.optimize import brentq

        targets = np.atleast_1d(np.asarray(xi_target, dtype=float))
        knots, cum = self._cumulative(law)
        out = np.empty_like(targets)
        for i, x in enumerate(targets):
            if x <= 0:
                out[i] = 0.0
                continue
            k = int(np.searchsorted(cum, x)) - 1
            if k >= knots.size - 1:
                out[i] = knots[-1] + (x - cum[-1]) / float(law.rate(self.temperatures[-1]))
                continue
            a, b = knots[k], knots[k + 1]
            Ta, Tb = self.temperatures[k], self.temperatures[k + 1]
            out[i] = brentq(lambda s, a=a, b=b, Ta=Ta, Tb=Tb, k=k, x=x:
                            cum[k] + _partial(law, a, Ta, b, Tb, s) - x, a, b, xtol=1e-14,
                            rtol=1e-13)
        return out


def _partial(law: FlowLaw, a: float, Ta: float, b: float, Tb: float, t: float) -> float:
    """∫_a^t γ/η dt on the linear segment from (a, Ta) to (b, Tb).

    Ramps are cut into pieces of at most 1 K, each integrated by 16-point Gauss-Legendre: over
    1 K, γ/η changes by a factor e^(Q/RT²) ≈ 1.3 at most, which 16 points integrate to rounding.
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
