r"""Initial pore profiles of the small-slope theory: w0(r) and its Hankel transform Ŵ(k).

A profile is the surface depression at t = 0, w0(r) (depth below the flat far surface,
positive into the film; r in units of the pore half-width a0), with what the mode quadrature of
:mod:`plgafit.healing.levels.small_slope` needs from it (PHYSICS.md §3; paper §2.1, Fig. 2):

``hankel(k)``
    Ŵ(k) = ∫₀^∞ w0(r) J0(kr) r dr, k in 1/a0.
``axis_depth``
    w0(0), which normalises the depth ratio.
``radius``
    The radius over which Ŵ oscillates (the support of w0; 0 if Ŵ does not oscillate).
``deep_axis(z)``, ``deep(r, z)``
    The infinitely deep film, where known in closed form (else None). There every mode decays
    as exp(−kτ/2), so w∞(r, z) is the bounded harmonic extension of w0 into the half-space
    evaluated at height z = τ/2 (a Poisson integral).
``k_decay``
    The k a0 beyond which Ŵ is negligible, for a transform that decays fast (else None).

The half-ellipsoid w0 = b0 sqrt(1 − r²/a0²) (:class:`HalfEllipsoid`, the paper's pore) has
Ŵ = b0 a0² j1(k a0)/(k a0), an oscillatory integrand that decays only like 1/k. Its w∞ is the
separable harmonic P1(η)·Q1(iξ) of oblate spheroidal coordinates, w∞ = b0 η (1 − ξ arccot ξ)
with r² = (1 + ξ²)(1 − η²), z = ξη, which on the axis is the exact PHYSICS.md result
D = 1 − p arctan(1/p), p = τ/2. For a sampled (piecewise-linear) profile
(:class:`SampledProfile`) Ŵ and the Poisson integral on the axis are exact in closed form. A
Gaussian pit (:class:`GaussianPit`, with the lip of paper §1.2.3 and Fig. 1) has a Gaussian
transform and is integrated directly.

References
----------
PHYSICS.md §3 (the half-ellipsoid's transform, the exact deep-film check); paper §1.2.3, Fig. 1
(an indent and its lip) and §2.1, Fig. 2 (the half-ellipsoidal pore).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math

import numpy as np
from scipy import special

from plgafit.errors import UsageError

__all__ = ["GaussianPit", "HalfEllipsoid", "SampledProfile"]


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
    """The profile to integrate: the half-ellipsoid for None, else checked."""
    if profile is None:
        return HalfEllipsoid()
    if not isinstance(profile, (HalfEllipsoid, GaussianPit, SampledProfile)):
        raise UsageError(f"profile must be a HalfEllipsoid, GaussianPit or SampledProfile; got "
                         f"{type(profile).__name__}")
    if not profile.axis_depth > 0:
        raise UsageError(f"the profile's axis depth must be > 0; got {profile.axis_depth!r}")
    return profile

