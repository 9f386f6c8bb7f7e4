"""The internal spherical void (paper Eq. 7): exact in an infinite Newtonian body.

a(t) = a0 − γt/(2η), so in reduced time a(ξ) = a0 − ξ/2, and the void closes at ξ = 2 a0.
"""

from __future__ import annotations

import numpy as np

from plgafit.healing.levels import Level, Solution

__all__ = ["finite_void_rate", "finite_void_xi", "radius_ratio", "xi_to_heal"]


def radius_ratio(xi, a0: float) -> np.ndarray:
    """a/a0 after reduced time ξ (m), clipped at 0 once closed (Eq. 7)."""
    return np.clip(1.0 - np.asarray(xi, dtype=float) / (2.0 * a0), 0.0, None)


def xi_to_heal(fraction, a0: float) -> np.ndarray:
    """Reduced time (m) at which the radius has shrunk by ``fraction`` (a = (1 − f) a0)."""
    f = np.asarray(fraction, dtype=float)
    return 2.0 * a0 * f


def finite_void_rate(a_ratio, R0_over_a0: float) -> np.ndarray:
    """da/dξ of a void of radius a in a viscous sphere of outer radius R0, both surfaces capillary.

    da/dt = −(γ/2η)(1 + a/R)/(1 − (a/R)³), with R³ = R0³ − a0³ + a³ (incompressible shell;
    HEALING_NUMERICS.md): the exact law on a finite domain, against which a full solver on a
    bounded mesh is validated. Returned in units of a0 per unit ξ/a0; −1/2 as R0 → ∞ (Eq. 7).
    """
    a = np.asarray(a_ratio, dtype=float)
    R = np.cbrt(R0_over_a0**3 - 1.0 + a**3)
    x = a / R
    return -0.5 * (1.0 + x) / (1.0 - x**3)


def finite_void_xi(a_ratio, R0_over_a0: float) -> np.ndarray:
    """Reduced time ξ/a0 for the void of :func:`finite_void_rate` to shrink to a/a0.

    ξ(a) = ∫_a^{a0} da′ / |da/dξ|, by adaptive quadrature of a smooth, bounded integrand.
    """
    from scipy.integrate import quad

    out = []
    for a in np.atleast_1d(np.asarray(a_ratio, dtype=float)):
        if not 0.0 <= a <= 1.0:
            raise ValueError(f"a/a0 must lie in [0, 1], not {a!r}")
        val, _ = quad(lambda s: -1.0 / float(finite_void_rate(s, R0_over_a0)), a, 1.0,
                      epsabs=0.0, epsrel=1e-13)
        out.append(val)
    return np.asarray(out)


def _solve(geometry, request) -> Solution:
    a0 = geometry.a0
    xi = xi_to_heal(np.array(request.fractions), a0)
    xi_curve = np.linspace(0.0, float(np.max(xi)), request.curve_points)
    return Solution(xi, xi_curve, radius_ratio(xi_curve, a0),
                    "void radius over a0 (no depth datum)",
                    ("internal spherical void of radius a0 (Eq. 7); b0 and H0 are not used",))


#: The level ``sphere``: the internal void of Eq. 7, exact; another problem than a surface
#: pore, so asked for by name only, without an error estimate for the pore.
LEVEL = Level("sphere", bases=("free-slip", "no-slip"), datums=("initial",), profiles=False,
              auto=False, error_estimate=lambda geometry, curves=None: None, solve=_solve,
              accepted=lambda geometry, err, rtol: "requested",
              rejected=lambda geometry, err, rtol: "an internal void",
              outside=lambda geometry: "")
