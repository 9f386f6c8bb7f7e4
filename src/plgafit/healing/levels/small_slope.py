r"""Small-slope (linear) theory of a healing surface pore: Hankel modes of a capillary film.

A surface depression w(r, t) (depth below the flat surface, positive into the film) in a
Newtonian film of thickness H on a rigid substrate flows flat under surface tension γ
(PHYSICS.md §3; paper §1.2.3, §2.1, §3.2). When the slopes are small (b0/a0 → 0) the
Young-Laplace traction γ(κ1 + κ2) ≈ −γ∇²ζ is linear in the surface displacement and the Stokes
problem separates into axisymmetric Hankel modes J0(kr). Each mode decays on its own,

    w(r, t) = ∫₀^∞ Ŵ(k) exp(−s(k) t) J0(kr) k dk,   Ŵ(k) = ∫₀^∞ w0(r) J0(kr) r dr,
    s(k) = (γ k / 2η) F(kH),

with the thickness factor F of :func:`growth_factor` (free-slip or no-slip base) and the
initial profile w0 and its transform Ŵ from :mod:`plgafit.healing.levels.profiles`. Everything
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

Quadrature. The half-ellipsoid's Ŵ(k) k is oscillatory and decays only like 1/k
(:class:`~plgafit.healing.levels.profiles.HalfEllipsoid`); at small τ the inverse transform
converges slowly. It is split exactly into the infinitely deep film plus a finite-depth correction,

    w(r, τ) = w∞(r, τ/2) + ∫₀^{K} Ŵ(k) k J0(kr) [exp(−k F(kh) τ/2) − exp(−k τ/2)] dk,

h = H/a0, K = 24/h (rounded up to a power of 2). The deep part w∞ is the harmonic extension
of w0 into the half-space, in closed form for the half-ellipsoid (everywhere) and for a sampled
profile (on the axis; :mod:`plgafit.healing.levels.profiles`). The correction integrand is
smooth and vanishes beyond K; it is integrated by 16-point Gauss-Legendre panels, graded
geometrically towards k = 0 (which resolves the slowly decaying long-wave modes of thin
films at large τ) and at most min(1, 2/h, π/(R + r)) wide above k = 1 (R the profile's
radius, r the largest radius asked for). For each τ the nodes with k F τ/2 > 40 are skipped.
Profiles with a Gaussian transform are integrated directly. Nodes and Ŵ(k) are cached, so a
200-point curve costs 0.1-2.5 ms after the first call (measured on the project machine).

Viscoelastic films follow by the correspondence principle, on the same nodes
(:mod:`plgafit.healing.levels.correspondence`).

References
----------
PHYSICS.md §3 (linear surface modes, the exact half-ellipsoid check); HEALING_NUMERICS.md
("Exact checks that exist"); paper Eqs. 4-5 (Young-Laplace traction, Levy-Mises flow rule) and
§2.1, §3.2 (geometry, the 85 % healing definition).
"""

from __future__ import annotations

import math
import warnings
from functools import lru_cache

import numpy as np
from scipy import optimize, special

from plgafit.errors import ConvergenceWarning, HealingError, UsageError
from plgafit.healing.levels import Level, Solution
from plgafit.healing.levels.profiles import _profile
from plgafit.vocabulary import BASES as VOCABULARY_BASES

