"""Small-slope theory on a bounded domain: a free-slip wall at r = S0 (the paper's S0 = 10 a0).

With a free-slip vertical wall the surface meets it at a right angle, so the surface depression
w(r, t) expands in the Fourier-Bessel (Dini) modes of the disc with ∂w/∂r = 0 at S0:

    w(r, t) = c0 + Σ_n c_n J0(k_n r) e^{−s(k_n) t},   J1(k_n S0) = 0,

and each mode is exact (HEALING_NUMERICS.md: on a domain truncated at S = j_{1,1}/k the J0 mode is
exact with a free-slip wall). The k = 0 mode does not decay: the liquid volume is conserved, the far
surface sinks by V0/(π S0²), and the depth measured from the initial free surface tends to c0 =
V0/(π S0²) = (2/3) b0 (a0/S0)² (b0/150 at S0 = 10 a0), not to 0. The unbounded film of
:mod:`plgafit.healing.levels.small_slope` is the limit S0 → ∞; :func:`wall_effect` gives the
difference.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from plgafit.errors import HealingError, UsageError
from plgafit.healing.levels.small_slope import growth_factor

__all__ = ["depth_ratio_bounded", "healing_times_bounded", "wall_effect"]


@lru_cache(maxsize=16)
def _modes(S0_over_a0: float, H_over_a0: float, base: str, n_modes: int):
    from scipy.special import j0, jn_zeros

    S = float(S0_over_a0)
    k = jn_zeros(1, n_modes) / S
    # Half-ellipsoid w0 = sqrt(1 − r²) (b0 = a0 = 1 units; the depth ratio does not depend on
    # b0 in this theory): ∫0^1 w0 J0(kr) r dr = j1(k)/k with j1 the spherical Bessel function,
    # the closed form of PHYSICS.md §3 (zero beyond r = 1 < S).
    sph_j1 = (np.sin(k) / k - np.cos(k)) / k
    c = 2.0 / (S**2 * j0(k * S) ** 2) * sph_j1 / k
    c0 = 2.0 / S**2 * (1.0 / 3.0)  # (2/S²) ∫0^1 sqrt(1 − r²) r dr
    rate = 0.5 * k * growth_factor(k * H_over_a0, base) if math.isfinite(H_over_a0) \
        else 0.5 * k
    # the wall datum subtracts the surface at r = S0: weights 1 − J0(k S0) (J1(k S0) = 0)
    wall = c * (1.0 - j0(k * S))
    return c0, c, rate, wall


def _n_modes(S0_over_a0: float, n_modes: int | None) -> int:
    # Modes up to k = 400/a0: their weight at τ is below e^{−200 τ}, < 2e-9 for τ ≥ 0.1.
    return int(n_modes) if n_modes else math.ceil(S0_over_a0 * 400.0 / math.pi)


def depth_ratio_bounded(tau, H_over_a0: float = math.inf, S0_over_a0: float = 10.0, *,
                        base: str = "free-slip", n_modes: int | None = None,
                        datum: str = "initial") -> np.ndarray:
    """Depth on the axis over b0 at τ = γt/(η a0), with a free-slip wall at S0.

    ``datum="initial"`` measures it from the initial free surface (it tends to c0 > 0);
    ``datum="wall"`` from the current surface at the wall (it tends to 0), the datum of the
    nonlinear level.

    Parameters
    ----------
    tau
        Dimensionless reduced times (> 0; the series converges slowly at τ = 0, where the
        answer is 1 by definition).
    H_over_a0, S0_over_a0
        Film thickness and wall radius in pore half-widths.
    n_modes
        Number of Dini modes; by default all with k ≤ 400/a0, whose neglected tail weighs less
        than e^{−200 τ} (the mode amplitudes fall as e^{−k τ/2}).

    Raises
    ------
    UsageError
        If the wall lies inside the pore (S0 ≤ a0) or the datum is unknown.
    """
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    if S0_over_a0 <= 1.0:
        raise UsageError(f"the wall (S0/a0 = {S0_over_a0}) must lie outside the pore")
    c0, c, rate, wall = _modes(float(S0_over_a0), float(H_over_a0), base,
                               _n_modes(S0_over_a0, n_modes))
    if datum not in ("initial", "wall"):
        raise UsageError(f"datum must be 'initial' or 'wall', not {datum!r}")
    if datum == "wall":
        out = np.exp(-np.outer(tau, rate)) @ wall
    else:
        out = c0 + np.exp(-np.outer(tau, rate)) @ c
    out[tau == 0] = 1.0
    return out


def healing_times_bounded(fractions, H_over_a0: float = math.inf, S0_over_a0: float = 10.0, *,
                          base: str = "free-slip", n_modes: int | None = None,
                          datum: str = "initial") -> np.ndarray:
    """τ at which the depth ratio falls to 1 − fraction (first crossing), with the wall.

    Raises
    ------
    HealingError
        If, with ``datum="initial"``, the fraction is never reached: as the far surface
        sinks the depth tends to c0 = V0/(π S0²) ≥ 1 − fraction (module docstring).
    UsageError
        As in :func:`depth_ratio_bounded`.
    """
    from scipy.optimize import brentq

    out = []
    for f in np.atleast_1d(np.asarray(fractions, dtype=float)):
        target = 1.0 - f
        c0 = _modes(float(S0_over_a0), float(H_over_a0), base,
                    _n_modes(S0_over_a0, n_modes))[0]
        if datum == "initial" and target <= c0:
            raise HealingError(f"healing fraction {f:g} is never reached with a wall at "
                               f"S0 = {S0_over_a0:g} a0: the depth tends to {c0:.4g} b0")

        def g(t, target=target):
            return float(depth_ratio_bounded([t], H_over_a0, S0_over_a0, base=base,
                                             n_modes=n_modes, datum=datum)[0]) - target

        hi = 1.0
        while g(hi) > 0:
            hi *= 2.0
        out.append(brentq(g, 1e-6, hi, xtol=1e-13, rtol=1e-12))
    return np.asarray(out)


def wall_effect(fraction: float = 0.85, H_over_a0: float = math.inf,
                S0_over_a0: float = 10.0, *, base: str = "free-slip") -> float:
    """Relative change of the healing time from an unbounded film to a wall at S0."""
    from plgafit.healing.levels.small_slope import healing_times

    bounded = healing_times_bounded([fraction], H_over_a0, S0_over_a0, base=base)[0]
    free = healing_times([fraction], H_over_a0, base=base)[0]
    return float(bounded / free - 1.0)
