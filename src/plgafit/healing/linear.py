r"""Small-slope (linear) theory of a healing surface pore: Hankel modes of a capillary film.

A surface depression w(r, t) (depth below the flat surface, positive into the film) in a
Newtonian film of thickness H on a rigid substrate flows flat under surface tension γ
(PHYSICS.md §3; paper §1.2.3, §2.1, §3.2). When the slopes are small (b0/a0 → 0) the
Young-Laplace traction γ(κ1 + κ2) ≈ −γ∇²ζ is linear in the surface displacement and the Stokes
problem separates into axisymmetric Hankel modes J0(kr). Each mode decays on its own,

    w(r, t) = ∫₀^∞ Ŵ(k) exp(−s(k) t) J0(kr) k dk,   Ŵ(k) = ∫₀^∞ w0(r) J0(kr) r dr,
    s(k) = (γ k / 2η) F(kH),

with the thickness factor F of :func:`growth_factor` (free-slip or no-slip base). Everything
here is dimensionless: lengths are scaled by the pore half-width a0 (k a0, H/a0, r/a0) and time
by the reduced time, τ = ξ/a0 = γ t/(μ a0) for an isothermal hold (ξ = ∫ γ/μ dt,
:mod:`plgafit.healing.history`). The depth ratio D(τ) = w(0, τ)/w(0, 0) is independent of b0:
linear theory is exact only as b0/a0 → 0 (PHYSICS.md §3 explains why it is wrong for the
paper's deep pores). Multiply τ by a0/V0^(1/3) for the paper's τ = t γ/(η V0^(1/3)) (Fig. 4a).

Derivation of F (checked against a direct 4×4 solve and a primitive-variable multiple-shooting
solve in ``tests/healing/test_stokes_bvp.py``). For a mode ζ = ε cos kx (the axisymmetric J0(kr)
mode gives the same ODE in z, with u_r = U(z) J1(kr), w = W(z) J0(kr)), continuity and the
curl of the Stokes equations give (D² − k²)² W = 0 with U = −W'/k, so
W = (A + Bkz) cosh kz + (C + Dkz) sinh kz. The shear traction is −η(W'' + k²W)/k, the normal
one −p + 2ηW' = −η(W''' − 3k²W')/k². Boundary conditions: W(0) = 0 and W''(0) = 0 (free
slip) or W'(0) = 0 (no slip); at z = H zero shear, W''(H) + k²W(H) = 0, and the capillary
normal stress σ_zz = −γk²ε. The kinematic condition dε/dt = W(H) = −s ε then gives

    free slip:  F = 2 sinh²(kH) / (sinh 2kH + 2kH) = (1 − q)² / (1 − q² + 4kH q),
    no slip:    F = (sinh 2kH − 2kH) / (cosh 2kH + 1 + 2k²H²)
                  = 2q (sinh 2kH − 2kH) / ((1 + q)² + 4k²H² q),         q = exp(−2kH).

The exp(−2kH) forms cannot overflow; F → 1 with 1 − F ≈ (2 + 4kH) q (free slip) or
≈ (2 + 4kH + 4k²H²) q (no slip), below 1e-17 beyond kH = 24. Thin films:
F = kH/2 − (kH)⁵/90 + … (free slip: plug flow of a sheet with Trouton viscosity 4η,
s = γk²H/4η) and F = (2/3)(kH)³ − (6/5)(kH)⁵ + … (no slip: lubrication, s = γk⁴H³/3η).

Quadrature. The half-ellipsoid w0 = b0 sqrt(1 − r²/a0²) has Ŵ = b0 a0² j1(k a0)/(k a0), an
oscillatory integrand that decays only like 1/k; at small τ the inverse transform converges
slowly. It is split exactly into the infinitely deep film plus a finite-depth correction,

    w(r, τ) = w∞(r, τ/2) + ∫₀^{K} Ŵ(k) k J0(kr) [exp(−k F(kh) τ/2) − exp(−k τ/2)] dk,

h = H/a0, K = 24/h (rounded up to a power of 2). On a deep film every mode decays as
exp(−kτ/2), so w∞(r, z) is the bounded harmonic extension of w0 into the half-space
evaluated at height z = τ/2 (a Poisson integral). For the half-ellipsoid it is the separable
harmonic P1(η)·Q1(iξ) of oblate spheroidal coordinates, w∞ = b0 η (1 − ξ arccot ξ) with
r² = (1 + ξ²)(1 − η²), z = ξη, which on the axis is the exact PHYSICS.md result
D = 1 − p arctan(1/p), p = τ/2. For a sampled (piecewise-linear) profile the Poisson integral
on the axis is exact in closed form. The correction integrand is
smooth and vanishes beyond K; it is integrated by 16-point Gauss-Legendre panels, graded
geometrically towards k = 0 (which resolves the slowly decaying long-wave modes of thin
films at large τ) and at most min(1, 2/h, π/(R + r)) wide above k = 1 (R the profile's
radius, r the largest radius asked for). For each τ the nodes with k F τ/2 > 40 are skipped.
Profiles with a Gaussian transform are integrated directly. Nodes and Ŵ(k) are cached, so a
200-point curve costs 0.1-2.5 ms after the first call (measured on the project machine).

Viscoelastic films follow by the correspondence principle; see
:func:`viscoelastic_depth_ratio` for the derivation of the per-mode solution.

References
----------
PHYSICS.md §3 (linear surface modes, the exact half-ellipsoid check); HEALING_NUMERICS.md
("Exact checks that exist"); paper Eqs. 4-5 (Young-Laplace traction, Levy-Mises flow rule) and
§2.1, §3.2 (geometry, the 85 % healing definition).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import warnings
from functools import lru_cache

import numpy as np
from scipy import integrate, optimize, special

from plgafit.errors import ConvergenceWarning, PlgafitError, UsageError
from plgafit.models.prony import PronySeries
from plgafit.vocabulary import BASES as VOCABULARY_BASES

__all__ = [
    "BASES",
    "GaussianPit",
    "HalfEllipsoid",
    "SampledProfile",
    "decay_rate",
    "depth_ratio",
    "growth_factor",
    "healing_times",
    "max_long_term_modulus",
    "surface_profile",
    "viscoelastic_depth_ratio",
    "viscoelastic_healing_times",
    "viscoelastic_mode_amplitude",
    "viscoelastic_plateau",
]

#: Substrate conditions: a symmetry plane (the paper's choice) or a bonded film.
BASES = VOCABULARY_BASES

#: Beyond this kH, 1 − F(kH) < 1e-17 for both bases: the film is "infinitely deep" for the mode.
_FLAT_KH = 24.0
#: Gauss-Legendre points per panel.
_NGL = 16
_GL_X, _GL_W = np.polynomial.legendre.leggauss(_NGL)
#: Lowest k a0 of the geometric grading towards k = 0 (modes below it carry < 1e-18 of w).
_K_LO = 2.0**-32
#: Largest k a0 a direct (unsplit) quadrature may use before it warns.
_K_CAP = 2.0**15
#: exp(−x) < 1e-17 beyond this x.
_EXP_CUT = 40.0
#: Default G/E ratio: an incompressible solid whose E(t) was measured in tension.
_SHEAR_FACTOR = 1.0 / 3.0


# ----------------------------------------------------------------------------- growth factor
def _check_base(base: str) -> str:
    if base not in BASES:
        raise UsageError(f"base must be one of {', '.join(map(repr, BASES))}; got {base!r}")
    return base


def _sinh_minus_x(y: np.ndarray) -> np.ndarray:
    """sinh(y) − y without cancellation (series below y = 1, 10 terms: error < 1e-17 relative)."""
    y = np.asarray(y, dtype=float)
    out = np.empty_like(y)
    small = y < 1.0
    ys = y[small]
    y2 = ys * ys
    acc = np.zeros_like(ys)
    for n in range(10, 0, -1):  # Horner on sum_{n>=1} y^(2n+1)/(2n+1)!
        acc = acc * y2 + 1.0 / math.factorial(2 * n + 1)
    out[small] = acc * y2 * ys
    yl = y[~small]
    out[~small] = np.sinh(np.minimum(yl, 700.0)) - yl
    return out


def growth_factor(kH, base: str = "free-slip"):
    r"""Thickness factor F(kH) of the capillary decay rate s = (γk/2η) F(kH).

    Parameters
    ----------
    kH : float or array_like
        Wavenumber times film thickness, ≥ 0 (``inf`` allowed: F = 1).
    base : {"free-slip", "no-slip"}
        Film-substrate condition.

    Returns
    -------
    float or ndarray
        F, shaped like ``kH``; 0 at kH = 0, increasing to 1.

    Notes
    -----
    PHYSICS.md §3, evaluated in the overflow-free forms of the module docstring, with
    q = exp(−2kH): free slip F = expm1(−2kH)² / (−expm1(−4kH) + 4kH q), every term positive
    so it is accurate to a few ulp for all kH; no slip F = 2q S(2kH)/((1 + q)² + 4k²H² q),
    S(y) = sinh y − y summed as a series for y < 1 (where the closed form cancels) and directly
    above; free slip uses its series below kH = 1e-4 (where expm1² would underflow), and
    F = 1 beyond kH = 40. Series: free slip F = x/2 − x⁵/90 + 2x⁷/945 − …, no slip
    F = (2/3)x³ − (6/5)x⁵ + (46/21)x⁷ − …, x = kH.
    """
    base = _check_base(base)
    x = np.asarray(kH, dtype=float)
    if np.any(np.isnan(x)) or np.any(x < 0):
        raise UsageError(f"kH must be >= 0 and not NaN; got min {np.nanmin(x)!r}")
    scalar = x.ndim == 0
    x = np.atleast_1d(x)
    with np.errstate(over="ignore", invalid="ignore"):
        q = np.exp(-2.0 * x)
        if base == "free-slip":
            e = np.expm1(-2.0 * x)
            den = -np.expm1(-4.0 * x) + 4.0 * x * q
            F = np.where(x > 0, e * e / np.where(x > 0, den, 1.0), 0.0)
            # below 1e-4 the series (next term x⁹/14175·2) is exact to rounding, and e² would
            # underflow for x < 1e-154
            F = np.where(x < 1e-4, x / 2.0 - x**5 / 90.0, F)
        else:
            num = np.where(x < 0.5, 2.0 * q * _sinh_minus_x(2.0 * x),
                           -np.expm1(-4.0 * x) - 4.0 * x * q)
            F = num / ((1.0 + q) ** 2 + 4.0 * x * x * q)
    F = np.where(x > 40.0, 1.0, F)  # 1 − F < 1e-30: exactly 1 in double (and no inf·0)
    return float(F[0]) if scalar else F


def decay_rate(k, gamma: float, eta: float, H: float = math.inf, base: str = "free-slip"):
    r"""Decay rate s(k) = (γ k / 2η) F(kH) of a surface mode J0(kr), 1/s (SI units).

    Parameters
    ----------
    k : float or array_like
        Wavenumber, 1/m (≥ 0).
    gamma : float
        Surface tension, N/m.
    eta : float
        Shear viscosity, Pa s (the η of paper Eq. 5 and Eq. 7).
    H : float, optional
        Film thickness, m (default ``inf``).
    base : {"free-slip", "no-slip"}

    Returns
    -------
    float or ndarray
        s, 1/s.
    """
    k = np.asarray(k, dtype=float)
    s = 0.5 * gamma / eta * k * growth_factor(k * H if math.isfinite(H) else np.inf * k, base)
    return float(s) if np.ndim(s) == 0 else s


# ----------------------------------------------------------------------------- profiles
def _g_deep(x: np.ndarray) -> np.ndarray:
    """1 − x arctan(1/x) for x ≥ 0 (the deep-film axis depth of the half-ellipsoid).

    Direct below x = 2; above, the series Σ (−1)^(n+1) x^(−2n)/(2n+1), 30 terms (error < 1e-19),
    which avoids the cancellation of 1 − x arctan(1/x) ~ 1/(3x²).
    """
    x = np.asarray(x, dtype=float)
    out = np.empty_like(x)
    small = x < 2.0
    xs = x[small]
    with np.errstate(divide="ignore"):
        out[small] = np.where(xs > 0, 1.0 - xs * np.arctan(1.0 / np.where(xs > 0, xs, 1.0)), 1.0)
    u = 1.0 / (x[~small] ** 2)
    acc = np.zeros_like(u)
    for n in range(30, 0, -1):
        acc = acc * u + (-1.0) ** (n + 1) / (2 * n + 1)
    out[~small] = acc * u
    return out


def _x_minus_asinh(u: np.ndarray) -> np.ndarray:
    """u − asinh(u) for u ≥ 0, without cancellation (series below u = 0.5, 30 terms)."""
    u = np.asarray(u, dtype=float)
    out = np.empty_like(u)
    small = u < 0.5
    us = u[small]
    u2 = us * us
    acc = np.zeros_like(us)
    for n in range(30, 0, -1):  # (−1)^(n+1) (2n)!/(4^n (n!)² (2n+1)) u^(2n+1)
        coef = (-1.0) ** (n + 1) * math.comb(2 * n, n) / (4.0**n * (2 * n + 1))
        acc = acc * u2 + coef
    out[small] = acc * u2 * us
    ul = u[~small]
    out[~small] = ul - np.arcsinh(ul)
    return out


def _G(x: np.ndarray) -> np.ndarray:
    """G(x) = ∫₀^x t J1(t) dt = ∫₀^x J0 − x J0(x): a series below 2, ``itj0y0`` above."""
    x = np.asarray(x, dtype=float)
    out = np.empty_like(x)
    small = x < 2.0
    xs = x[small]
    q = xs * xs / 4.0
    acc = np.zeros_like(xs)
    for m in range(20, 0, -1):  # Σ (−1)^(m+1) 2m/((2m+1) (m!)²) (x²/4)^m · x
        acc = acc * q + (-1.0) ** (m + 1) * 2 * m / ((2 * m + 1) * math.factorial(m) ** 2)
    out[small] = acc * q * xs
    xl = x[~small]
    out[~small] = special.itj0y0(xl)[0] - xl * special.j0(xl)
    return out


@dataclasses.dataclass(frozen=True)
class HalfEllipsoid:
    r"""The paper's pore: w0(r) = depth · sqrt(1 − r²) for r < 1 (r in units of a0), else 0.

    Parameters
    ----------
    depth : float, optional
        b0 in the units the caller likes (default 1); linear theory scales with it.

    Notes
    -----
    Ŵ(k) = depth · j1(k)/k (PHYSICS.md §3), and the deep-film solution is closed form
    everywhere (module docstring). The rim is a corner of infinite slope; in linear theory it
    only makes Ŵ decay like k⁻² (HEALING_NUMERICS.md discusses it for the full problem).
    """

    depth: float = 1.0

    radius = 1.0  # oscillation radius of Ŵ (support of w0)
    k_decay = None  # Ŵ has no fast decay: use the deep split

    def __call__(self, r):
        r = np.asarray(r, dtype=float)
        return self.depth * np.sqrt(np.clip(1.0 - r * r, 0.0, None))

    @property
    def axis_depth(self) -> float:
        """w0(0)."""
        return self.depth

    def hankel(self, k):
        """Ŵ(k) = depth · j1(k)/k (k in 1/a0), with the limit 1/3 at k = 0."""
        k = np.asarray(k, dtype=float)
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(k > 1e-3, special.spherical_jn(1, k) / np.where(k > 1e-3, k, 1.0),
                           1.0 / 3.0 - k * k / 30.0 + k**4 / 840.0)
        return self.depth * out

    def deep_axis(self, z):
        """w∞(0, z) = depth (1 − z arctan(1/z)): the infinitely deep film at τ = 2z."""
        return self.depth * _g_deep(z)

    def deep(self, r, z):
        r"""w∞(r, z) = depth · η (1 − ξ arccot ξ), oblate spheroidal (ξ, η); z = τ/2 > 0."""
        r, z = np.broadcast_arrays(np.asarray(r, float), np.asarray(z, float))
        a = r * r + z * z - 1.0
        disc = np.sqrt(a * a + 4.0 * z * z)
        with np.errstate(invalid="ignore", divide="ignore"):
            # ξ² = (a + disc)/2, written without cancellation for a < 0
            xi2 = np.where(a >= 0, 0.5 * (a + disc), 2.0 * z * z / np.where(disc - a > 0,
                                                                              disc - a, 1.0))
            xi = np.sqrt(xi2)
            eta = np.where(xi > 0, z / np.where(xi > 0, xi, 1.0), 1.0)
        out = self.depth * np.clip(eta, 0.0, 1.0) * _g_deep(xi)
        return np.where(z > 0, out, self(r))

    def _key(self):
        return ("ellipsoid", float(self.depth))


@dataclasses.dataclass(frozen=True)
class GaussianPit:
    r"""A smooth pit, with an optional lip: w0(r) = depth · (1 − lip r²) exp(−r²).

    Parameters
    ----------
    depth : float, optional
        w0(0) (default 1).
    lip : float, optional
        0 (default) gives a Gaussian pit of 1/e radius a0; ``lip`` = 1 gives a pit whose
        volume is exactly pushed into the surrounding lip (w0 < 0 for r > 1, the indent of paper
        §1.2.3 and Fig. 1): its net volume and Ŵ(0) are zero.

    Notes
    -----
    Ŵ(k) = depth · exp(−k²/4) [(1 − lip)/2 + lip k²/8], from ∫ e^{−r²} J0(kr) r dr = e^{−k²/4}/2
    and its derivative with respect to the exponent's coefficient. Ŵ decays like a Gaussian,
    so the inverse transform is integrated directly up to k a0 = 14 (Ŵ k³ < 1e-17 there).
    """

    depth: float = 1.0
    lip: float = 0.0

    radius = 0.0  # Ŵ does not oscillate
    k_decay = 14.0

    def __call__(self, r):
        r = np.asarray(r, dtype=float)
        return self.depth * (1.0 - self.lip * r * r) * np.exp(-r * r)

    @property
    def axis_depth(self) -> float:
        """w0(0)."""
        return self.depth

    def hankel(self, k):
        """Ŵ(k) in closed form (class Notes)."""
        k = np.asarray(k, dtype=float)
        return self.depth * np.exp(-k * k / 4.0) * ((1.0 - self.lip) / 2.0
                                                     + self.lip * k * k / 8.0)

    deep_axis = None
    deep = None

    def _key(self):
        return ("gauss", float(self.depth), float(self.lip))


class SampledProfile:
    r"""An axisymmetric profile given as samples (r_i, w_i), e.g. an AFM line profile.

    The profile is the piecewise-linear interpolant of the samples and zero beyond the last one.

    Parameters
    ----------
    r : array_like
        Radii in units of a0, strictly increasing, starting at 0 (the axis).
    w : array_like
        Depth below the flat far surface, positive into the film (a lip is negative). The
        axis value w[0] must be positive (it normalises the depth ratio) and the last value
        must return to the datum: |w[-1]| ≤ 1e-3 max|w|.

    Raises
    ------
    UsageError
        For fewer than 2 samples, non-finite values, r not starting at 0 or not increasing,
        w[0] ≤ 0, or a profile that does not come back to the flat surface.

    Notes
    -----
    Ŵ(k) is the exact transform of the interpolant. Integrating by parts with
    d[rJ1(kr)/k]/dr = r J0(kr) and ∫₀^x tJ1(t) dt = G(x) = ∫₀^x J0 − xJ0(x),

        Ŵ(k) = k⁻³ Σ_i c_i G(k r_i) + w_N R J1(kR)/k,

    where c_i = β_i − β_{i−1} are the slope jumps at the nodes (c_N = −β_{N−1}) and R = r_N.
    The deep-film axis value is exact too: with the Poisson kernel zρ(ρ² + z²)^(−3/2) and
    ∫(1 − z/sqrt(ρ² + z²)) dρ = ρ − z asinh(ρ/z),
    w∞(0, z) = w_N (1 − z/sqrt(R² + z²)) + Σ_i c_i (r_i − z asinh(r_i/z)).
    Sampling the half-ellipsoid uniformly with n points reproduces its Ŵ with an error
    O(n^(−3/2)) set by the rim (infinite slope); clustering the samples at the rim as
    r = sin θ (θ uniform) makes it O(n⁻²).
    """

    def __init__(self, r, w):
        r = np.asarray(r, dtype=float).ravel()
        w = np.asarray(w, dtype=float).ravel()
        if r.size != w.size or r.size < 2:
            raise UsageError(f"a sampled profile needs >= 2 (r, w) pairs of equal length; got "
                             f"{r.size} radii and {w.size} depths")
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(w))):
            raise UsageError("a sampled profile must be finite (no NaN or inf in r or w)")
        if r[0] != 0.0:
            raise UsageError(f"a sampled profile must start on the axis, r[0] = 0; got "
                             f"r[0] = {r[0]!r} (fold the line profile about its centre)")
        if np.any(np.diff(r) <= 0):
            i = int(np.argmax(np.diff(r) <= 0))
            raise UsageError(f"profile radii must increase strictly; r[{i + 1}] = {r[i + 1]!r} "
                             f"follows r[{i}] = {r[i]!r}")
        if not w[0] > 0:
            raise UsageError(f"the axis depth w[0] must be > 0 (it normalises the depth "
                             f"ratio); got {w[0]!r}")
        if abs(w[-1]) > 1e-3 * np.max(np.abs(w)):
            raise UsageError(f"the profile must return to the flat surface: w at the last "
                             f"sample r = {r[-1]!r} is {w[-1]!r}, expected 0 (within 1e-3 "
                             "of max|w|); extend the profile or subtract the far-field level")
        self.r = r
        self.w = w
        self.r.setflags(write=False)
        self.w.setflags(write=False)
        beta = np.diff(w) / np.diff(r)
        c = np.empty(r.size - 1)
        c[:-1] = np.diff(beta)
        c[-1] = -beta[-1]
        self._c = c  # slope jumps at r[1:]
        self._rn = r[1:]
        self.radius = float(r[-1])
        self._hash = hashlib.sha256(r.tobytes() + w.tobytes()).hexdigest()

    k_decay = None

    @classmethod
    def from_heights(cls, r, z) -> SampledProfile:
        """From surface heights z(r) (any datum): w = z[-1] − z, the far surface is flat."""
        z = np.asarray(z, dtype=float)
        return cls(r, z[-1] - z)

    def __call__(self, r):
        return np.interp(np.asarray(r, dtype=float), self.r, self.w, right=0.0)

    @property
    def axis_depth(self) -> float:
        """w0(0)."""
        return float(self.w[0])

    def hankel(self, k):
        """Ŵ(k) of the piecewise-linear interpolant, exact (class Notes)."""
        k = np.asarray(k, dtype=float)
        shape = k.shape
        k = k.ravel()
        out = np.empty_like(k)
        R, wN = self.r[-1], self.w[-1]
        pos = k > 0
        kp = k[pos]
        if kp.size:
            x = np.outer(kp, self._rn)
            out[pos] = (_G(x) @ self._c) / kp**3 + wN * R * special.j1(kp * R) / kp
        out[~pos] = self._c @ self._rn**3 / 6.0 + wN * R * R / 2.0
        return out.reshape(shape)

    def deep_axis(self, z):
        """w∞(0, z), exact for the interpolant (class Notes); z = τ/2 ≥ 0."""
        z = np.asarray(z, dtype=float)
        shape = z.shape
        z = z.ravel()
        out = np.empty_like(z)
        pos = z > 0
        zp = z[pos][:, None]
        R, wN = self.r[-1], self.w[-1]
        Q = zp * _x_minus_asinh(self._rn[None, :] / zp)
        out[pos] = Q @ self._c + wN * (1.0 - zp[:, 0] / np.hypot(R, zp[:, 0]))
        out[~pos] = self.w[0]
        return out.reshape(shape)

    deep = None

    def _key(self):
        return ("sampled", self._hash)

    def __eq__(self, other):
        return isinstance(other, SampledProfile) and self._hash == other._hash

    def __hash__(self):
        return hash(self._hash)

    def __repr__(self):
        return f"SampledProfile(<{self.r.size} samples to r = {self.r[-1]:g} a0>)"


def _profile(profile):
    if profile is None:
        return HalfEllipsoid()
    if not isinstance(profile, (HalfEllipsoid, GaussianPit, SampledProfile)):
        raise UsageError(f"profile must be a HalfEllipsoid, GaussianPit or SampledProfile; got "
                         f"{type(profile).__name__}")
    if not profile.axis_depth > 0:
        raise UsageError(f"the profile's axis depth must be > 0; got {profile.axis_depth!r}")
    return profile


def _h(H_over_a0) -> float:
    h = float(H_over_a0)
    if math.isnan(h) or not h > 0:
        raise UsageError(f"H/a0 must be > 0 (inf for an infinitely deep film); got {h!r}")
    return h


# ----------------------------------------------------------------------------- quadrature
@lru_cache(maxsize=64)
def _nodes(k_max: float, width: float, k_mid: float = 0.0,
           width_above: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre panels on [0, k_max].

    Geometric (ratio 2) from 2^-32 to 1, then panels at most ``width`` wide up to ``k_mid``
    (default: all the way) and at most ``width_above`` wide from there to ``k_max``.
    """
    top = min(1.0, k_max)
    n_geo = max(1, math.ceil(math.log2(top / _K_LO)))
    edges = [0.0, *(top * 2.0 ** -np.arange(n_geo, -1, -1))]
    k_mid = min(max(k_mid, 1.0), k_max) if width_above > 0 else k_max
    if k_mid > 1.0:
        n = max(1, math.ceil((k_mid - 1.0) / width))
        edges += list(np.linspace(1.0, k_mid, n + 1)[1:])
    if k_max > k_mid:
        n = max(1, math.ceil((k_max - k_mid) / width_above))
        edges += list(np.linspace(k_mid, k_max, n + 1)[1:])
    e = np.asarray(edges)
    a, b = e[:-1, None], e[1:, None]
    k = (0.5 * (b - a) * _GL_X + 0.5 * (a + b)).ravel()
    wts = (0.5 * (b - a) * _GL_W).ravel()
    k.setflags(write=False)
    wts.setflags(write=False)
    return k, wts