__all__ = [
    "BASES",
    "decay_rate",
    "depth_ratio",
    "growth_factor",
    "healing_times",
    "surface_profile",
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
    The half-ellipsoid uses the closed-form deep solution (:mod:`plgafit.healing.levels.profiles`)
    plus the finite-depth correction (module docstring). A sampled profile away from the axis
    is inverted directly, with the k range set by e^{−kτ/2} < e^{−40} at the smallest τ; below
    τ ≈ 2.4e-3 that range is capped at k a0 = 32768 with a
    :class:`~plgafit.errors.ConvergenceWarning`.
    """
    eng = _engine(profile, H_over_a0, base)
    r = np.asarray(r, dtype=float)
    if np.any(np.isnan(r)) or np.any(r < 0):
        raise UsageError("radii must be >= 0")
    t = _times(tau)
    out = eng.field(np.atleast_1d(r).ravel(), np.atleast_1d(t).ravel())
    return out[0] if t.ndim == 0 else out


def _scan(fun, x_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """fun on 8 log-spaced points per decade over x_scale·[1e-9, 1e14], and fun(0) = 1."""
    grid = np.concatenate(([0.0], x_scale * np.logspace(-9, 14, 23 * 8 + 1)))
    vals = fun(grid)
    vals[0] = 1.0
    return grid, vals


def _first_crossing(fun, target: float, x_scale: float, rtol: float, what: str,
                    scan: tuple[np.ndarray, np.ndarray] | None = None) -> float:
    """Smallest x > 0 with fun(x) = target, by a log-spaced scan and brentq; fun(0) = 1.

    A crossing counts only if fun falls below ``target`` by more than 1e-12 (rounding noise
    of a depth ratio that tends to the target asymptotically, e.g. D → 0 for f = 1, is not a
    crossing); the root is then bracketed by the last scan point above the target. ``scan``,
    from :func:`_scan`, shares one scan among several targets.
    """
    grid, vals = _scan(fun, x_scale) if scan is None else scan
    deep = np.nonzero(vals < target - 1e-12)[0]
    if deep.size == 0:
        i = int(np.argmin(vals))
        raise HealingError(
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
    HealingError
        If the axis never reaches 1 − f for τ up to 1e14 (e.g. f ≥ 1 for a profile whose axis
        never rises above the surface); the message gives the smallest depth ratio reached.

    Notes
    -----
    A scan of D on 8 points per decade over τ ∈ [1e-9, 1e14], made once for all fractions,
    brackets each first crossing, and brentq refines it: one curve evaluation plus ~10 point
    evaluations per fraction.
    """
    eng = _engine(profile, H_over_a0, base)
    f = _fractions(fractions)
    d0 = eng.profile.axis_depth
    def ratio(x):
        return eng.axis(x) / d0

    scan = _scan(ratio, 1.0)
    out = [_first_crossing(ratio, 1.0 - fi, 1.0, rtol, f"healing fraction {fi:g}", scan)
           for fi in f]
    return np.asarray(out)


def error_estimate(geometry, curves=None) -> float:
    """Estimated relative error of the small-slope level in the 50-85 % healing times.

    Bounds the measured departures of the nonlinear level (wall at 10 a0, same datum):
    +0.70 %/+0.85 % (t50/t85) at b0/a0 = 0.05, H0/b0 = 40, and +5.1 %/+3.3 % at b0/a0 = 0.05,
    H0/b0 = 10, i.e. about 0.2 b0/a0 from the slope and 0.45 b0/H0 from the film thinning
    under the pore.
    """
    return 0.2 * geometry.slope + 0.45 * geometry.b0 / geometry.H0


def _solve(geometry, request) -> Solution:
    a0, base = geometry.a0, geometry.base
    H = geometry.H0 / a0
    xi = a0 * np.asarray(healing_times(list(request.fractions), H, base=base))
    xi_curve = np.linspace(0.0, float(np.max(xi)), request.curve_points)
    shapes = {}
    for t, x in zip(request.profile_t, request.profile_xi, strict=True):
        r = np.linspace(0.0, 3.0 * a0, 301)
        w = surface_profile(r / a0, x / a0, H, base=base)
        shapes[t] = (r, geometry.H0 - geometry.b0 * np.asarray(w, dtype=float))
    return Solution(xi, xi_curve, depth_ratio(xi_curve / a0, H, base=base),
                    "far free surface of an unbounded film (= the initial surface H0)",
                    ("small-slope theory: the depth ratio depends on t gamma/(mu a0) alone, "
                     "not on b0 (PHYSICS.md §3)",), shapes)


#: The level ``linear``: small-slope theory by Hankel transform, either base, any film
#: thickness, with surface profiles; exact as b0/a0 -> 0.
LEVEL = Level("linear", bases=BASES, datums=("initial",), profiles=True, auto=True,
              error_estimate=error_estimate, solve=_solve,
              accepted=lambda geometry, err, rtol: (
                  f"estimated small-slope error {err:.2g} <= tolerance {rtol:g}"),
              rejected=lambda geometry, err, rtol: (
                  f"small-slope error {err:.2g} > tolerance {rtol:g}"),
              outside=lambda geometry: "")
