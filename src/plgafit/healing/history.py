"""Temperature histories, reduced to one number: ξ(t) = ∫ γ/μ dt.

Stokes flow is quasi-static and linear in γ/μ, so the shape of a healing pore depends on time
only through the reduced time ξ(t) = ∫₀ᵗ γ(t′)/μ(T(t′)) dt′ (a length, m; PHYSICS.md §3). One
dimensionless solution per geometry serves every temperature and every history: this module
computes ξ(t) and its inverse t(ξ) for isothermal holds, steps, ramps and tabulated histories.

The law integrated is a flow law γ/μ(T) (:mod:`plgafit.healing.material.flow`) or any rate
with the same ``rate(T)`` and ``check_range(T)``, such as the solvent escape rate of Eq. 14.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from plgafit.constants import MAX_TIME, ZERO_CELSIUS
from plgafit.errors import LoaderError, UsageError
from plgafit.io.user_tables import read_history

if TYPE_CHECKING:
    from plgafit.healing.material.flow import FlowLaw

__all__ = ["MAX_TEMPERATURE", "TemperatureHistory", "celsius_span"]

# Gauss-Legendre nodes for the quadrature of ramps (see _partial).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


#: Hottest breakpoint a history may have, K: a polymer film is ash long before 2000 K, and the
#: bound keeps 1/T and the ramp quadrature away from overflow.
MAX_TEMPERATURE = 2000.0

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
            For a file :func:`plgafit.io.user_tables.read_history` refuses, or breakpoints that are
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
        (:class:`plgafit.healing.material.annealing.SolventKinetics`, dimensionless)."""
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