def _round_up_pow2(x: float) -> float:
    return 2.0 ** math.ceil(math.log2(x))


def _panel_width(h: float, radius: float, r_max: float) -> float:
    """Panel width: ≤ 1, ≤ 2/h (below kh = 24) and ≤ π/(R + r) (oscillation), a power of 2."""
    w = 1.0
    if math.isfinite(h):
        # F(kh) has its nearest complex poles ~2.1/h off the real axis: 16-point panels of
        # width 2/h keep the Gauss-Legendre error below ~1e-20
        w = min(w, 2.0 / h)
    if radius + r_max > 0:
        w = min(w, math.pi / (radius + r_max))
    return 2.0 ** math.floor(math.log2(w))  # a few discrete widths keep the node cache small


def _truncated_sum(t: np.ndarray, sF: np.ndarray, wk: np.ndarray, s1=None) -> np.ndarray:
    """Σ_n wk_n [exp(−sF_n t) − exp(−s1_n t)] per t, skipping nodes where both are < e^{−40}.

    ``sF`` (= k F/2) increases with k, so for each t only the nodes with sF t < 40 count; the
    times are processed in blocks of similar cut-off (a sorted copy), which makes a long
    curve on a thin film cost far less than the full node set per time.
    """
    order = np.argsort(t)
    ts = t[order]
    n_need = np.searchsorted(sF, _EXP_CUT / ts, side="right")
    res = np.empty_like(ts)
    i = 0
    while i < ts.size:
        n = int(n_need[i])
        j = int(np.searchsorted(-n_need, -max(n // 2, 1), side="right"))  # block: n/2 < need ≤ n
        j = max(j, i + 1)
        tb = ts[i:j, None]
        E = np.exp(-tb * sF[:n])
        if s1 is not None:
            E -= np.exp(-tb * s1[:n])
        res[i:j] = E @ wk[:n]
        i = j
    out = np.empty_like(res)
    out[order] = res
    return out


class _Viscous:
    """Cached nodes and transforms for one (profile, H/a0, base)."""

    def __init__(self, profile, h: float, base: str):
        self.profile, self.h, self.base = profile, h, base
        self.split = profile.deep_axis is not None
        self._sets: dict = {}

    def nodeset(self, k_max: float, r_max: float = 0.0):
        """(k, weight·Ŵ(k)·k, k F(kh)/2) on [0, k_max]; cached."""
        width = _panel_width(self.h, self.profile.radius, r_max)
        key = (k_max, width)
        if key not in self._sets:
            k, wts = _nodes(k_max, width)
            F = growth_factor(k * self.h if math.isfinite(self.h) else np.full_like(k, np.inf),
                              self.base)
            self._sets[key] = (k, wts * self.profile.hankel(k) * k, 0.5 * k * F, 0.5 * k)
        return self._sets[key]

    def k_split(self) -> float:
        """Upper limit of the finite-depth correction (0 on an infinitely deep film)."""
        return _round_up_pow2(_FLAT_KH / self.h) if math.isfinite(self.h) else 0.0

    def axis(self, tau: np.ndarray) -> np.ndarray:
        """w(0, τ) for τ ≥ 0 (1-D)."""
        p = self.profile
        out = np.empty_like(tau)
        zero = tau == 0
        out[zero] = p.axis_depth
        t = tau[~zero]
        if self.split:
            val = p.deep_axis(0.5 * t)
            kc = self.k_split()
            if kc > 0:
                _, wk, sF, s1 = self.nodeset(kc)
                val = val + _truncated_sum(t, sF, wk, s1)
        else:
            _, wk, sF, _ = self.nodeset(max(p.k_decay, 1.0))
            val = _truncated_sum(t, sF, wk)
        out[~zero] = val
        return out

    def field(self, r: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """w(r, τ) on the grid len(tau) × len(r)."""
        p = self.profile
        out = np.empty((tau.size, r.size))
        zero = tau == 0
        out[zero] = p(r)[None, :]
        t = tau[~zero]
        if t.size == 0:
            return out
        r_max = float(np.max(r))
        if p.deep is not None:
            val = p.deep(r[None, :], 0.5 * t[:, None])
            kc = self.k_split()
            if kc > 0:
                k, wk, sF, s1 = self.nodeset(kc, r_max)
                E = np.exp(-np.outer(t, sF)) - np.exp(-np.outer(t, s1))
                val = val + E @ (wk[:, None] * special.j0(np.outer(k, r)))
        else:
            if p.k_decay is not None:
                k_max = max(p.k_decay, 1.0)
            else:
                # e^{-s t} < e^{-40} beyond k = 2·40/τ where F = 1; and F < 1 needs K_c
                k_need = max(2.0 * _EXP_CUT / float(np.min(t)), self.k_split(), 1.0)
                k_max = min(_round_up_pow2(k_need), _K_CAP)
                if k_need > _K_CAP:
                    warnings.warn(
                        f"surface profile at tau = {np.min(t):.3g}: the Hankel inversion of a "
                        f"sampled profile is truncated at k a0 = {_K_CAP:g} (needs "
                        f"{k_need:.3g}); the profile is smoothed on a scale a0/{_K_CAP:g}",
                        ConvergenceWarning, stacklevel=3)
            k, wk, sF, _ = self.nodeset(k_max, r_max)
            val = np.empty((t.size, r.size))
            J = special.j0(np.outer(k, r)) * wk[:, None]
            for i in range(0, t.size, 16):  # bounded memory for long k ranges
                val[i:i + 16] = np.exp(-np.outer(t[i:i + 16], sF)) @ J
        out[~zero] = val
        return out


@lru_cache(maxsize=32)
def _viscous_engine(key, h: float, base: str, profile) -> _Viscous:
    return _Viscous(profile, h, base)


def _engine(profile, h, base):
    profile = _profile(profile)
    return _viscous_engine(profile._key(), _h(h), _check_base(base), profile)


def _times(tau, name="tau") -> np.ndarray:
    t = np.asarray(tau, dtype=float)
    if np.any(np.isnan(t)) or np.any(t < 0) or np.any(np.isinf(t)):
        raise UsageError(f"{name} must be finite and >= 0; got {tau!r}")
    return t


# ----------------------------------------------------------------------------- public: viscous
def depth_ratio(tau, H_over_a0: float = math.inf, *, base: str = "free-slip", profile=None):
    r"""Axis depth ratio D(τ) = w(0, τ)/w(0, 0) of a healing pore in linear theory.

    Parameters
    ----------
    tau : float or array_like
        Dimensionless reduced time τ = ξ/a0 = γ t/(η a0) (isothermal), ≥ 0. Vectorised.
    H_over_a0 : float, optional
        Film thickness over pore half-width (default ``inf``, an infinitely deep film).
    base : {"free-slip", "no-slip"}
        Substrate condition.
    profile : HalfEllipsoid, GaussianPit or SampledProfile, optional
        Initial depression (default the half-ellipsoid of PHYSICS.md §3).

    Returns
    -------
    float or ndarray
        D, shaped like ``tau``; D(0) = 1.

    Notes
    -----
    On an infinitely deep film the half-ellipsoid gives D = 1 − p arctan(1/p), p = τ/2,
    exactly (PHYSICS.md §3); the implementation evaluates it in closed form (series for
    p ≥ 2) and adds the finite-depth correction of the module docstring, integrated to
    about 1e-15. D = 0.5 at τ = 0.857956 and D = 0.15 at τ = 2.572416.
    """
    eng = _engine(profile, H_over_a0, base)
    t = _times(tau)
    D = eng.axis(np.atleast_1d(t).ravel().astype(float)) / eng.profile.axis_depth
    return float(D[0]) if t.ndim == 0 else D.reshape(t.shape)


def surface_profile(r, tau, H_over_a0: float = math.inf, *, base: str = "free-slip",
                    profile=None):
    r"""Surface depression w(r, τ) in linear theory (same units as the profile's depth).

    Parameters
    ----------
    r : array_like
        Radii in units of a0, ≥ 0.
    tau : float or array_like
        Reduced times γ t/(η a0), ≥ 0; at τ = 0 the profile itself is returned.
    H_over_a0, base, profile
        As in :func:`depth_ratio`.

    Returns
    -------
    ndarray
        Shape ``(len(tau), len(r))`` (``(len(r),)`` for a scalar τ).

    Notes
    -----
    The half-ellipsoid uses the closed-form deep solution plus the finite-depth correction
    (module docstring). A sampled profile away from the axis is inverted directly, with the
    k range set by e^{−kτ/2} < e^{−40} at the smallest τ; below τ ≈ 2.4e-3 that range is capped
    at k a0 = 32768 with a :class:`~plgafit.errors.ConvergenceWarning`.
    """
    eng = _engine(profile, H_over_a0, base)
    r = np.asarray(r, dtype=float)
    if np.any(np.isnan(r)) or np.any(r < 0):
        raise UsageError("radii must be >= 0")
    t = _times(tau)
    out = eng.field(np.atleast_1d(r).ravel(), np.atleast_1d(t).ravel())
    return out[0] if t.ndim == 0 else out


def _first_crossing(fun, target: float, x_scale: float, rtol: float, what: str) -> float:
    """Smallest x > 0 with fun(x) = target, by a log-spaced scan and brentq; fun(0) = 1.

    A crossing counts only if fun falls below ``target`` by more than 1e-12 (rounding noise
    of a depth ratio that tends to the target asymptotically, e.g. D → 0 for f = 1, is not a
    crossing); the root is then bracketed by the last scan point above the target.
    """
    grid = np.concatenate(([0.0], x_scale * np.logspace(-9, 14, 23 * 8 + 1)))
    vals = fun(grid)
    vals[0] = 1.0
    deep = np.nonzero(vals < target - 1e-12)[0]
    if deep.size == 0:
        i = int(np.argmin(vals))
        raise PlgafitError(
            f"{what}: the axis depth ratio never falls to {target:.6g}; its smallest value "
            f"for times up to {grid[-1]:.3g} is {vals[i]:.6g} (at {grid[i]:.3g}) — ask for a "
            "smaller healing fraction")
    above = np.nonzero(vals[:deep[0]] > target)[0]
    j = int(above[-1])
    lo, hi = grid[j], grid[j + 1]
    if vals[j + 1] == target:
        return float(hi)
    return float(optimize.brentq(lambda x: float(fun(np.array([x]))[0]) - target, lo, hi,
                                 xtol=1e-300, rtol=max(rtol, 4 * np.finfo(float).eps),
                                 maxiter=200))


def _fractions(fractions) -> np.ndarray:
    f = np.atleast_1d(np.asarray(fractions, dtype=float))
    if f.size == 0 or np.any(~np.isfinite(f)) or np.any(f <= 0):
        raise UsageError(f"healing fractions must be finite and > 0; got {fractions!r}")
    return f


def healing_times(fractions=0.85, H_over_a0: float = math.inf, *, base: str = "free-slip",
                  profile=None, rtol: float = 1e-12):
    r"""Reduced times τ = γ t/(η a0) at which the axis depth has healed by ``fractions``.

    Parameters
    ----------
    fractions : float or sequence of float
        Healing fractions f > 0; the time sought is the first at which D(τ) = 1 − f (the
        paper's 85 % means D = 0.15, §3.2). f ≥ 1 asks when the axis reaches or rises above
        the flat surface (possible only for a profile with a lip).
    H_over_a0, base, profile
        As in :func:`depth_ratio`.
    rtol : float, optional
        Relative tolerance of the root (brentq), default 1e-12.

    Returns
    -------
    ndarray
        τ per fraction, in the order given.

    Raises
    ------
    PlgafitError
        If the axis never reaches 1 − f for τ up to 1e14 (e.g. f ≥ 1 for a profile whose axis
        never rises above the surface); the message gives the smallest depth ratio reached.

    Notes
    -----
    A scan of D on 8 points per decade over τ ∈ [1e-9, 1e14] brackets the first crossing,
    brentq refines it: one curve evaluation plus ~10 point evaluations per fraction.
    """
    eng = _engine(profile, H_over_a0, base)
    f = _fractions(fractions)
    d0 = eng.profile.axis_depth
    out = [_first_crossing(lambda x: eng.axis(x) / d0, 1.0 - fi, 1.0, rtol,
                           f"healing fraction {fi:g}") for fi in f]
    return np.asarray(out)


# ----------------------------------------------------------------------------- viscoelastic
def _moduli(series: PronySeries, shear_factor: float):
    """Shear moduli G_i (merged for equal τ, zero terms dropped), τ_i, G_inf."""
    if not isinstance(series, PronySeries):
        raise UsageError(f"series must be a PronySeries; got {type(series).__name__}")
    if not (math.isfinite(shear_factor) and shear_factor > 0):
        raise UsageError(f"shear_factor must be > 0; got {shear_factor!r}")
    terms: dict[float, float] = {}
    for e, t in zip(series.E, series.tau, strict=True):
        if e > 0:
            terms[t] = terms.get(t, 0.0) + e * shear_factor
    if not terms:
        raise UsageError("the Prony series has no relaxing term (all E_i = 0): the film is "
                         "elastic and does not heal")
    tau = np.array(sorted(terms))  # ascending, so the poles −1/τ_i ascend too
    G = np.array([terms[t] for t in tau])
    return G, tau, series.E_inf * shear_factor


def _mode_roots(c: np.ndarray, G: np.ndarray, tau: np.ndarray, G_inf: float):
    r"""Roots λ_j (n per mode, all < 0) of N(s) = G∞ + c + Σ G_i sτ_i/(1 + sτ_i), and N'(λ_j).

    N increases between its poles −1/τ_i, so there is exactly one root between consecutive
    poles and one in (−1/τ_max, 0); safeguarded Newton (bisection fallback) inside each
    bracket, vectorised over the modes, converges to full relative precision.
    """
    poles = -1.0 / tau  # τ ascending, so the poles ascend: the most negative first
    n = tau.size
    c = np.asarray(c, dtype=float)
    eta0 = float(G @ tau)

    def N_and_dN(s, cc):
        N = G_inf + cc
        dN = np.zeros_like(s)
        for Gi, ti in zip(G, tau, strict=True):
            d = 1.0 / (1.0 + s * ti)
            N = N + Gi * (s * ti) * d
            dN = dN + Gi * ti * d * d
        return N, dN

    lam = np.empty((n, c.size))
    for j in range(n):
        lo = np.full(c.size, poles[j])
        hi = np.full(c.size, poles[j + 1] if j + 1 < n else 0.0)
        x = 0.5 * (lo + hi)
        if j == n - 1:
            # slow root: the small-s linearisation N ≈ G∞ + c + s η0 is an excellent start
            guess = -(G_inf + c) / eta0
            x = np.where((guess > lo) & (guess < hi), guess, x)
        idx = np.arange(c.size)
        for _ in range(200):
            N, dN = N_and_dN(x[idx], c[idx])
            lo[idx] = np.where(N < 0, x[idx], lo[idx])
            hi[idx] = np.where(N > 0, x[idx], hi[idx])
            with np.errstate(divide="ignore", invalid="ignore"):
                xn = x[idx] - N / dN
            bad = ~((xn > lo[idx]) & (xn < hi[idx])) | ~np.isfinite(xn)
            xn = np.where(bad, 0.5 * (lo[idx] + hi[idx]), xn)
            conv = (np.abs(xn - x[idx]) <= 4 * np.finfo(float).eps * np.abs(xn)) | (N == 0)
            x[idx] = xn
            idx = idx[~conv]
            if idx.size == 0:
                break
        lam[j] = x
    dN = np.stack([N_and_dN(lam[j], c)[1] for j in range(n)])
    return lam, dN


def viscoelastic_mode_amplitude(t, c, series: PronySeries, *,
                                shear_factor: float = _SHEAR_FACTOR):
    r"""Amplitude A(t)/A(0⁻) of one surface mode of a linear viscoelastic film (exact).

    Parameters
    ----------
    t : float or array_like
        Time since the surface tension acts (the film becomes fluid), s, ≥ 0.
    c : float or array_like
        Capillary stiffness of the mode, c = γ k F(kH)/2, Pa (one value per mode).
    series : PronySeries
        Tensile relaxation modulus E(t) = E_inf + Σ E_i exp(−t/τ_i).
    shear_factor : float, optional
        G(t) = shear_factor · E(t); 1/3 (default) for an incompressible solid.

    Returns
    -------
    ndarray
        Shape ``np.broadcast(t[..., None], c)``-like: (len(t), len(c)) for 1-D inputs.

    Notes
    -----
    See :func:`viscoelastic_depth_ratio` for the derivation:
    A/A0 = G∞/(G∞ + c) − Σ_j c exp(λ_j t)/(λ_j N'(λ_j)), λ_j the roots of N.
    """
    G, tau, G_inf = _moduli(series, shear_factor)
    c = np.atleast_1d(np.asarray(c, dtype=float))
    if np.any(~np.isfinite(c)) or np.any(c < 0):
        raise UsageError("mode stiffness c must be finite and >= 0")
    t = _times(t, "t")
    driven = c > 0  # an undriven mode (k = 0) keeps its amplitude
    cd = np.where(driven, c, 1.0)
    lam, dN = _mode_roots(cd, G, tau, G_inf)
    res = np.where(driven, -cd / (lam * dN), 0.0)
    plateau = np.where(driven, G_inf / (G_inf + cd), 1.0)
    tt = np.atleast_1d(t).ravel()
    A = plateau + np.einsum("jk,tjk->tk", res, np.exp(tt[:, None, None] * lam[None]))
    A[tt == 0] = 1.0
    return A.reshape((*np.shape(t), c.size)) if np.ndim(t) else A[0]


class _ViscoElastic:
    """Per-series cache: roots and residues at every k node, and the plateau value."""

    def __init__(self, G, tau, G_inf, c1, h, base, profile, k_max):
        self.G, self.tau, self.G_inf, self.c1 = G, tau, G_inf, c1
        self.eta0 = float(G @ tau)  # zero-shear viscosity Σ G_i τ_i
        self.visc = _engine(profile, h, base)
        self.profile = profile
        self.k_max = k_max
        kc = _FLAT_KH / h if math.isfinite(h) else 0.0
        k, wts = _nodes(k_max, _panel_width(h, profile.radius, 0.0), kc,
                        _panel_width(math.inf, profile.radius, 0.0))
        F = growth_factor(k * h if math.isfinite(h) else np.full_like(k, np.inf), base)
        c = c1 * k * F
        lam, dN = _mode_roots(c, G, tau, G_inf)
        self.lam = lam
        self.res = -c / (lam * dN)
        self.wk = wts * profile.hankel(k) * k
        self.rate_visc = c / self.eta0  # viscous reference decay rate of each node
        # slowest rate of each node (λ_slow = lam[-1] or the reference), made non-decreasing
        # in k by a running minimum from the right so that it is a safe lower bound
        slow = np.minimum(-lam[-1], self.rate_visc)
        self.cut_rate = np.minimum.accumulate(slow[::-1])[::-1]
        self.plateau = self._plateau(k, wts, c, h) if G_inf > 0 else 0.0

    def _plateau(self, k, wts, c, h) -> float:
        """w(0, ∞) = ∫ Ŵ k G∞/(G∞ + c) dk: deep part as a Laplace integral plus a correction."""
        p = self.profile
        P = self.G_inf / (self.G_inf + c)
        if p.deep_axis is None:
            return float(self.wk @ P)
        beta = self.c1 / self.G_inf  # deep film: P = 1/(1 + βk) = ∫ e^{-u} e^{-βku} du
        deep, _ = integrate.quad(lambda z: math.exp(-z / beta) * float(p.deep_axis(
            np.array([z]))[0]), 0.0, math.inf, epsabs=1e-15 * p.axis_depth * beta,
            epsrel=1e-12, limit=400)
        deep /= beta
        if math.isfinite(h):
            deep += float(self.wk @ (P - 1.0 / (1.0 + beta * k)))
        return deep

    def axis(self, t: np.ndarray) -> np.ndarray:
        """w(0, t), t in s (1-D)."""
        out = self.visc.axis(t * self.c1 * 2.0 / self.eta0)  # τ = γ t/(η0 a0) = 2 c1 t/η0
        out += self.plateau
        # a node no longer counts once its slowest rate times t exceeds 40 (self.cut_rate)
        order = np.argsort(t)
        ts = t[order]
        n_need = np.searchsorted(self.cut_rate, _EXP_CUT / np.where(ts > 0, ts, 1e-300),
                                 side="right")
        acc = np.empty_like(ts)
        for i in range(0, ts.size, 32):
            n = int(n_need[i])
            tb = ts[i:i + 32, None]
            trans = np.einsum("jk,tjk->tk", self.res[:, :n],
                              np.exp(tb[:, :, None] * self.lam[None, :, :n]))
            acc[i:i + 32] = (trans - np.exp(-tb * self.rate_visc[:n])) @ self.wk[:n]
        out[order] += acc
        out[t == 0] = self.profile.axis_depth
        return out


@lru_cache(maxsize=64)
def _ve_engine(G_key, tau_key, G_inf, c1, h, base, pkey, profile, k_max):
    return _ViscoElastic(np.array(G_key), np.array(tau_key), G_inf, c1, h, base, profile, k_max)


def _ve(series, gamma, a0, H, base, profile, shear_factor, k_max):
    profile = _profile(profile)
    for name, v in (("gamma", gamma), ("a0", a0)):
        if not (math.isfinite(v) and v > 0):
            raise UsageError(f"{name} must be finite and > 0 (SI units); got {v!r}")
    if math.isnan(H) or not H > 0:
        raise UsageError(f"H must be > 0 m (inf for a deep film); got {H!r}")
    G, tau, G_inf = _moduli(series, shear_factor)
    h = H / a0
    if not (math.isfinite(k_max) and k_max > 0):
        raise UsageError(f"k_max must be finite and > 0; got {k_max!r}")
    km = _round_up_pow2(max(k_max, _FLAT_KH / h if math.isfinite(h) else 0.0, 1.0))
    return _ve_engine(tuple(G.tolist()), tuple(tau.tolist()), float(G_inf), gamma / (2.0 * a0),
                      h, _check_base(base), profile._key(), profile, km)


def viscoelastic_depth_ratio(t, series: PronySeries, gamma: float, a0: float,
                             H: float = math.inf, base: str = "free-slip", *, profile=None,
                             shear_factor: float = _SHEAR_FACTOR, k_max: float = 1024.0):
    r"""Axis depth ratio D(t) of a pore in a linear viscoelastic film (correspondence principle).

    Parameters
    ----------
    t : float or array_like
        Time, s (≥ 0), isothermal at the series' temperature.
    series : PronySeries
        Tensile relaxation modulus E(t) = E_inf + Σ E_i exp(−t/τ_i) (:mod:`plgafit.models.prony`).
    gamma : float
        Surface tension, N/m.
    a0 : float
        Pore half-width, m (the profile's length unit).
    H : float, optional
        Film thickness, m (default ``inf``).
    base : {"free-slip", "no-slip"}
    profile : optional
        As in :func:`depth_ratio`, lengths in units of a0.
    shear_factor : float, optional
        G(t) = shear_factor · E(t). 1/3 (default): incompressible, E measured in tension, so a
        Maxwell arm (E, τ) has shear viscosity μ = Eτ/3 (PHYSICS.md §5; see Notes).
    k_max : float, optional
        Largest k a0 of the mode quadrature (default 1024; see Notes on accuracy).

    Returns
    -------
    float or ndarray
        D(t) = w(0, t)/w(0, 0⁻), shaped like ``t``.

    Notes
    -----
    *Mode equation.* In the Laplace domain an incompressible linear viscoelastic solid is the
    elastic (equivalently, the Stokes) problem with the shear modulus replaced by sĜ(s)
    (correspondence principle). A surface mode of amplitude A under the capillary traction
    γk²A (restoring) has the viscous surface velocity −(F/2ηk)γk²A, so the elastic surface
    displacement u = A0 − A under the same traction is (F/2Gk)γk²A. With c = γkF(kH)/2 and the
    film initially stress-free,

        c A(t) + ∫_{0⁻}^{t} G(t − t') dA(t') = 0,   A(0⁻) = A0,

    a scalar linear Volterra equation per mode, whose Laplace transform is
    Â(s) = A0 Ĝ(s)/(sĜ(s) + c). For G(t) = G∞ + Σ G_i e^{−t/τ_i},
    sĜ(s) = G∞ + Σ G_i sτ_i/(1 + sτ_i), so with N(s) = sĜ(s) + c,

        Â/A0 = 1/s − c/(s N(s)),   A(t)/A0 = G∞/(G∞ + c) − Σ_j c e^{λ_j t}/(λ_j N'(λ_j)).

    N is increasing between its poles −1/τ_i and N(0) = G∞ + c > 0, N(−∞) = G0 + c > 0, so its
    n roots λ_j are real and negative, one between consecutive poles and one in (−1/τ_max, 0);
    they are found to full precision by safeguarded Newton (equivalently, they are the
    eigenvalues of the n×n ODE system q̇_i = G_i u̇ − q_i/τ_i, (G0 + c) u̇ = Σ q_i/τ_i for the arm
    stresses q_i). Checks: a viscous dashpot (Ĝ = η) gives A = A0 e^{−ct/η}, the rate of
    PHYSICS.md §3; at t = 0⁺ the glassy response A/A0 = G0/(G0 + c), a relative jump
    c/G0 ≈ γ/(2 a0 G0) ≈ 1e-5 for PLGA; as t → ∞ the elastic equilibrium
    A∞/A0 = G∞/(G∞ + c) = 1/(1 + 3γkF/(2E∞)) (shear_factor 1/3): a partial-healing plateau.
    A single Maxwell arm (G, τ) gives exactly A/A0 = G/(G + c) exp(−ct/(Gτ(1 + c/G))): the
    viscous result with η = Gτ, up to relative terms c/G.

    *Quadrature.* w(0, t) = w_visc(0, t; η0) + w_∞ + ∫₀^{K} Ŵ k [T_k(t) − e^{−c t/η0}] dk,
    where η0 = Σ G_i τ_i, w_visc is the exact viscous result (:func:`depth_ratio`), w_∞ the
    plateau (deep part as a Laplace integral of the closed-form deep solution plus a finite-
    depth correction), and T_k the transient sum above. The difference integrand vanishes in
    the viscous limit. Otherwise the modes above K = ``k_max`` are dropped: every transient
    decays at least as e^{−t/τ_max}, so they are negligible at healing times, but at earlier
    times the short-wavelength modes (c > G_r for k a0 ≳ 2 a0 G_r/γ), held on the rubbery
    plateau, still carry the rim. For dry PLGA at 50 °C with the default K = 1024 the error in
    D is 1e-4, 3e-5, 5e-6, 1e-9 and < 1e-13 at t = 0.01, 0.1, 1, 10 and 30 τ_max (measured
    against K = 65536); raise ``k_max`` for early times. Nodes, roots and residues are cached
    per series; a 200-point curve then costs ~20 ms, a healing time ~50 ms from scratch.

    *Units and convention.* The viscous levels use the shear viscosity μ = ∫ G dt
    (PHYSICS.md §5); with the default shear_factor = 1/3 (ν = 1/2) a series exported from a
    card has exactly the μ = (E_s τ_1 + E_r τ_m)/3 that :meth:`FlowLaw.from_card
    <plgafit.healing.history.FlowLaw.from_card>` gives, and this path differs from the viscous
    linear level only by the elastic response: +0.96 to +0.99 % in t85 for the Fig. 9 pore on
    the card of ``data/plga-dry`` at 40-65 °C (tests/healing/test_viscosity_convention.py).
    """
    eng = _ve(series, gamma, a0, float(H), base, profile, shear_factor, k_max)
    tt = _times(t, "t")
    D = eng.axis(np.atleast_1d(tt).ravel()) / eng.profile.axis_depth
    return float(D[0]) if tt.ndim == 0 else D.reshape(tt.shape)


def viscoelastic_plateau(series: PronySeries, gamma: float, a0: float, H: float = math.inf,
                         base: str = "free-slip", *, profile=None,
                         shear_factor: float = _SHEAR_FACTOR, k_max: float = 1024.0) -> float:
    r"""The depth ratio D(∞) at which a film with E_inf > 0 stops healing (0 if E_inf = 0).

    Parameters
    ----------
    series, gamma, a0, H, base, profile, shear_factor, k_max
        As in :func:`viscoelastic_depth_ratio`.

    Notes
    -----
    D(∞) = ∫ Ŵ(k) k G∞/(G∞ + c(k)) dk / w0(0), c = γkF(kH)/(2a0) with k in 1/a0: each mode
    settles at the elastic equilibrium of the long-term shear modulus G∞ = shear_factor·E_inf
    against the capillary stiffness (derivation in :func:`viscoelastic_depth_ratio`). For a
    deep film and the half-ellipsoid, D(∞) = ∫₀^∞ e^{−u} (1 − βu arctan(1/(βu))) du,
    β = γ/(2 a0 G∞); since ∫₀^∞ (1 − z arctan(1/z)) dz = π/4, for β ≫ 1 (E∞ ≪ γ/a0)
    D(∞) ≈ π/(4β) = π a0 G∞/(2γ): small, but never zero.

    Returns
    -------
    float
        D(∞).
    """
    eng = _ve(series, gamma, a0, float(H), base, profile, shear_factor, k_max)
    return float(eng.plateau / eng.profile.axis_depth)


def viscoelastic_healing_times(fractions, series: PronySeries, gamma: float, a0: float,
                               H: float = math.inf, base: str = "free-slip", *, profile=None,
                               shear_factor: float = _SHEAR_FACTOR, k_max: float = 1024.0,
                               rtol: float = 1e-12):
    r"""Times (s) at which a viscoelastic film's pore has healed by ``fractions``.

    Parameters
    ----------
    fractions : float or sequence of float
        As in :func:`healing_times`.
    series, gamma, a0, H, base, profile, shear_factor, k_max
        As in :func:`viscoelastic_depth_ratio`.
    rtol : float, optional
        Relative tolerance of the root.

    Returns
    -------
    ndarray
        t per fraction, s.

    Raises
    ------
    PlgafitError
        If the depth never falls that far, e.g. because the long-term modulus E_inf stops the
        healing at the plateau D(∞) > 1 − f (the message gives the plateau).
    """
    eng = _ve(series, gamma, a0, float(H), base, profile, shear_factor, k_max)
    f = _fractions(fractions)
    d0 = eng.profile.axis_depth
    t_ref = eng.eta0 / (2.0 * eng.c1)  # η0 a0/γ
    out = []
    for fi in f:
        target = 1.0 - fi
        if eng.plateau / d0 > target:
            raise PlgafitError(
                f"healing fraction {fi:g} is never reached: the long-term modulus "
                f"E_inf = {series.E_inf:.4g} Pa stops healing at the depth ratio "
                f"{eng.plateau / d0:.6g} > {target:.6g} (elastic equilibrium with the "
                "capillary stress)")
        out.append(_first_crossing(lambda x: eng.axis(x) / d0, target, t_ref, rtol,
                                   f"healing fraction {fi:g}"))
    return np.asarray(out)


def max_long_term_modulus(series: PronySeries, gamma: float, a0: float, H: float = math.inf,
                          base: str = "free-slip", *, fraction: float = 0.85,
                          rel_change: float = 1e-3, profile=None,
                          shear_factor: float = _SHEAR_FACTOR, k_max: float = 1024.0,
                          rtol: float = 1e-8) -> float:
    r"""The largest E_inf (Pa) that delays the healing time by less than ``rel_change``.

    An FE code that needs a long-term modulus gets E_inf added to ``series`` (as
    :meth:`PronySeries.from_plga` does); this finds by root-finding the E_inf at which the
    time to heal by ``fraction`` grows by exactly ``rel_change`` (default 0.1 %) over the
    series with E_inf = 0 (PHYSICS.md §1, "Prony series").

    Parameters
    ----------
    series : PronySeries
        The exact series; its own E_inf is replaced.
    gamma, a0, H, base, profile, shear_factor, k_max
        As in :func:`viscoelastic_depth_ratio`.
    fraction : float, optional
        Healing fraction (default 0.85).
    rel_change : float, optional
        Allowed relative increase of the healing time (default 1e-3).
    rtol : float, optional
        Relative tolerance on E_inf.

    Returns
    -------
    float
        E_inf, Pa.

    Notes
    -----
    The healing time increases monotonically with E_inf (every mode's restoring stiffness
    grows), and becomes infinite once the plateau reaches 1 − fraction; brentq on ln E_inf.
    """
    if not (0 < rel_change < 1):
        raise UsageError(f"rel_change must lie in (0, 1); got {rel_change!r}")
    kw = dict(profile=profile, shear_factor=shear_factor, k_max=k_max)
    base_series = dataclasses.replace(series, E_inf=0.0)
    t0 = float(viscoelastic_healing_times(fraction, base_series, gamma, a0, H, base, **kw)[0])

    def change(lnE: float) -> float:
        s = dataclasses.replace(series, E_inf=math.exp(lnE))
        try:
            t = float(viscoelastic_healing_times(fraction, s, gamma, a0, H, base, **kw)[0])
        except PlgafitError:
            return 1.0  # plateau above the target: an infinite delay
        return t / t0 - 1.0 - rel_change

    scale = gamma / a0  # capillary stress
    lo = hi = math.log(scale)
    while change(hi) < 0:
        hi += math.log(10.0)
    while change(lo) > 0:
        lo -= math.log(10.0)
    lnE = optimize.brentq(change, lo, hi, xtol=rtol, rtol=rtol)
    return math.exp(lnE)
